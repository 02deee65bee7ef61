//! One SDIRK step of four systems at once, their residuals and Jacobians evaluated as lanes
//! ([`LaneSystem`], [`F64x4`]) and everything else per lane: each lane runs its own simplified
//! Newton (its own iteration count, its own decision to refresh the iteration matrix, its own LU
//! in scalar nalgebra), and a lane that has converged is frozen (its K no longer changes). A lane
//! whose step fails (Newton does not converge, a singular matrix, a non-finite increment) redoes
//! that step on the scalar path (`step_recursive`, with its splitting), which depends on that
//! lane alone. So a lane's result depends on its own system, state and input only, never on its
//! neighbours: the lane arithmetic is element-wise, and every decision is the lane's.
//!
//! The lanes agree with [`super::advance`] to rounding: the lane `exp` and `sin_cos`
//! (`crate::lanes`) are within about 1 ulp of libm's, not libm's, so a lane step and a scalar step
//! from the same state differ by about 1e-15 relative (`tests/lanes.rs` holds them to 1e-12).

use nalgebra::{Const, DimMin, SMatrix, SVector, LU};

use super::options::IntegratorOptions;
use super::stats::StepStats;
use super::step::{start, step_recursive};
use super::system::{ImplicitSystem, Integrand};
use super::tableau::Tableau;
use crate::lanes::{F64x4, Real, LANES};

/// Four implicit systems F(ẏ, y; input) = 0 as lanes: the residual and its Jacobians over
/// [`F64x4`].
pub trait LaneSystem<const N: usize> {
    /// The four inputs as lanes.
    type Input;

    /// F(k, y; input), lane by lane.
    fn residual(
        &self,
        k: &SVector<F64x4, N>,
        y: &SVector<F64x4, N>,
        input: &Self::Input,
    ) -> SVector<F64x4, N>;

    /// F_K and F_y at (k, y), lane by lane.
    fn jacobian(
        &self,
        k: &SVector<F64x4, N>,
        y: &SVector<F64x4, N>,
        input: &Self::Input,
    ) -> (SMatrix<F64x4, N, N>, SMatrix<F64x4, N, N>);
}

/// One lane's system, its input, its integration state and its counters.
pub struct Lane<'a, S: ImplicitSystem<N>, const N: usize> {
    pub sys: &'a S,
    pub input: S::Input,
    pub z: &'a mut Integrand<N>,
    pub stats: &'a mut StepStats,
}

/// The lanes' vector of `x(l)` (lane `l` of a value).
#[inline(always)]
fn gather<const N: usize>(x: impl Fn(usize) -> SVector<f64, N>) -> SVector<F64x4, N> {
    let v: [SVector<f64, N>; LANES] = std::array::from_fn(x);
    SVector::from_fn(|e, _| F64x4(std::array::from_fn(|l| v[l][e])))
}

/// Lane `l` of `x`.
#[inline(always)]
fn lane<const R: usize, const C: usize>(x: &SMatrix<F64x4, R, C>, l: usize) -> SMatrix<f64, R, C> {
    x.map(|v| v.lane(l))
}

/// Advance every lane in `lanes` (`None`: a masked lane, whose arithmetic is done and dropped)
/// by `dt` at constant input, as [`super::advance`] does: ⌈dt / max_step⌉ equal steps, each
/// tried on the lanes and, where a lane fails, redone on the scalar path; then projected.
/// `opts.method` must be an SDIRK method; at least one lane must be `Some`.
///
/// Always inlined, as everything it calls on the lanes is, so that a caller compiled for AVX2
/// (`pulp::Arch::dispatch`, `model::ModelSize::advance_lanes`) runs it all on AVX2.
#[inline(always)]
pub fn advance_lanes<L, S, const N: usize>(
    sys: &L,
    input: &L::Input,
    lanes: &mut [Option<Lane<'_, S, N>>; LANES],
    dt: f64,
    opts: &IntegratorOptions,
) where
    L: LaneSystem<N>,
    S: ImplicitSystem<N>,
    Const<N>: DimMin<Const<N>, Output = Const<N>>,
{
    let tab = opts
        .method
        .tableau()
        .expect("the lane step is an SDIRK method");
    let n = (dt / opts.max_step - 1e-9).ceil().max(1.0) as usize;
    let h = dt / n as f64;
    let first = lanes
        .iter()
        .position(Option::is_some)
        .expect("an active lane");
    for _ in 0..n {
        let next = try_sdirk_lanes(sys, input, &tab, lanes, first, h, opts);
        for (lane, next) in lanes.iter_mut().zip(next) {
            let Some(lane) = lane else { continue };
            lane.stats.steps += 1;
            let next = next
                .or_else(|| step_recursive(lane.sys, lane.z, &lane.input, h, 0, opts, lane.stats));
            match next {
                Some(next) => *lane.z = next,
                None => {
                    // Hold the state; restart from consistent rates next time (as `advance`).
                    lane.stats.failures += 1;
                    *lane.z = start(lane.sys, lane.z.y, opts);
                }
            }
            if lane.sys.project(lane.z) {
                lane.stats.projections += 1;
            }
        }
    }
}

/// Where each lane's Newton iteration stands.
#[derive(Clone, Copy, PartialEq)]
enum Newton {
    Iterating,
    Converged,
    Failed,
}

/// One SDIRK step of size h on the lanes: each lane's next state, or `None` where it failed.
#[inline(always)]
fn try_sdirk_lanes<L, S, const N: usize>(
    sys: &L,
    input: &L::Input,
    tab: &Tableau,
    lanes: &mut [Option<Lane<'_, S, N>>; LANES],
    first: usize,
    h: f64,
    opts: &IntegratorOptions,
) -> [Option<Integrand<N>>; LANES]
where
    L: LaneSystem<N>,
    S: ImplicitSystem<N>,
    Const<N>: DimMin<Const<N>, Output = Const<N>>,
{
    let hg = h * tab.gamma;
    let z = |l: usize| -> &Integrand<N> {
        &*lanes[l]
            .as_ref()
            .unwrap_or(lanes[first].as_ref().unwrap())
            .z
    };
    let (y0, mut k) = (gather(|l| z(l).y), gather(|l| z(l).k));
    let tol_inv: [SVector<f64, N>; LANES] = std::array::from_fn(|l| {
        let sys = lanes[l]
            .as_ref()
            .unwrap_or(lanes[first].as_ref().unwrap())
            .sys;
        sys.scale().map(|s| 1.0 / (s * opts.newton_tol))
    });
    let mut state = [Newton::Iterating; LANES];
    for (s, lane) in state.iter_mut().zip(lanes.iter()) {
        if lane.is_none() {
            *s = Newton::Failed;
        }
    }
    let mut lu = [None, None, None, None];
    refresh_matrices(sys, &k, &y0, input, hg, lanes, &[true; LANES], &mut lu);
    let mut ks = [SVector::<F64x4, N>::from_element(F64x4::default()); 3];
    let mut y_stage = y0;
    for i in 0..tab.stages {
        let mut base = y0;
        for (j, kj) in ks.iter().enumerate().take(i) {
            base += kj * F64x4::splat(h * tab.a[i][j]);
        }
        for s in state.iter_mut().filter(|s| **s == Newton::Converged) {
            *s = Newton::Iterating;
        }
        let stage = StageLanes {
            base: &base,
            hg,
            tol_inv: &tol_inv,
        };
        stage.solve(
            sys,
            input,
            &mut k,
            &mut lu,
            &mut state,
            lanes,
            opts.max_newton,
        );
        y_stage = base + k * F64x4::splat(hg);
        ks[i] = k;
    }
    std::array::from_fn(|l| {
        (state[l] == Newton::Converged).then(|| Integrand {
            y: lane(&y_stage, l),
            k: lane(&k, l),
        })
    })
}

/// Per lane, the LU factors of its iteration matrix F_K + hγ F_y.
type Factors<const N: usize> = [Option<LU<f64, Const<N>, Const<N>>>; LANES];

/// Set `lu` to the LU factors of F_K + hγ F_y at (k, y) in the active lanes where `refresh` is
/// set, each counted in its lane's `jacobians`.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn refresh_matrices<L, S, const N: usize>(
    sys: &L,
    k: &SVector<F64x4, N>,
    y: &SVector<F64x4, N>,
    input: &L::Input,
    hg: f64,
    lanes: &mut [Option<Lane<'_, S, N>>; LANES],
    refresh: &[bool; LANES],
    lu: &mut Factors<N>,
) where
    L: LaneSystem<N>,
    S: ImplicitSystem<N>,
    Const<N>: DimMin<Const<N>, Output = Const<N>>,
{
    let (f_k, f_y) = sys.jacobian(k, y, input);
    for l in 0..LANES {
        if let Some(lane) = lanes[l].as_mut().filter(|_| refresh[l]) {
            lane.stats.jacobians += 1;
            lu[l] = Some((self::lane(&f_k, l) + self::lane(&f_y, l) * hg).lu());
        }
    }
}

/// One implicit stage on the lanes: each iterating lane's K with F(K, base + hγ K) = 0.
struct StageLanes<'a, const N: usize> {
    base: &'a SVector<F64x4, N>,
    hg: f64,
    tol_inv: &'a [SVector<f64, N>; LANES],
}

impl<const N: usize> StageLanes<'_, N>
where
    Const<N>: DimMin<Const<N>, Output = Const<N>>,
{
    /// `newton::Stage::solve` lane by lane: the iterating lanes of `state` end `Converged` or
    /// `Failed`; `k` and `lu` are updated in place.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn solve<L: LaneSystem<N>, S: ImplicitSystem<N>>(
        &self,
        sys: &L,
        input: &L::Input,
        k: &mut SVector<F64x4, N>,
        lu: &mut Factors<N>,
        state: &mut [Newton; LANES],
        lanes: &mut [Option<Lane<'_, S, N>>; LANES],
        max_iter: usize,
    ) {
        let hg = self.hg;
        let mut prev = [f64::INFINITY; LANES];
        for it in 0..max_iter {
            if !state.contains(&Newton::Iterating) {
                return;
            }
            let f = sys.residual(k, &(self.base + *k * F64x4::splat(hg)), input);
            let mut refresh = [false; LANES];
            for l in 0..LANES {
                let Some(lane) = lanes[l].as_mut().filter(|_| state[l] == Newton::Iterating) else {
                    continue;
                };
                lane.stats.residuals += 1;
                let solved = lu[l].as_ref().and_then(|lu| lu.solve(&(-lane_of(&f, l))));
                let Some(dk) = solved else {
                    state[l] = Newton::Failed;
                    continue;
                };
                for e in 0..N {
                    k[e].0[l] += dk[e];
                }
                let norm = (dk * hg).component_mul(&self.tol_inv[l]).amax();
                if !norm.is_finite() {
                    state[l] = Newton::Failed;
                } else if norm <= 1.0 {
                    state[l] = Newton::Converged;
                } else if it > 0 && norm > 0.25 * prev[l] {
                    // Refresh the iteration matrix when simplified Newton contracts slowly.
                    refresh[l] = true;
                }
                prev[l] = norm;
            }
            if refresh.contains(&true) {
                let y = self.base + *k * F64x4::splat(hg);
                refresh_matrices(sys, k, &y, input, hg, lanes, &refresh, lu);
            }
        }
        for s in state.iter_mut().filter(|s| **s == Newton::Iterating) {
            *s = Newton::Failed;
        }
    }
}

/// Lane `l` of a vector.
#[inline(always)]
fn lane_of<const N: usize>(x: &SVector<F64x4, N>, l: usize) -> SVector<f64, N> {
    lane(x, l)
}
