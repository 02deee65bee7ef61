//! A batch of N environments stepped in parallel on a rayon pool.
//!
//! Per-env state is held field by field (struct of arrays): states, models, generators, delay
//! lines and outputs each in their own vector. Each env draws from its own ChaCha8 stream seeded
//! from `seed + index`, so results are identical whatever the thread count or the batch size, and
//! a batch of one seeded with `seed + i` reproduces slot i of a larger batch.
//!
//! The pool is rebuilt when the process id changes, so a batch inherited through `fork` (SB3's
//! SubprocVecEnv, multiprocessing) never waits on the parent's dead worker threads.

use nalgebra::SVector;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

use crate::control::DelayLine;
use crate::control::{standard_normal, Disturbance, DEFAULT_STD, DEFAULT_TAU};
use crate::env::{EndReason, Reward, Task, PUSH_MAX_THETA, PUSH_OMEGA, START_THETA_STD};
use crate::error::ModelError;
use crate::model::Equilibrium;
use crate::model::ModelConfig;
use crate::model::{act, fiber, Model, ModelSize, OMEGA, THETA};
use crate::solve::{Integrand, IntegratorOptions, StepStats};

/// Largest observation length (6 states + target).
pub const MAX_OBS: usize = 7;

// Defaults of the batch's settings (the `Batch` keywords; `swaygym._core.batch_defaults()`). The
// Python envs repeat them in their documented signatures, and a test holds those to these.

/// Default control step (s): 0.01, 100 Hz, one integrator step of the default
/// `IntegratorOptions::max_step` per control step.
pub const DEFAULT_DT: f64 = 0.01;
/// Default episode length (control steps): 1000, 10 s at the default `dt`.
pub const DEFAULT_MAX_STEPS: u32 = 1000;
/// Default observation delay (s): 0, the full state at once (the thesis's feedback delay, 0.058 s,
/// §7.2.4, is an option).
pub const DEFAULT_OBS_DELAY: f64 = 0.0;
/// Default sensor-noise std of every observation component (SI units): 0, noiseless.
pub const DEFAULT_OBS_NOISE: f64 = 0.0;
/// Default stationary std of the disturbance torque (N m): 0.64 (§7.2.4, `disturbance::DEFAULT_STD`).
pub const DEFAULT_DISTURBANCE_STD: f64 = DEFAULT_STD;
/// Default action mapping: `false`, actions are the excitations in [0, 1].
pub const DEFAULT_SYMMETRIC: bool = false;
/// Default autoreset mode: Gymnasium's default, next step.
pub const DEFAULT_AUTORESET: Autoreset = Autoreset::NextStep;

/// Observation bounds per kind of component (SI units). Observations are clipped into them; the
/// state itself is not.
pub const OBS_THETA: (f64, f64) = (-0.5, 0.5);
pub const OBS_OMEGA: (f64, f64) = (-10.0, 10.0);
pub const OBS_FIBER: (f64, f64) = (0.0, 0.25);
pub const OBS_ACT: (f64, f64) = (0.0, 1.0);

/// What happens after an episode ends (Gymnasium's autoreset modes).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Autoreset {
    NextStep,
    SameStep,
    Disabled,
}

impl Autoreset {
    pub fn by_name(name: &str) -> Result<Self, ModelError> {
        match name {
            "next_step" | "NextStep" => Ok(Autoreset::NextStep),
            "same_step" | "SameStep" => Ok(Autoreset::SameStep),
            "disabled" | "Disabled" => Ok(Autoreset::Disabled),
            _ => Err(ModelError::Parameter(format!(
                "autoreset = {name:?} is not one of \"next_step\", \"same_step\", \"disabled\""
            ))),
        }
    }
    pub fn name(&self) -> &'static str {
        match self {
            Autoreset::NextStep => "next_step",
            Autoreset::SameStep => "same_step",
            Autoreset::Disabled => "disabled",
        }
    }
}

/// A per-env parameter range sampled at each reset: a `Model` keyword, or `obs_delay` (s) or
/// `disturbance_std` (N m).
#[derive(Debug, Clone, PartialEq)]
pub struct Range {
    pub name: String,
    pub low: f64,
    pub high: f64,
}

/// Default ranges for "virtual subjects": min and max over the thesis's anatomical survey
/// (App. C, the anatomical survey), ε_0 over 2-9% (§5.1.4, Zajac 1989), and the body
/// over Robinovitch et al. (2002)'s subjects (54-106 kg, 1.51-1.97 m). The SOL's l_t0 is not
/// sampled: the §4.3.1.5 tuning solves it for each subject.
pub fn default_ranges() -> Vec<Range> {
    let deg = std::f64::consts::PI / 180.0;
    [
        ("mass", 54.0, 106.0),
        ("stature", 1.51, 1.97),
        ("mg_lm0", 0.032, 0.062),
        ("mg_alpha0", 6.5 * deg, 25.0 * deg),
        ("mg_fm0", 1115.0, 2372.0),
        ("mg_lt0", 0.401, 0.447),
        ("sol_lm0", 0.019, 0.049),
        ("sol_alpha0", 19.0 * deg, 34.0 * deg),
        ("sol_fm0", 2830.0, 4235.0),
        ("mg_eps0", 0.02, 0.09),
        ("sol_eps0", 0.02, 0.09),
    ]
    .iter()
    .map(|&(n, lo, hi)| Range {
        name: n.to_string(),
        low: lo,
        high: hi,
    })
    .collect()
}

/// Everything a batch is built from.
#[derive(Debug, Clone)]
pub struct BatchConfig {
    pub task: Task,
    pub num_envs: usize,
    /// Size of the rayon pool (batches below [`SERIAL_BELOW`] envs step serially).
    pub num_threads: usize,
    /// Control step (s). Default [`DEFAULT_DT`].
    pub dt: f64,
    /// Episode length in control steps before truncation. Default [`DEFAULT_MAX_STEPS`].
    pub max_steps: u32,
    /// Observation delay (s); the thesis's feedback delay is 0.058. Default [`DEFAULT_OBS_DELAY`].
    pub obs_delay: f64,
    /// Sensor-noise standard deviation per observation component (SI units). Default
    /// [`DEFAULT_OBS_NOISE`] for each.
    pub obs_noise: Vec<f64>,
    /// Stationary std of the disturbance torque (N m). Default [`DEFAULT_DISTURBANCE_STD`].
    pub disturbance_std: f64,
    /// Actions in [−1, 1] mapped onto [0, 1]. Default [`DEFAULT_SYMMETRIC`].
    pub symmetric: bool,
    /// Default [`DEFAULT_AUTORESET`].
    pub autoreset: Autoreset,
    /// Parameters sampled per env at each reset (empty, the default: every env is the base
    /// subject).
    pub randomize: Vec<Range>,
    /// The base subject (default: the task variant's default parameters).
    pub model: ModelConfig,
    /// Default `IntegratorOptions::default()`.
    pub integrator: IntegratorOptions,
}

impl BatchConfig {
    /// `num_envs` envs of `task` on one thread with every other setting at its default.
    pub fn new(task: Task, num_envs: usize) -> Self {
        BatchConfig {
            task,
            num_envs,
            num_threads: 1,
            dt: DEFAULT_DT,
            max_steps: DEFAULT_MAX_STEPS,
            obs_delay: DEFAULT_OBS_DELAY,
            obs_noise: vec![DEFAULT_OBS_NOISE; task.obs_names().len()],
            disturbance_std: DEFAULT_DISTURBANCE_STD,
            symmetric: DEFAULT_SYMMETRIC,
            autoreset: DEFAULT_AUTORESET,
            randomize: Vec::new(),
            model: ModelConfig::new(task.variant()),
            integrator: IntegratorOptions::default(),
        }
    }
}

/// One env's current episode, as `info` reports it.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Episode {
    /// Control steps taken.
    pub steps: u32,
    /// Integrator steps that failed to converge even at the smallest split; the state was held
    /// through each (`StepStats::failures`, counted for this episode only).
    pub integrator_failures: u64,
    /// Whether the subject is the base one because [`SUBJECT_TRIES`] draws of the randomised
    /// parameters all failed to give a subject whose task equilibria exist.
    pub subject_fallback: bool,
}

/// Quantities reported in `info` for one env.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EnvInfo<const M: usize> {
    pub ankle_torque: f64,
    pub toppling_torque: f64,
    pub disturbance: f64,
    pub tendon_force: [f64; M],
    pub moment_arm: [f64; M],
    pub tendon_length: [f64; M],
    pub excitation: [f64; M],
    pub theta_ref: f64,
    pub reward: Reward,
    pub episode: Episode,
    pub end_reason: EndReason,
}

impl<const M: usize> Default for EnvInfo<M> {
    fn default() -> Self {
        EnvInfo {
            ankle_torque: 0.0,
            toppling_torque: 0.0,
            disturbance: 0.0,
            tendon_force: [0.0; M],
            moment_arm: [0.0; M],
            tendon_length: [0.0; M],
            excitation: [0.0; M],
            theta_ref: 0.0,
            reward: Reward::default(),
            episode: Episode::default(),
            end_reason: EndReason::Running,
        }
    }
}

/// One env's outputs of the last call.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct EnvOut<const M: usize> {
    pub obs: [f32; MAX_OBS],
    pub reward: f64,
    pub terminated: bool,
    pub truncated: bool,
    pub info: EnvInfo<M>,
    /// Same-step autoreset: whether the episode ended in this step, with its last obs and info.
    pub ended: bool,
    pub final_obs: [f32; MAX_OBS],
    pub final_info: EnvInfo<M>,
}

/// One subject: its model and the equilibria its task uses.
#[derive(Debug, Clone)]
pub struct Subject<const M: usize, const N: usize> {
    pub model: Model<M, N>,
    pub config: ModelConfig,
    pub reference: Equilibrium<M, N>,
    pub start: Equilibrium<M, N>,
    pub obs_delay: f64,
    pub disturbance_std: f64,
}

/// Batches smaller than this step on the calling thread whatever `num_threads` says.
pub const SERIAL_BELOW: usize = 64;

/// Tries per reset to draw a subject whose task equilibria exist, before using the base subject
/// (and flagging it in [`Episode::subject_fallback`]).
pub const SUBJECT_TRIES: usize = 32;

/// The batch: N envs of one task with M muscles and N states.
pub struct Batch<const M: usize, const N: usize> {
    pub cfg: BatchConfig,
    base: Subject<M, N>,
    pub subjects: Vec<Subject<M, N>>,
    pub z: Vec<Integrand<N>>,
    pub dist: Vec<Disturbance>,
    pub rng: Vec<ChaCha8Rng>,
    /// Sensor-noise streams, separate from `rng` so that noise never changes the dynamics.
    pub noise_rng: Vec<ChaCha8Rng>,
    /// Whether `seed` has been called (an unseeded first reset draws a seed from the OS).
    pub seeded: bool,
    pub obs_line: Vec<DelayLine<N>>,
    pub episode: Vec<Episode>,
    pub needs_reset: Vec<bool>,
    pub out: Vec<EnvOut<M>>,
    pub stats: Vec<StepStats>,
    pool: Option<(u32, rayon::ThreadPool)>,
}

impl<const M: usize, const N: usize> Batch<M, N>
where
    Model<M, N>: ModelSize<M, N>,
{
    pub fn obs_dim(&self) -> usize {
        N + usize::from(self.cfg.task.observes_target())
    }

    /// Names of the observation components, in order (the task's).
    pub fn obs_names(&self) -> Vec<String> {
        self.cfg.task.obs_names()
    }

    /// Observation bounds, in order.
    pub fn obs_bounds(&self) -> (Vec<f64>, Vec<f64>) {
        let mut lo = vec![OBS_THETA.0, OBS_OMEGA.0];
        let mut hi = vec![OBS_THETA.1, OBS_OMEGA.1];
        for _ in 0..M {
            lo.push(OBS_FIBER.0);
            hi.push(OBS_FIBER.1);
        }
        for _ in 0..M {
            lo.push(OBS_ACT.0);
            hi.push(OBS_ACT.1);
        }
        if self.cfg.task.observes_target() {
            lo.push(OBS_THETA.0);
            hi.push(OBS_THETA.1);
        }
        (lo, hi)
    }

    fn make_subject(
        cfg: &BatchConfig,
        config: ModelConfig,
        obs_delay: f64,
        dstd: f64,
    ) -> Result<Subject<M, N>, ModelError> {
        let model = Model::<M, N>::build(&config)?;
        let reference = model.equilibrium_at(cfg.task.reference_activation())?;
        let start = model.equilibrium_at(cfg.task.start_activation())?;
        Ok(Subject {
            model,
            config,
            reference,
            start,
            obs_delay,
            disturbance_std: dstd,
        })
    }

    pub fn new(cfg: BatchConfig) -> Result<Self, ModelError> {
        if cfg.num_envs == 0 {
            return Err(ModelError::Parameter(
                "num_envs = 0: a batch needs at least one env".into(),
            ));
        }
        for (name, v) in [
            ("dt", cfg.dt),
            ("obs_delay", cfg.obs_delay),
            ("disturbance_std", cfg.disturbance_std),
        ] {
            if !v.is_finite() || v < 0.0 || (name == "dt" && v == 0.0) {
                return Err(ModelError::Parameter(format!(
                    "{name} = {v} must be finite and {}",
                    if name == "dt" { "> 0" } else { ">= 0" }
                )));
            }
        }
        if cfg.max_steps == 0 {
            return Err(ModelError::Parameter("max_steps = 0 must be >= 1".into()));
        }
        for r in &cfg.randomize {
            if !(r.low.is_finite() && r.high.is_finite() && r.low <= r.high) {
                return Err(ModelError::Parameter(format!(
                    "randomize[{:?}] = ({}, {}) must be finite with low <= high",
                    r.name, r.low, r.high
                )));
            }
            // Check the name and both ends now, so a bad range fails at construction.
            for v in [r.low, r.high] {
                if r.name != "obs_delay" && r.name != "disturbance_std" {
                    cfg.model.clone().set(&r.name, v)?;
                } else if v < 0.0 {
                    return Err(ModelError::Parameter(format!(
                        "randomize[{:?}]: {v} must be >= 0",
                        r.name
                    )));
                }
            }
        }
        let base = Self::make_subject(&cfg, cfg.model.clone(), cfg.obs_delay, cfg.disturbance_std)?;
        let n = cfg.num_envs;
        let batch = Batch {
            subjects: vec![base.clone(); n],
            z: vec![base.model.integrand(base.reference.state, &cfg.integrator); n],
            dist: vec![
                Disturbance {
                    std: cfg.disturbance_std,
                    tau: DEFAULT_TAU,
                    value: 0.0
                };
                n
            ],
            rng: (0..n).map(|i| env_stream(i as u64, 0)).collect(),
            noise_rng: (0..n).map(|i| env_stream(i as u64, 1)).collect(),
            seeded: false,
            obs_line: vec![DelayLine::new(cfg.obs_delay, cfg.dt, base.reference.state); n],
            episode: vec![Episode::default(); n],
            needs_reset: vec![true; n],
            out: vec![EnvOut::default(); n],
            stats: vec![StepStats::default(); n],
            base,
            pool: None,
            cfg,
        };
        if batch.obs_dim() != batch.cfg.obs_noise.len() {
            return Err(ModelError::Parameter(format!(
                "obs_noise has {} components, expected {} (one per observation) or a scalar",
                batch.cfg.obs_noise.len(),
                batch.obs_dim()
            )));
        }
        if let Some(v) = batch
            .cfg
            .obs_noise
            .iter()
            .find(|v| !(v.is_finite() && **v >= 0.0))
        {
            return Err(ModelError::Parameter(format!(
                "obs_noise component {v} must be finite and >= 0"
            )));
        }
        Ok(batch)
    }

    /// Seed env i's stream from `seed + i` (Gymnasium's and envpool's convention).
    pub fn seed(&mut self, seed: u64) {
        self.seed_where(seed, None);
    }

    /// Seed only the envs where `mask` is set (all when `None`).
    pub fn seed_where(&mut self, seed: u64, mask: Option<&[bool]>) {
        for i in 0..self.cfg.num_envs {
            if mask.is_none_or(|m| m[i]) {
                let s = seed.wrapping_add(i as u64);
                self.rng[i] = env_stream(s, 0);
                self.noise_rng[i] = env_stream(s, 1);
            }
        }
        self.seeded = true;
    }

    /// Seed from the OS unless seeded before (Gymnasium's unseeded first reset).
    pub fn ensure_seeded(&mut self) {
        if !self.seeded {
            self.seed(entropy_seed());
        }
    }

    /// Reset the envs where `mask` is set (all when `None`); other envs keep their outputs.
    ///
    /// With `seed`, env i's streams are first reseeded from `seed + i` (masked envs only);
    /// without, they go on (an unseeded batch draws a seed from the OS first). `fixed` gives
    /// this episode's parameters (drawn on top of when randomising) instead of the base subject's.
    /// Everything is checked before anything changes: on an error (a mask of the wrong length, a
    /// `fixed` subject whose tuning or task equilibria do not solve) the batch is as it was.
    pub fn reset(
        &mut self,
        mask: Option<&[bool]>,
        seed: Option<u64>,
        fixed: Option<&ModelConfig>,
    ) -> Result<(), ModelError> {
        let n = self.cfg.num_envs;
        if let Some(m) = mask.filter(|m| m.len() != n) {
            return Err(ModelError::Input(format!(
                "mask has length {}, expected {n}",
                m.len()
            )));
        }
        let cfg = self.cfg.clone();
        let base = match fixed {
            Some(c) => Self::make_subject(&cfg, c.clone(), cfg.obs_delay, cfg.disturbance_std)?,
            None => self.base.clone(),
        };
        match seed {
            Some(s) => self.seed_where(s, mask),
            None => self.ensure_seeded(),
        }
        for i in 0..n {
            if mask.is_some_and(|m| !m[i]) {
                continue;
            }
            let mut env = EnvView::new(self, i);
            env.reset(&cfg, &base);
            let o = &mut self.out[i];
            o.reward = 0.0;
            o.terminated = false;
            o.truncated = false;
            o.ended = false;
        }
        Ok(())
    }

    /// Test hook: overwrite env `index`'s true state with `y`, unchecked (NaN allowed), leaving its
    /// observation history, outputs and episode as they are. It exists to put an env where no
    /// episode would go (a non-finite state, say) and watch the next step; nothing else calls it.
    #[doc(hidden)]
    pub fn set_state_for_test(&mut self, index: usize, y: SVector<f64, N>) {
        self.z[index] = self.subjects[index]
            .model
            .integrand(y, &self.cfg.integrator);
    }

    /// Step every env with its row of `actions` (n × M, already checked finite).
    pub fn step(&mut self, actions: &[f64]) {
        // The pool is rebuilt when the process id changed (after a fork). Below
        // `SERIAL_BELOW` envs a pool costs more in dispatch than it saves.
        let parallel = self.cfg.num_threads > 1 && self.cfg.num_envs >= SERIAL_BELOW;
        if parallel && self.pool.as_ref().map(|(p, _)| *p) != Some(std::process::id()) {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(self.cfg.num_threads)
                .build()
                .expect("rayon pool");
            self.pool = Some((std::process::id(), pool));
        }
        // Disjoint borrows of the fields: nothing is cloned or allocated per step.
        let (cfg, base) = (&self.cfg, &self.base);
        let work = |(
            ((((((subject, z), dist), (rng, noise)), line), episode), needs),
            (out, (stats, u)),
        ): EnvTuple<'_, M, N>| {
            let mut env = EnvView {
                subject,
                z,
                dist,
                rng,
                noise,
                line,
                episode,
                needs_reset: needs,
                out,
                stats,
            };
            env.step(cfg, base, u);
        };
        let subjects = &mut self.subjects;
        let iter_parts = (
            &mut self.z,
            &mut self.dist,
            &mut self.rng,
            &mut self.noise_rng,
            &mut self.obs_line,
            &mut self.episode,
            &mut self.needs_reset,
            &mut self.out,
            &mut self.stats,
        );
        let (z, dist, rng, noise, line, episode, needs, out, stats) = iter_parts;
        let pool = if parallel {
            self.pool.as_ref().map(|(_, p)| p)
        } else {
            None
        };
        // Enough envs per task to amortise scheduling, few enough tasks to balance the threads.
        let min_len = (self.cfg.num_envs / (4 * self.cfg.num_threads.max(1))).max(16);
        match pool {
            Some(pool) => pool.install(|| {
                subjects
                    .par_iter_mut()
                    .zip(z.par_iter_mut())
                    .zip(dist.par_iter_mut())
                    .zip(rng.par_iter_mut().zip(noise.par_iter_mut()))
                    .zip(line.par_iter_mut())
                    .zip(episode.par_iter_mut())
                    .zip(needs.par_iter_mut())
                    .zip(
                        out.par_iter_mut()
                            .zip(stats.par_iter_mut().zip(actions.par_chunks(M))),
                    )
                    .with_min_len(min_len)
                    .for_each(work)
            }),
            None => subjects
                .iter_mut()
                .zip(z.iter_mut())
                .zip(dist.iter_mut())
                .zip(rng.iter_mut().zip(noise.iter_mut()))
                .zip(line.iter_mut())
                .zip(episode.iter_mut())
                .zip(needs.iter_mut())
                .zip(out.iter_mut().zip(stats.iter_mut().zip(actions.chunks(M))))
                .for_each(work),
        }
    }
}

type EnvTuple<'a, const M: usize, const N: usize> = (
    (
        (
            (
                (
                    (
                        (&'a mut Subject<M, N>, &'a mut Integrand<N>),
                        &'a mut Disturbance,
                    ),
                    (&'a mut ChaCha8Rng, &'a mut ChaCha8Rng),
                ),
                &'a mut DelayLine<N>,
            ),
            &'a mut Episode,
        ),
        &'a mut bool,
    ),
    (&'a mut EnvOut<M>, (&'a mut StepStats, &'a [f64])),
);

/// Mutable view of one env's fields.
struct EnvView<'a, const M: usize, const N: usize> {
    subject: &'a mut Subject<M, N>,
    z: &'a mut Integrand<N>,
    dist: &'a mut Disturbance,
    rng: &'a mut ChaCha8Rng,
    noise: &'a mut ChaCha8Rng,
    line: &'a mut DelayLine<N>,
    episode: &'a mut Episode,
    needs_reset: &'a mut bool,
    out: &'a mut EnvOut<M>,
    stats: &'a mut StepStats,
}

impl<'a, const M: usize, const N: usize> EnvView<'a, M, N>
where
    Model<M, N>: ModelSize<M, N>,
{
    fn new(b: &'a mut Batch<M, N>, i: usize) -> Self {
        EnvView {
            subject: &mut b.subjects[i],
            z: &mut b.z[i],
            dist: &mut b.dist[i],
            rng: &mut b.rng[i],
            noise: &mut b.noise_rng[i],
            line: &mut b.obs_line[i],
            episode: &mut b.episode[i],
            needs_reset: &mut b.needs_reset[i],
            out: &mut b.out[i],
            stats: &mut b.stats[i],
        }
    }

    /// Draw a subject (when randomising), the initial state and the disturbance.
    fn reset(&mut self, cfg: &BatchConfig, base: &Subject<M, N>) {
        let fallback;
        (*self.subject, fallback) = if cfg.randomize.is_empty() {
            (base.clone(), false)
        } else {
            self.draw_subject(cfg, base)
        };
        let s = &*self.subject;
        let mut y = s.start.state;
        match cfg.task {
            Task::PushRecovery => {
                let lo = s.reference.state[THETA];
                y[THETA] = lo + (PUSH_MAX_THETA - lo).max(0.0) * self.rng.random::<f64>();
                y[OMEGA] = PUSH_OMEGA.0 + (PUSH_OMEGA.1 - PUSH_OMEGA.0) * self.rng.random::<f64>();
            }
            _ => y[THETA] += START_THETA_STD * standard_normal(self.rng),
        }
        *self.z = s.model.integrand(y, &cfg.integrator);
        *self.dist = Disturbance::stationary(s.disturbance_std, DEFAULT_TAU, self.rng);
        *self.line = DelayLine::new(s.obs_delay, cfg.dt, y);
        *self.episode = Episode {
            subject_fallback: fallback,
            ..Episode::default()
        };
        *self.needs_reset = false;
        self.out.obs = self.observe(cfg);
        self.out.info = self.info(&[0.0; M], Reward::default(), EndReason::Running);
    }

    /// A subject with `cfg.randomize` drawn on top of `base`'s parameters, and whether all
    /// [`SUBJECT_TRIES`] draws failed so that it is `base` itself. Each subject is tuned afresh
    /// (§4.3.1.5) from its own MG parameters, except for what was set: a drawn or fixed
    /// `foot_angle` or `sol_lt0` clears its tuning flag (`ModelConfig::set`) and is kept.
    fn draw_subject(&mut self, cfg: &BatchConfig, base: &Subject<M, N>) -> (Subject<M, N>, bool) {
        for _ in 0..SUBJECT_TRIES {
            let mut c = base.config.clone();
            let (mut delay, mut dstd) = (base.obs_delay, base.disturbance_std);
            let mut ok = true;
            for r in &cfg.randomize {
                let v = r.low + (r.high - r.low) * self.rng.random::<f64>();
                match r.name.as_str() {
                    "obs_delay" => delay = v,
                    "disturbance_std" => dstd = v,
                    name => ok &= c.set(name, v).is_ok(),
                }
            }
            if !ok {
                continue;
            }
            if let Ok(s) = Batch::<M, N>::make_subject(cfg, c, delay, dstd) {
                return (s, false);
            }
        }
        (base.clone(), true)
    }

    /// The (delayed, noisy, clipped) observation.
    fn observe(&mut self, cfg: &BatchConfig) -> [f32; MAX_OBS] {
        let x = self.line.delayed();
        let mut o = [0.0f32; MAX_OBS];
        let dim = N + usize::from(cfg.task.observes_target());
        for j in 0..dim {
            let mut v = if j < N {
                x[j]
            } else {
                self.subject.reference.state[THETA]
            };
            if cfg.obs_noise[j] > 0.0 {
                v += cfg.obs_noise[j] * standard_normal(self.noise);
            }
            let (lo, hi) = bound::<M>(j, N);
            o[j] = (if v.is_finite() { v } else { 0.0 }).clamp(lo, hi) as f32;
        }
        o
    }

    fn info(&self, u: &[f64; M], reward: Reward, end_reason: EndReason) -> EnvInfo<M> {
        let y = &self.z.y;
        let m = &self.subject.model;
        let mut info = EnvInfo::<M> {
            toppling_torque: m.body.toppling_torque(y[THETA]),
            disturbance: self.dist.value,
            excitation: *u,
            theta_ref: self.subject.reference.state[THETA],
            reward,
            episode: *self.episode,
            end_reason,
            ..Default::default()
        };
        for i in 0..M {
            let e = m.units[i].eval(y[THETA], y[fiber::<M>(i)], 0.0, y[act::<M>(i)]);
            info.ankle_torque += e.torque;
            info.tendon_force[i] = e.tendon_force;
            info.moment_arm[i] = e.moment_arm;
            info.tendon_length[i] = e.tendon_length;
        }
        info
    }

    fn step(&mut self, cfg: &BatchConfig, base: &Subject<M, N>, action: &[f64]) {
        if *self.needs_reset {
            self.reset(cfg, base);
            self.out.reward = 0.0;
            self.out.terminated = false;
            self.out.truncated = false;
            self.out.ended = false;
            return;
        }
        let mut u = [0.0; M];
        for i in 0..M {
            let a = if cfg.symmetric {
                0.5 * (action[i] + 1.0)
            } else {
                action[i]
            };
            u[i] = a.clamp(0.0, 1.0);
        }
        let uv = SVector::<f64, M>::from_column_slice(&u);
        let td = self.dist.value;
        let failures = self.stats.failures;
        self.subject
            .model
            .advance(self.z, &uv, td, cfg.dt, &cfg.integrator, self.stats);
        self.episode.integrator_failures += self.stats.failures - failures;
        self.dist.advance(cfg.dt, self.rng);
        self.line.push(self.z.y);
        self.episode.steps += 1;
        let end = EndReason::after_step(self.z.y.as_slice(), self.episode.steps, cfg.max_steps);
        let (fallen, truncated) = (end.terminated(), end.truncated());
        let theta_ref = self.subject.reference.state[THETA];
        let reward = Reward::new(fallen, self.z.y[THETA], theta_ref, &u);
        self.out.reward = reward.total();
        self.out.terminated = fallen;
        self.out.truncated = truncated;
        self.out.obs = self.observe(cfg);
        self.out.info = self.info(&u, reward, end);
        self.out.ended = false;
        if fallen || truncated {
            match cfg.autoreset {
                Autoreset::NextStep => *self.needs_reset = true,
                Autoreset::SameStep => {
                    self.out.final_obs = self.out.obs;
                    self.out.final_info = self.out.info;
                    let keep = (self.out.reward, self.out.terminated, self.out.truncated);
                    self.reset(cfg, base);
                    (self.out.reward, self.out.terminated, self.out.truncated) = keep;
                    self.out.ended = true;
                }
                Autoreset::Disabled => {}
            }
        }
    }
}

/// Bounds of observation component j for a model with N states.
fn bound<const M: usize>(j: usize, n: usize) -> (f64, f64) {
    match j {
        0 => OBS_THETA,
        1 => OBS_OMEGA,
        j if j < 2 + M => OBS_FIBER,
        j if j < n => OBS_ACT,
        _ => OBS_THETA,
    }
}

/// Stream `stream` of the ChaCha8 generator seeded with `seed`: 0 drives the dynamics (initial
/// states, subjects, disturbance), 1 the sensor noise.
pub fn env_stream(seed: u64, stream: u64) -> ChaCha8Rng {
    let mut r = ChaCha8Rng::seed_from_u64(seed);
    r.set_stream(stream);
    r
}

/// Default (unseeded) seed from the OS.
pub fn entropy_seed() -> u64 {
    rand::random::<u64>()
}
