"""SwayGym: upright-standing balance as a musculoskeletal inverted pendulum.

The model is the thesis's (``shared/seed/thesis.txt``, ch. 4-7): a single inverted pendulum about
the ankle held up by Hill-type medial gastrocnemius (MG) and soleus (SOL) units, integrated as an
implicit ODE in Rust. This package exposes the model core and its analysis:

>>> import swaygym
>>> m = swaygym.Model("MG+SOL")
>>> eq = m.equilibrium(0.2)
>>> A, B = m.linearize(eq.state, eq.excitation)
"""

from swaygym._core import (
    DEFAULT_DISTURBANCE_STD,
    Controller,
    Equilibrium,
    Model,
    SwitchingLaw,
    care,
    controllability_rank,
    eigenvalues,
    lqr,
    parameter_table,
)

__all__ = [
    "DEFAULT_DISTURBANCE_STD",
    "Controller",
    "Equilibrium",
    "Model",
    "SwitchingLaw",
    "care",
    "controllability_rank",
    "eigenvalues",
    "lqr",
    "parameter_table",
]
