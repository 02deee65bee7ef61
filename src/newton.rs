//! A small dense Newton solver with backtracking, for the static problems (equilibria).
//! The time stepper has its own simplified-Newton loop in `integrator`.

use nalgebra::{Const, DimMin, SMatrix, SVector};

/// Solve g(x) = 0 from `x0`. `g` returns the residual and its Jacobian. Converges when the scaled
/// step max_j |Δx_j| / scale_j falls below `tol`; returns `None` on failure.
pub fn solve<const K: usize>(
    mut x: SVector<f64, K>,
    scale: SVector<f64, K>,
    tol: f64,
    max_iter: usize,
    g: impl Fn(&SVector<f64, K>) -> (SVector<f64, K>, SMatrix<f64, K, K>),
) -> Option<SVector<f64, K>>
where
    Const<K>: DimMin<Const<K>, Output = Const<K>>,
{
    let norm = |r: &SVector<f64, K>| r.norm();
    for _ in 0..max_iter {
        let (r, j) = g(&x);
        if !r.iter().all(|v| v.is_finite()) {
            return None;
        }
        if r.iter().all(|v| *v == 0.0) {
            // An exact root (such as the tuned rest posture at a = 0, where J is singular).
            return Some(x);
        }
        let dx = j.lu().solve(&(-r))?;
        // Backtrack on the residual norm so that a poor start does not run away.
        let r0 = norm(&r);
        let mut lambda = 1.0;
        let mut accepted = x + dx;
        for _ in 0..30 {
            let trial = x + dx * lambda;
            let rt = g(&trial).0;
            if rt.iter().all(|v| v.is_finite()) && norm(&rt) < r0 * (1.0 - 1e-4 * lambda) {
                accepted = trial;
                break;
            }
            lambda *= 0.5;
            accepted = trial;
        }
        let step = (accepted - x).component_div(&scale).amax();
        x = accepted;
        if step < tol {
            return Some(x);
        }
    }
    None
}
