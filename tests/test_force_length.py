"""Chapter 3's force-length curves (src/force_length.rs through ``_core.force_length``) and their
least-squares fits (swaygym.force_length).

Expected values are independent of the code under test: finite differences, scipy's natural
cubic spline, numpy's interpolation and polynomial evaluation, eq. 3.6 sampled in its own
parameter t, the thesis's printed parameters (§A.2), and the thesis's claims about Tables 3.1
and 3.2. The fits run the core's own curves (there is no NumPy twin to drift from them); the
normalised curve the muscle uses is checked to be the thesis curve divided by its optimum.
"""

import numpy as np
import pytest
from scipy.interpolate import CubicSpline
from swaygym import _core, analysis
from swaygym import force_length as fl

LENGTHS = np.linspace(0.8, 4.0, 801)  # µm, beyond every §A.2 curve's support


def _knots(p):
    return np.cumsum(p[:5]), np.array([0.0, p[5], p[5] + p[6], p[5] + p[6], 0.0])


def test_every_curve_is_in_the_core_and_bad_names_are_named():
    assert fl.CHAPTER_3 == (
        "ghj",
        "otten",
        "kaufman",
        "polynomial",
        "cubic_spline",
        "bezier",
        "asymmetric_gaussian",
    )
    assert set(fl.SPECS) == set(fl.CHAPTER_3)
    with pytest.raises(ValueError, match=r'"spline".*"cubic_spline"'):
        fl.evaluate("spline", [1.0])
    with pytest.raises(ValueError, match="takes 7 parameters"):
        fl.evaluate("ghj", [1.0], [1.0, 2.0])
    with pytest.raises(ValueError, match="'thelen' is not a fitted curve"):
        fl.fit("thelen", LENGTHS, LENGTHS)


@pytest.mark.parametrize("name", fl.CURVES)
def test_slope_matches_finite_differences_away_from_knots(name):
    p = _core.force_length_params(name)
    f, df = fl.evaluate(name, LENGTHS, p)
    h = 1e-6
    fd = (fl.evaluate(name, LENGTHS + h, p)[0] - fl.evaluate(name, LENGTHS - h, p)[0]) / (2 * h)
    if name in ("ghj", "cubic_spline", "bezier"):
        kinks = _knots(p)[0]
    elif name == "polynomial":
        kinks = np.array([1.0519919, 3.5386352])  # its root and its right-hand minimum
    else:
        kinks = np.array([])
    away = np.all(np.abs(LENGTHS[:, None] - kinks[None, :]) > 1e-3, axis=1) if kinks.size else True
    np.testing.assert_allclose(df[away], fd[away], rtol=1e-5, atol=1e-6)
    assert np.count_nonzero(f > 0) > 300


@pytest.mark.parametrize("name", ["ghj", "cubic_spline", "bezier"])
def test_slope_at_a_knot_is_the_right_sided_one(name):
    """Documented in src/force_length.rs: at a knot the slope of the piece that starts there."""
    p = _core.force_length_params(name)
    h = 1e-7
    for k in _knots(p)[0]:
        f, df = fl.evaluate(name, [k], p)
        right = (fl.evaluate(name, [k + h], p)[0] - f) / h
        assert df[0] == pytest.approx(right[0], abs=1e-4), (name, k)
    # At the first knot the rising piece (not the zero outside), at the last the zero outside.
    lo, hi = _knots(p)[0][[0, -1]]
    assert fl.evaluate(name, [lo], p)[1][0] > 1.0
    assert fl.evaluate(name, [hi], p)[1][0] == 0.0


def test_ghj_is_numpys_interpolation_through_its_knots():
    p = _core.force_length_params("ghj")
    lk, fk = _knots(p)
    np.testing.assert_allclose(
        fl.evaluate("ghj", LENGTHS, p)[0], np.interp(LENGTHS, lk, fk), atol=1e-12
    )


def test_cubic_spline_is_scipys_natural_spline():
    p = _core.force_length_params("cubic_spline")
    lk, fk = _knots(p)
    inside = (LENGTHS >= lk[0]) & (LENGTHS < lk[-1])
    ref = CubicSpline(lk, fk, bc_type="natural")
    f, df = fl.evaluate("cubic_spline", LENGTHS[inside], p)
    np.testing.assert_allclose(f, np.maximum(ref(LENGTHS[inside]), 0.0), atol=1e-12)
    np.testing.assert_allclose(df, ref(LENGTHS[inside], 1), atol=1e-10)
    assert np.all(fl.evaluate("cubic_spline", LENGTHS[~inside], p)[0] == 0.0)


def test_bezier_is_eq_3_6_sampled_in_t():
    """Eq. 3.6 evaluated in its own parameter t: the curve passes through every (l(t), f(t))."""
    p = _core.force_length_params("bezier")
    lk, fk = _knots(p)
    pts = np.zeros((9, 2))
    pts[0::2] = np.c_[lk, fk]
    pts[1::2] = 0.5 * (pts[0:-1:2] + pts[2::2])
    t = np.linspace(0.0, 1.0, 51)[:, None]
    curve = [pts[0] + t * (pts[1] - pts[0])]
    for i in (1, 3, 5):
        a, b, c = pts[i], pts[i + 1], pts[i + 2]
        curve.append((1 - t) ** 2 * a + 2 * t * (1 - t) * b + t**2 * c)
    curve.append(pts[7] + t * (pts[8] - pts[7]))
    lt, ft = np.concatenate(curve).T
    keep = lt < lk[-1]
    np.testing.assert_allclose(fl.evaluate("bezier", lt[keep], p)[0], ft[keep], atol=1e-12)


def test_polynomial_is_the_quartic_on_its_hump_and_held_beyond():
    b = _core.force_length_params("polynomial")
    roots = np.sort(np.roots(np.polyder(b)).real)
    lo = np.max(np.roots(b).real[np.roots(b).real < roots[1]])
    inside = (LENGTHS > lo) & (LENGTHS < roots[2])
    np.testing.assert_allclose(
        fl.evaluate("polynomial", LENGTHS[inside], b)[0], np.polyval(b, LENGTHS[inside]), rtol=1e-12
    )
    # Beyond the right-hand minimum (3.54 µm, 0.35) the value is held there, slope 0.
    f, df = fl.evaluate("polynomial", [3.8, 4.0], b)
    np.testing.assert_allclose(f, np.polyval(b, roots[2]), rtol=1e-9)
    assert np.all(df == 0.0)
    # golden-section search on a flat top: l_m to √ε relative
    assert fl.optimum("polynomial", b)[0] == pytest.approx(roots[1], abs=1e-7)


@pytest.mark.parametrize("name", fl.CURVES)
def test_the_muscles_curve_is_the_thesis_fit_over_its_own_optimum(name):
    """f̄(l̃) = f(l_m l̃)/f_m (§3.3): f̄(1) = 1 is the peak (the asymmetric Gaussian keeps the
    thesis's rounded f_m = 2.300, l_m = 2.052 of §A.2.0.4)."""
    p = _core.force_length_params(name)
    if name == "asymmetric_gaussian":
        lm, fm = 2.052, 2.300
    elif name == "thelen":
        lm, fm = 1.0, 1.0
    else:
        lm, fm = fl.optimum(name, p)
        grid = np.linspace(0.5, 4.0, 20001) if name != "thelen" else LENGTHS
        assert fm == pytest.approx(fl.evaluate(name, grid, p)[0].max(), rel=1e-6)
    x = np.linspace(0.3, 1.9, 161)
    np.testing.assert_allclose(
        fl.evaluate(name, x)[0], fl.evaluate(name, lm * x, p)[0] / fm, rtol=1e-9, atol=1e-12
    )


def test_table_3_1_optima_of_the_thesis_fits():
    """f_m (10⁻⁷ N) and l_m (µm) of Table 3.1 from §A.2's parameters, where they agree (the
    spline's and the polynomial's do not: docs/force_length.md)."""
    for name, f_m, l_m in [
        ("ghj", 2.25, 2.13),
        ("asymmetric_gaussian", 2.30, 2.05),
        ("bezier", 2.27, 2.15),
        ("kaufman", 2.36, 1.98),
        ("otten", 2.24, 2.01),
    ]:
        lm, fm = fl.optimum(name, _core.force_length_params(name))
        assert fm == pytest.approx(f_m, abs=0.011), name
        if name == "ghj":
            # the plateau's centre (l_3 + l_4)/2 = 2.086 µm; Table 3.1 prints 2.13
            assert lm == pytest.approx(2.086, abs=1e-3)
        elif name == "asymmetric_gaussian":
            assert lm == pytest.approx(2.041, abs=1e-3)  # c_2 (§A.1: l_m = c_2)
        else:
            assert lm == pytest.approx(l_m, abs=0.011), name


def test_goodness_of_fit_is_eqs_3_8_and_3_9():
    force = np.array([1.0, 2.0, 3.0, 4.0])
    res = np.array([0.5, -0.5, 0.5, -0.5])
    assert fl.rmse(res) == 0.5
    assert fl.r_squared(force, res) == pytest.approx(1 - 1.0 / 5.0)


# Perturbed but physiological parameters (µm, 10⁻⁷ N), inside each curve's bounds, so that the
# fit starts away from the truth.
TRUTH = {
    "ghj": [1.2, 0.5, 0.3, 0.25, 1.4, 1.9, 0.35],
    "cubic_spline": [1.0, 0.3, 0.2, 1.4, 0.9, 0.6, 0.6],
    "bezier": [1.1, 0.55, 0.35, 0.3, 1.3, 1.9, 0.3],
    "asymmetric_gaussian": [0.16, 2.5, 2.0, 0.45, 0.22],
    "polynomial": [0.34, -2.6, 5.3, -0.40, -2.85],
    "otten": [2.3, 2.05, 0.3, 0.13, 2.0],
    "kaufman": [2.3, 2.0, 0.8, 2.0, 1.0, 0.1],
}


@pytest.mark.parametrize("name", fl.CHAPTER_3)
def test_fit_recovers_a_known_curve_from_data_with_small_noise(name):
    truth = np.array(TRUTH[name])
    rng = np.random.default_rng(7)
    length = np.sort(rng.uniform(1.1, 3.6, 120))
    # Small noise: 0.02% of the peak. (At 0.2% the fits still reach the truth's RMSE, but the
    # quartic's coefficients and the spline's knots are then only determined to ~10%.)
    exact = fl.evaluate(name, length, truth)[0] * 1e-7
    force = exact + rng.normal(0, 0.0005e-7, length.size)
    res = fl.fit(name, length, force)
    assert res.rmse <= fl.rmse(exact - force) * 1.0001
    got = res.params.copy()
    got[np.array(fl.SPECS[name].force_power) == 1] /= 1e-7
    if name == "kaufman":
        # Only f_m, l_m, β = a_k(1 − 1/i_a) and ω = b_k(1 − i_a) are identifiable (eq. 3.4).
        def reduce(p):
            return np.array([p[0], p[1], p[3] * (1 - 1 / p[2]), p[4] * (1 - p[2])])

        got, truth = reduce(got), reduce(truth)
    np.testing.assert_allclose(got, truth, rtol=0.03, atol=0.01)
    assert res.r2 > 0.99999


def test_simulated_data_follow_section_3_2_8():
    l1, f1 = fl.simulated_data("ghj", np.random.default_rng(3))
    l2, f2 = fl.simulated_data("ghj", np.random.default_rng(3))
    l3, _ = fl.simulated_data("ghj", np.random.default_rng(4))
    assert l1.shape == f1.shape == (200,)
    np.testing.assert_array_equal(l1, l2)
    np.testing.assert_array_equal(f1, f2)
    assert not np.array_equal(l1, l3)
    # 1 kg/cm² on a 1.05 µm myofibril: 9.81 m/s² × π (0.525 µm)² = 8.4945e-8 N
    assert fl.NEWTON_PER_TENSION == pytest.approx(8.4945e-8, rel=1e-4)
    # Forces of the order of §A.2's fits (10⁻⁷ N): the plateau near 2.2e-7 N
    assert 1.8e-7 < np.quantile(f1, 0.9) < 3.2e-7
    # Lengths about the GHJ's l_1..l_5 = 1.157..3.644 µm, with 0.13 µm noise
    assert 0.6 < l1.min() < 1.2 and 3.6 < l1.max() < 4.2
    la, fa = fl.simulated_data("asymmetric_gaussian", np.random.default_rng(3))
    assert la.shape == fa.shape == (200,)
    with pytest.raises(ValueError, match="otten"):
        fl.simulated_data("otten", np.random.default_rng(0))


SEEDS = 50


@pytest.fixture(scope="module")
def tables():
    """Median RMSE of every curve over seeds 0..49 of each §3.2.8 data set, and on how many
    seeds each curve fits best."""
    out = {}
    for source in ("ghj", "asymmetric_gaussian"):
        rmse = {name: [] for name in fl.CHAPTER_3}
        for seed in range(SEEDS):
            length, force = fl.simulated_data(source, np.random.default_rng(seed))
            for name, res in fl.compare(length, force).items():
                rmse[name].append(res.rmse)
        out[source] = {name: float(np.median(v)) for name, v in rmse.items()}
        best = np.argmin(np.array(list(rmse.values())), axis=0)
        out[source + "_wins"] = {n: int(np.sum(best == i)) for i, n in enumerate(rmse)}
    return out


@pytest.mark.slow
def test_table_3_1_all_seven_medians_lie_within_10_percent(tables):
    """Table 3.1: the seven RMSEs span 0.270-0.289 (7%); §3.3: 'not a major difference'."""
    med = tables["ghj"]
    assert max(med.values()) / min(med.values()) < 1.10


@pytest.mark.slow
def test_table_3_1_ghj_and_asymmetric_gaussian_are_within_half_a_percent_of_the_best(tables):
    """§3.3: GHJ and the asymmetric Gaussian fit best, 0.37% apart. Here both lie within 0.5%
    of the lowest median (the natural cubic spline's, by 0.005% and 0.07%: docs/force_length.md)."""
    med = tables["ghj"]
    best = min(med.values())
    assert med["ghj"] < 1.005 * best
    assert med["asymmetric_gaussian"] < 1.005 * best
    # and both beat the three the thesis ranks last
    for other in ("kaufman", "polynomial", "otten"):
        assert max(med["ghj"], med["asymmetric_gaussian"]) < med[other]


@pytest.mark.slow
@pytest.mark.xfail(
    strict=True,
    reason="the natural cubic spline's median RMSE is 0.005% below the asymmetric Gaussian's and "
    "0.07% below the GHJ's here (docs/force_length.md)",
)
def test_table_3_1_ghj_and_asymmetric_gaussian_have_the_two_lowest_medians(tables):
    med = tables["ghj"]
    assert set(sorted(med, key=med.get)[:2]) == {"ghj", "asymmetric_gaussian"}


@pytest.mark.slow
@pytest.mark.xfail(
    strict=True,
    reason="the natural cubic spline's median RMSE is 0.55% below the asymmetric Gaussian's on "
    "its own data here (docs/force_length.md)",
)
def test_table_3_2_asymmetric_gaussian_has_the_lowest_median(tables):
    med = tables["asymmetric_gaussian"]
    assert min(med, key=med.get) == "asymmetric_gaussian"


@pytest.mark.slow
def test_table_3_2_asymmetric_gaussian_beats_every_curve_but_the_spline(tables):
    med = tables["asymmetric_gaussian"]
    for other in ("otten", "ghj", "kaufman", "polynomial", "bezier"):
        assert med["asymmetric_gaussian"] < med[other], other


def test_the_analysis_cli_prints_chapter_3_and_writes_fig_3_8(tmp_path, capsys):
    analysis.main(
        ["--section", "chapter3", "--seeds", "2", "--no-progress", "--plots", str(tmp_path)]
    )
    text = capsys.readouterr().out
    assert "Table 3.1 - GHJ data" in text and "Table 3.2" in text
    assert "median over 2 seeds" in text
    assert "(thesis: 7.0%)" in text and "(thesis: 14.5%)" in text
    for name in fl.CURVES:
        assert name in text  # a row of the a = 0.5 equilibrium shift
    assert (tmp_path / "fig_3_8_force_length_fits.png").stat().st_size > 10_000


@pytest.mark.slow
def test_table_3_1_ghj_fits_its_own_data_best_most_often(tables):
    """§3.3: 'the GHJ function best fits the simulated data generated from the original GHJ
    model' (one draw there); here the GHJ has the lowest RMSE on more seeds than any other."""
    wins = tables["ghj_wins"]
    assert max(wins, key=lambda n: wins[n]) == "ghj"
    assert sum(wins.values()) == SEEDS
