"""PushRecovery-v1: starts drawn inside the physical limit, v0 as it was.

The physical limit is checked here independently of the core's rejection code: each start is
rolled out with ``Model.integrate`` (both muscles at full excitation, no disturbance, 3 s), and
for a few starts with scipy's Radau on ``Model.derivatives``. A start is recoverable when θ does
not leave the fall band forward (its first exit, if any, is backward).
"""

import gymnasium as gym
import numpy as np
import pytest
import swaygym
from gymnasium.utils.env_checker import check_env
from scipy.integrate import solve_ivp
from stable_baselines3.common.env_checker import check_env as sb3_check_env
from swaygym.options import FALL_BAND, REGISTERED_IDS
from swaygym.sb3 import make_vec_env

V0, V1 = "swaygym/PushRecovery-v0", "swaygym/PushRecovery-v1"
DT = 0.01
STEPS = 300  # 3 s at 100 Hz
#: The keys of ``Batch.params`` that are not ``Model`` keywords.
NOT_MODEL = (
    "force_length",
    "obs_delay",
    "disturbance_std",
    "reference_state",
    "reference_excitation",
)


def starts(env_id, n, seed, **kw):
    """The true initial states ``(n, 6)`` of ``n`` envs of ``env_id`` reset with ``seed``, and the
    vector env (closed by the caller)."""
    envs = gym.make_vec(env_id, num_envs=n, vectorization_mode="vector_entry_point", **kw)
    envs.reset(seed=seed)
    return np.array(envs.unwrapped.batch.state(), dtype=np.float64), envs


def model_of(params):
    """The ``swaygym.Model`` of a subject's ``Batch.params``."""
    kw = {k: v for k, v in params.items() if k not in NOT_MODEL}
    return swaygym.Model("MG+SOL", force_length=params["force_length"], **kw)


def falls_forward(theta):
    """Whether a θ trajectory's first exit from the fall band is forward."""
    out = np.flatnonzero((theta < FALL_BAND[0]) | (theta > FALL_BAND[1]) | ~np.isfinite(theta))
    return bool(out.size) and not theta[out[0]] < FALL_BAND[0]


def recoverable(model, y0):
    """Whether full excitation of both muscles from y0, without disturbance, keeps θ from
    leaving the fall band forward for 3 s (``Model.integrate``, one row of u per 10 ms)."""
    ys, _ = model.integrate(np.asarray(y0, dtype=np.float64), np.ones((STEPS, 2)), DT)
    return not falls_forward(np.asarray(ys)[:, 0])


# --- registration and the checkers ---------------------------------------------------------------


def test_v1_is_registered_with_both_entry_points_and_the_v0_spaces():
    spec = gym.spec(V1)
    assert spec.entry_point == "swaygym.envs:SwayEnv"
    assert spec.vector_entry_point == "swaygym.vector:vector_entry_point"
    assert spec.kwargs == {"task": "PushRecovery", "recoverable_starts": True}
    assert gym.spec(V0).kwargs == {"task": "PushRecovery"}
    assert set(REGISTERED_IDS) >= {V0, V1}
    e0, e1 = gym.make(V0), gym.make(V1)
    assert e0.observation_space == e1.observation_space
    assert e0.action_space == e1.action_space
    assert isinstance(e1.unwrapped, swaygym.PushRecoveryEnv)
    e0.close()
    e1.close()


def test_gymnasium_env_checker_passes_on_v1():
    env = gym.make(V1).unwrapped
    check_env(env)  # warnings are errors in this suite
    env.close()


def test_sb3_env_checker_passes_on_v1_with_symmetric_actions():
    env = gym.make(V1, symmetric=True)
    sb3_check_env(env, warn=True)
    env.close()


def test_v1_vector_env_sb3_vecenv_and_single_env_start_alike():
    y, envs = starts(V1, 4, seed=7)
    envs.close()
    venv = make_vec_env(V1, n_envs=4, seed=7)
    obs = venv.reset()
    np.testing.assert_array_equal(obs, y.astype(np.float32))
    venv.close()
    for i in range(4):
        env = gym.make(V1)
        o, _ = env.reset(seed=7 + i)
        np.testing.assert_array_equal(o, y[i].astype(np.float32))
        env.close()


# --- the starts ----------------------------------------------------------------------------------


def test_every_v1_start_is_recoverable_under_full_excitation():
    y, envs = starts(V1, 100, seed=1000)
    model = model_of(envs.unwrapped.batch.params(0))
    envs.close()
    bad = [i for i in range(len(y)) if not recoverable(model, y[i])]
    assert bad == [], y[bad, :2]


def test_every_v1_start_of_a_randomised_subject_is_recoverable_for_that_subject():
    y, envs = starts(V1, 24, seed=5000, randomize=True)
    models = [model_of(envs.unwrapped.batch.params(i)) for i in range(len(y))]
    envs.close()
    bad = [i for i in range(len(y)) if not recoverable(models[i], y[i])]
    assert bad == [], y[bad, :2]


def test_v1_keeps_exactly_the_v0_starts_that_are_recoverable():
    """The same seed draws the same first candidate: v1's start is v0's where v0's start is
    recoverable (by the independent rollout) and another one where it is not. About 16-22% of
    v0's starts are not (docs/environments.md)."""
    y0, envs = starts(V0, 200, seed=20_000)
    model = model_of(envs.unwrapped.batch.params(0))
    envs.close()
    y1, envs = starts(V1, 200, seed=20_000)
    envs.close()
    ok = np.array([recoverable(model, y) for y in y0])
    same = np.all(y0 == y1, axis=1)
    np.testing.assert_array_equal(same, ok)
    assert 0.10 <= 1.0 - ok.mean() <= 0.30
    # the limit is a lean and rate frontier: the rejected starts lean further or faster
    assert y0[~ok, 0].mean() > y0[ok, 0].mean()


def test_v1_starts_lie_in_v0_box_and_reach_its_far_side():
    y, envs = starts(V1, 200, seed=3)
    theta_ref = float(envs.unwrapped.batch.params(0)["reference_state"][0])
    envs.close()
    assert np.all((y[:, 0] >= theta_ref) & (y[:, 0] <= np.deg2rad(5.9)))
    assert np.all((y[:, 1] >= -0.05) & (y[:, 1] <= 0.25))
    # the limit cuts the fast, far corner only: slow starts near 5.9° remain
    assert np.rad2deg(y[:, 0].max()) > 5.5


def test_same_seed_gives_the_same_v1_start_and_another_seed_another():
    a, e = starts(V1, 8, seed=42)
    e.close()
    b, e = starts(V1, 8, seed=42)
    e.close()
    c, e = starts(V1, 8, seed=43)
    e.close()
    np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(a[1:], c[:-1])  # env i draws from seed + i
    assert not np.array_equal(a, c)


def test_v0_is_unchanged_by_the_new_keyword():
    a, e = starts(V0, 50, seed=9)
    e.close()
    b, e = starts(V0, 50, seed=9, recoverable_starts=False)
    e.close()
    np.testing.assert_array_equal(a, b)
    # and v0 still holds the starts beyond the limit
    envs = gym.make_vec(V0, num_envs=1, vectorization_mode="vector_entry_point")
    model = model_of(envs.unwrapped.batch.params(0))
    envs.close()
    assert not all(recoverable(model, y) for y in a)


@pytest.mark.parametrize("edge", [0, 1])
def test_radau_agrees_with_the_limit_on_the_far_side_of_v1(edge):
    """An adaptive solver (scipy's Radau on ``Model.derivatives``, rtol 1e-8) agrees on the v1
    start that leans furthest (edge 0) and the v0 start beyond the limit that leans least
    (edge 1): recovered and not."""
    y, envs = starts(V1 if edge == 0 else V0, 100, seed=77)
    model = model_of(envs.unwrapped.batch.params(0))
    envs.close()
    if edge == 0:
        y0 = y[np.argmax(y[:, 0])]
    else:
        out = np.array([not recoverable(model, s) for s in y])
        y0 = y[out][np.argmin(y[out, 0])]
    u = np.ones(2)

    def forward(t, s):
        return s[0] - FALL_BAND[1]

    def backward(t, s):
        return s[0] - FALL_BAND[0]

    forward.terminal = backward.terminal = True
    sol = solve_ivp(
        lambda t, s: model.derivatives(s, u), (0.0, STEPS * DT), y0, method="Radau",
        rtol=1e-8, atol=1e-10, events=(forward, backward),
    )  # fmt: skip
    fell_forward = sol.t_events[0].size > 0
    assert fell_forward == (edge == 1)


def test_lqr_falls_less_on_v1_than_on_v0_over_the_same_seeds():
    """The protocol's extra task: LQR (Q = I, R = I) on 60 development seeds. v0's falls are
    mostly its starts beyond the limit, which no controller recovers; on v1 the disturbance can
    still topple a start near the limit, so v1's rate is small, not zero."""
    from swaygym.benchmark import protocol
    from swaygym.benchmark.evaluate import evaluate

    (kw,) = protocol.EXTRA_TASKS.values()
    policy = swaygym.LQRController.for_task("PushRecovery")
    seeds = range(100, 160)
    v0 = evaluate(policy, "PushRecovery", seeds=seeds, progress=False).episodes["fall"]
    v1 = evaluate(policy, seeds=seeds, progress=False, **kw).episodes["fall"]
    assert v1.mean() <= 0.05 < 0.10 <= v0.mean()


# The README leads with protocol v2's ceilings and links to docs/benchmark.md for the region.
@pytest.mark.parametrize("page", ["docs/benchmark.md"])
def test_the_region_tables_are_generated_from_region_v1_csv(page):
    from pathlib import Path

    from swaygym.benchmark.region import area_table

    root = Path(__file__).resolve().parents[1]
    table = area_table(root / "docs" / "benchmark" / "region_v1.csv")
    assert table in (root / page).read_text()


def test_rllib_env_creator_names_v1_and_keeps_the_task_name_on_v0():
    pytest.importorskip("ray.rllib")
    from swaygym.rllib import env_name

    assert env_name(V1) == env_name("swaygym:" + V1) == "swaygym:" + V1
    assert env_name("PushRecovery") == "swaygym:" + V0
    with pytest.raises(ValueError, match="PushRecovery-v2"):
        env_name("swaygym/PushRecovery-v2")


def test_task_names_of_versioned_ids():
    from swaygym.controllers import task_name

    assert task_name(V1) == task_name(V0) == task_name("PushRecovery") == "PushRecovery"
