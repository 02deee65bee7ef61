//! One step of a stiffly accurate SDIRK method for F(ẏ, y; input) = 0.
//!
//! Each stage solves F(K_i, y_n + h Σ_j a_ij K_j) = 0 for the stage derivative K_i by simplified
//! Newton (`newton::stage`). Because the unknown is the stage derivative, the same code
//! integrates an implicit ODE and the index-1 DAE it may become (the model's with
//! fibre_damping = 0); nothing divides by F_K.

use nalgebra::{Const, DimMin, SVector};

use super::newton;
use super::options::IntegratorOptions;
use super::stats::StepStats;
use super::system::{ImplicitSystem, Integrand};
use super::tableau::Tableau;

/// One step of size h from `z` with tableau `tab`, or `None` when Newton does not converge.
pub fn try_sdirk<S, const N: usize>(
    sys: &S,
    tab: &Tableau,
    z: &Integrand<N>,
    input: &S::Input,
    h: f64,
    opts: &IntegratorOptions,
    stats: &mut StepStats,
) -> Option<Integrand<N>>
where
    S: ImplicitSystem<N>,
    Const<N>: DimMin<Const<N>, Output = Const<N>>,
{
    let hg = h * tab.gamma;
    let tol_inv = sys.scale().map(|s| 1.0 / (s * opts.newton_tol));
    let mut lu = newton::iteration_matrix(sys, &z.k, &z.y, input, hg, stats);
    let mut ks = [SVector::<f64, N>::zeros(); 3];
    let mut k = z.k;
    let mut y_stage = z.y;
    for i in 0..tab.stages {
        let mut base = z.y;
        for (j, kj) in ks.iter().enumerate().take(i) {
            base += kj * (h * tab.a[i][j]);
        }
        let stage = newton::Stage {
            base: &base,
            hg,
            tol_inv: &tol_inv,
        };
        stage.solve(sys, &mut k, &mut lu, input, opts.max_newton, stats)?;
        y_stage = base + k * hg;
        ks[i] = k;
    }
    // Stiffly accurate: y_{n+1} is the last stage value.
    Some(Integrand { y: y_stage, k })
}
