//! Controllers of chapter 7 and the switching law of chapter 6.
//!
//! - Linear state feedback u = u_e − K(x − x_e) (eq. 7.1 with k_f = −K), clipped to [0, 1].
//!   Ablations (no θ̇, no l_m and a, ...) are the same law with columns of K set to zero.
//! - The switching law, eq. 6.1: s = H(k_p(θ − θ_ref − θ_0) + k_d θ̇), H(x) = 1 for x ≥ 0.
//!   θ_0 was fitted (Ch. 6) to sway about each subject's own mean posture, so it is applied
//!   relative to the reference equilibrium θ_ref of the task: the thesis reads θ_0 as "the
//!   equilibrium about which the body sways", and Fig. 7.10 switches about its target (7.08° in
//!   the thesis, a_MG = 0.49; this model's targets are 6.97° for the ForwardSway task and 6.50° in
//!   the analysis CLI, see `task.rs`). Taking θ_0 = −0.0011 rad as an absolute angle would hold
//!   the MG on for any forward lean.
//! - Gated feedback (Fig. 7.2): the MG's linear-feedback excitation is multiplied by s while the SOL
//!   stays continuous.

use nalgebra::{SMatrix, SVector};

use crate::model::{OMEGA, THETA};

/// Parameters of eq. 6.1.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SwitchingLaw {
    /// k_p (1/rad, dimensionless as fitted).
    pub kp: f64,
    /// k_d (s).
    pub kd: f64,
    /// θ_0 (rad), relative to the reference equilibrium.
    pub theta0: f64,
}

impl SwitchingLaw {
    /// Ch. 6's GA fit to Vieira et al. (2012): k_p = 1.264, k_d = 1.57, θ_0 = −0.0011 rad (§6.1.4).
    pub const GA_FIT: SwitchingLaw = SwitchingLaw {
        kp: 1.264,
        kd: 1.57,
        theta0: -0.0011,
    };
    /// Table B.3's parameters: k_p = 0.92, k_d = 0.23 (θ_0 not given there; Ch. 6's is used).
    pub const TABLE_B3: SwitchingLaw = SwitchingLaw {
        kp: 0.92,
        kd: 0.23,
        theta0: -0.0011,
    };

    /// s ∈ {0, 1} at angle θ (rad) and velocity θ̇ (rad/s), about the reference angle θ_ref.
    #[inline]
    pub fn switch(&self, theta: f64, omega: f64, theta_ref: f64) -> f64 {
        if self.kp * (theta - theta_ref - self.theta0) + self.kd * omega >= 0.0 {
            1.0
        } else {
            0.0
        }
    }
}

/// A feedback law from the (possibly delayed) observed state to the excitation.
#[derive(Debug, Clone, PartialEq)]
pub enum Controller<const M: usize, const N: usize> {
    /// Constant excitation (open loop, §7.2.1).
    Constant(SVector<f64, M>),
    /// u = u_e − K(x − x_e), clipped to [0, 1].
    Linear {
        x_e: SVector<f64, N>,
        u_e: SVector<f64, M>,
        k: SMatrix<f64, M, N>,
    },
    /// Linear feedback with muscle `gated`'s excitation multiplied by the switching law (Fig. 7.2).
    Gated {
        x_e: SVector<f64, N>,
        u_e: SVector<f64, M>,
        k: SMatrix<f64, M, N>,
        law: SwitchingLaw,
        gated: usize,
    },
}

impl<const M: usize, const N: usize> Controller<M, N> {
    /// Excitation in [0, 1] and the switch value s (1 when there is no switching law).
    #[inline]
    pub fn excitation(&self, x: &SVector<f64, N>) -> (SVector<f64, M>, f64) {
        match self {
            Controller::Constant(u) => (clip(*u), 1.0),
            Controller::Linear { x_e, u_e, k } => (linear(x_e, u_e, k, x), 1.0),
            Controller::Gated {
                x_e,
                u_e,
                k,
                law,
                gated,
            } => {
                let s = law.switch(x[THETA], x[OMEGA], x_e[THETA]);
                let mut u = linear(x_e, u_e, k, x);
                u[*gated] *= s;
                (u, s)
            }
        }
    }
}

/// u clipped to [0, 1].
#[inline]
fn clip<const M: usize>(u: SVector<f64, M>) -> SVector<f64, M> {
    u.map(|v| v.clamp(0.0, 1.0))
}

/// The linear feedback u = u_e − K(x − x_e) of eq. 7.1, clipped to [0, 1]; the gated law is this
/// with one muscle's excitation switched.
#[inline]
fn linear<const M: usize, const N: usize>(
    x_e: &SVector<f64, N>,
    u_e: &SVector<f64, M>,
    k: &SMatrix<f64, M, N>,
    x: &SVector<f64, N>,
) -> SVector<f64, M> {
    clip(u_e - k * (x - x_e))
}
