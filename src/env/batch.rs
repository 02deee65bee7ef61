//! A batch of environments ([`Env`]) stepped in parallel on a rayon pool.
//!
//! Each env draws from its own ChaCha8 streams seeded from `seed + index`, so results are
//! identical whatever the thread count or the batch size, and a batch of one seeded with
//! `seed + i` reproduces slot i of a larger batch.
//!
//! The pool is rebuilt when the process id changes, so a batch inherited through `fork` (SB3's
//! SubprocVecEnv, multiprocessing) never waits on the parent's dead worker threads.

use nalgebra::SVector;
use rayon::prelude::*;

use crate::control::DEFAULT_STD;
use crate::env::lanes::step_group;
use crate::env::steps_on_lanes;
use crate::env::{
    check_ranges, obs_table, sensory_table, Env, EnvInfo, ObsComponent, Observation, Range,
    Subject, Task, DEFAULT_RECOVERABLE_STARTS,
};
use crate::error::ModelError;
use crate::lanes::LANES;
use crate::model::{Model, ModelConfig, ModelSize};
use crate::solve::{IntegratorOptions, StepStats};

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
/// Default `lanes`: `false`, every env steps on the scalar path (the reference).
pub const DEFAULT_LANES: bool = false;
/// Default autoreset mode: Gymnasium's default, next step.
pub const DEFAULT_AUTORESET: Autoreset = Autoreset::NextStep;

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
    /// Draw each start again until full excitation, without disturbance, stops its forward fall
    /// (`env::full_excitation_stops`; PushRecovery-v1). Default [`DEFAULT_RECOVERABLE_STARTS`].
    pub recoverable_starts: bool,
    /// The base subject (default: the task variant's default parameters).
    pub model: ModelConfig,
    /// Default `IntegratorOptions::default()`.
    pub integrator: IntegratorOptions,
    /// The observation model (`env::sensing`). Default [`Observation::State`].
    pub observation: Observation,
    /// Step the envs four at a time on SIMD lanes (`env::lanes`, `solve::advance_lanes`; SDIRK
    /// methods and the asymmetric Gaussian force-length curve, others step on the scalar path).
    /// A lane step agrees with the scalar one to about 1e-15 relative, not bit for bit (the lanes'
    /// `exp` and `sin_cos` are not libm's). Default [`DEFAULT_LANES`].
    pub lanes: bool,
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
            recoverable_starts: DEFAULT_RECOVERABLE_STARTS,
            model: ModelConfig::new(task.variant()),
            integrator: IntegratorOptions::default(),
            observation: Observation::State,
            lanes: DEFAULT_LANES,
        }
    }
}

/// `name = value` as a count of at least one.
fn at_least_one(name: &str, value: i64) -> Result<i64, ModelError> {
    if value < 1 {
        return Err(ModelError::Parameter(format!(
            "{name} = {value} must be >= 1"
        )));
    }
    Ok(value)
}

/// The counts of a batch from signed integers, as the bindings receive them, checked: `num_envs`
/// and `max_steps` at least 1 (max_steps capped at u32::MAX), `num_threads` at least 1, or one
/// per core when `None`.
pub fn batch_counts(
    num_envs: i64,
    max_steps: i64,
    num_threads: Option<i64>,
) -> Result<(usize, u32, usize), ModelError> {
    let num_envs = at_least_one("num_envs", num_envs)? as usize;
    let max_steps = at_least_one("max_steps", max_steps)?.min(u32::MAX as i64) as u32;
    let num_threads = match num_threads {
        None => std::thread::available_parallelism()
            .map(|n| n.get())
            .unwrap_or(1),
        Some(t) => at_least_one("num_threads", t)? as usize,
    };
    Ok((num_envs, max_steps, num_threads))
}

impl BatchConfig {
    /// Length of the observation.
    pub fn obs_dim(&self) -> usize {
        self.obs_table().len()
    }

    /// The observation components of the observation model, in order.
    pub fn obs_table(&self) -> Vec<ObsComponent> {
        match &self.observation {
            Observation::State => obs_table(self.task),
            Observation::Sensory(sensors) => sensory_table(self.task, sensors),
        }
    }

    /// Check every setting: the one place a batch's configuration is validated (the bindings'
    /// integer arguments go through [`batch_counts`] first).
    pub fn validate(&self) -> Result<(), ModelError> {
        self.check_settings()?;
        self.check_obs_noise()
    }

    fn check_settings(&self) -> Result<(), ModelError> {
        at_least_one("num_envs", self.num_envs as i64)?;
        for (name, v) in [
            ("dt", self.dt),
            ("obs_delay", self.obs_delay),
            ("disturbance_std", self.disturbance_std),
        ] {
            if !v.is_finite() || v < 0.0 || (name == "dt" && v == 0.0) {
                return Err(ModelError::Parameter(format!(
                    "{name} = {v} must be finite and {}",
                    if name == "dt" { "> 0" } else { ">= 0" }
                )));
            }
        }
        at_least_one("max_steps", self.max_steps.into())?;
        self.check_sensory()?;
        check_ranges(&self.randomize, &self.model)
    }

    fn check_obs_noise(&self) -> Result<(), ModelError> {
        if self.obs_dim() != self.obs_noise.len() {
            return Err(ModelError::Parameter(format!(
                "obs_noise has {} components, expected {} (one per observation) or a scalar",
                self.obs_noise.len(),
                self.obs_dim()
            )));
        }
        if let Some(v) = self
            .obs_noise
            .iter()
            .find(|v| !(v.is_finite() && **v >= 0.0))
        {
            return Err(ModelError::Parameter(format!(
                "obs_noise component {v} must be finite and >= 0"
            )));
        }
        Ok(())
    }

    /// The sensory model's channels carry their own delays and noise: `obs_delay` and
    /// `obs_noise` must stay 0 with it.
    fn check_sensory(&self) -> Result<(), ModelError> {
        if let Observation::Sensory(_) = self.observation {
            if self.obs_delay != 0.0 || self.obs_noise.iter().any(|v| *v != 0.0) {
                return Err(ModelError::Parameter(format!(
                    "obs_delay = {} and obs_noise = {:?} apply to observation=\"state\"; \
                     the sensory channels take theirs from sensors={{name: {{\"delay\": s, \
                     \"noise\": std}}}}",
                    self.obs_delay, self.obs_noise
                )));
            }
        }
        Ok(())
    }

    /// The subject of `config` for this batch's task, with the batch's delay and disturbance.
    fn subject<const M: usize, const N: usize>(
        &self,
        config: ModelConfig,
    ) -> Result<Subject<M, N>, ModelError>
    where
        Model<M, N>: ModelSize<M, N>,
    {
        Subject::new(self.task, config, self.obs_delay, self.disturbance_std)
    }
}

/// Batches smaller than this step on the calling thread whatever `num_threads` says.
pub const SERIAL_BELOW: usize = 64;

/// The batch: `num_envs` envs of one task with M muscles and N states.
pub struct Batch<const M: usize, const N: usize> {
    cfg: BatchConfig,
    base: Subject<M, N>,
    envs: Vec<Env<M, N>>,
    /// Whether `seed` has been called (an unseeded first reset draws a seed from the OS).
    seeded: bool,
    pool: Option<(u32, rayon::ThreadPool)>,
}

impl<const M: usize, const N: usize> Batch<M, N>
where
    Model<M, N>: ModelSize<M, N>,
{
    /// A batch of `cfg` (checked by `BatchConfig::validate`), every env waiting for its first
    /// reset.
    pub fn new(cfg: BatchConfig) -> Result<Self, ModelError> {
        // The settings, then the base subject, then the noise (the order of the errors).
        cfg.check_settings()?;
        let base = cfg.subject(cfg.model.clone())?;
        cfg.check_obs_noise()?;
        let envs = (0..cfg.num_envs)
            .map(|i| Env::new(&cfg, &base, i as u64))
            .collect();
        Ok(Batch {
            cfg,
            base,
            envs,
            seeded: false,
            pool: None,
        })
    }

    /// The configuration.
    pub fn config(&self) -> &BatchConfig {
        &self.cfg
    }

    /// The envs, in order.
    pub fn envs(&self) -> &[Env<M, N>] {
        &self.envs
    }

    /// Whether the streams have been seeded (by `seed` or a first reset).
    pub fn seeded(&self) -> bool {
        self.seeded
    }

    pub fn obs_dim(&self) -> usize {
        self.cfg.obs_dim()
    }

    /// Names of the observation components, in order (the task's).
    pub fn obs_names(&self) -> Vec<String> {
        self.cfg.obs_table().into_iter().map(|c| c.name).collect()
    }

    /// Observation bounds, in order.
    pub fn obs_bounds(&self) -> (Vec<f64>, Vec<f64>) {
        let table = self.cfg.obs_table();
        (
            table.iter().map(|c| c.low).collect(),
            table.iter().map(|c| c.high).collect(),
        )
    }

    /// Integrator work summed over the envs since construction.
    pub fn stats(&self) -> StepStats {
        let mut s = StepStats::default();
        for e in &self.envs {
            s += e.stats();
        }
        s
    }

    /// Seed env i's stream from `seed + i` (Gymnasium's and envpool's convention).
    pub fn seed(&mut self, seed: u64) {
        self.seed_where(seed, None);
    }

    /// Seed only the envs where `mask` is set (all when `None`).
    pub fn seed_where(&mut self, seed: u64, mask: Option<&[bool]>) {
        for (i, env) in self.envs.iter_mut().enumerate() {
            if mask.is_none_or(|m| m[i]) {
                env.seed(seed.wrapping_add(i as u64));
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
        let fixed = match fixed {
            Some(c) => Some(self.cfg.subject(c.clone())?),
            None => None,
        };
        match seed {
            Some(s) => self.seed_where(s, mask),
            None => self.ensure_seeded(),
        }
        let base = fixed.as_ref().unwrap_or(&self.base);
        for (i, env) in self.envs.iter_mut().enumerate() {
            if mask.is_none_or(|m| m[i]) {
                env.reset(&self.cfg, base);
            }
        }
        Ok(())
    }

    /// Test hook: overwrite env `index`'s true state with `y`, unchecked (NaN allowed), leaving its
    /// observation history, outputs and episode as they are. It exists to put an env where no
    /// episode would go (a non-finite state, say) and watch the next step; nothing else calls it.
    #[doc(hidden)]
    pub fn set_state_for_test(&mut self, index: usize, y: SVector<f64, N>) {
        self.envs[index].set_state_for_test(y, &self.cfg);
    }

    /// Whether this batch steps in parallel (`num_threads` > 1 and at least
    /// [`SERIAL_BELOW`] envs); the pool is built, or rebuilt when the process id changed (after a fork).
    fn ensure_pool(&mut self) -> bool {
        // Below `SERIAL_BELOW` envs a pool costs more in dispatch than it saves.
        let parallel = self.cfg.num_threads > 1 && self.cfg.num_envs >= SERIAL_BELOW;
        if parallel && self.pool.as_ref().map(|(p, _)| *p) != Some(std::process::id()) {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(self.cfg.num_threads)
                .build()
                .expect("rayon pool");
            self.pool = Some((std::process::id(), pool));
        }
        parallel
    }

    /// Enough envs per task to amortise scheduling, few enough tasks to balance the threads.
    fn min_len(&self) -> usize {
        (self.cfg.num_envs / (4 * self.cfg.num_threads.max(1))).max(16)
    }

    /// Step every env with its row of `actions` (n × M, already checked finite).
    pub fn step(&mut self, actions: &[f64]) {
        let min_len = self.min_len();
        let parallel = self.ensure_pool();
        let pool = self.pool.as_ref().filter(|_| parallel).map(|(_, p)| p);
        let (cfg, base) = (&self.cfg, &self.base);
        let envs = &mut self.envs;
        if steps_on_lanes(cfg) {
            let work = |(group, u): (&mut [Env<M, N>], &[f64])| step_group(cfg, base, group, u);
            let chunk = LANES * M;
            match pool {
                Some(pool) => pool.install(|| {
                    (envs.par_chunks_mut(LANES).zip(actions.par_chunks(chunk)))
                        .with_min_len((min_len / LANES).max(1))
                        .for_each(work)
                }),
                None => envs
                    .chunks_mut(LANES)
                    .zip(actions.chunks(chunk))
                    .for_each(work),
            }
            return;
        }
        let work = |(env, u): (&mut Env<M, N>, &[f64])| env.step(cfg, base, u);
        match pool {
            Some(pool) => pool.install(|| {
                (envs.par_iter_mut().zip(actions.par_chunks(M)))
                    .with_min_len(min_len)
                    .for_each(work)
            }),
            None => envs.iter_mut().zip(actions.chunks(M)).for_each(work),
        }
    }

    /// `f(i, env)` of every env, in order, on the pool when the batch steps in parallel (the
    /// expert's planning, `env::expert`); the envs are read, not moved.
    pub fn map_envs<T, F>(&mut self, f: F) -> Vec<T>
    where
        T: Send,
        F: Fn(usize, &Env<M, N>) -> T + Sync,
    {
        let parallel = self.ensure_pool();
        let envs = &self.envs;
        let work = || envs.par_iter().enumerate().map(|(i, e)| f(i, e)).collect();
        match self.pool.as_ref().filter(|_| parallel) {
            Some((_, pool)) => pool.install(work),
            None => envs.iter().enumerate().map(|(i, e)| f(i, e)).collect(),
        }
    }

    /// Every env's info of the last call (`Env::info`), evaluated now, on the pool when the
    /// batch steps in parallel.
    pub fn infos(&mut self) -> Vec<EnvInfo<M>> {
        let min_len = self.min_len();
        let parallel = self.ensure_pool();
        let pool = self.pool.as_ref().filter(|_| parallel).map(|(_, p)| p);
        let envs = &self.envs;
        match pool {
            Some(pool) => pool.install(|| {
                envs.par_iter()
                    .with_min_len(min_len)
                    .map(Env::info)
                    .collect()
            }),
            None => envs.iter().map(Env::info).collect(),
        }
    }
}

/// Default (unseeded) seed from the OS.
pub fn entropy_seed() -> u64 {
    rand::random::<u64>()
}
