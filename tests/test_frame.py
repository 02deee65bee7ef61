"""The agents' reference frame (``swaygym.frame``): the env option and the three wrappers.

The expected values are computed here by hand from the frame's definition (swaygym.frame's docs, the
``swaygym.frame`` docs): z = clip((o − o_ref) / s, ±30), with o_ref each env's own
``Batch.reference_state()`` (θ_ref for ``theta_target``) and s = 0.5°, 2°/s, 0.5 mm, 0.05
written out below; and u = clip(u_ref + clip(b, ±1), 0, 1) from ``Batch.reference_excitation()``,
applied to the raw env stepped side by side, which is the reference trajectory. Gymnasium's and
SB3's env checkers check the API; a saved PPO agent runs from a plain install of the package.
"""

import json
import math
import os
import pickle
import subprocess
import sys
import textwrap
import warnings
from collections import Counter
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
import swaygym
import swaygym.sb3
from conftest_env import ACT_DIM, ENV_IDS, OBS_DIM, TASKS
from gymnasium.utils.env_checker import check_env
from gymnasium.vector import AutoresetMode
from stable_baselines3.common.env_checker import check_env as sb3_check_env
from stable_baselines3.common.vec_env import VecMonitor, VecNormalize
from swaygym.frame import ReferenceFrameVectorWrapper, ReferenceFrameWrapper
from swaygym.sb3 import ReferenceFrameVecEnv, SwayVecEnv

ID_OF = dict(zip(TASKS, ENV_IDS, strict=True))
DEG = math.pi / 180.0
#: The documented scales (swaygym.frame): 0.5°, 2°/s, 0.5 mm, 0.05 activation; the target as θ.
SCALE = {
    "theta": 0.5 * DEG,
    "omega": 2.0 * DEG,
    "l_mg": 5e-4,
    "l_sol": 5e-4,
    "a_mg": 0.05,
    "a_sol": 0.05,
    "theta_target": 0.5 * DEG,
}
CLIP = 30.0
#: Subjects redrawn at every reset, short episodes: several autoresets with new references.
RANDOM = {"randomize": True, "max_steps": 15}


def expected_z(obs, names, ref_state):
    """clip((o − o_ref) / s, ±30): o_ref is the reference state's component of each name (the
    observation lists the state in order, then the target, measured from θ_ref)."""
    columns = [0 if n == "theta_target" else j for j, n in enumerate(names)]
    o_ref = np.asarray(ref_state, dtype=np.float64)[..., columns]
    s = np.array([SCALE[n] for n in names])
    return np.clip((np.asarray(obs, dtype=np.float64) - o_ref) / s, -CLIP, CLIP)


def excitation(b, u_ref):
    """u = clip(u_ref + clip(b, ±1), 0, 1), float32 as the env's action space."""
    return np.clip(u_ref + np.clip(b, -1.0, 1.0), 0.0, 1.0).astype(np.float32)


def assert_z(z, expected, where=""):
    assert z.dtype == np.float32, where
    np.testing.assert_allclose(z, expected, rtol=1e-6, atol=2e-5, err_msg=where)


def offsets(rng, task, n):
    """Random offsets, some beyond ±1 (clipped); PushRecovery's pull towards zero excitation,
    so its envs fall forward (termination) as well as truncate."""
    b = rng.uniform(-1.3, 1.3, size=(n, ACT_DIM[task]))
    if task == "PushRecovery":
        b -= 0.5
    return b.astype(np.float32)


def assert_equal_steps(a, b, where=""):
    """Two reset or step results equal bit for bit (infos key by key)."""
    assert type(a) is type(b) and len(a) == len(b), where
    for k, (x, y) in enumerate(zip(a, b, strict=True)):
        if isinstance(x, dict):
            assert sorted(x) == sorted(y), (where, k)
            for key in x:
                assert_equal_steps((x[key],), (y[key],), f"{where}[{k}].{key}")
        elif isinstance(x, np.ndarray) and x.dtype == object:
            for p, q in zip(x, y, strict=True):
                assert (p is None) == (q is None), where
                if p is not None:
                    np.testing.assert_array_equal(p, q, err_msg=where)
        else:
            assert np.asarray(x).dtype == np.asarray(y).dtype, (where, k)
            np.testing.assert_array_equal(x, y, err_msg=f"{where}[{k}]")


# --- spaces and checkers -----------------------------------------------------------------------


@pytest.mark.parametrize("task", TASKS)
def test_spaces_are_the_clipped_frame_and_the_offset_box(task):
    d, m = OBS_DIM[task], ACT_DIM[task]
    obs_box = gym.spaces.Box(-30.0, 30.0, shape=(d,), dtype=np.float32)
    act_box = gym.spaces.Box(-1.0, 1.0, shape=(m,), dtype=np.float32)
    singles = [
        gym.make(ID_OF[task], reference_frame=True),
        ReferenceFrameWrapper(gym.make(ID_OF[task])),
        swaygym.sb3.make_vec_env(ID_OF[task], 3, reference_frame=True),
        ReferenceFrameVecEnv(VecMonitor(swaygym.sb3.make_vec_env(ID_OF[task], 3))),
    ]
    for env in singles:
        assert env.observation_space == obs_box, env
        assert env.action_space == act_box, env
    for envs in (
        gym.make_vec(ID_OF[task], 3, reference_frame=True),
        gym.make_vec(ID_OF[task], 3, vectorization_mode="sync", reference_frame=True),
        ReferenceFrameVectorWrapper(gym.make_vec(ID_OF[task], 3)),
    ):
        assert envs.single_observation_space == obs_box, envs
        assert envs.single_action_space == act_box, envs
        assert envs.observation_space == gym.spaces.Box(-30.0, 30.0, (3, d), np.float32)
        assert envs.action_space == gym.spaces.Box(-1.0, 1.0, (3, m), np.float32)


@pytest.mark.parametrize("task", TASKS)
def test_gymnasium_and_sb3_checkers_pass_on_the_option_and_the_wrapper(task):
    option = gym.make(ID_OF[task], reference_frame=True, randomize=True)
    check_env(option.unwrapped)  # warnings are errors in this suite
    sb3_check_env(option, warn=True)
    wrapped = ReferenceFrameWrapper(gym.make(ID_OF[task], randomize=True))
    with warnings.catch_warnings():  # the one warning check_env gives any wrapper
        warnings.filterwarnings("ignore", message=".*different from the unwrapped version")
        check_env(wrapped)
    sb3_check_env(wrapped, warn=True)


# --- the formulas ------------------------------------------------------------------------------


def test_reference_is_the_origin_and_a_zero_offset_applies_the_reference_excitation():
    # QuietStanding's reference: the equilibrium with a_MG = 0.13 (src/task.rs, thesis §7.2),
    # whose excitation is its activation.
    for symmetric in (False, True):
        env = gym.make(ID_OF["QuietStanding"], reference_frame=True, symmetric=symmetric)
        env.reset(seed=0)
        batch = env.unwrapped.batch
        u_ref = batch.reference_excitation()[0]
        assert u_ref[0] == pytest.approx(0.13, abs=1e-12)
        frame = env.unwrapped.reference_frame
        np.testing.assert_array_equal(frame.observation(batch.reference_state()), np.zeros((1, 6)))
        for b, u in (
            ([0.0, 0.0], u_ref),
            ([0.1, -0.1], u_ref + [0.1, -0.1]),
            ([1.0, -1.0], [1.0, 0.0]),
            ([5.0, -5.0], [1.0, 0.0]),  # beyond the box: clipped to ±1, then into [0, 1]
            ([-0.2, 0.9], [0.0, 1.0]),
        ):
            *_, info = env.step(np.array(b, dtype=np.float32))
            np.testing.assert_allclose(info["excitation"], u, atol=1e-7, err_msg=f"b = {b}")


def test_scales_are_half_a_degree_two_degrees_per_second_half_a_millimetre_and_005():
    env = gym.make(ID_OF["ForwardSway"], reference_frame=True)
    frame = env.unwrapped.reference_frame
    ref = env.unwrapped.batch.reference_state()[0]
    one = np.array([0.5 * DEG, 2.0 * DEG, 5e-4, 5e-4, 0.05, 0.05])
    obs = np.concatenate([ref + one, [ref[0] - 0.5 * DEG]])  # the target 0.5° short of θ_ref
    np.testing.assert_allclose(frame.observation(obs), [1, 1, 1, 1, 1, 1, -1], rtol=1e-6)
    assert frame.observation(obs + 1.0).max() == 30.0  # 1 rad, 1 m: clipped


@pytest.mark.parametrize("task", TASKS)
def test_reset_observation_is_the_offset_from_each_envs_own_reference(task):
    raw = gym.make_vec(ID_OF[task], 6, randomize=True)
    option = gym.make_vec(ID_OF[task], 6, randomize=True, reference_frame=True)
    wrapped = ReferenceFrameVectorWrapper(gym.make_vec(ID_OF[task], 6, randomize=True))
    for seed in (3, 11):  # a second reset draws new subjects
        o, _ = raw.reset(seed=seed)
        ref = raw.unwrapped.batch.reference_state()
        assert np.unique(ref[:, 0]).size == 6  # six subjects, six reference angles
        expected = expected_z(o, raw.unwrapped.obs_names, ref)
        for envs in (option, wrapped):
            z, _ = envs.reset(seed=seed)
            assert_z(z, expected, f"{envs} seed {seed}")


# --- episodes, autoresets and terminal observations -------------------------------------------


@pytest.mark.parametrize("mode", [AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP])
@pytest.mark.parametrize("task", TASKS)
def test_vector_frame_follows_the_raw_env_through_autoresets(task, mode):
    n, steps = 4, 40
    raw = gym.make_vec(ID_OF[task], n, autoreset_mode=mode, **RANDOM)
    option = gym.make_vec(ID_OF[task], n, autoreset_mode=mode, reference_frame=True, **RANDOM)
    wrapped = ReferenceFrameVectorWrapper(
        gym.make_vec(ID_OF[task], n, autoreset_mode=mode, **RANDOM)
    )
    batch, names = raw.unwrapped.batch, raw.unwrapped.obs_names
    o, _ = raw.reset(seed=5)
    z = expected_z(o, names, batch.reference_state())
    for envs in (option, wrapped):
        assert_z(envs.reset(seed=5)[0], z)
    rng = np.random.default_rng(0)
    ended, new_subjects = 0, 0
    for k in range(steps):
        b = offsets(rng, task, n)
        before = batch.reference_state()
        o, r, term, trunc, info = raw.step(excitation(b, batch.reference_excitation()))
        after = batch.reference_state()
        new_subjects += int(np.any(before != after, axis=1).sum())
        ended += int((term | trunc).sum())
        out = [envs.step(b) for envs in (option, wrapped)]
        assert_equal_steps(out[0], out[1], f"option vs wrapper, step {k}")
        zk, rk, tk, uk, ik = out[0]
        assert_z(zk, expected_z(o, names, after), f"step {k}")
        np.testing.assert_array_equal(rk, r)
        np.testing.assert_array_equal(tk, term)
        np.testing.assert_array_equal(uk, trunc)
        if "final_obs" in info:  # the last observation, in the frame of the episode it ends
            for i in np.flatnonzero(info["_final_obs"]):
                want = expected_z(info["final_obs"][i], names, before[i])
                assert_z(ik["final_obs"][i], want, f"final_obs {i} step {k}")
        else:
            assert "final_obs" not in ik
    assert ended >= n and new_subjects >= n  # every env ended and reset with a new subject


@pytest.mark.parametrize("task", TASKS)
def test_sb3_frame_follows_the_raw_vec_env_with_terminal_observations(task):
    n = 4
    raw = swaygym.sb3.make_vec_env(ID_OF[task], n, seed=2, **RANDOM)
    option = swaygym.sb3.make_vec_env(ID_OF[task], n, seed=2, reference_frame=True, **RANDOM)
    wrapped = ReferenceFrameVecEnv(
        VecMonitor(swaygym.sb3.make_vec_env(ID_OF[task], n, seed=2, **RANDOM))
    )
    batch, names = raw.batch, raw.batch.obs_names
    z = expected_z(raw.reset(), names, batch.reference_state())
    assert_z(option.reset(), z)
    assert_z(wrapped.reset(), z)
    rng = np.random.default_rng(1)
    terminal = 0
    for k in range(40):
        b = offsets(rng, task, n)
        before = batch.reference_state()
        o, r, dones, infos = raw.step(excitation(b, batch.reference_excitation()))
        after = batch.reference_state()
        (zo, ro, do, io), (zw, rw, dw, iw) = option.step(b), wrapped.step(b)
        np.testing.assert_array_equal(zo, zw)
        np.testing.assert_array_equal(ro, rw)
        np.testing.assert_array_equal(do, dw)
        assert_z(zo, expected_z(o, names, after), f"step {k}")
        np.testing.assert_array_equal(ro, r)
        np.testing.assert_array_equal(do, dones)
        for i in np.flatnonzero(dones):
            want = expected_z(infos[i]["terminal_observation"], names, before[i])
            assert_z(io[i]["terminal_observation"], want, f"terminal {i} step {k}")
            np.testing.assert_array_equal(
                io[i]["terminal_observation"], iw[i]["terminal_observation"]
            )
            assert "episode" in iw[i]  # VecMonitor under the wrapper saw the episode end
            terminal += 1
    assert terminal >= n


def test_sb3_env_method_reset_returns_the_frames_observation_of_the_new_subject():
    raw = swaygym.sb3.make_vec_env(ID_OF["ForwardSway"], 3, seed=0, randomize=True)
    option = swaygym.sb3.make_vec_env(
        ID_OF["ForwardSway"], 3, seed=0, randomize=True, reference_frame=True
    )
    raw.reset()
    option.reset()
    ((o, _),) = raw.env_method("reset", indices=[1], seed=7)
    ((z, _),) = option.env_method("reset", indices=[1], seed=7)
    assert_z(z, expected_z(o, raw.batch.obs_names, raw.batch.reference_state()[1]))
    zs, *_ = option.step(np.zeros((3, 2), dtype=np.float32))  # env 1 steps in its new frame
    os_, *_ = raw.step(excitation(np.zeros((3, 2)), raw.batch.reference_excitation()))
    assert_z(zs, expected_z(os_, raw.batch.obs_names, raw.batch.reference_state()))


@pytest.mark.parametrize("task", TASKS)
def test_single_env_option_wrapper_and_sync_vector_env_agree_with_the_raw_env(task):
    raw = gym.make(ID_OF[task], **RANDOM)
    option = gym.make(ID_OF[task], reference_frame=True, **RANDOM)
    wrapped = ReferenceFrameWrapper(gym.make(ID_OF[task], **RANDOM))
    sync = gym.make_vec(ID_OF[task], 1, vectorization_mode="sync", reference_frame=True, **RANDOM)
    batch, names = raw.unwrapped.batch, raw.unwrapped.obs_names
    rng = np.random.default_rng(2)
    for episode in range(3):
        seed = 20 + episode
        o, _ = raw.reset(seed=seed)
        z = expected_z(o, names, batch.reference_state()[0])
        for env in (option, wrapped):
            assert_z(env.reset(seed=seed)[0], z, f"{env} episode {episode}")
        assert_z(sync.reset(seed=seed)[0][0], z)
        done = False
        while not done:
            b = offsets(rng, task, 1)[0]
            o, r, term, trunc, _ = raw.step(excitation(b, batch.reference_excitation()[0]))
            out = [env.step(b) for env in (option, wrapped)]
            assert_equal_steps(out[0], out[1], "option vs wrapper")
            zs, rs, *_ = sync.step(b[None])
            assert_z(out[0][0], expected_z(o, names, batch.reference_state()[0]))
            np.testing.assert_array_equal(zs[0], out[0][0])
            assert out[0][1] == r and rs[0] == r and out[0][2] == term and out[0][3] == trunc
            done = term or trunc


def test_pickling_and_the_spec_keep_the_option():
    env = gym.make(ID_OF["ForwardSway"], reference_frame=True, randomize=True)
    assert env.spec.kwargs["reference_frame"] is True
    for base in (
        env.unwrapped,
        gym.make_vec(ID_OF["ForwardSway"], 3, reference_frame=True, randomize=True).unwrapped,
        swaygym.sb3.make_vec_env(ID_OF["ForwardSway"], 3, reference_frame=True, randomize=True),
    ):
        assert base.init_kwargs["reference_frame"] is True
        copy = pickle.loads(pickle.dumps(base))
        assert copy.init_kwargs == base.init_kwargs and copy.reference_frame is not None
        if isinstance(base, SwayVecEnv):
            base.seed(4)
            copy.seed(4)
            first, again = base.reset(), copy.reset()
        else:
            first, again = base.reset(seed=4)[0], copy.reset(seed=4)[0]
        np.testing.assert_array_equal(first, again)
        assert np.abs(first).max() <= 30.0 and first.dtype == np.float32


# --- bad input ---------------------------------------------------------------------------------


def test_wrappers_refuse_what_they_cannot_frame():
    with pytest.raises(ValueError, match="already in the reference frame"):
        ReferenceFrameWrapper(gym.make(ID_OF["QuietStanding"], reference_frame=True))
    with pytest.raises(ValueError, match="already in the reference frame"):
        ReferenceFrameVecEnv(
            swaygym.sb3.make_vec_env(ID_OF["QuietStanding"], 2, reference_frame=True)
        )
    with pytest.raises(TypeError, match="swaygym env"):
        ReferenceFrameWrapper(gym.make("CartPole-v1"))
    with pytest.raises(TypeError, match="reference_frame=True"):
        ReferenceFrameVectorWrapper(
            gym.make_vec(ID_OF["QuietStanding"], 2, vectorization_mode="sync")
        )
    with pytest.raises(ValueError, match="inside VecNormalize"):
        ReferenceFrameVecEnv(VecNormalize(swaygym.sb3.make_vec_env(ID_OF["QuietStanding"], 2)))
    with pytest.raises(ValueError, match="inside NormalizeObservation"):
        ReferenceFrameWrapper(gym.wrappers.NormalizeObservation(gym.make(ID_OF["QuietStanding"])))
    with pytest.raises(ValueError, match="own observations"):  # an obs-changing wrapper below
        ReferenceFrameWrapper(ReferenceFrameWrapper(gym.make(ID_OF["QuietStanding"])))


def test_bad_actions_raise_naming_the_value_and_the_env_stays_usable():
    env = gym.make(ID_OF["QuietStanding"], reference_frame=True).unwrapped
    envs = gym.make_vec(ID_OF["QuietStanding"], 3, reference_frame=True).unwrapped
    env.reset(seed=0)
    envs.reset(seed=0)
    with pytest.raises(ValueError, match=r"\(3,\)"):
        env.step(np.zeros(3, dtype=np.float32))
    with pytest.raises(ValueError, match=r"action has shape \(3, 3\)"):
        envs.step(np.zeros((3, 3), dtype=np.float32))
    with pytest.raises(ValueError, match=r"action has shape \(2, 2\)"):
        envs.step(np.zeros((2, 2), dtype=np.float32))
    with pytest.raises(ValueError, match="NaN|nan|finite"):
        envs.step(np.array([[0.0, 0.0], [np.nan, 0.0], [0.0, 0.0]], dtype=np.float32))
    z, *_ = env.step(np.zeros(2, dtype=np.float32))
    zs, *_ = envs.step(np.zeros((3, 2), dtype=np.float32))
    assert np.all(np.isfinite(z)) and np.all(np.isfinite(zs))


# --- the evaluation harness -----------------------------------------------------------------


class _Counting:
    """A proxy of ``obj`` that counts the calls of its methods."""

    def __init__(self, obj):
        self._obj, self.calls = obj, Counter()

    def __getattr__(self, name):
        value = getattr(self._obj, name)
        if not callable(value):
            return value

        def counted(*args, **kwargs):
            self.calls[name] += 1
            return value(*args, **kwargs)

        return counted


def test_rollout_reads_every_envs_state_in_one_call_per_step():
    from baselines.evaluate import _run

    ctrl = swaygym.LQRController.for_task("QuietStanding")
    seeds, steps = [0, 1, 2], 30
    envs = gym.make_vec(
        ID_OF["QuietStanding"],
        3,
        max_steps=steps,
        num_threads=1,
        autoreset_mode=AutoresetMode.DISABLED,
    )
    proxy = _Counting(envs)
    proxy.batch = _Counting(envs.unwrapped.batch)
    ro = _run(ctrl, proxy, "QuietStanding", seeds, steps)
    assert proxy.batch.calls["render_state"] == 0
    assert proxy.batch.calls["state"] == steps
    # the same episodes read one env at a time through render_state
    ref = gym.make_vec(
        ID_OF["QuietStanding"],
        3,
        max_steps=steps,
        num_threads=1,
        autoreset_mode=AutoresetMode.DISABLED,
    )
    obs, _ = ref.reset(seed=0)
    for k in range(steps):
        obs, *_ = ref.step(ctrl.predict(obs, deterministic=True)[0])
        for i in range(3):
            state = ref.unwrapped.batch.render_state(i)
            assert ro.theta[i, k] == state["theta"] and ro.omega[i, k] == state["omega"]
            np.testing.assert_array_equal(ro.activation[i, k], state["a"])


# --- a saved agent from a plain install ---------------------------------------------------------

PLAIN_INSTALL = textwrap.dedent(
    """
    import json
    import sys

    import numpy as np

    try:
        import baselines  # noqa: F401
    except ModuleNotFoundError:
        pass
    else:
        raise SystemExit("baselines is importable: this is not a plain install")

    import gymnasium as gym
    import swaygym
    from stable_baselines3 import PPO
    from swaygym.frame import load_sb3

    model_path, steps, envs_dir, out = sys.argv[1], int(sys.argv[2]), sys.argv[3], sys.argv[4]
    assert swaygym.__file__.startswith(envs_dir), swaygym.__file__
    run = json.load(open(model_path.replace("model.zip", "run.json")))

    def episode(model, env):
        z, _ = env.reset(seed=0)
        rewards, excitations, done = [], [], False
        while not done:
            b, _ = model.predict(z, deterministic=True)
            assert env.action_space.contains(b) and np.all(np.isfinite(b)), b
            z, r, term, trunc, info = env.step(b)
            assert env.observation_space.contains(z), z
            rewards.append(r)
            excitations.append(info["excitation"].tolist())
            done = term or trunc
        return rewards, excitations

    agent = load_sb3(model_path)
    by_loader = episode(agent, agent.make(max_steps=steps))
    # the documented alternative: PPO.load and the env option
    model = PPO.load(model_path, device="cpu")
    env = gym.make(run["env_id"], reference_frame=True, symmetric=True,
                   obs_delay=run["obs_delay"], max_steps=steps)
    assert by_loader == episode(model, env)
    json.dump({"reward": by_loader[0], "excitation": by_loader[1]}, open(out, "w"))
    """
)


def test_a_saved_ppo_agent_runs_from_a_plain_install_as_the_harness_runs_it(tmp_path):
    from baselines.evaluate import rollout
    from baselines.train import load, train

    steps = 200
    path = train(
        "ppo",
        "QuietStanding",
        2048,
        seed=1,
        out=tmp_path / "runs",
        n_envs=2,
        progress=False,
        obs_delay=0.02,
    )
    envs_dir = str(Path(swaygym.__file__).resolve().parents[1])
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"} | {"PYTHONPATH": envs_dir}
    proc = subprocess.run(
        [sys.executable, "-c", PLAIN_INSTALL, str(path), str(steps), envs_dir, "episode.json"],
        cwd=tmp_path,
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert proc.returncode == 0, proc.stderr[-4000:]
    plain = json.loads((tmp_path / "episode.json").read_text())
    ro = rollout(
        load(path), "QuietStanding", [0], episode_steps=steps, obs_delay=0.02, symmetric=True
    )
    n = int(ro.length[0])
    assert len(plain["reward"]) == n > 1
    np.testing.assert_array_equal(plain["reward"], ro.reward[0, :n])
    np.testing.assert_array_equal(plain["excitation"], ro.excitation[0, :n])
