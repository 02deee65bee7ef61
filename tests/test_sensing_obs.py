"""The sensory observation model (``observation="sensory"``, ``src/env/sensing.rs``).

The observed channels are read against independent values: the true state
(``Batch.state()``), ``info``'s tendon force and excitation, and a run of the same seed with
every delay 0; the fibre velocity is held to a central difference of the true fibre length.
"""

from __future__ import annotations

from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
import swaygym  # noqa: F401  (registers the ids)
from gymnasium.utils.env_checker import check_env
from stable_baselines3.common.env_checker import check_env as sb3_check_env
from swaygym.options import FACTS, REGISTERED_IDS, quiet_versions
from swaygym.sb3 import SwayVecEnv
from swaygym.vector import SwayVectorEnv

ID = "swaygym/QuietStanding-v0"
DT = 0.01
#: Delays (s) of the lag test: whole and fractional numbers of 10 ms control steps.
DELAYS = {
    "theta": 0.1,
    "omega": 0.035,
    "l_mg": 0.04,
    "l_sol": 0.0,
    "v_mg": 0.025,
    "v_sol": 0.04,
    "f_mg": 0.04,
    "f_sol": 0.015,
    "u_mg": 0.0,
    "u_sol": 0.02,
}


def noiseless(delays: dict[str, float]) -> dict[str, dict[str, float]]:
    return {name: {"delay": d, "noise": 0.0} for name, d in delays.items()}


def make(env_id: str = ID, **kwargs):
    with quiet_versions():
        return gym.make(env_id, observation="sensory", **kwargs)


def rollout(env, steps: int, seed: int = 3):
    """Observations, true states, tendon forces and excitations of ``steps`` steps about the
    reference excitation, row 0 the reset."""
    obs, info = env.reset(seed=seed)
    batch = env.unwrapped.batch
    u_ref = np.asarray(batch.reference_excitation()[0])
    rows = [(obs, batch.state()[0].copy(), info["tendon_force"], info["excitation"])]
    for k in range(steps):
        a = np.clip(u_ref + 0.05 * np.sin(0.3 * k + np.arange(u_ref.size)), 0.0, 1.0)
        obs, _, terminated, truncated, info = env.step(a.astype(np.float32))
        rows.append((obs, batch.state()[0].copy(), info["tendon_force"], info["excitation"]))
        if terminated or truncated:
            break
    return [np.array(c, dtype=np.float64) for c in zip(*rows, strict=True)]


def lagged(signal: np.ndarray, delay: float) -> np.ndarray:
    """signal (rows: steps from the reset) seen ``delay`` s late, interpolated between steps,
    the value at the reset before it."""
    s = delay / DT
    whole, frac = int(np.floor(s + 1e-9)), s - np.floor(s + 1e-9)
    k = np.arange(len(signal))
    newer = signal[np.maximum(k - whole, 0)]
    older = signal[np.maximum(k - whole - 1, 0)]
    return (1.0 - frac) * newer + frac * older


@pytest.mark.parametrize("env_id", list(REGISTERED_IDS))
def test_env_checkers_pass_on_the_sensory_model(env_id):
    env = make(env_id)
    check_env(env.unwrapped)  # warnings are errors in this suite
    env.close()
    env = make(env_id, symmetric=True)
    sb3_check_env(env, warn=True)
    env.close()


def test_names_and_spaces_come_from_the_core():
    env = make()
    names = env.unwrapped.obs_names
    assert names == [s["name"] for s in FACTS["QuietStanding"]["sensors"]]
    assert names == [
        *["theta", "omega"],
        *["l_mg", "l_sol", "v_mg", "v_sol", "f_mg", "f_sol", "u_mg", "u_sol"],
    ]
    assert not any(n.startswith("a_") for n in names)  # activation is not observed
    assert env.observation_space.shape == (10,)
    forward = make("swaygym/ForwardSway-v0")
    assert forward.unwrapped.obs_names[-1] == "theta_target"
    env.close()
    forward.close()


def test_channels_lag_the_true_signals_by_their_delays():
    steps = 60
    env = make(sensors=noiseless(DELAYS))
    obs, state, force, excitation = rollout(env, steps)
    env.close()
    assert len(obs) == steps + 1
    names = env.unwrapped.obs_names
    true = {
        "theta": state[:, 0],
        "omega": state[:, 1],
        "l_mg": state[:, 2],
        "l_sol": state[:, 3],
        "f_mg": force[:, 0],
        "f_sol": force[:, 1],
        "u_mg": excitation[:, 0],
        "u_sol": excitation[:, 1],
    }
    for name, signal in true.items():
        expected = lagged(signal, DELAYS[name])
        got = obs[:, names.index(name)]
        # float32 observations: a few ulps of the signal's magnitude
        np.testing.assert_allclose(got, expected, rtol=1e-6, atol=1e-9, err_msg=name)
    # The fibre velocity, against the same seed's undelayed run...
    env0 = make(sensors=noiseless(dict.fromkeys(DELAYS, 0.0)))
    obs0, state0, *_ = rollout(env0, steps)
    env0.close()
    np.testing.assert_array_equal(state0, state)  # the observation model never acts on the body
    for name in ("v_mg", "v_sol"):
        expected = lagged(obs0[:, names.index(name)], DELAYS[name])
        np.testing.assert_allclose(obs[:, names.index(name)], expected, rtol=1e-6, atol=1e-9)
    # ... whose undelayed velocity is the rate of the true fibre length (central differences,
    # O(dt²): within 10% of the velocity's range over the run).
    for name, col in (("v_mg", 2), ("v_sol", 3)):
        v = obs0[1:-1, names.index(name)]
        fd = (state0[2:, col] - state0[:-2, col]) / (2 * DT)
        assert np.abs(v - fd).max() <= 0.1 * np.ptp(fd) + 1e-6, name


def test_noise_has_the_requested_std():
    # 40 episodes of 60 steps (2440 draws), noise 1 mm on l_mg and 20 N on f_sol; the noise is
    # the difference from the same seeds' noiseless run. The sample std of n Gaussian draws has a
    # relative standard error 1/sqrt(2n) = 1.4%; 6% is over 4 standard errors.
    sensors = {"l_mg": {"noise": 1e-3, "delay": 0.0}, "f_sol": {"noise": 20.0, "delay": 0.0}}
    env = make(sensors=sensors)
    quiet = make(sensors={k: {"noise": 0.0, "delay": 0.0} for k in sensors})
    names = env.unwrapped.obs_names
    runs = [(rollout(env, 60, seed)[0], rollout(quiet, 60, seed)[0]) for seed in range(40)]
    for name, std in (("l_mg", 1e-3), ("f_sol", 20.0)):
        j = names.index(name)
        e = np.concatenate([o[:, j] - o0[:, j] for o, o0 in runs])
        assert len(e) == 40 * 61
        assert abs(e.mean()) < 4 * std / np.sqrt(len(e)), name
        assert abs(e.std() / std - 1.0) < 0.06, (name, e.std())
    env.close()
    quiet.close()


def test_dropped_channels_lose_their_names():
    env = make(sensors={"u_mg": None, "u_sol": None, "theta": None})
    names = env.unwrapped.obs_names
    assert "u_mg" not in names and "theta" not in names and "omega" in names
    assert env.observation_space.shape == (len(names),) == (7,)
    env.close()


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"sensors": {"a_mg": None}}, '"a_mg" is not a channel'),
        ({"sensors": {"l_mg": {"delay": -0.01}}}, "delay = -0.01"),
        ({"sensors": {"l_mg": {"delay": float("nan")}}}, "delay = NaN"),
        ({"sensors": {"l_mg": {"delay": 0.75}}}, r"delay = 0.75 must be finite and in \[0, 0.5\]"),
        ({"sensors": {"f_sol": {"noise": -1.0}}}, "noise = -1"),
        ({"sensors": {"f_sol": {"std": 1.0}}}, 'key "std"'),
        ({"obs_delay": 0.058}, "obs_delay = 0.058"),
    ],
)
def test_bad_settings_are_refused_by_name(kwargs, match):
    with pytest.raises(ValueError, match=match):
        make(**kwargs)


def test_unknown_model_and_sensors_with_the_state_model_are_refused():
    with pytest.raises(ValueError, match="observation = 'vision'"):
        gym.make(ID, observation="vision")
    with pytest.raises(ValueError, match='sensors apply to observation="sensory"'):
        gym.make(ID, sensors={"theta": None})


def test_same_seed_same_observations_different_seed_different():
    a, b = make(), make()
    obs_a, *_ = rollout(a, 30, seed=5)
    obs_b, *_ = rollout(b, 30, seed=5)
    np.testing.assert_array_equal(obs_a, obs_b)
    obs_c, *_ = rollout(a, 30, seed=6)
    assert not np.array_equal(obs_a, obs_c)
    a.close()
    b.close()


def test_vector_envs_observe_what_the_single_env_does():
    steps = 20
    single = make(sensors={"theta": {"delay": 0.03}})
    obs, *_ = rollout(single, steps, seed=7)
    u_ref = np.asarray(single.unwrapped.batch.reference_excitation()[0])
    kw = {"observation": "sensory", "sensors": {"theta": {"delay": 0.03}}}
    for venv in (
        SwayVectorEnv(2, "QuietStanding", num_threads=1, **kw),
        SwayVecEnv(2, "QuietStanding", num_threads=1, **kw),
    ):
        assert venv.batch.obs_names == single.unwrapped.obs_names
        gymnasium_api = isinstance(venv, SwayVectorEnv)
        if gymnasium_api:
            first, _ = venv.reset(seed=7)
        else:
            venv.seed(7)
            first = venv.reset()
        seen = [first[0]]
        for k in range(steps):
            a = np.clip(u_ref + 0.05 * np.sin(0.3 * k + np.arange(u_ref.size)), 0.0, 1.0)
            out = venv.step(np.tile(a.astype(np.float32), (2, 1)))
            seen.append(out[0][0])
        np.testing.assert_array_equal(np.array(seen, dtype=np.float64), obs)
        venv.close()
    single.close()


def test_docs_table_is_the_cores():
    text = (Path(__file__).parents[1] / "docs" / "environments.md").read_text()
    section = text[text.index("## The sensory observation") :]
    section = section[: section.index("\n## ", 1)]
    rows = [r.split(" | ") for r in section.splitlines() if r.startswith("| ") and "`" in r]
    documented = {}
    for r in rows:
        for name in r[1].replace("`", "").split(", "):
            documented[name] = [float(v) for v in r[2:6]] + [r[6]]
    unit = {"1": "-"}
    core = {
        s["name"]: [s["delay"], s["noise"], s["low"], s["high"], unit.get(s["unit"], s["unit"])]
        for s in FACTS["QuietStanding"]["sensors"]
    }
    assert documented == core
    assert "0.5 s" in section and FACTS["QuietStanding"]["max_sensor_delay"] == 0.5


def test_the_reference_frame_measures_each_channel_from_the_reference():
    # At the reference equilibrium with the reference excitation the frame's observation is 0
    # (the efference copy only once the reference excitation is sent); the origin is θ, θ̇ and
    # l_m of the reference state, v_m = 0 at an equilibrium, the tendon force info reports there,
    # and u_ref.
    sensors = noiseless(dict.fromkeys(DELAYS, 0.0))
    raw = make(sensors=sensors, disturbance_std=0.0)
    framed = make(sensors=sensors, disturbance_std=0.0, reference_frame=True)
    batch = raw.unwrapped.batch
    raw.reset(seed=1)
    names = batch.obs_names
    origin = batch.reference_observation()[0]
    y_ref, u_ref = batch.reference_state()[0], batch.reference_excitation()[0]
    batch._set_state(0, y_ref)
    _, _, _, _, info = raw.step(u_ref.astype(np.float32))
    np.testing.assert_allclose(origin[:4], y_ref[:4], rtol=1e-12)
    np.testing.assert_allclose(origin[4:6], 0.0, atol=1e-9)
    np.testing.assert_allclose(origin[8:10], u_ref, rtol=1e-12)
    assert names[6:8] == ["f_mg", "f_sol"]
    assert framed.observation_space.shape == (10,)
    z, _ = framed.reset(seed=1)
    assert np.all(np.abs(z) <= 30.0)
    # one step from the reference equilibrium with u_ref and no disturbance stays there: info's
    # tendon force is the origin's
    np.testing.assert_allclose(origin[6:8], info["tendon_force"], rtol=1e-6)
    raw.close()
    framed.close()


def test_the_make_vec_call_rllib_makes_builds_the_sensory_batch_in_the_frame():
    # RLlib's EnvRunner calls gym.make_vec(id, n, vectorization_mode=..., **env_config), with
    # swaygym.rllib.rllib_config's env_config {"reference_frame": True, "num_threads": 1} and
    # the further env keywords (ray[rllib] itself is not installed in this Python).
    env_config = {"reference_frame": True, "num_threads": 1, "observation": "sensory"}
    envs = gym.make_vec(ID, 3, vectorization_mode="vector_entry_point", **env_config)
    z, _ = envs.reset(seed=0)
    assert z.shape == (3, 10) and envs.unwrapped.batch.obs_names[-1] == "u_sol"
    z, *_ = envs.step(np.zeros((3, 2), dtype=np.float32))
    assert np.all(np.isfinite(z)) and np.all(np.abs(z) <= 30.0)
    envs.close()
