"""The multi-seed study: K independent training seeds per algorithm, task and delay, on Ray.

    python -m baselines.study                 # K = 5, all tasks: PPO and SAC, and PPO at 58 ms
    python -m baselines.study --quick         # CI smoke run (QuietStanding, 2 seeds, tiny budgets)
    python -m baselines.study --address auto  # the same study on a running Ray cluster
    python -m baselines.study --train-seeds 10 --tasks QuietStanding --algos ppo --obs-delay 0,0.058
    python -m baselines.study --sensing       # issue 21: PPO and memory agents, state and senses
    python -m baselines.study --sensing --reuse docs/study docs/sensing  # train only what's missing
    python -m baselines.study --fail-fast     # stop at the first failed job
    python -m baselines.study --coverage docs/benchmark/coverage_v1.csv  # the intervals' coverage

A job whose worker or node dies is run again (``--max-retries``, default 3), training from its
latest checkpoint (``--checkpoint-every`` s); a job that raises is reported and the rest go on,
and the study then exits 1 naming the failed jobs. Rerunning the same command runs only what has
not finished, after checking every stored file against the SHA-256 in its ``done.json``.

Every training run and every evaluation is a job of :mod:`baselines.schedule` (a Ray task of one
CPU, seeded from its key, stored under ``--out`` and skipped when it has finished), so an
interrupted study resumes where it stopped and a study on a cluster gives the same files as one
on a laptop. ``python -m baselines.compare`` is the K = 1 case of the same plan, scheduler
and evaluation.

Protocol (:mod:`swaygym.benchmark`, protocol v1): each trained model and each model-based
controller runs one episode on each of the protocol's test seeds 10000..10099 (the same initial
states and disturbances for all; :func:`swaygym.benchmark.evaluate.evaluate`); ``--dev-seeds``
evaluates on development seeds 0..E−1 instead (tuning only; the published study's old seeds).
An episode's score is return / T ∈ [−0.7, 1]; its normalised score is open loop 0, LQR 1 at the
same delay (:func:`swaygym.benchmark.protocol.normalise`), the primary aggregate.

Statistics (:mod:`swaygym.benchmark.stats`, one engine, one resample count): the K runs of an
agent are evaluated on the same E seeds, a crossed design, so

- per task and controller, every metric (normalised score, score, fall rate, RMS sway, effort)
  gets the percentile interval of the crossed two-way bootstrap over training seeds × evaluation
  seeds; a model-based controller (deterministic, one run) gets the evaluation-seed bootstrap;
- against LQR at the same delay, the normalised score and the fall rate are paired differences on
  the same evaluation seeds, and P(agent > LQR) has the paired crossed bootstrap;
- aggregates over tasks (IQM, mean, median of normalised scores) and P(X > Y) over tasks resample
  runs and evaluation seeds within each task;
- intermittency (:mod:`swaygym.benchmark.intermittency`): a per-seed table of the eq. 6.1 fit's
  agreement, Cohen's κ, duty, switches/s and k_p/k_d with each seed's verdict, and the verdicts
  with each threshold moved by ±20%.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from swaygym.options import TASKS as ENV_TASKS

from baselines.arms import ALGOS, DEFAULT_ALGOS, DEFAULT_TIMESTEPS, QUICK_TIMESTEPS, SENSORY

# The study's library, importable from here as before.
from baselines.multiseed import (
    DEFAULT_PLAN,
    MODEL_FILES,
    TASKS,
    TEST_SEEDS,
    Plan,
    Run,
    aggregate,
    collect,
    coverage_rows,
    delay_tag,
    evaluate_job,
    intermittency,
    per_task,
    probability_of_improvement,
    run_study,
    train_job,
    write_csv,
    write_study,
)
from baselines.schedule import CHECKPOINT_S, MAX_RETRIES, JobsFailed, reuse

__all__ = [
    "DEFAULT_PLAN",
    "MODEL_FILES",
    "Plan",
    "Run",
    "aggregate",
    "collect",
    "delay_tag",
    "evaluate_job",
    "intermittency",
    "main",
    "per_task",
    "probability_of_improvement",
    "run_study",
    "train_job",
    "write_study",
]


#: Issue 21's sensing study (``--sensing``): plain PPO and the agents with memory, on the state
#: at 0 and at the thesis's 58 ms, and on the sensory channels; the model-based arms at each
#: (LQR and its kin; delay-compensated LQR and LQG at 58 ms and on the channels).
SENSING_ALGOS = ("ppo", "rppo", "ppo_stack")
SENSING_OBS: tuple[float | str, ...] = (0.0, 0.058, SENSORY)


# --- the command -------------------------------------------------------------------------------


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="python -m baselines.study", description=__doc__.split("\n")[0]
    )
    p.add_argument("--quick", action="store_true", help="CI smoke run: QuietStanding, 2 seeds")
    p.add_argument("--train-seeds", type=int, default=None, help="K training seeds (default 5)")
    p.add_argument("--tasks", default=None, help="comma-separated (default: all three)")
    p.add_argument(
        "--algos", default=None, help="comma-separated: ppo,sac (default), rppo, ppo_stack"
    )
    p.add_argument(
        "--obs-delay",
        default=None,
        help="comma-separated delays in s of the state, or 'sensory' for the sensory channels "
        "(default: PPO and SAC at 0, PPO at 0.058)",
    )
    p.add_argument(
        "--sensing",
        action="store_true",
        help="the sensing study: --algos "
        + ",".join(SENSING_ALGOS)
        + " --obs-delay "
        + ",".join(str(o) for o in SENSING_OBS)
        + " (options given override it)",
    )
    p.add_argument("--timesteps", type=int, default=None, help="training steps per run")
    p.add_argument(
        "--eval-seeds",
        type=int,
        default=None,
        help="evaluation episodes per run (default: the protocol's 100 test seeds; 4 with --quick)",
    )
    p.add_argument(
        "--dev-seeds",
        action="store_true",
        help="evaluate on development seeds 0..E-1 instead of the test seeds (tuning only)",
    )
    p.add_argument("--out", default="runs/study", help="study directory (default runs/study)")
    p.add_argument(
        "--reuse",
        nargs="+",
        type=Path,
        default=[],
        metavar="DIR",
        help="study directories whose finished training runs with the same settings are copied "
        "in first, instead of trained again (the published ones: docs/study docs/sensing)",
    )
    p.add_argument("--address", default=None, help="Ray cluster address (default: local Ray)")
    p.add_argument("--cpus", type=int, default=None, help="CPUs of a local Ray (default: all)")
    p.add_argument("--no-progress", action="store_true", help="no progress bars")
    p.add_argument(
        "--fail-fast", action="store_true", help="stop at the first failed job (default: go on)"
    )
    p.add_argument(
        "--max-retries",
        type=int,
        default=MAX_RETRIES,
        help=f"reruns of a job whose worker or node died (default {MAX_RETRIES})",
    )
    p.add_argument(
        "--coverage",
        type=Path,
        default=None,
        metavar="CSV",
        help="train nothing: simulate how often the study's 95%% crossed interval holds a known "
        "fall rate (multiseed.COVERAGE_DESIGNS, 1,000 synthetic studies each, about a minute) "
        "and write the table to CSV",
    )
    p.add_argument(
        "--checkpoint-every",
        type=float,
        default=CHECKPOINT_S,
        help=f"seconds between a training job's checkpoints (default {CHECKPOINT_S:g})",
    )
    return p


def _args(argv: list[str] | None) -> tuple[argparse.Namespace, Plan]:
    p = _parser()
    a = p.parse_args(argv)

    def split(text: str | None) -> list[str]:
        return [t.strip() for t in (text or "").split(",") if t.strip()]

    tasks = split(a.tasks) or (["QuietStanding"] if a.quick else list(TASKS))
    bad = [t for t in tasks if t not in ENV_TASKS]
    if bad:
        p.error(f"--tasks {a.tasks!r}: {bad} not among {list(ENV_TASKS)}")
    algos = split(a.algos) or (list(SENSING_ALGOS) if a.sensing else [])
    bad = [x for x in algos if x not in ALGOS]
    if bad:
        p.error(f"--algos {a.algos!r}: {bad} not among {list(ALGOS)}")
    delays: list[float | str] = []
    for d in split(a.obs_delay) or ([str(o) for o in SENSING_OBS] if a.sensing else []):
        try:
            delays.append(SENSORY if d == SENSORY else float(d))
        except ValueError:
            p.error(
                f"--obs-delay {a.obs_delay!r} must be comma-separated numbers of seconds "
                f"or {SENSORY!r}"
            )
    if any(d != SENSORY and not 0.0 <= float(d) <= 1.0 for d in delays):
        p.error(f"--obs-delay {a.obs_delay!r}: each delay must be between 0 and 1 s")
    k = a.train_seeds if a.train_seeds is not None else (2 if a.quick else 5)
    if k < 2:
        p.error(f"--train-seeds {k} must be at least 2 (claims across seeds need several)")
    if a.timesteps is not None and a.timesteps < 1:
        p.error(f"--timesteps {a.timesteps} must be at least 1")
    n_eval = a.eval_seeds if a.eval_seeds is not None else (4 if a.quick else len(TEST_SEEDS))
    if n_eval < 2:
        p.error(f"--eval-seeds {n_eval} must be at least 2")
    first = 0 if a.dev_seeds else TEST_SEEDS[0]
    if a.cpus is not None and a.cpus < 1:
        p.error(f"--cpus {a.cpus} must be at least 1")
    missing = [str(d) for d in a.reuse if not d.is_dir()]
    if missing:
        p.error(f"--reuse {' '.join(missing)}: no such directory")
    if a.max_retries < 0:
        p.error(f"--max-retries {a.max_retries} must be at least 0")
    if not a.checkpoint_every >= 0:
        p.error(f"--checkpoint-every {a.checkpoint_every} must be a number of seconds ≥ 0")
    if algos or delays:
        arms = tuple((x, d) for x in (algos or list(DEFAULT_ALGOS)) for d in (delays or [0.0]))
    else:
        arms = (("ppo", 0.0), ("sac", 0.0)) if a.quick else DEFAULT_PLAN.arms
    steps = a.timesteps or (QUICK_TIMESTEPS if a.quick else None)
    timesteps = {x: steps or DEFAULT_TIMESTEPS[x] for x in ALGOS}
    plan = Plan(
        tasks=tuple(tasks),
        arms=arms,
        train_seeds=tuple(range(k)),
        timesteps=timesteps,
        eval_seeds=tuple(range(first, first + n_eval)),
    )
    return a, plan


def main(argv: list[str] | None = None) -> int:
    args, plan = _args(argv)
    if args.coverage is not None:
        rows = coverage_rows()
        write_csv(args.coverage, rows)
        print("| design | R × E | sd of the training seed | rate | coverage | mean width |")
        print("|---|---|---|---|---|---|")
        for r in rows:
            print(f"| {r['design']} | {r['train_seeds']} × {r['eval_seeds']} | {r['sd_train']} "
                  f"| {r['rate']} | {r['coverage']:.3f} | {r['mean_width']:.2f} |")  # fmt: skip
        return 0
    start = time.perf_counter()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    reuse(plan.train_jobs(), out, args.reuse)
    try:
        runs = run_study(
            plan,
            out,
            address=args.address,
            num_cpus=args.cpus,
            progress=not args.no_progress,
            fail_fast=args.fail_fast,
            max_retries=args.max_retries,
            checkpoint_s=args.checkpoint_every,
        )
    except JobsFailed as error:
        print(error, file=sys.stderr)
        return 1
    md = write_study(plan, out, runs, time.perf_counter() - start)
    print(md)
    print(f"wrote {out}/ in {time.perf_counter() - start:.0f} s", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
