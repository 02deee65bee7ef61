"""Whether the study's figures depend on the integrator's step: ``python -m baselines.stepsize``.

Every evaluation of the multi-seed study (:data:`baselines.multiseed.DEFAULT_PLAN`: the committed
models under ``docs/study/models`` and the model-based controllers) is run twice on the protocol's
test seeds, at the default integrator step (``max_step`` = the control step, 10 ms: one SDIRK3
step per control step) and at :data:`FINE_STEP` (16 steps per control step), through the same
:func:`swaygym.benchmark.evaluate.evaluate` as the study (``max_step`` is a Batch keyword that it
passes on). The statistics are the study's own (:func:`baselines.multiseed.per_task` and
:func:`~baselines.multiseed.aggregate`: the crossed bootstrap of :mod:`swaygym.benchmark.stats`
over training seeds × evaluation seeds), and each figure at the fine step is set beside the
published one (``docs/study/per_task.csv``, ``aggregate.csv``): it *agrees* where its mean lies
inside the published 95% interval. The paired difference fine − default (the same models on the
same seeds, paired by run and seed: :func:`paired_by_run`) says by how much it moved, and
the re-evaluation at the default step is checked against the published per-episode records
(``docs/study/episodes.csv``, 7 significant digits).

Writes under ``--out`` (default ``docs/stepsize``):

- ``episodes_default.csv``, ``episodes_fine.csv``: every run's episodes at each step (the study's
  ``episodes.csv`` columns);
- ``comparison.csv``: per task × arm × metric, the published figure, the fine step's and their
  paired difference, and the verdict; ``aggregate.csv``: the same for the aggregates over tasks;
- ``results.md``: the tables of ``docs/performance.md``.

No intermittency fit is made (it reads the same episodes and costs minutes per run).
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from swaygym import options
from swaygym.benchmark import stats

from baselines import multiseed
from baselines.arms import SENSORY
from baselines.multiseed import DEFAULT_PLAN, Plan, Run, arm_label, parse_delay_tag

ROOT = Path(__file__).resolve().parents[1]
#: The committed study (its models, per-episode records and tables).
STUDY = ROOT / "docs" / "study"
#: The integrator's default largest step (s): the control step, one SDIRK3 step per control step
#: (:data:`swaygym.options.CORE_DEFAULTS`).
DEFAULT_STEP = float(options.CORE_DEFAULTS["max_step"])
#: The fine step (s, default 0.625 ms = 10 ms / 16): the step at which ``tests/test_accuracy.py``
#: holds θ within 1e-3° of scipy's Radau under random excitations.
FINE_STEP = 0.000625
#: The metrics compared (the study's per-episode metrics and its paired rows against LQR).
METRICS = ("fall_rate", "normalised", "score", "rms_sway_deg", "effort")
#: Relative tolerance of *agrees* on episodes read back (``--rerender``): half a unit of the
#: seventh significant digit that ``episodes_*.csv`` keeps, so that a zero-width published
#: interval (the constant excitation's effort) still holds the rounded mean.
REREAD_TOL = 5e-7


def eval_jobs(plan: Plan, study: Path, names: Sequence[str] | None = None) -> list[Any]:
    """The study's evaluation jobs of ``plan`` (models read from the study directory ``study``),
    the model-based controllers kept only where their name is in ``names`` (all when ``None``)."""
    from baselines.arms import ALGOS

    jobs = plan.eval_jobs(study)
    return [j for j in jobs if names is None or j.kwargs["controller"] in ALGOS + tuple(names)]


def evaluate_run(job: Any, max_step: float) -> Run:
    """One study evaluation job, run at integrator step ``max_step`` (s), as a
    :class:`baselines.multiseed.Run` (its per-episode records, without the intermittency fit)."""
    from swaygym.benchmark.evaluate import evaluate
    from swaygym.benchmark.scorecard import load_agent

    from baselines.arms import ALGOS, controllers

    kw = job.kwargs
    task, name = kw["task"], kw["controller"]
    if name in ALGOS:
        policy = load_agent(str(job.inputs["model.zip"]), task)
    else:
        policy = controllers(task)[name]
    ev = evaluate(
        policy, task, kw["obs_delay"], kw["seeds"], episode_steps=kw["episode_steps"],
        progress=False, max_step=float(max_step),
    )  # fmt: skip
    seed = job.key[4] if len(job.key) > 4 else None
    return Run(
        task=task,
        delay=float(kw["obs_delay"]),
        controller=name,
        seed=None if seed is None else int(seed.removeprefix("seed")),
        episodes={k: v for k, v in ev.episodes.items() if k != "seed"},
        fit=None,
        eval_seeds=tuple(kw["seeds"]),
    )


def evaluate_all(
    jobs: Sequence[Any], steps: Sequence[float], progress: bool = True
) -> dict[float, list[Run]]:
    """Every job at every integrator step, job by job (one process)."""
    from tqdm.auto import tqdm

    out: dict[float, list[Run]] = {s: [] for s in steps}
    bar = tqdm(total=len(jobs) * len(steps), desc="evaluate", disable=not progress)
    for job in jobs:
        for s in steps:
            bar.set_postfix_str(f"{job.label} at {s * 1e3:g} ms")
            out[s].append(evaluate_run(job, s))
            bar.update()
    bar.close()
    return out


def read_csv(path: Path) -> list[dict[str, str]]:
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


def published_episodes(path: Path) -> dict[tuple[str, str, str, int], dict[str, float]]:
    """The published episodes' return and fall (1.0 or 0.0) by (task, arm label, training seed
    or "", evaluation seed). A sensing study's rows on the senses (``delay_s`` ``"sensory"``)
    are read as the arms on the senses."""
    out = {}
    for r in read_csv(path):
        arm = arm_label(r["arm"], SENSORY if r["delay_s"] == SENSORY else float(r["delay_s"]))
        key = (r["task"], arm, r["train_seed"], int(r["eval_seed"]))
        out[key] = {"return": float(r["return"]), "fall": float(r["fall"] == "True")}
    return out


def read_runs(path: Path) -> list[Run]:
    """The runs of an ``episodes_*.csv`` of this command (the metrics the comparison reads)."""
    groups: dict[tuple[str, str, str, str], list[dict[str, str]]] = {}
    for r in read_csv(path):
        groups.setdefault((r["task"], r["delay_s"], r["arm"], r["train_seed"]), []).append(r)
    runs = []
    for (task, delay, arm, train), rows in groups.items():
        episodes = {k: np.array([float(r[k]) for r in rows]) for k in READ_METRICS}
        episodes["fall"] = np.array([r["fall"] == "True" for r in rows])
        runs.append(
            Run(task, float(delay), arm, int(train) if train else None, episodes, None,
                eval_seeds=tuple(int(r["eval_seed"]) for r in rows))
        )  # fmt: skip
    return runs


#: The per-episode metrics :func:`read_runs` reads back (``fall`` besides).
READ_METRICS = ("return", "score", "normalised", "rms_sway_deg", "effort")


def reproduction(runs: Sequence[Run], published: dict[tuple, dict[str, float]]) -> dict[str, Any]:
    """How the default step's re-evaluation matches the published episodes: the episodes found,
    the fall flags that differ and the largest relative difference of the return."""
    found, falls, worst = 0, 0, 0.0
    for r in runs:
        arm, train = arm_label(r.controller, r.delay), "" if r.seed is None else str(r.seed)
        for i, s in enumerate(r.eval_seeds or ()):
            p = published.get((r.task, arm, train, int(s)))
            if p is None:
                continue
            found += 1
            falls += int(bool(r.episodes["fall"][i]) != bool(p["fall"]))
            ret = float(r.episodes["return"][i])
            worst = max(worst, abs(ret - p["return"]) / max(abs(p["return"]), 1.0))
    return {"episodes": found, "fall_flags_differ": falls, "max_rel_return_diff": worst}


def _published_rows(path: Path, keys: Sequence[str]) -> dict[tuple[str, ...], dict[str, str]]:
    return {tuple(r[k] for k in keys): r for r in read_csv(path)} if path.exists() else {}


def compare_per_task(
    default: list[Run], fine: list[Run], published: Path | None = None, rel_tol: float = 1e-12
) -> list[dict[str, Any]]:
    """Rows per task × arm × metric: the default step's figure (the published one where
    ``published``, the study's ``per_task.csv``, has it, else the re-evaluation's), the fine
    step's, their paired difference (:func:`paired_by_run`), the fall counts and whether the
    fine mean lies in the default's interval, widened by ``rel_tol`` relative (so that a
    zero-width interval holds its own mean; :data:`REREAD_TOL` for episodes read back)."""
    pub = _published_rows(published, ("task", "arm", "metric")) if published else {}
    at_default = {(r["task"], r["arm"], r["metric"]): r for r in multiseed.per_task(default)}
    at_fine = {(r["task"], r["arm"], r["metric"]): r for r in multiseed.per_task(fine)}
    groups_d, groups_f = multiseed._groups(default), multiseed._groups(fine)
    rows = []
    for (task, arm), group in groups_f.items():
        for metric in METRICS:
            f = at_fine.get((task, arm, metric))
            if f is None:
                continue
            d = pub.get((task, arm, metric)) or at_default[(task, arm, metric)]
            _check_paired(group, groups_d[(task, arm)])
            x = multiseed.episode_matrix(group, metric)
            y = multiseed.episode_matrix(groups_d[(task, arm)], metric)
            diff = paired_by_run(x, y)
            source = "published" if (task, arm, metric) in pub else "re-evaluated"
            rows.append(_comparison_row(task, arm, metric, d, f, diff, source, rel_tol))
            if metric == "fall_rate":
                rows[-1] |= {"falls_default": int(np.nansum(y)), "falls_fine": int(np.nansum(x))}
                rows[-1]["flips"] = int(np.sum(x != y))
                rows[-1]["episodes"] = int(x.size)
    return rows


def paired_by_run(x: np.ndarray, y: np.ndarray) -> stats.Interval:
    """mean(X − Y) of the same runs on the same seeds, ``(R, E)`` each (row i of both is
    training seed i, column j evaluation seed j), with the crossed bootstrap of the per-(run,
    seed) differences (:func:`swaygym.benchmark.stats.crossed_bootstrap`: training seeds and
    evaluation seeds drawn jointly for both steps). An entry undefined at either step (the sway
    of a fall) is left out. :func:`~swaygym.benchmark.stats.paired_difference` pairs only the
    columns: it treats the two steps' runs as independent draws of training seeds, which for
    the agents makes the interval as wide as the spread between training seeds."""
    return stats.crossed_bootstrap(np.asarray(x, float) - np.asarray(y, float))


def _check_paired(fine: Sequence[Run], default: Sequence[Run]) -> None:
    """Refuse to pair runs that are not the same training seeds on the same evaluation seeds."""
    a = [(r.seed, r.eval_seeds) for r in fine]
    b = [(r.seed, r.eval_seeds) for r in default]
    if a != b:
        raise ValueError(
            f"{fine[0].task} {fine[0].controller}: the fine step's runs (training seed, "
            f"evaluation seeds) {a} are not the default step's {b}"
        )


def _comparison_row(
    task: str, arm: str, metric: str, d: dict, f: dict, diff: Any, source: str, rel_tol: float
) -> dict[str, Any]:
    lo, hi = float(d["ci_low"]), float(d["ci_high"])
    mean = float(f["mean"])
    tol = rel_tol * max(1.0, abs(mean))  # a zero-width interval (no falls) holds its own mean
    return {
        "task": task, "arm": arm, "metric": metric, "default_source": source,
        "default_mean": float(d["mean"]), "default_low": lo, "default_high": hi,
        "fine_mean": mean, "fine_low": float(f["ci_low"]), "fine_high": float(f["ci_high"]),
        "diff_mean": float(diff.point), "diff_low": float(diff.low), "diff_high": float(diff.high),
        "agrees": bool(lo - tol <= mean <= hi + tol),
        "falls_default": "", "falls_fine": "", "episodes": "", "flips": "",
    }  # fmt: skip


def compare_aggregate(
    default: list[Run],
    fine: list[Run],
    tasks: Sequence[str],
    published: Path | None = None,
    rel_tol: float = 1e-12,
) -> list[dict[str, Any]]:
    """Rows per arm × estimator (IQM, mean, median over tasks): default (published where it
    is) and fine figures and whether the fine point lies in the default's interval (widened
    by ``rel_tol`` relative, as in :func:`compare_per_task`)."""
    pub = _published_rows(published, ("arm", "estimator")) if published else {}
    at_default = {(r["arm"], r["estimator"]): r for r in multiseed.aggregate(default, tasks)}
    rows = []
    for f in multiseed.aggregate(fine, tasks):
        key = (f["arm"], f["estimator"])
        d = pub.get(key) or at_default[key]
        lo, hi = float(d["ci_low"]), float(d["ci_high"])
        tol = rel_tol * max(1.0, abs(float(f["point"])))
        rows.append(
            {"arm": key[0], "estimator": key[1], "default_point": float(d["point"])}
            | {"default_low": lo, "default_high": hi, "fine_point": float(f["point"])}
            | {"fine_low": float(f["ci_low"]), "fine_high": float(f["ci_high"])}
            | {"agrees": bool(lo - tol <= float(f["point"]) <= hi + tol)}
        )
    return rows


def _cell(mean: float, lo: float, hi: float, fmt: str) -> str:
    return multiseed.cell(mean, lo, hi, fmt)


#: Formats of the Markdown table's metrics, and of their paired differences (a fall flip moves
#: a rate by 0.002; the normalised score moves by 1e-4 where it moves at all).
FORMATS = {"fall_rate": "{:.2f}", "normalised": "{:.3f}"}
DIFF_FORMATS = {"fall_rate": "{:+.3f}", "normalised": "{:+.4f}"}


def markdown(rows: list[dict[str, Any]], agg: list[dict[str, Any]], meta: dict[str, Any]) -> str:
    """The fall rate and normalised score per task × arm at both steps, and the aggregates."""
    lines = [
        f"Default step {meta['default_ms']:g} ms, fine step {meta['fine_ms']:g} ms; "
        f"{meta['runs']} runs × {meta['seeds']} test seeds; the default column is "
        + (
            "the published figure (docs/study/per_task.csv)"
            if rows and rows[0]["default_source"] == "published"
            else "the re-evaluation at the default step"
        )
        + " with its 95% crossed-bootstrap interval; Δ is the paired "
        "difference fine − default (paired by run and seed: each model's two evaluations of one "
        "start, training and evaluation seeds resampled together); *agrees*: the fine mean lies "
        "in the default's interval. Re-evaluation at the default step against "
        f"docs/study/episodes.csv: "
        f"{meta['repro']['episodes']} episodes, {meta['repro']['fall_flags_differ']} fall flags "
        f"differ, largest relative return difference {meta['repro']['max_rel_return_diff']:.1e}. "
        f"Wall time {meta['wall_s']:.0f} s (load average {meta['load']}).",
        "",
        "| task | arm | falls default → fine (episodes whose fall flips) | fall rate, default "
        "| fall rate, fine | Δ falls "
        "| normalised, default | normalised, fine | Δ normalised | agrees |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    by = {(r["task"], r["arm"], r["metric"]): r for r in rows}
    for task, arm in dict.fromkeys((r["task"], r["arm"]) for r in rows):
        fr, nr = by.get((task, arm, "fall_rate")), by.get((task, arm, "normalised"))
        cells = []
        for r, metric in ((fr, "fall_rate"), (nr, "normalised")):
            if r is None:
                cells += ["–"] * 3
                continue
            fmt = FORMATS[metric]
            cells += [
                _cell(r["default_mean"], r["default_low"], r["default_high"], fmt),
                _cell(r["fine_mean"], r["fine_low"], r["fine_high"], fmt),
                _cell(r["diff_mean"], r["diff_low"], r["diff_high"], DIFF_FORMATS[metric]),
            ]
        agree = all(r["agrees"] for r in (fr, nr) if r is not None)
        counts = "–"
        if fr:
            counts = f"{fr['falls_default']} → {fr['falls_fine']} / {fr['episodes']}"
            counts += f" ({fr['flips']} flip{'s' * (fr['flips'] != 1)})" if fr["flips"] else ""
        lines.append(f"| {task} | {arm} | {counts} | " + " | ".join(cells)
                     + f" | {'yes' if agree else '**no**'} |")  # fmt: skip
    lines += ["", "| arm | estimator | default | fine | agrees |", "|---|---|---|---|---|"]
    for r in agg:
        d = _cell(r["default_point"], r["default_low"], r["default_high"], "{:.3f}")
        f = _cell(r["fine_point"], r["fine_low"], r["fine_high"], "{:.3f}")
        lines.append(f"| {r['arm']} | {r['estimator']} | {d} | {f} | "
                     f"{'yes' if r['agrees'] else '**no**'} |")  # fmt: skip
    return "\n".join(lines) + "\n"


def _arm(text: str) -> tuple[str, float]:
    """``"ppo@58ms"`` -> ("ppo", 0.058); ``"sac"`` -> ("sac", 0.0)."""
    algo, _, tag = text.partition("@")
    return algo, parse_delay_tag(tag) if tag else 0.0


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="python -m baselines.stepsize", description=__doc__.split(
        "\n\n")[0])  # fmt: skip
    p.add_argument("--out", type=Path, default=ROOT / "docs" / "stepsize", help="output folder")
    p.add_argument("--study", type=Path, default=STUDY, help="the study (models/, its CSVs)")
    p.add_argument("--tasks", default=",".join(DEFAULT_PLAN.tasks), help="comma-separated")
    p.add_argument(
        "--arms", default="ppo,sac,ppo@58ms", help="agent arms, ALGO[@DELAYms], comma-separated"
    )
    p.add_argument(
        "--controllers", default=None,
        help="model-based controllers to keep, comma-separated (default all of the study's)",
    )  # fmt: skip
    p.add_argument("--train-seeds", type=int, default=len(DEFAULT_PLAN.train_seeds))
    p.add_argument(
        "--seeds", type=int, default=len(multiseed.TEST_SEEDS), help="the first N test seeds"
    )
    p.add_argument("--fine-step", type=float, default=FINE_STEP, help="fine max_step (s)")
    p.add_argument("--no-progress", action="store_true")
    p.add_argument(
        "--rerender", action="store_true",
        help="recompute the tables from --out's episodes_*.csv and meta.json, evaluating nothing "
        "(the episodes have 7 significant digits: differences below ~1e-6 of a value near 1 "
        "are lost, and *agrees* allows for the rounding, REREAD_TOL)",
    )  # fmt: skip
    return p


def run(args: argparse.Namespace) -> str:
    """Evaluate (or, with ``--rerender``, read the episodes back), compare and write; returns
    the Markdown."""
    plan = Plan(
        tasks=tuple(args.tasks.split(",")),
        arms=tuple(_arm(a) for a in args.arms.split(",") if a),
        train_seeds=tuple(range(args.train_seeds)),
        eval_seeds=tuple(multiseed.TEST_SEEDS[: args.seeds]),
    )
    names = args.controllers.split(",") if args.controllers else None
    jobs = eval_jobs(plan, args.study, names)
    if args.rerender:
        default, fine = (read_runs(args.out / f"episodes_{w}.csv") for w in ("default", "fine"))
        saved = json.loads((args.out / "meta.json").read_text())
        wall, load, repro = saved["wall_s"], saved["load"], saved["repro"]
    else:
        start = time.perf_counter()
        runs = evaluate_all(jobs, (DEFAULT_STEP, args.fine_step), progress=not args.no_progress)
        wall = time.perf_counter() - start
        default, fine = runs[DEFAULT_STEP], runs[args.fine_step]
        load = ", ".join(f"{x:.2f}" for x in os.getloadavg())
        repro = reproduction(default, published_episodes(args.study / "episodes.csv"))
    full = args.seeds == len(multiseed.TEST_SEEDS) and args.train_seeds == len(
        DEFAULT_PLAN.train_seeds)  # fmt: skip
    tol = REREAD_TOL if args.rerender else 1e-12
    rows = compare_per_task(default, fine, args.study / "per_task.csv" if full else None, tol)
    complete = full and all(t in plan.tasks for t in DEFAULT_PLAN.tasks)
    agg = compare_aggregate(
        default, fine, plan.tasks, args.study / "aggregate.csv" if complete else None, tol
    )
    args.out.mkdir(parents=True, exist_ok=True)
    write = multiseed.write_csv
    write(args.out / "episodes_default.csv", multiseed.episode_rows(default), multiseed.short_float)
    write(args.out / "episodes_fine.csv", multiseed.episode_rows(fine), multiseed.short_float)
    write(args.out / "comparison.csv", rows)
    write(args.out / "aggregate.csv", agg)
    meta = {"default_ms": DEFAULT_STEP * 1e3, "fine_ms": args.fine_step * 1e3, "repro": repro}
    meta |= {"runs": len(default), "seeds": args.seeds, "wall_s": wall}
    meta["load"] = load
    saved = {"wall_s": wall, "load": load, "repro": repro}
    (args.out / "meta.json").write_text(json.dumps(saved) + "\n")
    md = markdown(rows, agg, meta)
    (args.out / "results.md").write_text(md)
    return md


def main(argv: list[str] | None = None) -> int:
    print(run(_parser().parse_args(argv)))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
