"""The multi-seed study's plan, jobs, statistics and report: the library behind
``python -m baselines.study`` (the command, :mod:`baselines.study`, documents the study) and
``python -m baselines.compare``, its K = 1 case.

- :class:`Plan`: what a study trains and evaluates, as jobs of :mod:`baselines.schedule`;
- :func:`train_job`, :func:`evaluate_job`: one training run and one evaluation;
- :func:`collect`, :func:`per_task`, :func:`aggregate`, :func:`probability_of_improvement`,
  :func:`intermittency`: the statistics over the training seeds (Agarwal et al. 2021);
- :func:`write_study`, :func:`run_study`: the report and the whole study.
"""

from __future__ import annotations

import csv
import io
import json
import math
import time
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from swaygym.options import SCORE_RANGE

from baselines.schedule import DONE, Job, job_seed, run_jobs

__all__ = [
    "DEFAULT_PLAN",
    "Plan",
    "delay_tag",
    "evaluate_job",
    "run_study",
    "train_job",
]

#: Training timesteps of each algorithm (as ``baselines.compare``'s default run).
DEFAULT_TIMESTEPS = {"ppo": 1_000_000, "sac": 60_000}
QUICK_TIMESTEPS = 2_000
TASKS = ("QuietStanding", "ForwardSway", "PushRecovery")
#: Episode length of the evaluation (control steps: 10 s).
EPISODE_STEPS = 1000
#: Score = return / T lies in [SCORE_MIN, 1]: a step pays at most 1 (upright) and costs at most
#: 0.5 + 0.2 (sway and effort terms, ``src/task.rs``).
SCORE_MIN = SCORE_RANGE[0]


def delay_tag(obs_delay: float) -> str:
    """The directory name of an observation delay: ``"0ms"``, ``"58ms"``."""
    return f"{round(float(obs_delay) * 1e3):d}ms"


@dataclass(frozen=True)
class Plan:
    """What a study trains and evaluates: the cross product of ``arms`` (algorithm, delay) with
    ``tasks`` and ``train_seeds``, and the model-based controllers at every delay of an arm."""

    tasks: tuple[str, ...]
    #: (algorithm, observation delay in s) pairs.
    arms: tuple[tuple[str, float], ...]
    train_seeds: tuple[int, ...]
    timesteps: dict[str, int] = field(default_factory=lambda: dict(DEFAULT_TIMESTEPS))
    eval_seeds: tuple[int, ...] = tuple(range(20))
    episode_steps: int = EPISODE_STEPS
    #: Keep each evaluation's rollout (``rollout.npz``) for the trace and phase plots.
    keep_rollouts: bool = False

    @property
    def delays(self) -> list[float]:
        return sorted({d for _, d in self.arms})

    def train_jobs(self) -> list[Job]:
        """One job per (task, algorithm, delay, training seed): seed by seed, so that an
        interrupted study has whole seeds, and SAC (the longest) first within a seed."""
        jobs = []
        for k in self.train_seeds:
            for algo, delay in sorted(self.arms, key=lambda a: (a[0] != "sac", a[1])):
                for task in self.tasks:
                    key = ("models", task, delay_tag(delay), algo, f"seed{k}")
                    jobs.append(
                        Job(
                            key=key,
                            fn=train_job,
                            kwargs={
                                "algo": algo,
                                "task": task,
                                "timesteps": self.timesteps[algo],
                                "seed": job_seed(algo, task, delay_tag(delay), str(k)),
                                "obs_delay": delay,
                            },
                            total=self.timesteps[algo],
                            label=f"{algo.upper()} {task} {delay_tag(delay)} seed {k}",
                        )
                    )
        return jobs

    def eval_jobs(self, models: Path | None = None) -> list[Job]:
        """One job per trained model, and per model-based controller, task and delay; the
        models are read from the study directory, or from the study directory ``models``."""
        from baselines.arms import controller_names

        common = {"seeds": list(self.eval_seeds), "episode_steps": self.episode_steps}
        common["keep_rollout"] = self.keep_rollouts
        models = models.resolve() if models is not None else None  # not under the study's root
        jobs = []
        for train in self.train_jobs():
            _, task, tag, algo, seed = train.key
            jobs.append(
                Job(
                    key=("eval", task, tag, algo, seed),
                    fn=evaluate_job,
                    kwargs={
                        **common,
                        "task": task,
                        "controller": algo,
                        "obs_delay": parse_delay_tag(tag),
                    },
                    inputs={
                        name: (models / train.path if models else train.path) / name
                        for name in MODEL_FILES
                    },
                    label=f"evaluate {algo.upper()} {task} {tag} {seed}",
                )
            )
        for delay in self.delays:
            for task in self.tasks:
                for name in controller_names(task):
                    jobs.append(
                        Job(
                            key=("eval", task, delay_tag(delay), name),
                            fn=evaluate_job,
                            kwargs={**common, "task": task, "controller": name, "obs_delay": delay},
                            label=f"evaluate {name} {task} {delay_tag(delay)}",
                        )
                    )
        return jobs


def parse_delay_tag(tag: str) -> float:
    """The delay (s) of a :func:`delay_tag`: ``"58ms"`` -> 0.058."""
    return int(tag.removesuffix("ms")) / 1e3


#: The default study: PPO and SAC without delay, PPO with the thesis's 58 ms delay.
DEFAULT_PLAN = Plan(
    tasks=TASKS, arms=(("ppo", 0.0), ("sac", 0.0), ("ppo", 0.058)), train_seeds=tuple(range(5))
)

#: The files of a trained model that its evaluation needs.
MODEL_FILES = ("model.zip", "frame.json", "run.json")


# --- the jobs ----------------------------------------------------------------------------------


def train_job(
    work: Path,
    report: Any,
    *,
    algo: str,
    task: str,
    timesteps: int,
    seed: int,
    obs_delay: float,
    randomize: bool = False,
) -> dict[str, Any]:
    """Train one model into ``work`` (:func:`baselines.train.train`; ``randomize`` draws a
    subject per episode); returns its run facts."""
    from baselines.train import train

    start = time.perf_counter()
    train(
        algo,
        task,
        timesteps,
        seed,
        work,
        progress=False,
        report=report,
        obs_delay=obs_delay,
        randomize=randomize,
    )
    run = json.loads((work / "run.json").read_text())
    return {**run, "train_wall_s": time.perf_counter() - start}


def evaluate_job(
    work: Path,
    report: Any,
    *,
    task: str,
    controller: str,
    obs_delay: float,
    seeds: list[int],
    episode_steps: int,
    keep_rollout: bool = False,
) -> dict[str, Any]:
    """Evaluate a trained model (``work/model.zip``) or a model-based controller by name on
    ``seeds``; writes ``episodes.csv`` (one row of :func:`baselines.evaluate.metrics` per
    seed) and, with ``keep_rollout``, ``rollout.npz``. Returns the MG switching-law fit of agents
    and switching laws (``None`` otherwise)."""
    from baselines.arms import ALGOS, controllers, fit_agent
    from baselines.evaluate import metrics, rollout
    from baselines.train import load

    if controller in ALGOS:
        policy = load(work / "model.zip")
    else:
        policy = controllers(task)[controller]
    ro = rollout(
        policy, task, seeds, episode_steps=episode_steps, obs_delay=obs_delay, symmetric=True
    )
    m = metrics(ro)
    write_episodes(work / "episodes.csv", seeds, m)
    if keep_rollout:
        save_rollout(ro, work / "rollout.npz")
    fit = None
    if "mg" in ro.muscles and (controller in ALGOS or controller.startswith("switch_")):
        rate = float(np.nanmean(m["mg_switch_rate"]))
        fit = {k: _jsonable(v) for k, v in fit_agent(ro, rate).items()}
    report(1)
    return {"fit": fit, "episodes": len(seeds)}


def _jsonable(v: Any) -> Any:
    if isinstance(v, (np.floating, float)):
        return float(v)
    if isinstance(v, (np.integer, int)):
        return int(v)
    return v


def write_episodes(path: Path, seeds: Sequence[int], m: dict[str, np.ndarray]) -> None:
    """Per-episode metrics as CSV: ``eval_seed`` and one column per metric (``repr`` floats, so
    the file round-trips exactly; booleans as 0/1)."""
    keys = list(m)
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh, lineterminator="\n")
        w.writerow(["eval_seed", *keys])
        for i, s in enumerate(seeds):
            w.writerow([s, *(repr(float(m[k][i])) for k in keys)])


def read_episodes(path: Path) -> dict[str, np.ndarray]:
    """:func:`write_episodes`' file back as arrays (``fall`` as bool)."""
    with open(path, newline="") as fh:
        rows = list(csv.DictReader(fh))
    out = {k: np.array([float(r[k]) for r in rows]) for k in rows[0] if k != "eval_seed"}
    out["fall"] = out["fall"].astype(bool)
    return out


def save_rollout(ro: Any, path: Path) -> None:
    """A :class:`baselines.evaluate.Rollout` as ``.npz`` (arrays, and the rest as JSON)."""
    from dataclasses import fields

    arrays, meta = {}, {}
    for f in fields(ro):
        value = getattr(ro, f.name)
        if isinstance(value, np.ndarray):
            arrays[f.name] = value
        else:
            meta[f.name] = value
    buf = io.BytesIO()
    np.savez_compressed(buf, meta=np.array(json.dumps(meta)), **arrays)
    path.write_bytes(buf.getvalue())


def load_rollout(path: Path) -> Any:
    """:func:`save_rollout`'s file back as a :class:`baselines.evaluate.Rollout`."""
    from baselines.evaluate import Rollout

    with np.load(path, allow_pickle=False) as data:
        meta = json.loads(str(data["meta"]))
        arrays = {k: data[k] for k in data.files if k != "meta"}
    return Rollout(**meta, **arrays)


# --- collecting and aggregating ----------------------------------------------------------------


@dataclass
class Run:
    """One evaluated run: an agent's training seed, or a model-based controller (``seed`` None)."""

    task: str
    delay: float
    controller: str
    seed: int | None
    episodes: dict[str, np.ndarray]
    fit: dict[str, Any] | None
    rollout: Path | None = None

    @property
    def score(self) -> float:
        """Mean normalised return (return / T) over the evaluation episodes."""
        return float(np.mean(self.episodes["return"])) / EPISODE_STEPS


def collect(plan: Plan, root: Path, results: dict[tuple[str, ...], dict[str, Any]]) -> list[Run]:
    """The evaluated runs of ``plan`` under ``root`` (from each job's ``episodes.csv``)."""
    runs = []
    for job in plan.eval_jobs():
        _, task, tag, name, *seed = job.key
        out = root / job.path
        rollout = out / "rollout.npz"
        runs.append(
            Run(
                task=task,
                delay=parse_delay_tag(tag),
                controller=name,
                seed=int(seed[0].removeprefix("seed")) if seed else None,
                episodes=read_episodes(out / "episodes.csv"),
                fit=results[job.key].get("fit"),
                rollout=rollout if rollout.exists() else None,
            )
        )
    return runs


class _GlobalSeed:
    """rliable draws its strata from NumPy's global generator: seed it (and restore it after) so
    that every interval is reproducible, and silence arch's notice that ``random_state`` is
    deprecated (the only way rliable passes a generator on)."""

    def __enter__(self) -> None:
        import warnings

        self._state = np.random.get_state()  # noqa: NPY002 (rliable uses the legacy state)
        self._warnings = warnings.catch_warnings()
        self._warnings.__enter__()
        warnings.filterwarnings(
            "ignore", message="random_state is deprecated", category=FutureWarning
        )
        np.random.seed(0)  # noqa: NPY002

    def __exit__(self, *exc: Any) -> None:
        self._warnings.__exit__(*exc)
        np.random.set_state(self._state)  # noqa: NPY002


#: Bootstrap resamples of every interval (rliable loops over them in Python: 5000 keep a study's
#: statistics to seconds; the interval ends move by < 0.005 in score between 5000 and 20000).
REPS = 5_000


def _interval(scores: dict[str, np.ndarray], func: Any) -> tuple[dict, dict]:
    """rliable's point estimates and 95% stratified percentile-bootstrap intervals."""
    from rliable import library as rly

    with _GlobalSeed():
        return rly.get_interval_estimates(
            scores, func, reps=REPS, random_state=np.random.RandomState(0)
        )


def arm_label(controller: str, delay: float) -> str:
    """``"ppo"``, ``"ppo@58ms"``: a controller at a delay (no suffix without delay)."""
    return controller if delay == 0 else f"{controller}@{delay_tag(delay)}"


#: Per-task metrics of the runs table: (key, how a run's value is computed from its episodes).
RUN_METRICS = {
    "score": lambda e: float(np.mean(e["return"])) / EPISODE_STEPS,
    "fall_rate": lambda e: float(np.mean(e["fall"])),
    "rms_sway_deg": lambda e: (
        float(np.nanmean(e["rms_sway_deg"])) if np.isfinite(e["rms_sway_deg"]).any() else math.nan
    ),
    "effort": lambda e: float(np.mean(e["effort"])),
}


def per_task(runs: list[Run]) -> list[dict[str, Any]]:
    """Rows ``task, arm, metric, mean, ci_low, ci_high, runs``: the mean over runs of each run's
    metric with a percentile bootstrap interval over runs (equal to the mean for one run), and
    ``fall_pooled`` over all episodes with its Wilson interval."""
    from baselines.evaluate import wilson_interval

    groups: dict[tuple[str, str], list[Run]] = {}
    for r in runs:
        groups.setdefault((r.task, arm_label(r.controller, r.delay)), []).append(r)
    rows = []
    for (task, arm), group in groups.items():
        for metric, of in RUN_METRICS.items():
            values = np.array([of(r.episodes) for r in group])
            values = values[np.isfinite(values)]
            if values.size == 0:
                continue
            mean = float(values.mean())
            if values.size > 1:
                _, ci = _interval({"x": values[:, None]}, lambda s: np.array([np.mean(s)]))
                lo, hi = (float(v) for v in ci["x"][:, 0])
            else:
                lo = hi = mean
            rows.append(_row(task, arm, metric, mean, lo, hi, values.size))
        falls = np.concatenate([r.episodes["fall"] for r in group])
        lo, hi = wilson_interval(float(falls.sum()), int(falls.size))
        rows.append(_row(task, arm, "fall_pooled", float(falls.mean()), lo, hi, falls.size))
    return rows


def _row(task: str, arm: str, metric: str, mean: float, lo: float, hi: float, n: int) -> dict:
    return {
        "task": task,
        "arm": arm,
        "metric": metric,
        "mean": mean,
        "ci_low": lo,
        "ci_high": hi,
        "n": int(n),
    }


def score_matrix(runs: list[Run], tasks: Sequence[str]) -> dict[str, np.ndarray]:
    """Each arm's ``(runs, tasks)`` score matrix (rliable's layout), runs ordered by seed."""
    by_arm: dict[str, dict[str, list[tuple[int, float]]]] = {}
    for r in runs:
        arm = arm_label(r.controller, r.delay)
        by_arm.setdefault(arm, {}).setdefault(r.task, []).append((r.seed or 0, r.score))
    out = {}
    for arm, per in by_arm.items():
        if set(per) != set(tasks):
            continue
        cols = [[s for _, s in sorted(per[t])] for t in tasks]
        k = min(len(c) for c in cols)
        out[arm] = np.array([c[:k] for c in cols]).T
    return out


def aggregate(runs: list[Run], tasks: Sequence[str]) -> list[dict[str, Any]]:
    """Rows ``arm, estimator, point, ci_low, ci_high, runs``: IQM, mean and median over tasks of
    the runs' scores, with stratified bootstrap intervals (rliable)."""
    from rliable import metrics as rm

    scores = score_matrix(runs, tasks)
    est = ("IQM", "mean", "median")

    def func(s: np.ndarray) -> np.ndarray:
        return np.array([rm.aggregate_iqm(s), rm.aggregate_mean(s), rm.aggregate_median(s)])

    varied = {arm: m for arm, m in scores.items() if m.shape[0] > 1}
    points, cis = _interval(varied, func) if varied else ({}, {})
    rows = []
    for arm, m in scores.items():
        point = points[arm] if arm in points else func(m)
        ci = cis[arm] if arm in cis else np.vstack([point, point])  # one run: no spread
        for i, name in enumerate(est):
            rows.append(
                {
                    "arm": arm,
                    "estimator": name,
                    "point": float(point[i]),
                    "ci_low": float(ci[0, i]),
                    "ci_high": float(ci[1, i]),
                    "runs": int(m.shape[0]),
                }
            )
    return rows


def improvement_pairs(arms: Iterable[str]) -> list[tuple[str, str]]:
    """The pairs (X, Y) whose P(X > Y) the study reports: each agent against LQR at the same delay,
    and the agents against each other."""
    arms = list(arms)
    agents = [a for a in arms if a.split("@")[0] in ("ppo", "sac")]
    pairs = []
    for a in agents:
        lqr = "lqr" + (a[a.index("@") :] if "@" in a else "")
        if lqr in arms:
            pairs.append((a, lqr))
    for i, a in enumerate(agents):
        for b in agents[i + 1 :]:
            pairs.append((a, b))
    return pairs


def probability_of_improvement(runs: list[Run], tasks: Sequence[str]) -> list[dict[str, Any]]:
    """Rows ``x, y, point, ci_low, ci_high``: P(X > Y) over tasks, with stratified bootstrap
    intervals (rliable)."""
    from rliable import metrics as rm

    scores = score_matrix(runs, tasks)
    pairs = {f"{x},{y}": (scores[x], scores[y]) for x, y in improvement_pairs(scores)}
    if not pairs:
        return []
    points, cis = _interval(pairs, rm.probability_of_improvement)
    return [
        {
            "x": key.split(",")[0],
            "y": key.split(",")[1],
            "point": float(points[key]),
            "ci_low": float(cis[key][0].item()),
            "ci_high": float(cis[key][1].item()),
        }
        for key in pairs
    ]


def intermittency(runs: list[Run]) -> list[dict[str, Any]]:
    """Rows ``task, arm, intermittent, seeds, fraction, ci_low, ci_high``: how many training
    seeds' agents switch their MG intermittently (:func:`baselines.compare.intermittent`), with a
    Wilson interval."""
    from baselines.arms import ALGOS, intermittent
    from baselines.evaluate import wilson_interval

    groups: dict[tuple[str, str], list[bool]] = {}
    for r in runs:
        if r.controller in ALGOS and r.fit is not None:
            key = (r.task, arm_label(r.controller, r.delay))
            groups.setdefault(key, []).append(intermittent(r.fit))
    rows = []
    for (task, arm), flags in groups.items():
        k, n = int(sum(flags)), len(flags)
        lo, hi = wilson_interval(k, n)
        rows.append(
            {"task": task, "arm": arm, "intermittent": k, "seeds": n, "fraction": k / n}
            | {"ci_low": lo, "ci_high": hi}
        )
    return rows


# --- writing -----------------------------------------------------------------------------------


def write_csv(
    path: Path, rows: list[dict[str, Any]], float_format: Callable[[float], str] = repr
) -> None:
    """``rows`` as CSV, floats as ``float_format`` gives them (``repr`` by default, so that two
    studies compare byte for byte)."""
    with open(path, "w", newline="") as fh:
        if not rows:
            return
        w = csv.writer(fh, lineterminator="\n")
        w.writerow(list(rows[0]))
        for row in rows:
            w.writerow([float_format(v) if isinstance(v, float) else v for v in row.values()])


def cell(mean: float, lo: float, hi: float, fmt: str = "{:.3f}") -> str:
    """``mean [lo, hi]`` in ``fmt``, or "–" where the mean is not finite."""
    if not np.isfinite(mean):
        return "–"
    return f"{fmt.format(mean)} [{fmt.format(lo)}, {fmt.format(hi)}]"


def job_seconds(plan: Plan, root: Path) -> dict[str, tuple[int, float]]:
    """The finished jobs of ``plan`` under ``root`` and their summed run times (s, one CPU
    each, from each job's ``done.json``), for ``"train"`` and ``"evaluate"``: what the study
    cost, whichever invocation ran each job."""
    out = {}
    for kind, jobs in (("train", plan.train_jobs()), ("evaluate", plan.eval_jobs())):
        walls = [json.loads((root / j.path / DONE).read_text())["wall_s"] for j in jobs]
        out[kind] = (len(walls), float(sum(walls)))
    return out


def markdown(
    plan: Plan,
    tables: dict[str, list[dict[str, Any]]],
    wall_s: float,
    jobs: dict[str, tuple[int, float]] | None = None,
) -> str:
    """The study's tables as Markdown."""
    k = len(plan.train_seeds)
    cost = ""
    if jobs:
        cost = (
            " Job time (summed over jobs, one CPU each): "
            + ", ".join(f"{kind} {n} jobs {s:,.0f} s" for kind, (n, s) in jobs.items())
            + "."
        )
    lines = [
        f"{k} training seeds per agent, evaluated on seeds 0..{len(plan.eval_seeds) - 1} "
        f"({plan.episode_steps}-step episodes); score = return / {plan.episode_steps} "
        f"∈ [{SCORE_MIN}, 1]. Intervals: 95% percentile bootstrap over training seeds "
        "(stratified over tasks for the aggregates, rliable); pooled falls: Wilson. "
        f"Model-based controllers are deterministic: one run each. "
        f"This invocation's wall time {wall_s:.0f} s.{cost}",
        "",
        "### Aggregate score over tasks",
        "",
        "| arm | runs | IQM | mean | median |",
        "|---|---|---|---|---|",
    ]
    agg: dict[str, dict[str, dict[str, Any]]] = {}
    for row in tables["aggregate"]:
        agg.setdefault(row["arm"], {})[row["estimator"]] = row
    for arm, est in agg.items():
        cells = [cell(est[e]["point"], est[e]["ci_low"], est[e]["ci_high"]) for e in est]
        lines.append(f"| {arm} | {next(iter(est.values()))['runs']} | " + " | ".join(cells) + " |")
    lines += ["", "### Per task", ""]
    lines += [
        "| task | arm | runs | score | fall rate (runs) | falls (pooled episodes) | RMS sway (°) |",
        "|---|---|---|---|---|---|---|",
    ]
    by_task_arm: dict[tuple[str, str], dict[str, dict[str, Any]]] = {}
    for row in tables["per_task"]:
        by_task_arm.setdefault((row["task"], row["arm"]), {})[row["metric"]] = row
    for (task, arm), m in by_task_arm.items():

        def c(key: str, fmt: str = "{:.3f}", m: dict = m) -> str:
            r = m.get(key)
            return cell(r["mean"], r["ci_low"], r["ci_high"], fmt) if r else "–"

        lines.append(
            f"| {task} | {arm} | {m['score']['n']} | {c('score')} | {c('fall_rate', '{:.2f}')} | "
            f"{c('fall_pooled', '{:.2f}')} | {c('rms_sway_deg')} |"
        )
    if tables["improvement"]:
        lines += ["", "### Probability of improvement P(X > Y) over tasks", ""]
        lines += ["| X | Y | P(X > Y) |", "|---|---|---|"]
        for row in tables["improvement"]:
            cells = cell(row["point"], row["ci_low"], row["ci_high"], "{:.2f}")
            lines.append(f"| {row['x']} | {row['y']} | {cells} |")
    if tables["intermittency"]:
        lines += [
            "",
            "### Intermittent MG control (eq. 6.1 fit; criterion of baselines.compare)",
            "",
        ]
        lines += [
            "| task | arm | intermittent seeds | fraction [Wilson 95%] |",
            "|---|---|---|---|",
        ]
        for row in tables["intermittency"]:
            frac = cell(row["fraction"], row["ci_low"], row["ci_high"], "{:.2f}")
            lines.append(
                f"| {row['task']} | {row['arm']} | {row['intermittent']}/{row['seeds']} | {frac} |"
            )
    return "\n".join(lines) + "\n"


def plot_improvement(out: Path, rows: list[dict[str, Any]]) -> None:
    """P(X > Y) with its interval, one row per pair (rliable's Fig. 8 style)."""
    import matplotlib.pyplot as plt

    if not rows:
        return
    fig, ax = plt.subplots(figsize=(6.5, 0.8 + 0.45 * len(rows)))
    for i, row in enumerate(rows):
        ax.plot([row["ci_low"], row["ci_high"]], [i, i], lw=6, color="tab:blue", alpha=0.5)
        ax.plot(row["point"], i, "k|", ms=12)
    ax.axvline(0.5, color="k", ls="--", lw=0.8)
    ax.set_yticks(range(len(rows)), [f"P({r['x']} > {r['y']})" for r in rows])
    ax.set_xlim(-0.02, 1.02)
    ax.set_xlabel("P(X > Y), 95% stratified bootstrap")
    fig.tight_layout()
    fig.savefig(out / "probability_of_improvement.png", dpi=110)
    plt.close(fig)


#: The arms of the performance-profile plot: the agents, LQR and the GA switching law (the
#: ablations and the open loop fall and would sit at 0).
PROFILE_ARMS = ("ppo", "sac", "lqr", "switch_ga_fit")


def plot_profiles(out: Path, scores: dict[str, np.ndarray]) -> None:
    """Performance profiles: the fraction of runs (over tasks) scoring above τ (rliable). A run
    that stands in every episode scores about 0.99 and each fall in 20 episodes costs about
    0.04, so τ spans [0.8, 1]."""
    import matplotlib.pyplot as plt
    from rliable import library as rly

    scores = {a: m for a, m in scores.items() if a.split("@")[0] in PROFILE_ARMS}
    if not scores:
        return
    taus = np.linspace(0.8, 1.0, 81)
    with _GlobalSeed():
        profiles, cis = rly.create_performance_profile(scores, taus, reps=1000)
    fig, ax = plt.subplots(figsize=(5.5, 3.6))
    for arm in scores:
        line = ax.plot(taus, profiles[arm], label=arm)[0]
        ax.fill_between(taus, cis[arm][0], cis[arm][1], color=line.get_color(), alpha=0.2)
    ax.set_xlabel("score τ (return / T)")
    ax.set_ylabel("fraction of runs with score > τ")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out / "performance_profiles.png", dpi=110)
    plt.close(fig)


def write_study(plan: Plan, out: Path, runs: list[Run], wall_s: float) -> str:
    """Write the study's CSV, Markdown and PNG files; returns the Markdown."""
    import matplotlib

    matplotlib.use("Agg")
    tables = {
        "per_task": per_task(runs),
        "aggregate": aggregate(runs, plan.tasks),
        "improvement": probability_of_improvement(runs, plan.tasks),
        "intermittency": intermittency(runs),
    }
    write_csv(
        out / "runs.csv",
        [
            {
                "task": r.task,
                "arm": arm_label(r.controller, r.delay),
                "seed": "" if r.seed is None else r.seed,
                **{k: of(r.episodes) for k, of in RUN_METRICS.items()},
            }
            for r in runs
        ],
    )
    for name, rows in tables.items():
        write_csv(out / f"{name}.csv", rows)
    md = markdown(plan, tables, wall_s, job_seconds(plan, out))
    (out / "results.md").write_text(md)
    plot_improvement(out, tables["improvement"])
    plot_profiles(out, score_matrix(runs, plan.tasks))
    return md


def run_study(
    plan: Plan,
    out: str | Path,
    *,
    address: str | None = None,
    num_cpus: int | None = None,
    progress: bool = True,
) -> list[Run]:
    """Train and evaluate ``plan`` under ``out`` (skipping finished jobs) on the Ray cluster at
    ``address`` or a local Ray of ``num_cpus``; returns the runs."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    ray_kw: dict[str, Any] = {"address": address, "num_cpus": num_cpus, "progress": progress}
    run_jobs(plan.train_jobs(), out, desc="train", **ray_kw)
    results = run_jobs(plan.eval_jobs(), out, desc="evaluate", **ray_kw)
    return collect(plan, out, results)
