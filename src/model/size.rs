//! The two model sizes, M = 1 muscle (N = 4 states) and M = 2 (N = 6), as one sealed trait.
//!
//! What needs the size to be concrete (building from a config, the equilibrium the tasks use, and
//! everything that factorises an N × N matrix: the time step and the linearisation) is a method of
//! [`ModelSize`], implemented for `Model<1, 4>` and `Model<2, 6>` only. Generic code over (M, N)
//! asks for `Model<M, N>: ModelSize<M, N>` and nothing else; N = 2 + 2M also holds at compile time
//! in `Model::new`.

use nalgebra::SVector;

use super::linearization::{self, Linearization};
use crate::error::ModelError;
use crate::lanes::{F64x4, LANES};
use crate::model::ModelLanes;
use crate::model::{Equilibrium, Model, ModelConfig};
use crate::muscle::Branch;
use crate::solve::{self, ImplicitSystem, Integrand, IntegratorOptions, Lane, StepStats};

mod sealed {
    pub trait Sealed {}
    impl Sealed for super::Model<1, 4> {}
    impl Sealed for super::Model<2, 6> {}
}

/// A model of one of the two sizes (sealed: `Model<1, 4>` and `Model<2, 6>`).
pub trait ModelSize<const M: usize, const N: usize>:
    sealed::Sealed + Sized + ImplicitSystem<N, Input = (SVector<f64, M>, f64)>
{
    /// The model of `config` (its variant must have M muscles).
    fn build(config: &ModelConfig) -> Result<Self, ModelError>;

    /// The equilibrium at activation `a` (of the MG for two muscles, with eq. 5.17).
    fn equilibrium_at(&self, a: f64) -> Result<Equilibrium<M, N>, ModelError>;

    /// Advance `z` by `dt` seconds at constant excitation `u` (clipped to [0, 1] by the caller)
    /// and disturbance torque `td` (N m), in ⌈dt / max_step⌉ equal steps (`solve::advance`).
    fn advance(
        &self,
        z: &mut Integrand<N>,
        u: &SVector<f64, M>,
        td: f64,
        dt: f64,
        opts: &IntegratorOptions,
        stats: &mut StepStats,
    );

    /// Advance the `Some` lanes, four models of this size as `model` and their inputs as
    /// `input`, by `dt` seconds (`solve::advance_lanes`).
    fn advance_lanes(
        model: &ModelLanes<M>,
        input: &(SVector<F64x4, M>, F64x4),
        lanes: &mut [Option<Lane<'_, Self, N>>; LANES],
        dt: f64,
        opts: &IntegratorOptions,
    );

    /// A and B of the linearisation at state `y` and excitation `u` (no disturbance), on
    /// `branch` where u = a (§7.1.2-7.1.3).
    fn linearize(
        &self,
        y: &SVector<f64, N>,
        u: &SVector<f64, M>,
        branch: Branch,
    ) -> Result<Linearization<M, N>, ModelError>;
}

/// The arguments of `solve::advance_lanes`, for `pulp::Arch::dispatch`: `with_simd` is compiled
/// once per instruction set and the one the CPU has runs.
struct LaneStep<'a, 'b, const M: usize, const N: usize> {
    model: &'a ModelLanes<M>,
    input: &'a (SVector<F64x4, M>, F64x4),
    lanes: &'a mut [Option<Lane<'b, Model<M, N>, N>>; LANES],
    dt: f64,
    opts: &'a IntegratorOptions,
}

macro_rules! lane_step {
    ($m:literal, $n:literal) => {
        impl pulp::WithSimd for LaneStep<'_, '_, $m, $n> {
            type Output = ();
            #[inline(always)]
            fn with_simd<S: pulp::Simd>(self, _simd: S) {
                solve::advance_lanes(self.model, self.input, self.lanes, self.dt, self.opts)
            }
        }
    };
}

lane_step!(1, 4);
lane_step!(2, 6);

macro_rules! model_size {
    ($m:literal, $n:literal, $build:ident) => {
        impl ModelSize<$m, $n> for Model<$m, $n> {
            fn build(config: &ModelConfig) -> Result<Self, ModelError> {
                config.$build()
            }

            fn equilibrium_at(&self, a: f64) -> Result<Equilibrium<$m, $n>, ModelError> {
                self.equilibrium(a)
            }

            fn advance(
                &self,
                z: &mut Integrand<$n>,
                u: &SVector<f64, $m>,
                td: f64,
                dt: f64,
                opts: &IntegratorOptions,
                stats: &mut StepStats,
            ) {
                solve::advance(self, z, &(*u, td), dt, opts, stats)
            }

            fn advance_lanes(
                model: &ModelLanes<$m>,
                input: &(SVector<F64x4, $m>, F64x4),
                lanes: &mut [Option<Lane<'_, Self, $n>>; LANES],
                dt: f64,
                opts: &IntegratorOptions,
            ) {
                // On AVX2 (x86-64-v3) where the CPU has it, else the build's baseline (SSE2).
                pulp::Arch::new().dispatch(LaneStep {
                    model,
                    input,
                    lanes,
                    dt,
                    opts,
                })
            }

            fn linearize(
                &self,
                y: &SVector<f64, $n>,
                u: &SVector<f64, $m>,
                branch: Branch,
            ) -> Result<Linearization<$m, $n>, ModelError> {
                linearization::linearize(self, y, u, branch)
            }
        }
    };
}

model_size!(1, 4, build_single);
model_size!(2, 6, build_pair);
