//! A group of up to four envs stepped together on the lanes (`BatchConfig::lanes`): each env's
//! reset, excitation, reward and observation as in `Env::step`, the model's advance of the envs
//! whose subject has a lane form (`model::ModelLanes`) on the lanes (`solve::advance_lanes`),
//! and the others' on the scalar path. An env that resets this step, an env on the scalar path
//! and the padding of a last, partial group are masked lanes. Each env's result depends on its
//! own subject, state and action only, not on the group it is in.

use nalgebra::SVector;

use crate::env::{BatchConfig, Env, Subject};
use crate::lanes::{F64x4, LANES};
use crate::model::{Model, ModelLanes, ModelSize};
use crate::solve::Lane;

/// Whether a batch of `cfg` steps on the lanes: `cfg.lanes` and an SDIRK method.
pub fn steps_on_lanes(cfg: &BatchConfig) -> bool {
    cfg.lanes && cfg.integrator.method.tableau().is_some()
}

/// Step `envs` (at most [`LANES`]) with their rows of `actions`, as `Env::step` does each.
pub(super) fn step_group<const M: usize, const N: usize>(
    cfg: &BatchConfig,
    base: &Subject<M, N>,
    envs: &mut [Env<M, N>],
    actions: &[f64],
) where
    Model<M, N>: ModelSize<M, N>,
{
    let mut us: [Option<[f64; M]>; LANES] = [None; LANES];
    let mut failures = [0u64; LANES];
    let mut on_lanes = [false; LANES];
    for (j, env) in envs.iter_mut().enumerate() {
        us[j] = env.step_begin(cfg, base, &actions[j * M..(j + 1) * M]);
        failures[j] = env.failures();
        on_lanes[j] = us[j].is_some() && ModelLanes::supports(&env.subject.model);
    }
    if let Some(first) = on_lanes.iter().position(|&b| b) {
        let pick = |j: usize| if on_lanes[j] { j } else { first };
        let model = ModelLanes::new(std::array::from_fn(|j| &envs[pick(j)].subject.model))
            .expect("the lanes' subjects have lane forms");
        let u = SVector::<F64x4, M>::from_fn(|i, _| {
            F64x4(std::array::from_fn(|j| {
                us[pick(j)].expect("an excitation")[i]
            }))
        });
        let td = F64x4(std::array::from_fn(|j| envs[pick(j)].plant.dist.value));
        let mut lanes: [Option<Lane<'_, Model<M, N>, N>>; LANES] = [None, None, None, None];
        for (j, env) in envs.iter_mut().enumerate() {
            if on_lanes[j] {
                let (sys, z, td, stats) = env.physics();
                let u = SVector::from(us[j].expect("an excitation"));
                lanes[j] = Some(Lane {
                    sys,
                    input: (u, td),
                    z,
                    stats,
                });
            }
        }
        Model::<M, N>::advance_lanes(&model, &(u, td), &mut lanes, cfg.dt, &cfg.integrator);
    }
    for (j, env) in envs.iter_mut().enumerate() {
        let Some(u) = us[j] else { continue };
        if !on_lanes[j] {
            let (model, z, td, stats) = env.physics();
            let uv = SVector::from(u);
            model.advance(z, &uv, td, cfg.dt, &cfg.integrator, stats);
        }
        env.finish_after_physics(cfg, base, u, failures[j]);
    }
}
