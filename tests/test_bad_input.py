"""Bad input raises ValueError naming the bad value, and leaves the model usable."""

import math

import numpy as np
import pytest
import swaygym


@pytest.fixture(scope="module")
def model_and_eq():
    model = swaygym.Model("SOL")
    return model, model.equilibrium(0.2)


def _nan_at(vec, i):
    out = np.array(vec, dtype=float)
    out[i] = np.nan
    return out


@pytest.mark.parametrize(
    ("y", "u", "needle"),
    [
        (np.zeros(3), None, "(3,)"),
        (np.zeros(5), None, "(5,)"),
        (None, np.array([0.2, 0.2]), "(2,)"),
        (None, np.zeros(0), "(0,)"),
        ("nan1", None, "nan"),
        (None, np.array([np.nan]), "nan"),
        (None, np.array([1.5]), "1.5"),
        (None, np.array([-0.1]), "-0.1"),
        ("inf0", None, "inf"),
    ],
    ids=["y-len3", "y-len5", "u-len2", "u-len0", "y-nan", "u-nan", "u-1.5", "u-neg", "y-inf"],
)
def test_derivatives_rejects_bad_input_naming_the_value(model_and_eq, y, u, needle):
    model, eq = model_and_eq
    if isinstance(y, str):
        bad = np.array(eq.state, dtype=float)
        bad[int(y[-1])] = np.nan if y.startswith("nan") else np.inf
        y = bad
    y = eq.state if y is None else y
    u = eq.excitation if u is None else u
    with pytest.raises(ValueError) as err:
        model.derivatives(y, u)
    assert needle in str(err.value).lower()


def test_derivatives_rejects_a_2d_state_with_value_error(model_and_eq):
    """A (1, 4) state is a wrong shape like a (3,) one."""
    model, eq = model_and_eq
    with pytest.raises(ValueError):
        model.derivatives(eq.state[None, :], eq.excitation)


def test_derivatives_rejects_non_finite_disturbance(model_and_eq):
    model, eq = model_and_eq
    with pytest.raises(ValueError, match="(?i)nan"):
        model.derivatives(eq.state, eq.excitation, disturbance=float("nan"))


@pytest.mark.parametrize(
    ("args", "kwargs", "needle"),
    [
        (("XYZ",), {}, "XYZ"),
        (("SOL",), {"mass": 0.0}, "mass"),
        (("SOL",), {"mass": -69.0}, "mass"),
        (("SOL",), {"sol_lm0": -1.0}, "lm0"),
        (("SOL",), {"mass": float("nan")}, "mass"),
        (("SOL",), {"unknown_param": 1.0}, "unknown_param"),
        (("SOL",), {"fiber_damping": -1.0}, "fiber_damping"),
        (("MG",), {"mg_lt0": 5.0}, "tuning"),
        (("MG+SOL",), {"mg_lt0": 5.0}, "tuning"),
        (("SOL",), {"force_length": "nope"}, "nope"),
        (("SOL",), {"method": "rk4"}, "rk4"),
        (("SOL",), {"max_step": 0.0}, "max_step"),
    ],
    ids=[
        "variant",
        "mass-0",
        "mass-neg",
        "sol_lm0-neg",
        "mass-nan",
        "unknown",
        "damping-neg",
        "mg-tuning-impossible",
        "mgsol-tuning-impossible",
        "force-length",
        "method",
        "max-step",
    ],
)
def test_model_construction_rejects_bad_parameters(args, kwargs, needle):
    with pytest.raises(ValueError) as err:
        swaygym.Model(*args, **kwargs)
    assert needle.lower() in str(err.value).lower()


@pytest.mark.parametrize("a", [1.5, -0.1, float("nan")])
def test_equilibrium_rejects_activation_outside_unit_interval(table_5_1, a):
    model = swaygym.Model("SOL")
    with pytest.raises(ValueError):
        model.equilibrium(a)
    # the model still works and gives the Table 5.1 value afterwards
    theta = math.degrees(model.equilibrium(0.2).state[0])
    assert abs(theta - table_5_1[0.2]["theta_deg"]) <= 0.03 * table_5_1[0.2]["theta_deg"]


@pytest.mark.parametrize("dt", [0.0, -0.01, float("nan")])
def test_simulate_rejects_non_positive_dt(model_and_eq, dt):
    model, eq = model_and_eq
    controller = swaygym.Controller.constant(eq.excitation)
    with pytest.raises(ValueError, match="dt"):
        model.simulate(controller, eq.state, 1.0, dt=dt)
    # a valid run afterwards: holding the equilibrium excitation keeps the equilibrium
    result = model.simulate(controller, eq.state, 0.1)
    np.testing.assert_allclose(result["state"][-1], eq.state, atol=1e-9)


def test_simulate_rejects_a_controller_for_another_model(model_and_eq):
    model, eq = model_and_eq
    controller = swaygym.Controller.constant(np.array([0.2, 0.2]))
    with pytest.raises(ValueError):
        model.simulate(controller, eq.state, 1.0)


def test_model_keeps_working_after_errors(table_5_1):
    model = swaygym.Model("SOL")
    eq = model.equilibrium(0.4)
    for bad in (np.zeros(3), _nan_at(eq.state, 2)):
        with pytest.raises(ValueError):
            model.derivatives(bad, eq.excitation)
    with pytest.raises(ValueError):
        model.derivatives(eq.state, np.array([2.0]))
    with pytest.raises(ValueError):
        model.linearize(eq.state, eq.excitation, branch="sideways")
    # subsequent calls give the right values: a resting equilibrium matching Table 5.1
    np.testing.assert_allclose(model.derivatives(eq.state, eq.excitation), 0.0, atol=1e-9)
    row = table_5_1[0.4]
    again = model.equilibrium(0.4)
    assert abs(math.degrees(again.state[0]) - row["theta_deg"]) <= 0.03 * row["theta_deg"]
    assert abs(again.torque - row["torque_nm"]) <= 0.03 * row["torque_nm"]
