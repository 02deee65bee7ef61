"""Whether a policy controls its MG intermittently, measured against chance.

The thesis's switching law (Mohammed (2017), eq. 6.1) turns the MG on and off:
s = H(k_p (θ − θ_ref − θ_0) + k_d θ̇), H(0) = 1. A policy "switches its MG intermittently" when
eq. 6.1, fitted to its MG on/off series (:func:`fit_switching_law`, as Ch. 6's GA fit, §6.1.2,
with differential evolution), explains that series, the MG is really switched (neither always on
nor always off), at a rate of sustained phases (neither a one-off nor chatter at the control
rate), and the policy stands.

The agreement of the fit (the fraction of steps where the fitted law equals the series) is not
enough by itself: the constant laws (k_p = k_d = 0 gives H(0) = 1, always on) lie inside the fit's
bounds, so an MG that is on 90% of the time at random agrees with "always on" 90% of the time.
The criterion therefore measures agreement

- against chance, with Cohen's κ (Cohen 1960) = (p_o − p_e) / (1 − p_e), p_o the agreement and
  p_e = d ŝ + (1 − d)(1 − ŝ) the agreement expected of two independent series with the MG's duty d
  and the fitted law's duty ŝ (κ = 0 for any constant law), and
- against the better constant law, whose agreement is max(d, 1 − d): the fit must beat it by
  :data:`CRITERION` ``["gain"]`` (as a fraction of what is left, (p_o − c) / (1 − c)).

:data:`CRITERION` holds the thresholds; :func:`sensitivity` recomputes the verdicts with each
threshold moved by ±20%.

>>> import numpy as np
>>> rng = np.random.default_rng(0)
>>> theta, omega = rng.normal(0, 0.01, (2, 1, 2000))
>>> on = rng.random((1, 2000)) < 0.9  # on 90% of the time, whatever the state
>>> row = assess(theta, omega, on, theta_ref=0.0, dt=0.01, fell=np.zeros(1, bool), maxiter=20)
>>> row["agreement"] > 0.85, abs(row["kappa"]) < 0.1, row["intermittent"]
(True, True, False)
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
import numpy.typing as npt
from scipy.optimize import differential_evolution

from swaygym.controllers import switching_law

__all__ = [
    "BOUNDS",
    "CRITERION",
    "SENSITIVITY_FACTORS",
    "assess",
    "cohen_kappa",
    "fit_switching_law",
    "intermittent",
    "sensitivity",
    "switch_rate",
]

#: Search bounds of the fit: k_p, k_d ∈ [0, 5] (1/rad, s/rad; only their ratio is identified),
#: θ_0 ∈ [−0.02, 0.02] rad (the search box of the harness's fits before it used this module).
BOUNDS = ((0.0, 5.0), (0.0, 5.0), (-0.02, 0.02))

#: The thresholds of intermittent MG control (protocol v1):
#:
#: - ``agreement``: the fitted eq. 6.1 equals the series on at least 85% of the steps (as the
#:   harness's criterion so far);
#: - ``kappa``: Cohen's κ ≥ 0.6, "substantial" agreement beyond chance (Landis and Koch 1977);
#: - ``gain``: the fit removes at least half of the better constant law's disagreement;
#: - ``duty``: the MG is on 5-95% of the time;
#: - ``rate``: 0.5-10 switches per second (the thesis's laws switch 1.4-3.9 times a second on
#:   these tasks; 100 Hz chatter or a single switch is not intermittent control);
#: - ``fall_rate``: the policy falls in fewer than half of the episodes.
CRITERION: dict[str, Any] = {
    "agreement": 0.85,
    "kappa": 0.6,
    "gain": 0.5,
    "duty": (0.05, 0.95),
    "rate": (0.5, 10.0),
    "fall_rate": 0.5,
}
#: Factors applied to one threshold at a time in :func:`sensitivity` (±20%).
SENSITIVITY_FACTORS = (0.8, 1.2)

FloatArray = npt.NDArray[np.float64]


def cohen_kappa(a: npt.ArrayLike, b: npt.ArrayLike) -> float:
    """Cohen's κ of two binary series: (p_o − p_e) / (1 − p_e); 0 where p_e = 1 (both constant
    and equal: no agreement beyond chance can be shown), NaN for empty series."""
    x = np.asarray(a, dtype=np.bool_).ravel()
    y = np.asarray(b, dtype=np.bool_).ravel()
    if x.shape != y.shape:
        raise ValueError(f"series of {x.size} and {y.size} samples: give equal lengths")
    if x.size == 0:
        return math.nan
    po = float(np.mean(x == y))
    px, py = float(x.mean()), float(y.mean())
    pe = px * py + (1.0 - px) * (1.0 - py)
    return 0.0 if pe >= 1.0 else (po - pe) / (1.0 - pe)


def _finite_samples(
    theta: npt.ArrayLike, omega: npt.ArrayLike, mg_on: npt.ArrayLike, theta_ref: npt.ArrayLike
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """θ, θ̇, the on/off series and θ_ref as flat arrays of the samples where all four are finite;
    shapes that differ, no finite sample or a series that is not 0/1 raise ``ValueError``."""
    th = np.asarray(theta, dtype=np.float64)
    om = np.asarray(omega, dtype=np.float64)
    on = np.asarray(mg_on, dtype=np.float64)
    if not (th.shape == om.shape == on.shape):
        raise ValueError(
            f"theta {th.shape}, omega {om.shape} and mg_on {on.shape} must have the same shape"
        )
    ref = np.broadcast_to(np.asarray(theta_ref, dtype=np.float64), th.shape).ravel()
    th, om, on = th.ravel(), om.ravel(), on.ravel()
    ok = np.isfinite(th) & np.isfinite(om) & np.isfinite(on) & np.isfinite(ref)
    th, om, on, ref = th[ok], om[ok], on[ok], ref[ok]
    if th.size == 0:
        raise ValueError("no finite samples to fit")
    if np.any((on != 0.0) & (on != 1.0)):
        raise ValueError("mg_on must be binary (bool or 0/1)")
    return th, om, on, ref


def fit_switching_law(
    theta: npt.ArrayLike,
    omega: npt.ArrayLike,
    mg_on: npt.ArrayLike,
    theta_ref: npt.ArrayLike = 0.0,
    seed: int = 0,
    maxiter: int = 200,
    popsize: int = 30,
) -> dict[str, float]:
    """Fit (k_p, k_d, θ_0) of eq. 6.1 to the binary series ``mg_on`` by differential evolution,
    minimising the mismatch fraction (eq. 6.2's squared error on 0/1 data).

    Args:
        theta, omega: θ (rad) and θ̇ (rad/s) the policy saw, any shape (NaN samples dropped).
        mg_on: The MG's on/off series (bool or 0/1), the same shape.
        theta_ref: θ_ref (rad), a scalar or one per sample.
        seed, maxiter, popsize: The differential evolution's seed and budget.

    Returns:
        ``kp``, ``kd``, ``theta0``, ``agreement``, ``n`` (samples), ``duty`` (of the series),
        ``law_duty`` (of the fitted law), ``kappa``, ``best_constant`` (max(d, 1 − d)),
        ``gain`` ((agreement − best_constant) / (1 − best_constant)), ``kp_over_kd``
        (−(the boundary's slope) in the (θ, θ̇) plane; ∞ for k_d = 0).
    """
    th, om, on, ref = _finite_samples(theta, omega, mg_on, theta_ref)
    target = on.astype(np.bool_)
    dth = th - ref

    def mismatch(p: FloatArray) -> FloatArray | float:
        p = np.asarray(p, dtype=np.float64)
        if p.ndim == 1:
            return float(np.mean(switching_law(dth, om, p[0], p[1], p[2]) != target))
        law = switching_law(dth, om, p[0][:, None], p[1][:, None], p[2][:, None])
        out: FloatArray = np.mean(law != target, axis=-1)
        return out

    # scipy-stubs types neither a vectorized objective nor (low, high) pairs: hence the ignores.
    result = differential_evolution(
        mismatch,  # type: ignore[arg-type]
        BOUNDS,  # type: ignore[arg-type]
        seed=seed,
        maxiter=maxiter,
        popsize=popsize,
        tol=0.0,
        atol=0.0,
        polish=False,  # piecewise-constant objective: a gradient polish cannot help
        init="sobol",
        updating="deferred",
        vectorized=True,
    )
    kp, kd, theta0 = (float(v) for v in result.x)
    law = switching_law(dth, om, kp, kd, theta0)
    agreement = float(np.mean(law == target))
    duty = float(np.mean(target))
    best = max(duty, 1.0 - duty)
    return {
        "kp": kp,
        "kd": kd,
        "theta0": theta0,
        "agreement": agreement,
        "n": float(th.size),
        "duty": duty,
        "law_duty": float(np.mean(law)),
        "kappa": cohen_kappa(target, law),
        "best_constant": best,
        "gain": (agreement - best) / (1.0 - best) if best < 1.0 else 0.0,
        "kp_over_kd": kp / kd if kd > 0.0 else math.inf,
    }


def switch_rate(on: npt.ArrayLike, dt: float) -> float:
    """MG on/off changes per second: per episode (a row of ``on``, NaN after its end) the
    changes over its length · dt, averaged over episodes (as the harness's ``mg_switch_rate``)."""
    x = np.asarray(on, dtype=np.float64)
    x = x[None, :] if x.ndim == 1 else x
    rates = []
    for row in x:
        row = row[np.isfinite(row)]
        if row.size:
            rates.append(float(np.sum(row[1:] != row[:-1]) / (row.size * dt)))
    return float(np.mean(rates)) if rates else math.nan


def intermittent(row: Mapping[str, float], criterion: Mapping[str, Any] | None = None) -> bool:
    """Whether an :func:`assess` row meets ``criterion`` (default :data:`CRITERION`)."""
    c = CRITERION if criterion is None else criterion
    return bool(
        row["agreement"] >= c["agreement"]
        and row["kappa"] >= c["kappa"]
        and row["gain"] >= c["gain"]
        and c["duty"][0] < row["duty"] < c["duty"][1]
        and c["rate"][0] <= row["switch_rate"] <= c["rate"][1]
        and row["fall_rate"] < c["fall_rate"]
    )


def assess(
    theta: npt.ArrayLike,
    omega: npt.ArrayLike,
    mg_on: npt.ArrayLike,
    theta_ref: npt.ArrayLike,
    dt: float,
    fell: npt.ArrayLike,
    *,
    seed: int = 0,
    maxiter: int = 200,
    popsize: int = 30,
    criterion: Mapping[str, Any] | None = None,
) -> dict[str, Any]:
    """One run's row of the per-seed intermittency table.

    Args:
        theta, omega: ``(episodes, T)`` observed θ (rad) and θ̇ (rad/s) at each step's start
            (what the policy acted on), NaN after each episode's end.
        mg_on: ``(episodes, T)`` MG on/off (1/0, NaN after the end).
        theta_ref: θ_ref (rad), a scalar or ``(episodes, T)``.
        dt: Control step (s).
        fell: ``(episodes,)`` whether each episode ended in a fall.
        seed, maxiter, popsize: The fit's (:func:`fit_switching_law`).
        criterion: Thresholds (default :data:`CRITERION`).

    Returns:
        The fit's entries, ``switch_rate`` (1/s), ``fall_rate`` and ``intermittent``.
    """
    on = np.asarray(mg_on, dtype=np.float64)
    on = on[None, :] if on.ndim == 1 else on
    row: dict[str, Any] = dict(
        fit_switching_law(
            theta, omega, np.where(np.isfinite(on), on > 0.5, np.nan), theta_ref,
            seed=seed, maxiter=maxiter, popsize=popsize,
        )
    )  # fmt: skip
    row["switch_rate"] = switch_rate(on, dt)
    row["fall_rate"] = float(np.mean(np.asarray(fell, dtype=np.float64)))
    row["intermittent"] = intermittent(row, criterion)
    return row


def _scaled(name: str, factor: float) -> dict[str, Any]:
    """:data:`CRITERION` with threshold ``name`` moved by ``factor``: a bound's value times the
    factor, except the agreement and the upper duty bound, whose distance to 1 is scaled (so
    0.85 ± 20% of its 0.15 margin, 0.95 the mirror of 0.05)."""
    c = dict(CRITERION)
    v = c[name]
    if name == "agreement":
        c[name] = 1.0 - (1.0 - v) * factor
    elif name == "duty":
        c[name] = (v[0] * factor, 1.0 - (1.0 - v[1]) * factor)
    elif isinstance(v, tuple):
        c[name] = (v[0] * factor, v[1] * factor)
    else:
        c[name] = v * factor
    return c


def sensitivity(
    rows: Sequence[Mapping[str, Any]], factors: Sequence[float] = SENSITIVITY_FACTORS
) -> list[dict[str, Any]]:
    """The verdicts of ``rows`` (of :func:`assess`) with each threshold of :data:`CRITERION`
    moved by each factor in turn (the others as declared).

    Returns:
        Rows ``threshold, factor, value, intermittent, runs``: first the declared criterion
        (``threshold`` "all", factor 1), then one per threshold and factor; ``intermittent``
        counts the runs called intermittent.
    """
    out = [
        {
            "threshold": "all",
            "factor": 1.0,
            "value": "as declared",
            "intermittent": sum(intermittent(r) for r in rows),
            "runs": len(rows),
        }
    ]
    for name in CRITERION:
        for f in factors:
            c = _scaled(name, f)
            out.append(
                {
                    "threshold": name,
                    "factor": float(f),
                    "value": repr(c[name]),
                    "intermittent": sum(intermittent(r, c) for r in rows),
                    "runs": len(rows),
                }
            )
    return out
