"""LQR design at an equilibrium, and gain masks for the feedback ablations (§7.2.2-§7.2.3).

The controllers (:mod:`swaygym.controllers`) and the thesis's analysis
(:mod:`swaygym.analysis`) share these; the Riccati solve itself is the core's
(``swaygym._core.lqr``, ``src/lqr.rs``).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from swaygym._core import Model, lqr


def lqr_at(model: Model, eq: Any, q: float = 1.0, r: float = 1.0) -> np.ndarray:
    """LQR gain at an equilibrium with Q = qI and R = rI (activation branch, as the thesis)."""
    a, b = model.linearize(eq.state, eq.excitation, branch="activation")
    return lqr(a, b, q * np.eye(a.shape[0]), r * np.eye(b.shape[1]))


def state_matches(name: str, pattern: str) -> bool:
    """Whether state (or observation) `name` matches `pattern`: equal to it, or starting with it
    when it ends in "_" ("l_" matches l_mg and l_sol, "a_" the activations)."""
    return name == pattern or (pattern.endswith("_") and name.startswith(pattern))


def mask_gain(model: Model, k: np.ndarray, dropped: list[str]) -> np.ndarray:
    """K with the columns of the state components that match `dropped` set to 0."""
    k = k.copy()
    for j, name in enumerate(model.state_names):
        if any(state_matches(name, d) for d in dropped):
            k[:, j] = 0.0
    return k
