"""The agents' reference frame: observations and actions relative to each env's reference.

A trained agent acts in this frame, so it ships with the package (as SB3's ``VecNormalize``
does its statistics): a saved agent needs it to run, and another library needs it to train in
the same frame.

- Observation z = clip((o − o_ref) / s, −:data:`OBS_CLIP`, :data:`OBS_CLIP`) per component, with
  o_ref the env's reference equilibrium (its current subject's, ``Batch.reference_state()``: the
  equilibrium LQR is designed at; ForwardSway's target angle ``theta_target`` is taken relative
  to θ_ref) and the scales s of :data:`OBS_SCALE`, float32. With ``observation="sensory"``,
  o_ref is each channel's noiseless value at that equilibrium with the reference excitation
  (``Batch.reference_observation()``: zero fibre velocity, the reference tendon forces, u_ref).
- Action b ∈ [−1, 1] per muscle: the excitation offset from the reference excitation,
  u = clip(u_ref + b, 0, 1) (``Batch.reference_excitation()``), handed to the env as u, or as
  2u − 1 where the env is ``symmetric``.

Every env has its own reference, re-read after every reset and autoreset, so the frame follows
randomised subjects (``randomize=True``); a terminal observation is taken in the frame of the
episode it ends. :class:`ReferenceFrame` holds these equations once; everything below uses it:

- the env option, ``gym.make(id, reference_frame=True)``, ``gym.make_vec(id, n,
  reference_frame=True)``, ``swaygym.sb3.make_vec_env(id, n, reference_frame=True)``;
- the wrappers :class:`swaygym.wrappers.ReferenceFrameWrapper` (single env),
  :class:`swaygym.wrappers.ReferenceFrameVectorWrapper` (``gymnasium.vector``), both also
  importable from here, and :class:`swaygym.sb3.ReferenceFrameVecEnv` (an SB3 ``VecEnvWrapper``;
  ``swaygym.frame.ReferenceFrameVecEnv`` once ``swaygym.sb3`` is imported).

The option is for libraries that build their envs from an id and keywords (RLlib's
``env_config``, rl-zoo3's ``env_kwargs``); it and the wrappers give the same observations and
rewards. A saved agent (``model.zip`` with ``run.json`` and ``frame.json`` beside it) loads with
:func:`swaygym.agents.load_sb3` (also importable from here as ``swaygym.frame.load_sb3``).

This module holds the frame's equations alone and depends only on the core; the wrappers and the
saved agents that use it live in :mod:`swaygym.wrappers` and :mod:`swaygym.agents`.

Why: the raw state mixes radians, metres and activations whose informative variations are 0.1°
and 0.1 mm, and its running statistics (``VecNormalize``) are dominated by falls; and the
absolute excitation puts an untrained policy's mean at u = 0.5, which topples the body in a
second. With the raw interface PPO and SAC fell on every seed; in this frame PPO stands on
QuietStanding after ~4·10⁵ steps (docs/results.md).

>>> import gymnasium as gym
>>> import numpy as np
>>> import swaygym
>>> env = gym.make("swaygym/QuietStanding-v0", reference_frame=True)
>>> env.observation_space, env.action_space
(Box(-30.0, 30.0, (6,), float32), Box(-1.0, 1.0, (2,), float32))
>>> z, info = env.reset(seed=0)
>>> bool(np.abs(z[1:]).max() < 1e-3)  # an episode starts at the reference but for its lean
True
>>> z, reward, terminated, truncated, info = env.step(np.zeros(2))  # b = 0: u = u_ref
>>> info["excitation"].round(4).tolist()
[0.13, 0.1674]
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np
import numpy.typing as npt
from gymnasium import spaces

from swaygym._core import Batch

__all__ = [
    "OBS_CLIP",
    "OBS_SCALE",
    "TARGET",
    "ReferenceFrame",
    "frame_for",
    "scale_of",
]

#: Scale of each observation component (SI units, radians), by name prefix: about the
#: quiet-standing excursion of each under LQR, so that a unit means the same to the network in
#: every component.
OBS_SCALE: dict[str, float] = {
    "theta": math.radians(0.5),  # rad: 0.5° of lean (quiet stance sways ~0.1-0.3°)
    "omega": math.radians(2.0),  # rad/s: 2°/s
    "l_": 5e-4,  # m: 0.5 mm of fibre length (l_mg, l_sol)
    "a_": 0.05,  # activation (dimensionless; a_mg, a_sol)
    # The sensory observation's further channels (docs/environments.md, "The sensory
    # observation"); illustrative, of the order of each channel's default noise to a few times it:
    "v_": 5e-3,  # m/s: 5 mm/s of fibre velocity (v_mg, v_sol)
    "f_": 20.0,  # N: 20 N of tendon force, ~2% of f_m0 (f_mg, f_sol)
    "u_": 0.05,  # excitation (dimensionless; u_mg, u_sol), as the activation
}
#: Observations are clipped to ±OBS_CLIP scale units (ForwardSway starts 5° = 10 units away).
OBS_CLIP = 30.0
#: ForwardSway's observed target angle, the one component that is not a state: scaled as θ and
#: taken relative to θ_ref.
TARGET = "theta_target"

FloatArray = npt.NDArray[np.float64]


def scale_of(name: str) -> float:
    """The scale of observation component ``name`` (:data:`OBS_SCALE`)."""
    if name == TARGET:
        return OBS_SCALE["theta"]
    for prefix, value in OBS_SCALE.items():
        if name == prefix or (prefix.endswith("_") and name.startswith(prefix)):
            return value
    raise ValueError(f"observation component {name!r} has no scale in OBS_SCALE")


class ReferenceFrame:
    """The frame's equations for the envs of one :class:`swaygym._core.Batch`.

    Holds each env's reference o_ref ``(n, D)`` and u_ref ``(n, M)``, read from the batch by
    :meth:`refresh`; the env option and the three wrappers call :meth:`reset` after a reset,
    :meth:`action` before a step and :meth:`step` after it.

    Args:
        batch: The batch whose envs are seen in the frame (its current subjects' references
            are read at once).
    """

    def __init__(self, batch: Batch) -> None:
        self.batch = batch
        #: Observation component names, in order.
        self.obs_names: list[str] = list(batch.obs_names)
        #: Muscle names, in order.
        self.muscles: list[str] = list(batch.muscles)
        #: Scale of each observation component (:data:`OBS_SCALE`).
        self.scale: FloatArray = np.array([scale_of(n) for n in self.obs_names])
        #: Whether the env's actions are 2u − 1 (``symmetric=True``) rather than u.
        self.symmetric = bool(np.all(np.asarray(batch.act_low) == -1.0))
        #: Whether the observation is the sensory model's: its origin is the batch's
        #: reference observation (``Batch.reference_observation()``).
        self.sensory = batch.init_kwargs.get("observation") == "sensory"
        # Otherwise the observation is the state [θ, θ̇, l..., a...] (plus the target): the
        # column of the reference state each component is measured from.
        self._columns = np.arange(len(self.obs_names))
        if not self.sensory:
            self._columns = _state_columns(self.obs_names, batch.reference_state().shape[1])
        #: Each env's reference observation, ``(n, D)``.
        self.o_ref: FloatArray = np.empty((0, len(self.obs_names)))
        #: Each env's reference excitation, ``(n, M)``.
        self.u_ref: FloatArray = np.empty((0, len(self.muscles)))
        self.refresh()

    @property
    def observation_space(self) -> spaces.Box:
        """One env's observation space in the frame: [−30, 30] per component, float32."""
        d = len(self.obs_names)
        return spaces.Box(-OBS_CLIP, OBS_CLIP, shape=(d,), dtype=np.float32)

    @property
    def action_space(self) -> spaces.Box:
        """One env's action space in the frame: offsets in [−1, 1] per muscle, float32."""
        return spaces.Box(-1.0, 1.0, shape=(len(self.muscles),), dtype=np.float32)

    def refresh(self) -> FloatArray:
        """Read every env's reference from the batch (after a reset: each env's current subject).

        Returns:
            The previous o_ref, the frame of the episodes that just ended.
        """
        previous = self.o_ref
        origin = (
            self.batch.reference_observation() if self.sensory else self.batch.reference_state()
        )
        self.o_ref = np.asarray(origin, dtype=np.float64)[:, self._columns]
        self.u_ref = np.asarray(self.batch.reference_excitation(), dtype=np.float64)
        return previous

    def observation(self, obs: npt.ArrayLike, o_ref: npt.ArrayLike | None = None) -> np.ndarray:
        """z = clip((o − o_ref) / s, ±30) of raw observations ``(n, D)`` (or ``(D,)`` of a single
        env), float32; ``o_ref`` defaults to the envs' current references."""
        o = np.asarray(obs, dtype=np.float64)
        ref = self.o_ref if o_ref is None else np.asarray(o_ref, dtype=np.float64)
        shape = _fit(o, ref, "observation")
        z = ((o - ref) / self.scale).reshape(shape)
        return np.clip(z, -OBS_CLIP, OBS_CLIP).astype(np.float32)

    def action(self, action: npt.ArrayLike) -> np.ndarray:
        """The env actions (u, or 2u − 1 if symmetric, float32) of offsets b ``(n, M)`` (or
        ``(M,)``): u = clip(u_ref + clip(b, −1, 1), 0, 1)."""
        b = np.asarray(action, dtype=np.float64)
        shape = _fit(b, self.u_ref, "action")
        u = (self.u_ref + np.clip(b, -1.0, 1.0)).reshape(shape)
        u = np.clip(u, 0.0, 1.0)
        return (2.0 * u - 1.0 if self.symmetric else u).astype(np.float32)

    def reset(self, obs: npt.ArrayLike) -> np.ndarray:
        """The observations after a reset (of all envs or some): :meth:`refresh`, then
        :meth:`observation`."""
        self.refresh()
        return self.observation(obs)

    def step(self, obs: npt.ArrayLike, info: dict[str, Any]) -> np.ndarray:
        """The observations after a batch step; refreshes the references (envs that autoreset
        have new subjects) and maps the batch's ``info["final_obs"]``, if any, in place in the
        frame of the episodes that ended."""
        previous = self.refresh()
        if "final_obs" in info:
            info["final_obs"] = self.observation(info["final_obs"], previous)
        return self.observation(obs)

    def to_json(self) -> dict[str, Any]:
        """The frame's settings, as saved beside a model (``frame.json``): the references are
        each env's own and are not saved."""
        return {"names": self.obs_names, "scale": self.scale.tolist(), "clip": OBS_CLIP}

    def check_json(self, saved: Mapping[str, Any]) -> None:
        """Raise ``ValueError`` unless ``saved`` (a ``frame.json``, this version's or one with
        ``names`` and ``scale``) is this frame's: a model trained in another frame would
        misread every observation."""
        names = list(saved.get("names", []))
        if names != self.obs_names:
            raise ValueError(f"the model observes {names}, the env {self.obs_names}")
        scale = np.asarray(saved.get("scale", []), dtype=np.float64)
        if scale.shape != self.scale.shape or not np.allclose(scale, self.scale, rtol=1e-12):
            raise ValueError(
                f"the model was trained with scales {scale.tolist()}, swaygym.frame has "
                f"{self.scale.tolist()}"
            )
        clip = float(saved.get("clip", OBS_CLIP))
        if clip != OBS_CLIP:
            raise ValueError(
                f"the model was trained with clip {clip}, swaygym.frame has {OBS_CLIP}"
            )


def _state_columns(obs_names: list[str], n_states: int) -> np.ndarray:
    """The reference state's column of each observation component, checked to be the states
    (plus the target, measured from θ_ref's column)."""
    states = [n for n in obs_names if n != TARGET]
    if len(states) != n_states or obs_names[:n_states] != states:
        raise ValueError(
            f"observations {obs_names} are not the {n_states} states (plus {TARGET!r})"
        )
    theta = obs_names.index("theta")
    return np.array([theta if n == TARGET else j for j, n in enumerate(obs_names)])


def _fit(value: np.ndarray, ref: np.ndarray, what: str) -> tuple[int, ...]:
    """The shape of ``value``, checked against the references ``ref`` it is combined with: the
    same shape, one row of it, or rows of a single-row ``ref``; else a ``ValueError``."""
    try:
        shape = np.broadcast_shapes(value.shape, ref.shape)
    except ValueError:
        shape = ()
    if value.ndim == 0 or math.prod(shape) != value.size:
        rows = ref.shape[-1:]
        raise ValueError(f"{what} has shape {value.shape}, expected {ref.shape} or {rows}")
    return value.shape


def frame_for(env: Any, raw_space: Any, base_space: Any, wrapper: str) -> ReferenceFrame:
    """The frame of swaygym env ``env`` (``env.unwrapped``) for ``wrapper``, checked: ``env`` is
    a swaygym env not yet in the frame, and its wrappers left its observations alone
    (``raw_space`` is ``base_space``)."""
    batch = getattr(env, "batch", None)
    if not isinstance(batch, Batch):
        raise TypeError(
            f"{wrapper} wraps a swaygym env (its batch), not {type(env).__name__}; or pass "
            "reference_frame=True when making the env"
        )
    if getattr(env, "reference_frame", None) is not None:
        raise ValueError(f"{env} is already in the reference frame (reference_frame=True)")
    if raw_space != base_space:
        raise ValueError(
            f"{wrapper} needs the env's own observations {base_space}, got {raw_space}: wrap the "
            "swaygym env itself (or under wrappers that leave observations alone)"
        )
    return ReferenceFrame(batch)
