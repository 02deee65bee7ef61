//! The integrator's settings, each with its unit and default (as rapier's
//! `integration_parameters.rs` keeps the step settings alone).

use super::method::Method;

/// Integrator settings. Defaults: SDIRK3, 10 ms steps (one per 10 ms control step).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IntegratorOptions {
    pub method: Method,
    /// Largest step h (s). Default 0.01 s: over 5 s of the LQR closed loops θ stays within
    /// 2.1e-4° of Radau at rtol 1e-10 (docs/model.md, accuracy table).
    pub max_step: f64,
    /// Newton tolerance on the scaled stage increment (default 1e-8: θ to 1e-8 rad,
    /// θ̇ to 1e-7 rad/s, l_m to 1e-8 l_m0, a to 1e-8; 1e-9 gives the same accuracy against Radau
    /// at 25% more residual evaluations).
    pub newton_tol: f64,
    /// Newton iterations per stage before the step is split (default 12).
    pub max_newton: usize,
    /// Largest number of recursive halvings of a failing step (default 10).
    pub max_split: u32,
    /// Rosenbrock only: largest accepted local error estimate of a step, in the scaled max norm of
    /// the Newton tolerance (θ in rad, θ̇ in 10 rad/s, l_m in l_m0, a); larger splits the step
    /// (default 1e-5).
    pub local_tol: f64,
}

impl IntegratorOptions {
    /// The defaults, as a constant (the bindings' keyword defaults read it).
    pub const DEFAULT: IntegratorOptions = IntegratorOptions {
        method: Method::Sdirk3,
        max_step: 0.01,
        newton_tol: 1e-8,
        max_newton: 12,
        max_split: 10,
        local_tol: 1e-5,
    };
}

impl Default for IntegratorOptions {
    fn default() -> Self {
        Self::DEFAULT
    }
}
