"""The Gymnasium environments (``swaygym.envs``, ``swaygym.vector``) against Gymnasium itself.

The references are Gymnasium's and Stable-Baselines3's env checkers, Gymnasium's own
``SyncVectorEnv`` over the single envs (an independent implementation of both autoreset modes and
of the info layout), single envs reset by hand, the declared spaces, and the reward formulas of
docs/environments.md.
"""

import pickle

import gymnasium as gym
import numpy as np
import pytest
import swaygym
from conftest_env import ACT_DIM, ENV_IDS, OBS_DIM, TASKS, effort_reward, sway_reward
from gymnasium.utils.env_checker import check_env
from gymnasium.vector import AutoresetMode
from stable_baselines3.common.env_checker import check_env as sb3_check_env
from swaygym._core import Batch

ID_OF = dict(zip(TASKS, ENV_IDS, strict=True))
MODES = [AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP]


def actions_for(task, steps, n, seed):
    """Random excitations; PushRecovery gets zero excitation, so its envs fall forward."""
    if task == "PushRecovery":
        return np.zeros((steps, n, ACT_DIM[task]), dtype=np.float32)
    rng = np.random.default_rng(seed)
    return rng.uniform(0.0, 1.0, size=(steps, n, ACT_DIM[task])).astype(np.float32)


def assert_same(a, b, where=""):
    """Equal values of the same types: dicts key by key, arrays bit for bit (object arrays
    element by element), scalars exactly."""
    if isinstance(a, tuple):
        assert isinstance(b, tuple) and len(a) == len(b), where
        for k, (x, y) in enumerate(zip(a, b, strict=True)):
            assert_same(x, y, f"{where}[{k}]")
    elif isinstance(a, dict):
        assert isinstance(b, dict), where
        assert sorted(a) == sorted(b), (where, set(a) ^ set(b))
        for key in a:
            assert_same(a[key], b[key], f"{where}.{key}")
    elif isinstance(a, np.ndarray) and a.dtype == object:
        assert isinstance(b, np.ndarray) and b.dtype == object and a.shape == b.shape, where
        for x, y in zip(a, b, strict=True):
            assert_same(x, y, where)
    elif a is None:
        assert b is None, where
    else:
        a, b = np.asarray(a), np.asarray(b)
        assert a.dtype == b.dtype and a.shape == b.shape, (where, a.dtype, b.dtype)
        np.testing.assert_array_equal(a, b, err_msg=where)


# --- registration and the checkers --------------------------------------------------------------


@pytest.mark.parametrize("task", TASKS)
def test_ids_are_registered_with_both_entry_points(task):
    spec = gym.spec(ID_OF[task])
    assert spec.entry_point == "swaygym.envs:SwayEnv"
    assert spec.vector_entry_point == "swaygym.vector:vector_entry_point"
    assert spec.max_episode_steps is None  # the batch truncates by itself
    env = gym.make(ID_OF[task])
    assert isinstance(env.unwrapped, swaygym.SwayEnv) and env.unwrapped.task == task
    assert env.observation_space.shape == (OBS_DIM[task],)
    assert env.action_space.shape == (ACT_DIM[task],)
    envs = gym.make_vec(ID_OF[task], num_envs=3, vectorization_mode="vector_entry_point")
    assert isinstance(envs.unwrapped, swaygym.SwayVectorEnv)
    assert envs.observation_space.shape == (3, OBS_DIM[task])
    assert envs.metadata["autoreset_mode"] is AutoresetMode.NEXT_STEP
    envs.close()
    env.close()


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_gymnasium_env_checker_passes_without_warnings(env_id):
    env = gym.make(env_id).unwrapped
    check_env(env)  # warnings are errors in this suite
    env.close()


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_sb3_env_checker_passes_with_symmetric_actions(env_id):
    env = gym.make(env_id, symmetric=True)
    sb3_check_env(env, warn=True)
    env.close()


def test_sb3_env_checker_warns_about_the_default_zero_one_actions():
    """Why SB3 users want ``symmetric=True``: SB3 recommends a [-1, 1] action box."""
    env = gym.make("swaygym/QuietStanding-v0")
    with pytest.warns(UserWarning, match="symmetric and normalized Box action space"):
        sb3_check_env(env, warn=True)
    env.close()


@pytest.mark.parametrize("task", TASKS)
def test_single_env_is_slot_zero_of_a_seeded_batch(task):
    env = gym.make(ID_OF[task])
    obs, info = env.reset(seed=123)
    ref_obs, ref_info = Batch(task, 1, num_threads=1).reset(seed=123)
    np.testing.assert_array_equal(obs, ref_obs[0])
    assert env.observation_space.contains(obs)
    for key, value in ref_info.items():
        np.testing.assert_array_equal(info[key], value[0], err_msg=key)
    env.close()


def test_unseeded_first_reset_follows_gymnasium_seeding():
    """Seed None on the first reset draws the batch seed from np_random, so two fresh envs
    differ, and re-seeding reproduces."""
    a = gym.make("swaygym/QuietStanding-v0")
    b = gym.make("swaygym/QuietStanding-v0")
    assert np.any(a.reset()[0] != b.reset()[0])
    np.testing.assert_array_equal(a.reset(seed=4)[0], b.reset(seed=4)[0])


def test_step_before_reset_raises_reset_needed():
    env = gym.make("swaygym/QuietStanding-v0", disable_env_checker=True)
    with pytest.raises(gym.error.ResetNeeded):
        env.unwrapped.step(np.zeros(2, dtype=np.float32))


def test_single_env_rejects_bad_actions_and_stays_usable():
    env = gym.make("swaygym/QuietStanding-v0").unwrapped
    twin = gym.make("swaygym/QuietStanding-v0").unwrapped
    env.reset(seed=1)
    twin.reset(seed=1)
    with pytest.raises(ValueError, match="shape"):
        env.step(np.zeros(3))
    with pytest.raises(ValueError, match=r"env 0: action\[1\] = NaN"):
        env.step(np.array([0.1, np.nan]))
    a = np.array([0.2, 0.2], dtype=np.float32)
    assert_same(env.step(a), twin.step(a))


@pytest.mark.parametrize("task", TASKS)
def test_pickled_env_rebuilds_the_same_env(task):
    env = gym.make(ID_OF[task], max_steps=30, obs_delay=0.02).unwrapped
    clone = pickle.loads(pickle.dumps(env))
    assert clone.max_steps == 30 and clone.task == task
    a = actions_for(task, 20, 1, seed=1)[:, 0]
    assert_same(env.reset(seed=5), clone.reset(seed=5))
    for x in a:
        assert_same(env.step(x), clone.step(x))


# --- the Rust vector env against Gymnasium's SyncVectorEnv and single envs ----------------------


def vector(task, n, mode, **kw):
    return gym.make_vec(
        ID_OF[task], num_envs=n, vectorization_mode="vector_entry_point", autoreset_mode=mode, **kw
    )


@pytest.mark.parametrize("mode", MODES, ids=lambda m: m.value)
@pytest.mark.parametrize("task", ["PushRecovery", "QuietStanding", "QuietStandingSoleus"])
def test_vector_env_equals_gymnasium_sync_vector_env(task, mode):
    """Same observations, rewards, ends and infos (keys, masks, final_obs, final_info)."""
    n, steps = 4, 300
    rust = vector(task, n, mode, max_steps=40)
    sync = gym.make_vec(
        ID_OF[task],
        num_envs=n,
        vectorization_mode="sync",
        vector_kwargs={"autoreset_mode": mode},
        max_steps=40,
    )
    assert rust.metadata["autoreset_mode"] is sync.metadata["autoreset_mode"] is mode
    assert rust.single_observation_space == sync.single_observation_space
    assert rust.single_action_space == sync.single_action_space
    assert_same(rust.reset(seed=50), sync.reset(seed=50), "reset")
    ends = 0
    for k, a in enumerate(actions_for(task, steps, n, seed=2)):
        out_rust, out_sync = rust.step(a), sync.step(a)
        assert_same(out_rust, out_sync, f"step {k}")
        ends += int(np.sum(out_rust[2] | out_rust[3]))
    assert ends >= 2 * n
    rust.close()
    sync.close()


def test_vector_env_disabled_autoreset_with_reset_mask_equals_sync():
    task, n, mode = "PushRecovery", 4, AutoresetMode.DISABLED
    rust = vector(task, n, mode, max_steps=30)
    sync = gym.make_vec(
        ID_OF[task],
        num_envs=n,
        vectorization_mode="sync",
        vector_kwargs={"autoreset_mode": mode},
        max_steps=30,
    )
    assert_same(rust.reset(seed=8), sync.reset(seed=8))
    resets = 0
    for k, a in enumerate(actions_for(task, 150, n, seed=3)):
        out = rust.step(a)
        assert_same(out, sync.step(a), f"step {k}")
        done = out[2] | out[3]
        if done.any():
            resets += 1
            assert_same(
                rust.reset(options={"reset_mask": done}), sync.reset(options={"reset_mask": done})
            )
    assert resets >= 2


@pytest.mark.parametrize("task", ["PushRecovery", "ForwardSway"])
def test_next_step_vector_env_equals_single_envs_reset_on_the_following_step(task):
    n = 5
    vec = vector(task, n, AutoresetMode.NEXT_STEP, max_steps=40)
    singles = [gym.make(ID_OF[task], max_steps=40) for _ in range(n)]
    obs, _ = vec.reset(seed=70)
    for i, env in enumerate(singles):
        np.testing.assert_array_equal(obs[i], env.reset(seed=70 + i)[0])
    done = np.zeros(n, dtype=bool)
    resets = 0
    for a in actions_for(task, 300, n, seed=4):
        obs, rew, term, trunc, info = vec.step(a)
        for i, env in enumerate(singles):
            if done[i]:
                o, inf = env.reset()
                r, te, tr = 0.0, False, False
                resets += 1
            else:
                o, r, te, tr, inf = env.step(a[i])
            np.testing.assert_array_equal(obs[i], o)
            assert (rew[i], term[i], trunc[i]) == (r, te, tr)
            for key, value in inf.items():
                np.testing.assert_array_equal(info[key][i], value, err_msg=key)
        done = term | trunc
    assert resets >= 2 * n


@pytest.mark.parametrize("task", ["PushRecovery", "QuietStandingSoleus"])
def test_same_step_vector_env_equals_single_envs_with_final_obs(task):
    n = 5
    vec = vector(task, n, AutoresetMode.SAME_STEP, max_steps=40)
    singles = [gym.make(ID_OF[task], max_steps=40) for _ in range(n)]
    vec.reset(seed=80)
    for i, env in enumerate(singles):
        env.reset(seed=80 + i)
    ends = 0
    for a in actions_for(task, 300, n, seed=5):
        obs, rew, term, trunc, info = vec.step(a)
        for i, env in enumerate(singles):
            o, r, te, tr, inf = env.step(a[i])
            assert (rew[i], term[i], trunc[i]) == (r, te, tr)
            if te or tr:
                ends += 1
                assert info["_final_obs"][i] and info["_final_info"][i]
                np.testing.assert_array_equal(info["final_obs"][i], o)
                for key, value in inf.items():
                    np.testing.assert_array_equal(info["final_info"][key][i], value, key)
                o, inf = env.reset()
            else:
                assert "final_obs" not in info or not info["_final_obs"][i]
            np.testing.assert_array_equal(obs[i], o)
            for key, value in inf.items():
                np.testing.assert_array_equal(info[key][i], value, err_msg=key)
    assert ends >= 2 * n


def record_vector(envs, acts, seed):
    out = [envs.reset(seed=seed)]
    out += [envs.step(a) for a in acts]
    return out


def head(output, k):
    """The first k envs of a vector env output (arrays and info dicts)."""
    if isinstance(output, tuple):
        return tuple(head(x, k) for x in output)
    if isinstance(output, dict):
        return {key: head(v, k) for key, v in output.items()}
    return output[:k]


@pytest.mark.parametrize("lanes", [False, True], ids=["scalar", "lanes"])
@pytest.mark.parametrize("mode", MODES, ids=lambda m: m.value)
def test_vector_env_is_bit_identical_across_threads_and_batch_sizes(mode, lanes):
    task = "PushRecovery"
    acts = actions_for(task, 300, 64, seed=6)
    acts[:, 32:] = 0.4  # half the envs fall (zero excitation), half stand until truncated
    kw = {"max_steps": 50, "lanes": lanes}
    ref = record_vector(vector(task, 64, mode, num_threads=2, **kw), acts, 9)
    one = record_vector(vector(task, 64, mode, num_threads=1, **kw), acts, 9)
    small = record_vector(vector(task, 8, mode, num_threads=2, **kw), acts[:, :8], 9)
    for k, (r, o, s) in enumerate(zip(ref, one, small, strict=True)):
        assert_same(o, r, f"threads, step {k}")
        if mode is AutoresetMode.SAME_STEP and k > 0:
            # Which envs ended (and so the final_* keys present) depends on the batch.
            r, s = [
                (x[0], x[1], x[2], x[3], {k_: v for k_, v in x[4].items() if "final" not in k_})
                for x in (r, s)
            ]
            f_ref, f_small = ref[k][4], small[k][4]
            if "final_obs" in f_small:
                for i in np.flatnonzero(f_small["_final_obs"]):
                    assert f_ref["_final_obs"][i]
                    np.testing.assert_array_equal(f_small["final_obs"][i], f_ref["final_obs"][i])
                    for key, value in f_small["final_info"].items():
                        np.testing.assert_array_equal(value[i], f_ref["final_info"][key][i], key)
        assert_same(s, head(r, 8), f"size, step {k}")
    ends = sum(int(np.sum(x[2] | x[3])) for x in ref[1:])
    assert ends >= 64


def test_vector_env_different_seeds_differ_and_seed_lists_must_be_consecutive():
    envs = vector("QuietStanding", 6, AutoresetMode.NEXT_STEP)
    a, _ = envs.reset(seed=0)
    b, _ = envs.reset(seed=500)
    assert np.all(np.any(a != b, axis=1))
    c, _ = envs.reset(seed=list(range(500, 506)))
    np.testing.assert_array_equal(b, c)
    with pytest.raises(ValueError, match="consecutive"):
        envs.reset(seed=[1, 5, 2, 3, 4, 6])


def test_vector_env_rejects_nan_actions_naming_the_env():
    envs = vector("QuietStanding", 4, AutoresetMode.NEXT_STEP)
    twin = vector("QuietStanding", 4, AutoresetMode.NEXT_STEP)
    envs.reset(seed=3)
    twin.reset(seed=3)
    a = np.full((4, 2), 0.2, dtype=np.float32)
    bad = a.copy()
    bad[1, 0] = np.nan
    with pytest.raises(ValueError, match=r"env 1: action\[0\] = NaN"):
        envs.step(bad)
    assert_same(envs.step(a), twin.step(a))


# --- reward through the env ----------------------------------------------------------------------


@pytest.mark.parametrize("task", TASKS)
def test_env_reward_is_the_documented_sum(task):
    env = gym.make(ID_OF[task], symmetric=True)
    env.reset(seed=2)
    rng = np.random.default_rng(3)
    for _ in range(60):
        a = rng.uniform(-1.0, 1.0, size=ACT_DIM[task]).astype(np.float32)
        obs, r, term, trunc, info = env.step(a)
        u = np.clip((a.astype(np.float64) + 1.0) / 2.0, 0.0, 1.0)
        np.testing.assert_allclose(info["excitation"], u, rtol=1e-15)
        assert info["reward_upright"] == (0.0 if term else 1.0)
        assert info["reward_sway"] == pytest.approx(
            float(sway_reward(obs[0], info["theta_ref"])), rel=1e-6, abs=1e-8
        )
        assert info["reward_effort"] == pytest.approx(float(effort_reward(u)), rel=1e-12)
        assert r == pytest.approx(
            info["reward_upright"] + info["reward_sway"] + info["reward_effort"], abs=1e-12
        )
        if term or trunc:
            env.reset()


# --- rendering -----------------------------------------------------------------------------------


@pytest.mark.parametrize("task", ["QuietStanding", "QuietStandingSoleus"])
def test_rgb_array_frame_is_uint8_and_follows_theta(task):
    env = gym.make(ID_OF[task], render_mode="rgb_array", disturbance_std=0.0)
    env.reset(seed=0)
    first = env.render()
    assert isinstance(first, np.ndarray) and first.dtype == np.uint8
    assert first.ndim == 3 and first.shape[2] == 3 and min(first.shape[:2]) > 50
    np.testing.assert_array_equal(env.render(), first)  # same state, same frame
    theta0 = env.unwrapped.batch.render_state(0)["theta"]
    for _ in range(200):  # no excitation: the body leans forward, until 3 deg past the start
        _, _, term, _, _ = env.step(np.zeros(ACT_DIM[task], dtype=np.float32))
        theta1 = env.unwrapped.batch.render_state(0)["theta"]
        if term or theta1 > theta0 + np.radians(3.0):
            break
    assert not term and theta1 > theta0 + np.radians(3.0)
    second = env.render()
    assert second.shape == first.shape
    assert np.count_nonzero(np.any(second != first, axis=2)) > 100
    env.close()


def test_render_without_mode_warns_and_returns_none():
    env = gym.make("swaygym/QuietStanding-v0").unwrapped
    env.reset(seed=0)
    with pytest.warns(UserWarning, match="render_mode"):
        assert env.render() is None


def test_vector_env_renders_one_frame_per_env_equal_to_the_single_env():
    envs = vector("PushRecovery", 3, AutoresetMode.NEXT_STEP, render_mode="rgb_array")
    envs.reset(seed=10)
    frames = envs.render()
    assert len(frames) == 3
    single = gym.make("swaygym/PushRecovery-v0", render_mode="rgb_array")
    for i in range(3):
        single.reset(seed=10 + i)
        np.testing.assert_array_equal(frames[i], single.render())
    assert np.any(frames[0] != frames[1])  # different leans
    envs.close()
    single.close()


def test_unseeded_first_masked_reset_draws_from_the_os():
    mask = np.ones(3, dtype=np.bool_)
    a = vector("QuietStanding", 3, AutoresetMode.DISABLED).reset(options={"reset_mask": mask})
    b = vector("QuietStanding", 3, AutoresetMode.DISABLED).reset(options={"reset_mask": mask})
    assert np.any(a[0] != b[0])


def test_reset_options_fix_the_parameters_for_one_episode():
    env = gym.make("swaygym/QuietStanding-v0").unwrapped
    _, info = env.reset(seed=0, options={"params": {"mass": 80.0}})
    p = env.params()
    assert p["mass"] == 80.0
    eq = swaygym.Model("MG+SOL", mass=80.0).equilibrium(0.13)
    np.testing.assert_allclose(p["reference_state"], eq.state, rtol=1e-12, atol=1e-15)
    assert info["theta_ref"] == pytest.approx(eq.state[0], rel=1e-12)
    env.reset()
    assert env.params()["mass"] == 69.0  # Table B.2's default again


@pytest.mark.parametrize("task", TASKS)
def test_task_docstring_is_complete(task):
    # Each class documents its own task in the classic-control sections, the shared ones filled in.
    doc = type(gym.make(f"swaygym/{task}-v0").unwrapped).__doc__
    for section in (
        "## Description",
        "## Action Space",
        "## Observation Space",
        "## Rewards",
        "## Starting State",
        "## Episode End",
        "## Arguments",
        "## Version History",
    ):
        assert section in doc, section
    assert "{EPISODE_END}" not in doc and "{PARAMETERS}" not in doc
    assert "{MG_SOL_SPACES}" not in doc
    assert "1. Termination: θ leaves [−0.035, 0.26] rad" in doc
    assert "| `obs_delay` | float | `0.0` |" in doc
