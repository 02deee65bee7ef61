//! The sensory observation model: what a body senses of its own state, each channel through its
//! own delay line with its own noise.
//!
//! The channels are the body angle θ and angular velocity θ̇ (vestibular, visual), each muscle's
//! fibre length and fibre velocity (muscle spindle), each tendon's force (Golgi tendon organ) and
//! the excitations last sent (efference copy, undelayed). Activation is not observed. Each
//! channel is read through a [`DelayLine`] (a fractional delay is interpolated; before t = 0 the
//! signal is its value at the reset) and gets Gaussian noise from the env's sensor-noise stream,
//! so that noise never changes the dynamics. A task that observes its target appends θ_target,
//! noiseless and undelayed, as in the state observation.
//!
//! The default delays and noise below are defensible orders of magnitude, not fitted values;
//! each says what it rests on.

use nalgebra::SVector;
use rand_chacha::ChaCha8Rng;

use crate::control::{standard_normal, DelayLine};
use crate::env::{ObsComponent, Task, MAX_OBS, OBS_FIBER, OBS_OMEGA, OBS_THETA};
use crate::error::ModelError;
use crate::model::{Model, OMEGA, THETA};

/// Default observation model: `"state"`, the whole state as before.
pub const DEFAULT_OBSERVATION: &str = "state";

/// Longest delay a channel's line holds (s): 0.5, above every latency of postural control
/// (the longest lumped loop delays identified in stance are ≈ 0.2 s, Peterka 2002).
pub const MAX_SENSOR_DELAY: f64 = 0.5;

/// What a channel senses.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Sense {
    /// θ (rad), vestibular / visual.
    Angle,
    /// θ̇ (rad/s), vestibular / visual.
    AngularVelocity,
    /// A muscle's fibre length l_m (m), spindle.
    FiberLength,
    /// A muscle's fibre velocity l̇_m (m/s), spindle.
    FiberVelocity,
    /// A tendon's force (N), Golgi tendon organ.
    TendonForce,
    /// The excitation last sent to a muscle, efference copy.
    Efference,
}

/// One kind of channel: its name prefix, default delay (s) and noise std (SI), bounds, unit and
/// the source of its defaults.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SenseFacts {
    pub sense: Sense,
    /// The channel's name (`theta`, `omega`) or its prefix before the muscle (`l_`, `v_`...).
    pub prefix: &'static str,
    pub per_muscle: bool,
    pub delay: f64,
    pub noise: f64,
    pub bounds: (f64, f64),
    pub unit: &'static str,
    pub source: &'static str,
}

/// The channel kinds, in observation order, with their defaults.
pub const SENSES: [SenseFacts; 6] = [
    SenseFacts {
        sense: Sense::Angle,
        prefix: "theta",
        per_muscle: false,
        // 0.1 s: vestibular and visual contributions to stance are slower than the spinal
        // loops; van der Kooij & Peterka (2011) and Peterka (2002) identify lumped loop delays of
        // 0.1-0.2 s. Illustrative, order of magnitude.
        delay: 0.1,
        // 0.003 rad (≈ 0.17°): the order of the perception threshold of sway in stance
        // (Fitzpatrick & McCloskey 1994). Illustrative, order of magnitude.
        noise: 0.003,
        bounds: OBS_THETA,
        unit: "rad",
        source: "delay: van der Kooij & Peterka 2011, Peterka 2002 (0.1-0.2 s loop delays); \
                 noise: Fitzpatrick & McCloskey 1994 sway perception threshold (~0.003 rad); \
                 illustrative orders of magnitude",
    },
    SenseFacts {
        sense: Sense::AngularVelocity,
        prefix: "omega",
        per_muscle: false,
        // As θ: the same vestibular / visual pathways.
        delay: 0.1,
        // 0.003 rad/s: Fitzpatrick & McCloskey (1994) report sway detected at velocities of the
        // order of 0.1°/s-1°/s. Illustrative, order of magnitude.
        noise: 0.003,
        bounds: OBS_OMEGA,
        unit: "rad/s",
        source: "delay: as theta; noise: Fitzpatrick & McCloskey 1994 (sway velocity thresholds \
                 ~0.1-1 deg/s); illustrative orders of magnitude",
    },
    SenseFacts {
        sense: Sense::FiberLength,
        prefix: "l_",
        per_muscle: true,
        // 0.04 s: the short-latency (spinal) stretch reflex of the soleus, ≈ 40 ms.
        delay: 0.04,
        // 0.5 mm, 1-2% of the optimal fibre lengths (l_m0 = 45 mm MG, 30 mm SOL). Illustrative.
        noise: 0.0005,
        bounds: OBS_FIBER,
        unit: "m",
        source: "delay: short-latency stretch reflex of soleus (~40 ms); noise: illustrative \
                 (1-2% of l_m0)",
    },
    SenseFacts {
        sense: Sense::FiberVelocity,
        prefix: "v_",
        per_muscle: true,
        // As the fibre length: the same spindle afferents (Ia).
        delay: 0.04,
        // 2 mm/s: 3% of the SOL's v_max l_m0 = 0.06 m/s, 0.4% of the MG's 0.45 m/s. Illustrative.
        noise: 0.002,
        bounds: OBS_FIBER_VELOCITY,
        unit: "m/s",
        source: "delay: as the fibre length (spindle Ia); noise: illustrative (a few % of \
                 v_max l_m0)",
    },
    SenseFacts {
        sense: Sense::TendonForce,
        prefix: "f_",
        per_muscle: true,
        // 0.04 s: Golgi (Ib) afferents run in fibres as fast as the spindle's, over the same
        // spinal loop; taken equal to the stretch reflex's latency. Illustrative.
        delay: 0.04,
        // 10 N: about 1% of f_m0 (1115 N MG, 2830 N SOL), 3-8% of the tonic forces of quiet
        // stance (≈ 120 N MG, 370 N SOL). Illustrative.
        noise: 10.0,
        bounds: OBS_TENDON_FORCE,
        unit: "N",
        source: "delay: as the spindle (Golgi Ib afferents, spinal loop); noise: illustrative \
                 (~1% of f_m0)",
    },
    SenseFacts {
        sense: Sense::Efference,
        prefix: "u_",
        per_muscle: true,
        // The efference copy is the command itself: no delay, no noise.
        delay: 0.0,
        noise: 0.0,
        bounds: OBS_EXCITATION,
        unit: "1",
        source: "the excitation sent at the last step (0 at reset): exact, undelayed",
    },
];

/// Bounds of a fibre velocity (m/s): ±1, twice the fastest v_max l_m0 (MG: 10 × 0.045 m/s).
pub const OBS_FIBER_VELOCITY: (f64, f64) = (-1.0, 1.0);
/// Bounds of a tendon force (N): [0, 10⁴], over 3 f_m0 of either muscle (1115 N MG, 2830 N SOL).
pub const OBS_TENDON_FORCE: (f64, f64) = (0.0, 1.0e4);
/// Bounds of an excitation.
pub const OBS_EXCITATION: (f64, f64) = (0.0, 1.0);

/// The observation model of a batch.
#[derive(Debug, Clone, PartialEq, Default)]
pub enum Observation {
    /// The whole state (θ, θ̇, fibre lengths, activations), through one delay and per-component
    /// noise (`BatchConfig::obs_delay`, `obs_noise`). The default.
    #[default]
    State,
    /// The sensory channels, each with its own delay and noise.
    Sensory(Vec<Sensor>),
}

impl Observation {
    /// The model named `name` (`"state"` or `"sensory"`) with `settings` for the sensory
    /// channels (refused with the state model).
    pub fn by_name(
        name: &str,
        task: Task,
        settings: Option<&[(String, SensorSetting)]>,
    ) -> Result<Self, ModelError> {
        match (name, settings) {
            ("state", None) => Ok(Observation::State),
            ("state", Some(_)) => Err(ModelError::Parameter(
                "sensors apply to observation=\"sensory\", not \"state\"".to_string(),
            )),
            ("sensory", s) => Ok(Observation::Sensory(configure_sensors(
                task,
                s.unwrap_or(&[]),
            )?)),
            _ => Err(ModelError::Parameter(format!(
                "observation = {name:?} is not one of \"state\", \"sensory\""
            ))),
        }
    }

    pub fn name(&self) -> &'static str {
        match self {
            Observation::State => "state",
            Observation::Sensory(_) => "sensory",
        }
    }
}

/// One channel of a sensory observation.
#[derive(Debug, Clone, PartialEq)]
pub struct Sensor {
    pub name: String,
    pub sense: Sense,
    /// The muscle's index for a per-muscle channel (0 otherwise).
    pub muscle: usize,
    /// Delay (s), in [0, [`MAX_SENSOR_DELAY`]].
    pub delay: f64,
    /// Noise standard deviation (the channel's unit), ≥ 0.
    pub noise: f64,
}

impl Sensor {
    /// The facts of this channel's kind.
    pub fn facts(&self) -> &'static SenseFacts {
        SENSES
            .iter()
            .find(|f| f.sense == self.sense)
            .expect("a sense")
    }
}

/// The sensory channels of `task` with their default delays and noise, in observation order.
pub fn default_sensors(task: Task) -> Vec<Sensor> {
    let muscles = task.variant().muscles();
    let mut out = Vec::new();
    for f in &SENSES {
        let each: Vec<(String, usize)> = if f.per_muscle {
            (muscles.iter().enumerate())
                .map(|(i, m)| (format!("{}{m}", f.prefix), i))
                .collect()
        } else {
            vec![(f.prefix.to_string(), 0)]
        };
        for (name, muscle) in each {
            out.push(Sensor {
                name,
                sense: f.sense,
                muscle,
                delay: f.delay,
                noise: f.noise,
            });
        }
    }
    out
}

/// One user setting of a channel: `None` drops it, else its delay and noise (each `None` keeps
/// the default).
pub type SensorSetting = Option<(Option<f64>, Option<f64>)>;

/// The channels of `task` with `settings` (channel name, setting) applied, checked: every name
/// a channel of the task, delays finite in [0, [`MAX_SENSOR_DELAY`]], noise finite and ≥ 0.
pub fn configure_sensors(
    task: Task,
    settings: &[(String, SensorSetting)],
) -> Result<Vec<Sensor>, ModelError> {
    let mut sensors = default_sensors(task);
    let names: Vec<String> = sensors.iter().map(|s| s.name.clone()).collect();
    let mut dropped = Vec::new();
    for (name, setting) in settings {
        let Some(s) = sensors.iter_mut().find(|s| &s.name == name) else {
            return Err(ModelError::Parameter(format!(
                "sensors: {name:?} is not a channel of {}; its channels are {names:?}",
                task.name()
            )));
        };
        match setting {
            None => dropped.push(name.clone()),
            Some((delay, noise)) => {
                if let Some(d) = delay {
                    if !(d.is_finite() && (0.0..=MAX_SENSOR_DELAY).contains(d)) {
                        return Err(ModelError::Parameter(format!(
                            "sensors[{name:?}] delay = {d} must be finite and in [0, \
                             {MAX_SENSOR_DELAY}] s (the longest delay a channel holds)"
                        )));
                    }
                    s.delay = *d;
                }
                if let Some(n) = noise {
                    if !(n.is_finite() && *n >= 0.0) {
                        return Err(ModelError::Parameter(format!(
                            "sensors[{name:?}] noise = {n} must be finite and >= 0"
                        )));
                    }
                    s.noise = *n;
                }
            }
        }
    }
    sensors.retain(|s| !dropped.contains(&s.name));
    Ok(sensors)
}

/// The observation components of `sensors` (then θ_target where `task` observes its target).
pub fn sensory_table(task: Task, sensors: &[Sensor]) -> Vec<ObsComponent> {
    let mut out: Vec<ObsComponent> = sensors
        .iter()
        .map(|s| {
            let (low, high) = s.facts().bounds;
            ObsComponent {
                name: s.name.clone(),
                low,
                high,
            }
        })
        .collect();
    if task.observes_target() {
        out.push(ObsComponent {
            name: "theta_target".to_string(),
            low: OBS_THETA.0,
            high: OBS_THETA.1,
        });
    }
    out
}

/// The true (undelayed, noiseless) value of `sensor` at state y after excitation u.
pub fn true_signal<const M: usize, const N: usize>(
    sensor: &Sensor,
    model: &Model<M, N>,
    y: &SVector<f64, N>,
    u: &[f64; M],
) -> f64 {
    let i = sensor.muscle;
    match sensor.sense {
        Sense::Angle => y[THETA],
        Sense::AngularVelocity => y[OMEGA],
        Sense::FiberLength => y[crate::model::fiber::<M>(i)],
        Sense::FiberVelocity => model.fiber_rate(y, i),
        Sense::TendonForce => model.report(y).tendon_force[i],
        Sense::Efference => u[i],
    }
}

/// The noiseless, undelayed observation of `observation` at `subject`'s reference equilibrium
/// with its reference excitation (then θ_ref where `task` observes its target): the origin of
/// the agents' frame (`swaygym.frame`).
pub fn reference_observation<const M: usize, const N: usize>(
    observation: &Observation,
    task: Task,
    subject: &crate::env::Subject<M, N>,
) -> Vec<f64> {
    let (y, u) = (&subject.reference.state, &subject.reference.excitation);
    let mut out: Vec<f64> = match observation {
        Observation::State => y.iter().copied().collect(),
        Observation::Sensory(sensors) => {
            let u: [f64; M] = std::array::from_fn(|i| u[i]);
            (sensors.iter())
                .map(|s| true_signal(s, &subject.model, y, &u))
                .collect()
        }
    };
    if task.observes_target() {
        out.push(subject.theta_ref());
    }
    out
}

/// The channels' delay lines of one env's episode.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SensorLines {
    lines: Vec<DelayLine<1>>,
}

impl SensorLines {
    /// Lines for `sensors` at control step `dt` (s), each holding the signal at state y (with
    /// no excitation sent yet) from before t = 0.
    pub fn new<const M: usize, const N: usize>(
        sensors: &[Sensor],
        dt: f64,
        model: &Model<M, N>,
        y: &SVector<f64, N>,
    ) -> Self {
        let u = [0.0; M];
        let lines = sensors
            .iter()
            .map(|s| {
                let v = SVector::<f64, 1>::new(true_signal(s, model, y, &u));
                DelayLine::new(s.delay, dt, v)
            })
            .collect();
        SensorLines { lines }
    }

    /// Record the signals at state y after excitation u.
    pub fn push<const M: usize, const N: usize>(
        &mut self,
        sensors: &[Sensor],
        model: &Model<M, N>,
        y: &SVector<f64, N>,
        u: &[f64; M],
    ) {
        for (line, s) in self.lines.iter_mut().zip(sensors) {
            line.push(SVector::<f64, 1>::new(true_signal(s, model, y, u)));
        }
    }

    /// The observation: each channel delayed, with its noise, clipped into its bounds (a
    /// non-finite value reads 0), then `target` where given.
    pub fn observe(
        &self,
        sensors: &[Sensor],
        noise: &mut ChaCha8Rng,
        target: Option<f64>,
    ) -> [f32; MAX_OBS] {
        let mut o = [0.0f32; MAX_OBS];
        for (j, (line, s)) in self.lines.iter().zip(sensors).enumerate() {
            let mut v = line.delayed()[0];
            if s.noise > 0.0 {
                v += s.noise * standard_normal(noise);
            }
            let (lo, hi) = s.facts().bounds;
            o[j] = (if v.is_finite() { v } else { 0.0 }).clamp(lo, hi) as f32;
        }
        if let Some(t) = target {
            o[sensors.len()] = t.clamp(OBS_THETA.0, OBS_THETA.1) as f32;
        }
        o
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn settings_are_checked_by_name() {
        let t = Task::QuietStanding;
        let all = default_sensors(t);
        assert_eq!(all.len(), 2 + 4 * 2);
        assert!(all.iter().all(|s| s.name != "a_mg"));
        let bad = |name: &str, s: SensorSetting| {
            configure_sensors(t, &[(name.to_string(), s)])
                .unwrap_err()
                .to_string()
        };
        assert!(bad("a_mg", None).contains("\"a_mg\""));
        assert!(bad("l_mg", Some((Some(-0.1), None))).contains("-0.1"));
        assert!(bad("l_mg", Some((Some(0.6), None))).contains("0.6"));
        assert!(bad("f_sol", Some((None, Some(f64::NAN)))).contains("NaN"));
        let s = configure_sensors(t, &[("u_mg".into(), None)]).unwrap();
        assert_eq!(s.len(), all.len() - 1);
        assert!(sensory_table(Task::ForwardSway, &s).len() == s.len() + 1);
    }
}
