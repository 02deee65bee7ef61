"""A policy's memory as a stack: the last observations and actions, appended to the observation.

An agent without recurrence can still answer a delay from what it saw and did: its input at step
t is

    z_t = [o_t, o_{t−1}, …, o_{t−k}, a_{t−1}, …, a_{t−k}]

(Mnih et al. 2015 stack frames; with the actions, the stack is a finite history of the
partially observed system, Åström 1965). At an episode's first step the past is o_0 repeated
and zero actions: in the agents' frame (:mod:`swaygym.frame`) a zero action is the reference
excitation, and before t = 0 the env holds its initial state (``src/control/delay.rs``).

:class:`History` is the one place of that equation. :class:`VecHistory` applies it to an SB3
``VecEnv`` for training, and :class:`HistoryPolicy` to a trained model's ``predict`` for
evaluation, carrying the stack in SB3's recurrent ``state``, so the caller keeps it as for a
recurrent policy (``swaygym.benchmark.evaluate`` does).

>>> import numpy as np
>>> h = History(obs_dim=2, act_dim=1, k=2)
>>> z = h.start(np.array([[1.0, 2.0]]))
>>> z.tolist()
[[1.0, 2.0, 1.0, 2.0, 1.0, 2.0, 0.0, 0.0]]
>>> h.push(z, np.array([[3.0, 4.0]]), np.array([[0.5]])).tolist()
[[3.0, 4.0, 1.0, 2.0, 1.0, 2.0, 0.5, 0.0]]
"""

from __future__ import annotations

from typing import Any, cast

import numpy as np
import numpy.typing as npt
from gymnasium import spaces
from stable_baselines3.common.vec_env import VecEnv, VecEnvWrapper

__all__ = ["History", "HistoryPolicy", "VecHistory"]

FloatArray = npt.NDArray[np.float32]


class History:
    """The stack z of ``k`` past observations (``obs_dim`` each) and actions (``act_dim``)."""

    def __init__(self, obs_dim: int, act_dim: int, k: int) -> None:
        if not (isinstance(k, (int, np.integer)) and k >= 1):
            raise ValueError(f"history k = {k!r} must be an integer >= 1 (past steps kept)")
        self.obs_dim, self.act_dim, self.k = int(obs_dim), int(act_dim), int(k)

    @property
    def size(self) -> int:
        """The length of z: (k + 1) observations and k actions."""
        return (self.k + 1) * self.obs_dim + self.k * self.act_dim

    def space(self, obs: spaces.Box, act: spaces.Box) -> spaces.Box:
        """The space of z, from the observation and action spaces."""
        low = np.concatenate([np.tile(obs.low, self.k + 1), np.tile(act.low, self.k)])
        high = np.concatenate([np.tile(obs.high, self.k + 1), np.tile(act.high, self.k)])
        return spaces.Box(low.astype(np.float32), high.astype(np.float32), dtype=np.float32)

    def start(self, obs: npt.ArrayLike) -> FloatArray:
        """z at an episode's first step, ``(n, size)``: o_0 repeated and zero actions."""
        o = np.asarray(obs, dtype=np.float32).reshape(-1, self.obs_dim)
        zeros = np.zeros((len(o), self.k * self.act_dim), np.float32)
        return np.concatenate([np.tile(o, self.k + 1), zeros], axis=1)

    def push(self, z: FloatArray, obs: npt.ArrayLike, action: npt.ArrayLike) -> FloatArray:
        """z after the action ``action`` led to the observation ``obs`` (rows: envs)."""
        o = np.asarray(obs, dtype=np.float32).reshape(-1, self.obs_dim)
        a = np.asarray(action, dtype=np.float32).reshape(-1, self.act_dim)
        split = (self.k + 1) * self.obs_dim
        past_obs = z[:, : split - self.obs_dim]
        past_act = z[:, split : split + (self.k - 1) * self.act_dim]
        return np.concatenate([o, past_obs, a, past_act], axis=1)

    def reset_where(self, z: FloatArray, done: npt.ArrayLike, obs: npt.ArrayLike) -> FloatArray:
        """z with the rows of the envs that ``done`` restarted at their new first ``obs``."""
        done = np.asarray(done, dtype=bool)
        if done.any():
            z = z.copy()
            z[done] = self.start(np.asarray(obs, np.float32).reshape(-1, self.obs_dim)[done])
        return z


class VecHistory(VecEnvWrapper):
    """An SB3 ``VecEnv`` whose observations are the :class:`History` stack of ``k`` steps.

    A finished episode's ``terminal_observation`` is stacked on its own episode's past; the
    observation returned with it starts the next episode's stack.
    """

    def __init__(self, venv: VecEnv, k: int) -> None:
        obs_space, act_space = venv.observation_space, venv.action_space
        if not (isinstance(obs_space, spaces.Box) and isinstance(act_space, spaces.Box)):
            raise TypeError("VecHistory needs Box observation and action spaces")
        self.history = History(obs_space.shape[0], act_space.shape[0], k)
        super().__init__(venv, observation_space=self.history.space(obs_space, act_space))
        self.z = np.zeros((venv.num_envs, self.history.size), np.float32)
        self.actions = np.zeros((venv.num_envs, act_space.shape[0]), np.float32)

    def reset(self) -> FloatArray:
        # Box spaces (checked above): the observations are arrays, not dicts or tuples.
        self.z = self.history.start(cast(np.ndarray, self.venv.reset()))
        return self.z.copy()

    def step_async(self, actions: np.ndarray) -> None:
        self.actions = np.asarray(actions, np.float32).reshape(self.num_envs, -1)
        self.venv.step_async(actions)

    def step_wait(self) -> Any:
        vec_obs, rewards, dones, infos = self.venv.step_wait()
        obs = cast(np.ndarray, vec_obs)
        for i in np.flatnonzero(dones):
            terminal = infos[i].get("terminal_observation")
            if terminal is not None:
                last = self.history.push(self.z[i : i + 1], terminal, self.actions[i : i + 1])
                infos[i]["terminal_observation"] = last[0]
        self.z = self.history.reset_where(self.history.push(self.z, obs, self.actions), dones, obs)
        return self.z.copy(), rewards, dones, infos


class HistoryPolicy:
    """A model trained on :class:`VecHistory` observations, acting on plain ones: ``predict``
    keeps the stack in SB3's ``state`` (``None`` or ``episode_start`` restarts it)."""

    def __init__(self, model: Any, k: int) -> None:
        self.model = model
        obs = model.observation_space.shape[0]
        act = model.action_space.shape[0]
        self.history = History((obs - k * act) // (k + 1), act, k)
        if self.history.size != obs:
            raise ValueError(f"the model's observations ({obs}) are not a history of k = {k}")
        self.observation_space, self.action_space = None, model.action_space

    def predict(
        self,
        observation: npt.ArrayLike,
        state: Any = None,
        episode_start: Any = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, Any]:
        """Actions for plain observations ``(n, obs_dim)``; ``state`` is ``(z, last actions)``
        from the previous call."""
        obs = np.asarray(observation, np.float32).reshape(-1, self.history.obs_dim)
        n = len(obs)
        if state is None:
            z = self.history.start(obs)
        else:
            z_prev, actions = state
            z = self.history.push(z_prev, obs, actions)
            starts = np.zeros(n, bool) if episode_start is None else np.asarray(episode_start)
            z = self.history.reset_where(z, starts.astype(bool), obs)
        action, _ = self.model.predict(z, deterministic=deterministic)
        return action, (z, np.asarray(action, np.float32).reshape(n, -1))
