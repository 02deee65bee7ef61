//! SwayGym core: a single inverted pendulum about the ankle held up by Hill-type calf muscles
//! (medial gastrocnemius and soleus), after the thesis (Mohammed 2017: G. A. Mohammed, *Modelling,
//! Analysis and Feedback Control Design for Upright Standing Sways*, PhD thesis, University of
//! Hull, 2017; ch. 4-7, app. B-D). The muscle-tendon balance is integrated as an implicit ODE F(ẏ, y, u) = 0.
//!
//! Folders by what they model, each a set of private modules whose API its `mod.rs` re-exports:
//!
//! - [`muscle`]: the muscle-tendon unit and its curves (activation, force-length, force-velocity,
//!   passive force, pennation, tendon, geometry);
//! - [`model`]: the state layout, the body, the configuration, the implicit residual, its
//!   equilibria and linearisation, and the two model sizes;
//! - [`solve`]: the solvers, generic over an implicit system and knowing no model;
//! - [`control`]: LQR, the delay, the disturbance, the control laws, the control step and the
//!   closed-loop simulation;
//! - [`env`]: the RL tasks, one env, and the batch of envs on a thread pool;
//! - `python` (feature `python`): the bindings, the only code that needs pyo3.
//!
//! Each thesis equation lives in one module named after its physics (docs/model.md maps them).

pub mod control;
pub mod env;
pub mod error;
pub mod lanes;
pub mod model;
pub mod muscle;
mod params;
#[cfg(feature = "python")]
mod python;
pub mod solve;

pub use crate::params::ParamInfo;
