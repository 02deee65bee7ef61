"""Chapter 3: the seven active force-length models fitted by least squares.

The curves themselves live once, in the Rust core (``src/force_length.rs``: eqs. 3.2-3.7 and the
natural cubic spline of §3.2.5); :func:`evaluate` calls them through ``_core.force_length``,
vectorised over lengths, so there is no NumPy twin of any equation here. This module adds what
chapter 3 does with them:

- :func:`fit` fits one curve to (length, force) data by least squares, eq. 3.1, with
  :func:`scipy.optimize.least_squares` over the thesis's minimal parameter set (:data:`SPECS`),
  and reports RMSE (eq. 3.8), R² (eq. 3.9) and the fitted curve's optimal force f_m and length
  l_m (§3.3);
- :func:`simulated_data` draws the simulated sarcomere data of §3.2.8 from a NumPy generator;
- :func:`compare` fits all seven to one data set (one row of Table 3.1 or 3.2 per curve).

Differences from the thesis's Matlab (§3.2.11), each forced by something stated there:

- ``lsqcurvefit`` with Levenberg-Marquardt takes no bounds; here the trust-region-reflective
  method keeps the GHJ knot spacings positive, Kaufman's i_a in (0, 1) and Otten's ω > 0, and
  each fit is started from the thesis's own §A.2 fit rescaled to the data's peak (and, for the
  GHJ-knot curves, from the other two GHJ-knot fits as well); the best start is kept.
- Otten's ρ must be an integer (§3.2.2), which least squares cannot vary: it is held at the
  thesis's ρ = 2 and counted among the five parameters as Table 3.1 does.
- Kaufman's c_k acts only when i_a = 1 (eq. 3.4); every fit here has i_a < 1, so c_k is held at
  the thesis's 0.1 (its §A.2.0.6 value, which looks like an untouched start too). Of a_k, b_k
  and i_a only β = a_k(1 - 1/i_a) and ω = b_k(1 - i_a) are identifiable.
- The curves are those the muscle uses, so each is clipped at zero (and the polynomial held
  beyond its hump): the thesis fitted the unclipped formulas. On the data of §3.2.8, whose
  lengths stay inside every fitted curve's support, this changes little.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import least_squares

from swaygym import _core

#: Every curve the core has, in the order of chapter 3, then Thelen's (not fitted here).
CURVES: tuple[str, ...] = tuple(_core.force_length_names())
#: The seven curves of chapter 3.
CHAPTER_3: tuple[str, ...] = tuple(c for c in CURVES if c != "thelen")

#: Gravitational acceleration (m/s²) and myofibril cross-section (cm²) of §3.2.8. The thesis
#: prints 8.659e-7 cm², but a 1.05 µm diameter gives π (0.525e-4 cm)² = 8.659e-9 cm²
#: (8.659e-7 mm²); only that value puts the plateau of §A.2.0.1 (2.245e-7 N) at a frog fibre's
#: 2.64 kg/cm².
GRAVITY = 9.81
MYOFIBRIL_AREA_CM2 = np.pi * (0.5 * 1.05e-4) ** 2
#: Force (N) of a tension of 1 kg/cm² on one myofibril (§3.2.8).
NEWTON_PER_TENSION = GRAVITY * MYOFIBRIL_AREA_CM2
#: Unit of the thesis's force parameters and tables (§A.2, Tables 3.1, 3.2): 10⁻⁷ N.
FORCE_UNIT = 1e-7
#: σ of every noise sequence of §3.2.8 (parameters, lengths in µm, tensions in kg/cm²).
NOISE_STD = 0.13
#: §3.2.8: ten perturbed curves, twenty points each.
N_CURVES = 10
N_POINTS = 20


@dataclass(frozen=True)
class Spec:
    """A curve's least-squares parametrisation: its parameters' names, the power of length and
    of force in each parameter's unit (a parameter scales as L^a F^b when the data's
    lengths scale by L and forces by F), bounds, and which parameters the fit holds."""

    label: str
    equation: str
    names: tuple[str, ...]
    length_power: tuple[int, ...]
    force_power: tuple[int, ...]
    lower: tuple[float, ...]
    upper: tuple[float, ...]
    held: tuple[int, ...] = ()
    #: Parameter count as Table 3.1 gives it.
    count: int = 0


_GHJ_NAMES = ("d1", "d2", "d3", "d4", "d5", "f_a", "f_b")
_GHJ_BOUNDS = ((1e-3,) * 5 + (0.0, 0.0), (np.inf,) * 7)
_INF5 = (np.inf,) * 5

#: The thesis's minimal parameter sets (§3.2.1-3.2.7), in the order ``_core.force_length`` takes.
#: Units follow from the powers: on the sarcomere data, lengths (d_i, l_m, c_2, c_3) in µm,
#: forces (f_a, f_b, f_m, c_0, c_1) in N, b_k in N µm⁻ᵏ, the rest dimensionless. Defaults
#: (starting points) are the thesis's §A.2 fits, ``_core.force_length_params(name)``.
SPECS: dict[str, Spec] = {
    "ghj": Spec(
        "GHJ diagram",
        "3.2",
        _GHJ_NAMES,
        (1,) * 5 + (0, 0),
        (0,) * 5 + (1, 1),
        *_GHJ_BOUNDS,
        count=7,
    ),
    "asymmetric_gaussian": Spec(
        "Asym. Gaussian",
        "3.7",
        ("c0", "c1", "c2", "c3", "c4"),
        (0, 0, 1, 1, 0),
        (1, 1, 0, 0, 0),
        (0.0, 0.0, 0.0, -np.inf, -np.inf),
        _INF5,
        count=5,
    ),
    "bezier": Spec(
        "Bezier curve",
        "3.6",
        _GHJ_NAMES,
        (1,) * 5 + (0, 0),
        (0,) * 5 + (1, 1),
        *_GHJ_BOUNDS,
        count=7,
    ),
    "cubic_spline": Spec(
        "Cubic splines",
        "§3.2.5",
        _GHJ_NAMES,
        (1,) * 5 + (0, 0),
        (0,) * 5 + (1, 1),
        *_GHJ_BOUNDS,
        count=7,
    ),
    "kaufman": Spec(
        "Kaufman",
        "3.4",
        ("f_m", "l_m", "i_a", "a_k", "b_k", "c_k"),
        (0, 1, 0, 0, 0, 0),
        (1, 0, 0, 0, 0, 0),
        (0.0, 0.0, 0.01, -np.inf, 1e-6, -np.inf),
        (np.inf, np.inf, 0.999, np.inf, np.inf, np.inf),
        held=(5,),
        count=6,
    ),
    "polynomial": Spec(
        "Polynomial",
        "3.5",
        ("b4", "b3", "b2", "b1", "b0"),
        (-4, -3, -2, -1, 0),
        (1,) * 5,
        (-np.inf,) * 5,
        _INF5,
        count=5,
    ),
    "otten": Spec(
        "Otten",
        "3.3",
        ("f_m", "l_m", "beta", "omega", "rho"),
        (0, 1, 0, 0, 0),
        (1, 0, 0, 0, 0),
        (0.0, 0.0, -np.inf, 1e-6, 0.5),
        _INF5,
        held=(4,),
        count=5,
    ),
}
#: Table 3.1's order (by the thesis's RMSE on the GHJ data).
TABLE_ORDER = tuple(SPECS)


def evaluate(name: str, length, params=None) -> tuple[np.ndarray, np.ndarray]:
    """Value and slope of curve ``name`` at ``length`` (1-D): with ``params`` (the thesis's own,
    in :data:`SPECS` order) the raw curve, without them the normalised one the muscle uses."""
    p = None if params is None else np.asarray(params, float)
    return _core.force_length(name, np.atleast_1d(np.asarray(length, float)), p)


def optimum(name: str, params=None) -> tuple[float, float]:
    """(l_m, f_m): the optimal length and force of curve ``name`` (as :func:`evaluate`)."""
    p = None if params is None else np.asarray(params, float)
    return _core.force_length_optimum(name, p)


def thesis_params(name: str) -> np.ndarray:
    """The thesis's fit of curve ``name`` to its simulated data (§A.2), in µm and 10⁻⁷ N."""
    return np.array(_core.force_length_params(name))


def rescale(name: str, params, length: float, force: float) -> np.ndarray:
    """``params`` of the curve with lengths scaled by ``length`` and forces by ``force``."""
    s = SPECS[name]
    p = np.asarray(params, float)
    return p * length ** np.array(s.length_power, float) * force ** np.array(s.force_power, float)


def rmse(residuals) -> float:
    """eq. 3.8: sqrt(s(p)/n)."""
    r = np.asarray(residuals, float)
    return float(np.sqrt(np.mean(r**2)))


def r_squared(force, residuals) -> float:
    """eq. 3.9: 1 - SS_res/SS_tot."""
    force = np.asarray(force, float)
    r = np.asarray(residuals, float)
    return float(1.0 - np.sum(r**2) / np.sum((force - force.mean()) ** 2))


@dataclass(frozen=True)
class Fit:
    """One least-squares fit: the curve, its parameters (:data:`SPECS` order, data units), the
    goodness of fit, and the fitted curve's optimum."""

    name: str
    params: np.ndarray
    rmse: float
    r2: float
    f_m: float
    l_m: float
    count: int

    def __call__(self, length) -> np.ndarray:
        return evaluate(self.name, length, self.params)[0]


def _starts(name: str, length: np.ndarray, force: np.ndarray) -> list[np.ndarray]:
    """Starting points: the thesis's §A.2 fit (and for GHJ-knot curves the other two GHJ-knot
    fits; for the polynomial the unclipped quartic's linear least squares) moved to the data's
    peak."""
    top = force >= np.quantile(force, 0.8)
    l_peak, f_peak = float(np.mean(length[top])), float(np.mean(force[top]))
    if name == "polynomial":
        return [np.polyfit(length, force, 4)]
    sources = ["ghj", "cubic_spline", "bezier"] if SPECS[name].names == _GHJ_NAMES else [name]
    out = []
    for src in sources:
        p = thesis_params(src)
        lm, fm = optimum(src, p)
        out.append(rescale(name, p, l_peak / lm, f_peak / fm))
    return out


def fit(name: str, length, force, start=None) -> Fit:
    """Least-squares fit (eq. 3.1) of curve ``name`` to (``length``, ``force``) data; forces are
    scaled to order 1 inside, so any unit works. ``start`` overrides the starting points."""
    if name not in SPECS:
        valid = ", ".join(repr(c) for c in SPECS)
        raise ValueError(f"name = {name!r} is not a fitted curve; valid: {valid}")
    s = SPECS[name]
    length = np.asarray(length, float)
    force = np.asarray(force, float)
    scale = float(np.max(np.abs(force)))
    fs = force / scale
    held = np.array(s.held, int)
    free = np.array([i for i in range(len(s.names)) if i not in s.held], int)
    lo, hi = np.array(s.lower)[free], np.array(s.upper)[free]

    def residuals(x, base):
        p = base.copy()
        p[free] = x
        try:
            return evaluate(name, length, p)[0] - fs
        except ValueError:  # e.g. a quartic without a hump
            return np.full_like(fs, 1e3)

    starts = [np.asarray(start, float)] if start is not None else _starts(name, length, force)
    best = None
    for p0 in starts:
        base = rescale(name, p0, 1.0, 1.0 / scale)
        base[held] = np.asarray(p0, float)[held]
        x0 = np.clip(base[free], lo + 1e-9, hi - 1e-9)
        sol = least_squares(residuals, x0, bounds=(lo, hi), args=(base,), x_scale="jac")
        if best is None or sol.cost < best[0].cost:
            best = (sol, base)
    assert best is not None
    sol, base = best
    p = base.copy()
    p[free] = sol.x
    params = rescale(name, p, 1.0, scale)
    res = evaluate(name, length, params)[0] - force
    l_m, f_m = optimum(name, params)
    return Fit(name, params, rmse(res), r_squared(force, res), f_m, l_m, s.count)


def simulated_data(source: str, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """§3.2.8's simulated sarcomere data from ``source`` ("ghj" or "asymmetric_gaussian"):
    :data:`N_CURVES` variants of the thesis curve, each with N(0, 0.13²) noise on every one of
    its parameters (d_1..d_5 in µm and f_a, f_b as tensions in kg/cm² for the GHJ; c_0, c_1 in
    kg/cm², c_2, c_3 in µm and c_4 for the asymmetric Gaussian), each sampled at
    :data:`N_POINTS` lengths evenly spread over the GHJ's l_1..l_5 plus N(0, 0.13²) µm, with
    N(0, 0.13²) kg/cm² on each tension, which is then converted to force (N) by g and the
    myofibril's cross-section. Returns (lengths in µm, forces in N), 200 each.

    The generating curves are the thesis's §A.2.0.1 and §A.2.0.4 fits: the "original" curves
    the thesis perturbed are not printed, and its fits to the data should sit close to them.
    Knot spacings that the noise makes negative are reflected (|d|) so each variant stays a GHJ.
    """
    if source not in ("ghj", "asymmetric_gaussian"):
        raise ValueError(f"source = {source!r} must be 'ghj' or 'asymmetric_gaussian'")
    p0 = thesis_params(source)
    to_tension = FORCE_UNIT / NEWTON_PER_TENSION
    p0 = rescale(source, p0, 1.0, to_tension)
    ghj = thesis_params("ghj")
    knots = np.cumsum(ghj[:5])
    grid = np.linspace(knots[0], knots[-1], N_POINTS)
    lengths, forces = [], []
    for _ in range(N_CURVES):
        p = p0 + rng.normal(0.0, NOISE_STD, p0.size)
        if source == "ghj":
            p[:5] = np.abs(p[:5])
        lj = grid + rng.normal(0.0, NOISE_STD, N_POINTS)
        tension = evaluate(source, lj, p)[0] + rng.normal(0.0, NOISE_STD, N_POINTS)
        lengths.append(lj)
        forces.append(tension * NEWTON_PER_TENSION)
    return np.concatenate(lengths), np.concatenate(forces)


def compare(length, force, curves=CHAPTER_3) -> dict[str, Fit]:
    """Every curve of ``curves`` fitted to one data set."""
    return {name: fit(name, length, force) for name in curves}
