//! The observation: one table of components, each with its name and bounds.
//!
//! An env observes its state in the layout of `crate::model` (θ, θ̇, the fibre lengths, the
//! activations), delayed, with sensor noise, clipped into the bounds below; a task that observes
//! its target appends θ_target. The state itself is never clipped.

use crate::env::Task;

/// Largest observation length: the sensory model's 2 + 4 × 2 channels + target
/// (`env::sensing`; the state observation has at most 6 states + target).
pub const MAX_OBS: usize = 11;

/// Observation bounds per kind of component (SI units): θ and θ_target (rad).
pub const OBS_THETA: (f64, f64) = (-0.5, 0.5);
/// θ̇ (rad/s).
pub const OBS_OMEGA: (f64, f64) = (-10.0, 10.0);
/// Fibre lengths (m).
pub const OBS_FIBER: (f64, f64) = (0.0, 0.25);
/// Activations.
pub const OBS_ACT: (f64, f64) = (0.0, 1.0);

/// Bounds of observation component j with `muscles` muscles: θ, θ̇, the fibre lengths, the
/// activations, then the target angle.
#[inline]
pub fn obs_bound(j: usize, muscles: usize) -> (f64, f64) {
    match j {
        0 => OBS_THETA,
        1 => OBS_OMEGA,
        j if j < 2 + muscles => OBS_FIBER,
        j if j < 2 + 2 * muscles => OBS_ACT,
        _ => OBS_THETA,
    }
}

/// One observation component: its name and bounds.
#[derive(Debug, Clone, PartialEq)]
pub struct ObsComponent {
    pub name: String,
    pub low: f64,
    pub high: f64,
}

/// The observation components of `task`, in order.
pub fn obs_table(task: Task) -> Vec<ObsComponent> {
    let muscles = task.variant().muscles().len();
    task.obs_names()
        .into_iter()
        .enumerate()
        .map(|(j, name)| {
            let (low, high) = obs_bound(j, muscles);
            ObsComponent { name, low, high }
        })
        .collect()
}
