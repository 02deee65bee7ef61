//! Fixed-step integration: ⌈dt / max_step⌉ equal steps of the chosen method, each split in halves
//! recursively when it fails, then projected onto the admissible set.
//!
//! A failing step (Newton not converging, or Rodas3's local error estimate above
//! `IntegratorOptions::local_tol`) is split in halves, recursively, up to `max_split` times; at
//! the deepest split Rodas3 accepts any finite step. Where even that fails the state is held and
//! the step counted in `StepStats::failures`. Nothing in a step allocates.

use nalgebra::{Const, DimMin};

use super::options::IntegratorOptions;
use super::rosenbrock::try_rosenbrock;
use super::sdirk::try_sdirk;
use super::stats::StepStats;
use super::system::{ImplicitSystem, Integrand};

/// One step of size h from `z` with `opts.method`, or `None` when it fails.
fn try_step<S, const N: usize>(
    sys: &S,
    z: &Integrand<N>,
    input: &S::Input,
    h: f64,
    depth: u32,
    opts: &IntegratorOptions,
    stats: &mut StepStats,
) -> Option<Integrand<N>>
where
    S: ImplicitSystem<N>,
    Const<N>: DimMin<Const<N>, Output = Const<N>>,
{
    match opts.method.tableau() {
        Some(tab) => try_sdirk(sys, &tab, z, input, h, opts, stats),
        // At the deepest split the error estimate no longer rejects a (finite) step.
        None => try_rosenbrock(sys, z, input, h, depth < opts.max_split, opts, stats),
    }
}

pub(super) fn step_recursive<S, const N: usize>(
    sys: &S,
    z: &Integrand<N>,
    input: &S::Input,
    h: f64,
    depth: u32,
    opts: &IntegratorOptions,
    stats: &mut StepStats,
) -> Option<Integrand<N>>
where
    S: ImplicitSystem<N>,
    Const<N>: DimMin<Const<N>, Output = Const<N>>,
{
    if let Some(next) = try_step(sys, z, input, h, depth, opts, stats) {
        return Some(next);
    }
    if depth >= opts.max_split {
        return None;
    }
    stats.splits += 1;
    let mid = step_recursive(sys, z, input, 0.5 * h, depth + 1, opts, stats)?;
    step_recursive(sys, &mid, input, 0.5 * h, depth + 1, opts, stats)
}

/// The integration state that starts `opts.method` at y (`ImplicitSystem::start`: consistent
/// rates for the linearly implicit Rodas3, Newton's guess for SDIRK).
pub fn start<S, const N: usize>(
    sys: &S,
    y: nalgebra::SVector<f64, N>,
    opts: &IntegratorOptions,
) -> Integrand<N>
where
    S: ImplicitSystem<N>,
{
    sys.start(y, opts.method.tableau().is_none())
}

/// Advance `z` by `dt` seconds at constant `input`, in ⌈dt / max_step⌉ equal steps.
pub fn advance<S, const N: usize>(
    sys: &S,
    z: &mut Integrand<N>,
    input: &S::Input,
    dt: f64,
    opts: &IntegratorOptions,
    stats: &mut StepStats,
) where
    S: ImplicitSystem<N>,
    Const<N>: DimMin<Const<N>, Output = Const<N>>,
{
    let n = (dt / opts.max_step - 1e-9).ceil().max(1.0) as usize;
    let h = dt / n as f64;
    for _ in 0..n {
        stats.steps += 1;
        match step_recursive(sys, z, input, h, 0, opts, stats) {
            Some(next) => *z = next,
            None => {
                // Hold the state; restart from consistent rates next time.
                stats.failures += 1;
                *z = start(sys, z.y, opts);
            }
        }
        if sys.project(z) {
            stats.projections += 1;
        }
    }
}
