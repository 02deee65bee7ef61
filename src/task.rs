//! The RL tasks: which model, which reference equilibrium, where episodes start, and the reward.
//!
//! | task | muscles | reference | start |
//! |---|---|---|---|
//! | QuietStanding | MG+SOL | a_MG = 0.13 (θ ≈ 1.98°, a_SOL ≈ 0.17: Table B.1) | reference, θ + N(0, 0.2°) |
//! | QuietStandingSoleus | SOL | a_SOL = 0.23 (θ ≈ 2.0°) | reference, θ + N(0, 0.2°) |
//! | ForwardSway | MG+SOL | a_MG = 0.52 (θ ≈ 6.97°, Fig. 7.10's ≈ 7°) | the a_MG = 0.13 equilibrium |
//! | PushRecovery | MG+SOL | a_MG = 0.13 | lean θ ~ U(θ_ref, 5.9°), θ̇ ~ U(−0.05, 0.25) rad/s |
//!
//! The 5.9° bound is the dynamic recovery limit of Robinovitch et al. (2002) (§5.1). Each reference
//! is the equilibrium of the env's own (possibly randomised) subject, so it moves with the subject.
//!
//! Reward per control step, each term returned in `info`:
//! - upright = 1 while the body has not fallen (0 on the step that falls);
//! - sway = −0.5 (1 − exp(−(θ − θ_ref)² / (2°)²)), bounded so standing always pays;
//! - effort = −0.2 · mean_i u_i² over the muscles.
//!
//! So a step costs at most 0.7 and pays at least 0.3 while upright, and a fall forfeits every
//! later step: LQR earns about 0.9 per step, a policy that falls earns little.

use crate::config::Variant;
use crate::error::ModelError;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Task {
    QuietStanding,
    QuietStandingSoleus,
    ForwardSway,
    PushRecovery,
}

/// Reward weights (see the module docs).
pub const W_UPRIGHT: f64 = 1.0;
pub const W_SWAY: f64 = 0.5;
/// Sway scale (rad): 2°.
pub const SWAY_SCALE: f64 = 2.0 * std::f64::consts::PI / 180.0;
pub const W_EFFORT: f64 = 0.2;

/// Standard deviation of the initial lean about the reference (rad): 0.2°.
pub const START_THETA_STD: f64 = 0.2 * std::f64::consts::PI / 180.0;
/// Largest initial lean of PushRecovery (rad): 5.9° (Robinovitch et al. 2002).
pub const PUSH_MAX_THETA: f64 = 5.9 * std::f64::consts::PI / 180.0;
/// Range of the initial angular velocity of PushRecovery (rad/s).
pub const PUSH_OMEGA: (f64, f64) = (-0.05, 0.25);

impl Task {
    pub fn by_name(name: &str) -> Result<Self, ModelError> {
        match name {
            "QuietStanding" => Ok(Task::QuietStanding),
            "QuietStandingSoleus" => Ok(Task::QuietStandingSoleus),
            "ForwardSway" => Ok(Task::ForwardSway),
            "PushRecovery" => Ok(Task::PushRecovery),
            _ => Err(ModelError::Parameter(format!(
                "task = {name:?} is not one of \"QuietStanding\", \"QuietStandingSoleus\", \
                 \"ForwardSway\", \"PushRecovery\""
            ))),
        }
    }

    pub fn name(&self) -> &'static str {
        match self {
            Task::QuietStanding => "QuietStanding",
            Task::QuietStandingSoleus => "QuietStandingSoleus",
            Task::ForwardSway => "ForwardSway",
            Task::PushRecovery => "PushRecovery",
        }
    }

    pub fn variant(&self) -> Variant {
        match self {
            Task::QuietStandingSoleus => Variant::Sol,
            _ => Variant::MgSol,
        }
    }

    /// Activation (of the MG for two muscles) of the reference equilibrium.
    pub fn reference_activation(&self) -> f64 {
        match self {
            Task::QuietStandingSoleus => 0.23,
            Task::ForwardSway => 0.52,
            _ => 0.13,
        }
    }

    /// Activation of the equilibrium episodes start from.
    pub fn start_activation(&self) -> f64 {
        match self {
            Task::ForwardSway => 0.13,
            t => t.reference_activation(),
        }
    }

    /// Whether the observation carries the target angle (it does where the target differs from
    /// the start, so that the task stays Markov when the target is varied).
    pub fn observes_target(&self) -> bool {
        matches!(self, Task::ForwardSway)
    }
}

/// The reward terms of one step.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Reward {
    pub upright: f64,
    pub sway: f64,
    pub effort: f64,
}

impl Reward {
    pub fn new(fallen: bool, theta: f64, theta_ref: f64, u: &[f64]) -> Self {
        let d = (theta - theta_ref) / SWAY_SCALE;
        let mean_sq = u.iter().map(|v| v * v).sum::<f64>() / u.len() as f64;
        Reward {
            upright: if fallen { 0.0 } else { W_UPRIGHT },
            sway: -W_SWAY * (1.0 - (-d * d).exp()),
            effort: -W_EFFORT * mean_sq,
        }
    }

    pub fn total(&self) -> f64 {
        self.upright + self.sway + self.effort
    }
}
