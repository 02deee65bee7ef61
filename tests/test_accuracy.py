"""Integrator accuracy: Model.simulate against scipy's Radau on the same model.derivatives.

Two LQR closed loops (Q = I, R = I, plain Controller.linear, no delay, no disturbance, 5 s at
dt = 0.01): SOL a = 0.2 -> 0.8 and MG+SOL a_MG = 0.12 -> 0.47. The reference integrates
model.derivatives with solve_ivp(method="Radau", rtol=1e-10, atol=1e-12) over each 10 ms
interval with the excitation held constant (zero-order hold) and the same feedback law applied
to its own state, and θ is compared at every control instant to within 1e-3 degrees.

Replaying the simulated excitation sequence open loop through Radau is not a usable reference:
the plant is open-loop unstable (eigenvalue ≈ +2.9 1/s), so a 1e-8° difference grows by about
1e5 in 2 s and the replayed reference itself falls. The closed-loop and per-interval comparisons
below measure the integrator's global and local error instead.
"""

import math

import numpy as np
import pytest
import swaygym
from conftest import lqr_gain
from scipy.integrate import solve_ivp

DT = 0.01
DURATION = 5.0
TOL_DEG = 1e-3
CASES = [("SOL", 0.2, 0.8), ("MG+SOL", 0.12, 0.47)]
IDS = ["SOL-0.2-0.8", "MG+SOL-0.12-0.47"]


def radau_interval(model, y, u):
    sol = solve_ivp(
        lambda _t, x: model.derivatives(x, u),
        (0.0, DT),
        y,
        method="Radau",
        rtol=1e-10,
        atol=1e-12,
    )
    assert sol.success, sol.message
    return sol.y[:, -1]


@pytest.fixture(scope="module", params=CASES, ids=IDS)
def closed_loop(request):
    variant, a_from, a_to = request.param
    model = swaygym.Model(variant)
    eq_from, eq_to = model.equilibrium(a_from), model.equilibrium(a_to)
    _, _, k = lqr_gain(model, eq_to)
    controller = swaygym.Controller.linear(eq_to.state, eq_to.excitation, k)
    result = model.simulate(controller, eq_from.state, DURATION, dt=DT)
    assert not result["fell"]
    assert len(result["t"]) == round(DURATION / DT) + 1
    return model, eq_from, eq_to, k, result


def test_simulate_matches_radau_closed_loop(closed_loop):
    """Global error of the closed loop: the reference applies the same feedback law,
    u = clip(u_e − K(x − x_e), 0, 1) held over each interval, to its own Radau state."""
    model, eq_from, eq_to, k, result = closed_loop
    x_e, u_e = np.asarray(eq_to.state), np.asarray(eq_to.excitation)
    theta_sim = result["state"][:, 0]
    # simulate applied that law (zero-order hold) to its own states
    law = np.clip(u_e - (result["state"] - x_e) @ k.T, 0.0, 1.0)
    np.testing.assert_allclose(result["excitation"], law, rtol=0, atol=1e-12)
    y = np.array(eq_from.state, dtype=float)
    dev = [0.0]
    for i in range(1, len(theta_sim)):
        y = radau_interval(model, y, np.clip(u_e - k @ (y - x_e), 0.0, 1.0))
        dev.append(math.degrees(abs(theta_sim[i] - y[0])))
    assert max(dev) <= TOL_DEG, (max(dev), int(np.argmax(dev)))


def test_simulate_per_interval_error_matches_radau(closed_loop):
    """Local error: each 10 ms interval restarted from the simulated state, with its excitation,
    ends within 1e-5° (one hundredth of the global budget) of Radau."""
    model, _, _, _, result = closed_loop
    states = result["state"]
    dev = [
        math.degrees(abs(states[i + 1, 0] - radau_interval(model, states[i], u)[0]))
        for i, u in enumerate(result["excitation"][:-1])
    ]
    assert max(dev) <= 1e-5, (max(dev), int(np.argmax(dev)))


#: Random-excitation goal: every step within 1e-3 degrees of θ and 1e-3 of each other state's
#: scale (θ̇ in rad/s, l_m in l_m0, a) of Radau.
RANDOM_TOL = {"theta_deg": 1e-3, "omega": 1e-3, "fiber": 1e-3, "activation": 1e-3}
#: The step that meets it. The default 10 ms step does not: random excitations jump every 10 ms
#: and move the fibre velocity through eq. 4.12's kink at l̇_m = 0 (f_v' doubles there) and the
#: activation through its fast transient, where neither method keeps its order
#: (docs/model.md#numerics has the errors at every step size).
RANDOM_SETTINGS = [("sdirk3", 0.000625)]


@pytest.mark.parametrize("variant", ["SOL", "MG+SOL"])
@pytest.mark.parametrize(("method", "max_step"), RANDOM_SETTINGS)
def test_random_excitations_match_radau(variant, method, max_step):
    """Open loop from 6 states near the equilibria under uniform random excitations redrawn
    every 10 ms, over 1 s: every step's state against Radau (rtol 1e-10) driven by the same
    piecewise-constant excitations (baselines.accuracy.random_excitations)."""
    from baselines.accuracy import random_excitations

    err = random_excitations(variant, starts=6, seed=1, method=method, max_step=max_step)
    for key, tol in RANDOM_TOL.items():
        assert err[key] <= tol, (key, err)
