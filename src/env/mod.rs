//! The RL environments: the tasks, their reward and episode ends, and the batch of envs stepped on
//! a rayon pool.

mod batch;
mod task;

pub use self::batch::*;
pub use self::task::*;
