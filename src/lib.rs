//! SwayGym core: a single inverted pendulum about the ankle held up by Hill-type calf muscles
//! (medial gastrocnemius and soleus), after the thesis in `shared/seed/thesis.txt` (ch. 4-7,
//! app. B-D). The muscle-tendon balance is integrated as an implicit ODE F(ẏ, y, u) = 0.
//!
//! Modules are named after the physics they hold; each thesis equation lives in one of them.

pub mod activation;
pub mod batch;
pub mod body;
pub mod config;
pub mod control;
pub mod delay;
pub mod disturbance;
pub mod equilibrium;
pub mod error;
pub mod force_length;
pub mod force_velocity;
pub mod geometry;
pub mod integrator;
pub mod linearize;
pub mod lqr;
pub mod model;
pub mod muscle;
pub mod newton;
pub mod params;
pub mod passive_force;
pub mod pennation;
pub mod python;
pub mod simulate;
pub mod task;
pub mod tendon;
