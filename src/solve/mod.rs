//! The solvers, knowing no model: fixed-step implicit integration of an [`ImplicitSystem`]
//! F(ẏ, y; input) = 0 with stiffly accurate, L-stable SDIRK methods (SDIRK3, the default; SDIRK2,
//! backward Euler) or the linearly implicit Rosenbrock method Rodas3, and Newton's method.
//! The methods are tested on the Prothero–Robinson problem (`tests/solver_order.rs`) as well as
//! on the model.

mod lanes;
mod method;
pub mod newton;
mod options;
mod prothero_robinson;
mod rosenbrock;
mod sdirk;
mod stats;
mod step;
mod system;
mod tableau;

pub use self::lanes::{advance_lanes, Lane, LaneSystem};
pub use self::method::*;
pub use self::options::*;
pub use self::prothero_robinson::*;
pub use self::rosenbrock::*;
pub use self::sdirk::*;
pub use self::stats::*;
pub use self::step::{advance, start};
pub use self::system::*;
pub use self::tableau::*;
