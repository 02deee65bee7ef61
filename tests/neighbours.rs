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
    lanes: bool,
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
    cfg.lanes = lanes;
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
    for lanes in [false, true] {
        let alone = trajectory(lanes, 1, 0, 1, 1000, steps, &|_, _| 0.0);
        let random = |s: usize, j: usize| action(s, j + 3);
        let cases: [(usize, usize, usize, Others<'_>); 10] = [
            (8, 3, 1, &random),
            (8, 7, 1, &|_, _| 1.0),
            (3, 1, 1, &random),
            (5, 4, 1, &|_, _| 1.0),
            (6, 5, 1, &random),
            (70, 0, 1, &random),
            (70, 41, 2, &|_, _| 0.0),
            (70, 69, 3, &random),
            (66, 65, 2, &random),
            (67, 62, 3, &|_, _| 1.0),
        ];
        for (n, slot, threads, other) in cases {
            let got = trajectory(lanes, n, slot, threads, 1000, steps, other);
            assert_eq!(
                got, alone,
                "slot {slot} of {n} on {threads} threads, lanes {lanes}"
            );
        }
    }
}

/// The lanes do not change the envs that have no lane form: with the GHJ curve (piecewise, no
/// lane form) the lane batch steps every env on the scalar path, bit for bit as without lanes.
#[test]
fn an_env_without_a_lane_form_steps_on_the_scalar_path() {
    let run = |lanes: bool| {
        let mut cfg = BatchConfig::new(Task::QuietStanding, 6);
        cfg.lanes = lanes;
        cfg.model.set_force_length(&["ghj"]).expect("a curve");
        let mut batch = Batch::<2, 6>::new(cfg).expect("GHJ batch");
        batch.reset(None, Some(3), None).expect("reset");
        for s in 0..50 {
            let a: Vec<f64> = (0..12).map(|j| action(s, j)).collect();
            batch.step(&a);
        }
        batch.envs().iter().map(|e| *e.state()).collect::<Vec<_>>()
    };
    assert_eq!(run(true), run(false));
}
