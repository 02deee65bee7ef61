//! The implicit methods on offer, by name.

use super::tableau::{sdirk2, sdirk3, Tableau, BACKWARD_EULER, RODAS3};

/// The implicit methods on offer.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Method {
    /// Rodas3, linearly implicit: order 3, L-stable, stiffly accurate; one Jacobian and three
    /// residuals per accepted step.
    Rodas3,
    /// Backward Euler: order 1, L-stable.
    BackwardEuler,
    /// Alexander's 2-stage SDIRK, γ = 1 − 1/√2: order 2, L-stable, stiffly accurate.
    Sdirk2,
    /// Alexander's 3-stage SDIRK, γ ≈ 0.4358665: order 3, L-stable, stiffly accurate.
    Sdirk3,
}

impl Method {
    pub fn by_name(name: &str) -> Option<Self> {
        match name {
            "backward_euler" => Some(Method::BackwardEuler),
            "sdirk2" => Some(Method::Sdirk2),
            "sdirk3" => Some(Method::Sdirk3),
            "rodas3" => Some(Method::Rodas3),
            _ => None,
        }
    }

    /// The name `by_name` takes (the `method` keyword of `Model` and `Batch`).
    pub const fn name(&self) -> &'static str {
        match self {
            Method::BackwardEuler => "backward_euler",
            Method::Sdirk2 => "sdirk2",
            Method::Sdirk3 => "sdirk3",
            Method::Rodas3 => "rodas3",
        }
    }

    /// The classical order of the method.
    pub fn order(&self) -> u32 {
        match self.tableau() {
            Some(t) => t.order,
            None => RODAS3.order,
        }
    }

    /// The SDIRK tableau (`None` for the Rosenbrock method).
    pub fn tableau(&self) -> Option<Tableau> {
        match self {
            Method::Rodas3 => None,
            Method::BackwardEuler => Some(BACKWARD_EULER),
            Method::Sdirk2 => Some(sdirk2()),
            Method::Sdirk3 => Some(sdirk3()),
        }
    }
}
