"""swaygym.lqr / swaygym.care against scipy.linalg.solve_continuous_are."""

import numpy as np
import pytest
import scipy.linalg
import swaygym


def random_spd(rng, n):
    m = rng.standard_normal((n, n))
    return m @ m.T + 0.1 * np.eye(n)


def _system(name):
    if name == "random":
        rng = np.random.default_rng(2024)
        a_mat = rng.standard_normal((5, 5))
        b_mat = rng.standard_normal((5, 2))
        # open-loop unstable, and stabilisable because it is controllable
        assert np.max(np.linalg.eigvals(a_mat).real) > 0
        ctrb = np.hstack([np.linalg.matrix_power(a_mat, k) @ b_mat for k in range(5)])
        assert np.linalg.matrix_rank(ctrb) == 5
        return a_mat, b_mat
    variant, a = name
    model = swaygym.Model(variant)
    eq = model.equilibrium(a)
    return model.linearize(eq.state, eq.excitation)


SYSTEMS = [("SOL", 0.2), ("SOL", 0.8), ("MG+SOL", 0.12), ("MG+SOL", 0.47), "random"]
IDS = ["SOL-0.2", "SOL-0.8", "MG+SOL-0.12", "MG+SOL-0.47", "random"]


def _weights(kind, n, m):
    if kind == "identity":
        return np.eye(n), np.eye(m)
    rng = np.random.default_rng(n * 10 + m)
    return random_spd(rng, n), random_spd(rng, m)


@pytest.mark.parametrize("weights", ["identity", "random-spd"])
@pytest.mark.parametrize("system", SYSTEMS, ids=IDS)
def test_lqr_gain_and_care_match_scipy(system, weights):
    a_mat, b_mat = _system(system)
    n, m = b_mat.shape
    q, r = _weights(weights, n, m)
    p_ref = scipy.linalg.solve_continuous_are(a_mat, b_mat, q, r)
    k_ref = np.linalg.solve(r, b_mat.T @ p_ref)

    k = swaygym.lqr(a_mat, b_mat, q, r)
    assert k.shape == (m, n)
    np.testing.assert_allclose(k, k_ref, rtol=1e-6, atol=1e-8 * np.max(np.abs(k_ref)))

    p = swaygym.care(a_mat, b_mat, q, r)
    assert p.shape == (n, n)
    np.testing.assert_allclose(p, p_ref, rtol=1e-6, atol=1e-8 * np.max(np.abs(p_ref)))
    # P is the stabilising solution: symmetric and A − B K Hurwitz.
    np.testing.assert_allclose(p, p.T, rtol=0, atol=1e-9 * np.max(np.abs(p_ref)))
    assert np.max(np.linalg.eigvals(a_mat - b_mat @ k).real) < 0


def _bad_lqr_inputs():
    a_mat = np.array([[0.0, 1.0], [2.0, -1.0]])
    b_mat = np.array([[0.0], [1.0]])
    q, r = np.eye(2), np.eye(1)
    nan_a = a_mat.copy()
    nan_a[1, 0] = np.nan
    nan_b = b_mat.copy()
    nan_b[1, 0] = np.nan
    b2 = np.array([[0.0, 1.0], [1.0, 0.0]])
    return {
        "A not square": (np.zeros((2, 3)), b_mat, q, r),
        "B wrong rows": (a_mat, np.zeros((3, 1)), q, r),
        "Q wrong size": (a_mat, b_mat, np.eye(3), r),
        "R wrong size": (a_mat, b_mat, q, np.eye(2)),
        "NaN in A": (nan_a, b_mat, q, r),
        "NaN in B": (a_mat, nan_b, q, r),
        "NaN in Q": (a_mat, b_mat, np.full((2, 2), np.nan), r),
        "inf in R": (a_mat, b_mat, q, np.array([[np.inf]])),
        "R negative": (a_mat, b_mat, q, -np.eye(1)),
        "R zero": (a_mat, b_mat, q, np.zeros((1, 1))),
        "R indefinite": (a_mat, b2, q, np.diag([1.0, -1.0])),
        "R not symmetric": (a_mat, b2, q, np.array([[1.0, 2.0], [0.0, 1.0]])),
    }


BAD = _bad_lqr_inputs()


@pytest.mark.parametrize("func", [swaygym.lqr, swaygym.care], ids=["lqr", "care"])
@pytest.mark.parametrize("case", list(BAD))
def test_lqr_and_care_reject_bad_inputs(func, case):
    with pytest.raises(ValueError):
        func(*BAD[case])


def test_lqr_rejects_an_unstabilisable_pair():
    """x2 is unstable (eigenvalue +1) and not actuated: no stabilising CARE solution exists."""
    a_mat = np.eye(2)
    b_mat = np.array([[1.0], [0.0]])
    with pytest.raises(ValueError):
        swaygym.lqr(a_mat, b_mat, np.eye(2), np.eye(1))
