//! The expert: receding-horizon optimisation of the env's own reward on the env's own model and
//! true state (protocol v2's ceiling; SwayGym issue 29).
//!
//! At every replanning instant (every `knot_steps` control steps) the planner chooses a
//! piecewise-constant excitation correction δ over `knots` knots of `knot_steps` control steps
//! each, applied on top of a linear feedback (an LQR law u = u_e − K(x − x_e), eq. 7.1):
//!
//! u(t) = clip(u_e + δ_j − K (x(t) − x_e), 0, 1),  j = ⌊t / knot_steps⌋,
//!
//! to maximise the predicted return of the env's reward (`env::task::Reward`: upright, sway,
//! effort; a fall forfeits every later step) over the horizon and a tail of `tail_steps` control
//! steps under the feedback alone (δ = 0), which scores where the plan leaves the body. The
//! prediction runs the subject's own model (`Model::advance`, the integrator the env runs) from
//! the env's true state, and stops at the episode's time limit.
//!
//! The optimiser is the cross-entropy method (Rubinstein 1999; as in the sampling MPC of
//! Chua et al. 2018): `iterations` rounds of `samples` Gaussian candidates about the mean, the
//! mean and spread refitted to the best `elites`. Its first candidates are the previous plan
//! shifted by one knot (the warm start) and δ = 0, the feedback itself, and the best candidate
//! seen is the one returned: the plan's predicted return is never below the feedback's own.
//!
//! What the expert knows of the disturbance torque T_d (`control::disturbance`, an
//! Ornstein-Uhlenbeck process): its present value, and for the future only its conditional mean
//! E[T_d(t + kΔ) | T_d(t)] = φᵏ T_d(t), φ = exp(−Δ/τ_n). The clairvoyant reference instead
//! replays the env's own dynamics stream, so its predictions see the disturbance realisation the
//! episode will meet: the same optimiser with the future known, an estimate of the best any
//! policy could do. Nothing the planner does draws from the env's streams: candidates come from
//! a stream of their own, seeded from the episode's step, so the expert is deterministic per seed.

use nalgebra::{SMatrix, SVector};
use rand_chacha::ChaCha8Rng;

use crate::control::standard_normal;
use crate::env::{env_stream, BatchConfig, EndReason, Env, Reward};
use crate::error::ModelError;
use crate::model::{Model, ModelSize, THETA};
use crate::solve::StepStats;

/// Most knots a plan may have.
pub const MAX_KNOTS: usize = 8;
/// Largest |δ| of a knot (excitation, dimensionless): the whole excitation range.
pub const MAX_CORRECTION: f64 = 1.0;
/// Smallest spread of the candidates (excitation) before the last round: keeps the search alive.
pub const MIN_SIGMA: f64 = 0.01;
/// The candidates' own stream (streams 0 and 1 are the env's dynamics and sensor noise).
const PLANNER_STREAM: u64 = 2;

/// The planner's settings; the defaults are the ones protocol v2's expert runs (their cost is
/// measured in docs/benchmark.md).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ExpertSettings {
    /// Control steps per knot, also the replanning interval (default 10: 0.1 s at dt = 0.01 s).
    pub knot_steps: usize,
    /// Knots of the correction (default 3: a 0.3 s horizon at the defaults).
    pub knots: usize,
    /// Control steps scored after the horizon under the feedback alone (default 50: 0.5 s).
    pub tail_steps: usize,
    /// Candidates per round (default 16).
    pub samples: usize,
    /// Rounds of the cross-entropy method per plan (default 3).
    pub iterations: usize,
    /// Candidates the mean and spread are refitted to (default 4).
    pub elites: usize,
    /// Initial spread of the candidates about the mean (excitation; default 0.1).
    pub sigma: f64,
    /// Whether the planner knows the disturbance realisation in advance (default false).
    pub clairvoyant: bool,
}

/// The settings protocol v2's expert runs (`ExpertSettings::default`; the bindings' defaults).
pub const DEFAULT_EXPERT: ExpertSettings = ExpertSettings {
    knot_steps: 10,
    knots: 3,
    tail_steps: 50,
    samples: 16,
    iterations: 3,
    elites: 4,
    sigma: 0.1,
    clairvoyant: false,
};

impl Default for ExpertSettings {
    fn default() -> Self {
        DEFAULT_EXPERT
    }
}

impl ExpertSettings {
    /// Refuse settings the planner cannot run, naming the value.
    pub fn validate(&self) -> Result<(), ModelError> {
        let counts = [
            ("knot_steps", self.knot_steps, 1),
            ("knots", self.knots, 1),
            ("samples", self.samples, 1),
            ("iterations", self.iterations, 1),
            ("elites", self.elites, 1),
        ];
        for (name, v, lo) in counts {
            if v < lo {
                return Err(ModelError::Input(format!("{name} = {v} must be >= {lo}")));
            }
        }
        if self.knots > MAX_KNOTS {
            return Err(ModelError::Input(format!(
                "knots = {} must be <= {MAX_KNOTS}",
                self.knots
            )));
        }
        if self.elites > self.samples {
            return Err(ModelError::Input(format!(
                "elites = {} must be <= samples = {}",
                self.elites, self.samples
            )));
        }
        if !(self.sigma.is_finite() && self.sigma > 0.0 && self.sigma <= MAX_CORRECTION) {
            return Err(ModelError::Input(format!(
                "sigma = {} must be in (0, {MAX_CORRECTION}]",
                self.sigma
            )));
        }
        Ok(())
    }

    /// Control steps of the horizon (knots × knot_steps).
    pub fn horizon(&self) -> usize {
        self.knots * self.knot_steps
    }
}

/// The linear feedback a plan corrects: u = clip(u_e + δ − K(x − x_e), 0, 1) (eq. 7.1).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Feedback<const M: usize, const N: usize> {
    /// Reference state x_e (SI, the layout of `crate::model`).
    pub x_e: SVector<f64, N>,
    /// Reference excitation u_e, in [0, 1].
    pub u_e: SVector<f64, M>,
    /// Gain K (excitation per state unit).
    pub k: SMatrix<f64, M, N>,
}

impl<const M: usize, const N: usize> Feedback<M, N> {
    /// The excitation at state `x` with correction `delta`, clipped to [0, 1].
    #[inline]
    pub fn excitation(&self, x: &SVector<f64, N>, delta: &[f64; M]) -> SVector<f64, M> {
        let mut u = self.u_e - self.k * (x - self.x_e);
        for (ui, di) in u.iter_mut().zip(delta) {
            *ui = (*ui + di).clamp(0.0, 1.0);
        }
        u
    }
}

/// A plan: one correction per knot (only the first `knots` are used).
pub type Plan<const M: usize> = [[f64; M]; MAX_KNOTS];

/// What one planning call gives for one env.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ExpertStep<const M: usize> {
    /// The excitation to apply now, in [0, 1].
    pub excitation: [f64; M],
    /// The plan to pass back at the next step (the warm start).
    pub plan: Plan<M>,
    /// The predicted return of the plan (reward summed over horizon and tail); NaN between
    /// replanning instants.
    pub value: f64,
}

impl<const M: usize, const N: usize> Env<M, N>
where
    Model<M, N>: ModelSize<M, N>,
{
    /// The predicted return of `plan` from this env's present: horizon and tail, stopping at a
    /// fall or at the episode's time limit.
    pub fn plan_value(
        &self,
        cfg: &BatchConfig,
        fb: &Feedback<M, N>,
        plan: &Plan<M>,
        s: &ExpertSettings,
    ) -> f64 {
        let model = &self.subject.model;
        let theta_ref = self.subject.theta_ref();
        let mut z = self.plant.z;
        let mut dist = self.plant.dist;
        let mut rng = self.rng.clone(); // replayed only by the clairvoyant planner
        let phi = (-cfg.dt / dist.tau).exp();
        let left = cfg.max_steps.saturating_sub(self.episode.steps) as usize;
        let steps = (s.horizon() + s.tail_steps).min(left);
        let mut stats = StepStats::default();
        let mut ret = 0.0;
        for t in 0..steps {
            let delta = if t < s.horizon() {
                plan[t / s.knot_steps]
            } else {
                [0.0; M]
            };
            let u = fb.excitation(&z.y, &delta);
            model.advance(&mut z, &u, dist.value, cfg.dt, &cfg.integrator, &mut stats);
            if s.clairvoyant {
                dist.advance(cfg.dt, &mut rng);
            } else {
                dist.value *= phi;
            }
            let end = EndReason::after_step(z.y.as_slice(), 0, u32::MAX);
            let fallen = end.terminated();
            ret += Reward::new(fallen, z.y[THETA], theta_ref, u.as_slice()).total();
            if fallen {
                break;
            }
        }
        ret
    }

    /// The expert's excitation now, and the plan to carry to the next step. At a replanning
    /// instant (a multiple of `knot_steps` into the episode) the plan is optimised afresh from
    /// `warm` shifted by one knot (from zero at an episode's first step); between instants the
    /// plan's current knot is applied.
    pub fn expert_step(
        &self,
        cfg: &BatchConfig,
        fb: &Feedback<M, N>,
        warm: &Plan<M>,
        s: &ExpertSettings,
    ) -> ExpertStep<M> {
        let step = self.episode.steps as usize;
        let x = &self.plant.z.y;
        if !step.is_multiple_of(s.knot_steps) {
            let u = fb.excitation(x, &warm[0]);
            return ExpertStep {
                excitation: u.into(),
                plan: *warm,
                value: f64::NAN,
            };
        }
        let mut start = [[0.0; M]; MAX_KNOTS];
        if step > 0 {
            start[..s.knots - 1].copy_from_slice(&warm[1..s.knots]);
            start[s.knots - 1] = warm[s.knots - 1];
        }
        let (plan, value) = self.optimise(cfg, fb, &start, s);
        ExpertStep {
            excitation: fb.excitation(x, &plan[0]).into(),
            plan,
            value,
        }
    }

    /// The cross-entropy method from `start` (see the module docs): the best plan seen and its
    /// predicted return.
    fn optimise(
        &self,
        cfg: &BatchConfig,
        fb: &Feedback<M, N>,
        start: &Plan<M>,
        s: &ExpertSettings,
    ) -> (Plan<M>, f64) {
        let zero = [[0.0; M]; MAX_KNOTS];
        let mut best = (zero, self.plan_value(cfg, fb, &zero, s));
        let warm_value = self.plan_value(cfg, fb, start, s);
        if warm_value > best.1 {
            best = (*start, warm_value);
        }
        let mut rng: ChaCha8Rng = env_stream(self.episode.steps as u64, PLANNER_STREAM);
        let mut mean = *start;
        let mut sigma = [[s.sigma; M]; MAX_KNOTS];
        let mut pool: Vec<(f64, Plan<M>)> = Vec::with_capacity(s.samples + 1);
        for _ in 0..s.iterations {
            pool.clear();
            pool.push((best.1, best.0));
            for _ in 0..s.samples {
                let mut c = zero;
                for (j, knot) in c.iter_mut().enumerate().take(s.knots) {
                    for (i, v) in knot.iter_mut().enumerate() {
                        let d = mean[j][i] + sigma[j][i] * standard_normal(&mut rng);
                        *v = d.clamp(-MAX_CORRECTION, MAX_CORRECTION);
                    }
                }
                pool.push((self.plan_value(cfg, fb, &c, s), c));
            }
            pool.sort_by(|a, b| b.0.total_cmp(&a.0));
            if pool[0].0 > best.1 {
                best = (pool[0].1, pool[0].0);
            }
            let elites = &pool[..s.elites];
            refit(elites, s.knots, &mut mean, &mut sigma);
        }
        best.0.iter_mut().skip(s.knots).for_each(|k| *k = [0.0; M]);
        (best.0, best.1)
    }
}

/// The elites' mean and standard deviation per knot and muscle (the spread floored at
/// [`MIN_SIGMA`]).
fn refit<const M: usize>(
    elites: &[(f64, Plan<M>)],
    knots: usize,
    mean: &mut Plan<M>,
    sigma: &mut Plan<M>,
) {
    let n = elites.len() as f64;
    for j in 0..knots {
        for i in 0..M {
            let m = elites.iter().map(|e| e.1[j][i]).sum::<f64>() / n;
            let var = elites.iter().map(|e| (e.1[j][i] - m).powi(2)).sum::<f64>() / n;
            mean[j][i] = m;
            sigma[j][i] = var.sqrt().max(MIN_SIGMA);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::env::{Batch, Task};

    fn batch(task: Task, n: usize) -> Batch<2, 6> {
        let mut cfg = BatchConfig::new(task, n);
        cfg.max_steps = 200;
        let mut b = Batch::<2, 6>::new(cfg).unwrap();
        b.reset(None, Some(7), None).unwrap();
        b
    }

    /// A crude stabilising feedback at the env's reference (the LQR gains come from Python):
    /// proportional-derivative on θ through both muscles.
    fn feedback(env: &Env<2, 6>) -> Feedback<2, 6> {
        let r = &env.subject().reference;
        let mut k = SMatrix::<f64, 2, 6>::zeros();
        k[(0, 0)] = -40.0;
        k[(1, 0)] = -40.0;
        k[(0, 1)] = -8.0;
        k[(1, 1)] = -8.0;
        Feedback {
            x_e: r.state,
            u_e: r.excitation,
            k,
        }
    }

    /// The clairvoyant prediction of a fixed plan is the env's own return when the plan is
    /// executed: the env itself, stepped, is the independent reference.
    #[test]
    fn the_clairvoyant_prediction_is_the_realised_return() {
        let mut b = batch(Task::PushRecovery, 1);
        let cfg = b.config().clone();
        let fb = feedback(&b.envs()[0]);
        let s = ExpertSettings {
            clairvoyant: true,
            tail_steps: 20,
            ..ExpertSettings::default()
        };
        let mut plan = [[0.0; 2]; MAX_KNOTS];
        plan[0] = [0.2, -0.1];
        plan[1] = [-0.05, 0.3];
        plan[2] = [0.1, 0.1];
        let predicted = b.envs()[0].plan_value(&cfg, &fb, &plan, &s);
        let mut realised = 0.0;
        for t in 0..s.horizon() + s.tail_steps {
            let d = if t < s.horizon() {
                plan[t / s.knot_steps]
            } else {
                [0.0; 2]
            };
            let u = fb.excitation(b.envs()[0].state(), &d);
            b.step(u.as_slice());
            realised += b.envs()[0].out().reward;
            if b.envs()[0].out().terminated {
                break;
            }
        }
        assert!(
            (predicted - realised).abs() < 1e-12,
            "{predicted} vs {realised}"
        );
    }

    /// Without clairvoyance the prediction uses the disturbance's conditional mean, so it differs
    /// from the realised return, but with no disturbance at all the two agree.
    #[test]
    fn without_disturbance_both_planners_predict_alike() {
        let mut cfg = BatchConfig::new(Task::QuietStanding, 1);
        cfg.disturbance_std = 0.0;
        let mut b = Batch::<2, 6>::new(cfg.clone()).unwrap();
        b.reset(None, Some(3), None).unwrap();
        let env = &b.envs()[0];
        let fb = feedback(env);
        let plan = [[0.05, -0.02]; MAX_KNOTS];
        let s = ExpertSettings::default();
        let c = ExpertSettings {
            clairvoyant: true,
            ..s
        };
        let (a, v) = (
            env.plan_value(&cfg, &fb, &plan, &s),
            env.plan_value(&cfg, &fb, &plan, &c),
        );
        assert!((a - v).abs() < 1e-12, "{a} vs {v}");
    }

    /// The optimised plan predicts at least the feedback's own return (δ = 0 is a candidate).
    #[test]
    fn the_plan_is_never_predicted_below_the_feedback() {
        let b = batch(Task::PushRecovery, 4);
        let cfg = b.config().clone();
        let s = ExpertSettings::default();
        for env in b.envs() {
            let fb = feedback(env);
            let zero = [[0.0; 2]; MAX_KNOTS];
            let step = env.expert_step(&cfg, &fb, &zero, &s);
            assert!(step.value >= env.plan_value(&cfg, &fb, &zero, &s));
            assert!(step.excitation.iter().all(|u| (0.0..=1.0).contains(u)));
        }
    }

    #[test]
    fn bad_settings_name_the_value() {
        let s = ExpertSettings {
            elites: 20,
            ..ExpertSettings::default()
        };
        let e = s.validate().unwrap_err().to_string();
        assert!(e.contains("elites = 20"), "{e}");
        let s = ExpertSettings {
            sigma: f64::NAN,
            ..ExpertSettings::default()
        };
        assert!(s
            .validate()
            .unwrap_err()
            .to_string()
            .contains("sigma = NaN"));
    }
}
