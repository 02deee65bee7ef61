"""Every force-length curve in the envs: ``gym.make(..., force_length=name)`` builds the subject on
that curve (its reference equilibrium is the one swaygym.Model finds on it), a per-muscle pair
works, a bad name is a ValueError that lists the valid ones, and LQR designed on the curve
stands on every curve over 20 seeds (QuietStanding-v0, env i seeded i, 1000 steps = 10 s)."""

import gymnasium as gym
import numpy as np
import pytest
import swaygym
from swaygym import force_length as fl
from swaygym.controllers import TASK_REFERENCE

ENV_ID = "swaygym/QuietStanding-v0"
N_SEEDS = 20
STEPS = 1000


@pytest.mark.parametrize("name", fl.CURVES)
def test_make_builds_the_subject_on_the_curve(name):
    env = gym.make(ENV_ID, force_length=name)
    obs, _ = env.reset(seed=0)
    p = env.unwrapped.params()
    assert p["force_length"] == name
    variant, activation = TASK_REFERENCE["QuietStanding"]
    eq = swaygym.Model(variant, force_length=name).equilibrium(activation)
    np.testing.assert_allclose(p["reference_state"], eq.state, rtol=1e-9, atol=1e-12)
    obs, reward, terminated, truncated, _ = env.step(env.action_space.sample())
    assert np.all(np.isfinite(obs)) and not terminated
    env.close()


def test_the_curves_move_the_reference_posture():
    theta = {
        name: gym.make(ENV_ID, force_length=name).unwrapped.params()["reference_state"][0]
        for name in fl.CURVES
    }
    assert len({round(t, 8) for t in theta.values()}) == len(fl.CURVES)


def test_a_per_muscle_pair_and_the_vector_env():
    env = gym.make(ENV_ID, force_length=("ghj", "otten"))
    assert env.unwrapped.params()["force_length"] == ("ghj", "otten")
    eq = swaygym.Model("MG+SOL", force_length=("ghj", "otten")).equilibrium(0.13)
    np.testing.assert_allclose(env.unwrapped.params()["reference_state"], eq.state, rtol=1e-9)
    envs = gym.make_vec(
        ENV_ID, num_envs=2, vectorization_mode="vector_entry_point", force_length="bezier"
    )
    assert envs.unwrapped.params(1)["force_length"] == "bezier"
    envs.close()
    # one name for both muscles is the pair of that name
    same = swaygym.Model("MG+SOL", force_length=("kaufman", "kaufman"))
    assert same.params["force_length"] == "kaufman"


@pytest.mark.parametrize(
    "value", ["otten_function", "GHJ", ("ghj",), ("ghj", "otten", "bezier"), 3]
)
def test_a_bad_force_length_names_the_value_and_the_valid_ones(value):
    with pytest.raises(ValueError) as err:
        gym.make(ENV_ID, force_length=value)
    msg = str(err.value)
    assert "force_length" in msg and "cubic_spline" in msg and "asymmetric_gaussian" in msg
    if isinstance(value, str):
        assert repr(value).replace("'", '"') in msg


def rollout(name, n=N_SEEDS, steps=STEPS, controller=swaygym.LQRController):
    ctrl = controller.for_task(ENV_ID, force_length=name)
    envs = gym.make_vec(
        ENV_ID, num_envs=n, vectorization_mode="vector_entry_point", force_length=name
    )
    obs, _ = envs.reset(seed=0)
    done = np.zeros(n, dtype=bool)
    fell = np.zeros(n, dtype=bool)
    for _ in range(steps):
        action, _ = ctrl.predict(obs)
        obs, _, terminated, truncated, _ = envs.step(action)
        fell |= terminated & ~done
        done |= terminated | truncated
    envs.close()
    return fell


@pytest.mark.parametrize("name", fl.CURVES)
def test_lqr_stands_on_every_curve_over_20_seeds(name):
    """The §7.2.2 LQR (Q = I, R = I) at the curve's own reference equilibrium never falls."""
    fell = rollout(name)
    assert fell.sum() == 0, f"{name}: fell on seeds {np.flatnonzero(fell)}"


@pytest.mark.parametrize("name", ["otten", "bezier"])
def test_the_open_loop_falls_on_the_curve_so_the_rollout_can_tell(name):
    """The reference excitation alone (unstable open loop) falls on every seed."""
    assert rollout(name, controller=swaygym.ConstantController).sum() == N_SEEDS


# --- at a knot of the GHJ diagram -----------------------------------------------------------


def _ghj_sol():
    model = swaygym.Model("SOL", force_length="ghj")
    eq = model.equilibrium(0.5)
    return model, eq, model.params["sol_lm0"]


def _ghj_knots():
    p = np.array(swaygym._core.force_length_params("ghj"))
    knots = np.cumsum(p[:5])
    return knots / (0.5 * (knots[2] + knots[3]))  # normalised as the muscle's curve


def test_implicit_integrator_steps_across_a_knot():
    """From l_SOL = 0.95 l_m0 the fibre shortens past the plateau's corner (l̃ = 0.934): no
    Newton failure, and 10 ms steps agree with 1 ms steps to 5e-5 relative (1.2e-5 here)."""
    model, eq, lm0 = _ghj_sol()
    knot = _ghj_knots()[2]
    y0 = eq.state.copy()
    y0[2] = 0.95 * lm0
    out = {}
    for dt, n in ((0.01, 30), (0.001, 300)):
        ys, stats = model.integrate(y0, np.tile(eq.excitation, (n, 1)), dt)
        assert stats["failures"] == 0 and stats["splits"] == 0
        out[dt] = ys
    assert out[0.01][:, 2].min() / lm0 < knot < out[0.01][0, 2] / lm0
    np.testing.assert_allclose(out[0.01][-1], out[0.001][-1], rtol=5e-5, atol=1e-9)


def test_linearisation_at_a_knot_takes_the_right_sided_slope():
    """At l̃ exactly on the ascending limb's corner (l̃ = 0.806) ∂ẏ/∂l_SOL is the right-sided
    difference of ``derivatives`` (the documented one-sided choice), not the left-sided one."""
    model, eq, lm0 = _ghj_sol()
    y = eq.state.copy()
    y[2] = _ghj_knots()[1] * lm0
    a, _ = model.linearize(y, eq.excitation)
    h = 1e-9
    e = np.zeros_like(y)
    e[2] = h
    f0 = model.derivatives(y, eq.excitation)
    right = (model.derivatives(y + e, eq.excitation) - f0) / h
    left = (f0 - model.derivatives(y - e, eq.excitation)) / h
    scale = np.abs(right).max()
    np.testing.assert_allclose(a[:, 2], right, rtol=1e-4, atol=1e-4 * scale)
    assert np.abs(a[:, 2] - left).max() > 1e-2 * scale
