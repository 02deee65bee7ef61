//! The RL environments: the tasks with their reward and episode ends, the expert that optimises it, the observation table, the sensory observation model,
//! the physical limit of a start, virtual subjects, one env ([`Env`]: reset, step, observe, info), and the batch of envs stepped
//! on a rayon pool.

mod batch;
mod environment;
mod expert;
mod lanes;
mod observation;
pub mod profile;
mod recovery;
mod sensing;
mod subject;
mod task;

pub use self::batch::*;
pub use self::environment::*;
pub use self::expert::*;
pub use self::lanes::steps_on_lanes;
pub use self::observation::*;
pub use self::recovery::*;
pub use self::sensing::*;
pub use self::subject::*;
pub use self::task::*;
