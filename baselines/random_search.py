"""Time to a standing linear policy by Augmented Random Search (python -m baselines.random_search).

ARS (Mania et al. 2018; sb3-contrib's ``ARS`` with :mod:`baselines.train`'s hyperparameters, on
:func:`baselines.train.make_env`'s SB3 VecEnv in the agents' frame) trains a linear policy
b = W z (z the frame's observation, b the excitation offset from the reference excitation),
one update at a time. After each update the current W is evaluated deterministically on the
protocol's development seeds 0..99 (:func:`swaygym.benchmark.evaluate.evaluate`); the first W
that falls there no more often than LQR does (never on QuietStanding; PushRecovery-v0 pushes
some starts past what any controller recovers, and LQR falls on 21 of the 100) is the standing
policy, and it is then evaluated once on the first 20 test seeds, beside LQR on the same seeds.
That stopping rule was tightened once after a result on those 20 test seeds (development seeds
0..19 before: docs/performance.md), so the 20-seed figures are a timing, not a clean test
score; ``--rescore`` scores the shipped final gains on all 100 test seeds with the protocol's
intervals, retraining nothing. Reported: the updates, env steps and wall time to that W
(training alone, and with the development evaluations), its falls and score on the test
seeds, and W as a gain in the units of swaygym's LQR gain K (:func:`baselines.ars.gain`)
beside K.

Writes under ``--out`` (default ``docs/random_search``): ``curve_<task>.csv`` (per update: env
steps, wall time, development falls and score), ``gain_<task>.csv`` (K_ARS and K_LQR entry by
entry) and ``results.md``; with ``--rescore``, ``test_seeds.csv``, ``test_seeds_episodes.csv``
and ``test_seeds.md`` (:func:`rescore`).
"""

from __future__ import annotations

import argparse
import os
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, cast

import numpy as np
from swaygym.benchmark import protocol

ROOT = Path(__file__).resolve().parents[1]
#: The development seeds a policy is selected on (the protocol's first 100: on the first 20
#: alone, the first W to stand on QuietStanding fell on 1 of the 20 test seeds).
DEV_SEEDS = tuple(protocol.DEVELOPMENT_SEEDS[:100])
#: The test seeds of the report (the protocol's first 20).
TEST_SEEDS = tuple(protocol.TEST_SEEDS[:20])
#: Updates before a run gives up (default 150; each steps 16 candidates × 8 episodes).
MAX_UPDATES = 150


@dataclass
class Result:
    """One run's time to a standing policy."""

    task: str
    seed: int
    n_envs: int
    #: Whether the training envs stepped across SIMD lanes (``lanes=True``).
    lanes: bool = False
    #: Per update: (update, env steps, training wall s, total wall s, dev falls, dev score).
    curve: list[tuple[int, int, float, float, int, float]] = field(default_factory=list)
    stood: bool = False
    test_falls: int = -1
    test_score: float = float("nan")
    test_normalised: float = float("nan")
    lqr_dev_falls: int = -1
    lqr_test_falls: int = -1
    lqr_test_score: float = float("nan")
    k_ars: np.ndarray = field(default_factory=lambda: np.zeros(0))
    k_lqr: np.ndarray = field(default_factory=lambda: np.zeros(0))
    names: list[str] = field(default_factory=list)


def _evaluate(policy: Any, task: str, seeds: tuple[int, ...]) -> tuple[int, float, float]:
    from swaygym.benchmark.evaluate import evaluate

    ev = evaluate(policy, task, 0.0, seeds, progress=False)
    e = ev.episodes
    return int(e["fall"].sum()), float(e["score"].mean()), float(np.mean(e["normalised"]))


def time_to_stand(
    task: str,
    seed: int = 0,
    max_updates: int = MAX_UPDATES,
    progress: bool = True,
    lanes: bool = False,
) -> Result:
    """Train ARS on ``task`` until its W falls on the development seeds no more often than LQR
    (or ``max_updates``) and evaluate that W and LQR on the test seeds; ``lanes`` steps the
    training envs across SIMD lanes (the evaluations stay on the scalar reference path)."""
    import torch
    from stable_baselines3.common.utils import set_random_seed
    from swaygym.agents import FramedPolicy, frame_of
    from swaygym.controllers import LQRController
    from tqdm.auto import tqdm

    from baselines.ars import gain
    from baselines.train import N_ENVS, env_id, make_env, new_model

    torch.set_num_threads(1)
    set_random_seed(seed)
    n_envs = N_ENVS["ars"]
    env = make_env(task, n_envs, seed, lanes=lanes)
    model = new_model("ars", env, seed)
    frame = frame_of(env_id(task))
    policy = FramedPolicy(model, frame)
    result = Result(task, seed, n_envs, lanes, names=list(frame.obs_names))
    lqr = LQRController.for_task(task, symmetric=True)
    result.lqr_dev_falls = _evaluate(lqr, task, DEV_SEEDS)[0]
    result.lqr_test_falls, result.lqr_test_score, _ = _evaluate(lqr, task, TEST_SEEDS)
    train_s, start = 0.0, time.perf_counter()
    bar = tqdm(range(1, max_updates + 1), desc=f"ARS {task}", disable=not progress)
    for update in bar:
        t0 = time.perf_counter()
        model.learn(total_timesteps=1, reset_num_timesteps=update == 1)  # one update
        train_s += time.perf_counter() - t0
        falls, score, _ = _evaluate(policy, task, DEV_SEEDS)
        total_s = time.perf_counter() - start
        result.curve.append((update, int(model.num_timesteps), train_s, total_s, falls, score))
        bar.set_postfix(steps=model.num_timesteps, dev_falls=falls, score=f"{score:.3f}")
        if falls <= result.lqr_dev_falls:
            result.stood = True
            break
    bar.close()
    env.close()
    result.test_falls, result.test_score, result.test_normalised = _evaluate(
        policy, task, TEST_SEEDS
    )
    # ARS's linear policy: action_net = Sequential(Linear(n_obs, n_act, bias=False)[, Tanh])
    action_net = cast("torch.nn.Sequential", model.policy.action_net)
    weights = cast("torch.nn.Linear", action_net[0]).weight.detach().cpu().numpy()
    result.k_ars = gain(weights, frame.scale)
    result.k_lqr = np.asarray(lqr.k, float)
    return result


def write(out: Path, results: list[Result], load: str) -> str:
    """The CSV files and the Markdown of ``results``; returns the Markdown."""
    from baselines.multiseed import write_csv

    out.mkdir(parents=True, exist_ok=True)
    lines = [
        f"ARS (sb3-contrib's, candidates batched: baselines.ars; linear policy, "
        f"{results[0].n_envs} envs{', lanes' if results[0].lanes else ''}; load average {load}). "
        f"Standing: no more falls than LQR on development seeds {DEV_SEEDS[0]}..{DEV_SEEDS[-1]}; "
        f"then once on test seeds {TEST_SEEDS[0]}..{TEST_SEEDS[-1]}, beside LQR.",
        "",
        "| task | seed | stood on dev (LQR's dev falls) | updates | env steps | training wall (s) "
        "| with dev evaluations (s) | test falls (LQR's) | test score (LQR's) | test normalised |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in results:
        keys = ("update", "env_steps", "train_wall_s", "total_wall_s", "dev_falls", "dev_score")
        write_csv(out / f"curve_{r.task}.csv", [dict(zip(keys, c, strict=True)) for c in r.curve])
        rows = [
            {"muscle": m, "state": n, "k_ars": float(r.k_ars[i, j]), "k_lqr": float(r.k_lqr[i, j])}
            | {"ratio": float(r.k_ars[i, j] / r.k_lqr[i, j]) if r.k_lqr[i, j] else float("nan")}
            for i, m in enumerate(_muscles(r))
            for j, n in enumerate(r.names)
        ]
        write_csv(out / f"gain_{r.task}.csv", rows)
        update, steps, train_s, total_s, _, _ = r.curve[-1]
        lines.append(
            f"| {r.task} | {r.seed} | {'yes' if r.stood else 'no'} ({r.lqr_dev_falls}) | {update} "
            f"| {steps:,} | {train_s:.0f} | {total_s:.0f} | {r.test_falls}/{len(TEST_SEEDS)} "
            f"({r.lqr_test_falls}) | {r.test_score:.4f} ({r.lqr_test_score:.4f}) "
            f"| {r.test_normalised:.3f} |"
        )
    for r in results:
        lines += ["", f"K on {r.task} (excitation per unit state: rad, rad/s, m, activation):", ""]
        lines += ["| muscle | " + " | ".join(r.names) + " |", "|---" * (len(r.names) + 1) + "|"]
        for i, m in enumerate(_muscles(r)):
            lines.append(f"| {m} ARS | " + " | ".join(f"{v:.4g}" for v in r.k_ars[i]) + " |")
            lines.append(f"| {m} LQR | " + " | ".join(f"{v:.4g}" for v in r.k_lqr[i]) + " |")
    md = "\n".join(lines) + "\n"
    (out / "results.md").write_text(md)
    return md


def _muscles(r: Result) -> list[str]:
    return [n.removeprefix("a_") for n in r.names if n.startswith("a_")]


#: The training seeds of the shipped runs and the folder of each under ``--out``.
SHIPPED_SEEDS = {0: ".", 1: "seed1", 2: "seed2"}


def read_gain(path: Path, names: list[str]) -> np.ndarray:
    """K_ARS of a ``gain_<task>.csv`` (:func:`write`) as a (muscles, states) array, its columns
    in the order ``names`` (the frame's observation names)."""
    import csv

    with open(path, newline="") as fh:
        rows = list(csv.DictReader(fh))
    muscles = list(dict.fromkeys(r["muscle"] for r in rows))
    k = {(r["muscle"], r["state"]): float(r["k_ars"]) for r in rows}
    return np.array([[k[(m, n)] for n in names] for m in muscles])


def gain_policy(task: str, k: np.ndarray) -> Any:
    """The linear policy whose gain (:func:`baselines.ars.gain`) is ``k``, as training ran it:
    an ARS model of :func:`baselines.train.new_model` with W = −K diag(s), through the frame
    (:class:`swaygym.agents.FramedPolicy`), so that its actions are clipped as in training."""
    import torch
    from swaygym.agents import FramedPolicy, frame_of

    from baselines.train import N_ENVS, env_id, make_env, new_model

    env = make_env(task, N_ENVS["ars"], 0)
    model = new_model("ars", env, 0)
    env.close()
    frame = frame_of(env_id(task))
    action_net = cast("torch.nn.Sequential", model.policy.action_net)
    layer = cast("torch.nn.Linear", action_net[0])
    w = -np.asarray(k, float) * np.asarray(frame.scale, float)[None, :]
    with torch.no_grad():
        layer.weight.copy_(torch.as_tensor(w, dtype=layer.weight.dtype))
    return FramedPolicy(model, frame)


def _episode_rows(
    task: str, arm: str, train_seed: Any, e: dict[str, Any], possible: np.ndarray
) -> list[dict[str, Any]]:
    """One row per episode of ``e`` (an evaluation's episodes) for ``test_seeds_episodes.csv``."""
    return [
        {"task": task, "arm": arm, "train_seed": train_seed, "seed": int(e["seed"][i])}
        | {"normalised": float(e["normalised"][i]), "score": float(e["score"][i])}
        | {"fall": bool(e["fall"][i]), "recoverable": bool(possible[i])}
        for i in range(len(e["seed"]))
    ]


def rescore(out: Path, tasks: list[str], progress: bool = False) -> str:
    """The shipped final gains (training seeds 0-2 under ``out``) on all of protocol v1's test
    seeds, beside LQR on the same seeds, with the protocol's intervals
    (:func:`swaygym.benchmark.scorecard.summary_rows`: crossed bootstrap over the 3 training
    seeds × the test seeds, paired with LQR), and the fall difference from LQR (paired) and the
    falls on PushRecovery's recoverable starts. Nothing is retrained or selected: each W is the
    one its run stopped at. Writes ``test_seeds.csv`` (the rows), ``test_seeds_episodes.csv``
    (every episode) and ``test_seeds.md``; returns the Markdown."""
    from swaygym.agents import frame_of
    from swaygym.benchmark import scorecard, stats
    from swaygym.benchmark.region import impossible_starts

    from baselines.multiseed import cell, short_float, write_csv
    from baselines.train import env_id

    seeds = tuple(protocol.TEST_SEEDS)
    possible = impossible_starts(seeds) == 0.0
    rows, episodes = [], []
    lines = [
        f"ARS's final W of each shipped run (training seeds {', '.join(map(str, SHIPPED_SEEDS))}; "
        f"the stopping rule of {DEV_SEEDS[0]}..{DEV_SEEDS[-1]}, fixed before this evaluation) on "
        f"test seeds {seeds[0]}..{seeds[-1]}, no retraining; LQR on the same seeds. Intervals: "
        "crossed bootstrap over the 3 training seeds × the test seeds (the protocol's "
        "`summary_rows`), differences paired with LQR on the seeds. The first 20 test seeds "
        "repeat each run's own report.",
        "",
        "| task | runs × episodes | normalised | minus LQR (paired) | P(> LQR) | fall rate "
        "| falls minus LQR (paired) | falls, recoverable starts | per seed: falls, normalised "
        "(first 20: falls, score) |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for task in tasks:
        names = list(frame_of(env_id(task)).obs_names)
        k = {s: read_gain(out / d / f"gain_{task}.csv", names) for s, d in SHIPPED_SEEDS.items()}
        policies = [gain_policy(task, k[s]) for s in SHIPPED_SEEDS]
        row, runs, lqr = scorecard.score_task(policies, "ars", task, 0.0, seeds, progress=progress)
        falls = np.stack([np.asarray(r.episodes["fall"], float) for r in runs])
        lqr_falls = np.asarray(lqr.episodes["fall"], float)[None, :]
        d = stats.paired_difference(falls, lqr_falls)
        row |= {"falls_vs_lqr": d.point, "falls_vs_lqr_low": d.low, "falls_vs_lqr_high": d.high}
        rec = stats.crossed_bootstrap(falls[:, possible], bounds=(0.0, 1.0))
        row |= {"recoverable_fall_rate": rec.point, "recoverable_low": rec.low}
        row |= {"recoverable_high": rec.high, "lqr_fall_rate": float(lqr_falls.mean())}
        row["lqr_normalised"] = float(np.mean(lqr.episodes["normalised"]))
        rows.append(row)
        per_seed = []
        for s, r in zip(SHIPPED_SEEDS, runs, strict=True):
            e = r.episodes
            first = f"{int(e['fall'][:20].sum())}, {float(np.mean(e['score'][:20])):.4f}"
            per_seed.append(
                f"seed {s}: {int(e['fall'].sum())}, {float(np.mean(e['normalised'])):.3f} ({first})"
            )
            episodes += _episode_rows(task, "ars", s, e, possible)
        e = lqr.episodes
        episodes += _episode_rows(task, "lqr", "", e, possible)
        lqr_first = f"{int(e['fall'][:20].sum())}, {float(np.mean(e['score'][:20])):.4f}"
        lines.append(
            f"| {task} | {len(runs)} × {len(seeds)} "
            f"| {cell(row['normalised'], row['normalised_low'], row['normalised_high'])} "
            f"| {cell(row['vs_lqr'], row['vs_lqr_low'], row['vs_lqr_high'], '{:+.3f}')} "
            f"| {cell(row['p_above_lqr'], row['p_low'], row['p_high'], '{:.2f}')} "
            f"| {cell(row['fall_rate'], row['fall_low'], row['fall_high'], '{:.2f}')} "
            f"| {cell(d.point, d.low, d.high, '{:+.3f}')} "
            f"| {cell(rec.point, rec.low, rec.high)} of {int(possible.sum())} "
            f"| {'; '.join(per_seed)}; LQR {int(lqr_falls.sum())} ({lqr_first}) |"
        )
    write_csv(out / "test_seeds.csv", rows)
    write_csv(out / "test_seeds_episodes.csv", episodes, short_float)
    md = "\n".join(lines) + "\n"
    (out / "test_seeds.md").write_text(md)
    return md


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m baselines.random_search", description=__doc__.split(
        "\n\n")[0])  # fmt: skip
    p.add_argument("--tasks", default="QuietStanding,PushRecovery", help="comma-separated")
    p.add_argument("--seed", type=int, default=0, help="training seed")
    p.add_argument("--max-updates", type=int, default=MAX_UPDATES)
    p.add_argument("--out", type=Path, default=ROOT / "docs" / "random_search")
    p.add_argument("--lanes", action="store_true", help="train on envs stepped across SIMD lanes")
    p.add_argument("--no-progress", action="store_true")
    p.add_argument(
        "--rescore", action="store_true",
        help="train nothing: score --out's shipped final gains (training seeds 0-2) on all "
        "100 test seeds with the protocol's intervals (test_seeds.csv, .md)",
    )  # fmt: skip
    args = p.parse_args(argv)
    if args.rescore:
        print(rescore(args.out, args.tasks.split(","), progress=not args.no_progress))
        return 0
    results = [
        time_to_stand(
            t, args.seed, args.max_updates, progress=not args.no_progress, lanes=args.lanes
        )
        for t in args.tasks.split(",")
    ]
    load = ", ".join(f"{x:.2f}" for x in os.getloadavg())
    print(write(args.out, results, load))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
