"""Model.linearize against finite differences of Model.derivatives, eigenvalues and rank.

The right-hand side is not differentiable everywhere at an equilibrium, so the reference Jacobian is
built row by row with the difference that matches the thesis's definition:

- θ and θ̇ rows: central differences (smooth).
- activation rows (eq. 4.15-4.16): ȧ has a kink at u = a. Branch "activation" is the side u > a,
  so a is perturbed downwards and u upwards; "deactivation" is u ≤ a: a upwards, u downwards.
  One-sided second-order differences.
- fibre-length rows: the force-velocity curve of eq. 4.12 has a kink at l̇_m = 0 (the lengthening
  slope is twice the shortening slope there), and an equilibrium sits exactly on it. Eq. 4.12 puts
  l̇_m = 0 on the shortening branch and App. D eq. D.6 linearises with the shortening slope
  ∂f_m/∂l̇_m = aηf_l(a_f + 1)/(a_f s(a)), so each column is differenced on the side on which the
  perturbed fibre velocity is ≤ 0. (A central difference averages the two slopes and matches
  neither side; it cannot be the reference.)
"""

import numpy as np
import pytest
import swaygym

H = 1e-6

LIN_CASES = [("SOL", a) for a in (0.2, 0.4, 0.6, 0.8)] + [("MG+SOL", a) for a in (0.12, 0.47)]
BRANCHES = ["activation", "deactivation"]


def _one_sided(f, x, step, f0):
    """Second-order one-sided derivative of f along the direction `step` (signed)."""
    h = np.linalg.norm(step) * np.sign(step.sum())
    return (-3.0 * f0 + 4.0 * f(x + step) - f(x + 2.0 * step)) / (2.0 * h)


def reference_jacobian(model, y, u, branch):
    """(A, B) from finite differences of model.derivatives, following the rules above."""
    y = np.asarray(y, dtype=float)
    u = np.asarray(u, dtype=float)
    n, m = len(y), len(u)
    fibre_rows = range(2, 2 + m)
    act_rows = range(2 + m, 2 + 2 * m)
    # direction of a along the branch; "auto" at u = a is eq. 4.15's u <= a (deactivation) case
    a_sign = -1.0 if branch == "activation" else 1.0
    u_sign = -a_sign

    def fy(x):
        return np.asarray(model.derivatives(x, u))

    def fu(v):
        return np.asarray(model.derivatives(y, v))

    f0 = fy(y)
    a_ref = np.zeros((n, n))
    for j in range(n):
        e = np.zeros(n)
        e[j] = H * max(1.0, abs(y[j]))
        fp, fm = fy(y + e), fy(y - e)
        central = (fp - fm) / (2.0 * e[j])
        forward = _one_sided(fy, y, e, f0)
        backward = _one_sided(fy, y, -e, f0)
        col = central.copy()
        for i in fibre_rows:
            # the side on which the fibre shortens (or stays), eq. 4.12's l̇_m <= 0 branch
            col[i] = forward[i] if fp[i] <= 0.0 else backward[i]
        if j in act_rows:
            one = forward if a_sign > 0 else backward
            for i in act_rows:
                col[i] = one[i]
        a_ref[:, j] = col
    b_ref = np.zeros((n, m))
    for j in range(m):
        e = np.zeros(m)
        e[j] = u_sign * H
        b_ref[:, j] = _one_sided(fu, u, e, f0)
    return a_ref, b_ref


def _linearization(variant, a, branch):
    model = swaygym.Model(variant)
    eq = model.equilibrium(a)
    a_mat, b_mat = model.linearize(eq.state, eq.excitation, branch=branch)
    a_ref, b_ref = reference_jacobian(model, eq.state, eq.excitation, branch)
    return model, eq, a_mat, b_mat, a_ref, b_ref


def _assert_rows_close(actual, expected, rows):
    scale = np.max(np.abs(expected))
    np.testing.assert_allclose(actual[rows], expected[rows], rtol=1e-5, atol=1e-8 * scale)


@pytest.mark.parametrize("branch", BRANCHES + ["auto"])
@pytest.mark.parametrize(("variant", "a"), LIN_CASES)
def test_linearize_mechanics_and_activation_rows_match_finite_differences(variant, a, branch):
    """ "auto" at u = a is eq. 4.15's u <= a case, i.e. the deactivation branch."""
    model, eq, a_mat, b_mat, a_ref, b_ref = _linearization(variant, a, branch)
    if branch == "auto":
        branch = "deactivation"
    m = len(eq.excitation)
    rows = [0, 1] + list(range(2 + m, 2 + 2 * m))
    _assert_rows_close(a_mat, a_ref, rows)
    np.testing.assert_allclose(b_mat, b_ref, rtol=1e-6, atol=1e-9)
    # eq. 4.15 at u = a: ∂ȧ/∂a = −1/τ with τ_a(0.5 + 1.5a) or τ_d/(0.5 + 1.5a).
    p = model.params
    for k, muscle in enumerate(model.muscles):
        ak = eq.state[2 + m + k]
        if branch == "activation":
            rate = 1.0 / (p[f"{muscle}_tau_a"] * (0.5 + 1.5 * ak))
        else:
            rate = (0.5 + 1.5 * ak) / p[f"{muscle}_tau_d"]
        assert a_mat[2 + m + k, 2 + m + k] == pytest.approx(-rate, rel=1e-12)
        assert b_mat[2 + m + k, k] == pytest.approx(rate, rel=1e-12)


@pytest.mark.parametrize("branch", BRANCHES)
@pytest.mark.parametrize(("variant", "a"), LIN_CASES)
def test_linearize_fibre_rows_match_finite_differences_on_the_shortening_branch(variant, a, branch):
    """The l_m rows use eq. 4.12's l̇_m <= 0 slope at l̇_m = 0 (eq. D.6), whatever the branch."""
    _, eq, a_mat, _, a_ref, _ = _linearization(variant, a, branch)
    m = len(eq.excitation)
    _assert_rows_close(a_mat, a_ref, list(range(2, 2 + m)))


def test_sol_open_loop_at_a02_has_exactly_one_unstable_eigenvalue(sol):
    eq = sol.equilibrium(0.2)
    a_mat, _ = sol.linearize(eq.state, eq.excitation)
    ev_np = np.linalg.eigvals(a_mat)
    ev_sg = np.asarray(swaygym.eigenvalues(a_mat))
    assert np.count_nonzero(ev_np.real > 0) == 1
    assert np.count_nonzero(ev_sg.real > 0) == 1
    key = np.lexsort
    ev_np = ev_np[key((ev_np.imag, ev_np.real))]
    ev_sg = ev_sg[key((ev_sg.imag, ev_sg.real))]
    np.testing.assert_allclose(ev_sg, ev_np, rtol=1e-9, atol=1e-9)


def test_eigenvalues_agree_with_numpy_on_a_random_matrix():
    rng = np.random.default_rng(7)
    mat = rng.standard_normal((6, 6))
    ev_np = np.sort_complex(np.linalg.eigvals(mat))
    ev_sg = np.sort_complex(np.asarray(swaygym.eigenvalues(mat)))
    np.testing.assert_allclose(ev_sg, ev_np, rtol=1e-9, atol=1e-12)


def numpy_controllability_rank(a_mat, b_mat):
    """Rank of [B, AB, ..., A^(n-1)B] with unit-norm columns and then unit-norm rows."""
    n = a_mat.shape[0]
    blocks, blk = [], b_mat.copy()
    for _ in range(n):
        blocks.append(blk)
        blk = a_mat @ blk
    c = np.hstack(blocks)
    cn = np.linalg.norm(c, axis=0)
    c = c / np.where(cn > 0, cn, 1.0)
    rn = np.linalg.norm(c, axis=1, keepdims=True)
    c = c / np.where(rn > 0, rn, 1.0)
    return int(np.linalg.matrix_rank(c))


@pytest.mark.parametrize(("variant", "a"), [("SOL", 0.2), ("SOL", 0.8), ("MG+SOL", 0.47)])
def test_controllability_rank_is_full_and_matches_numpy(variant, a):
    model = swaygym.Model(variant)
    eq = model.equilibrium(a)
    a_mat, b_mat = model.linearize(eq.state, eq.excitation)
    n = a_mat.shape[0]
    assert numpy_controllability_rank(a_mat, b_mat) == n
    assert swaygym.controllability_rank(a_mat, b_mat) == n


def test_controllability_rank_detects_an_uncontrollable_mode(sol):
    """Append a decoupled, unactuated state: numpy and swaygym both lose exactly one rank."""
    eq = sol.equilibrium(0.2)
    a_mat, b_mat = sol.linearize(eq.state, eq.excitation)
    a_big = np.zeros((5, 5))
    a_big[:4, :4] = a_mat
    a_big[4, 4] = -1.0
    b_big = np.vstack([b_mat, np.zeros((1, 1))])
    assert numpy_controllability_rank(a_big, b_big) == 4
    assert swaygym.controllability_rank(a_big, b_big) == 4
