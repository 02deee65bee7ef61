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
from swaygym.benchmark import intermittency as bench_intermittency
from swaygym.benchmark import protocol, stats
from swaygym.benchmark.scorecard import software_text

from baselines.arms import ALGOS, DEFAULT_TIMESTEPS, SENSORY
from baselines.schedule import DONE, Job, JobsFailed, job_seed, run_jobs

__all__ = [
    "DEFAULT_PLAN",
    "Plan",
    "delay_tag",
    "evaluate_job",
    "run_study",
    "train_job",
]

#: The scored tasks, episode length and score range are the protocol's (one owner each).
TASKS = protocol.TASKS
EPISODE_STEPS = protocol.EPISODE_STEPS
SCORE_MIN = protocol.SCORE_RANGE[0]
#: The protocol's evaluation seeds (``--dev-seeds`` evaluates on development seeds 0..E−1).
TEST_SEEDS = protocol.TEST_SEEDS
delay_tag = protocol.delay_tag

#: An arm's observation setting: the state at a delay (s), or :data:`baselines.arms.SENSORY`.
Obs = float | str


def obs_tag(obs: Obs) -> str:
    """``"0ms"``, ``"58ms"`` (:func:`delay_tag`) or ``"sensory"``: an observation setting as the
    study's directories name it."""
    return SENSORY if obs == SENSORY else delay_tag(float(obs))


def parse_obs_tag(tag: str) -> Obs:
    """The setting of an :func:`obs_tag`: ``"58ms"`` -> 0.058, ``"sensory"`` -> ``"sensory"``."""
    return SENSORY if tag == SENSORY else parse_delay_tag(tag)


def _obs_order(obs: Obs) -> tuple[int, float]:
    """Delays in order, then the sensory channels."""
    return (1, 0.0) if obs == SENSORY else (0, float(obs))


def reference_delay(obs: Obs) -> float:
    """The delay whose reference scores normalise a run at ``obs``: its own delay on the state;
    0 on the sensory channels (open loop 0, LQR on the whole undelayed state 1)."""
    return 0.0 if obs == SENSORY else float(obs)


def obs_kwargs(obs: Obs) -> dict[str, Any]:
    """A training or evaluation job's keywords for ``obs``: ``obs_delay`` (s), and on the
    sensory channels ``observation`` (their default delays and noise)."""
    if obs == SENSORY:
        return {"obs_delay": 0.0, "observation": SENSORY}
    return {"obs_delay": float(obs)}


#: Differential-evolution generations and population per parameter of the intermittency fit of
#: each run (as ``python -m swaygym.benchmark baselines``: on 100 episodes the full search of
#: 200 × 30 takes minutes per fit on two shared cores, and a shorter search can only under-state
#: the best law's agreement, so it errs towards "not intermittent").
FIT_MAXITER = 60
FIT_POPSIZE = 20


@dataclass(frozen=True)
class Plan:
    """What a study trains and evaluates: the cross product of ``arms`` (algorithm, observation)
    with ``tasks`` and ``train_seeds``, and the model-based controllers at every observation
    setting of an arm."""

    tasks: tuple[str, ...]
    #: (algorithm, observation) pairs: a delay in s of the state, or ``"sensory"``.
    arms: tuple[tuple[str, Obs], ...]
    train_seeds: tuple[int, ...]
    timesteps: dict[str, int] = field(default_factory=lambda: dict(DEFAULT_TIMESTEPS))
    #: Evaluation seeds: the protocol's test seeds (one episode each).
    eval_seeds: tuple[int, ...] = TEST_SEEDS
    episode_steps: int = EPISODE_STEPS
    #: Keep each evaluation's rollout (``rollout.npz``) for the trace and phase plots.
    keep_rollouts: bool = False

    @property
    def delays(self) -> list[Obs]:
        """The observation settings of the arms: delays in order, then ``"sensory"``."""
        return sorted({d for _, d in self.arms}, key=_obs_order)

    def train_jobs(self) -> list[Job]:
        """One job per (task, algorithm, delay, training seed): seed by seed, so that an
        interrupted study has whole seeds, and SAC (the longest) first within a seed."""
        jobs = []
        for k in self.train_seeds:
            for algo, obs in sorted(self.arms, key=lambda a: (a[0] != "sac", _obs_order(a[1]))):
                for task in self.tasks:
                    tag = obs_tag(obs)
                    key = ("models", task, tag, algo, f"seed{k}")
                    jobs.append(
                        Job(
                            key=key,
                            fn=train_job,
                            kwargs={
                                "algo": algo,
                                "task": task,
                                "timesteps": self.timesteps[algo],
                                "seed": job_seed(algo, task, tag, str(k)),
                                **obs_kwargs(obs),
                            },
                            total=self.timesteps[algo],
                            label=f"{algo.upper()} {task} {tag} seed {k}",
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
                        **obs_kwargs(parse_obs_tag(tag)),
                    },
                    inputs={
                        name: (models / train.path if models else train.path) / name
                        for name in MODEL_FILES
                    },
                    label=f"evaluate {algo.upper()} {task} {tag} {seed}",
                )
            )
        for obs in self.delays:
            for task in self.tasks:
                for name in controller_names(task, obs):
                    kwargs = {**common, "task": task, "controller": name, **obs_kwargs(obs)}
                    jobs.append(
                        Job(
                            key=("eval", task, obs_tag(obs), name),
                            fn=evaluate_job,
                            kwargs=kwargs,
                            label=f"evaluate {name} {task} {obs_tag(obs)}",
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
    observation: str = "state",
) -> dict[str, Any]:
    """Train one model into ``work`` (:func:`baselines.train.train`; ``randomize`` draws a
    subject per episode; ``observation="sensory"`` observes the sensory channels with their
    default delays and noise), checkpointing through ``report`` when it keeps checkpoints (the
    scheduler's :class:`baselines.schedule.JobContext` does) and resuming from its latest;
    returns its run facts."""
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
        checkpoint=report if hasattr(report, "latest") else None,
        sensors={} if observation == SENSORY else None,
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
    observation: str = "state",
) -> dict[str, Any]:
    """Evaluate a trained model (``work/model.zip``) or a model-based controller by name on
    ``seeds`` with the protocol's :func:`swaygym.benchmark.evaluate.evaluate`; writes
    ``episodes.csv`` (its per-episode records) and, with ``keep_rollout``, ``rollout.npz`` (for
    the trace and phase plots). Returns the intermittency row
    (:func:`swaygym.benchmark.intermittency.assess`, with Cohen's κ) of agents and switching laws
    (``None`` otherwise). With ``observation="sensory"`` the envs observe the sensory
    channels (a trained model's own ``run.json`` says so too)."""
    from swaygym.benchmark.evaluate import evaluate
    from swaygym.benchmark.scorecard import load_agent

    from baselines.arms import ALGOS, controllers

    if controller in ALGOS:
        policy = load_agent(str(work / "model.zip"), task)
    else:
        policy = controllers(task, SENSORY if observation == SENSORY else obs_delay)[controller]
    extra: dict[str, Any] = {"observation": SENSORY} if observation == SENSORY else {}
    ev = evaluate(
        policy, task, obs_delay, seeds, episode_steps=episode_steps, progress=False, **extra
    )
    write_episodes(work / "episodes.csv", seeds, ev.episodes)
    if keep_rollout:
        from baselines.evaluate import rollout
        from baselines.train import load

        agent = load(work / "model.zip") if controller in ALGOS else policy
        ro = rollout(
            agent,
            task,
            seeds,
            episode_steps=episode_steps,
            obs_delay=obs_delay,
            symmetric=True,
            **extra,
        )
        save_rollout(ro, work / "rollout.npz")
    fit = None
    if np.isfinite(ev.episodes["mg_duty"]).any() and (
        controller in ALGOS or controller.startswith("switch_")
    ):
        row = ev.intermittency(maxiter=FIT_MAXITER, popsize=FIT_POPSIZE)
        fit = {k: _jsonable(v) for k, v in row.items()}
        fit |= {"fit_maxiter": FIT_MAXITER, "fit_popsize": FIT_POPSIZE}
    report(1)
    return {"fit": fit, "episodes": len(seeds)}


def _jsonable(v: Any) -> Any:
    if isinstance(v, (np.floating, float)):
        return float(v)
    if isinstance(v, (np.bool_, bool)):
        return bool(v)
    if isinstance(v, (np.integer, int)):
        return int(v)
    return v


def write_episodes(path: Path, seeds: Sequence[int], m: dict[str, np.ndarray]) -> None:
    """Per-episode metrics as CSV: ``eval_seed`` and one column per metric (``repr`` floats, so
    the file round-trips exactly; booleans as 0/1)."""
    keys = [k for k in m if k != "seed"]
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

    # (Any: numpy's stub checks a ** dict of savez_compressed against its allow_pickle: bool.)
    arrays: dict[str, Any] = {}
    meta: dict[str, Any] = {}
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
    #: The observation setting: the delay (s), or ``"sensory"`` (:data:`Obs`).
    delay: Obs
    controller: str
    seed: int | None
    episodes: dict[str, np.ndarray]
    fit: dict[str, Any] | None
    rollout: Path | None = None
    #: The evaluation seed of each episode (None: 0, 1, ...).
    eval_seeds: tuple[int, ...] | None = None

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
                delay=parse_obs_tag(tag),
                controller=name,
                seed=int(seed[0].removeprefix("seed")) if seed else None,
                episodes=read_episodes(out / "episodes.csv"),
                fit=results[job.key].get("fit"),
                rollout=rollout if rollout.exists() else None,
                eval_seeds=tuple(plan.eval_seeds),
            )
        )
    return runs


def arm_label(controller: str, delay: Obs) -> str:
    """``"ppo"``, ``"ppo@58ms"``, ``"ppo@sensory"``: a controller at an observation setting (no
    suffix for the undelayed state)."""
    return controller if delay == 0 else f"{controller}@{obs_tag(delay)}"


def _normalised(e: dict[str, np.ndarray], task: str, delay: Obs) -> np.ndarray:
    """Per-episode normalised scores (open loop 0, LQR 1 at :func:`reference_delay`;
    :func:`swaygym.benchmark.protocol.normalise`) from the episodes' returns."""
    score = np.asarray(e["return"]) / EPISODE_STEPS
    return np.asarray(protocol.normalise(score, task, reference_delay(delay)))


def _nanmean_or_nan(x: np.ndarray) -> float:
    return float(np.nanmean(x)) if np.isfinite(x).any() else math.nan


#: Per-episode metrics of the tables: (key, the per-episode values of a run, the metric's range).
#: A run's value is the mean of its finite episodes (the sway of a fall is undefined).
EPISODE_METRICS: dict[str, tuple[Callable[[Run], np.ndarray], tuple[float, float] | None]] = {
    "normalised": (lambda r: _normalised(r.episodes, r.task, r.delay), None),
    "score": (
        lambda r: np.asarray(r.episodes["return"], float) / EPISODE_STEPS,
        protocol.SCORE_RANGE,
    ),
    "fall_rate": (lambda r: np.asarray(r.episodes["fall"], float), (0.0, 1.0)),
    "rms_sway_deg": (lambda r: np.asarray(r.episodes["rms_sway_deg"], float), (0.0, math.inf)),
    "effort": (lambda r: np.asarray(r.episodes["effort"], float), (0.0, math.inf)),
}

#: Per-run values of the runs table.
RUN_METRICS = {
    key: (lambda r, of=of: _nanmean_or_nan(of(r))) for key, (of, _) in EPISODE_METRICS.items()
}


def _groups(runs: Sequence[Run]) -> dict[tuple[str, str], list[Run]]:
    """The runs of each (task, arm), ordered by training seed."""
    groups: dict[tuple[str, str], list[Run]] = {}
    for r in runs:
        groups.setdefault((r.task, arm_label(r.controller, r.delay)), []).append(r)
    return {k: sorted(g, key=lambda r: r.seed or 0) for k, g in groups.items()}


def episode_matrix(group: Sequence[Run], metric: str) -> np.ndarray:
    """The ``(runs, evaluation seeds)`` matrix of ``metric`` of one (task, arm): the crossed
    design that :mod:`swaygym.benchmark.stats` resamples."""
    of, _ = EPISODE_METRICS[metric]
    return np.stack([of(r) for r in group])


def _lqr_of(arm: str) -> str:
    """The LQR arm that ``arm`` is normalised and compared with: LQR at its
    :func:`reference_delay` (for the sensory channels, LQR on the whole undelayed state)."""
    _, _, tag = arm.partition("@")
    return arm_label("lqr", reference_delay(parse_obs_tag(tag)) if tag else 0.0)


def per_task(runs: list[Run]) -> list[dict[str, Any]]:
    """Rows ``task, arm, metric, mean, ci_low, ci_high, n``: each metric of
    :data:`EPISODE_METRICS` with the crossed bootstrap over training seeds × evaluation seeds
    (:func:`swaygym.benchmark.stats.crossed_bootstrap`; for a model-based controller, one run,
    the bootstrap over evaluation seeds), and against LQR at the same delay on the same
    evaluation seeds: ``vs_lqr`` (normalised score minus LQR's) and ``fall_vs_lqr`` (fall rate
    minus LQR's), paired differences (:func:`swaygym.benchmark.stats.paired_difference`), and
    ``p_above_lqr``, P(run > LQR) (:func:`swaygym.benchmark.stats.probability_of_improvement`).
    ``n`` is the number of runs; every row rests on the same E evaluation seeds."""
    groups = _groups(runs)
    rows = []
    for (task, arm), group in groups.items():
        for metric, (_, bounds) in EPISODE_METRICS.items():
            x = episode_matrix(group, metric)
            if not np.isfinite(x).any():
                continue
            iv = stats.crossed_bootstrap(x, bounds=bounds)
            rows.append(_row(task, arm, metric, *iv, len(group)))
        lqr = groups.get((task, _lqr_of(arm)))
        if lqr is None or arm.split("@")[0] == "lqr":
            continue
        norm, ref = episode_matrix(group, "normalised"), episode_matrix(lqr, "normalised")
        if norm.shape[1] != ref.shape[1]:
            continue
        rows.append(_row(task, arm, "vs_lqr", *stats.paired_difference(norm, ref), len(group)))
        falls = stats.paired_difference(
            episode_matrix(group, "fall_rate"), episode_matrix(lqr, "fall_rate")
        )
        rows.append(_row(task, arm, "fall_vs_lqr", *falls, len(group)))
        poi = stats.probability_of_improvement(norm, ref)
        rows.append(_row(task, arm, "p_above_lqr", *poi, len(group)))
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


def task_matrices(runs: list[Run], tasks: Sequence[str]) -> dict[str, list[np.ndarray]]:
    """Each arm's per-task ``(runs, evaluation seeds)`` matrices of normalised scores, for the
    arms evaluated on every task."""
    groups = _groups(runs)
    arms = {arm for _, arm in groups}
    out = {}
    for arm in sorted(arms, key=lambda a: [a2 for _, a2 in groups].index(a)):
        if all((t, arm) in groups for t in tasks):
            out[arm] = [episode_matrix(groups[(t, arm)], "normalised") for t in tasks]
    return out


def score_matrix(runs: list[Run], tasks: Sequence[str]) -> dict[str, np.ndarray]:
    """Each arm's ``(runs, tasks)`` matrix of run scores (mean normalised score; rliable's
    layout), runs ordered by seed."""
    out = {}
    for arm, mats in task_matrices(runs, tasks).items():
        k = min(m.shape[0] for m in mats)
        out[arm] = np.array([m[:k].mean(axis=1) for m in mats]).T
    return out


#: The aggregates over tasks, by their table name.
ESTIMATORS = {"IQM": "iqm", "mean": "mean", "median": "median"}


def aggregate(runs: list[Run], tasks: Sequence[str]) -> list[dict[str, Any]]:
    """Rows ``arm, estimator, point, ci_low, ci_high, runs``: IQM, mean and median over tasks of
    the runs' normalised scores, with the crossed bootstrap stratified by task
    (:func:`swaygym.benchmark.stats.aggregate`). LQR is 1 by construction up to its own
    evaluation-seed spread (its reference is its mean on the test seeds)."""
    rows = []
    for arm, mats in task_matrices(runs, tasks).items():
        for name, est in ESTIMATORS.items():
            iv = stats.aggregate(mats, est)
            rows.append(
                {"arm": arm, "estimator": name, "point": iv.point, "ci_low": iv.low}
                | {"ci_high": iv.high, "runs": int(mats[0].shape[0])}
            )
    return rows


def improvement_pairs(arms: Iterable[str]) -> list[tuple[str, str]]:
    """The pairs (X, Y) whose P(X > Y) the study reports: each agent against LQR at the same delay,
    and the agents against each other."""
    arms = list(arms)
    agents = [a for a in arms if a.split("@")[0] in ALGOS]
    pairs = []
    for a in agents:
        if _lqr_of(a) in arms:
            pairs.append((a, _lqr_of(a)))
    for i, a in enumerate(agents):
        for b in agents[i + 1 :]:
            pairs.append((a, b))
    return pairs


#: The plain arm whose answer to a delay or to the senses an arm is: the model-based prediction
#: and filter are LQR's, the agents with memory plain PPO's.
ANSWERS = {"lqr_comp": "lqr", "lqg": "lqr", "rppo": "ppo", "ppo_stack": "ppo"}


def observation_costs(runs: list[Run]) -> list[dict[str, Any]]:
    """Rows ``task, arm, against, kind, metric, mean, ci_low, ci_high, n``: what an observation
    setting costs each controller and how much prediction and memory buy back, as differences of
    the score (return / T, comparable across settings, unlike the normalised score, whose LQR
    reference is at each setting's delay) and of the fall rate, paired on the evaluation seeds
    (:func:`swaygym.benchmark.stats.paired_difference`: evaluation seeds drawn jointly, each
    arm's runs on their own).

    - ``cost``: an arm at a delay or on the senses minus its plain controller on the undelayed
      state (LQR for the prediction and the filter, which are LQR at 0 ms; PPO for the agents
      with memory);
    - ``answer``: a delay-compensated LQR or LQG minus LQR at the same setting, and an agent
      with memory minus plain PPO at the same setting;
    - ``own_cost``: an agent with memory at a delay or on the senses minus the same agent on the
      undelayed state (what the setting costs it; for the model-based answers, which are LQR at
      0 ms, that is ``cost``)."""
    groups = _groups(runs)
    rows = []
    for (task, arm), group in groups.items():
        name, _, tag = arm.partition("@")
        if name not in ALGOS and name not in ("lqr", *ANSWERS):
            continue  # the ablations, switching laws and open loop answer other questions
        suffix = f"@{tag}" if tag else ""
        against = []
        if tag:
            against.append(("cost", ANSWERS.get(name, name)))
            if name in ALGOS and name in ANSWERS:
                against.append(("own_cost", name))
        if name in ANSWERS:
            against.append(("answer", ANSWERS[name] + suffix))
        for kind, ref in against:
            base = groups.get((task, ref))
            if base is None:
                continue
            for metric in ("score", "fall_rate"):
                x, y = episode_matrix(group, metric), episode_matrix(base, metric)
                if x.shape[1] != y.shape[1]:
                    continue
                iv = stats.paired_difference(x, y)
                row = _row(task, arm, metric, *iv, len(group))
                rows.append({**row, "against": ref, "kind": kind})
    return rows


def probability_of_improvement(runs: list[Run], tasks: Sequence[str]) -> list[dict[str, Any]]:
    """Rows ``x, y, task, point, ci_low, ci_high``: P(X > Y) over normalised run scores, on each
    task and averaged over tasks (``task`` "all", rliable's definition), with the paired crossed
    bootstrap (evaluation seeds drawn jointly for both arms, runs per arm;
    :func:`swaygym.benchmark.stats.aggregate_probability_of_improvement`)."""
    mats = task_matrices(runs, tasks)
    rows = []
    for x, y in improvement_pairs(mats):
        if any(a.shape[1] != b.shape[1] for a, b in zip(mats[x], mats[y], strict=True)):
            continue
        iv = stats.aggregate_probability_of_improvement(mats[x], mats[y])
        rows.append({"x": x, "y": y, "task": "all", "point": iv.point, "ci_low": iv.low}
                    | {"ci_high": iv.high})  # fmt: skip
        for t, a, b in zip(tasks, mats[x], mats[y], strict=True):
            iv = stats.probability_of_improvement(a, b)
            rows.append({"x": x, "y": y, "task": t, "point": iv.point, "ci_low": iv.low}
                        | {"ci_high": iv.high})  # fmt: skip
    return rows


#: Designs of :func:`coverage`: (what it stands for, training seeds R, evaluation seeds E, sd of
#: the training-seed effect, true fall rate). The evaluation-seed effect has sd 1 and the
#: interaction sd 0.5, as in ``tests/test_benchmark_stats.py`` (whose design is the first row).
COVERAGE_DESIGNS = (
    ("the earlier study: seeds differ little", 5, 20, 0.3, 0.20),
    ("this study's design, seeds differ little", 5, 100, 0.3, 0.20),
    ("seeds differ as much as starts", 5, 100, 1.0, 0.20),
    ("seeds differ as much as starts, rate 0.45 (SAC on ForwardSway)", 5, 100, 1.0, 0.45),
    ("seeds differ three times as much as starts, rate 0.45", 5, 100, 3.0, 0.45),
    ("three training seeds (the random search), seeds differ as much as starts", 3, 100, 1.0, 0.20),
)


def coverage(
    runs: int,
    episodes: int,
    sd_train: float,
    rate: float,
    reps: int = 1000,
    n_resamples: int = 2000,
    seed: int = 0,
) -> tuple[float, float]:
    """How often the study's 95% interval for a fall rate (the crossed bootstrap,
    :func:`swaygym.benchmark.stats.crossed_bootstrap`) holds the true rate, and its mean width,
    over ``reps`` synthetic studies of ``runs`` training seeds × ``episodes`` shared evaluation
    seeds: fall_re = 1[u_e + v_r + ε_re > c] with u_e ~ N(0, 1) the start, v_r ~ N(0,
    ``sd_train``²) the training seed, ε ~ N(0, 0.5²), c set so that the population rate (over
    starts and training seeds) is ``rate``."""
    from scipy import stats as sps

    sigma = math.sqrt(1.0 + sd_train**2 + 0.25)
    c = sigma * float(sps.norm.ppf(1.0 - rate))
    rng = np.random.default_rng(seed)
    hits, widths = 0, []
    for i in range(reps):
        u = rng.normal(0.0, 1.0, episodes)[None, :]
        v = rng.normal(0.0, sd_train, runs)[:, None]
        x = (u + v + rng.normal(0.0, 0.5, (runs, episodes)) > c).astype(np.float64)
        iv = stats.crossed_bootstrap(x, bounds=(0.0, 1.0), n_resamples=n_resamples, seed=i)
        hits += iv.low <= rate <= iv.high
        widths.append(iv.high - iv.low)
    return hits / reps, float(np.mean(widths))


def coverage_rows(reps: int = 1000) -> list[dict[str, Any]]:
    """:func:`coverage` of each of :data:`COVERAGE_DESIGNS`."""
    rows = []
    for what, r, e, sd, rate in COVERAGE_DESIGNS:
        cover, width = coverage(r, e, sd, rate, reps)
        rows.append({"design": what, "train_seeds": r, "eval_seeds": e, "sd_train": sd}
                    | {"sd_start": 1.0, "sd_noise": 0.5, "rate": rate, "reps": reps}
                    | {"coverage": cover, "mean_width": width})  # fmt: skip
    return rows


#: The columns of a run's row in the per-seed intermittency table.
INTERMITTENCY_COLUMNS = (
    "agreement", "kappa", "best_constant", "gain", "duty", "law_duty", "switch_rate", "kp", "kd",
    "theta0", "kp_over_kd", "fall_rate",
)  # fmt: skip


def intermittency_runs(runs: list[Run]) -> list[dict[str, Any]]:
    """Rows ``task, arm, seed``, the fit's agreement, Cohen's κ, the better constant law's
    agreement and the fit's gain over it, MG and law duty, switches/s, k_p, k_d, θ_0, k_p/k_d,
    fall rate and the verdict of
    :func:`swaygym.benchmark.intermittency.intermittent`: one per agent run and switching law."""
    rows = []
    for r in runs:
        if r.fit is None:
            continue
        f = r.fit
        rows.append(
            {"task": r.task, "arm": arm_label(r.controller, r.delay),
             "seed": "" if r.seed is None else r.seed}
            | {k: float(f[k]) if f[k] is not None else math.inf for k in INTERMITTENCY_COLUMNS}
            | {"intermittent": bool(bench_intermittency.intermittent(f))}
        )  # fmt: skip
    return rows


def intermittency(runs: list[Run]) -> list[dict[str, Any]]:
    """Rows ``task, arm, intermittent, seeds, fraction, ci_low, ci_high``: how many training
    seeds' agents switch their MG intermittently (:func:`swaygym.benchmark.intermittency.
    intermittent`: eq. 6.1's fit beyond chance, Cohen's κ), with a Wilson interval over the seeds
    (each seed's verdict is one Bernoulli outcome)."""
    from baselines.arms import ALGOS

    groups: dict[tuple[str, str], list[bool]] = {}
    for row, r in zip(
        intermittency_runs(runs), [r for r in runs if r.fit is not None], strict=True
    ):
        if r.controller in ALGOS:
            groups.setdefault((row["task"], row["arm"]), []).append(row["intermittent"])
    rows = []
    for (task, arm), flags in groups.items():
        k, n = int(sum(flags)), len(flags)
        iv = stats.wilson_interval(k, n)
        rows.append(
            {"task": task, "arm": arm, "intermittent": k, "seeds": n, "fraction": k / n}
            | {"ci_low": iv.low, "ci_high": iv.high}
        )
    return rows


def intermittency_sensitivity(runs: list[Run]) -> list[dict[str, Any]]:
    """The verdicts of each (task, arm)'s agent runs with each threshold moved by ±20%
    (:func:`swaygym.benchmark.intermittency.sensitivity`)."""
    from baselines.arms import ALGOS

    groups: dict[tuple[str, str], list[dict[str, Any]]] = {}
    for r in runs:
        if r.fit is not None and r.controller in ALGOS:
            groups.setdefault((r.task, arm_label(r.controller, r.delay)), []).append(r.fit)
    return [
        {"task": t, "arm": a} | s
        for (t, a), fits in groups.items()
        for s in bench_intermittency.sensitivity(fits)
    ]


# --- writing -----------------------------------------------------------------------------------


def write_csv(
    path: Path, rows: list[dict[str, Any]], float_format: Callable[[float], str] = repr
) -> None:
    """``rows`` as CSV, floats as ``float_format`` gives them (``repr`` by default, so that two
    studies compare byte for byte). The header is the union of the rows' keys in the order they
    first appear (ForwardSway's episodes add ``settling_time_s`` and ``overshoot_deg`` to the
    other tasks' metrics); a row without a column leaves its cell empty."""
    with open(path, "w", newline="") as fh:
        if not rows:
            return
        keys = list(dict.fromkeys(k for row in rows for k in row))
        w = csv.writer(fh, lineterminator="\n")
        w.writerow(keys)
        for row in rows:
            cells = (row.get(k, "") for k in keys)
            w.writerow([float_format(v) if isinstance(v, float) else v for v in cells])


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


def _seeds_text(seeds: Sequence[int]) -> str:
    first, last = seeds[0], seeds[-1]
    if set(seeds) <= set(TEST_SEEDS):
        kind = "the protocol's test seeds"
    elif set(seeds) <= set(protocol.DEVELOPMENT_SEEDS):
        kind = "development seeds"
    else:
        kind = "seeds"
    return f"{kind} {first}..{last} ({len(seeds)} episodes per run)"


def _aggregate_lines(tables: dict[str, list[dict[str, Any]]], budgets: dict[str, str]) -> list[str]:
    """The aggregate table's rows."""
    lines: list[str] = []
    agg: dict[str, dict[str, dict[str, Any]]] = {}
    for row in tables["aggregate"]:
        agg.setdefault(row["arm"], {})[row["estimator"]] = row
    for arm, est in agg.items():
        cells = [cell(est[e]["point"], est[e]["ci_low"], est[e]["ci_high"]) for e in est]
        runs = next(iter(est.values()))["runs"]
        lines.append(
            f"| {arm} | {runs} | {budgets.get(arm, 'model')} | " + " | ".join(cells) + " |"
        )
    return lines


def _per_task_lines(tables: dict[str, list[dict[str, Any]]]) -> list[str]:
    """The per-task table."""
    lines: list[str] = []
    lines += ["", "### Per task", ""]
    lines += [
        "| task | arm | runs | normalised score | minus LQR (paired) | P(> LQR) | fall rate | "
        "falls minus LQR (paired) | RMS sway (°) |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    by_task_arm: dict[tuple[str, str], dict[str, dict[str, Any]]] = {}
    for row in tables["per_task"]:
        by_task_arm.setdefault((row["task"], row["arm"]), {})[row["metric"]] = row
    for (task, arm), m in by_task_arm.items():

        def c(key: str, fmt: str = "{:.3f}", m: dict = m) -> str:
            r = m.get(key)
            return cell(r["mean"], r["ci_low"], r["ci_high"], fmt) if r else "–"

        lines.append(
            f"| {task} | {arm} | {m['score']['n']} | {c('normalised')} | {c('vs_lqr', '{:+.3f}')} "
            f"| {c('p_above_lqr', '{:.2f}')} | {c('fall_rate', '{:.2f}')} "
            f"| {c('fall_vs_lqr', '{:+.2f}')} | {c('rms_sway_deg')} |"
        )
    return lines


def _cost_lines(tables: dict[str, list[dict[str, Any]]]) -> list[str]:
    """The table of what each observation setting costs and what its answers buy back."""
    rows = tables.get("observation_costs") or []
    if not rows:
        return []
    lines = ["", "### What a delay or the senses cost, and what prediction and memory buy back", ""]
    lines += [
        "Score (return / T) and fall-rate differences, paired on the evaluation seeds: "
        "**cost** against the plain controller on the undelayed state, **answer** against "
        "the plain controller at the same setting.",
        "",
        "| task | arm | kind | against | score difference | fall-rate difference |",
        "|---|---|---|---|---|---|",
    ]
    cells: dict[tuple[str, str, str], dict[str, dict[str, Any]]] = {}
    for row in rows:
        cells.setdefault((row["task"], row["arm"], row["against"]), {})[row["metric"]] = row
    kinds = {(r["task"], r["arm"], r["against"]): r["kind"] for r in rows}
    for key, m in cells.items():
        score, fall = m.get("score"), m.get("fall_rate")
        sc = cell(score["mean"], score["ci_low"], score["ci_high"], "{:+.3f}") if score else "–"
        fc = cell(fall["mean"], fall["ci_low"], fall["ci_high"], "{:+.2f}") if fall else "–"
        lines.append(f"| {key[0]} | {key[1]} | {kinds[key]} | {key[2]} | {sc} | {fc} |")
    return lines


def _improvement_lines(tables: dict[str, list[dict[str, Any]]]) -> list[str]:
    """The P(X > Y) table."""
    lines: list[str] = []
    if tables["improvement"]:
        lines += ["", "### Probability of improvement P(X > Y), normalised scores", ""]
        lines += ["| X | Y | task | P(X > Y) |", "|---|---|---|---|"]
        for row in tables["improvement"]:
            p_cell = cell(row["point"], row["ci_low"], row["ci_high"], "{:.2f}")
            lines.append(f"| {row['x']} | {row['y']} | {row['task']} | {p_cell} |")
    return lines


def _intermittency_lines(tables: dict[str, list[dict[str, Any]]]) -> list[str]:
    """The intermittency tables: per run, per agent, and under ±20% thresholds."""
    lines: list[str] = []
    if tables.get("intermittency_runs"):
        lines += [
            "",
            "### Intermittent MG control, per run (eq. 6.1 fit; swaygym.benchmark.intermittency)",
            "",
            "| task | arm | seed | agreement | κ | gain over constant | MG duty | switches/s | "
            "k_p/k_d | fall rate | intermittent |",
            "|---|---|---|---|---|---|---|---|---|---|---|",
        ]
        for r in tables["intermittency_runs"]:
            lines.append(
                f"| {r['task']} | {r['arm']} | {r['seed']} | {r['agreement']:.3f} | "
                f"{r['kappa']:.2f} | {r['gain']:.2f} | {r['duty']:.2f} | {r['switch_rate']:.2f} | "
                f"{r['kp_over_kd']:.2f} | {r['fall_rate']:.2f} | "
                f"{'yes' if r['intermittent'] else 'no'} |"
            )
    if tables["intermittency"]:
        lines += ["", "### Intermittent seeds per agent", ""]
        lines += [
            "| task | arm | intermittent seeds | fraction [Wilson 95%] |",
            "|---|---|---|---|",
        ]
        for row in tables["intermittency"]:
            frac = cell(row["fraction"], row["ci_low"], row["ci_high"], "{:.2f}")
            lines.append(
                f"| {row['task']} | {row['arm']} | {row['intermittent']}/{row['seeds']} | {frac} |"
            )
    if tables.get("intermittency_sensitivity"):
        lines += ["", "### Intermittency verdicts with each threshold moved by ±20%", ""]
        lines += [
            "Each threshold of the criterion moved by ×0.8 and ×1.2 in turn, the others as "
            "declared (`intermittency_sensitivity.csv` has every row):",
            "",
            "| task | arm | intermittent seeds, as declared | range under ±20% | thresholds that "
            "change the count |",
            "|---|---|---|---|---|",
        ]
        groups: dict[tuple[str, str], list[dict[str, Any]]] = {}
        for r in tables["intermittency_sensitivity"]:
            groups.setdefault((r["task"], r["arm"]), []).append(r)
        for (task, arm), rows in groups.items():
            declared = rows[0]["intermittent"]
            counts = [r["intermittent"] for r in rows]
            moved = sorted(
                {f"{r['threshold']} ×{r['factor']:g}" for r in rows
                 if r["intermittent"] != declared}
            )  # fmt: skip
            lines.append(
                f"| {task} | {arm} | {declared}/{rows[0]['runs']} | {min(counts)}-{max(counts)} "
                f"| {', '.join(moved) or 'none'} |"
            )
    return lines


def markdown(
    plan: Plan,
    tables: dict[str, list[dict[str, Any]]],
    wall_s: float,
    jobs: dict[str, tuple[int, float]] | None = None,
    budgets: dict[str, str] | None = None,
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
    budgets = budgets or {}
    lines = [
        f"SwayGym protocol {protocol.VERSION}: {k} training seeds per agent, every run evaluated "
        f"on {_seeds_text(plan.eval_seeds)}, {plan.episode_steps}-step episodes. Normalised "
        "score: open loop 0, LQR 1 at the same delay (the protocol's reference scores; on the "
        "sensory channels, LQR on the undelayed state). "
        "Intervals: 95% percentile intervals of the crossed two-way bootstrap over training "
        "seeds × evaluation seeds (swaygym.benchmark.stats, "
        f"{stats.N_RESAMPLES:,} resamples); a model-based controller (deterministic, one run) "
        "gets the bootstrap over evaluation seeds; differences with LQR and P(X > Y) are paired "
        "on the same evaluation seeds. "
        f"This invocation's wall time {wall_s:.0f} s.{cost} Software (the driver's): "
        f"{software_text()}.",
        "",
        "### Aggregate normalised score over tasks",
        "",
        "| arm | runs | budget | IQM | mean | median |",
        "|---|---|---|---|---|---|",
    ]
    lines += _aggregate_lines(tables, budgets)
    lines += _per_task_lines(tables)
    lines += _cost_lines(tables)
    lines += _improvement_lines(tables)
    lines += _intermittency_lines(tables)
    return "\n".join(lines) + "\n"


def plot_improvement(out: Path, rows: list[dict[str, Any]]) -> None:
    """P(X > Y) over tasks with its interval, one row per pair (rliable's Fig. 8 style)."""
    import matplotlib.pyplot as plt

    rows = [r for r in rows if r.get("task", "all") == "all"]
    if not rows:
        return
    fig, ax = plt.subplots(figsize=(6.5, 0.8 + 0.45 * len(rows)))
    for i, row in enumerate(rows):
        ax.plot([row["ci_low"], row["ci_high"]], [i, i], lw=6, color="tab:blue", alpha=0.5)
        ax.plot(row["point"], i, "k|", ms=12)
    ax.axvline(0.5, color="k", ls="--", lw=0.8)
    ax.set_yticks(range(len(rows)), [f"P({r['x']} > {r['y']})" for r in rows])
    ax.set_xlim(-0.02, 1.02)
    ax.set_xlabel("P(X > Y), normalised scores, 95% paired crossed bootstrap")
    fig.tight_layout()
    fig.savefig(out / "probability_of_improvement.png", dpi=110)
    plt.close(fig)


#: The arms of the performance-profile plot: the agents, LQR and the GA switching law (the
#: ablations and the open loop fall and would sit at 0).
PROFILE_ARMS = ("ppo", "sac", "lqr", "switch_ga_fit")


def plot_profiles(out: Path, mats: dict[str, list[np.ndarray]]) -> None:
    """Performance profiles over episodes: the fraction of a controller's episodes (all runs,
    all tasks) whose normalised score exceeds τ (rliable's profile over the crossed design's
    cells; no band: the intervals are in the tables)."""
    import matplotlib.pyplot as plt

    mats = {a: m for a, m in mats.items() if a.split("@")[0] in PROFILE_ARMS}
    if not mats:
        return
    taus = np.linspace(0.0, 1.1, 111)
    fig, ax = plt.subplots(figsize=(5.5, 3.6))
    for arm, per_task_mats in mats.items():
        x = np.concatenate([m.ravel() for m in per_task_mats])
        ax.plot(taus, [(x > t).mean() for t in taus], label=arm)
    ax.set_xlabel("normalised score τ (open loop 0, LQR 1)")
    ax.set_ylabel("fraction of episodes with score > τ")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out / "performance_profiles.png", dpi=110)
    plt.close(fig)


def budgets(plan: Plan, root: Path) -> dict[str, str]:
    """Each agent arm's training budget, ``"1,015,808 env steps, 181-328 s"``: env steps from
    each run's ``run.json`` (the timesteps SB3 took) and wall-clock from its ``done.json``."""
    steps: dict[str, set[int]] = {}
    walls: dict[str, list[float]] = {}
    for job in plan.train_jobs():
        _, _, tag, algo, _ = job.key
        arm = arm_label(algo, parse_obs_tag(tag))
        d = root / job.path
        if (d / "run.json").exists():
            steps.setdefault(arm, set()).add(
                int(json.loads((d / "run.json").read_text())["timesteps"])
            )
        if (d / DONE).exists():
            res = json.loads((d / DONE).read_text()).get("result", {})
            if res.get("train_wall_s") is not None:
                walls.setdefault(arm, []).append(float(res["train_wall_s"]))
    out = {}
    for arm, st in steps.items():
        text = "/".join(f"{s:,}" for s in sorted(st)) + " env steps"
        if walls.get(arm):
            text += f", {min(walls[arm]):.0f}-{max(walls[arm]):.0f} s training"
        out[arm] = text
    return out


#: Significant digits of the floats in ``episodes.csv`` (the shipped per-episode data).
EPISODE_DIGITS = 7


def episode_rows(runs: list[Run]) -> list[dict[str, Any]]:
    """Every run's episodes as rows ``task, delay_s, arm, train_seed, eval_seed``, the metrics
    and the normalised score: the data behind every table of the study."""
    rows = []
    for r in runs:
        e = r.episodes
        norm = _normalised(e, r.task, r.delay)
        seeds = r.eval_seeds if r.eval_seeds is not None else range(len(norm))
        for i in range(len(norm)):
            row: dict[str, Any] = {
                "task": r.task,
                "delay_s": r.delay,
                "arm": r.controller,
                "train_seed": "" if r.seed is None else r.seed,
                "eval_seed": int(seeds[i]),
                "normalised": float(norm[i]),
            }
            for k, v in e.items():
                row[k] = bool(v[i]) if k == "fall" else float(v[i])
            rows.append(row)
    return rows


def short_float(v: float) -> str:
    """A float with :data:`EPISODE_DIGITS` significant digits (``nan`` as is)."""
    return f"{v:.{EPISODE_DIGITS}g}"


def write_study(plan: Plan, out: Path, runs: list[Run], wall_s: float) -> str:
    """Write the study's CSV, Markdown and PNG files; returns the Markdown."""
    import matplotlib

    matplotlib.use("Agg")
    tables = {
        "per_task": per_task(runs),
        "aggregate": aggregate(runs, plan.tasks),
        "improvement": probability_of_improvement(runs, plan.tasks),
        "observation_costs": observation_costs(runs),
        "intermittency": intermittency(runs),
        "intermittency_runs": intermittency_runs(runs),
        "intermittency_sensitivity": intermittency_sensitivity(runs),
    }
    write_csv(
        out / "runs.csv",
        [
            {
                "task": r.task,
                "arm": arm_label(r.controller, r.delay),
                "seed": "" if r.seed is None else r.seed,
                **{k: of(r) for k, of in RUN_METRICS.items()},
            }
            for r in runs
        ],
    )
    for name, rows in tables.items():
        write_csv(out / f"{name}.csv", rows)
    write_csv(out / "episodes.csv", episode_rows(runs), short_float)
    md = markdown(plan, tables, wall_s, job_seconds(plan, out), budgets(plan, out))
    (out / "results.md").write_text(md)
    plot_improvement(out, tables["improvement"])
    plot_profiles(out, task_matrices(runs, plan.tasks))
    return md


def run_study(
    plan: Plan,
    out: str | Path,
    *,
    address: str | None = None,
    num_cpus: int | None = None,
    progress: bool = True,
    **schedule: Any,
) -> list[Run]:
    """Train and evaluate ``plan`` under ``out`` (skipping finished jobs) on the Ray cluster at
    ``address`` or a local Ray of ``num_cpus``; returns the runs. ``schedule`` goes to
    :func:`baselines.schedule.run_jobs` (``fail_fast``, ``max_retries``, ``checkpoint_s``).

    Raises:
        JobsFailed: Jobs failed; every job that could run did (the evaluations of the models
            that trained), and the error names all the failed ones.
    """
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    kw: dict[str, Any] = {"address": address, "num_cpus": num_cpus, "progress": progress}
    kw |= schedule
    failures: dict[str, str] = {}
    try:
        run_jobs(plan.train_jobs(), out, desc="train", **kw)
    except JobsFailed as error:
        if kw.get("fail_fast"):
            raise
        failures |= error.failures
    try:
        results = run_jobs(plan.eval_jobs(), out, desc="evaluate", **kw)
    except JobsFailed as error:
        raise JobsFailed(failures | error.failures) from error
    if failures:
        raise JobsFailed(failures)
    return collect(plan, out, results)
