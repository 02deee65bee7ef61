//! Where an env-step's time goes: the step of a batch on one thread, split into the integrator's
//! residuals, Jacobians, LU factorisations and linear solves, the rest of the integrator, the
//! disturbance's random draws, the delay line, the observation, the reward, the autoresets and
//! the rest of the step, and what reading the info costs (the Python boundary is timed by
//! `baselines.bench`).
//!
//! Each timed control step is run twice from the same envs: once whole, as `Batch::step` runs it
//! on one thread, and once in parts on a copy, each part timed over a chunk of 16 envs (so that,
//! as in the whole step, only the first part meets an env's data outside the caches). The integrator's
//! parts are its work counts (`StepStats`) times the cost of one residual, Jacobian, LU and solve
//! timed at the envs' states after the step; "rest of the integrator" is the integrator's time
//! less those, and "rest of the step" the whole step less every part. Parts timed apart miss the
//! caches and branch history they share in the whole step, so the rests absorb that difference
//! (and can come out slightly negative).

use std::hint::black_box;
use std::time::{Duration, Instant};

use nalgebra::{Const, DimMin, SVector};
use rand::Rng;

use crate::env::{BatchConfig, EndReason, Env, Reward, Subject};
use crate::error::ModelError;
use crate::model::{Model, ModelSize, THETA};
use crate::solve::{ImplicitSystem, StepStats};

/// Which actions the profiled batch gets.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Excitation {
    /// Uniform in [0, 1], drawn anew for every env at every step (`baselines.bench`'s random rows).
    Random,
    /// Each env's reference excitation, at every step.
    Constant,
}

/// The rows of the profile, in order: ns per env-step each, and the work counts per env-step.
/// The parts add up to the whole step, but for the info, which the step does not evaluate
/// (`Env::info` does, when it is read): its row is what reading it costs.
#[derive(Debug, Clone, PartialEq)]
pub struct Profile {
    /// (part, ns per env-step).
    pub rows: Vec<(&'static str, f64)>,
    /// Residuals, Jacobians (= LU factorisations) and linear solves per env-step.
    pub residuals: f64,
    pub jacobians: f64,
}

/// Times of the parts of one control step, summed over envs and steps.
#[derive(Debug, Default, Clone, Copy)]
struct Parts {
    whole: Duration,
    integrator: Duration,
    residual: Duration,
    jacobian: Duration,
    lu: Duration,
    solve: Duration,
    rng: Duration,
    delay: Duration,
    observe: Duration,
    reward: Duration,
    info: Duration,
    reset: Duration,
    work: StepStats,
}

/// Envs whose parts are timed together: few enough that their data stays in the caches from one
/// part to the next, as one env's does through `Env::step`, and enough that the clock's cost
/// (some 20 ns a reading) is small beside a part's.
const CHUNK: usize = 16;

fn timed<T>(acc: &mut Duration, f: impl FnOnce() -> T) -> T {
    let t = Instant::now();
    let out = f();
    *acc += t.elapsed();
    out
}

/// Profile `steps` control steps of a batch of `cfg` (stepped on one thread whatever
/// `cfg.num_threads` says), seeded with `seed`, after `warmup` untimed steps.
pub fn profile<const M: usize, const N: usize>(
    cfg: &BatchConfig,
    excitation: Excitation,
    warmup: usize,
    steps: usize,
    seed: u64,
) -> Result<Profile, ModelError>
where
    Model<M, N>: ModelSize<M, N>,
    Const<N>: DimMin<Const<N>, Output = Const<N>>,
{
    cfg.validate()?;
    let base = Subject::<M, N>::new(
        cfg.task,
        cfg.model.clone(),
        cfg.obs_delay,
        cfg.disturbance_std,
    )?;
    let mut envs: Vec<Env<M, N>> = (0..cfg.num_envs)
        .map(|i| {
            let mut e = Env::new(cfg, &base, i as u64);
            e.seed(seed.wrapping_add(i as u64));
            e.reset(cfg, &base);
            e
        })
        .collect();
    let mut draw = crate::env::env_stream(seed, 7);
    let mut parts = Parts::default();
    for s in 0..warmup + steps {
        let actions: Vec<f64> = envs
            .iter()
            .flat_map(|e| match excitation {
                Excitation::Random => [(); M].map(|_| draw.random::<f64>()),
                Excitation::Constant => e.subject.reference.excitation.into(),
            })
            .collect();
        let mut copy = envs.clone();
        let mut p = Parts::default();
        timed(&mut p.whole, || {
            for (env, u) in envs.iter_mut().zip(actions.chunks(M)) {
                env.step(cfg, &base, u);
            }
        });
        for (envs, actions) in copy.chunks_mut(CHUNK).zip(actions.chunks(CHUNK * M)) {
            step_in_parts(envs, cfg, &base, actions, &mut p);
        }
        if s >= warmup {
            parts.add(&p);
        }
    }
    Ok(parts.rows((steps * cfg.num_envs) as f64))
}

/// One control step of `envs` in parts, as `Env::step` takes it, each part timed over all envs.
fn step_in_parts<const M: usize, const N: usize>(
    envs: &mut [Env<M, N>],
    cfg: &BatchConfig,
    base: &Subject<M, N>,
    actions: &[f64],
    p: &mut Parts,
) where
    Model<M, N>: ModelSize<M, N>,
    Const<N>: DimMin<Const<N>, Output = Const<N>>,
{
    let us: Vec<[f64; M]> = actions
        .chunks(M)
        .map(|a| Env::<M, N>::excitation(a, cfg.symmetric))
        .collect();
    let stepping: Vec<bool> = envs.iter().map(|e| !e.needs_reset).collect();
    timed(&mut p.reset, || {
        for e in envs.iter_mut().filter(|e| e.needs_reset) {
            e.reset(cfg, base);
        }
    });
    let mut work = StepStats::default();
    timed(&mut p.integrator, || {
        for ((e, u), go) in envs.iter_mut().zip(&us).zip(&stepping) {
            if *go {
                let uv = SVector::<f64, M>::from_column_slice(u);
                let (m, td) = (&e.subject.model, e.plant.dist.value);
                m.advance(&mut e.plant.z, &uv, td, cfg.dt, &cfg.integrator, &mut work);
            }
        }
    });
    p.work += &work;
    time_units(envs, &stepping, &us, &work, cfg, p);
    step_outputs(envs, &stepping, &us, cfg, p);
}

/// The cost of each residual, Jacobian, LU and solve at the envs' states, times the work counts.
fn time_units<const M: usize, const N: usize>(
    envs: &[Env<M, N>],
    stepping: &[bool],
    us: &[[f64; M]],
    work: &StepStats,
    cfg: &BatchConfig,
    p: &mut Parts,
) where
    Model<M, N>: ModelSize<M, N>,
    Const<N>: DimMin<Const<N>, Output = Const<N>>,
{
    let live: Vec<(&Env<M, N>, SVector<f64, M>, f64)> = envs
        .iter()
        .zip(us)
        .zip(stepping)
        .filter(|(_, s)| **s)
        .map(|((e, u), _)| (e, SVector::from_column_slice(u), e.plant.dist.value))
        .collect();
    if live.is_empty() {
        return;
    }
    // Any hγ: the cost of forming F_K + hγ F_y and factoring it does not depend on it.
    let hg = 0.5 * cfg.dt;
    let (mut res, mut jac, mut lu, mut sol) = Default::default();
    let jacs: Vec<_> = timed(&mut jac, || {
        live.iter()
            .map(|(e, u, td)| {
                black_box(
                    e.subject
                        .model
                        .jacobian(&e.plant.z.k, &e.plant.z.y, &(*u, *td)),
                )
            })
            .collect()
    });
    timed(&mut res, || {
        for (e, u, td) in &live {
            black_box(ImplicitSystem::residual(
                &e.subject.model,
                &e.plant.z.k,
                &e.plant.z.y,
                &(*u, *td),
            ));
        }
    });
    let lus: Vec<_> = timed(&mut lu, || {
        jacs.iter()
            .map(|j| black_box((j.f_k + j.f_y * hg).lu()))
            .collect()
    });
    timed(&mut sol, || {
        for (l, j) in lus.iter().zip(&jacs) {
            black_box(l.solve(&(-j.f)));
        }
    });
    let n = live.len() as f64;
    let (r, jc) = (work.residuals as f64 / n, work.jacobians as f64 / n);
    p.residual += res.mul_f64(r);
    p.jacobian += jac.mul_f64(jc);
    p.lu += lu.mul_f64(jc);
    p.solve += sol.mul_f64(r);
}

/// The disturbance, the delay line, the observation, the reward and the info of the envs that
/// stepped.
fn step_outputs<const M: usize, const N: usize>(
    envs: &mut [Env<M, N>],
    stepping: &[bool],
    us: &[[f64; M]],
    cfg: &BatchConfig,
    p: &mut Parts,
) where
    Model<M, N>: ModelSize<M, N>,
{
    let go = |i: &usize| stepping[*i];
    let idx: Vec<usize> = (0..envs.len()).filter(go).collect();
    timed(&mut p.rng, || {
        for &i in &idx {
            let e = &mut envs[i];
            e.plant.dist.advance(cfg.dt, &mut e.rng);
        }
    });
    timed(&mut p.delay, || {
        for &i in &idx {
            let e = &mut envs[i];
            e.plant.line.push(e.plant.z.y);
        }
    });
    let rewards: Vec<(Reward, EndReason)> = timed(&mut p.reward, || {
        idx.iter()
            .map(|&i| {
                let e = &envs[i];
                let y = &e.plant.z.y;
                let end = EndReason::after_step(y.as_slice(), e.episode.steps + 1, cfg.max_steps);
                let r = Reward::new(end.terminated(), y[THETA], e.subject.theta_ref(), &us[i]);
                black_box((r, end))
            })
            .collect()
    });
    timed(&mut p.observe, || {
        for &i in &idx {
            black_box(envs[i].observe(cfg));
        }
    });
    timed(&mut p.info, || {
        for (&i, (r, end)) in idx.iter().zip(&rewards) {
            black_box(envs[i].info_at(&us[i], *r, *end));
        }
    });
}

impl Parts {
    fn add(&mut self, o: &Parts) {
        for (a, b) in self.durations_mut().into_iter().zip(o.durations()) {
            *a += b;
        }
        self.work += &o.work;
    }

    fn durations(&self) -> [Duration; 12] {
        [
            self.whole,
            self.integrator,
            self.residual,
            self.jacobian,
            self.lu,
            self.solve,
            self.rng,
            self.delay,
            self.observe,
            self.reward,
            self.info,
            self.reset,
        ]
    }

    fn durations_mut(&mut self) -> [&mut Duration; 12] {
        [
            &mut self.whole,
            &mut self.integrator,
            &mut self.residual,
            &mut self.jacobian,
            &mut self.lu,
            &mut self.solve,
            &mut self.rng,
            &mut self.delay,
            &mut self.observe,
            &mut self.reward,
            &mut self.info,
            &mut self.reset,
        ]
    }

    /// The rows in ns per env-step over `env_steps` env-steps.
    fn rows(&self, env_steps: f64) -> Profile {
        let ns = |d: Duration| d.as_secs_f64() * 1e9 / env_steps;
        let newton = self.residual + self.jacobian + self.lu + self.solve;
        let integrator = ns(self.integrator);
        // The info is not part of the step: it is evaluated when read (`Env::info`).
        let outputs = [self.rng, self.delay, self.observe, self.reward, self.reset];
        let parts = integrator + outputs.iter().map(|d| ns(*d)).sum::<f64>();
        Profile {
            rows: vec![
                ("residuals", ns(self.residual)),
                ("Jacobians", ns(self.jacobian)),
                ("LU factorisations", ns(self.lu)),
                ("linear solves", ns(self.solve)),
                ("rest of the integrator", integrator - ns(newton)),
                ("disturbance (RNG)", ns(self.rng)),
                ("delay line (push)", ns(self.delay)),
                ("observation (delayed read, noise, clip)", ns(self.observe)),
                ("reward and episode end", ns(self.reward)),
                ("info, when read (not in the step)", ns(self.info)),
                ("autoresets", ns(self.reset)),
                ("rest of the step", ns(self.whole) - parts),
                ("whole env-step", ns(self.whole)),
            ],
            residuals: self.work.residuals as f64 / env_steps,
            jacobians: self.work.jacobians as f64 / env_steps,
        }
    }
}
