//! Virtual subjects: a model with the equilibria its task uses, drawn per env at each reset from
//! parameter ranges on top of a base subject.

use rand::Rng;

use crate::env::Task;
use crate::error::ModelError;
use crate::model::{Equilibrium, Model, ModelConfig, ModelSize, THETA};

/// Tries per reset to draw a subject whose task equilibria exist, before using the base subject
/// (and flagging it in `Episode::subject_fallback`).
pub const SUBJECT_TRIES: usize = 32;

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

/// One subject: its model and the equilibria its task uses.
#[derive(Debug, Clone, PartialEq)]
pub struct Subject<const M: usize, const N: usize> {
    pub model: Model<M, N>,
    pub config: ModelConfig,
    pub reference: Equilibrium<M, N>,
    pub start: Equilibrium<M, N>,
    /// Observation delay (s).
    pub obs_delay: f64,
    /// Stationary std of the disturbance torque (N m).
    pub disturbance_std: f64,
}

impl<const M: usize, const N: usize> Subject<M, N> {
    /// The target angle θ_ref (rad): the reference equilibrium's.
    pub fn theta_ref(&self) -> f64 {
        self.reference.state[THETA]
    }
}

impl<const M: usize, const N: usize> Subject<M, N>
where
    Model<M, N>: ModelSize<M, N>,
{
    /// The subject of `config` for `task`: its model and the task's reference and start
    /// equilibria.
    pub fn new(
        task: Task,
        config: ModelConfig,
        obs_delay: f64,
        disturbance_std: f64,
    ) -> Result<Self, ModelError> {
        let model = Model::<M, N>::build(&config)?;
        let reference = model.equilibrium_at(task.reference_activation())?;
        let start = model.equilibrium_at(task.start_activation())?;
        Ok(Subject {
            model,
            config,
            reference,
            start,
            obs_delay,
            disturbance_std,
        })
    }

    /// A subject with `ranges` drawn from `rng` on top of this one's parameters, and whether all
    /// [`SUBJECT_TRIES`] draws failed so that it is this one itself. Each subject is tuned afresh
    /// (§4.3.1.5) from its own MG parameters, except for what was set: a drawn or fixed
    /// `foot_angle` or `sol_lt0` clears its tuning flag (`ModelConfig::set`) and is kept.
    pub fn draw<R: Rng>(&self, task: Task, ranges: &[Range], rng: &mut R) -> (Self, bool) {
        for _ in 0..SUBJECT_TRIES {
            let mut c = self.config.clone();
            let (mut delay, mut dstd) = (self.obs_delay, self.disturbance_std);
            let mut ok = true;
            for r in ranges {
                let v = r.low + (r.high - r.low) * rng.random::<f64>();
                match r.name.as_str() {
                    "obs_delay" => delay = v,
                    "disturbance_std" => dstd = v,
                    name => ok &= c.set(name, v).is_ok(),
                }
            }
            if !ok {
                continue;
            }
            if let Ok(s) = Subject::new(task, c, delay, dstd) {
                return (s, false);
            }
        }
        (self.clone(), true)
    }
}

/// Check `ranges` against `model`: finite, low <= high, a known name, both ends admissible.
pub fn check_ranges(ranges: &[Range], model: &ModelConfig) -> Result<(), ModelError> {
    for r in ranges {
        if !(r.low.is_finite() && r.high.is_finite() && r.low <= r.high) {
            return Err(ModelError::Parameter(format!(
                "randomize[{:?}] = ({}, {}) must be finite with low <= high",
                r.name, r.low, r.high
            )));
        }
        // Check the name and both ends now, so a bad range fails at construction.
        for v in [r.low, r.high] {
            if r.name != "obs_delay" && r.name != "disturbance_std" {
                model.clone().set(&r.name, v)?;
            } else if v < 0.0 {
                return Err(ModelError::Parameter(format!(
                    "randomize[{:?}]: {v} must be >= 0",
                    r.name
                )));
            }
        }
    }
    Ok(())
}
