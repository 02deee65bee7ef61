//! Closed-loop simulation (Figs. 7.6-7.10): a controller at a fixed control rate with zero-order
//! hold, an optional feedback delay and the disturbance torque, integrated by `integrator`.
//!
//! Per control step of length dt: the controller reads the delayed state and sets u; the
//! disturbance takes its exact OU transition over dt and is held; the model advances dt.

use nalgebra::SVector;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use crate::control::Controller;
use crate::control::DelayLine;
use crate::control::{Disturbance, DEFAULT_TAU};
use crate::error::ModelError;
use crate::model::{fiber, Model, ModelSize, THETA};
use crate::solve::{IntegratorOptions, StepStats};

/// Simulation settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SimConfig {
    /// Length of the simulation (s).
    pub duration: f64,
    /// Control step (s). Default 0.01.
    pub dt: f64,
    /// Feedback delay (s); the thesis uses 0.058 (§7.2.4). Default 0.
    pub delay: f64,
    /// Stationary std of the disturbance torque (N m); 0 turns it off. Default 0.
    pub disturbance_std: f64,
    /// Disturbance time constant τ_n (s). Default 0.2 (§7.2.4).
    pub disturbance_tau: f64,
    /// Seed of the ChaCha8 stream (stream 0) that draws the disturbance.
    pub seed: u64,
    /// The run stops, marked as a fall, when θ leaves [fall_min, fall_max] (rad).
    /// Defaults −0.035 rad (−2°: no dorsiflexor, §5.1) and 0.26 rad (≈ 15°, Robinovitch et al.
    /// 2002's static recovery limit of 14.9°).
    pub fall_min: f64,
    pub fall_max: f64,
    pub integrator: IntegratorOptions,
}

impl Default for SimConfig {
    fn default() -> Self {
        SimConfig {
            duration: 5.0,
            dt: 0.01,
            delay: 0.0,
            disturbance_std: 0.0,
            disturbance_tau: DEFAULT_TAU,
            seed: 0,
            fall_min: -0.035,
            fall_max: 0.26,
            integrator: IntegratorOptions::default(),
        }
    }
}

impl SimConfig {
    pub fn validate(&self) -> Result<(), ModelError> {
        let pos = [
            ("duration", self.duration),
            ("dt", self.dt),
            ("disturbance_tau", self.disturbance_tau),
        ];
        for (name, v) in pos {
            if !(v.is_finite() && v > 0.0) {
                return Err(ModelError::Input(format!(
                    "{name} = {v} must be finite and > 0"
                )));
            }
        }
        for (name, v) in [
            ("delay", self.delay),
            ("disturbance_std", self.disturbance_std),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(ModelError::Input(format!(
                    "{name} = {v} must be finite and >= 0"
                )));
            }
        }
        if self.fall_min.is_nan() || self.fall_max.is_nan() || self.fall_min >= self.fall_max {
            return Err(ModelError::Input(format!(
                "fall_min = {} must be below fall_max = {}",
                self.fall_min, self.fall_max
            )));
        }
        Ok(())
    }
}

/// Time series at the control instants t_0 = 0, t_1 = dt, ... (one row per instant).
#[derive(Debug, Clone, Default)]
pub struct Trajectory<const M: usize, const N: usize> {
    pub t: Vec<f64>,
    pub state: Vec<SVector<f64, N>>,
    /// Excitation applied from this instant on (the last row repeats the one before).
    pub excitation: Vec<SVector<f64, M>>,
    pub switch: Vec<f64>,
    pub ankle_torque: Vec<f64>,
    pub toppling_torque: Vec<f64>,
    pub disturbance: Vec<f64>,
    pub tendon_force: Vec<SVector<f64, M>>,
    pub moment_arm: Vec<SVector<f64, M>>,
    pub tendon_length: Vec<SVector<f64, M>>,
    pub fell: bool,
    pub stats: StepStats,
}

impl<const M: usize, const N: usize> Model<M, N>
where
    Self: ModelSize<M, N>,
{
    /// Simulate `controller` from `y0`.
    pub fn simulate(
        &self,
        controller: &Controller<M, N>,
        y0: SVector<f64, N>,
        cfg: &SimConfig,
    ) -> Result<Trajectory<M, N>, ModelError> {
        cfg.validate()?;
        let steps = (cfg.duration / cfg.dt).round() as usize;
        let mut rng = ChaCha8Rng::seed_from_u64(cfg.seed);
        rng.set_stream(0);
        let mut dist = Disturbance::stationary(cfg.disturbance_std, cfg.disturbance_tau, &mut rng);
        let mut delay = DelayLine::new(cfg.delay, cfg.dt, y0);
        let mut z = self.integrand(y0, &cfg.integrator);
        let mut tr = Trajectory::<M, N>::default();
        let mut stats = StepStats::default();
        for n in 0..=steps {
            let y = z.y;
            let (u, s) = controller.excitation(&delay.delayed());
            self.record(&mut tr, n as f64 * cfg.dt, &y, &u, s, dist.value);
            if n == steps
                || y[THETA] < cfg.fall_min
                || y[THETA] > cfg.fall_max
                || !y.iter().all(|v| v.is_finite())
            {
                tr.fell = !(cfg.fall_min..=cfg.fall_max).contains(&y[THETA]);
                break;
            }
            self.advance(&mut z, &u, dist.value, cfg.dt, &cfg.integrator, &mut stats);
            dist.advance(cfg.dt, &mut rng);
            delay.push(z.y);
        }
        tr.stats = stats;
        Ok(tr)
    }

    fn record(
        &self,
        tr: &mut Trajectory<M, N>,
        t: f64,
        y: &SVector<f64, N>,
        u: &SVector<f64, M>,
        s: f64,
        td: f64,
    ) {
        let mut ft = SVector::<f64, M>::zeros();
        let mut r = SVector::<f64, M>::zeros();
        let mut lt = SVector::<f64, M>::zeros();
        let mut torque = 0.0;
        for i in 0..M {
            let e = self.units[i].eval(y[THETA], y[fiber::<M>(i)], 0.0, 0.0);
            ft[i] = e.tendon_force;
            r[i] = e.moment_arm;
            lt[i] = e.tendon_length;
            torque += e.torque;
        }
        tr.t.push(t);
        tr.state.push(*y);
        tr.excitation.push(*u);
        tr.switch.push(s);
        tr.ankle_torque.push(torque);
        tr.toppling_torque.push(self.body.toppling_torque(y[THETA]));
        tr.disturbance.push(td);
        tr.tendon_force.push(ft);
        tr.moment_arm.push(r);
        tr.tendon_length.push(lt);
    }
}
