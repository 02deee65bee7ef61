"""Fit the switching law (eq. 6.1) to an on/off series, as Ch. 6's GA but with
:func:`scipy.optimize.differential_evolution` (§6.1.2).

The law is s = H(k_p (θ − θ_ref − θ_0) + k_d θ̇), H(0) = 1 (as
:class:`swaygym.controllers.SwitchingController`). On 0/1 data eq. 6.2's squared error Σ (s − ŝ)²
is the number of mismatches, so the fit minimises the mismatch fraction.

Scale: the law is unchanged when (k_p, k_d) are multiplied by any c > 0; only the switching
boundary θ − θ_ref − θ_0 = −(k_d/k_p) θ̇ (slope dθ̇/dθ = −k_p/k_d in the phase plane) and θ_0
are identifiable. The fitted k_p and k_d are therefore one arbitrary point on a ray, and the
result also reports ``kd_over_kp`` (and ``slope`` = −k_p/k_d), which is what to compare between
fits (the thesis's GA fit has k_d/k_p = 1.57/1.264 = 1.24).

>>> import numpy as np, swaygym
>>> law = swaygym.SwitchingLaw.ga_fit()
>>> rng = np.random.default_rng(0)
>>> th, om = rng.uniform(-0.02, 0.02, 2000), rng.uniform(-0.02, 0.02, 2000)
>>> on = law.kp * (th - law.theta0) + law.kd * om >= 0
>>> fit = fit_switching_law(th, om, on, 0.0)
>>> fit["agreement"] > 0.99
True
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import numpy.typing as npt
from scipy.optimize import differential_evolution
from swaygym.controllers import switching_law  # eq. 6.1, re-exported here

__all__ = ["BOUNDS", "fit_switching_law", "switching_law"]

#: Search bounds: k_p, k_d ∈ [0, 5], θ_0 ∈ [−0.02, 0.02] rad.
BOUNDS = ((0.0, 5.0), (0.0, 5.0), (-0.02, 0.02))


def fit_switching_law(
    theta: npt.ArrayLike,
    omega: npt.ArrayLike,
    mg_on: npt.ArrayLike,
    theta_ref: npt.ArrayLike = 0.0,
    seed: int = 0,
    maxiter: int = 200,
    popsize: int = 30,
) -> dict[str, Any]:
    """Fit (k_p, k_d, θ_0) of eq. 6.1 to the binary series ``mg_on``.

    Args:
        theta, omega: θ (rad) and θ̇ (rad/s) of each sample, any shape (flattened); NaN
            samples (e.g. a rollout's padding) are dropped together with ``mg_on``'s.
        mg_on: The on/off series (bool, or 0/1; e.g. a learned agent's MG excitation above half
            its range, or :attr:`baselines.evaluate.Rollout.switch`).
        theta_ref: Reference angle θ_ref (rad), a scalar or one per sample.
        seed: Seed of the differential evolution (the fit is reproducible for a seed).
        maxiter, popsize: Differential-evolution budget.

    Returns:
        ``{"kp", "kd", "theta0", "agreement", "n", "kd_over_kp", "slope", "mismatch"}``:
        the fitted parameters (k_p, k_d only up to a common positive scale: compare
        ``kd_over_kp``, NaN for k_p = 0, and θ_0), the fraction of samples where the fitted law
        equals ``mg_on``, the number of samples used, and ``slope`` = −k_p/k_d (the boundary's
        dθ̇/dθ).
    """
    theta, omega, on, ref = _samples(theta, omega, mg_on, theta_ref)
    target = on.astype(np.bool_)
    dtheta = theta - ref

    def mismatch(p: np.ndarray) -> np.ndarray | float:
        # Vectorised: p is (3,) or (3, S); returns the mismatch fraction of each candidate.
        p = np.asarray(p, dtype=np.float64)
        kp, kd, th0 = (
            (p[0], p[1], p[2]) if p.ndim == 1 else (p[0][:, None], p[1][:, None], p[2][:, None])
        )
        err = np.mean(switching_law(dtheta, omega, kp, kd, th0) != target, axis=-1)
        return float(err) if p.ndim == 1 else err

    result = differential_evolution(
        mismatch,
        BOUNDS,
        seed=seed,
        maxiter=maxiter,
        popsize=popsize,
        tol=0.0,
        atol=0.0,
        polish=False,  # the objective is piecewise constant: a gradient polish cannot help
        init="sobol",
        updating="deferred",
        vectorized=True,
    )
    kp, kd, theta0 = (float(v) for v in result.x)
    agreement = 1.0 - float(mismatch(result.x))
    return {
        "kp": kp,
        "kd": kd,
        "theta0": theta0,
        "agreement": agreement,
        "n": int(theta.size),
        "kd_over_kp": kd / kp if kp > 0.0 else math.nan,
        "slope": -kp / kd if kd > 0.0 else math.nan,
        "mismatch": 1.0 - agreement,
    }


def _samples(
    theta: npt.ArrayLike, omega: npt.ArrayLike, mg_on: npt.ArrayLike, theta_ref: npt.ArrayLike
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The finite samples of :func:`fit_switching_law`'s series, flattened and checked (same
    shapes, ``theta_ref`` broadcasting, ``mg_on`` binary)."""
    theta = np.asarray(theta, dtype=np.float64)
    omega = np.asarray(omega, dtype=np.float64)
    on = np.asarray(mg_on, dtype=np.float64)
    if not (theta.shape == omega.shape == on.shape):
        raise ValueError(
            f"theta {theta.shape}, omega {omega.shape} and mg_on {on.shape} must have the same "
            "shape"
        )
    try:
        ref = np.broadcast_to(np.asarray(theta_ref, dtype=np.float64), theta.shape)
    except ValueError:
        raise ValueError(
            f"theta_ref of shape {np.shape(theta_ref)} does not broadcast to theta's {theta.shape}"
        ) from None
    theta, omega, on, ref = theta.ravel(), omega.ravel(), on.ravel(), ref.ravel()
    ok = np.isfinite(theta) & np.isfinite(omega) & np.isfinite(on) & np.isfinite(ref)
    theta, omega, on, ref = theta[ok], omega[ok], on[ok], ref[ok]
    if theta.size == 0:
        raise ValueError("no finite samples to fit")
    if np.any((on != 0.0) & (on != 1.0)):
        raise ValueError("mg_on must be binary (bool or 0/1): threshold the excitation first")
    return theta, omega, on, ref
