"""Protocol v2's suite: run a policy on a setting, the settings' baselines, references and bound.

A setting (:data:`swaygym.benchmark.protocol.SETTINGS_V2`) is a task, what the agent observes
(the state at 0 or 58 ms, or the senses) and whose bodies (the nominal subject, or the shipped
test cohort of unseen subjects, episode i on subject i mod 200). :func:`evaluate_setting` runs
anything with SB3's ``predict`` on one, through :func:`swaygym.benchmark.evaluate.evaluate`.

The baselines of a setting (:func:`baselines`):

- ``open_loop``: each subject's reference excitation held (0 of the normalised score);
- ``lqr``: LQR (Q = I, R = I) on the state at the setting's delay, on a cohort each subject's own
  (1 of the normalised score); on the senses, LQR on the whole undelayed state (LQR needs the
  activations, which the senses do not give);
- ``switch_ga_fit``: the thesis's switching law (nominal settings on the state);
- ``delay_comp_lqr`` and ``lqg``: the delay-compensated LQR and the LQG on the delayed and
  sensory settings (``swaygym.controllers``);
- ``expert`` and ``clairvoyant``: :class:`swaygym.expert.ExpertController`, on the true state and
  the subject's own model, without and with the episode's disturbance known in advance.

:func:`static_bound` is the best per-step reward at any posture the muscles can hold (see its
docstring for the argument and where it stops being a bound).
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from functools import cache
from typing import Any

import gymnasium as gym
import numpy as np
from scipy import optimize

from swaygym import options
from swaygym.benchmark import protocol
from swaygym.benchmark.evaluate import Evaluation, evaluate
from swaygym.benchmark.protocol import Setting

__all__ = [
    "PerSubjectController",
    "baselines",
    "evaluate_setting",
    "static_bound",
    "subjects_of",
]


@cache
def _cohort(name: str, task: str) -> tuple[dict[str, float], ...]:
    """The subjects of cohort ``name`` whose ``task`` reference equilibrium exists (ForwardSway's
    a_MG = 0.52 lean has no equilibrium with a_SOL in [0, 1] on some subjects: they cannot hold
    its target at all)."""
    from swaygym import cohort
    from swaygym.controllers import reference_equilibrium

    out = []
    for s in cohort.load(name):
        try:
            reference_equilibrium(task, s.params)
        except ValueError:
            continue
        out.append(dict(s.params))
    return tuple(out)


def subjects_of(setting: Setting, seeds: Sequence[int]) -> list[dict[str, float]] | None:
    """The subject of each episode (``Model`` keywords): episode i of a cohort setting runs
    subject i mod the number of the cohort's subjects that can hold the task's target; ``None``
    on a nominal setting."""
    if setting.cohort is None:
        return None
    subjects = _cohort(setting.cohort, setting.task)
    return [dict(subjects[i % len(subjects)]) for i in range(len(seeds))]


def evaluate_setting(
    policy: Any,
    setting: Setting | str,
    seeds: Iterable[int] = protocol.TEST_SEEDS_V2,
    *,
    on_state: bool = False,
    progress: bool = False,
    num_threads: int = 1,
) -> Evaluation:
    """Run ``policy`` on v2 ``setting`` (a :class:`~swaygym.benchmark.protocol.Setting` or its
    name), one episode per seed, with ``normalised`` on the setting's v2 references (NaN where
    none are shipped yet). With ``on_state`` a sensory setting's episodes run on the undelayed
    state instead (the LQR that normalises it: same starts, disturbances and subjects)."""
    s = protocol.setting(setting) if isinstance(setting, str) else setting
    seeds = list(seeds)
    kw: dict[str, Any] = dict(s.env_kwargs)
    if on_state:
        kw.pop("observation", None)
    ev = evaluate(
        policy, s.task, s.lqr_delay if on_state else s.delay, seeds, progress=progress,
        subjects=subjects_of(s, seeds), num_threads=num_threads, **kw,
    )  # fmt: skip
    try:
        ev.episodes["normalised"] = np.asarray(protocol.normalise_v2(ev.episodes["score"], s.name))
    except (ValueError, FileNotFoundError, KeyError):
        ev.episodes["normalised"] = np.full(len(seeds), np.nan)
    return ev


class PerSubjectController:
    """A model-based controller built for each env's current subject when it starts an episode:
    ``kind`` ``"lqr"`` (LQR designed on the subject's own model) or ``"open_loop"`` (its
    reference excitation held). It reads the envs it is bound to (``bind``), as the expert does,
    and acts on the observed state."""

    def __init__(self, task: str, kind: str, *, symmetric: bool = True) -> None:
        if kind not in ("lqr", "open_loop"):
            raise ValueError(f"kind = {kind!r} is not 'lqr' or 'open_loop'")
        self.task, self.kind, self.symmetric = task, kind, bool(symmetric)
        self._batch: Any = None
        self._law: Any = None

    def bind(self, env: Any) -> None:
        """Regulate the envs of ``env`` (a SwayGym vector env) about their own subjects."""
        from swaygym.controllers import LQRController
        from swaygym.expert import subject_lqr

        base = getattr(env, "unwrapped", env)
        self._batch = getattr(base, "batch", base)
        laws = [subject_lqr(self.task, self._batch.params(i)) for i in range(self._batch.num_envs)]
        x_e = np.array([c.x_e for c in laws])
        u_e = np.array([c.u_e for c in laws])
        k = np.array([c.k for c in laws]) * (1.0 if self.kind == "lqr" else 0.0)
        self._law = LQRController(x_e, u_e, k, symmetric=self.symmetric)

    def predict(
        self, observation: Any, state: Any = None, episode_start: Any = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, Any]:  # fmt: skip
        """SB3's ``predict`` on the bound envs' observations."""
        if self._law is None:
            raise RuntimeError("PerSubjectController is not bound to envs: bind(envs) first")
        return self._law.predict(observation, state, episode_start, deterministic)


def _probe_env(s: Setting, delay: float) -> Any:
    kwargs: dict[str, Any] = {k: v for k, v in s.env_kwargs.items() if k != "recoverable_starts"}
    kwargs |= {"symmetric": True, "obs_delay": delay}
    with options.quiet_versions():
        return gym.make_vec(s.env_id, num_envs=1, vectorization_mode="vector_entry_point", **kwargs)


def baselines(s: Setting) -> dict[str, tuple[Any, bool]]:
    """The baseline controllers of setting ``s`` (see the module docstring): arm → (policy,
    whether it runs on the state rather than the setting's observation, ``on_state`` of
    :func:`evaluate_setting`)."""
    from swaygym.controllers import (
        DelayCompensatedLQRController,
        LQGController,
        LQRController,
        SwitchingController,
    )
    from swaygym.expert import ExpertController

    sensory = s.observation == "sensory"
    out: dict[str, tuple[Any, bool]] = {
        "open_loop": (PerSubjectController(s.task, "open_loop"), False)
    }
    if s.cohort is None:
        out["lqr"] = (LQRController.for_task(s.task, symmetric=True), sensory)
        if not sensory:
            law = SwitchingController.for_task(s.task, law="ga_fit", symmetric=True)
            out["switch_ga_fit"] = (law, False)
    else:
        out["lqr"] = (PerSubjectController(s.task, "lqr"), False)
    if s.delay > 0.0 or sensory:
        env = _probe_env(s, s.delay)
        out["delay_comp_lqr"] = (DelayCompensatedLQRController.for_env(env), False)
        out["lqg"] = (LQGController.for_env(env), False)
        env.close()
    out["expert"] = (ExpertController(s.task, symmetric=True), False)
    out["clairvoyant"] = (ExpertController(s.task, symmetric=True, clairvoyant=True), False)
    return out


def _posture_reward(model: Any, theta_ref: float, a: np.ndarray) -> float:
    """The per-step reward at rest at activations ``a`` (excitation = activation at rest), or
    −inf where the muscles have no equilibrium there or it lies outside the fall band."""
    w = options.REWARD_WEIGHTS
    try:
        eq = model.equilibrium_activations(float(a[0]), float(a[1]))
    except ValueError:
        return -np.inf
    theta = float(eq.state[0])
    if not options.FALL_BAND[0] <= theta <= options.FALL_BAND[1]:
        return -np.inf
    d = (theta - theta_ref) / options.SWAY_SCALE
    effort = float(np.mean(np.asarray(a) ** 2))
    return float(w["upright"] - w["sway"] * (1.0 - np.exp(-d * d)) - w["effort"] * effort)


def static_bound(task: str, params: Mapping[str, float] | None = None) -> float:
    """The best per-step reward at any posture the muscles can hold, on ``task``'s target.

    The argument: at rest the excitations equal the activations (activation dynamics, eq. 4.1),
    so every posture held still is an equilibrium of eqs. 5.14-5.16 at some activations
    (a_MG, a_SOL) ∈ [0, 1]², and its per-step reward is 1 − 0.5 (1 − exp(−((θ − θ_ref)/2°)²)) −
    0.2 (a_MG² + a_SOL²)/2. The bound is the maximum over that square (the target posture and
    a 21 × 21 grid, then Nelder-Mead from the target and from the grid's best point).

    It bounds the stationary average reward of any policy that keeps the body still. It stops
    being a bound (1) where the body moves: a policy can relax while the body coasts towards
    θ_ref and brace later, paying less effort for a while than any still posture, and the
    disturbance torque can hold the body for free; (2) over a finite episode that starts away
    from rest (PushRecovery), where the transient costs more than any still posture, so the bound
    is loose rather than wrong. The measured scores say which: see docs/benchmark.md."""
    from swaygym.controllers import reference_equilibrium

    model, eq = reference_equilibrium(task, params)
    theta_ref = float(eq.state[0])
    grid = np.linspace(0.0, 1.0, 21)
    starts = [np.asarray(eq.excitation, dtype=np.float64)]  # the target posture itself
    starts += [np.array([a, b]) for a in grid for b in grid]
    values = [_posture_reward(model, theta_ref, a) for a in starts]
    best = int(np.argmax(values))
    out = values[best]
    for x0 in (starts[0], starts[best]):  # a derivative-free polish (the box's edges are −inf)
        res = optimize.minimize(
            lambda a: -_posture_reward(model, theta_ref, np.clip(a, 0.0, 1.0)), x0,
            method="Nelder-Mead", options={"xatol": 1e-6, "fatol": 1e-9},
        )  # type: ignore[call-overload]  # fmt: skip
        if np.isfinite(res.fun):
            out = max(out, float(-res.fun))
    return float(out)
