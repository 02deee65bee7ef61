//! Newton's method, in the two forms the crate uses:
//!
//! - [`solve`]: full Newton with backtracking on the residual norm, for static problems g(x) = 0
//!   (the model's equilibria);
//! - [`Stage`]: simplified Newton for one implicit stage F(K, base + hγ K) = 0 of an
//!   [`ImplicitSystem`], with the iteration matrix F_K + hγ F_y kept from step to step and
//!   refreshed only when the iteration contracts too slowly.

use nalgebra::{Const, DimMin, SMatrix, SVector, LU};

use super::stats::StepStats;
use super::system::ImplicitSystem;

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

/// The LU factors of the iteration matrix F_K + hγ F_y at (k, y).
pub fn iteration_matrix<S, const N: usize>(
    sys: &S,
    k: &SVector<f64, N>,
    y: &SVector<f64, N>,
    input: &S::Input,
    hg: f64,
    stats: &mut StepStats,
) -> LU<f64, Const<N>, Const<N>>
where
    S: ImplicitSystem<N>,
    Const<N>: DimMin<Const<N>, Output = Const<N>>,
{
    stats.jacobians += 1;
    let r = sys.jacobian(k, y, input);
    (r.f_k + r.f_y * hg).lu()
}

/// One implicit stage: find K with F(K, base + hγ K) = 0.
pub struct Stage<'a, const N: usize> {
    /// y_n + h Σ_{j<i} a_ij K_j.
    pub base: &'a SVector<f64, N>,
    /// hγ (s).
    pub hg: f64,
    /// 1 / (scale · tol) per component: the iteration has converged when the scaled increment
    /// hγ ΔK is at most 1 in every component.
    pub tol_inv: &'a SVector<f64, N>,
}

impl<const N: usize> Stage<'_, N>
where
    Const<N>: DimMin<Const<N>, Output = Const<N>>,
{
    /// Iterate from `k` (updated in place) with the factors `lu` (refreshed in place when the
    /// iteration contracts by less than 4 per iteration) for at most `max_iter` iterations;
    /// `None` when it does not converge, the matrix is singular or an increment is not finite.
    pub fn solve<S: ImplicitSystem<N>>(
        &self,
        sys: &S,
        k: &mut SVector<f64, N>,
        lu: &mut LU<f64, Const<N>, Const<N>>,
        input: &S::Input,
        max_iter: usize,
        stats: &mut StepStats,
    ) -> Option<()> {
        let (base, hg) = (self.base, self.hg);
        let mut prev = f64::INFINITY;
        for it in 0..max_iter {
            let y_stage = base + *k * hg;
            stats.residuals += 1;
            let f = sys.residual(k, &y_stage, input);
            let dk = lu.solve(&(-f))?;
            *k += dk;
            let norm = (dk * hg).component_mul(self.tol_inv).amax();
            if !norm.is_finite() {
                return None;
            }
            if norm <= 1.0 {
                return Some(());
            }
            // Refresh the iteration matrix when simplified Newton contracts slowly.
            if it > 0 && norm > 0.25 * prev {
                *lu = iteration_matrix(sys, k, &(base + *k * hg), input, hg, stats);
            }
            prev = norm;
        }
        None
    }
}
