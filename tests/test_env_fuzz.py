"""Fuzzing the Rust batch with random, extreme and adversarial excitations mixed with resets.

Checked at every step against docs/environments.md: every output finite, observations inside
[obs_low, obs_high], excitations clipped into [0, 1], rewards inside the documented bounds
([0.3, 1] while upright, [-0.7, 0] on the falling step, 0 on a next-step reset step).
The full run (10^6 env-steps over the four tasks) is slow; a tenth of it runs in the quick suite.
"""

import numpy as np
import pytest
from conftest_env import ACT_DIM, TASKS, all_arrays, effort_reward
from swaygym._core import Batch

NUM_ENVS = 1000
#: Per task: autoreset mode and the options that vary what is fuzzed.
SETUPS = {
    "QuietStanding": {"autoreset": "next_step", "max_steps": 120},
    "QuietStandingSoleus": {"autoreset": "same_step", "obs_noise": 0.5, "randomize": True},
    "ForwardSway": {"autoreset": "same_step", "obs_delay": 0.058, "randomize": True},
    "PushRecovery": {"autoreset": "next_step", "symmetric": True, "max_steps": 80},
}
PATTERNS = 6


def excitations(k, n, m, symmetric, rng):
    """Row i's pattern is i % PATTERNS: uniform in the box, 0/1 ends, +-1e9, bang-bang per env
    (phase alternating between neighbours), bang-bang in antiphase between the muscles, and
    uniform far outside the box."""
    lo = -1.0 if symmetric else 0.0
    pattern = np.arange(n) % PATTERNS
    a = np.empty((n, m))
    uniform = rng.uniform(lo, 1.0, size=(n, m))
    ends = np.where(rng.random((n, m)) < 0.5, lo, 1.0)
    huge = np.where(rng.random((n, m)) < 0.5, -1e9, 1e9)
    phase = (k + np.arange(n)[:, None] + np.zeros((1, m), dtype=int)) % 2
    bang = np.where(phase == 1, 1.0, lo)
    anti_phase = (phase + np.arange(m)[None, :]) % 2
    anti = np.where(anti_phase == 1, 1.0, lo)
    wide = rng.uniform(-1e3, 1e3, size=(n, m))
    for p, value in enumerate((uniform, ends, huge, bang, anti, wide)):
        a[pattern == p] = value[pattern == p]
    return a


def rows_of(mask, like):
    """``mask`` over envs, broadcastable against ``like`` (n, ...)."""
    return mask.reshape((-1,) + (1,) * (like.ndim - 1))


def check_finite(obj, where):
    for arr in all_arrays(obj):
        if np.issubdtype(arr.dtype, np.number):
            assert np.all(np.isfinite(arr)), where


def fuzz(task, steps, seed):
    cfg = dict(SETUPS[task])
    symmetric = cfg.get("symmetric", False)
    b = Batch(task, NUM_ENVS, num_threads=2, **cfg)
    lo, hi = b.obs_low, b.obs_high
    rng = np.random.default_rng(seed)
    obs, info = b.reset(seed=seed)
    check_finite(info, "reset")
    prev_done = np.zeros(NUM_ENVS, dtype=bool)
    ends = 0
    for k in range(steps):
        if k % 25 == 24:
            mask = rng.random(NUM_ENVS) < 0.2
            reseed = int(rng.integers(2**32)) if k % 50 == 49 else None
            obs, info = b.reset_envs(mask, seed=reseed)
            check_finite((obs, info), f"reset_envs at {k}")
            assert np.all((obs >= lo) & (obs <= hi)), k
            np.testing.assert_array_equal(info["episode_step"][mask], 0)
            prev_done[mask] = False
        a = excitations(k, NUM_ENVS, ACT_DIM[task], symmetric, rng)
        obs, rew, term, trunc, info = b.step(a)
        check_finite((obs, rew, info), f"step {k}")
        assert obs.dtype == np.float32 and obs.shape == (NUM_ENVS, b.obs_dim)
        assert np.all((obs >= lo) & (obs <= hi)), k
        stepped = ~prev_done
        u = np.clip((a + 1) / 2 if symmetric else a, 0.0, 1.0)
        # Same-step autoreset: an env that ended holds its reset's info; the step's is final_info.
        step_info = info
        if cfg["autoreset"] == "same_step":
            ended = info["_final_obs"]
            step_info = {
                key: np.where(rows_of(ended, v), info["final_info"][key], v)
                for key, v in info.items()
                if not key.startswith(("final", "_final"))
            }
        np.testing.assert_array_equal(step_info["excitation"][stepped], u[stepped])
        np.testing.assert_allclose(
            step_info["reward_effort"][stepped], effort_reward(u[stepped]), rtol=1e-12
        )
        np.testing.assert_allclose(
            rew,
            step_info["reward_upright"] + step_info["reward_sway"] + step_info["reward_effort"],
            atol=1e-12,
        )
        up = stepped & ~term
        assert np.all((rew[up] >= 0.3) & (rew[up] <= 1.0)), k
        fell = stepped & term
        assert np.all((rew[fell] >= -0.7) & (rew[fell] <= 0.0)), k
        assert not np.any(term & trunc)
        if cfg["autoreset"] == "next_step":
            assert np.all(rew[prev_done] == 0.0) and not np.any((term | trunc)[prev_done])
            prev_done = term | trunc
        else:
            ended = info["_final_obs"]
            np.testing.assert_array_equal(ended, term | trunc)
            final = info["final_obs"][ended]
            assert np.all((final >= lo) & (final <= hi)), k
            np.testing.assert_array_equal(info["episode_step"][ended], 0)
        ends += int((term | trunc).sum())
    return ends


@pytest.mark.parametrize("task", TASKS)
def test_fuzz_quick(task):
    """10^5 env-steps in all."""
    fuzz(task, steps=25, seed=1)


@pytest.mark.slow
@pytest.mark.parametrize("task", TASKS)
def test_fuzz_million_steps(task):
    """250 steps x 1000 envs x 4 tasks = 10^6 env-steps; episodes end (falls, truncations)."""
    assert fuzz(task, steps=250, seed=2) > NUM_ENVS
