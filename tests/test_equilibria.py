"""Equilibria and the §4.3.1.5 parameter tuning against the thesis (Tables 5.1, 5.2, §4.3.1)."""

import math

import numpy as np
import pytest
import swaygym

SOL_ACTIVATIONS = [0.2, 0.4, 0.6, 0.8, 1.0]
TABLE_5_2_ROWS = [3, 4, 5, 6, 7, 8]

# Thesis §4.3.1.5 / Table B.2 / Tables B.3-B.4: the inputs of the tuning.
D0 = 0.047  # insertion-to-joint distance (m), §4.3.1.5 (Frigo et al. 1996)
L_MG = 0.41  # MG origin-to-joint distance l_1 = d_1 (m)
L_SOL = 0.27  # SOL origin-to-joint distance l_2 = d_2 (m), Table B.2
B_OFF = 0.031  # origin offset b (m), §4.3.1.5
MG_LM0, MG_LT0, MG_ALPHA0 = 0.045, 0.408, math.radians(17.0)  # Delp 1990, Table B.3
SOL_LM0, SOL_ALPHA0 = 0.030, math.radians(25.0)  # Table B.4


def expected_foot_angle():
    """φ from eq. 4.9 with l_mt,MG(0) = l_t0 + l_m0 cos α0 (eq. 4.10 at rest), by the cosine law."""
    rest = MG_LT0 + MG_LM0 * math.cos(MG_ALPHA0)
    psi = math.acos((D0**2 + L_MG**2 - rest**2) / (2 * D0 * L_MG))  # φ − φ_1
    return psi + math.atan(B_OFF / L_MG)


def expected_sol_lt0():
    """SOL l_t0 = l_mt,SOL(0) − l_m0 cos α0 with the tuned φ (eq. 4.9, φ_2 = atan(b / l_2))."""
    psi = expected_foot_angle() - math.atan(B_OFF / L_SOL)
    lmt = math.sqrt(D0**2 + L_SOL**2 - 2 * D0 * L_SOL * math.cos(psi))
    return lmt - SOL_LM0 * math.cos(SOL_ALPHA0)


def within(value, expected, rel):
    return abs(value - expected) <= rel * abs(expected)


@pytest.mark.parametrize("a", SOL_ACTIVATIONS)
def test_sol_equilibrium_theta_and_torque_match_table_5_1(sol, table_5_1, a):
    row = table_5_1[a]
    eq = sol.equilibrium(a)
    theta_deg = math.degrees(eq.state[0])
    assert within(theta_deg, row["theta_deg"], 0.03), (theta_deg, row["theta_deg"])
    assert within(eq.torque, row["torque_nm"], 0.03), (eq.torque, row["torque_nm"])
    # An equilibrium is at rest with the activation it was asked for.
    assert eq.state[1] == 0.0
    assert eq.state[3] == pytest.approx(a, abs=1e-12)
    assert eq.excitation[0] == pytest.approx(a, abs=1e-12)


@pytest.mark.parametrize("a", SOL_ACTIVATIONS)
def test_sol_equilibrium_fibre_and_tendon_stretch_match_table_5_1(sol, table_5_1, a):
    row = table_5_1[a]
    eq = sol.equilibrium(a)
    dl_sol_mm = (eq.state[2] - sol.params["sol_lm0"]) * 1e3
    tendon = sol.muscle_quantities(eq.state)["tendon_length"][0]
    dl_t_mm = (tendon - sol.params["sol_lt0"]) * 1e3
    assert abs(dl_sol_mm - row["dl_sol_mm"]) <= 0.6, (dl_sol_mm, row["dl_sol_mm"])
    assert abs(dl_t_mm - row["dlt_sol_mm"]) <= 0.6, (dl_t_mm, row["dlt_sol_mm"])


def test_mg_only_maximum_forward_sway_matches_section_5_1_3(table_5_1_mg_max):
    mg = swaygym.Model("MG")
    eq = mg.equilibrium(1.0)
    theta_deg = math.degrees(eq.state[0])
    assert within(theta_deg, table_5_1_mg_max["theta_deg"], 0.03), theta_deg
    assert within(eq.torque, table_5_1_mg_max["torque_nm"], 0.03), eq.torque
    # l_MG is reported to 3 decimals (0.036 m): within half a unit of the last digit.
    assert abs(eq.state[2] - table_5_1_mg_max["l_mg_m"]) <= 0.0005, eq.state[2]


@pytest.mark.parametrize("row_id", TABLE_5_2_ROWS)
def test_mg_sol_equilibrium_theta_matches_table_5_2(mg_sol, table_5_2, row_id):
    row = table_5_2[row_id]
    eq = mg_sol.equilibrium(row["a_mg"])
    theta_deg = math.degrees(eq.state[0])
    assert within(theta_deg, row["theta_deg"], 0.10), (theta_deg, row["theta_deg"])
    assert eq.excitation[0] == pytest.approx(row["a_mg"], abs=1e-12)
    # eq. 5.17: equal relative fibre lengths l_MG / l_MG,0 = l_SOL / l_SOL,0.
    p = mg_sol.params
    assert eq.state[2] / p["mg_lm0"] == pytest.approx(eq.state[3] / p["sol_lm0"], rel=1e-9)


def _all_equilibria():
    cases = [("SOL", a) for a in SOL_ACTIVATIONS] + [("MG", 1.0)]
    cases += [("MG+SOL", a) for a in (0.12, 0.24, 0.31, 0.39, 0.47, 0.64)]
    return cases


@pytest.mark.parametrize(("variant", "a"), _all_equilibria())
def test_equilibrium_torque_equals_toppling_torque(variant, a):
    """At rest the ankle torque balances the toppling torque ḡ sin θ (eq. 4.4 with θ̈ = 0)."""
    model = swaygym.Model(variant)
    eq = model.equilibrium(a)
    toppling = model.gbar * math.sin(eq.state[0])
    assert eq.torque == pytest.approx(toppling, rel=1e-9)
    assert model.ankle_torque(eq.state) == pytest.approx(toppling, rel=1e-9)
    # And the model is at rest there: every derivative vanishes.
    np.testing.assert_allclose(model.derivatives(eq.state, eq.excitation), 0.0, atol=1e-9)


def test_gbar_matches_the_torque_angle_ratio_of_table_5_1(sol, table_5_1):
    """Table 5.1 lists T_e = ḡ sin θ: its rows imply ḡ (up to their rounding)."""
    implied = [
        row["torque_nm"] / math.sin(math.radians(row["theta_deg"]))
        for a, row in table_5_1.items()
        if a > 0
    ]
    assert sol.gbar == pytest.approx(np.mean(implied), rel=0.01)


def test_tuned_foot_angle_follows_from_mg_rest_geometry():
    expected = expected_foot_angle()
    assert math.degrees(expected) == pytest.approx(153.6, abs=0.05)
    for variant in ("SOL", "MG", "MG+SOL"):
        phi = swaygym.Model(variant).params["foot_angle"]
        assert phi == pytest.approx(expected, rel=1e-9), variant


def test_tuned_sol_tendon_slack_length_follows_from_the_tuned_foot_angle():
    expected = expected_sol_lt0()
    assert expected == pytest.approx(0.283, abs=0.0005)
    for variant in ("SOL", "MG+SOL"):
        assert swaygym.Model(variant).params["sol_lt0"] == pytest.approx(expected, rel=1e-9)


@pytest.mark.parametrize(("variant", "muscle"), [("MG", "mg"), ("SOL", "sol")])
def test_rest_position_has_optimal_fibre_and_slack_tendon(variant, muscle):
    """§4.3.1.5: at θ = 0 with l_m = l_m0 the tendon is exactly at its slack length."""
    model = swaygym.Model(variant)
    p = model.params
    y = np.array([0.0, 0.0, p[f"{muscle}_lm0"], 0.0])
    q = model.muscle_quantities(y)
    lmt_rest = p[f"{muscle}_lt0"] + p[f"{muscle}_lm0"] * math.cos(p[f"{muscle}_alpha0"])
    assert q["mt_length"][0] == pytest.approx(lmt_rest, rel=1e-12)
    assert q["tendon_length"][0] == pytest.approx(p[f"{muscle}_lt0"], rel=1e-12)


def test_zero_activation_equilibrium_is_upright(sol, table_5_1):
    row = table_5_1[0.0]
    eq = sol.equilibrium(0.0)
    assert math.degrees(eq.state[0]) == pytest.approx(row["theta_deg"], abs=0.01)
    assert eq.torque == pytest.approx(row["torque_nm"], abs=0.01)


@pytest.mark.parametrize("a", SOL_ACTIVATIONS)
def test_zero_fibre_damping_keeps_the_table_5_1_equilibria(sol, table_5_1, a):
    """Equilibria do not depend on the fibre damping β (l̇_m = 0 there)."""
    undamped = swaygym.Model("SOL", fiber_damping=0.0)
    assert undamped.params["fiber_damping"] == 0.0
    row = table_5_1[a]
    eq = undamped.equilibrium(a)
    theta_deg = math.degrees(eq.state[0])
    assert within(theta_deg, row["theta_deg"], 0.03), theta_deg
    assert within(eq.torque, row["torque_nm"], 0.03), eq.torque
    dl_sol_mm = (eq.state[2] - undamped.params["sol_lm0"]) * 1e3
    assert abs(dl_sol_mm - row["dl_sol_mm"]) <= 0.6, dl_sol_mm
    np.testing.assert_allclose(eq.state, sol.equilibrium(a).state, rtol=1e-9, atol=1e-12)
