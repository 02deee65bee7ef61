"""``swaygym.sb3`` against Stable-Baselines3 itself.

The reference is SB3's ``DummyVecEnv`` over the single Gymnasium envs (``gymnasium.make``): it
defines what a ``VecEnv`` returns (float32 rewards, dones, per-env infos with
``"terminal_observation"`` and ``"TimeLimit.truncated"``, ``reset_infos``) and how ``seed``,
``get_attr``, ``set_attr``, ``env_method``, ``env_is_wrapped`` and ``render`` behave.
"""

import subprocess
import sys
import textwrap

import gymnasium as gym
import numpy as np
import pytest
from stable_baselines3 import PPO
from stable_baselines3.common.monitor import Monitor
from stable_baselines3.common.vec_env import (
    DummyVecEnv,
    VecEnv,
    VecMonitor,
    VecNormalize,
)
from stable_baselines3.common.vec_env.base_vec_env import tile_images
from swaygym.sb3 import make_vec_env

QUIET = "swaygym/QuietStanding-v0"
PUSH = "swaygym/PushRecovery-v0"


def dummy_vec_env(env_id, n, seed, **kw):
    """SB3's reference VecEnv over n single envs, seeded as make_vec_env(seed=seed) seeds."""
    venv = DummyVecEnv([lambda: gym.make(env_id, render_mode="rgb_array", **kw)] * n)
    venv.seed(seed)
    return venv


def assert_same(a, b, where=""):
    if isinstance(a, (list, tuple)):
        assert isinstance(b, (list, tuple)) and len(a) == len(b), where
        for k, (x, y) in enumerate(zip(a, b, strict=True)):
            assert_same(x, y, f"{where}[{k}]")
    elif isinstance(a, dict):
        assert isinstance(b, dict) and sorted(a) == sorted(b), (where, set(a) ^ set(b))
        for key in a:
            assert_same(a[key], b[key], f"{where}.{key}")
    else:
        a, b = np.asarray(a), np.asarray(b)
        assert a.dtype == b.dtype and a.shape == b.shape, (where, a.dtype, b.dtype)
        np.testing.assert_array_equal(a, b, err_msg=where)


@pytest.mark.parametrize(
    ("env_id", "max_steps", "symmetric"), [(QUIET, 5, True), (PUSH, 60, False)]
)
def test_make_vec_env_steps_as_dummy_vec_env(env_id, max_steps, symmetric):
    """Same obs, rewards, dones and infos as DummyVecEnv; truncation and falls are told apart."""
    n, kw = 4, {"max_steps": max_steps, "symmetric": symmetric}
    venv = make_vec_env(env_id, n, seed=11, **kw)
    ref = dummy_vec_env(env_id, n, 11, **kw)
    assert isinstance(venv, VecEnv) and venv.num_envs == n
    assert venv.observation_space == ref.observation_space
    assert venv.action_space == ref.action_space
    assert_same(venv.reset(), ref.reset(), "reset")
    assert_same(venv.reset_infos, ref.reset_infos, "reset_infos")
    rng = np.random.default_rng(0)
    truncations = falls = 0
    for k in range(150):
        if env_id == PUSH:
            a = np.zeros((n, 2), dtype=np.float32)  # the body falls forward
        else:
            a = rng.uniform(-1, 1, size=(n, 2)).astype(np.float32)
        out, out_ref = venv.step(a), ref.step(a)
        assert_same(out, out_ref, f"step {k}")
        assert_same(venv.reset_infos, ref.reset_infos, f"reset_infos {k}")
        _, rewards, dones, infos = out
        assert rewards.dtype == np.float32 and dones.dtype == np.bool_
        for done, info in zip(dones, infos, strict=True):
            assert ("terminal_observation" in info) == done
            if done and info["TimeLimit.truncated"]:
                truncations += 1
                assert info["episode_step"] == max_steps
            elif done:
                falls += 1
                assert info["reward_upright"] == 0.0
    if env_id == QUIET:
        assert truncations == n * (150 // max_steps) and falls == 0
    else:
        assert falls >= n


def test_vec_normalize_over_vec_monitor_steps_and_logs_episodes():
    n, max_steps = 8, 5
    venv = VecNormalize(VecMonitor(make_vec_env(QUIET, n, seed=0, max_steps=max_steps)))
    obs = venv.reset()
    assert obs.shape == (n, 6)
    returns = np.zeros(n)
    episodes = 0
    rng = np.random.default_rng(1)
    for _ in range(4 * max_steps):
        obs, rewards, dones, infos = venv.step(rng.uniform(0, 1, size=(n, 2)))
        assert np.all(np.isfinite(obs)) and np.all(np.isfinite(rewards))
        returns += venv.get_original_reward()
        for i in np.flatnonzero(dones):
            episodes += 1
            assert infos[i]["TimeLimit.truncated"] is True
            assert infos[i]["episode"]["l"] == max_steps
            assert infos[i]["episode"]["r"] == pytest.approx(returns[i], abs=1e-5)
            returns[i] = 0.0
    assert episodes == 4 * n
    venv.close()


def test_vec_env_methods_behave_as_dummy_vec_env():
    n = 3
    venv = make_vec_env(QUIET, n, seed=2)
    ref = dummy_vec_env(QUIET, n, 2)
    assert venv.render_mode == ref.render_mode == "rgb_array"
    for name in ("render_mode", "observation_space", "action_space", "metadata"):
        assert venv.get_attr(name) == ref.get_attr(name), name
    for name in ("task", "dt", "max_steps", "obs_names", "muscles"):
        assert venv.get_attr(name) == ref.get_attr(name), name
    assert len(venv.get_attr("task", indices=[0, 2])) == 2
    with pytest.raises(AttributeError):
        ref.get_attr("no_such_attribute")
    with pytest.raises(AttributeError):
        venv.get_attr("no_such_attribute")
    for v in (venv, ref):
        v.set_attr("note", "x", indices=[1])
        assert v.get_attr("note", indices=[1]) == ["x"]
    assert venv.env_is_wrapped(Monitor) == ref.env_is_wrapped(Monitor) == [False] * n
    assert venv.seed(7) == ref.seed(7) == [7, 8, 9]
    assert_same(venv.reset(), ref.reset(), "reset after seed")
    assert_same(venv.env_method("params"), ref.env_method("params"), "params")
    a = np.full((n, 2), 0.2, dtype=np.float32)
    assert_same(venv.step(a), ref.step(a), "step")
    # Resetting one env in place continues its stream, as the single env's reset() does.
    assert_same(venv.env_method("reset", indices=[1]), ref.env_method("reset", indices=[1]))
    assert_same(venv.step(a)[0], ref.step(a)[0], "step after env_method reset")
    frames, ref_frames = venv.get_images(), ref.get_images()
    assert_same(frames, ref_frames, "frames")
    assert_same(venv.render(), tile_images(ref_frames), "tiled frame")
    assert_same(venv.env_method("render", indices=[2]), ref.env_method("render", indices=[2]))
    venv.close()
    ref.close()


@pytest.mark.slow
def test_ppo_learns_4096_steps():
    venv = make_vec_env(QUIET, 8, symmetric=True)
    model = PPO("MlpPolicy", venv, n_steps=256, seed=0, verbose=0)
    model.learn(4096)
    assert model.num_timesteps == 4096
    action, _ = model.predict(venv.reset(), deterministic=True)
    assert action.shape == (8, 2) and np.all(np.isfinite(action))


FORK_SCRIPT = textwrap.dedent(
    """
    import multiprocessing as mp
    import warnings

    import gymnasium as gym
    import numpy as np
    import swaygym
    from stable_baselines3.common.vec_env import SubprocVecEnv
    from swaygym._core import Batch

    warnings.simplefilter("ignore", DeprecationWarning)  # Python's fork-with-threads warning

    # A multi-threaded batch steps first, so the rayon pool exists before the fork.
    batch = Batch("QuietStanding", 512, num_threads=2)
    batch.reset(seed=0)
    a = np.full((512, 2), 0.2)
    for _ in range(5):
        batch.step(a)

    # A forked child steps the inherited batch: the pool must be rebuilt, not waited on, and
    # the child's step must equal the parent's (same state, same streams).
    ctx = mp.get_context("fork")
    parent_end, child_end = ctx.Pipe()
    child = ctx.Process(target=lambda: child_end.send(batch.step(a)[0]))
    child.start()
    child_obs = parent_end.recv()
    child.join(30)
    assert child.exitcode == 0, child.exitcode
    assert np.array_equal(child_obs, batch.step(a)[0])

    venv = SubprocVecEnv(
        [lambda: gym.make("swaygym/QuietStanding-v0") for _ in range(2)], start_method="fork"
    )
    venv.seed(3)
    obs = venv.reset()
    for _ in range(20):
        obs, rewards, dones, infos = venv.step(np.full((2, 2), 0.2, dtype=np.float32))
    venv.close()
    single = gym.make("swaygym/QuietStanding-v0")
    ref = single.reset(seed=4)[0]
    for _ in range(20):
        ref = single.step(np.full(2, 0.2, dtype=np.float32))[0]
    assert np.array_equal(obs[1], ref)
    print("fork ok")
    """
)


def test_subproc_vec_env_with_fork_after_a_threaded_batch_does_not_deadlock():
    result = subprocess.run(
        [sys.executable, "-c", FORK_SCRIPT],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert result.returncode == 0, result.stderr[-3000:]
    assert "fork ok" in result.stdout
