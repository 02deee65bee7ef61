"""Closed-loop behaviour (ch. 7): LQR on the SOL model (Fig. 7.6), MG+SOL forward sway (7.10)."""

import math

import numpy as np
import pytest
import swaygym
from conftest import lqr_gain, max_real_part

SOL_ACTIVATIONS = [0.2, 0.4, 0.6, 0.8, 1.0]


def _sol_setup(**params):
    model = swaygym.Model("SOL", **params)
    eq2, eq8 = model.equilibrium(0.2), model.equilibrium(0.8)
    a_mat, b_mat, k = lqr_gain(model, eq8)
    return model, eq2, eq8, a_mat, b_mat, k


def _run(model, eq_from, eq_to, k, duration=10.0, **kw):
    controller = swaygym.Controller.linear(eq_to.state, eq_to.excitation, k)
    return model.simulate(controller, eq_from.state, duration, **kw)


def _theta_dev_deg(result, eq):
    return np.degrees(np.abs(result["state"][:, 0] - eq.state[0]))


def _leaves_target(result, eq):
    return bool(result["fell"]) or float(np.max(_theta_dev_deg(result, eq))) > 1.0


def test_sol_lqr_at_a08_stabilises_the_linearisation():
    _, _, _, a_mat, b_mat, k = _sol_setup()
    ev = np.linalg.eigvals(a_mat - b_mat @ k)
    assert np.all(ev.real < 0), ev
    assert max_real_part(a_mat) > 0  # ... of an open-loop unstable equilibrium


def test_sol_lqr_moves_from_a02_to_a08_equilibrium_and_stays():
    """Thesis Fig. 7.6: LQR (Q = I, R = I) takes the SOL model from the a = 0.2 to the 0.8 state."""
    model, eq2, eq8, _, _, k = _sol_setup()
    result = _run(model, eq2, eq8, k)
    assert not result["fell"]
    assert result["t"][-1] == pytest.approx(10.0)
    dev = _theta_dev_deg(result, eq8)
    # it starts ~4° away from the target ...
    assert dev[0] == pytest.approx(math.degrees(eq8.state[0] - eq2.state[0]), rel=1e-12)
    assert dev[0] > 3.0
    # ... and ends, and stays over the last 2 s, within 0.05° of it
    assert dev[-1] < 0.05
    assert np.all(dev[result["t"] >= 8.0] < 0.05)
    # the activation settles at the target excitation
    assert result["state"][-1, 3] == pytest.approx(eq8.excitation[0], abs=1e-3)


@pytest.mark.parametrize("a", SOL_ACTIVATIONS)
def test_condition_7_17_fails_at_every_table_5_1_equilibrium(sol, a):
    """Eq. 7.17: ∂(f_t r)/∂θ − ḡ cos θ at fixed l_m; negative means no static feedback without θ̇
    stabilises the equilibrium (thesis Fig. 7.3). Checked against a central finite difference
    of the ankle torque."""
    eq = sol.equilibrium(a)
    value = sol.condition_7_17(eq.state)
    h = 1e-6
    yp, ym = eq.state.copy(), eq.state.copy()
    yp[0] += h
    ym[0] -= h
    d_torque = (sol.ankle_torque(yp) - sol.ankle_torque(ym)) / (2 * h)
    expected = d_torque - sol.gbar * math.cos(eq.state[0])
    assert value == pytest.approx(expected, rel=1e-5)
    assert value < 0


def test_sol_lqr_without_theta_dot_feedback_is_unstable():
    """K[:, 1] = 0: the linear closed loop has an unstable eigenvalue (eq. 7.17 fails) and the
    nonlinear closed loop leaves the target."""
    model, eq2, eq8, a_mat, b_mat, k = _sol_setup()
    k[:, 1] = 0.0
    assert max_real_part(a_mat - b_mat @ k) > 0
    assert _leaves_target(_run(model, eq2, eq8, k), eq8)


def test_sol_lqr_without_theta_feedback_is_unstable():
    model, eq2, eq8, a_mat, b_mat, k = _sol_setup()
    k[:, 0] = 0.0
    assert max_real_part(a_mat - b_mat @ k) > 0
    assert _leaves_target(_run(model, eq2, eq8, k), eq8)


def test_sol_lqr_without_fibre_length_and_activation_feedback_unstable_at_vmax_2():
    """Reported finding: with the Table B.4 SOL maximum shortening velocity (sol_vmax = 2 l_m0/s)
    feeding back only θ and θ̇ (K[:, 2:] = 0) is unstable: A − BK has an eigenvalue with positive
    real part, and the nonlinear loop falls or leaves the target."""
    model, eq2, eq8, a_mat, b_mat, k = _sol_setup()
    assert model.params["sol_vmax"] == 2.0
    k[:, 2:] = 0.0
    assert max_real_part(a_mat - b_mat @ k) > 0
    assert _leaves_target(_run(model, eq2, eq8, k), eq8)


def test_sol_lqr_without_fibre_length_and_activation_feedback_stable_at_vmax_10():
    """Reported finding: with Thelen's maximum shortening velocity (sol_vmax = 10 l_m0/s) the same
    θ/θ̇-only feedback (K[:, 2:] = 0 of the LQR designed for that model) is stable: every
    eigenvalue of A − BK has negative real part, and the nonlinear loop reaches the target."""
    model, eq2, eq8, a_mat, b_mat, k = _sol_setup(sol_vmax=10.0)
    k[:, 2:] = 0.0
    assert max_real_part(a_mat - b_mat @ k) < 0
    result = _run(model, eq2, eq8, k)
    assert not result["fell"]
    assert _theta_dev_deg(result, eq8)[-1] < 0.05


N_SEEDS = 20


@pytest.fixture(scope="module")
def forward_sway_runs():
    model = swaygym.Model("MG+SOL")
    start, eq = model.equilibrium(0.12), model.equilibrium(0.47)
    _, _, k = lqr_gain(model, eq)
    controller = swaygym.Controller.gated(eq.state, eq.excitation, k, swaygym.SwitchingLaw.ga_fit())
    runs = [
        model.simulate(
            controller,
            start.state,
            10.0,
            delay=0.058,
            disturbance_std=swaygym.DEFAULT_DISTURBANCE_STD,
            seed=seed,
        )
        for seed in range(N_SEEDS)
    ]
    return eq, runs


def _last_5s_theta_deg(result):
    t = result["t"]
    return np.degrees(result["state"][t >= t[-1] - 5.0 - 1e-9, 0])


def test_mg_sol_gated_forward_sway_never_falls(forward_sway_runs):
    """Thesis Fig. 7.10: gated-MG LQR with 58 ms delay and disturbance, 20 seeds, 10 s."""
    _, runs = forward_sway_runs
    assert [r["fell"] for r in runs] == [False] * N_SEEDS
    assert all(r["t"][-1] == pytest.approx(10.0) for r in runs)


def test_mg_sol_gated_forward_sway_settles_at_the_target(forward_sway_runs):
    eq, runs = forward_sway_runs
    target = math.degrees(eq.state[0])
    means = np.array([_last_5s_theta_deg(r).mean() for r in runs])
    assert np.all(np.abs(means - target) < 0.5), means - target


def test_mg_sol_gated_forward_sway_amplitude_is_physiological(forward_sway_runs):
    """Peak-to-peak sway over the last 5 s between 0.05° and 0.5° (thesis: 0.127°; Loram et al.
    2005: 0.13°-0.23°), with the disturbance actually acting."""
    _, runs = forward_sway_runs
    p2p = np.array([np.ptp(_last_5s_theta_deg(r)) for r in runs])
    assert np.all((p2p > 0.05) & (p2p < 0.5)), p2p
    assert all(np.std(r["disturbance"]) > 0 for r in runs)


def test_mg_sol_gated_forward_sway_switches_the_mg(forward_sway_runs):
    """The MG (index 0) is gated by the switching law: its duty cycle is strictly in (0, 1)."""
    _, runs = forward_sway_runs
    duty = np.array([np.mean(r["switch"]) for r in runs])
    assert np.all((duty > 0) & (duty < 1)), duty
    for r in runs:
        assert set(np.unique(r["switch"])) <= {0.0, 1.0}
