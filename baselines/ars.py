"""Augmented Random Search (Mania et al. 2018) with every candidate stepped in one batch.

sb3-contrib's ``ARS`` evaluates its 2N candidate policies one after another, each through SB3's
``evaluate_policy``, which loops over the envs in Python at every step: on 32 envs it stepped
about 15,000 env-steps/s on this machine, a few per cent of what one Rust batch steps, and
most of its envs step on after their one episode is over. :class:`BatchedARS` keeps
sb3-contrib's algorithm (the directions, the top-b selection, the update, the schedules and the
logging) and replaces only :meth:`~BatchedARS.evaluate_candidates`: candidate i acts on envs
``i·E .. (i+1)·E − 1`` of one VecEnv of ``2N·E`` envs (E = ``n_eval_episodes``), all candidates'
linear policies applied in one matrix product, one batch step for all, until every env has
ended its episode. A candidate's return is the sum of its E episodes' returns, as in
sb3-contrib. ``num_timesteps`` counts the env steps stepped (every env, every batch step),
where sb3-contrib's synchronous loop counts n_envs² per batch step.

:func:`gain` turns the learned W into the units of swaygym's LQR gain K.
"""

from __future__ import annotations

from typing import Any, cast

import numpy as np
import torch as th
from gymnasium import spaces
from sb3_contrib import ARS
from stable_baselines3.common.callbacks import BaseCallback

__all__ = ["BatchedARS", "gain"]


class BatchedARS(ARS):
    """sb3-contrib's ``ARS`` over a linear policy without bias, its candidates stepped in one
    batch (the module docstring). The VecEnv must have ``2 · n_delta · n_eval_episodes`` envs."""

    def _setup_model(self) -> None:
        super()._setup_model()
        expected = self.pop_size * self.n_eval_episodes
        if self.env is not None and self.env.num_envs != expected:
            raise ValueError(
                f"BatchedARS needs 2 n_delta n_eval_episodes = {expected} envs, not "
                f"{self.env.num_envs} (one per candidate episode)"
            )
        if len(list(self.policy.parameters())) != 1:
            raise ValueError("BatchedARS steps linear policies without bias (LinearPolicy)")

    def evaluate_candidates(
        self, candidate_weights: th.Tensor, callback: BaseCallback, async_eval: Any
    ) -> th.Tensor:
        """Each candidate's summed return over its ``n_eval_episodes`` episodes, all candidates
        stepped together."""
        assert self.env is not None
        space = cast(spaces.Box, self.action_space)  # a linear policy's: excitations in a box
        n_act = int(np.prod(space.shape))
        weights = candidate_weights.detach().cpu().numpy().reshape(self.pop_size, n_act, -1)
        per_env = np.repeat(weights, self.n_eval_episodes, axis=0)  # (n_envs, n_act, n_obs)
        low, high = space.low, space.high
        n = self.env.num_envs
        returns, lengths = np.zeros(n), np.zeros(n, np.int64)
        running = np.ones(n, bool)
        # A list, as sb3-contrib's ARS.evaluate_candidates resets it (SB3 declares a deque).
        self.ep_info_buffer = []  # type: ignore[assignment]
        callback.on_rollout_start()
        obs = self.env.reset()
        while running.any():
            z = cast(np.ndarray, obs)  # a Box observation space: one array
            actions = np.clip(np.einsum("nao,no->na", per_env, z), low, high)
            obs, rewards, dones, _ = self.env.step(actions.astype(np.float32))
            returns += np.where(running, rewards, 0.0)
            lengths += running
            running &= ~dones
            self.num_timesteps += n
            callback.on_step()
        callback.on_rollout_end()
        self._mimic_monitor_wrapper(returns, lengths)
        sums = returns.reshape(self.pop_size, self.n_eval_episodes).sum(axis=1)
        return th.as_tensor(sums, dtype=th.float32, device=self.device)


def gain(weights: np.ndarray, scale: np.ndarray) -> np.ndarray:
    """The linear policy b = W z as a gain K on the state, u = u_ref − K (x − x_ref).

    With z = (x − x_ref) / s (the frame's scales, :data:`swaygym.frame.OBS_SCALE`) and
    u = u_ref + b (:class:`swaygym.frame.ReferenceFrame`), K = −W diag(1/s): excitation per unit
    of each state component (per rad, rad/s, m, unit activation), the units of
    :class:`swaygym.LQRController`'s ``k``, which acts as u = clip(u_e − K (x − x_e), 0, 1)
    about the same equilibrium. Both laws are equal inside the clips on z, b and u.

    >>> gain(np.array([[0.5, -1.0]]), np.array([0.5, 2.0])).tolist()
    [[-1.0, 0.5]]
    """
    return -np.asarray(weights, float) / np.asarray(scale, float)[None, :]
