//! Control (Mohammed (2017), ch. 6-7): LQR, the feedback delay, the disturbance torque, the
//! control laws and the closed-loop simulation.

mod delay;
mod disturbance;
mod law;
mod lqr;
mod plant;
mod simulate;

pub use self::delay::*;
pub use self::disturbance::*;
pub use self::law::*;
pub use self::lqr::*;
pub use self::plant::*;
pub use self::simulate::*;
