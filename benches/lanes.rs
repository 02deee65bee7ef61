//! Issue 20's lane step against the scalar step: a QuietStanding batch of N = 4096 envs
//! (`-- --envs N` for another size) stepped with `BatchConfig::lanes` off and on, under random
//! excitations (uniform in [0, 1], drawn anew for every env at every step) and constant ones
//! (each env's reference excitation), on 1 and 2 threads: the median over 7 runs of 50 control
//! steps each, in env-steps per second and ns per env-step, and the ratio lanes on / off.
//!
//! Run with `cargo bench --bench lanes` (a default x86-64 build: the lanes step dispatches to
//! AVX2 at run time where the CPU has it, `solve::advance_lanes`).

use std::time::Instant;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use swaygym::env::{Batch, BatchConfig, Task};

/// Median env-steps per second of `runs` runs of `steps` control steps.
fn rate(n: usize, threads: usize, lanes: bool, random: bool, runs: usize, steps: usize) -> f64 {
    let mut cfg = BatchConfig::new(Task::QuietStanding, n);
    cfg.num_threads = threads;
    cfg.lanes = lanes;
    let mut batch = Batch::<2, 6>::new(cfg).expect("default batch");
    batch.reset(None, Some(0), None).expect("reset");
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let reference: Vec<f64> = batch
        .envs()
        .iter()
        .flat_map(|e| {
            e.subject()
                .reference
                .excitation
                .iter()
                .copied()
                .collect::<Vec<_>>()
        })
        .collect();
    let actions = |rng: &mut ChaCha8Rng| -> Vec<f64> {
        if random {
            (0..2 * n).map(|_| rng.random::<f64>()).collect()
        } else {
            reference.clone()
        }
    };
    for _ in 0..10 {
        batch.step(&actions(&mut rng));
    }
    let mut rates: Vec<f64> = (0..runs)
        .map(|_| {
            let acts: Vec<Vec<f64>> = (0..steps).map(|_| actions(&mut rng)).collect();
            let t = Instant::now();
            for a in &acts {
                batch.step(a);
            }
            (n * steps) as f64 / t.elapsed().as_secs_f64()
        })
        .collect();
    rates.sort_by(f64::total_cmp);
    rates[runs / 2]
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let n = args
        .iter()
        .position(|a| a == "--envs")
        .and_then(|i| args.get(i + 1))
        .and_then(|v| v.parse().ok())
        .unwrap_or(4096);
    println!("QuietStanding, N = {n}: median env-steps/s of 7 runs of 50 steps (ns per env-step)");
    println!();
    println!("| excitations | threads | lanes off | lanes on | on / off |");
    println!("|---|---:|---:|---:|---:|");
    for random in [true, false] {
        for threads in [1, 2] {
            let off = rate(n, threads, false, random, 7, 50);
            let on = rate(n, threads, true, random, 7, 50);
            println!(
                "| {} | {threads} | {off:.0} ({:.2} µs) | {on:.0} ({:.2} µs) | {:.2}× |",
                if random { "random" } else { "constant" },
                1e6 / off,
                1e6 / on,
                on / off
            );
        }
    }
}
