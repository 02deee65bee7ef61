"""The expert (swaygym.expert, src/env/expert.rs): SB3's predict convention, reproducibility from
a seed, one expert whatever the observation, and clear errors."""

import gymnasium as gym
import numpy as np
import pytest
from swaygym.benchmark.evaluate import evaluate
from swaygym.controllers import LQRController
from swaygym.expert import SETTINGS, ExpertController

STEPS = 60


def _vec(n: int, **kw):
    return gym.make_vec(
        "swaygym/PushRecovery-v0", num_envs=n, vectorization_mode="vector_entry_point", **kw
    )


def test_predict_follows_sb3_and_the_action_space():
    envs = _vec(3, symmetric=True)
    obs, _ = envs.reset(seed=5)
    expert = ExpertController.for_env(envs)
    actions, plans = expert.predict(obs, state=None, episode_start=np.ones(3, bool))
    assert actions.dtype == np.float32 and actions.shape == (3, 2)
    assert envs.action_space.contains(actions)
    assert plans.shape == (3, SETTINGS["knots"], 2)
    envs.close()


def test_the_same_seed_gives_the_same_episode_and_another_seed_another():
    runs = [
        evaluate(
            ExpertController("PushRecovery"), "PushRecovery", 0.0, range(s, s + 2),
            episode_steps=STEPS, progress=False,
        ).episodes["return"]
        for s in (11, 11, 12)
    ]  # fmt: skip
    np.testing.assert_array_equal(runs[0], runs[1])
    assert not np.array_equal(runs[0], runs[2])


def test_the_expert_ignores_what_the_envs_observe():
    """It reads the true state: its episodes on the state, delayed and sensory observations of
    the same seeds are one and the same (the true θ traces, read from the envs, agree)."""
    theta = []
    for kw in ({}, {"obs_delay": 0.058}, {"observation": "sensory"}):
        envs = _vec(2, **kw)
        obs, _ = envs.reset(seed=3)
        expert, plans, trace = ExpertController.for_env(envs), None, []
        for _ in range(30):
            actions, plans = expert.predict(obs, plans)
            obs, *_ = envs.step(actions)
            trace.append(envs.unwrapped.batch.state()[:, 0].copy())
        theta.append(np.array(trace))
        envs.close()
    np.testing.assert_array_equal(theta[0], theta[1])
    np.testing.assert_array_equal(theta[0], theta[2])


def test_bad_settings_and_an_unbound_expert_are_refused_by_name():
    with pytest.raises(ValueError, match="horizon_s"):
        ExpertController("QuietStanding", horizon_s=1.0)
    envs = _vec(2)
    obs, _ = envs.reset(seed=0)
    with pytest.raises(ValueError, match="elites = 40"):
        ExpertController.for_env(envs, elites=40).predict(obs)
    with pytest.raises(RuntimeError, match="not bound"):
        ExpertController("PushRecovery").predict(obs)
    with pytest.raises(ValueError, match="the bound batch has 2 envs"):
        ExpertController.for_env(envs).predict(obs[:1])
    envs.close()


def test_it_plans_on_each_subject_with_that_subjects_own_lqr():
    """On a randomised batch each env's feedback is LQR designed on its own subject (the
    package's LQRController.for_task with that subject's parameters is the reference)."""
    envs = gym.make_vec(
        "swaygym/QuietStanding-v0", num_envs=2, vectorization_mode="vector_entry_point",
        randomize=True,
    )  # fmt: skip
    obs, _ = envs.reset(seed=4)
    expert = ExpertController.for_env(envs)
    expert.predict(obs)
    batch = envs.unwrapped.batch
    for i in range(2):
        p = batch.params(i)
        kw = {k: v for k, v in p.items() if k not in ("reference_state", "reference_excitation",
              "obs_delay", "disturbance_std", "force_length")}  # fmt: skip
        own = LQRController.for_task("QuietStanding", params=kw)
        np.testing.assert_allclose(expert._law[2][i], own.k, rtol=1e-12)
        np.testing.assert_allclose(expert._law[0][i], p["reference_state"], atol=1e-9)
    assert not np.allclose(expert._law[2][0], expert._law[2][1])
    envs.close()
