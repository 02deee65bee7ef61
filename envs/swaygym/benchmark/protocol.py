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


# --- protocol v2 ---------------------------------------------------------------------------------
#
# Protocol v1 above stays exactly as it is. Protocol v2 adds the settings that separate agents, a
# ceiling for each (the expert, swaygym.expert) and references measured on seeds of their own.

#: The version protocol v2 is cited as.
VERSION_V2 = "v2"
#: The first test seed of protocol v2 (disjoint from v1's, the references' and development's).
TEST_SEED_START_V2 = 40_000
#: Test episodes per run of protocol v2: one per seed, and on a cohort setting one per subject of
#: the shipped test cohort (200 subjects).
N_TEST_EPISODES_V2 = 200
#: Protocol v2's test seeds.
TEST_SEEDS_V2: tuple[int, ...] = tuple(
    range(TEST_SEED_START_V2, TEST_SEED_START_V2 + N_TEST_EPISODES_V2)
)
#: The first reference seed: the normalisation's open loop and LQR, the expert and the clairvoyant
#: reference are measured on these, never on a test seed.
REFERENCE_SEED_START_V2 = 50_000
#: Reference episodes of the open loop and LQR per setting (at least 1,000).
N_REFERENCE_EPISODES_V2 = 1000
#: Protocol v2's reference seeds (the expert's and the clairvoyant's are the first
#: :data:`N_EXPERT_REFERENCE_EPISODES_V2` of them).
REFERENCE_SEEDS_V2: tuple[int, ...] = tuple(
    range(REFERENCE_SEED_START_V2, REFERENCE_SEED_START_V2 + N_REFERENCE_EPISODES_V2)
)
#: Reference episodes of the expert and of the clairvoyant reference per setting (their cost: see
#: docs/benchmark.md).
N_EXPERT_REFERENCE_EPISODES_V2 = 200
#: Seeds on which the expert's settings were chosen (development; disjoint from every set above).
EXPERT_DEVELOPMENT_SEEDS = range(20_000, 20_100)
#: The shipped reference scores of protocol v2 (package data).
REFERENCES_FILE_V2 = "benchmark_v2_references.csv"
#: The cohort of the generalisation settings (``swaygym.cohort``'s shipped test cohort).
COHORT_V2 = "test"


class Setting(NamedTuple):
    """One row of protocol v2's suite: a task, what the agent observes, and whose bodies."""

    #: The setting's name, ``"<task>/<observation>"``, e.g. ``"PushRecovery-v1/58ms"``.
    name: str
    #: The env id it runs.
    env_id: str
    #: The task name (the core's).
    task: str
    #: ``"state"`` or ``"sensory"`` (``observation=`` of the envs, at its defaults).
    observation: str
    #: The observation delay of the state (s); 0 on the senses, whose channels carry their own.
    delay: float
    #: The cohort whose subjects the episodes run (episode i on subject i mod its size), or None
    #: for the task's nominal subject.
    cohort: str | None

    @property
    def env_kwargs(self) -> dict[str, object]:
        """The env options of this setting beyond the id's (as :func:`evaluate` takes them)."""
        kw = {k: v for k, v in options.REGISTERED_IDS[self.env_id].items() if k != "task"}
        if self.observation != "state":
            kw["observation"] = self.observation
        return kw

    @property
    def lqr_delay(self) -> float:
        """The delay of the LQR that normalises this setting: the setting's own on the state;
        on the senses, 0 (LQR on the whole undelayed state, as docs/sensing.md: LQR needs the
        activations, which the senses do not give)."""
        return self.delay if self.observation == "state" else 0.0


_V2_TASKS = {"QuietStanding": "swaygym/QuietStanding-v0", "ForwardSway": "swaygym/ForwardSway-v0",
             "PushRecovery-v1": "swaygym/PushRecovery-v1"}  # fmt: skip


def _setting(task: str, observation: str, delay: float, cohort: str | None) -> Setting:
    env_id = _V2_TASKS[task]
    tag = "cohort" if cohort else ("sensory" if observation == "sensory" else delay_tag(delay))
    core = str(options.REGISTERED_IDS[env_id]["task"])
    return Setting(f"{task}/{tag}", env_id, core, observation, delay, cohort)


#: Protocol v2's suite, one row per setting: each task on the state at 0 and 58 ms and on the
#: senses, then each task at 0 ms on the shipped test cohort of unseen subjects (generalisation).
SETTINGS_V2: tuple[Setting, ...] = tuple(
    [_setting(t, o, d, None) for t in _V2_TASKS for o, d in
     (("state", 0.0), ("state", 0.058), ("sensory", 0.0))]
    + [_setting(t, "state", 0.0, COHORT_V2) for t in _V2_TASKS]
)  # fmt: skip


def setting(name: str) -> Setting:
    """The v2 setting called ``name``; an unknown name raises ``ValueError`` listing them."""
    for s in SETTINGS_V2:
        if s.name == name:
            return s
    raise ValueError(f"setting = {name!r} is not one of {[s.name for s in SETTINGS_V2]}")


class ReferenceV2(NamedTuple):
    """A v2 setting's reference scores (mean return / T on the reference seeds)."""

    open_loop: float
    lqr: float
    expert: float
    clairvoyant: float
    static_bound: float


@cache
def _references_v2() -> dict[str, ReferenceV2]:
    text = resources.files("swaygym").joinpath("data", REFERENCES_FILE_V2).read_text()
    return {
        r["setting"]: ReferenceV2(*(float(r[k]) for k in ReferenceV2._fields))
        for r in csv.DictReader(text.splitlines())
    }


def reference_v2(name: str) -> ReferenceV2:
    """The shipped v2 reference scores of setting ``name``."""
    refs = _references_v2()
    if setting(name).name not in refs:
        raise ValueError(f"no shipped v2 reference for {name!r}: run the v2 baselines")
    return refs[name]


def normalise_v2(score: npt.ArrayLike, name: str) -> npt.NDArray[np.float64] | float:
    """(score − s_open) / (s_LQR − s_open) on v2 setting ``name``, with its references measured on
    :data:`REFERENCE_SEEDS_V2`: 0 for the open loop, 1 for LQR, on average over those seeds."""
    ref = reference_v2(name)
    out = (np.asarray(score, dtype=np.float64) - ref.open_loop) / (ref.lqr - ref.open_loop)
    return float(out) if out.ndim == 0 else out
