"""The history stack (swaygym.history) against its definition, z_t = [o_t, …, o_{t−k},
a_{t−1}, …, a_{t−k}] with o_0 repeated and zero actions before t = 0, built here by hand from a
plain env's observations under the same seeds and actions."""

from __future__ import annotations

import numpy as np
import pytest
import swaygym.sb3
from swaygym.history import History, HistoryPolicy, VecHistory

QUIET = "swaygym/QuietStanding-v0"


def _by_hand(obs_seq: list[np.ndarray], act_seq: list[np.ndarray], k: int, t: int) -> np.ndarray:
    """z_t of one env (two muscles) from its episode's observations o_0..o_t and actions
    a_0..a_{t−1}."""
    past_o = [obs_seq[max(t - j, 0)] for j in range(k + 1)]
    past_a = [act_seq[t - j] if t - j >= 0 else np.zeros(2) for j in range(1, k + 1)]
    return np.concatenate(past_o + past_a).astype(np.float32)


@pytest.mark.parametrize("k", [1, 3])
def test_the_stack_is_its_definition_across_episode_ends(k):
    n, steps = 3, 40
    kw = {"max_steps": 15, "reference_frame": True}  # episodes end (truncate) at step 15
    plain = swaygym.sb3.make_vec_env(QUIET, n, seed=7, **kw)
    wrapped = VecHistory(swaygym.sb3.make_vec_env(QUIET, n, seed=7, **kw), k)
    rng = np.random.default_rng(0)
    o = plain.reset()
    z = wrapped.reset()
    episodes = [([o[i]], []) for i in range(n)]  # per env: this episode's observations, actions
    for _ in range(steps):
        for i in range(n):
            obs_seq, act_seq = episodes[i]
            np.testing.assert_array_equal(z[i], _by_hand(obs_seq, act_seq, k, len(obs_seq) - 1))
        a = rng.uniform(-0.2, 0.2, (n, 2)).astype(np.float32)
        o, _, done, info = plain.step(a)
        z, _, done_w, info_w = wrapped.step(a)
        np.testing.assert_array_equal(done, done_w)
        for i in range(n):
            obs_seq, act_seq = episodes[i]
            act_seq.append(a[i])
            if done[i]:
                last = obs_seq + [info[i]["terminal_observation"]]
                want = _by_hand(last, act_seq, k, len(last) - 1)
                np.testing.assert_array_equal(info_w[i]["terminal_observation"], want)
                episodes[i] = ([o[i]], [])
            else:
                obs_seq.append(o[i])
    assert wrapped.observation_space.shape == (History(6, 2, k).size,)
    assert wrapped.observation_space.contains(z[0])


class _Echo:
    """A "model" that returns its input's first action slot, to see what it was given."""

    def __init__(self, size: int) -> None:
        from gymnasium import spaces

        self.observation_space = spaces.Box(-np.inf, np.inf, (size,), np.float32)
        self.action_space = spaces.Box(-1.0, 1.0, (1,), np.float32)
        self.inputs: list[np.ndarray] = []

    def predict(self, z, deterministic=True):
        self.inputs.append(z.copy())
        return np.full((len(z), 1), 0.25, np.float32), None


def test_the_policy_keeps_the_same_stack_in_sb3s_state():
    h = History(obs_dim=2, act_dim=1, k=2)
    policy = HistoryPolicy(_Echo(h.size), k=2)
    o = [np.array([[1.0, 2.0], [5.0, 6.0]]), np.array([[3.0, 4.0], [7.0, 8.0]])]
    _, state = policy.predict(o[0])
    _, state = policy.predict(o[1], state, episode_start=np.array([False, True]))
    z = policy.model.inputs[1]
    np.testing.assert_array_equal(z[0], [3, 4, 1, 2, 1, 2, 0.25, 0])  # carried on
    np.testing.assert_array_equal(z[1], [7, 8, 7, 8, 7, 8, 0, 0])  # a new episode


def test_bad_history_lengths_are_refused():
    with pytest.raises(ValueError, match="history k = 0"):
        History(6, 2, 0)
    with pytest.raises(ValueError, match="not a history of k = 3"):
        HistoryPolicy(_Echo(History(2, 1, 2).size), k=3)
