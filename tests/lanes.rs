//! The lane path against the scalar path (issue 20): four randomised subjects as lanes
//! (`ModelLanes`) give the scalar residual and Jacobians to 1e-12 relative at random states (and
//! the f64 instance of the generic physics is the scalar model's, bit for bit); a lane SDIRK step
//! (`solve::advance_lanes`) from the scalar state gives the scalar step to 1e-12 relative over
//! a few hundred random-excitation steps; and trajectories integrated on either path stay close.

use nalgebra::SVector;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use swaygym::env::{default_ranges, Subject, Task};
use swaygym::lanes::{F64x4, LANES};
use swaygym::model::{act, fiber, residual, Model, ModelConfig, ModelLanes, ModelSize, Variant};
use swaygym::model::{OMEGA, THETA};
use swaygym::solve::{
    advance_lanes, ImplicitSystem, Integrand, IntegratorOptions, Lane, LaneSystem, StepStats,
};

/// Four subjects drawn from the default ranges (App. C) on top of the base MG+SOL subject.
fn subjects(seed: u64) -> Vec<Subject<2, 6>> {
    let base = Subject::<2, 6>::new(
        Task::QuietStanding,
        ModelConfig::new(Variant::MgSol),
        0.0,
        0.64,
    )
    .expect("base subject");
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..LANES)
        .map(|_| {
            base.draw(Task::QuietStanding, &default_ranges(), &mut rng)
                .0
        })
        .collect()
}

fn lanes_of<const R: usize>(x: [SVector<f64, R>; LANES]) -> SVector<F64x4, R> {
    SVector::from_fn(|e, _| F64x4(std::array::from_fn(|l| x[l][e])))
}

/// |a − b| / max(|b|, 1): relative where the value is at least 1 in its unit, absolute below.
fn rel(a: f64, b: f64) -> f64 {
    rel_to(a, b, 1.0)
}

/// |a − b| / max(|b|, `size`), with `size` the size of the terms that sum to b: the torque row
/// (eq. 5.9) sums torques of the order of ḡ (hundreds of N m) into a residual that can be far
/// smaller.
fn rel_to(a: f64, b: f64, size: f64) -> f64 {
    (a - b).abs() / b.abs().max(size)
}

/// A random state about the subject's reference equilibrium, with random rates.
fn random_state(
    m: &Model<2, 6>,
    y0: &SVector<f64, 6>,
    rng: &mut ChaCha8Rng,
) -> (SVector<f64, 6>, SVector<f64, 6>) {
    let mut y = *y0;
    let mut k = SVector::<f64, 6>::zeros();
    y[THETA] += rng.random_range(-0.15..0.15);
    y[OMEGA] = rng.random_range(-1.0..1.0);
    k[THETA] = y[OMEGA];
    k[OMEGA] = rng.random_range(-5.0..5.0);
    for i in 0..2 {
        let u = &m.units[i];
        y[fiber::<2>(i)] *= rng.random_range(0.7..1.3);
        y[act::<2>(i)] = rng.random_range(0.0..1.0);
        k[fiber::<2>(i)] = rng.random_range(-0.5..0.5) * u.vmax_abs;
        k[act::<2>(i)] = rng.random_range(-20.0..20.0);
    }
    (y, k)
}

#[test]
fn lane_residual_and_jacobians_match_the_scalar_ones() {
    let mut worst = (0.0f64, 0.0f64);
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    for seed in 0..25 {
        let s = subjects(seed);
        let models: [&Model<2, 6>; LANES] = std::array::from_fn(|l| &s[l].model);
        let lanes = ModelLanes::new(models).expect("asymmetric Gaussian subjects");
        for _ in 0..40 {
            let st: Vec<_> = (0..LANES)
                .map(|l| random_state(models[l], &s[l].reference.state, &mut rng))
                .collect();
            let u: [SVector<f64, 2>; LANES] =
                std::array::from_fn(|_| SVector::from_fn(|_, _| rng.random_range(0.0..1.0)));
            let td: [f64; LANES] = std::array::from_fn(|_| rng.random_range(-2.0..2.0));
            let ky = (
                lanes_of(std::array::from_fn(|l| st[l].1)),
                lanes_of(std::array::from_fn(|l| st[l].0)),
            );
            let input = (lanes_of(u), F64x4(td));
            let f = LaneSystem::<6>::residual(&lanes, &ky.0, &ky.1, &input);
            let (f_k, f_y) = LaneSystem::<6>::jacobian(&lanes, &ky.0, &ky.1, &input);
            for l in 0..LANES {
                let (y, k) = st[l];
                let want = models[l].residual(&k, &y, &u[l], td[l]);
                // The f64 instance of the generic residual is the scalar model's, bit for bit.
                let generic = residual(models[l], &k, &y, &u[l], td[l]);
                assert_eq!(generic.map(f64::to_bits), want.map(f64::to_bits));
                let jac = ImplicitSystem::jacobian(models[l], &k, &y, &(u[l], td[l]));
                for e in 0..6 {
                    let size = if e == OMEGA { models[l].body.gbar } else { 1.0 };
                    worst.0 = worst.0.max(rel_to(f[e].lane(l), want[e], size));
                    for c in 0..6 {
                        let (a, b) = (f_k[(e, c)].lane(l), jac.f_k[(e, c)]);
                        worst.1 = worst.1.max(rel_to(a, b, size));
                        let (a, b) = (f_y[(e, c)].lane(l), jac.f_y[(e, c)]);
                        worst.1 = worst.1.max(rel_to(a, b, size));
                    }
                }
            }
        }
    }
    println!(
        "lane vs scalar: residual {:.2e}, Jacobians {:.2e} (relative; the torque row to ḡ)",
        worst.0, worst.1
    );
    assert!(worst.0 <= 1e-12 && worst.1 <= 1e-12, "{worst:?}");
}

/// One control step (10 ms) of four envs' states on the lanes.
fn lane_step(
    models: [&Model<2, 6>; LANES],
    zs: &mut [Integrand<6>; LANES],
    u: &[SVector<f64, 2>; LANES],
    td: &[f64; LANES],
    stats: &mut [StepStats; LANES],
) {
    let opts = IntegratorOptions::default();
    let lanes = ModelLanes::new(models).expect("asymmetric Gaussian subjects");
    let input = (lanes_of(*u), F64x4(*td));
    let mut it_z = zs.iter_mut();
    let mut it_s = stats.iter_mut();
    let mut ls: [Option<Lane<'_, Model<2, 6>, 6>>; LANES] = std::array::from_fn(|l| {
        Some(Lane {
            sys: models[l],
            input: (u[l], td[l]),
            z: it_z.next().unwrap(),
            stats: it_s.next().unwrap(),
        })
    });
    advance_lanes(&lanes, &input, &mut ls, 0.01, &opts);
}

#[test]
fn a_lane_step_matches_the_scalar_step_from_the_same_state() {
    let opts = IntegratorOptions::default();
    let s = subjects(11);
    let models: [&Model<2, 6>; LANES] = std::array::from_fn(|l| &s[l].model);
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let mut zs: [Integrand<6>; LANES] =
        std::array::from_fn(|l| models[l].integrand(s[l].reference.state, &opts));
    let mut free = zs; // integrated on the lanes throughout
    let mut stats = [StepStats::default(); LANES];
    let mut scalar_stats = [StepStats::default(); LANES];
    let (mut worst, steps) = (0.0f64, 400);
    for _ in 0..steps {
        let u: [SVector<f64, 2>; LANES] =
            std::array::from_fn(|_| SVector::from_fn(|_, _| rng.random_range(0.0..1.0)));
        let td: [f64; LANES] = std::array::from_fn(|_| rng.random_range(-1.0..1.0));
        let mut lane = zs;
        lane_step(models, &mut lane, &u, &td, &mut stats);
        lane_step(
            models,
            &mut free,
            &u,
            &td,
            &mut [StepStats::default(); LANES],
        );
        for l in 0..LANES {
            models[l].advance(&mut zs[l], &u[l], td[l], 0.01, &opts, &mut scalar_stats[l]);
            for e in 0..6 {
                worst = worst.max(rel(lane[l].y[e], zs[l].y[e]));
                worst = worst.max(rel(lane[l].k[e], zs[l].k[e]));
            }
        }
    }
    let gap = (0..LANES)
        .map(|l| (free[l].y - zs[l].y).abs().max())
        .fold(0.0, f64::max);
    println!(
        "lane vs scalar step: max relative difference {worst:.2e} over {steps} steps; \
         trajectories {gap:.2e} apart at the end; residuals per step {:.2} (lanes), {:.2} (scalar)",
        stats.iter().map(|s| s.residuals).sum::<u64>() as f64 / (LANES * steps) as f64,
        scalar_stats.iter().map(|s| s.residuals).sum::<u64>() as f64 / (LANES * steps) as f64,
    );
    assert!(worst <= 1e-12, "{worst}");
    assert!(gap <= 1e-8, "{gap}");
}
