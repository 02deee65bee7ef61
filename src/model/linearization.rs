//! Linearisation ẋ = A x + B u of the implicit model at any state and excitation (§7.1.2, §7.1.3),
//! from the analytic Jacobians: F_K δẏ + F_y δy + F_u δu = 0 gives A = −F_K⁻¹ F_y, B = −F_K⁻¹ F_u.
//!
//! At an equilibrium this is eqs. 7.3-7.9 (one muscle) and 7.19-7.28 (two muscles), with one
//! difference: the activation row is ∂[(u − a)/τ(a, u)]/∂a = −1/τ at u = a, not D.13's
//! ∂(a/τ)/∂a = (1 + 6a)/(2τ), which drops the (u − a) ∂(1/τ)/∂a term's partner u ∂(1/τ)/∂a.
//! τ switches branch at u = a (eq. 4.15); the caller chooses which one the linearisation takes.

use nalgebra::{Const, DMatrix, DimMin, SMatrix, SVector};

use crate::error::ModelError;
use crate::model::{Model, OMEGA, THETA};
use crate::muscle::Branch;

/// A and B of the linearisation.
pub struct Linearization<const M: usize, const N: usize> {
    pub a: SMatrix<f64, N, N>,
    pub b: SMatrix<f64, N, M>,
}

/// A and B of `model` at state `y` and excitation `u` (no disturbance), on `branch` where u = a
/// (`ModelSize::linearize`).
pub(crate) fn linearize<const M: usize, const N: usize>(
    model: &Model<M, N>,
    y: &SVector<f64, N>,
    u: &SVector<f64, M>,
    branch: Branch,
) -> Result<Linearization<M, N>, ModelError>
where
    Const<N>: DimMin<Const<N>, Output = Const<N>>,
{
    let k = model.derivatives(y, u, 0.0)?;
    let r = model.residual_jacobian(&k, y, u, 0.0, branch);
    let lu = r.f_k.lu();
    let a = lu.solve(&(-r.f_y)).ok_or_else(singular)?;
    let b = lu.solve(&(-r.f_u)).ok_or_else(singular)?;
    Ok(Linearization { a, b })
}

impl<const M: usize, const N: usize> Model<M, N> {
    /// Left-hand side of condition 7.17 at state `y` (N m/rad): ∂(Σ f_m0 f_t r)/∂θ − ḡ cos θ at
    /// fixed fibre lengths and activations, the element F_y[θ̇, θ] of the residual's Jacobian
    /// (row 1 of eq. 5.3 / 5.9 differentiated by θ; the ankle torque opposes gravity, hence the
    /// sign). A static feedback without θ̇ can stabilise an equilibrium only where it is positive
    /// (§7.1.3, Fig. 7.3: it never is for the SOL model).
    pub fn condition_7_17(&self, y: &SVector<f64, N>) -> f64 {
        let zero_k = SVector::<f64, N>::zeros();
        let zero_u = SVector::<f64, M>::zeros();
        let r = self.residual_jacobian(&zero_k, y, &zero_u, 0.0, Branch::Auto);
        r.f_y[(OMEGA, THETA)]
    }
}

fn singular() -> ModelError {
    ModelError::NoSolution(
        "∂F/∂ẏ is singular here (a·f_l = 0 with fiber_damping = 0): the model is a DAE at this \
         state and has no explicit linearisation"
            .into(),
    )
}

/// Rank of the controllability matrix [B, AB, ..., A^{n−1}B] (§7.1.3). Rows and columns are
/// normalised before the SVD, which leaves the rank unchanged but makes the tolerance meaningful
/// for states in different units.
pub fn controllability_rank(a: &DMatrix<f64>, b: &DMatrix<f64>) -> usize {
    let n = a.nrows();
    let m = b.ncols();
    let mut c = DMatrix::<f64>::zeros(n, n * m);
    let mut blk = b.clone();
    for k in 0..n {
        for col in 0..m {
            let v = blk.column(col);
            let nv = v.norm();
            let v = if nv > 0.0 { v / nv } else { v.into_owned() };
            c.set_column(k * m + col, &v);
        }
        blk = a * blk;
    }
    for r in 0..n {
        let nr = c.row(r).norm();
        if nr > 0.0 {
            let row = c.row(r) / nr;
            c.set_row(r, &row);
        }
    }
    let sv = c.singular_values();
    let tol = sv.max() * (n * m * n) as f64 * f64::EPSILON * 1e3;
    sv.iter().filter(|&&s| s > tol).count()
}
