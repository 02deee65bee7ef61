//! The problem the solvers integrate: an implicit system F(ẏ, y; input) = 0 with N states, the
//! input held constant over a step. The solvers know nothing else about it (diffsol's equations
//! trait plays the same part); `crate::model::Model` is one implementation, the Prothero–Robinson
//! problem of the solver tests another.

use nalgebra::{SMatrix, SVector};

/// The residual and its Jacobians with respect to ẏ (F_K) and y (F_y) at one (ẏ, y).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Jacobian<const N: usize> {
    pub f: SVector<f64, N>,
    pub f_k: SMatrix<f64, N, N>,
    pub f_y: SMatrix<f64, N, N>,
}

/// Integration state carried between steps: y and the last stage derivative K = ẏ (the next
/// Newton iteration's start, and the rates a linearly implicit method starts from).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Integrand<const N: usize> {
    pub y: SVector<f64, N>,
    pub k: SVector<f64, N>,
}

/// An implicit system F(ẏ, y; input) = 0.
pub trait ImplicitSystem<const N: usize> {
    /// What is held constant over a step besides the state (an excitation, a disturbance).
    type Input;

    /// F(k, y; input).
    fn residual(
        &self,
        k: &SVector<f64, N>,
        y: &SVector<f64, N>,
        input: &Self::Input,
    ) -> SVector<f64, N>;

    /// F and its Jacobians F_K and F_y at (k, y).
    fn jacobian(
        &self,
        k: &SVector<f64, N>,
        y: &SVector<f64, N>,
        input: &Self::Input,
    ) -> Jacobian<N>;

    /// Move k so that the rows of F that are linear in ẏ hold exactly, and zero those rows of
    /// `f` = F(k, y) (default: nothing; a linearly implicit method then starts from k as given).
    fn consistent_rates(&self, _k: &mut SVector<f64, N>, _f: &mut SVector<f64, N>) {}

    /// The scale of each component: Newton's tolerance and the local error are measured in
    /// units of it.
    fn scale(&self) -> SVector<f64, N>;

    /// Project `z` onto the admissible set; returns whether anything moved (default: nothing
    /// does).
    fn project(&self, _z: &mut Integrand<N>) -> bool {
        false
    }

    /// The integration state that starts at y: with `consistent`, rates consistent with F
    /// (what a linearly implicit method needs); without, Newton's starting guess.
    fn start(&self, y: SVector<f64, N>, consistent: bool) -> Integrand<N>;
}
