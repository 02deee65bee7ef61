"""swaygym.benchmark.intermittency: κ against chance, the constant-law loophole, a real law."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
import swaygym
from swaygym.benchmark import intermittency as im


def _loophole_series(seed: int = 0) -> tuple[np.ndarray, ...]:
    """An MG on 90% of the time with off phases of 0.1 s at random times, unrelated to the state:
    2 switches a second, which the old criterion (agreement, duty, rate) calls intermittent."""
    rng = np.random.default_rng(seed)
    n_ep, t, dt = 4, 1000, 0.01
    on = np.ones((n_ep, t))
    for i in range(n_ep):
        for start in rng.choice(np.arange(0, t - 10, 10), size=t // 100, replace=False):
            on[i, start : start + 10] = 0.0
    theta = rng.normal(0.0, 0.005, (n_ep, t))
    omega = rng.normal(0.0, 0.005, (n_ep, t))
    return theta, omega, on, dt


def test_kappa_matches_its_definition() -> None:
    a = np.array([1, 1, 1, 0, 0, 1, 0, 1, 1, 1], dtype=bool)
    b = np.array([1, 1, 0, 0, 1, 1, 0, 1, 1, 1], dtype=bool)
    # By hand: p_o = 8/10; p_a = 0.7, p_b = 0.7, p_e = 0.49 + 0.09 = 0.58.
    assert im.cohen_kappa(a, b) == pytest.approx((0.8 - 0.58) / (1 - 0.58))
    assert im.cohen_kappa(a, np.ones(10, bool)) == 0.0  # a constant law agrees by chance only


def test_always_on_mg_with_90_percent_duty_is_not_intermittent() -> None:
    theta, omega, on, dt = _loophole_series()
    row = im.assess(theta, omega, on, 0.0, dt, np.zeros(4, bool), maxiter=30)
    assert row["duty"] == pytest.approx(0.9)
    assert 1.5 <= row["switch_rate"] <= 2.5
    # The old criterion's three tests pass: that is the loophole.
    assert row["agreement"] >= 0.85 and 0.05 < row["duty"] < 0.95
    assert abs(row["kappa"]) < 0.1
    assert row["gain"] < 0.1
    assert not row["intermittent"]
    table = im.sensitivity([row])
    assert all(r["intermittent"] == 0 for r in table)  # not intermittent at any threshold ±20%


def _switching_rollout(task: str, n: int = 4, steps: int = 1000) -> tuple[np.ndarray, ...]:
    ctrl = swaygym.SwitchingController.for_task(task, symmetric=True)
    envs = gym.make_vec(
        f"swaygym/{task}-v0",
        num_envs=n,
        vectorization_mode="vector_entry_point",
        autoreset_mode=gym.vector.AutoresetMode.DISABLED,
        max_steps=steps,
        num_threads=1,
        symmetric=True,
    )
    obs, _ = envs.reset(seed=100)
    names = list(envs.obs_names)
    th, om, on, ref = (np.full((n, steps), np.nan) for _ in range(4))
    fell = np.zeros(n, bool)
    for k in range(steps):
        th[:, k], om[:, k] = obs[:, names.index("theta")], obs[:, names.index("omega")]
        on[:, k] = ctrl.switch(obs)
        action, _ = ctrl.predict(obs)
        obs, _, term, trunc, info = envs.step(action)
        ref[:, k] = info["theta_ref"]
        fell |= term
        if np.any(term | trunc):
            break
    envs.close()
    return th, om, on, ref, float(envs.batch.dt), fell


def test_a_real_switching_law_is_intermittent() -> None:
    th, om, on, ref, dt, fell = _switching_rollout("QuietStanding")
    assert not fell.any()
    row = im.assess(th, om, on, ref, dt, fell, maxiter=60)
    law = swaygym.SwitchingLaw.ga_fit()
    assert row["agreement"] > 0.99
    assert row["kappa"] > 0.95
    assert 0.05 < row["duty"] < 0.95
    assert 0.5 <= row["switch_rate"] <= 10.0
    assert row["kp_over_kd"] == pytest.approx(law.kp / law.kd, rel=0.3)
    assert row["intermittent"]


def test_sensitivity_moves_each_threshold_by_20_percent() -> None:
    rows = im.sensitivity([])
    assert rows[0]["threshold"] == "all"
    assert len(rows) == 1 + 2 * len(im.CRITERION)
    kappa = [r for r in rows if r["threshold"] == "kappa"]
    assert [float(r["value"]) for r in kappa] == pytest.approx([0.48, 0.72])
    agreement = [r for r in rows if r["threshold"] == "agreement"]
    assert [float(r["value"]) for r in agreement] == pytest.approx([0.88, 0.82])
