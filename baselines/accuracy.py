"""The integrator's error against an adaptive reference, scipy's ``solve_ivp`` Radau.

Both references integrate ``Model.derivatives`` (the fibre velocity solved from the fibre balance
at every call) with ``rtol=1e-10, atol=1e-12`` over each 10 ms control interval with the
excitation held constant, so they share nothing with the fixed-step integrators but the model:

- :func:`lqr_closed_loop`: the smooth LQR loops of ``tests/test_accuracy.py`` (the reference
  applies the same zero-order-hold feedback law to its own state); the global and per-interval
  error of θ.
- :func:`random_excitations`: open loop from many states near the equilibria, driven by the same
  piecewise-constant uniform random excitations (a new draw every 10 ms, as an exploring agent
  sends) through ``Model.integrate`` and the reference, for 1 s; the largest error of every state
  component over every step.

``python -m baselines.bench`` prints both; the tests assert them.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import swaygym
from scipy.integrate import solve_ivp

DT = 0.01
RTOL, ATOL = 1e-10, 1e-12


def radau_interval(model: swaygym.Model, y: np.ndarray, u: np.ndarray) -> np.ndarray:
    """The state after one interval of DT at constant excitation u, by Radau."""
    sol = solve_ivp(
        lambda _t, x: model.derivatives(x, u),
        (0.0, DT),
        np.asarray(y, dtype=float),
        method="Radau",
        rtol=RTOL,
        atol=ATOL,
    )
    if not sol.success:
        raise RuntimeError(sol.message)
    return sol.y[:, -1]


def lqr_closed_loop(
    variant: str, a_from: float, a_to: float, duration: float = 5.0, **model_kw: Any
) -> tuple[float, float]:
    """(global, per-interval) largest |Δθ| in degrees of ``Model.simulate`` under the LQR law
    (Q = I, R = I) from the a_from equilibrium to the a_to one, against Radau."""
    model = swaygym.Model(variant, **model_kw)
    eq_from, eq_to = model.equilibrium(a_from), model.equilibrium(a_to)
    a_mat, b_mat = model.linearize(eq_to.state, eq_to.excitation, branch="activation")
    n, m = b_mat.shape
    k = swaygym.lqr(a_mat, b_mat, np.eye(n), np.eye(m))
    x_e, u_e = np.asarray(eq_to.state), np.asarray(eq_to.excitation)
    controller = swaygym.Controller.linear(eq_to.state, eq_to.excitation, k)
    result = model.simulate(controller, eq_from.state, duration, dt=DT)
    states, excitations = result["state"], result["excitation"]
    y = np.array(eq_from.state, dtype=float)
    glob, local = 0.0, 0.0
    for i in range(1, len(states)):
        y = radau_interval(model, y, np.clip(u_e - k @ (y - x_e), 0.0, 1.0))
        glob = max(glob, abs(states[i, 0] - y[0]))
        restart = radau_interval(model, states[i - 1], excitations[i - 1])
        local = max(local, abs(states[i, 0] - restart[0]))
    return math.degrees(glob), math.degrees(local)


def random_excitations(
    variant: str,
    starts: int,
    seed: int = 0,
    duration: float = 1.0,
    **model_kw: Any,
) -> dict[str, float]:
    """Largest error over every step of ``starts`` open-loop runs under random excitations.

    Each run starts at the equilibrium of a uniform random activation in [0.05, 0.6] with θ moved
    by N(0, 0.01) rad and θ̇ by N(0, 0.05) rad/s. Returns the largest |Δθ| (degrees) and the
    largest error of θ̇ (rad/s), of the fibre lengths (in units of each muscle's l_m0) and of the
    activations, and the integrator's Jacobians per 10 ms control step.
    """
    rng = np.random.default_rng(seed)
    reference = swaygym.Model(variant)
    model = swaygym.Model(variant, **model_kw)
    m = len(model.muscles)
    params = reference.params
    lm0 = np.array([params[f"{name}_lm0"] for name in model.muscles])
    steps = round(duration / DT)
    worst = {"theta_deg": 0.0, "omega": 0.0, "fiber": 0.0, "activation": 0.0}
    jacobians = 0
    for _ in range(starts):
        eq = reference.equilibrium(rng.uniform(0.05, 0.6))
        y0 = np.array(eq.state, dtype=float)
        y0[0] += rng.normal(0.0, 0.01)
        y0[1] += rng.normal(0.0, 0.05)
        us = rng.uniform(0.0, 1.0, (steps, m))
        ys, stats = model.integrate(y0, us, DT)
        jacobians += stats["jacobians"]
        y = y0
        for i, u in enumerate(us):
            y = radau_interval(reference, y, u)
            d = np.abs(ys[i + 1] - y)
            worst["theta_deg"] = max(worst["theta_deg"], math.degrees(d[0]))
            worst["omega"] = max(worst["omega"], d[1])
            worst["fiber"] = max(worst["fiber"], float(np.max(d[2 : 2 + m] / lm0)))
            worst["activation"] = max(worst["activation"], float(np.max(d[2 + m :])))
    worst["jacobians_per_control_step"] = jacobians / (starts * steps)
    return worst
