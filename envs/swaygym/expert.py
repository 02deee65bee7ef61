"""The expert: receding-horizon optimisation of the env's own reward, behind SB3's ``predict``.

:class:`ExpertController` is protocol v2's ceiling (``swaygym.benchmark.protocol``): at every
replanning instant it optimises, for every env of a batch at once (on the batch's rayon pool, in
the Rust core: ``src/env/expert.rs``), a piecewise-constant excitation correction δ on top of the
env's LQR law, u = clip(u_e + δ − K(x − x_e), 0, 1) (eq. 7.1), to maximise the env's own reward
(upright, sway and effort terms, a fall forfeiting the rest) predicted over a short horizon and
a tail under LQR alone. It predicts with the env's own model, its own subject's on a cohort, from
the env's true state, and knows the disturbance torque's present value and nothing of its future
beyond the conditional mean of its Ornstein-Uhlenbeck process (§7.2.4). With ``clairvoyant=True``
the same optimiser also knows the episode's disturbance realisation: an estimate of the best any
policy could do.

It is not an agent: it reads the envs it is bound to (:meth:`ExpertController.bind`), not its
observations, so it is the same expert on the state, delayed or sensory observation of a task.
:func:`swaygym.benchmark.evaluate.evaluate` binds it to the envs it makes. Its ``state`` is SB3's
recurrent state: the plans, one per env, carried from one call to the next.

>>> import gymnasium as gym
>>> from swaygym.expert import ExpertController
>>> envs = gym.make_vec(
...     "swaygym/QuietStanding-v0", num_envs=2, vectorization_mode="vector_entry_point"
... )
>>> obs, _ = envs.reset(seed=0)
>>> expert = ExpertController.for_env(envs)
>>> actions, plans = expert.predict(obs)
>>> actions.shape, plans.shape, bool(((actions >= 0) & (actions <= 1)).all())
((2, 2), (2, 3, 2), True)
>>> envs.close()
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
import numpy.typing as npt

from swaygym import _core
from swaygym.controllers import LQRController

__all__ = ["SETTINGS", "ExpertController", "settings", "subject_lqr"]

_DEFAULTS: dict[str, Any] = dict(_core.expert_defaults())
#: The planner's keywords and their defaults (the core's ``ExpertSettings::default``): control
#: steps per knot and between replanning instants, knots, tail steps under LQR alone, candidates
#: per round, rounds, elites and the candidates' initial spread (excitation), clairvoyance.
SETTINGS: dict[str, Any] = {k: v for k, v in _DEFAULTS.items() if k != "max_knots"}
#: The Model keywords of a subject's parameters (``Batch.params`` adds its references too).
_MODEL_KEYS = {
    name
    for row in _core.parameter_table()
    for name in (n.strip() for n in str(row["name"]).split("/"))
} | {"force_length"}


#: The subjects' LQR designs, by task and parameters (:func:`subject_lqr`).
_SUBJECT_LQR: dict[tuple[str, str], LQRController] = {}


def subject_lqr(task: str, params: Mapping[str, Any]) -> LQRController:
    """LQR (Q = I, R = I) of ``task`` designed on one subject's own model, from its parameters
    (``Batch.params(i)``: the ``Model`` keywords are read, its references left out), cached per
    subject: the feedback the expert corrects, and each subject's own LQR on a cohort."""
    kw = {k: v for k, v in params.items() if k in _MODEL_KEYS}
    key = (task, repr(sorted(kw.items())))
    if key not in _SUBJECT_LQR:
        fl = kw.pop("force_length", None)
        _SUBJECT_LQR[key] = LQRController.for_task(task, params=kw, force_length=fl)
    return _SUBJECT_LQR[key]


def settings(**overrides: Any) -> dict[str, Any]:
    """:data:`SETTINGS` with ``overrides``; an unknown keyword raises ``ValueError`` naming it."""
    unknown = sorted(set(overrides) - set(SETTINGS))
    if unknown:
        raise ValueError(f"{unknown} are not expert settings; they are {sorted(SETTINGS)}")
    return SETTINGS | overrides


class ExpertController:
    """The expert of a batch of envs (see the module docstring).

    Args:
        task: The envs' task name.
        symmetric: Return actions in [−1, 1] (2u − 1) rather than excitations in [0, 1].
        **overrides: Planner settings (:data:`SETTINGS`), e.g. ``clairvoyant=True``.
    """

    def __init__(self, task: str, *, symmetric: bool = False, **overrides: Any) -> None:
        #: The planner's settings.
        self.settings = settings(**overrides)
        #: Whether actions are in [−1, 1].
        self.symmetric = bool(symmetric)
        #: The task name.
        self.task = task
        self._batch: Any = None
        self._law: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None

    @classmethod
    def for_env(cls, env: Any, **kwargs: Any) -> ExpertController:
        """The expert of a SwayGym vector env (``gym.make_vec(..., vectorization_mode=
        "vector_entry_point")`` or :class:`swaygym.vector.SwayGymVectorEnv`), bound to it; the
        action range follows the env's ``symmetric`` unless given."""
        base = getattr(env, "unwrapped", env)
        batch = getattr(base, "batch", base)
        kwargs.setdefault("symmetric", bool(batch.init_kwargs.get("symmetric", False)))
        expert = cls(str(batch.task), **kwargs)
        expert.bind(env)
        return expert

    def bind(self, env: Any) -> None:
        """Plan for the envs of ``env`` (a SwayGym vector env or its ``_core.Batch``) from now
        on; the feedback laws are those of the envs' current subjects, refreshed at each
        episode's start."""
        base = getattr(env, "unwrapped", env)
        self._batch = getattr(base, "batch", base)
        self._law = None

    def _refresh(self, which: npt.NDArray[np.bool_]) -> None:
        """The feedback laws of the envs in ``which``, from their current subjects."""
        n = int(self._batch.num_envs)
        if self._law is None:
            m, s = len(self._batch.muscles), int(self._batch.state().shape[1])
            self._law = (np.zeros((n, s)), np.zeros((n, m)), np.zeros((n, m, s)))
            which = np.ones(n, bool)
        x_e, u_e, k = self._law
        for i in np.flatnonzero(which):
            lqr = subject_lqr(self.task, self._batch.params(int(i)))
            x_e[i], u_e[i], k[i] = lqr.x_e, lqr.u_e, lqr.k

    def predict(
        self,
        observation: npt.ArrayLike,
        state: Any = None,
        episode_start: Any = None,
        deterministic: bool = True,
    ) -> tuple[npt.NDArray[np.float32], npt.NDArray[np.float64]]:
        """The expert's actions for the bound envs, as SB3's ``predict``.

        Args:
            observation: The envs' observations ``(n_envs, obs_dim)``; only their number is
                read (the expert reads the envs' true states).
            state: The plans ``(n_envs, knots, n_muscles)`` of the last call, or ``None``.
            episode_start: ``(n_envs,)`` bools: the envs whose episode just began (their
                subjects' laws are refreshed; the core starts their plans from zero).
            deterministic: Ignored (the expert is deterministic per seed).

        Returns:
            ``(actions, plans)``: float32 actions ``(n_envs, n_muscles)`` in [0, 1], or [−1, 1]
            when ``symmetric``, and the plans to pass back.
        """
        if self._batch is None:
            raise RuntimeError(
                "ExpertController is not bound to envs: use ExpertController.for_env(envs) "
                "or bind(envs) (evaluate() binds it)"
            )
        n = int(self._batch.num_envs)
        obs = np.asarray(observation)
        if obs.ndim != 2 or obs.shape[0] != n:
            raise ValueError(f"observation of shape {obs.shape}: the bound batch has {n} envs")
        starts = np.ones(n, bool) if episode_start is None else np.asarray(episode_start, bool)
        if self._law is None or starts.any():
            self._refresh(starts)
        assert self._law is not None
        knots, m = int(self.settings["knots"]), len(self._batch.muscles)
        plans = np.zeros((n, knots, m)) if state is None else np.asarray(state, np.float64)
        u, plans, _ = self._batch.expert_step(*self._law, plans, **self.settings)
        action = 2.0 * u - 1.0 if self.symmetric else u
        return action.astype(np.float32), plans.reshape(n, knots, m)
