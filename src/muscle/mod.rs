//! One muscle-tendon unit and the curves it is made of (Mohammed (2017), ch. 3-4): activation
//! dynamics, the active force-length curves, force-velocity, passive force, pennation, the tendon
//! and the ankle geometry. Each module holds the equations it is named after.

mod activation;
mod force_length;
mod force_velocity;
mod geometry;
mod passive_force;
mod pennation;
mod tendon;
mod unit;

pub use self::activation::*;
pub use self::force_length::*;
pub use self::force_velocity::*;
pub use self::geometry::*;
pub use self::passive_force::*;
pub use self::pennation::*;
pub use self::tendon::*;
pub use self::unit::*;
pub use crate::params::MuscleParams;
