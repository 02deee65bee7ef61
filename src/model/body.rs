//! Rigid body as a single inverted pendulum about the ankle (eq. 4.4).
//!
//! With L = com_ratio · stature − e the distance from ankle to centre of mass, one leg carries
//! I_a = ½(m L² + I_zz) and ḡ = ½ m g L (the ½ is `leg_share`: two legs share the body).
//! The toppling torque is ḡ sin θ.

use crate::params::BodyParams;

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Body {
    /// I_a (kg m²).
    pub inertia: f64,
    /// ḡ (N m).
    pub gbar: f64,
    /// L, ankle to centre of mass (m).
    pub com_distance: f64,
}

impl Body {
    pub fn new(p: &BodyParams) -> Self {
        let l = p.com_ratio * p.stature - p.foot_height;
        Body {
            inertia: p.leg_share * (p.mass * l * l + p.inertia_zz),
            gbar: p.leg_share * p.mass * p.gravity * l,
            com_distance: l,
        }
    }

    /// Toppling torque ḡ sin θ (N m).
    pub fn toppling_torque(&self, theta: f64) -> f64 {
        self.gbar * theta.sin()
    }
}
