//! Cost of one 10 ms control step of the MG+SOL model (`Model::advance`, dt = 0.01 s, default
//! `IntegratorOptions`: SDIRK3, two 5 ms steps) from its a_MG = 0.12 equilibrium perturbed
//! slightly, with excitations near the equilibrium's; and of the residual and the residual with
//! its analytic Jacobians alone, the floor under every Newton iteration.
//!
//! Run with `cargo bench --features bench --bench step` (or `-- --quick` for a short run).

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use nalgebra::SVector;
use swaygym::model::{act, fiber, Model, OMEGA, THETA};
use swaygym::model::{ModelConfig, ModelSize, Variant};
use swaygym::muscle::Branch;
use swaygym::solve::{IntegratorOptions, StepStats};

/// The equilibrium at a_MG = 0.12 with a small perturbation of every state, and excitations
/// 0.01 above the equilibrium's (so both muscles activate).
fn start(m: &Model<2, 6>) -> (SVector<f64, 6>, SVector<f64, 2>) {
    let e = m.equilibrium(0.12).expect("equilibrium at a_MG = 0.12");
    let mut y = e.state;
    y[THETA] += 0.002;
    y[OMEGA] += 0.01;
    for i in 0..2 {
        y[fiber::<2>(i)] *= 1.0 + 1e-3;
        y[act::<2>(i)] += 0.005;
    }
    let u = e.excitation.add_scalar(0.01);
    (y, u)
}

fn bench_step(c: &mut Criterion) {
    let m = ModelConfig::new(Variant::MgSol)
        .build_pair()
        .expect("MG+SOL model");
    let (y, u) = start(&m);
    let opts = IntegratorOptions::default();
    let z0 = m.integrand(y, &opts);

    // One control step, always from the same state (the Newton start included).
    c.bench_function("advance 10 ms (MG+SOL, default integrator)", |b| {
        b.iter(|| {
            let mut z = black_box(z0);
            let mut stats = StepStats::default();
            m.advance(&mut z, black_box(&u), 0.0, 0.01, &opts, &mut stats);
            black_box((z, stats))
        })
    });

    // The residual and its Jacobians at the state and fibre velocities of the perturbed start.
    let k = m
        .derivatives(&y, &u, 0.0)
        .expect("derivatives at the start");
    c.bench_function("residual (MG+SOL)", |b| {
        b.iter(|| m.residual(black_box(&k), black_box(&y), black_box(&u), 0.0))
    });
    c.bench_function("residual_jacobian (MG+SOL)", |b| {
        b.iter(|| {
            let r = m.residual_jacobian(
                black_box(&k),
                black_box(&y),
                black_box(&u),
                0.0,
                Branch::Auto,
            );
            black_box((r.f, r.f_k, r.f_y, r.f_u))
        })
    });

    // Work per control step, printed once for reading the timings above.
    let mut z = z0;
    let mut stats = StepStats::default();
    m.advance(&mut z, &u, 0.0, 0.01, &opts, &mut stats);
    assert_eq!(stats.failures, 0);
    eprintln!("work per control step: {stats:?}");
}

criterion_group!(benches, bench_step);
criterion_main!(benches);
