//! SwayGym core: a single inverted pendulum about the ankle held up by Hill-type calf muscles
//! (medial gastrocnemius and soleus), after the thesis in Mohammed (2017) (ch. 4-7,
//! app. B-D). The muscle-tendon balance is integrated as an implicit ODE F(ẏ, y, u) = 0.
//!
//! Modules are named after the physics they hold; each thesis equation lives in one of them.

pub mod control;
pub mod env;
pub mod error;
pub mod model;
pub mod muscle;
mod params;
#[cfg(feature = "python")]
mod python;
pub mod solve;

pub use crate::params::ParamInfo;
