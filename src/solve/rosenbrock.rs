//! One step of a linearly implicit Rosenbrock method (Rodas3) for F(ẏ, y; input) = 0.
//!
//! **Rodas3** (Sandu et al. 1997; Hairer & Wanner II, §IV.7 and §VI.4) treats the stage derivative
//! K = ẏ as the algebraic variable of the index-1 DAE y' = K, 0 = F(K, y) and takes one Rosenbrock
//! step of it: one residual with its Jacobians, one LU of F_K + hγ F_y, four linear solves and
//! two more residuals. The rows of F that are linear in ẏ are first made consistent with the new
//! input (`ImplicitSystem::consistent_rates`), which is exact and free. The embedded order-2
//! solution gives a local error estimate in the system's scale.

use nalgebra::{Const, DimMin, SVector};

use super::options::IntegratorOptions;
use super::stats::StepStats;
use super::system::{ImplicitSystem, Integrand};
use super::tableau::RODAS3;

/// One Rodas3 step of size h from `z`, or `None` when the linear system is singular, the
/// result is not finite, or (with `check_error`) the local error estimate exceeds
/// `opts.local_tol`.
///
/// With z = (y, K) and J = [[0, I], [F_y, F_K]], stage i of H&W's eq. 4.7' splits into
/// U_y = hγ (U_K + b) and (F_K + hγ F_y) U_K = −F(K_i, y_i) − hγ F_y b, where
/// b = K_i + Σ_j (c_ij/h) U_y,j and (K_i, y_i) = (K, y) + Σ_j a_ij (U_K,j, U_y,j).
pub fn try_rosenbrock<S, const N: usize>(
    sys: &S,
    z: &Integrand<N>,
    input: &S::Input,
    h: f64,
    check_error: bool,
    opts: &IntegratorOptions,
    stats: &mut StepStats,
) -> Option<Integrand<N>>
where
    S: ImplicitSystem<N>,
    Const<N>: DimMin<Const<N>, Output = Const<N>>,
{
    let tab = &RODAS3;
    let hg = h * tab.gamma;
    stats.jacobians += 1;
    stats.residuals += 1;
    let mut k0 = z.k;
    let mut r = sys.jacobian(&k0, &z.y, input);
    sys.consistent_rates(&mut k0, &mut r.f);
    let lu = (r.f_k + r.f_y * hg).lu();
    let mut uy = [SVector::<f64, N>::zeros(); 4];
    let mut uk = [SVector::<f64, N>::zeros(); 4];
    let mut f = r.f;
    for i in 0..tab.stages {
        let mut yi = z.y;
        let mut ki = k0;
        let mut b = SVector::<f64, N>::zeros();
        for j in 0..i {
            yi += uy[j] * tab.a[i][j];
            ki += uk[j] * tab.a[i][j];
            b += uy[j] * (tab.c[i][j] / h);
        }
        b += ki;
        if i > 0 && tab.new_f[i] {
            stats.residuals += 1;
            f = sys.residual(&ki, &yi, input);
        }
        let rhs = -(f + r.f_y * (b * hg));
        uk[i] = lu.solve(&rhs)?;
        uy[i] = (uk[i] + b) * hg;
    }
    let mut next = *z;
    next.k = k0;
    let mut err = SVector::<f64, N>::zeros();
    for i in 0..tab.stages {
        next.y += uy[i] * tab.m[i];
        next.k += uk[i] * tab.m[i];
        err += uy[i] * tab.e[i];
    }
    let err = err.component_div(&sys.scale()).amax();
    if (check_error && (err > opts.local_tol || err.is_nan()))
        || !next.y.iter().chain(next.k.iter()).all(|v| v.is_finite())
    {
        return None;
    }
    Some(next)
}
