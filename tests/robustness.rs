//! One 10 ms control step (`Model::advance`, default `IntegratorOptions`) from random states and
//! excitations over the whole admissible box, for the SOL, MG and MG+SOL models, with the default
//! fibre damping and with none. Every step must end finite, inside the admissible set (a ∈ [0, 1],
//! l_m ≥ MIN_FIBER_RATIO l_m0), without a panic and without an integrator failure
//! (`StepStats.failures == 0`: a failure holds the state instead of advancing it).
//!
//! The box: θ ∈ [−0.2, 0.4] rad, θ̇ ∈ [−3, 3] rad/s, l_m ∈ [0.4, 1.8] l_m0, a ∈ [0, 1],
//! u ∈ [0, 1], T_d ∈ [−5, 5] N m, with shares of samples exactly at l_m = 0.4, 1.8 and 0.46 l_m0
//! (the last near the asymmetric Gaussian's zero), at a = 0, at u = 0 and u = 1, and with a slack
//! tendon (l_mt(θ) − l_m cos α < l_t0).

use nalgebra::SVector;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use swaygym::model::MIN_FIBER_RATIO;
use swaygym::model::{act, fiber, Model, OMEGA, THETA};
use swaygym::model::{ModelConfig, ModelSize, Variant};
use swaygym::muscle::MuscleTendonUnit;
use swaygym::solve::{IntegratorOptions, Method, StepStats};

/// Samples per model with the default fibre damping (the test profile is optimised, see
/// Cargo.toml, so 10^5 per model take a few seconds).
const SAMPLES: usize = 100_000;
/// Well-posed points per model for the fibre_damping = 0 runs.
const SAMPLES_UNDAMPED: usize = 100_000;
const CONTROL_STEP: f64 = 0.01;

/// Tendon length l_mt(θ) − l_m cos α of a unit (m).
fn tendon_length(unit: &MuscleTendonUnit, theta: f64, lm: f64) -> f64 {
    unit.eval(theta, lm, 0.0, 0.0).tendon_length
}

/// Shortest fibre with a slack tendon at θ, from l_m cos α = sqrt(l_m² − (l_m0 sin α_0)²)
/// (eq. 4.10 at constant thickness) = l_mt(θ) − l_t0; 0 if the tendon is slack for any fibre.
fn slack_fiber_length(unit: &MuscleTendonUnit, theta: f64) -> f64 {
    let p = &unit.p;
    let proj = unit.geometry.lever(theta).length - p.lt0;
    if proj <= 0.0 {
        return 0.0;
    }
    let h = p.lm0 * p.alpha0.sin();
    (proj * proj + h * h).sqrt()
}

#[derive(Debug, Default)]
struct Counts {
    samples: usize,
    fiber_at_ends: usize,
    fiber_at_fl_zero: usize,
    act_zero: usize,
    exc_zero: usize,
    exc_one: usize,
    slack: usize,
}

/// A unit-wise acceptance test on (unit, θ, l_m, a), and whether it admits slack tendons.
#[derive(Clone, Copy)]
struct UnitFilter {
    accept: fn(&MuscleTendonUnit, f64, f64, f64) -> bool,
    slack: bool,
}

const ANY_STATE: UnitFilter = UnitFilter {
    accept: |_, _, _, _| true,
    slack: true,
};

/// A fibre length drawn over [0.4, 1.8] l_m0, one in twenty exactly at each end and at 0.46.
fn draw_fiber(rng: &mut ChaCha8Rng, lm0: f64) -> f64 {
    match rng.random_range(0..20) {
        0 => 0.4 * lm0,
        1 => 1.8 * lm0,
        2 => 0.46 * lm0,
        _ => rng.random_range(0.4..=1.8) * lm0,
    }
}

/// A value in [0, 1], one in ten exactly 0 and one in ten exactly 1.
fn draw_unit_interval(rng: &mut ChaCha8Rng) -> f64 {
    match rng.random_range(0..10) {
        0 => 0.0,
        1 => 1.0,
        _ => rng.random_range(0.0..=1.0),
    }
}

/// A state, excitation and disturbance torque drawn over the box. Each unit's (l_m, a) is drawn
/// again until `unit_ok` accepts it (θ too, if a unit finds no acceptable draw at that θ).
fn sample<const M: usize, const N: usize>(
    m: &Model<M, N>,
    rng: &mut ChaCha8Rng,
    counts: &mut Counts,
    unit_ok: UnitFilter,
) -> (SVector<f64, N>, SVector<f64, M>, f64) {
    let mut y = SVector::<f64, N>::zeros();
    let mut u = SVector::<f64, M>::zeros();
    // One sample in six puts the tendon of one unit slack (where the filter admits slack).
    let force_slack = unit_ok.slack && rng.random_bool(1.0 / 6.0);
    let slack_unit = rng.random_range(0..M);
    let mut attempts = 0;
    'draw: loop {
        attempts += 1;
        assert!(attempts < 100_000, "no acceptable state drawn");
        y[THETA] = rng.random_range(-0.2..0.4);
        let slack_unit_lm0 = m.units[slack_unit].p.lm0;
        if force_slack && slack_fiber_length(&m.units[slack_unit], y[THETA]) > 1.79 * slack_unit_lm0
        {
            continue;
        }
        for i in 0..M {
            let unit = &m.units[i];
            let lm0 = unit.p.lm0;
            let mut tries = 0;
            loop {
                y[fiber::<M>(i)] = draw_fiber(rng, lm0);
                if force_slack && i == slack_unit {
                    let lo = (slack_fiber_length(unit, y[THETA]) * (1.0 + 1e-9)).max(0.4 * lm0);
                    y[fiber::<M>(i)] = rng.random_range(lo..=1.8 * lm0);
                }
                y[act::<M>(i)] = draw_unit_interval(rng);
                if (unit_ok.accept)(unit, y[THETA], y[fiber::<M>(i)], y[act::<M>(i)]) {
                    break;
                }
                tries += 1;
                if tries == 200 {
                    continue 'draw;
                }
            }
        }
        break;
    }
    y[OMEGA] = rng.random_range(-3.0..3.0);
    for i in 0..M {
        let lm0 = m.units[i].p.lm0;
        u[i] = draw_unit_interval(rng);
        let drawn = y[fiber::<M>(i)];
        counts.fiber_at_ends += usize::from(drawn == 0.4 * lm0 || drawn == 1.8 * lm0);
        counts.fiber_at_fl_zero += usize::from(drawn == 0.46 * lm0);
        counts.act_zero += usize::from(y[act::<M>(i)] == 0.0);
        counts.exc_zero += usize::from(u[i] == 0.0);
        counts.exc_one += usize::from(u[i] == 1.0);
    }
    if (0..M).any(|i| tendon_length(&m.units[i], y[THETA], y[fiber::<M>(i)]) < m.units[i].p.lt0) {
        counts.slack += 1;
    }
    counts.samples += 1;
    (y, u, rng.random_range(-5.0..=5.0))
}

/// Advance one control step from each of `samples` random points (each unit's state accepted by
/// `unit_ok`); assert the outcome of every step and return the summed work counters and what
/// the draws hit.
fn run_box<const M: usize, const N: usize>(
    name: &str,
    m: &Model<M, N>,
    seed: u64,
    samples: usize,
    unit_ok: UnitFilter,
    opts: IntegratorOptions,
) -> (StepStats, Counts)
where
    Model<M, N>: ModelSize<M, N>,
{
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut total = StepStats::default();
    let mut counts = Counts::default();
    let mut failed: Vec<String> = Vec::new();
    let start = std::time::Instant::now();
    for _ in 0..samples {
        let (y0, u, td) = sample(m, &mut rng, &mut counts, unit_ok);
        let mut z = m.integrand(y0, &opts);
        let mut stats = StepStats::default();
        m.advance(&mut z, &u, td, CONTROL_STEP, &opts, &mut stats);
        let here = || {
            format!(
                "{name}: from y = {:?}, u = {:?}, T_d = {td}",
                y0.as_slice(),
                u.as_slice()
            )
        };
        assert!(
            z.y.iter().chain(z.k.iter()).all(|v| v.is_finite()),
            "{}: non-finite y = {:?}, k = {:?}",
            here(),
            z.y.as_slice(),
            z.k.as_slice()
        );
        for i in 0..M {
            let a = z.y[act::<M>(i)];
            assert!((0.0..=1.0).contains(&a), "{}: a_{i} = {a}", here());
            let floor = MIN_FIBER_RATIO * m.units[i].p.lm0;
            let lm = z.y[fiber::<M>(i)];
            assert!(lm >= floor, "{}: l_m,{i} = {lm}", here());
        }
        if stats.failures > 0 && failed.len() < 5 {
            failed.push(here());
        }
        total.steps += stats.steps;
        total.residuals += stats.residuals;
        total.jacobians += stats.jacobians;
        total.splits += stats.splits;
        total.failures += stats.failures;
        total.projections += stats.projections;
    }
    eprintln!(
        "{name}: {samples} points, {:.2} s, {total:?}, {counts:?}",
        start.elapsed().as_secs_f64()
    );
    // ⌈10 ms / max_step⌉ integration steps per control step.
    let per_control = (0.01 / opts.max_step - 1e-9).ceil() as u64;
    assert_eq!(total.steps, per_control * samples as u64);
    assert_eq!(
        total.failures, 0,
        "{name}: integrator failures, e.g. {failed:#?}"
    );
    (total, counts)
}

/// The samples hit every special value they are meant to.
fn check_counts(name: &str, c: &Counts, muscles: usize) {
    let n = c.samples * muscles;
    assert!(c.fiber_at_ends * 20 > n, "{name}: {c:?}");
    assert!(c.fiber_at_fl_zero * 40 > n, "{name}: {c:?}");
    assert!(
        c.act_zero * 20 > n && c.exc_zero * 20 > n && c.exc_one * 20 > n,
        "{name}: {c:?}"
    );
    assert!(c.slack * 5 > c.samples, "{name}: {c:?}");
}

fn check_default<const M: usize, const N: usize>(name: &str, m: &Model<M, N>, seed: u64)
where
    Model<M, N>: ModelSize<M, N>,
{
    let (_, counts) = run_box(
        name,
        m,
        seed,
        SAMPLES,
        ANY_STATE,
        IntegratorOptions::default(),
    );
    check_counts(name, &counts, M);
}

/// The selectable Rosenbrock method from the same box: every step finite and admissible, no
/// failure (its error estimate splits the hard ones).
#[test]
fn rodas3_one_step_from_anywhere_in_the_box() {
    let opts = IntegratorOptions {
        method: Method::Rodas3,
        ..IntegratorOptions::default()
    };
    let single = ModelConfig::new(Variant::Sol).build_single().unwrap();
    let (_, counts) = run_box("SOL, rodas3", &single, 104, SAMPLES, ANY_STATE, opts);
    check_counts("SOL, rodas3", &counts, 1);
    let pair = ModelConfig::new(Variant::MgSol).build_pair().unwrap();
    let (_, counts) = run_box("MG+SOL, rodas3", &pair, 105, SAMPLES, ANY_STATE, opts);
    check_counts("MG+SOL, rodas3", &counts, 2);
}

#[test]
fn sol_one_step_from_anywhere_in_the_box() {
    let m = ModelConfig::new(Variant::Sol).build_single().unwrap();
    check_default("SOL", &m, 101);
}

#[test]
fn mg_one_step_from_anywhere_in_the_box() {
    let m = ModelConfig::new(Variant::Mg).build_single().unwrap();
    check_default("MG", &m, 102);
}

#[test]
fn pair_one_step_from_anywhere_in_the_box() {
    let m = ModelConfig::new(Variant::MgSol).build_pair().unwrap();
    check_default("MG+SOL", &m, 103);
}

/// Well posed without fibre damping, as the brief states it: the unit active (a > 0.05) with a
/// taut tendon; and in addition what the index-1 DAE needs for a consistent initial fibre
/// velocity: a·f_l > 0 (l_m above the force-length zero) and a root of the balance
/// R(l̇_m) = 0 at a finite velocity, i.e. R(−V) > 0 > R(V) with V = 1000 l̇_max (R is
/// non-increasing in l̇_m). Without damping R is bounded in l̇_m (f_v ∈ (−a_f, f̄_l)), so a
/// tendon pulling harder than (a f_l f̄_l + f_p) cos α has no consistent state: about 70 % of
/// the states with a > 0.05 and a taut tendon are of that kind, and the integrator fails
/// (holds the state) on most of them.
fn well_posed_unit(unit: &MuscleTendonUnit, theta: f64, lm: f64, a: f64) -> bool {
    let fl = unit.force_length.eval(lm / unit.p.lm0).0;
    let v = 1000.0 * unit.vmax_abs;
    let r = |v: f64| unit.eval(theta, lm, v, a).residual;
    a > 0.05
        && tendon_length(unit, theta, lm) > unit.p.lt0
        && a * fl > 0.0
        && r(-v) > 0.0
        && r(v) < 0.0
}

const WELL_POSED: UnitFilter = UnitFilter {
    accept: well_posed_unit,
    slack: false,
};

#[test]
fn undamped_one_step_from_well_posed_states() {
    for (variant, seed) in [
        (Variant::Sol, 201),
        (Variant::Mg, 202),
        (Variant::MgSol, 203),
    ] {
        let mut c = ModelConfig::new(variant);
        c.set("fiber_damping", 0.0).unwrap();
        let name = format!("{}, fiber_damping = 0", variant.name());
        if variant == Variant::MgSol {
            let m = c.build_pair().unwrap();
            run_box(
                &name,
                &m,
                seed,
                SAMPLES_UNDAMPED,
                WELL_POSED,
                IntegratorOptions::default(),
            );
        } else {
            let m = c.build_single().unwrap();
            run_box(
                &name,
                &m,
                seed,
                SAMPLES_UNDAMPED,
                WELL_POSED,
                IntegratorOptions::default(),
            );
        }
    }
}
