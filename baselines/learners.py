"""The leaderboard's learners (issue 30): the standard learners with rl-zoo3's published
hyperparameters, at declared budgets, and their runs as Ray jobs (the library of
``python -m baselines.leaderboard`` and ``baselines.leaderboard_report``).

The learners are stable-baselines3's PPO, A2C, SAC and TD3, sb3-contrib's TRPO, TQC and CrossQ,
ARS (sb3-contrib's, its candidates stepped in one batch: :class:`baselines.ars.BatchedARS`) and,
on the delayed and sensory settings, RecurrentPPO. Each takes its hyperparameters from the
shipped rl-zoo3 file ``swaygym/data/rl_zoo3/<algo>.yml`` (:func:`zoo_entry`): rl-zoo3 2.9.2's
entry for Pendulum-v1 (PendulumNoVel-v1 for RecurrentPPO, rl-zoo3's ``ppo_lstm``), unchanged
but for what each file marks:

- ``n_timesteps``: :data:`TIMESTEPS`, 10⁶ env steps for every learner;
- ``n_envs`` of the off-policy learners: 16 envs, so that with rl-zoo3's (and SB3's default)
  ``train_freq`` 1 and ``gradient_steps`` 1 each learner takes 1 gradient step per 16 env
  steps, 62,500 in all: 10-20 CPU-minutes a run on this machine (docs/leaderboard.md), where 1
  per env step would take 1.5-5 CPU-hours;
- ``normalize`` (A2C, ARS, RecurrentPPO) is dropped: the agents' frame (:mod:`swaygym.frame`)
  already scales the observations by physical scales, and VecNormalize's statistics are a pickle
  that the scorer never reads;
- ``env_wrapper``, the agents' frame, is added (it is what the envs here train in:
  :func:`baselines.train.make_env`, on the native vector env);
- ARS's envs: 2 × ``n_delta`` (its candidates, each on one episode, as rl-zoo3's one env
  evaluates them in turn);
- RecurrentPPO's ``MlpLstmPolicy`` runs as :class:`swaygym.recurrent.SequenceLstmPolicy`, the
  same computation with one LSTM call per minibatch instead of one per time step.

Each run (:func:`train_job`, a Ray task of one CPU through :mod:`baselines.schedule`,
checkpointed and resumed; ARS's runs keep no checkpoints) trains for 10⁶ env steps, keeps the
agent as it acts at each of :data:`BUDGETS` and the CPU seconds to there, and scores each on
the setting's 200 v2 test seeds (:func:`swaygym.benchmark.suite.evaluate_setting`): the
learning curve. The model reported is the one at 10⁶; none is chosen by its test score.
Training seeds are :func:`baselines.schedule.job_seed` of (learner, setting, k), disjoint in
use from every evaluation seed. This module is a leaf: nothing imports it.
"""

from __future__ import annotations

import ast
import csv
import json
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from baselines.schedule import Job, job_seed

__all__ = [
    "BUDGETS",
    "LEARNERS",
    "MEMORY_SETTINGS",
    "N_BEST",
    "STAGES",
    "STATE_SETTINGS",
    "TIMESTEPS",
    "best_learners",
    "jobs",
    "policy_kwargs",
    "train_job",
    "zoo_entry",
    "zoo_learner",
]

#: Env steps of every run.
TIMESTEPS = 1_000_000
#: The env steps at which a run's agent is kept and scored (the learning curve's points).
BUDGETS = (10_000, 30_000, 100_000, 300_000, 1_000_000)
#: Protocol v2's state settings at 0 ms, where every learner runs.
STATE_SETTINGS = ("QuietStanding/0ms", "ForwardSway/0ms", "PushRecovery-v1/0ms")
#: The delayed and sensory settings, where the three best learners and RecurrentPPO run.
MEMORY_SETTINGS = (
    "QuietStanding/58ms", "QuietStanding/sensory", "PushRecovery-v1/58ms",
    "PushRecovery-v1/sensory",
)  # fmt: skip
#: The leaderboard's two stages and the settings of each: every learner on the state settings,
#: then RecurrentPPO and the :data:`N_BEST` best of them on the memory settings.
STAGES = {"state": STATE_SETTINGS, "memory": MEMORY_SETTINGS}
#: Training seeds k of a learner on a setting.
SEEDS = tuple(range(5))
#: The training seeds where the training seeds carry most of a score's variance (protocol v2:
#: K = 10, ``--seeds 0-9``).
SEEDS_K10 = tuple(range(10))
#: The rl-zoo3 algorithm name of each learner (its file ``<name>.yml``).
ZOO_NAMES = {"ppo": "ppo", "a2c": "a2c", "trpo": "trpo", "ars": "ars", "sac": "sac", "td3": "td3",
             "tqc": "tqc", "crossq": "crossq", "rppo": "ppo_lstm"}  # fmt: skip


@dataclass(frozen=True)
class LearnerInfo:
    """A leaderboard learner: its label and the package it comes from."""

    label: str
    package: str
    on_policy: bool


#: The learners, in the leaderboard's order.
LEARNERS: dict[str, LearnerInfo] = {
    "ppo": LearnerInfo("PPO", "stable-baselines3", True),
    "a2c": LearnerInfo("A2C", "stable-baselines3", True),
    "trpo": LearnerInfo("TRPO", "sb3-contrib", True),
    "ars": LearnerInfo("ARS", "sb3-contrib", True),
    "sac": LearnerInfo("SAC", "stable-baselines3", False),
    "td3": LearnerInfo("TD3", "stable-baselines3", False),
    "tqc": LearnerInfo("TQC", "sb3-contrib", False),
    "crossq": LearnerInfo("CrossQ", "sb3-contrib", False),
    "rppo": LearnerInfo("RecurrentPPO", "sb3-contrib", True),
}


def zoo_file(learner: str) -> Any:
    """The shipped rl-zoo3 hyperparameter file of ``learner`` (a package resource)."""
    if learner not in ZOO_NAMES:
        raise ValueError(f"learner = {learner!r} is not one of {list(ZOO_NAMES)}")
    return resources.files("swaygym").joinpath("data", "rl_zoo3", f"{ZOO_NAMES[learner]}.yml")


def zoo_entry(learner: str, env_id: str = "swaygym/QuietStanding-v0") -> dict[str, Any]:
    """The hyperparameters of ``learner`` for ``env_id`` in its shipped rl-zoo3 file."""
    import yaml

    entries = yaml.safe_load(zoo_file(learner).read_text())
    if env_id not in entries:
        raise ValueError(f"{ZOO_NAMES[learner]}.yml has no entry for {env_id!r}")
    return dict(entries[env_id])


def _literal(node: ast.expr, where: str) -> Any:
    """A literal of a ``policy_kwargs`` string: numbers, strings, lists, ``dict(...)`` and
    ``nn.<Module>`` (torch.nn's class), nothing that runs code."""
    from torch import nn

    if isinstance(node, ast.Constant):
        return node.value
    if isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.USub):
        return -_literal(node.operand, where)
    if isinstance(node, ast.List):
        return [_literal(e, where) for e in node.elts]
    if isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and node.func.id == "dict":
        if node.args or any(k.arg is None for k in node.keywords):
            raise ValueError(f"{where}: dict() takes only keywords here")
        return {k.arg: _literal(k.value, where) for k in node.keywords}
    if isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name):
        if node.value.id == "nn" and isinstance(getattr(nn, node.attr, None), type):
            return getattr(nn, node.attr)
    raise ValueError(f"{where}: {ast.unparse(node)!r} is not a literal, dict() or nn.<Module>")


def policy_kwargs(text: str) -> dict[str, Any]:
    """rl-zoo3's ``policy_kwargs`` string (``"dict(net_arch=[400, 300])"``), which rl-zoo3
    ``eval``-s, read as literals (:func:`_literal`)."""
    tree = ast.parse(text.strip(), mode="eval")
    value = _literal(tree.body, f"policy_kwargs {text!r}")
    if not isinstance(value, dict):
        raise ValueError(f"policy_kwargs {text!r} is not dict(...)")
    return value


#: Keys of an rl-zoo3 entry that are not keyword arguments of the algorithm.
_ZOO_ONLY = ("n_timesteps", "n_envs", "policy", "env_wrapper", "noise_type", "noise_std")


def _noise(std: float) -> Any:
    """rl-zoo3's ``noise_type: normal``: N(0, std²) on each action (its ExperimentManager)."""
    from stable_baselines3.common.noise import NormalActionNoise

    def make(env: Any) -> dict[str, Any]:
        n = int(np.prod(env.action_space.shape))
        return {"action_noise": NormalActionNoise(np.zeros(n), std * np.ones(n))}

    return make


def zoo_learner(learner: str, env_id: str = "swaygym/QuietStanding-v0") -> Any:
    """``learner`` as :func:`baselines.train.train` trains it, from its rl-zoo3 entry: the
    schedules by rl-zoo3's own ``_preprocess_schedules``, ``policy_kwargs`` by
    :func:`policy_kwargs`, ``noise_type``/``noise_std`` as rl-zoo3 makes them."""
    from rl_zoo3.exp_manager import ExperimentManager

    from baselines.train import Learner

    entry = zoo_entry(learner, env_id)
    if entry.get("noise_type", "normal") != "normal":
        raise ValueError(f"{learner}: noise_type {entry['noise_type']!r} is not supported")
    kwargs = {k: v for k, v in entry.items() if k not in _ZOO_ONLY}
    if isinstance(kwargs.get("policy_kwargs"), str):
        kwargs["policy_kwargs"] = policy_kwargs(kwargs["policy_kwargs"])
    kwargs = ExperimentManager._preprocess_schedules(kwargs)
    n_envs = int(entry.get("n_envs", 1))
    if learner == "ars":  # one env per candidate episode (module docstring)
        n_envs = 2 * int(kwargs["n_delta"]) * int(kwargs.get("n_eval_episodes", 1))
    noise = _noise(float(entry["noise_std"])) if "noise_type" in entry else None
    policy = entry["policy"]
    if policy == "MlpLstmPolicy":  # the same computation, one LSTM call per minibatch
        from swaygym.recurrent import SequenceLstmPolicy

        policy = SequenceLstmPolicy
    return Learner(learner, _algorithm(learner), kwargs, n_envs, policy, env_kwargs=noise)


def _algorithm(learner: str) -> Any:
    """The class that trains ``learner``: the one rl-zoo3 names for its algorithm
    (:data:`swaygym.rl_zoo3.ZOO_CLASSES`), from stable-baselines3 or sb3-contrib as
    :data:`LEARNERS` says, but ARS batched (:class:`baselines.ars.BatchedARS`)."""
    import importlib

    from swaygym.rl_zoo3 import ZOO_CLASSES

    if learner == "ars":
        from baselines.ars import BatchedARS

        return BatchedARS
    module = importlib.import_module(LEARNERS[learner].package.replace("-", "_"))
    return getattr(module, ZOO_CLASSES[ZOO_NAMES[learner]])


def _training_env(setting: str) -> dict[str, Any]:
    """:func:`baselines.train.train`'s task, ``obs_delay`` and ``sensors`` of a v2 setting."""
    from swaygym.benchmark import protocol

    s = protocol.setting(setting)
    if s.cohort:
        raise ValueError(f"{setting}: the leaderboard trains on the nominal subject only")
    out: dict[str, Any] = {"task": s.env_id, "obs_delay": s.delay}
    if s.observation == "sensory":
        out["sensors"] = {}
    return out


def _evaluate(work: Path, setting: str, saved: Mapping[str, Any], label: Sequence[Any]) -> list:
    """Each kept agent under ``work/budgets/`` scored on the setting's v2 test seeds: the rows
    of ``episodes.csv`` (``label`` = learner, setting, k first)."""
    from swaygym.benchmark import protocol, suite
    from swaygym.benchmark.scorecard import load_agent

    rows = []
    task = protocol.setting(setting).task
    for budget, facts in saved.items():
        policy = load_agent(str(work / "budgets" / budget / "model.zip"), task, trust=False)
        ev = suite.evaluate_setting(policy, setting)
        e = ev.episodes
        for i, seed in enumerate(e["seed"]):
            score, normalised = f"{e['score'][i]:.9g}", f"{e['normalised'][i]:.9g}"
            rows.append([*label, int(budget), facts["timesteps"], int(seed), score, normalised,
                         bool(e["fall"][i]), f"{e['rms_sway_deg'][i]:.9g}"])  # fmt: skip
    return rows


#: The columns of a run's ``episodes.csv`` (``rms_sway_deg``: NaN on an episode that falls).
EPISODE_COLUMNS = ("learner", "setting", "k", "budget", "timesteps", "seed", "score",
                   "normalised", "fall", "rms_sway_deg")  # fmt: skip


def train_job(
    work: Path, report: Any, *, learner: str, setting: str, k: int, seed: int, timesteps: int,
    budgets: list[int],
) -> dict[str, Any]:  # fmt: skip
    """Train ``learner`` on v2 ``setting`` (training seed ``seed``, the k-th) into ``work``,
    keeping the agents at ``budgets`` env steps, checkpointing through ``report`` (the
    scheduler's job context) where the learner allows, then score each kept agent on the
    setting's test seeds (``episodes.csv``). Returns each budget's env steps, CPU and wall
    seconds, mean normalised score and fall rate."""
    from baselines.train import train

    env = _training_env(setting)
    spec = zoo_learner(learner, env["task"])
    can_resume = hasattr(report, "latest") and learner != "ars"
    t0 = time.perf_counter()
    train(spec, seed=seed, out=work, timesteps=timesteps, progress=False, report=report,
          checkpoint=report if can_resume else None, budgets=budgets, **env)  # fmt: skip
    train_wall = time.perf_counter() - t0
    saved = json.loads((work / "budgets.json").read_text())
    rows = _evaluate(work, setting, saved, (learner, setting, k))
    _write_episodes(work, rows)
    for budget, facts in saved.items():
        mine = [r for r in rows if r[3] == int(budget)]
        facts["normalised"] = float(np.mean([float(r[7]) for r in mine]))
        facts["fall_rate"] = float(np.mean([r[8] for r in mine]))
    return {"budgets": saved, "train_wall_s": train_wall, "n_envs": spec.n_envs, "seed": seed}


def _write_episodes(work: Path, rows: Sequence[Sequence[Any]]) -> None:
    with open(work / "episodes.csv", "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(EPISODE_COLUMNS)
        w.writerows(rows)


def rescore(work: Path) -> bool:
    """Score the kept agents of the finished run ``work`` on the test seeds again and, where its
    ``episodes.csv`` lacks a column of :data:`EPISODE_COLUMNS` (a run scored before the column
    was kept), rewrite it with the column; returns whether it wrote. Refuses (ValueError, naming
    the run, budget and seed) unless every stored score, normalised score and fall is what the
    saved agent scores again: a run is reproducible from its seed or it is not rewritten."""
    with open(work / "episodes.csv", newline="") as fh:
        stored = list(csv.DictReader(fh))
    if not stored or set(EPISODE_COLUMNS) <= set(stored[0]):
        return False
    first = stored[0]
    saved = json.loads((work / "budgets.json").read_text())
    rows = _evaluate(work, first["setting"], saved, (first["learner"], first["setting"],
                                                     int(first["k"])))  # fmt: skip
    if len(rows) != len(stored):
        raise ValueError(f"{work}: {len(stored)} stored episodes, {len(rows)} scored again")
    for old, new in zip(stored, rows, strict=True):
        again = dict(zip(EPISODE_COLUMNS, (str(v) for v in new), strict=True))
        for key in ("budget", "seed", "score", "normalised", "fall"):
            if old[key] != again[key]:
                raise ValueError(f"{work}: at {old['budget']} env steps, seed {old['seed']}, "
                                 f"{key} was {old[key]} and scores {again[key]} again; "
                                 "episodes.csv left as it was")  # fmt: skip
    _write_episodes(work, rows)
    return True


def setting_dir(setting: str) -> str:
    """A setting's directory name (``"QuietStanding/0ms"`` → ``"QuietStanding-0ms"``)."""
    return setting.replace("/", "-")


def jobs(
    learners: Sequence[str], settings: Sequence[str], seeds: Sequence[int] = SEEDS,
    timesteps: int = TIMESTEPS, budgets: Sequence[int] = BUDGETS,
) -> list[Job]:  # fmt: skip
    """One job per (learner, setting, k), seed by seed within each learner, so that a learner's
    first seeds finish on every setting before its later ones start."""
    out = []
    for learner in learners:
        if learner not in LEARNERS:
            raise ValueError(f"learner = {learner!r} is not one of {list(LEARNERS)}")
        for k in seeds:
            for setting in settings:
                kwargs = {"learner": learner, "setting": setting, "k": int(k),
                          "seed": job_seed(learner, setting, str(k)), "timesteps": int(timesteps),
                          "budgets": [int(b) for b in budgets if b <= timesteps]}  # fmt: skip
                label = f"{LEARNERS[learner].label} {setting} k={k}"
                key = (setting_dir(setting), learner, f"seed{k}")
                out.append(Job(key=key, fn=train_job, kwargs=kwargs, total=timesteps, label=label))
    return out


#: How many of the best learners on the state settings go on to :data:`MEMORY_SETTINGS`.
N_BEST = 3


def best_learners(
    episodes: Sequence[Mapping[str, str]], n: int = N_BEST, runs: int = len(SEEDS)
) -> list[str]:
    """The ``n`` learners with the highest IQM of the normalised score over the three
    :data:`STATE_SETTINGS` at :data:`TIMESTEPS` (stratified over settings, as the leaderboard's
    profile), among those with at least ``runs`` runs on each, all their runs counted (the
    leaderboard's ``episodes.csv`` rows).
    This reads test-seed scores: it decides which learners are run further, and no figure of
    the learners chosen is chosen by it."""
    from swaygym.benchmark import protocol, references, stats

    scores = {}
    for learner in LEARNERS:
        mats = []
        for name in STATE_SETTINGS:
            evs = references.leaderboard_evaluations(protocol.setting(name), episodes).get(learner)
            if evs is None or len(evs) < runs:
                break
            mats.append(np.stack([e.episodes["normalised"] for e in evs]))
        else:
            scores[learner] = stats.aggregate(mats, "iqm").point
    return sorted(scores, key=lambda k: -scores[k])[:n]
