//! The control step shared by the closed-loop simulation and the RL env (§7.2.4): zero-order
//! hold of the excitation over a control step of length dt, with the disturbance torque held
//! over the step and the observed states read through a delay line.

use nalgebra::SVector;
use rand::Rng;

use crate::control::{DelayLine, Disturbance};
use crate::model::{Model, ModelSize};
use crate::solve::{Integrand, IntegratorOptions, StepStats};

/// What a control loop carries from one control step to the next: the integration state, the
/// disturbance torque and the line of past states that the controller or agent observes.
#[derive(Debug, Clone, PartialEq)]
pub struct Plant<const N: usize> {
    pub z: Integrand<N>,
    pub dist: Disturbance,
    pub line: DelayLine<N>,
}

impl<const N: usize> Plant<N> {
    /// One control step at excitation `u` (in [0, 1]): the model advances `dt` seconds under the
    /// held disturbance torque, the disturbance takes its exact transition over `dt` (drawing
    /// from `rng`), and the new state enters the delay line.
    #[inline]
    pub fn step<const M: usize, R: Rng>(
        &mut self,
        model: &Model<M, N>,
        u: &SVector<f64, M>,
        dt: f64,
        opts: &IntegratorOptions,
        rng: &mut R,
        stats: &mut StepStats,
    ) where
        Model<M, N>: ModelSize<M, N>,
    {
        model.advance(&mut self.z, u, self.dist.value, dt, opts, stats);
        self.finish_step(dt, rng);
    }

    /// The rest of a control step after the model has advanced `dt` (by [`Plant::step`] or by
    /// the lanes): the disturbance's transition and the delay line.
    #[inline]
    pub fn finish_step<R: Rng>(&mut self, dt: f64, rng: &mut R) {
        self.dist.advance(dt, rng);
        self.line.push(self.z.y);
    }
}
