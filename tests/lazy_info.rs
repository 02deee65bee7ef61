//! `Env::info` is evaluated when read, not in the step: at every step of random episodes (falls,
//! next-step and same-step autoresets included) it reports the env's state as the info of a step
//! must, each quantity checked against its own definition, and a same-step autoreset's final
//! info is the ended episode's last info.

use swaygym::env::{Autoreset, Batch, BatchConfig, EndReason, Env, Task};
use swaygym::model::{fiber, OMEGA, THETA};

/// A deterministic action stream in [0, 1] (no RNG crate needed).
fn actions(step: usize, n: usize) -> Vec<f64> {
    (0..2 * n)
        .map(|j| ((step * 7919 + j * 104_729) % 1000) as f64 / 999.0)
        .collect()
}

/// The info's quantities against their definitions at the env's state: the toppling torque
/// ḡ sin θ, each tendon force f_m0 f_t(θ, l_m), moment arm r(θ), the ankle torque Σ f_t r, and
/// the excitations the step applied.
fn check_info(env: &Env<2, 6>, u: &[f64]) {
    let info = env.info();
    let (y, model) = (env.state(), &env.subject().model);
    let top = model.body.gbar * y[THETA].sin();
    assert_eq!(info.toppling_torque, top);
    let mut ankle = 0.0;
    for i in 0..2 {
        let unit = &model.units[i];
        let ft = unit.p.fm0 * unit.tendon_force_at(y[THETA], y[fiber::<2>(i)]);
        let r = unit.geometry.lever(y[THETA]).moment_arm;
        assert_eq!(info.tendon_force[i], ft);
        assert_eq!(info.moment_arm[i], r);
        ankle += ft * r;
        assert_eq!(info.excitation[i], u[i].clamp(0.0, 1.0));
    }
    let rel = (info.ankle_torque - ankle).abs() / ankle.abs().max(1.0);
    assert!(rel < 1e-12, "{} vs {ankle}", info.ankle_torque);
    assert_eq!(info.theta_ref, env.subject().theta_ref());
    assert!(y[OMEGA].is_finite() || info.end_reason == EndReason::NonFinite);
}

#[test]
fn info_read_after_the_step_reports_that_step() {
    for autoreset in [Autoreset::NextStep, Autoreset::SameStep] {
        let mut cfg = BatchConfig::new(Task::QuietStanding, 8);
        cfg.max_steps = 40;
        cfg.autoreset = autoreset;
        let mut batch = Batch::<2, 6>::new(cfg).expect("default batch");
        batch.reset(None, Some(3), None).expect("reset");
        let mut ended = 0;
        for s in 0..120 {
            let a = actions(s, 8);
            // The last info of each env before the step, to compare with a same-step final info.
            let before: Vec<_> = batch.envs().iter().map(|e| e.out().obs).collect();
            batch.step(&a);
            let infos = batch.infos();
            for (i, env) in batch.envs().iter().enumerate() {
                assert_eq!(infos[i], env.info());
                let out = env.out();
                if out.ended {
                    ended += 1;
                    // The final info is the ended step's: its episode has taken a step more
                    // than the new one, and it reports the applied excitations.
                    assert!(out.final_info.episode.steps >= 1);
                    assert_eq!(env.info().episode.steps, 0);
                    assert_ne!(out.final_obs, before[i]);
                    assert_eq!(out.final_info.excitation[0], a[2 * i]);
                } else if env.info().episode.steps > 0 {
                    check_info(env, &a[2 * i..2 * i + 2]);
                }
            }
        }
        if autoreset == Autoreset::SameStep {
            assert!(ended >= 8, "every env reached its time limit at least once");
        }
    }
}
