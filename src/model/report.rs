//! What the time series (`control::Trajectory`) and the env's `info` report at a state: the
//! ankle and toppling torques and each unit's tendon force, moment arm and tendon length.

use nalgebra::SVector;

use crate::model::{act, fiber, Model, THETA};

/// The reported quantities at one state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Report<const M: usize> {
    /// Σ_i f_m0,i f_t,i r_i (N m).
    pub ankle_torque: f64,
    /// ḡ sin θ (N m).
    pub toppling_torque: f64,
    /// Per unit: tendon force (N), moment arm (m), tendon length (m).
    pub tendon_force: [f64; M],
    pub moment_arm: [f64; M],
    pub tendon_length: [f64; M],
}

impl<const M: usize, const N: usize> Model<M, N> {
    /// The reported quantities at state `y` (none depends on the fibre velocity or activation).
    pub fn report(&self, y: &SVector<f64, N>) -> Report<M> {
        let mut r = Report {
            ankle_torque: 0.0,
            toppling_torque: self.body.toppling_torque(y[THETA]),
            tendon_force: [0.0; M],
            moment_arm: [0.0; M],
            tendon_length: [0.0; M],
        };
        for i in 0..M {
            let e = self.units[i].eval(y[THETA], y[fiber::<M>(i)], 0.0, y[act::<M>(i)]);
            r.ankle_torque += e.torque;
            r.tendon_force[i] = e.tendon_force;
            r.moment_arm[i] = e.moment_arm;
            r.tendon_length[i] = e.tendon_length;
        }
        r
    }
}
