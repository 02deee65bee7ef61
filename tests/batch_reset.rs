//! `Batch::reset` checks everything before it changes anything: a fixed subject that cannot be
//! solved, or a mask of the wrong length, is an error and leaves every env as it was.

use swaygym::env::Task;
use swaygym::env::{Batch, BatchConfig};
use swaygym::error::ModelError;
use swaygym::model::{ModelConfig, Variant};

fn twins() -> (Batch<2, 6>, Batch<2, 6>) {
    let cfg = BatchConfig::new(Task::QuietStanding, 3);
    let mut a = Batch::<2, 6>::new(cfg.clone()).expect("default batch");
    let mut b = Batch::<2, 6>::new(cfg).expect("default batch");
    for x in [&mut a, &mut b] {
        x.reset(None, Some(7), None).expect("default reset");
        for _ in 0..5 {
            x.step(&[0.13, 0.17, 0.2, 0.1, 0.0, 0.3]);
        }
    }
    (a, b)
}

/// Every per-env field the reset would touch is the same in both batches: each env whole (its
/// subject with its config, integration state, disturbance, streams, delay line, episode,
/// pending reset and outputs), and whether the batch was seeded.
fn assert_same(a: &Batch<2, 6>, b: &Batch<2, 6>) {
    assert_eq!(a.envs(), b.envs());
    assert_eq!(a.seeded(), b.seeded());
    let configs = |x: &Batch<2, 6>| {
        x.envs()
            .iter()
            .map(|e| e.subject().config.clone())
            .collect::<Vec<_>>()
    };
    assert_eq!(configs(a), configs(b));
}

#[test]
fn an_unsolvable_fixed_subject_is_an_error_and_changes_nothing() {
    let (mut a, b) = twins();
    // l_m0 = 0.5 m: the MG rest length exceeds what any foot angle reaches (§4.3.1.5 tuning).
    let mut bad = ModelConfig::new(Variant::MgSol);
    bad.set("mg_lm0", 0.5).expect("an admissible value");
    let err = a.reset(None, Some(99), Some(&bad)).unwrap_err();
    assert!(matches!(err, ModelError::NoSolution(_)), "{err:?}");
    assert!(err.to_string().contains("foot-angle tuning"), "{err}");
    assert_same(&a, &b);
    // and the batch steps on exactly as its twin
    let (mut a, mut b) = (a, b);
    for _ in 0..5 {
        a.step(&[0.3; 6]);
        b.step(&[0.3; 6]);
    }
    assert_same(&a, &b);
}

#[test]
fn a_mask_of_the_wrong_length_is_an_error_and_changes_nothing() {
    let (mut a, b) = twins();
    let err = a.reset(Some(&[true, true]), Some(99), None).unwrap_err();
    assert_eq!(
        err,
        ModelError::Input("mask has length 2, expected 3".into())
    );
    assert_same(&a, &b);
}

#[test]
fn a_solvable_fixed_subject_is_used_by_every_reset_env() {
    let (mut a, _) = twins();
    let mut heavy = ModelConfig::new(Variant::MgSol);
    heavy.set("mass", 80.0).expect("an admissible value");
    a.reset(Some(&[true, false, true]), Some(3), Some(&heavy))
        .expect("a solvable subject");
    let masses: Vec<f64> = a
        .envs()
        .iter()
        .map(|e| e.subject().config.body.mass)
        .collect();
    assert_eq!(masses, [80.0, 69.0, 80.0]);
}
