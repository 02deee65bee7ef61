//! One environment: a subject, its control loop, its random streams and its episode, with
//! `reset`, `step`, `observe` and `info` (EnvPool's `Env`, PufferLib's `c_reset`/`c_step`). The
//! batch (`crate::env::Batch`) holds many and steps them on a pool.
//!
//! Each env draws from its own ChaCha8 streams: stream 0 drives the dynamics (initial states,
//! subjects, disturbance), stream 1 the sensor noise, so that noise never changes the dynamics.

use nalgebra::SVector;
use rand::Rng;
use rand_chacha::ChaCha8Rng;

use crate::control::{standard_normal, DelayLine, Disturbance, Plant, DEFAULT_TAU};
use crate::env::{
    full_excitation_stops, obs_bound, Autoreset, BatchConfig, EndReason, Observation, Reward,
    SensorLines, Subject, Task, MAX_OBS, PUSH_MAX_THETA, PUSH_OMEGA, START_THETA_STD, START_TRIES,
};
use crate::model::{Model, ModelSize, OMEGA, THETA};
use crate::solve::StepStats;

/// One env's current episode, as `info` reports it.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Episode {
    /// Control steps taken.
    pub steps: u32,
    /// Integrator steps that failed to converge even at the smallest split; the state was held
    /// through each (`StepStats::failures`, counted for this episode only).
    pub integrator_failures: u64,
    /// Whether the subject is the base one because [`crate::env::SUBJECT_TRIES`] draws of the
    /// randomised parameters all failed to give a subject whose task equilibria exist.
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

/// What `info` reports of the last call that the env's current state does not give: the applied
/// excitations, the reward terms and the end reason. The rest of [`EnvInfo`] (the torques,
/// tendon forces, moment arms and tendon lengths of `Model::report`, the disturbance, θ_ref and
/// the episode) is read from the env only when asked for ([`Env::info`]), so a step whose info
/// nobody reads does not evaluate it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InfoTerms<const M: usize> {
    pub excitation: [f64; M],
    pub reward: Reward,
    pub end_reason: EndReason,
}

impl<const M: usize> Default for InfoTerms<M> {
    fn default() -> Self {
        InfoTerms {
            excitation: [0.0; M],
            reward: Reward::default(),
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
    /// The terms of this call's info ([`Env::info`] gives the whole of it).
    pub info_terms: InfoTerms<M>,
    /// Same-step autoreset: whether the episode ended in this step, with its last obs and info.
    pub ended: bool,
    pub final_obs: [f32; MAX_OBS],
    pub final_info: EnvInfo<M>,
}

/// One env.
#[derive(Debug, Clone, PartialEq)]
pub struct Env<const M: usize, const N: usize> {
    pub(super) subject: Subject<M, N>,
    pub(super) plant: Plant<N>,
    pub(super) rng: ChaCha8Rng,
    /// Sensor-noise stream, separate from `rng` so that noise never changes the dynamics.
    pub(super) noise: ChaCha8Rng,
    /// The sensory channels' delay lines (empty with the state observation).
    pub(super) sensing: SensorLines,
    pub(super) episode: Episode,
    pub(super) needs_reset: bool,
    out: EnvOut<M>,
    stats: StepStats,
}

impl<const M: usize, const N: usize> Env<M, N>
where
    Model<M, N>: ModelSize<M, N>,
{
    /// Env `index` of a batch of `cfg`, at `base`'s reference equilibrium and waiting for its
    /// first reset, with streams seeded from `index`.
    pub fn new(cfg: &BatchConfig, base: &Subject<M, N>, index: u64) -> Self {
        Env {
            plant: Plant {
                z: base.model.integrand(base.reference.state, &cfg.integrator),
                dist: Disturbance {
                    std: cfg.disturbance_std,
                    tau: DEFAULT_TAU,
                    value: 0.0,
                },
                line: DelayLine::new(cfg.obs_delay, cfg.dt, base.reference.state),
            },
            subject: base.clone(),
            rng: env_stream(index, 0),
            noise: env_stream(index, 1),
            sensing: SensorLines::default(),
            episode: Episode::default(),
            needs_reset: true,
            out: EnvOut::default(),
            stats: StepStats::default(),
        }
    }

    /// The current subject.
    pub fn subject(&self) -> &Subject<M, N> {
        &self.subject
    }

    /// The true (undelayed, noiseless) state.
    pub fn state(&self) -> &SVector<f64, N> {
        &self.plant.z.y
    }

    /// The outputs of the last reset or step.
    pub fn out(&self) -> &EnvOut<M> {
        &self.out
    }

    /// The info of the last reset or step, evaluated now from the env's state and the call's
    /// [`InfoTerms`]: the same numbers as at the end of that call, since nothing moves the state,
    /// the subject, the disturbance or the episode between calls.
    pub fn info(&self) -> EnvInfo<M> {
        let t = &self.out.info_terms;
        self.info_at(&t.excitation, t.reward, t.end_reason)
    }

    /// Integrator work since construction.
    pub fn stats(&self) -> &StepStats {
        &self.stats
    }

    /// Seed both streams from `seed`.
    pub fn seed(&mut self, seed: u64) {
        self.rng = env_stream(seed, 0);
        self.noise = env_stream(seed, 1);
    }

    /// Test hook: overwrite the true state with `y`, unchecked (NaN allowed), leaving the
    /// observation history, outputs and episode as they are.
    #[doc(hidden)]
    pub fn set_state_for_test(&mut self, y: SVector<f64, N>, cfg: &BatchConfig) {
        self.plant.z = self.subject.model.integrand(y, &cfg.integrator);
    }

    /// Start an episode: draw a subject (when randomising), the initial state and the
    /// disturbance, and observe. The last step's reward and flags are cleared.
    pub fn reset(&mut self, cfg: &BatchConfig, base: &Subject<M, N>) {
        let fallback;
        (self.subject, fallback) = if cfg.randomize.is_empty() {
            (base.clone(), false)
        } else {
            base.draw(cfg.task, &cfg.randomize, &mut self.rng)
        };
        let y = self.initial_state(cfg);
        let s = &self.subject;
        self.plant = Plant {
            z: s.model.integrand(y, &cfg.integrator),
            dist: Disturbance::stationary(s.disturbance_std, DEFAULT_TAU, &mut self.rng),
            line: DelayLine::new(s.obs_delay, cfg.dt, y),
        };
        if let Observation::Sensory(sensors) = &cfg.observation {
            self.sensing = SensorLines::new(sensors, cfg.dt, &s.model, &y);
        }
        self.episode = Episode {
            subject_fallback: fallback,
            ..Episode::default()
        };
        self.needs_reset = false;
        self.out.obs = self.observe(cfg);
        self.out.info_terms = InfoTerms::default();
        self.out.reward = 0.0;
        self.out.terminated = false;
        self.out.truncated = false;
        self.out.ended = false;
    }

    /// The subject's start equilibrium with the task's initial perturbation drawn; with
    /// `cfg.recoverable_starts`, drawn again until full excitation stops its forward fall, at
    /// most [`START_TRIES`] times, then the start equilibrium itself.
    fn initial_state(&mut self, cfg: &BatchConfig) -> SVector<f64, N> {
        if !cfg.recoverable_starts {
            return self.draw_start(cfg.task);
        }
        for _ in 0..START_TRIES {
            let y = self.draw_start(cfg.task);
            if full_excitation_stops(&self.subject.model, y, cfg.dt, &cfg.integrator) {
                return y;
            }
        }
        self.subject.start.state
    }

    /// One draw of the task's start about the subject's start equilibrium.
    fn draw_start(&mut self, task: Task) -> SVector<f64, N> {
        let s = &self.subject;
        let mut y = s.start.state;
        match task {
            Task::PushRecovery => {
                let lo = s.reference.state[THETA];
                y[THETA] = lo + (PUSH_MAX_THETA - lo).max(0.0) * self.rng.random::<f64>();
                y[OMEGA] = PUSH_OMEGA.0 + (PUSH_OMEGA.1 - PUSH_OMEGA.0) * self.rng.random::<f64>();
            }
            _ => y[THETA] += START_THETA_STD * standard_normal(&mut self.rng),
        }
        y
    }

    /// The (delayed, noisy, clipped) observation.
    pub(super) fn observe(&mut self, cfg: &BatchConfig) -> [f32; MAX_OBS] {
        if let Observation::Sensory(sensors) = &cfg.observation {
            let target = cfg.task.observes_target().then(|| self.subject.theta_ref());
            return self.sensing.observe(sensors, &mut self.noise, target);
        }
        let x = self.plant.line.delayed();
        let mut o = [0.0f32; MAX_OBS];
        let dim = N + usize::from(cfg.task.observes_target());
        for j in 0..dim {
            let mut v = if j < N {
                x[j]
            } else {
                self.subject.theta_ref()
            };
            if cfg.obs_noise[j] > 0.0 {
                v += cfg.obs_noise[j] * standard_normal(&mut self.noise);
            }
            let (lo, hi) = obs_bound(j, M);
            o[j] = (if v.is_finite() { v } else { 0.0 }).clamp(lo, hi) as f32;
        }
        o
    }

    pub(super) fn info_at(
        &self,
        u: &[f64; M],
        reward: Reward,
        end_reason: EndReason,
    ) -> EnvInfo<M> {
        let y = &self.plant.z.y;
        let r = self.subject.model.report(y);
        EnvInfo::<M> {
            ankle_torque: r.ankle_torque,
            toppling_torque: r.toppling_torque,
            disturbance: self.plant.dist.value,
            tendon_force: r.tendon_force,
            moment_arm: r.moment_arm,
            tendon_length: r.tendon_length,
            excitation: *u,
            theta_ref: self.subject.theta_ref(),
            reward,
            episode: self.episode,
            end_reason,
        }
    }

    /// The excitation of `action` (mapped from [−1, 1] when `symmetric`), clipped to [0, 1].
    pub(super) fn excitation(action: &[f64], symmetric: bool) -> [f64; M] {
        std::array::from_fn(|i| {
            let a = if symmetric {
                0.5 * (action[i] + 1.0)
            } else {
                action[i]
            };
            a.clamp(0.0, 1.0)
        })
    }

    /// One control step with `action` (M values, finite), or the pending reset of an episode
    /// that ended at the last step (next-step autoreset).
    pub fn step(&mut self, cfg: &BatchConfig, base: &Subject<M, N>, action: &[f64]) {
        let Some(u) = self.step_begin(cfg, base, action) else {
            return;
        };
        let uv = SVector::<f64, M>::from_column_slice(&u);
        let failures = self.stats.failures;
        let model = &self.subject.model;
        (self.plant).step(
            model,
            &uv,
            cfg.dt,
            &cfg.integrator,
            &mut self.rng,
            &mut self.stats,
        );
        self.step_end(cfg, base, u, failures);
    }

    /// The start of [`Env::step`]: the pending reset (then `None`), or the excitation of
    /// `action`.
    pub(super) fn step_begin(
        &mut self,
        cfg: &BatchConfig,
        base: &Subject<M, N>,
        action: &[f64],
    ) -> Option<[f64; M]> {
        if self.needs_reset {
            self.reset(cfg, base);
            return None;
        }
        Some(Self::excitation(action, cfg.symmetric))
    }

    /// What the lanes advance: the model, the integration state, the held disturbance torque
    /// (N m) and the counters.
    pub(super) fn physics(
        &mut self,
    ) -> (
        &Model<M, N>,
        &mut crate::solve::Integrand<N>,
        f64,
        &mut StepStats,
    ) {
        let p = &mut self.plant;
        (&self.subject.model, &mut p.z, p.dist.value, &mut self.stats)
    }

    /// The rest of [`Env::step`] once the model has advanced by `cfg.dt` at excitation `u`
    /// (`failures`: the failure count before it): the plant's step, reward, flags, observation
    /// and the episode's end.
    pub(super) fn finish_after_physics(
        &mut self,
        cfg: &BatchConfig,
        base: &Subject<M, N>,
        u: [f64; M],
        failures: u64,
    ) {
        self.plant.finish_step(cfg.dt, &mut self.rng);
        self.step_end(cfg, base, u, failures);
    }

    /// Integrator failures counted so far.
    pub(super) fn failures(&self) -> u64 {
        self.stats.failures
    }

    fn step_end(&mut self, cfg: &BatchConfig, base: &Subject<M, N>, u: [f64; M], failures: u64) {
        self.episode.integrator_failures += self.stats.failures - failures;
        self.episode.steps += 1;
        let y = &self.plant.z.y;
        let end = EndReason::after_step(y.as_slice(), self.episode.steps, cfg.max_steps);
        let (fallen, truncated) = (end.terminated(), end.truncated());
        let theta_ref = self.subject.theta_ref();
        let reward = Reward::new(fallen, y[THETA], theta_ref, &u);
        self.out.reward = reward.total();
        self.out.terminated = fallen;
        self.out.truncated = truncated;
        if let Observation::Sensory(sensors) = &cfg.observation {
            let (model, y) = (&self.subject.model, &self.plant.z.y);
            self.sensing.push(sensors, model, y, &u);
        }
        self.out.obs = self.observe(cfg);
        self.out.info_terms = InfoTerms {
            excitation: u,
            reward,
            end_reason: end,
        };
        self.out.ended = false;
        if fallen || truncated {
            self.end_episode(cfg, base);
        }
    }

    /// After a fall or the time limit: reset now (same-step autoreset, keeping this step's
    /// reward and flags and its last obs and info as the final ones), at the next step, or never.
    fn end_episode(&mut self, cfg: &BatchConfig, base: &Subject<M, N>) {
        match cfg.autoreset {
            Autoreset::NextStep => self.needs_reset = true,
            Autoreset::SameStep => {
                self.out.final_obs = self.out.obs;
                self.out.final_info = self.info();
                let keep = (self.out.reward, self.out.terminated, self.out.truncated);
                self.reset(cfg, base);
                (self.out.reward, self.out.terminated, self.out.truncated) = keep;
                self.out.ended = true;
            }
            Autoreset::Disabled => {}
        }
    }
}

/// Stream `stream` of the ChaCha8 generator seeded with `seed`: 0 drives the dynamics (initial
/// states, subjects, disturbance), 1 the sensor noise.
pub fn env_stream(seed: u64, stream: u64) -> ChaCha8Rng {
    use rand::SeedableRng;
    let mut r = ChaCha8Rng::seed_from_u64(seed);
    r.set_stream(stream);
    r
}
