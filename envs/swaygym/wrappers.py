"""Gymnasium wrappers: a swaygym env (single or vector) seen in the agents' reference frame.

The frame's equations are :class:`swaygym.frame.ReferenceFrame`'s; these wrappers apply them to
an env built without ``reference_frame=True`` (the option gives the same observations and
rewards). They depend on the envs through their batch only, never the reverse, as Gymnasium's
own wrappers do. The SB3 ``VecEnvWrapper`` of the same frame is
:class:`swaygym.sb3.ReferenceFrameVecEnv`.

>>> import gymnasium as gym
>>> import swaygym
>>> from swaygym.wrappers import ReferenceFrameWrapper
>>> env = ReferenceFrameWrapper(gym.make("swaygym/QuietStanding-v0"))
>>> env.action_space
Box(-1.0, 1.0, (2,), float32)
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.vector import VectorEnv, VectorWrapper
from gymnasium.vector.utils import batch_space

from swaygym.frame import frame_for

__all__ = ["ReferenceFrameVectorWrapper", "ReferenceFrameWrapper"]


class ReferenceFrameWrapper(
    gym.Wrapper[np.ndarray, np.ndarray, np.ndarray, np.ndarray], gym.utils.RecordConstructorArgs
):
    """A :class:`swaygym.envs.SwayEnv` (e.g. ``gym.make(id)``) seen in the reference frame.

    Same as ``gym.make(id, reference_frame=True)``. Wrap the env directly or over wrappers that
    leave observations and actions alone (``gym.make``'s, ``RecordEpisodeStatistics``).
    """

    def __init__(self, env: gym.Env[Any, Any]) -> None:
        gym.utils.RecordConstructorArgs.__init__(self)
        gym.Wrapper.__init__(self, env)
        base = env.unwrapped
        _reject_normalizer(env, gym.wrappers.NormalizeObservation, "ReferenceFrameWrapper")
        #: The frame's equations and each episode's reference.
        self.reference_frame = frame_for(
            base, env.observation_space, base.observation_space, "ReferenceFrameWrapper"
        )
        self.observation_space = self.reference_frame.observation_space
        self.action_space = self.reference_frame.action_space

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Reset the env; the observation in the new episode's frame."""
        obs, info = self.env.reset(seed=seed, options=options)
        return self.reference_frame.reset(obs), info

    def step(self, action: Any) -> tuple[np.ndarray, Any, bool, bool, dict[str, Any]]:
        """Step with the excitation offsets ``action``."""
        obs, reward, terminated, truncated, info = self.env.step(self.action(action))
        return self.observation(obs), reward, terminated, truncated, info

    def observation(self, observation: Any) -> np.ndarray:
        """The frame's observation of a raw one."""
        return self.reference_frame.observation(observation)

    def action(self, action: Any) -> np.ndarray:
        """The env's action for an excitation offset."""
        return self.reference_frame.action(action)


class ReferenceFrameVectorWrapper(VectorWrapper, gym.utils.RecordConstructorArgs):
    """A :class:`swaygym.vector.SwayVectorEnv` (``gym.make_vec(id, n)``) in the reference frame,
    each env in its own; ``infos["final_obs"]`` (``SAME_STEP``) in the frame of the episode it
    ends. Same as ``gym.make_vec(id, n, reference_frame=True)``.

    A ``SyncVectorEnv`` of single envs has no batch: pass ``reference_frame=True`` to
    ``gym.make_vec`` instead, which frames each env.
    """

    def __init__(self, env: VectorEnv) -> None:
        gym.utils.RecordConstructorArgs.__init__(self)
        VectorWrapper.__init__(self, env)
        base = env.unwrapped
        _reject_normalizer(
            env, gym.wrappers.vector.NormalizeObservation, "ReferenceFrameVectorWrapper"
        )
        #: The frame's equations and every env's reference.
        self.reference_frame = frame_for(
            base,
            env.single_observation_space,
            getattr(base, "single_observation_space", None),
            "ReferenceFrameVectorWrapper",
        )
        self.single_observation_space = self.reference_frame.observation_space
        self.single_action_space = self.reference_frame.action_space
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)

    def reset(
        self, *, seed: Any = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Reset the envs (all, or ``options["reset_mask"]``); observations in their frames."""
        obs, infos = self.env.reset(seed=seed, options=options)
        return self.reference_frame.reset(obs), infos

    def step(self, actions: Any) -> tuple[np.ndarray, Any, Any, Any, dict[str, Any]]:
        """Step with excitation offsets ``actions`` ``(num_envs, M)``."""
        frame = self.reference_frame
        obs, rewards, terminated, truncated, infos = self.env.step(frame.action(actions))
        previous = frame.refresh()
        if "final_obs" in infos:
            final = np.asarray(infos["final_obs"], dtype=object).copy()
            for i in np.flatnonzero(infos["_final_obs"]):
                final[i] = frame.observation(final[i], previous[i])
            infos["final_obs"] = final
        return frame.observation(obs), rewards, terminated, truncated, infos


def _reject_normalizer(env: Any, normalizer: type, wrapper: str) -> None:
    """Refuse a wrapped env whose observations a ``normalizer`` already changed (its space is
    unchanged, so the space check cannot tell)."""
    while env is not None:
        if isinstance(env, normalizer):
            raise ValueError(f"{wrapper} must be inside {normalizer.__name__}, not over it")
        env = getattr(env, "env", None)
