"""Ray RLlib PPO on SwayGym, on the native batch of every EnvRunner, beside the SB3 agents.

    python -m baselines.rllib                              # train PPO on QuietStanding (~9 min)
    python -m baselines.rllib --quick                      # smoke run (< 2 min)
    python -m baselines.rllib --address auto               # the same on a running Ray cluster
    python -m baselines.rllib --load runs/rllib/QuietStanding/rllib_ppo   # evaluate a saved agent
    python -m baselines.rllib --sb3 runs/compare/QuietStanding/ppo        # and an SB3 agent
    python -m baselines.rllib --bench                      # sampling: native batch vs sync

Training (:func:`train`): RLlib PPO (new API stack) built by :func:`swaygym.rllib.rllib_config`:
``--num-env-runners`` remote EnvRunners (default 1) of ``--num-envs`` envs each (default 64),
each env runner's env ``gymnasium.make_vec(..., vectorization_mode="vector_entry_point")``, the
Rust batch, in the agents' frame (``reference_frame=True``, ``symmetric=True``: the SB3 agents'
env, :data:`baselines.train.ENV_KWARGS`), one CPU and one batch thread per EnvRunner, and a
local learner in this process (one torch thread). Hyperparameters (:data:`HYPERPARAMS`) are the
SB3 PPO's of :mod:`baselines.train` in RLlib's names: a 16384-step batch per iteration (SB3's
16 envs × 1024 steps), minibatch 256, 10 epochs, γ 0.99, λ 0.95, lr 3e-4, clip 0.2, value loss
0.5 unclipped, gradient norm 0.5, no KL term, no entropy bonus, separate [64, 64] tanh policy and
value nets, and a state-independent initial log std of −1 (σ ≈ 0.37) with a near-zero initial
mean (:class:`swaygym.rllib.SwayPPOModule`): RLlib's defaults (σ ≈ 1, a clipped value loss of 10,
KL loss) topple the body. Each iteration logs the EnvRunners' sampling throughput,
``num_env_steps_sampled / sample_time_s`` (:class:`swaygym.rllib.TimedEnvRunner`), in env
steps per EnvRunner-second.

Evaluation: :func:`baselines.evaluate.rollout` of the trained module through
:class:`swaygym.rllib.RLlibAgent` (SB3's ``predict`` on raw observations, deterministic), the
model-based controllers of :func:`baselines.compare.controllers` and, with ``--sb3``, a saved SB3
agent, on the same seeds 0..K-1 and 1000 steps as :mod:`baselines.compare`.

Writes to ``--out`` (default ``runs/rllib``): ``<task>/rllib_ppo/`` (the module, ``run.json``,
``progress.csv``: iteration, env steps, mean training return, sampling throughput, wall time),
``results.csv`` and ``results.md`` in :mod:`baselines.compare`'s format.

``--bench`` (:func:`bench`): the EnvRunner's ``sample()`` throughput with
``gym_env_vectorize_mode="vector_entry_point"`` (SwayGym's batch) and ``"sync"`` (Gymnasium's
``SyncVectorEnv`` over single envs) at 1, 16 and 64 envs per EnvRunner, in one run: for each
size, one remote EnvRunner of each mode (one CPU each), alternating ``sample()`` calls of
``--bench-steps`` env steps after a warm-up, each timed inside its EnvRunner; it prints the
medians and their ratio, and writes ``bench.csv`` (every call) and ``bench.md`` to ``--out``.
"""

from __future__ import annotations

import argparse
import csv
import math
import os
import statistics
import sys
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

TASK = "QuietStanding"
#: The agent's name in the results tables.
NAME = "rllib_ppo"
#: Env steps of the default run: 61 iterations, about 9 minutes on the 2-core machine while a
#: study keeps both cores busy (~8.5 s an iteration, 6 of them learning).
DEFAULT_TIMESTEPS = 1_000_000
QUICK_TIMESTEPS = 2 * 2048
#: The SB3 PPO's settings (:data:`baselines.train.HYPERPARAMS`) in ``PPOConfig.training`` names.
HYPERPARAMS: dict[str, Any] = {
    "train_batch_size_per_learner": 16 * 1024,
    "minibatch_size": 256,
    "num_epochs": 10,
    "gamma": 0.99,
    "lambda_": 0.95,
    "lr": 3e-4,
    "clip_param": 0.2,
    "vf_loss_coeff": 0.5,
    "vf_clip_param": math.inf,
    "grad_clip": 0.5,
    "use_kl_loss": False,
    "entropy_coeff": 0.0,
}
QUICK_HYPERPARAMS = {"train_batch_size_per_learner": 2048, "minibatch_size": 256, "num_epochs": 2}
#: Envs per EnvRunner of the default run (the batch's 64 envs × 256 steps make a batch).
NUM_ENVS = 64
#: The env keywords of training besides the frame: the SB3 agents' (baselines.train.ENV_KWARGS).
ENV_KWARGS: dict[str, Any] = {"symmetric": True}
#: Envs per EnvRunner and modes of the benchmark.
BENCH_NS = (1, 16, 64)
BENCH_MODES = ("vector_entry_point", "sync")


def make_config(
    task: str = TASK,
    seed: int = 0,
    num_env_runners: int = 1,
    num_envs: int = NUM_ENVS,
    vectorize_mode: str = "vector_entry_point",
    obs_delay: float = 0.0,
    hyperparams: dict[str, Any] | None = None,
) -> Any:
    """The PPO config of a run (:func:`swaygym.rllib.rllib_config` with :data:`HYPERPARAMS`)."""
    from swaygym.rllib import rllib_config

    config = rllib_config(
        task,
        num_env_runners=num_env_runners,
        num_envs_per_env_runner=num_envs,
        vectorize_mode=vectorize_mode,
        obs_delay=float(obs_delay),
        **ENV_KWARGS,
    )
    config.training(**(hyperparams or HYPERPARAMS))
    config.learners(num_learners=0)
    config.debugging(seed=int(seed), log_level="ERROR")
    return config


def throughput(result: dict[str, Any]) -> float:
    """The EnvRunners' sampling throughput of one iteration's ``result`` (env steps per
    EnvRunner-second; NaN if nothing was timed)."""
    from swaygym.rllib import SAMPLE_TIME

    runners = result.get("env_runners", {})
    seconds = float(runners.get(SAMPLE_TIME, 0.0))
    steps = float(runners.get("num_env_steps_sampled", 0.0))
    return steps / seconds if seconds > 0 else math.nan


def train(
    task: str,
    timesteps: int,
    seed: int,
    out: str | Path,
    num_env_runners: int = 1,
    num_envs: int = NUM_ENVS,
    obs_delay: float = 0.0,
    hyperparams: dict[str, Any] | None = None,
    log: Callable[[str], None] | None = None,
) -> tuple[Path, dict[str, Any]]:
    """Train RLlib PPO on ``task`` for at least ``timesteps`` env steps (whole iterations) on
    the running Ray instance, and save the agent to ``out/<task>/rllib_ppo``.

    Returns:
        The agent's directory and the run's summary (wall time, iterations, env steps, median
        sampling throughput).
    """
    import torch
    from swaygym.rllib import save_agent

    if log is None:

        def log(line: str) -> None:
            print(line, flush=True)

    torch.set_num_threads(1)
    config = make_config(
        task, seed, num_env_runners, num_envs, obs_delay=obs_delay, hyperparams=hyperparams
    )
    path = Path(out) / task / NAME
    path.mkdir(parents=True, exist_ok=True)
    start = time.perf_counter()
    algo = config.build_algo()
    rows: list[dict[str, Any]] = []
    steps = 0
    try:
        while steps < timesteps:
            result = algo.train()
            steps = int(result["num_env_steps_sampled_lifetime"])
            ret = float(result.get("env_runners", {}).get("episode_return_mean", math.nan))
            row = {
                "iteration": int(result["training_iteration"]),
                "timesteps": steps,
                "mean_return": ret,
                "sample_steps_per_s": throughput(result),
                "wall_s": time.perf_counter() - start,
            }
            rows.append(row)
            log(
                f"iter {row['iteration']:3d}  {steps:8d} steps  return {ret:7.1f}  "
                f"sampling {row['sample_steps_per_s']:7.0f} steps/s  {row['wall_s']:5.0f} s"
            )
        wall = time.perf_counter() - start
        rates = [r["sample_steps_per_s"] for r in rows if math.isfinite(r["sample_steps_per_s"])]
        summary = {
            "task": task,
            "timesteps": steps,
            "iterations": len(rows),
            "seed": seed,
            "num_env_runners": num_env_runners,
            "num_envs_per_env_runner": num_envs,
            "vectorize_mode": "vector_entry_point",
            "obs_delay": float(obs_delay),
            "wall_s": wall,
            "sample_steps_per_s_median": statistics.median(rates) if rates else math.nan,
            "hyperparams": hyperparams or HYPERPARAMS,
        }
        save_agent(algo, path, task, **summary)
    finally:
        algo.stop()
    with open(path / "progress.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]), lineterminator="\n")
        w.writeheader()
        w.writerows(rows)
    return path, summary


def evaluate(
    agents: dict[str, Any], task: str, seeds: Sequence[int], obs_delay: float = 0.0
) -> dict[str, dict[str, tuple[float, float, float, int]]]:
    """``controller -> metric -> (mean, lo, hi, n)`` of ``agents`` and the model-based
    controllers on ``seeds`` (:func:`baselines.evaluate.rollout`, as :mod:`baselines.compare`)."""
    from baselines.arms import EPISODE_STEPS, controllers, summarize_metrics
    from baselines.evaluate import metrics, rollout

    table = {}
    for name, policy in {**agents, **controllers(task)}.items():
        ro = rollout(
            policy, task, seeds, episode_steps=EPISODE_STEPS, obs_delay=obs_delay, symmetric=True
        )
        table[name] = summarize_metrics(metrics(ro))
    return table


def write_results(
    out: Path, task: str, table: dict[str, dict[str, tuple[float, float, float, int]]], n: int
) -> str:
    """``results.csv`` and ``results.md`` (:mod:`baselines.compare`'s formats); returns the
    Markdown."""
    from baselines.arms import markdown

    out.mkdir(parents=True, exist_ok=True)
    with open(out / "results.csv", "w", newline="") as fh:
        w = csv.writer(fh, lineterminator="\n")
        w.writerow(["task", "controller", "metric", "mean", "ci_low", "ci_high", "n"])
        for name, stats in table.items():
            for metric, (mean, lo, hi, k) in stats.items():
                w.writerow([task, name, metric, repr(mean), repr(lo), repr(hi), k])
    md = markdown({task: table}, {}, n)
    (out / "results.md").write_text(md + "\n")
    return md


# --- sampling benchmark ------------------------------------------------------------------------


def bench(
    task: str = TASK,
    ns: Sequence[int] = BENCH_NS,
    modes: Sequence[str] = BENCH_MODES,
    steps: int = 8192,
    repeats: int = 5,
) -> dict[tuple[str, int], list[float]]:
    """The EnvRunner's ``sample()`` throughput (env steps/s) per ``(mode, n)``, ``repeats``
    timed calls of ``steps`` env steps each after a warm-up call, the modes alternating.

    Each size gets one remote :class:`swaygym.rllib.TimedEnvRunner` per mode (one CPU each, the
    batch on one thread), alive together; each call is timed inside the EnvRunner
    (``TimedEnvRunner.timed_sample``: the ``sample()`` that training times too; the episodes
    are not sent back). Needs a running Ray instance with ``len(modes)`` CPUs.
    """
    import ray
    from swaygym.rllib import TimedEnvRunner

    rates: dict[tuple[str, int], list[float]] = {}
    for n in ns:
        # Ray's actor handles: their methods' .remote is made at run time (no stub has it).
        runners: dict[str, Any] = {}
        for mode in modes:
            config = make_config(task, 0, 1, n, vectorize_mode=mode)
            runners[mode] = ray.remote(num_cpus=1)(TimedEnvRunner).remote(config=config)
        try:
            for runner in runners.values():  # warm-up: the module, the first reset
                ray.get(runner.sample.remote(num_timesteps=steps, random_actions=False))
            for _ in range(repeats):
                for mode, runner in runners.items():
                    call = runner.timed_sample.remote(num_timesteps=steps, random_actions=False)
                    sampled, seconds = ray.get(call)
                    rates.setdefault((mode, n), []).append(sampled / seconds)
        finally:
            for runner in runners.values():
                ray.kill(runner)
    return rates


def bench_table(rates: dict[tuple[str, int], list[float]]) -> str:
    """The Markdown table of :func:`bench`'s medians and the native/sync ratio per size."""
    ns = sorted({n for _, n in rates})
    lines = [
        "| envs per EnvRunner | vector_entry_point (steps/s) | sync (steps/s) | ratio |",
        "|---|---|---|---|",
    ]
    for n in ns:
        native = statistics.median(rates.get(("vector_entry_point", n), [math.nan]))
        sync = statistics.median(rates.get(("sync", n), [math.nan]))
        lines.append(f"| {n} | {native:,.0f} | {sync:,.0f} | {native / sync:.2f}× |")
    return "\n".join(lines)


# --- the command -------------------------------------------------------------------------------


def _args(argv: list[str] | None) -> argparse.Namespace:
    p = argparse.ArgumentParser(
        prog="python -m baselines.rllib", description=__doc__.split("\n")[0]
    )
    p.add_argument("--quick", action="store_true", help="smoke run: 2 short iterations, 4 seeds")
    p.add_argument("--task", default=TASK, help=f"task (default {TASK})")
    p.add_argument("--timesteps", type=int, default=None, help="training env steps")
    p.add_argument("--seeds", type=int, default=None, help="evaluation seeds 0..K-1 (default 20)")
    p.add_argument("--train-seed", type=int, default=0, help="training seed")
    p.add_argument("--num-env-runners", type=int, default=1, help="remote EnvRunners (1)")
    p.add_argument("--num-envs", type=int, default=NUM_ENVS, help="envs per EnvRunner (64)")
    p.add_argument("--obs-delay", type=float, default=0.0, help="observation delay (s)")
    p.add_argument("--address", default=None, help="Ray cluster address ('auto'); else local")
    p.add_argument("--num-cpus", type=int, default=None, help="CPUs of a local Ray instance")
    p.add_argument("--load", default=None, help="evaluate the agent saved in DIR, no training")
    p.add_argument("--sb3", default=None, help="also evaluate the SB3 model.zip (or its dir)")
    p.add_argument("--out", default="runs/rllib", help="output directory")
    p.add_argument("--bench", action="store_true", help="sampling throughput: native vs sync")
    p.add_argument("--bench-steps", type=int, default=8192, help="env steps per timed call")
    p.add_argument("--bench-repeats", type=int, default=5, help="timed calls per case")
    args = p.parse_args(argv)
    _check(p, args)
    return args


def _check(p: argparse.ArgumentParser, args: argparse.Namespace) -> None:
    """Reject bad options before Ray starts (``p.error`` names the value, exit 2)."""
    from swaygym.envs import TASKS

    if args.task not in TASKS:
        p.error(f"--task {args.task!r} is not one of {list(TASKS)}")
    if args.timesteps is not None and args.timesteps < 1:
        p.error(f"--timesteps {args.timesteps} must be at least 1")
    if args.seeds is not None and args.seeds < 2:
        p.error(f"--seeds {args.seeds} must be at least 2 (a confidence interval needs two)")
    if args.train_seed < 0:
        p.error(f"--train-seed {args.train_seed} must be non-negative")
    if args.num_env_runners < 0:
        p.error(f"--num-env-runners {args.num_env_runners} must be non-negative")
    if args.num_envs < 1:
        p.error(f"--num-envs {args.num_envs} must be at least 1")
    if not 0.0 <= args.obs_delay <= 1.0:
        p.error(f"--obs-delay {args.obs_delay} must be between 0 and 1 s")
    if args.num_cpus is not None and args.num_cpus < 1:
        p.error(f"--num-cpus {args.num_cpus} must be at least 1")
    if args.address is not None and args.num_cpus is not None:
        p.error("--num-cpus is for a local Ray instance; a cluster (--address) has its own")
    cpus = args.num_cpus or os.cpu_count() or 1
    if args.address is None and not args.bench and args.load is None:
        if args.num_env_runners > cpus:
            p.error(
                f"--num-env-runners {args.num_env_runners}: a local Ray instance has {cpus} CPUs "
                "and each EnvRunner takes one (pass --num-cpus to oversubscribe)"
            )
    if args.bench_steps < 1 or args.bench_repeats < 1:
        p.error(
            f"--bench-steps {args.bench_steps} and --bench-repeats {args.bench_repeats} "
            "must be at least 1"
        )
    for opt in ("load", "sb3"):
        value = getattr(args, opt)
        if value is not None and not Path(value).exists():
            p.error(f"--{opt} {value!r} does not exist")


def _init_ray(args: argparse.Namespace, cpus: int | None = None) -> None:
    import ray

    # EnvRunners import swaygym (and this checkout's baselines is not needed there).
    if args.address is not None:
        ray.init(address=args.address, log_to_driver=False)
    else:
        num_cpus = args.num_cpus or cpus
        ray.init(num_cpus=num_cpus, include_dashboard=False, log_to_driver=False)


def main(argv: list[str] | None = None) -> int:
    args = _args(argv)
    import ray

    out = Path(args.out)
    start = time.perf_counter()
    if args.bench:
        _init_ray(args, cpus=max(len(BENCH_MODES), os.cpu_count() or 1))
        try:
            steps = 512 if args.quick else args.bench_steps
            repeats = 2 if args.quick else args.bench_repeats
            rates = bench(args.task, steps=steps, repeats=repeats)
        finally:
            ray.shutdown()
        bench_md = bench_table(rates)
        out.mkdir(parents=True, exist_ok=True)
        with open(out / "bench.csv", "w", newline="") as fh:
            w = csv.writer(fh, lineterminator="\n")
            w.writerow(["mode", "num_envs_per_env_runner", "repeat", "env_steps_per_s"])
            for (mode, n), values in rates.items():
                w.writerows([mode, n, i, repr(v)] for i, v in enumerate(values))
        text = (
            f"EnvRunner sampling throughput on {args.task}-v0 (env steps/s, median of {repeats} "
            f"calls of {steps} env steps; load average {os.getloadavg()[0]:.1f} at the end)\n\n"
            f"{bench_md}\n"
        )
        (out / "bench.md").write_text(text)
        print(text, end="")
        return 0

    from swaygym.agents import read_run
    from swaygym.rllib import load_agent

    from baselines.arms import EPISODE_STEPS

    n_seeds = args.seeds if args.seeds is not None else (4 if args.quick else 20)
    summary: dict[str, Any] | None = None
    if args.load is None:
        timesteps = args.timesteps or (QUICK_TIMESTEPS if args.quick else DEFAULT_TIMESTEPS)
        _init_ray(args)
        try:
            path, summary = train(
                args.task,
                timesteps,
                args.train_seed,
                out,
                num_env_runners=args.num_env_runners,
                num_envs=args.num_envs,
                obs_delay=args.obs_delay,
                hyperparams={**HYPERPARAMS, **QUICK_HYPERPARAMS} if args.quick else None,
            )
        finally:
            ray.shutdown()
    else:
        path = Path(args.load)
        summary = read_run(path)
    agent = load_agent(path)
    agents: dict[str, Any] = {NAME: agent}
    if args.sb3 is not None:
        from baselines.train import load

        agents["ppo"] = load(args.sb3)
    seeds = list(range(n_seeds))
    table = evaluate(agents, args.task, seeds, obs_delay=float(summary.get("obs_delay", 0.0)))
    md = write_results(out, args.task, table, n_seeds)
    print()
    print(md)
    fell = table[NAME]["fall"]
    print(
        f"{NAME}: {summary.get('timesteps', '?')} env steps in "
        f"{summary.get('iterations', '?')} iterations, {summary.get('wall_s', math.nan):.0f} s "
        f"of training; EnvRunner sampling {summary.get('sample_steps_per_s_median', math.nan):,.0f}"
        f" env steps/s (median over iterations); falls on {round(fell[0] * fell[3])} of "
        f"{fell[3]} seeds ({EPISODE_STEPS}-step episodes)"
    )
    print(f"wrote {out}/ in {time.perf_counter() - start:.0f} s", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
