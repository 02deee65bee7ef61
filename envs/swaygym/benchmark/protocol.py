"""SwayGym protocol v1, declared once: tasks, delays, episodes, test seeds, the normalised score.

A result is "on protocol v1" when every run it reports is evaluated with :func:`swaygym.benchmark.
evaluate.evaluate` on :data:`TEST_SEEDS` (one episode per seed, :data:`EPISODE_STEPS` control steps)
of each task of :data:`TASKS` at a delay of :data:`DELAYS`, and summarised with
:mod:`swaygym.benchmark.stats`.

- Tasks: the three MG+SOL tasks of the study (``src/task.rs`` through
  :func:`swaygym._core.task_facts`); QuietStandingSoleus is a SOL-only model check, not scored.
- An extra task, not scored: ``swaygym/PushRecovery-v1`` (:data:`EXTRA_TASKS`), PushRecovery with
  its starts inside the physical limit (the fall rate on recoverable starts; ``evaluate(policy,
  "PushRecovery", recoverable_starts=True)``). Protocol v1's scores stay on PushRecovery-v0.
- Delays: 0 and 0.058 s, the feedback delay τ_d = 58 ms of Mohammed (2017), Fig. 7.1 and §7.2.4.
- Episodes: the envs' default length, 1000 control steps of 0.01 s (10 s;
  :func:`swaygym._core.batch_defaults`), ending early at a fall: θ leaving the task's fall band
  :data:`FALL_BAND` (rad).
- Test seeds: :data:`TEST_SEEDS` = 10 000 ... 10 099, 100 episodes per run. Seeds 0-999 are
  development seeds (hyperparameters, the published study's seeds 0-19, every test in the
  repository); nothing is tuned on the test seeds.
- Score: an episode's score is its return over T = :data:`EPISODE_STEPS`, in
  :data:`SCORE_RANGE` (a step pays at most 1 and costs at most 0.5 + 0.2, ``src/task.rs``).
  Its **normalised score** is (score − s_open) / (s_LQR − s_open), D4RL's normalisation (Fu et al.
  2020: random 0, expert 100) with the open-loop equilibrium excitation
  (:class:`swaygym.ConstantController`) as 0 and LQR (:class:`swaygym.LQRController`, Q = I, R = I)
  as 1, both at the same delay, on the test seeds. Those reference scores are protocol constants
  shipped in ``swaygym/data/benchmark_v1_references.csv`` (written by ``python -m
  swaygym.benchmark baselines``; a test recomputes some). They normalise, they do not compare:
  "reaches LQR" is a paired difference with LQR's own episodes (:mod:`~swaygym.benchmark.stats`).

>>> from swaygym.benchmark import protocol
>>> protocol.VERSION, protocol.TEST_SEEDS[0], len(protocol.TEST_SEEDS), protocol.EPISODE_STEPS
('v1', 10000, 100, 1000)
>>> round(protocol.normalise(protocol.reference("QuietStanding", 0.0).lqr, "QuietStanding"), 6)
1.0
"""

from __future__ import annotations

import csv
from functools import cache
from importlib import resources
from typing import NamedTuple

import numpy as np
import numpy.typing as npt

from swaygym import options

__all__ = [
    "DELAYS",
    "DEVELOPMENT_SEEDS",
    "DT",
    "EPISODE_STEPS",
    "EXTRA_TASKS",
    "FALL_BAND",
    "REFERENCES_FILE",
    "SCORE_RANGE",
    "TASKS",
    "TEST_SEEDS",
    "VERSION",
    "Reference",
    "delay_tag",
    "normalise",
    "reference",
    "task_name",
]

#: The protocol's version, cited as "SwayGym protocol v1" (``CITATION.cff``).
VERSION = "v1"

_FACTS = options.FACTS
#: Scored tasks: the MG+SOL tasks (``src/task.rs``), in table order.
TASKS: tuple[str, ...] = tuple(
    t for t in ("QuietStanding", "ForwardSway", "PushRecovery") if _FACTS[t]["variant"] == "MG+SOL"
)
#: Extra tasks, reported beside the scored ones but not scored: id → the keywords of
#: :func:`swaygym.benchmark.evaluate.evaluate` (``task`` and the env options) that run it.
EXTRA_TASKS: dict[str, dict[str, object]] = {
    env_id: dict(options.REGISTERED_IDS[env_id]) for env_id in ("swaygym/PushRecovery-v1",)
}
#: Observation delays of the protocol (s): none, and the thesis's τ_d = 58 ms (Fig. 7.1).
DELAYS: tuple[float, ...] = (0.0, 0.058)

_DEFAULTS = options.CORE_DEFAULTS
#: Control steps per episode (the envs' default ``max_steps``: 10 s at 100 Hz).
EPISODE_STEPS: int = int(_DEFAULTS["max_steps"])
#: Control step (s; the envs' default ``dt``).
DT: float = float(_DEFAULTS["dt"])


#: An episode ends in a fall (termination) when θ leaves [θ_min, θ_max] (rad).
FALL_BAND: tuple[float, float] = options.FALL_BAND
#: Range of an episode's score, return / T: a step pays at most 1 and costs at most 0.7.
SCORE_RANGE: tuple[float, float] = options.SCORE_RANGE

#: The first test seed; the test seeds are TEST_SEED_START ... + N_TEST_EPISODES − 1.
TEST_SEED_START = 10_000
#: Evaluation episodes per run (one per test seed).
N_TEST_EPISODES = 100
#: The evaluation seeds of protocol v1 (consecutive: the vector env seeds env i from s + i).
TEST_SEEDS: tuple[int, ...] = tuple(range(TEST_SEED_START, TEST_SEED_START + N_TEST_EPISODES))
#: Seeds for development (tuning, tests, the published study's 0-19): disjoint from the test seeds.
DEVELOPMENT_SEEDS = range(0, 1000)

#: The shipped reference scores (package data).
REFERENCES_FILE = "benchmark_v1_references.csv"


def task_name(task: str) -> str:
    """``"PushRecovery"`` from ``"PushRecovery"`` or ``"swaygym/PushRecovery-v0"``; a task not in
    :data:`TASKS`, or an id of another version (the protocol scores v0), raises ``ValueError``
    naming it.

    >>> task_name("swaygym/PushRecovery-v1")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    ValueError: task = 'swaygym/PushRecovery-v1' is not scored by protocol v1, which runs the v0 ...
    """
    name = task.split("/", 1)[-1]
    name, _, version = name.partition("-v")
    if name not in TASKS:
        raise ValueError(f"task = {task!r} is not one of the protocol's tasks {list(TASKS)}")
    if version not in ("", "0"):
        raise ValueError(
            f"task = {task!r} is not scored by protocol {VERSION}, which runs the v0 envs; "
            f"{name}-v{version}'s starts are evaluate(policy, {name!r}, recoverable_starts=True)"
        )
    return name


def delay_tag(delay: float) -> str:
    """``"0ms"``, ``"58ms"``: a delay (s) as the study's directories name it."""
    return f"{round(float(delay) * 1e3):d}ms"


class Reference(NamedTuple):
    """The normalisation's reference scores of one task and delay (mean return / T on the test
    seeds)."""

    open_loop: float
    lqr: float


@cache
def _references() -> dict[tuple[str, str], Reference]:
    text = resources.files("swaygym").joinpath("data", REFERENCES_FILE).read_text()
    rows = list(csv.DictReader(text.splitlines()))
    return {
        (r["task"], delay_tag(float(r["delay_s"]))): Reference(
            float(r["open_loop_score"]), float(r["lqr_score"])
        )
        for r in rows
    }


def reference(task: str, delay: float = 0.0) -> Reference:
    """The shipped reference scores of ``task`` at ``delay`` (s); a delay outside
    :data:`DELAYS` raises ``ValueError``."""
    name = task_name(task)
    key = (name, delay_tag(delay))
    refs = _references()
    if key not in refs:
        raise ValueError(
            f"no reference scores for {name} at delay {delay} s: protocol {VERSION} has delays "
            f"{list(DELAYS)} s"
        )
    return refs[key]


def normalise(
    score: npt.ArrayLike, task: str, delay: float = 0.0
) -> npt.NDArray[np.float64] | float:
    """The normalised score (score − s_open) / (s_LQR − s_open) of ``score`` (return / T, one
    value or an array) on ``task`` at ``delay``: 0 for the open-loop excitation, 1 for LQR."""
    ref = reference(task, delay)
    out = (np.asarray(score, dtype=np.float64) - ref.open_loop) / (ref.lqr - ref.open_loop)
    return float(out) if out.ndim == 0 else out
