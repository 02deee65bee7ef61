//! The postural model (Mohammed (2017), ch. 4-5 and 7.1): the state layout, the body, the model
//! configuration and its tuning, the implicit residual F(ẏ, y, u) = 0, its equilibria and its
//! linearisation.

mod body;
mod config;
mod equilibrium;
mod lanes;
mod layout;
mod linearization;
mod report;
mod residual;
mod size;
mod system;

pub use self::body::*;
pub use self::config::*;
pub use self::equilibrium::*;
pub use self::lanes::ModelLanes;
pub use self::layout::*;
pub use self::linearization::*;
pub use self::report::*;
pub use self::residual::*;
pub use self::size::ModelSize;
pub use self::system::*;
pub use crate::params::BodyParams;
