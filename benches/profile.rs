//! Where the time of one env-step goes (`swaygym::env::profile`): a QuietStanding batch of
//! N = 4096 envs on one thread, under random and under constant excitations, split into the
//! integrator's residuals, Jacobians, LU factorisations and solves, the rest of the integrator,
//! the disturbance's draws, the delay line, the observation, the reward, the info, the
//! autoresets and the rest of the step, in ns per env-step. The Python boundary is timed by
//! `python -m baselines.bench`.
//!
//! Run with `cargo bench --bench profile` (`-- --quick` for a short run; `-- --envs N` for
//! another batch size).

use swaygym::env::profile::{profile, Excitation};
use swaygym::env::{BatchConfig, Task};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let quick = args.iter().any(|a| a == "--quick");
    let envs = args
        .iter()
        .position(|a| a == "--envs")
        .and_then(|i| args.get(i + 1))
        .and_then(|v| v.parse().ok())
        .unwrap_or(4096);
    let (warmup, steps) = if quick { (5, 10) } else { (20, 200) };
    let cfg = BatchConfig::new(Task::QuietStanding, envs);
    let runs = [Excitation::Random, Excitation::Constant]
        .map(|x| profile::<2, 6>(&cfg, x, warmup, steps, 0).expect("profile"));
    println!("QuietStanding, N = {envs}, 1 thread, {steps} control steps after {warmup}: ns per env-step");
    println!();
    println!("| part | random | constant |");
    println!("|---|---:|---:|");
    for (i, (name, _)) in runs[0].rows.iter().enumerate() {
        println!(
            "| {name} | {:.0} | {:.0} |",
            runs[0].rows[i].1, runs[1].rows[i].1
        );
    }
    println!(
        "| residuals / Jacobians per env-step | {:.2} / {:.2} | {:.2} / {:.2} |",
        runs[0].residuals, runs[0].jacobians, runs[1].residuals, runs[1].jacobians
    );
}
