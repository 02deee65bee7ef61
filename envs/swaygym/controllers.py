"""Model-based controllers with stable-baselines3's ``predict`` interface.

Each controller maps a batch of observations (``(n_envs, obs_dim)``, or one ``(obs_dim,)``
observation) to the muscles' excitations exactly as an SB3 model does, so the same code evaluates
them and learned agents (``stable_baselines3.common.evaluation.evaluate_policy`` accepts them):

- :class:`LQRController`: u = u_e − K(x − x_e), clipped to [0, 1], with K the LQR gain
  (Q = q I, R = r I) of the linearisation (``branch="activation"``) at the task's reference
  equilibrium (§7.1.3). ``drop`` zeroes columns of K: ``("omega",)`` is the thesis's no-θ̇
  ablation, ``("l_", "a_")`` drops the fibre lengths and activations (§7.2.3;
  :data:`swaygym.analysis.ABLATIONS`).
- :class:`SwitchingController`: the same LQR excitation with the MG's component multiplied by
  the switching law s = H(k_p(θ − θ_ref − θ_0) + k_d θ̇) (eq. 6.1) about the reference angle
  θ_ref, the SOL continuous (Fig. 7.2); Ch. 6's GA fit (``"ga_fit"``) or Table B.3's parameters
  (``"table_b3"``). MG+SOL tasks only.
- :class:`ConstantController`: the reference equilibrium's excitation held open loop (§7.2.1);
  the equilibrium is unstable, so it falls.

The reference equilibria are those of the tasks (:data:`TASK_REFERENCE`): a_MG = 0.13 for
QuietStanding and PushRecovery, a_SOL = 0.23 for QuietStandingSoleus (SOL model), a_MG = 0.52 for
ForwardSway, each of :class:`swaygym.Model` with the default parameters (or ``params``).

The controllers read the model state from the first ``n_states`` observation components
(ForwardSway appends its target angle, which they ignore). With ``obs_delay > 0`` they act on the
delayed observation they are given, like an agent. With ``symmetric=True`` (or an ``action_space``
with bounds [−1, 1]) the excitation u ∈ [0, 1] is returned as the action 2u − 1, which the env maps
back by (a + 1)/2. Actions are float32.

>>> import swaygym
>>> ctrl = swaygym.LQRController.for_task("QuietStanding")
>>> eq = swaygym.Model("MG+SOL").equilibrium(0.13)
>>> action, _ = ctrl.predict(eq.state.astype("float32"))
>>> action.shape, action.dtype
((2,), dtype('float32'))
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
import numpy.typing as npt

from swaygym._core import Model, SwitchingLaw, task_facts
from swaygym.gains import lqr_at, mask_gain, state_matches

__all__ = [
    "TASK_REFERENCE",
    "ConstantController",
    "LQRController",
    "SwitchingController",
    "reference_equilibrium",
    "switching_law",
]

_TASK_FACTS = task_facts()
#: Model variant and reference activation (a_MG; a_SOL for the SOL model) of each task's
#: reference equilibrium (``src/task.rs``, through :func:`swaygym._core.task_facts`).
TASK_REFERENCE: dict[str, tuple[str, float]] = {
    task: (facts["variant"], facts["reference_activation"]) for task, facts in _TASK_FACTS.items()
}
#: The switching laws by name.
_LAWS = {"ga_fit": SwitchingLaw.ga_fit, "table_b3": SwitchingLaw.table_b3}

FloatArray = npt.NDArray[np.float64]


def task_name(task: str) -> str:
    """The task of ``task``: a task name (``"QuietStanding"``) or a registered id
    (``"swaygym/QuietStanding-v0"``, ``"swaygym/PushRecovery-v1"``)."""
    name = task.split("/", 1)[-1]
    base, _, version = name.rpartition("-v")
    if base and version.isdigit():
        name = base
    if name not in TASK_REFERENCE:
        raise ValueError(f"task = {task!r} is not one of {list(TASK_REFERENCE)} or their ids")
    return name


def switching_law(
    theta: npt.ArrayLike,
    omega: npt.ArrayLike,
    kp: npt.ArrayLike,
    kd: npt.ArrayLike,
    theta0: npt.ArrayLike,
    theta_ref: npt.ArrayLike = 0.0,
) -> npt.NDArray[np.bool_]:
    """Eq. 6.1's switch s = H(k_p (θ − θ_ref − θ_0) + k_d θ̇) (H(0) = 1) as a bool array, with
    θ, θ_ref, θ_0 in rad and θ̇ in rad/s; every argument broadcasts (the fit evaluates many
    candidate parameter sets at once). The Rust core's ``SwitchingLaw::switch`` is the same law
    for one state."""
    th, om, ref = (np.asarray(v, dtype=np.float64) for v in (theta, omega, theta_ref))
    p, d, th0 = (np.asarray(v, dtype=np.float64) for v in (kp, kd, theta0))
    out: npt.NDArray[np.bool_] = p * (th - ref - th0) + d * om >= 0.0
    return out


def reference_equilibrium(
    task: str,
    params: Mapping[str, float] | None = None,
    force_length: str | Sequence[str] | None = None,
) -> tuple[Any, Any]:
    """``(model, equilibrium)``: the :class:`swaygym.Model` of ``task``'s variant (with ``params``
    and the ``force_length`` curve, default the core's) and its reference equilibrium."""
    variant, activation = TASK_REFERENCE[task_name(task)]
    kw: dict[str, Any] = dict(params or {})
    if force_length is not None:
        kw["force_length"] = tuple(force_length) if isinstance(force_length, list) else force_length
    model = Model(variant, **kw)
    return model, model.equilibrium(activation)


def _symmetric(symmetric: bool, action_space: Any, n_muscles: int) -> bool:
    """Whether actions are in [−1, 1]: from ``action_space``'s bounds when given."""
    if action_space is None:
        return bool(symmetric)
    low = np.asarray(action_space.low, dtype=np.float64)
    high = np.asarray(action_space.high, dtype=np.float64)
    if tuple(action_space.shape) != (n_muscles,):
        raise ValueError(
            f"action_space of shape {tuple(action_space.shape)} does not fit {n_muscles} muscles"
        )
    if np.all(low == 0.0) and np.all(high == 1.0):
        return False
    if np.all(low == -1.0) and np.all(high == 1.0):
        return True
    raise ValueError(f"action_space bounds [{low}, {high}] are neither [0, 1] nor [-1, 1]")


def _vector(name: str, value: npt.ArrayLike, size: int | None = None) -> FloatArray:
    arr = np.array(value, dtype=np.float64, copy=True)
    if arr.ndim != 1 or (size is not None and arr.shape[0] != size):
        want = f"({size},)" if size is not None else "1-D"
        raise ValueError(f"{name} has shape {arr.shape}, expected {want}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} = {arr} is not finite")
    return arr


def _per_env(
    x_e: npt.ArrayLike, u_e: npt.ArrayLike, k: npt.ArrayLike
) -> tuple[FloatArray, FloatArray, FloatArray, int | None]:
    """A linear law's reference state, excitation and gain, checked: one for all envs
    (``(S,)``, ``(M,)``, ``(M, S)``) or, where any of them has a leading env axis, one per env
    (``(n, S)``, ``(n, M)``, ``(n, M, S)``; the others are repeated); and the number of envs
    (``None`` for one law for all)."""
    x = np.array(x_e, dtype=np.float64, copy=True)
    u = np.array(u_e, dtype=np.float64, copy=True)
    gain = np.array(k, dtype=np.float64, copy=True)
    batched = [a.shape[0] for a, one in ((x, 1), (u, 1), (gain, 2)) if a.ndim == one + 1]
    if x.ndim not in (1, 2) or u.ndim not in (1, 2) or gain.ndim not in (2, 3):
        raise ValueError(f"x_e {x.shape}, u_e {u.shape} and K {gain.shape} are not a linear law")
    if len(set(batched)) > 1:
        raise ValueError(f"x_e {x.shape}, u_e {u.shape} and K {gain.shape} differ in n_envs")
    n = batched[0] if batched else None
    if n is not None:
        x, u = (a if a.ndim == 2 else np.tile(a, (n, 1)) for a in (x, u))
        gain = gain if gain.ndim == 3 else np.tile(gain, (n, 1, 1))
    for name, value in (("x_e", x), ("u_e", u), ("K", gain)):
        if not np.all(np.isfinite(value)):
            raise ValueError(f"{name} = {value} is not finite")
    if gain.shape[-2:] != (u.shape[-1], x.shape[-1]):
        raise ValueError(
            f"K has shape {gain.shape}, expected (n_muscles, n_states) = "
            f"({u.shape[-1]}, {x.shape[-1]})"
        )
    return x, u, gain, n


class _Controller:
    """The ``predict`` machinery shared by the controllers: batching, checks, action mapping."""

    def __init__(
        self,
        n_states: int,
        n_muscles: int,
        *,
        symmetric: bool = False,
        action_space: Any = None,
        obs_dim: int | None = None,
    ) -> None:
        #: Number of leading observation components read as the model state.
        self.n_states = int(n_states)
        #: Number of muscles (action components).
        self.n_muscles = int(n_muscles)
        #: Whether actions are in [−1, 1] (mapped from u by 2u − 1) rather than [0, 1].
        self.symmetric = _symmetric(symmetric, action_space, self.n_muscles)
        #: Observation length expected (``None``: any length ≥ ``n_states``).
        self.obs_dim = obs_dim
        #: The task it was built for (``None`` for an explicit construction).
        self.task: str | None = None

    def _states(self, observation: npt.ArrayLike) -> tuple[FloatArray, bool]:
        """The (n, n_states) states of a batch or single observation, and whether it was single."""
        obs = np.asarray(observation, dtype=np.float64)
        single = obs.ndim == 1
        batch = obs[None, :] if single else obs
        if batch.ndim != 2 or batch.shape[1] < self.n_states:
            raise ValueError(
                f"observation of shape {obs.shape}: expected (obs_dim,) or (n_envs, obs_dim) "
                f"with obs_dim >= {self.n_states}"
            )
        if self.obs_dim is not None and batch.shape[1] != self.obs_dim:
            raise ValueError(
                f"observation of shape {obs.shape}: {self.task} observations have "
                f"{self.obs_dim} components"
            )
        x = batch[:, : self.n_states]
        if not np.all(np.isfinite(x)):
            raise ValueError(f"observation {obs} is not finite")
        return x, single

    def excitation(self, observation: npt.ArrayLike) -> FloatArray:
        """Excitations u ∈ [0, 1] (float64), ``(n, n_muscles)`` or ``(n_muscles,)``."""
        x, single = self._states(observation)
        u = self._excitation(x)
        return u[0] if single else u

    def _excitation(self, x: FloatArray) -> FloatArray:
        raise NotImplementedError

    def switch(self, observation: npt.ArrayLike) -> FloatArray | float:
        """The MG switch s ∈ {0, 1} per observation (``(n,)``; a float for one observation): 1
        for controllers without a switching law, so the MG duty cycle is the mean of s."""
        x, single = self._states(observation)
        s = self._switch(x)
        return float(s[0]) if single else s

    def _switch(self, x: FloatArray) -> FloatArray:
        return np.ones(x.shape[0])

    def predict(
        self,
        observation: npt.ArrayLike,
        state: Any = None,
        episode_start: Any = None,
        deterministic: bool = True,
    ) -> tuple[npt.NDArray[np.float32], Any]:
        """Actions for ``observation``, as SB3's ``BasePolicy.predict``.

        Args:
            observation: ``(n_envs, obs_dim)``, or ``(obs_dim,)`` for one env.
            state, episode_start: Ignored (the controllers are memoryless); ``state`` is returned.
            deterministic: Ignored (the controllers are deterministic).

        Returns:
            ``(actions, state)``: float32 actions, ``(n_envs, n_muscles)`` or ``(n_muscles,)``,
            in the env's action space ([0, 1], or [−1, 1] when ``symmetric``).
        """
        u = self.excitation(observation)
        action = 2.0 * u - 1.0 if self.symmetric else u
        return action.astype(np.float32), state


class LQRController(_Controller):
    """Linear state feedback u = clip(u_e − K(x − x_e), 0, 1) (eq. 7.1 with k_f = −K).

    Args:
        x_e: Reference state (n_states,).
        u_e: Reference excitation (n_muscles,), in [0, 1].
        k: Gain (n_muscles, n_states).
        symmetric: Return actions in [−1, 1] (2u − 1).
        action_space: The env's action space; sets ``symmetric`` from its bounds when given.
        obs_dim: Observation length to check against (``None``: any ≥ n_states; the state is
            read from the first n_states components).
    """

    def __init__(
        self,
        x_e: npt.ArrayLike,
        u_e: npt.ArrayLike,
        k: npt.ArrayLike,
        *,
        symmetric: bool = False,
        action_space: Any = None,
        obs_dim: int | None = None,
    ) -> None:
        x_e, u_e, k, n_envs = _per_env(x_e, u_e, k)
        if np.any((u_e < 0.0) | (u_e > 1.0)):
            raise ValueError(f"u_e = {u_e} is outside [0, 1]")
        super().__init__(
            x_e.shape[-1],
            u_e.shape[-1],
            symmetric=symmetric,
            action_space=action_space,
            obs_dim=obs_dim,
        )
        #: Reference state x_e, ``(n_states,)`` or one per env ``(n_envs, n_states)``.
        self.x_e = x_e
        #: Reference excitation u_e, ``(n_muscles,)`` or ``(n_envs, n_muscles)``.
        self.u_e = u_e
        #: Gain K (after ``drop``), ``(n_muscles, n_states)`` or ``(n_envs, n_muscles, n_states)``.
        self.k = k
        #: Number of envs with references and gains of their own (``None``: one for all).
        self.n_envs = n_envs
        #: Q = q I and R = r I of the LQR design (``None`` for an explicit K).
        self.q: float | None = None
        self.r: float | None = None
        #: State components whose gain columns were zeroed.
        self.drop: tuple[str, ...] = ()

    @classmethod
    def for_task(
        cls,
        task: str,
        q: float = 1.0,
        r: float = 1.0,
        symmetric: bool = False,
        drop: Sequence[str] = (),
        *,
        action_space: Any = None,
        params: Mapping[str, float] | None = None,
        force_length: str | Sequence[str] | None = None,
    ) -> LQRController:
        """LQR with Q = q I, R = r I at ``task``'s reference equilibrium.

        Args:
            task: Task name or registered id (``"swaygym/QuietStanding-v0"``).
            q, r: Q = q I (state weight) and R = r I (excitation weight), both > 0.
            symmetric, action_space: As for :class:`LQRController`.
            drop: State names whose gain columns are set to zero, as
                :func:`swaygym.gains.mask_gain` (``"omega"``; a name ending in ``_`` is a
                prefix: ``("l_", "a_")`` drops every fibre length and activation).
            params: :class:`swaygym.Model` keywords of the subject (default: the default one).
            force_length: The subject's force-length curve(s), as for the envs (default: the
                core's); the equilibrium and the linearisation are taken on it.
        """
        name = task_name(task)
        if not (np.isfinite(q) and q > 0.0 and np.isfinite(r) and r > 0.0):
            raise ValueError(f"q = {q} and r = {r} must be finite and > 0")
        drop = (drop,) if isinstance(drop, str) else tuple(drop)
        model, eq = reference_equilibrium(name, params, force_length)
        names = model.state_names
        unknown = [d for d in drop if not any(state_matches(n, d) for n in names)]
        if unknown:
            raise ValueError(f"drop = {unknown} match no state of {names}")
        k = mask_gain(model, lqr_at(model, eq, q, r), list(drop))
        ctrl = cls(
            eq.state,
            eq.excitation,
            k,
            symmetric=symmetric,
            action_space=action_space,
            obs_dim=len(_TASK_FACTS[name]["obs_names"]),
        )
        ctrl.task, ctrl.q, ctrl.r, ctrl.drop = name, float(q), float(r), drop
        return ctrl

    def _states(self, observation: npt.ArrayLike) -> tuple[FloatArray, bool]:
        x, single = super()._states(observation)
        if self.n_envs is not None and x.shape[0] != self.n_envs:
            raise ValueError(
                f"observation of shape {np.shape(observation)}: this controller has references "
                f"for {self.n_envs} envs"
            )
        return x, single

    def _excitation(self, x: FloatArray) -> FloatArray:
        if self.n_envs is None:
            return np.clip(self.u_e - (x - self.x_e) @ self.k.T, 0.0, 1.0)
        return np.clip(self.u_e - np.einsum("nms,ns->nm", self.k, x - self.x_e), 0.0, 1.0)


class SwitchingController(LQRController):
    """LQR with one muscle's (the MG's) excitation gated by eq. 6.1 (Fig. 7.2).

    u = clip(u_e − K(x − x_e), 0, 1), then u_MG ← s·u_MG with
    s = H(k_p(θ − θ_ref − θ_0) + k_d θ̇) (H(0) = 1), θ_0 relative to the reference angle θ_ref
    (see ``src/control.rs``); the other muscle (SOL) is continuous.

    Args:
        x_e, u_e, k, symmetric, action_space, obs_dim: As for :class:`LQRController`.
        law: A :class:`swaygym.SwitchingLaw`, or ``"ga_fit"`` (Ch. 6: k_p = 1.264, k_d = 1.57,
            θ_0 = −0.0011 rad) or ``"table_b3"`` (k_p = 0.92, k_d = 0.23, Ch. 6's θ_0).
        gated: Index of the gated muscle (0, the MG).
        theta_ref: Reference angle θ_ref (rad; default x_e's θ).
    """

    def __init__(
        self,
        x_e: npt.ArrayLike,
        u_e: npt.ArrayLike,
        k: npt.ArrayLike,
        law: SwitchingLaw | str = "ga_fit",
        *,
        gated: int = 0,
        theta_ref: float | None = None,
        symmetric: bool = False,
        action_space: Any = None,
        obs_dim: int | None = None,
    ) -> None:
        super().__init__(
            x_e, u_e, k, symmetric=symmetric, action_space=action_space, obs_dim=obs_dim
        )
        if isinstance(law, str):
            if law not in _LAWS:
                raise ValueError(f"law = {law!r} is not a SwitchingLaw or one of {list(_LAWS)}")
            law = _LAWS[law]()
        if not isinstance(law, SwitchingLaw):
            raise ValueError(f"law = {law!r} is not a SwitchingLaw or one of {list(_LAWS)}")
        if not 0 <= gated < self.n_muscles:
            raise ValueError(f"gated = {gated} is not a muscle index below {self.n_muscles}")
        if self.n_states < 2:
            raise ValueError("the switching law needs theta and omega in the state")
        #: The switching law (eq. 6.1).
        self.law = law
        #: Index of the gated muscle.
        self.gated = int(gated)
        #: Reference angle θ_ref (rad) about which the law switches (one per env where the
        #: references are).
        self.theta_ref: float | FloatArray = (
            float(self.x_e[0])
            if theta_ref is None and self.n_envs is None
            else self.x_e[:, 0].copy()
            if theta_ref is None
            else float(theta_ref)
        )
        if not np.all(np.isfinite(self.theta_ref)):
            raise ValueError(f"theta_ref = {theta_ref} is not finite")

    @classmethod
    def for_task(  # type: ignore[override]
        cls,
        task: str,
        law: SwitchingLaw | str = "ga_fit",
        q: float = 1.0,
        r: float = 1.0,
        symmetric: bool = False,
        drop: Sequence[str] = (),
        *,
        action_space: Any = None,
        params: Mapping[str, float] | None = None,
        force_length: str | Sequence[str] | None = None,
    ) -> SwitchingController:
        """The gated LQR at ``task``'s reference equilibrium, switching about its angle.

        Args:
            task: An MG+SOL task (not QuietStandingSoleus: the SOL alone has nothing to gate).
            law: ``"ga_fit"``, ``"table_b3"`` or a :class:`swaygym.SwitchingLaw`.
            q, r, symmetric, drop, action_space, params, force_length: As for
                :meth:`LQRController.for_task`.
        """
        name = task_name(task)
        if TASK_REFERENCE[name][0] != "MG+SOL":
            raise ValueError(
                f"task {name!r} has no MG to gate: the switching law needs an MG+SOL task"
            )
        lqr = LQRController.for_task(
            name,
            q,
            r,
            symmetric,
            drop,
            action_space=action_space,
            params=params,
            force_length=force_length,
        )
        ctrl = cls(
            lqr.x_e, lqr.u_e, lqr.k, law, gated=0, symmetric=lqr.symmetric, obs_dim=lqr.obs_dim
        )
        ctrl.task, ctrl.q, ctrl.r, ctrl.drop = name, lqr.q, lqr.r, lqr.drop
        return ctrl

    def _switch(self, x: FloatArray) -> FloatArray:
        law = self.law
        on = switching_law(x[:, 0], x[:, 1], law.kp, law.kd, law.theta0, self.theta_ref)
        return on.astype(np.float64)

    def _excitation(self, x: FloatArray) -> FloatArray:
        u = super()._excitation(x)
        u[:, self.gated] *= self._switch(x)
        return u


class ConstantController(_Controller):
    """The excitation ``u`` held open loop, whatever the observation (§7.2.1).

    Args:
        u: Excitation (n_muscles,), in [0, 1].
        n_states: Leading observation components expected (the state; only checked).
        symmetric, action_space, obs_dim: As for :class:`LQRController`.
    """

    def __init__(
        self,
        u: npt.ArrayLike,
        n_states: int = 1,
        *,
        symmetric: bool = False,
        action_space: Any = None,
        obs_dim: int | None = None,
    ) -> None:
        u = _vector("u", u)
        if np.any((u < 0.0) | (u > 1.0)):
            raise ValueError(f"u = {u} is outside [0, 1]")
        super().__init__(
            n_states, u.shape[0], symmetric=symmetric, action_space=action_space, obs_dim=obs_dim
        )
        #: The constant excitation.
        self.u = u

    @classmethod
    def for_task(
        cls,
        task: str,
        symmetric: bool = False,
        *,
        action_space: Any = None,
        params: Mapping[str, float] | None = None,
        force_length: str | Sequence[str] | None = None,
    ) -> ConstantController:
        """The reference equilibrium's excitation of ``task`` (unstable open loop: it falls)."""
        name = task_name(task)
        model, eq = reference_equilibrium(name, params, force_length)
        n = len(model.state_names)
        ctrl = cls(
            eq.excitation,
            n,
            symmetric=symmetric,
            action_space=action_space,
            obs_dim=len(_TASK_FACTS[name]["obs_names"]),
        )
        ctrl.task = name
        return ctrl

    def _excitation(self, x: FloatArray) -> FloatArray:
        return np.tile(self.u, (x.shape[0], 1))
