//! Activation dynamics, eqs. 4.15-4.16 (Thelen 2003):
//! ȧ = (u − a)/τ(a, u) with τ = τ_a(0.5 + 1.5a) when u > a and τ = τ_d/(0.5 + 1.5a) otherwise.

use crate::lanes::{if_else, Real};

/// Which branch of eq. 4.15 a linearisation at u = a takes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Branch {
    /// The branch eq. 4.15 selects from the sign of u − a (u > a activates). At u = a exactly this
    /// is the deactivation branch.
    Auto,
    /// τ = τ_a(0.5 + 1.5a), the branch for rising excitation.
    Activation,
    /// τ = τ_d/(0.5 + 1.5a), the branch for falling excitation.
    Deactivation,
}

impl Branch {
    pub fn by_name(name: &str) -> Option<Self> {
        match name {
            "auto" => Some(Branch::Auto),
            "activation" => Some(Branch::Activation),
            "deactivation" => Some(Branch::Deactivation),
            _ => None,
        }
    }
}

/// ȧ and its partial derivatives with respect to a and u.
#[derive(Debug, Clone, Copy)]
pub struct ActivationRate<T = f64> {
    pub rate: T,
    pub d_da: T,
    pub d_du: T,
}

/// eq. 4.16 with τ from eq. 4.15 on the given branch.
#[inline]
pub fn activation_rate(u: f64, a: f64, tau_a: f64, tau_d: f64, branch: Branch) -> ActivationRate {
    let activating = match branch {
        Branch::Auto => u > a,
        Branch::Activation => true,
        Branch::Deactivation => false,
    };
    activation_rate_on(u, a, tau_a, tau_d, activating)
}

/// eq. 4.16 on the activation branch of eq. 4.15 where `activating` is set, the deactivation
/// branch elsewhere.
#[inline(always)]
pub fn activation_rate_on<T: Real>(
    u: T,
    a: T,
    tau_a: T,
    tau_d: T,
    activating: T::Mask,
) -> ActivationRate<T> {
    let m = T::splat(0.5) + T::splat(1.5) * a;
    // g = 1/τ and dg/da.
    let (g, dg) = if_else(
        activating,
        || {
            (
                T::splat(1.0) / (tau_a * m),
                T::splat(-1.5) / (tau_a * m * m),
            )
        },
        || (m / tau_d, T::splat(1.5) / tau_d),
    );
    ActivationRate {
        rate: (u - a) * g,
        d_da: -g + (u - a) * dg,
        d_du: g,
    }
}
