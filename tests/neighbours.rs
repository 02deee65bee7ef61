//! An env's trajectory does not depend on its neighbours: the same env (the same seed) stepped
//! with the same actions alone, in a small batch and in a pooled batch of 70 on 1, 2 and 3
//! threads, beside neighbours given other actions (random, all-zero, all-one), is the same bit
//! for bit at every step, whatever its slot. This holds any batched or vectorised step to it.

use swaygym::env::{Batch, BatchConfig, Task};

/// The neighbours' actions at (step, index into the action array).
type Others<'a> = &'a dyn Fn(usize, usize) -> f64;

/// A deterministic action in [0, 1] for env-step (`step`, `key`).
fn action(step: usize, key: usize) -> f64 {
    ((step * 7919 + key * 104_729 + 17) % 1000) as f64 / 999.0
}

/// The true state of the env at `slot` of a batch of `n` envs on `threads` threads seeded so that
/// it has seed `seed`, over `steps` steps; the env gets `action(s, 0..2)`, its neighbours `other`.
fn trajectory(
    n: usize,
    slot: usize,
    threads: usize,
    seed: u64,
    steps: usize,
    other: Others<'_>,
) -> Vec<[u64; 6]> {
    let mut cfg = BatchConfig::new(Task::QuietStanding, n);
    cfg.num_threads = threads;
    cfg.max_steps = 150;
    let mut batch = Batch::<2, 6>::new(cfg).expect("default batch");
    batch
        .reset(None, Some(seed - slot as u64), None)
        .expect("reset");
    let mut out = Vec::new();
    for s in 0..steps {
        let a: Vec<f64> = (0..2 * n)
            .map(|j| {
                if j / 2 == slot {
                    action(s, j % 2)
                } else {
                    other(s, j)
                }
            })
            .collect();
        batch.step(&a);
        out.push(batch.envs()[slot].state().map(f64::to_bits).into());
    }
    out
}

#[test]
fn an_env_steps_the_same_beside_any_neighbours() {
    let steps = 200; // through at least one episode end (max_steps 150) and its reset
    let alone = trajectory(1, 0, 1, 1000, steps, &|_, _| 0.0);
    let random = |s: usize, j: usize| action(s, j + 3);
    let cases: [(usize, usize, usize, Others<'_>); 5] = [
        (8, 3, 1, &random),
        (8, 7, 1, &|_, _| 1.0),
        (70, 0, 1, &random),
        (70, 41, 2, &|_, _| 0.0),
        (70, 69, 3, &random),
    ];
    for (n, slot, threads, other) in cases {
        let got = trajectory(n, slot, threads, 1000, steps, other);
        assert_eq!(got, alone, "slot {slot} of {n} on {threads} threads");
    }
}
