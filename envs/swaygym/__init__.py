"""SwayGym: upright-standing balance as a musculoskeletal inverted pendulum.

The model is that of the thesis (Mohammed 2017: G. A. Mohammed, *Modelling, Analysis and Feedback
Control Design for Upright Standing Sways*, PhD thesis, University of Hull, 2017; ch. 4-7): a
single inverted pendulum about the ankle held up by Hill-type medial gastrocnemius (MG) and soleus
(SOL) units, integrated as an implicit ODE in Rust. This package exposes the model core and its
analysis:

>>> import swaygym
>>> m = swaygym.Model("MG+SOL")
>>> eq = m.equilibrium(0.2)
>>> A, B = m.linearize(eq.state, eq.excitation)

and registers the environments ``swaygym/QuietStanding-v0``,
``swaygym/QuietStandingSoleus-v0``, ``swaygym/ForwardSway-v0``, ``swaygym/PushRecovery-v0`` and
``swaygym/PushRecovery-v1`` (its starts inside the physical limit)
(:mod:`swaygym.envs`; ``gymnasium.make_vec`` gives the Rust-batched :mod:`swaygym.vector`, and
:mod:`swaygym.sb3` adapts the batch to Stable-Baselines3):

>>> import gymnasium as gym
>>> env = gym.make("swaygym/QuietStanding-v0")
>>> envs = gym.make_vec("swaygym/QuietStanding-v0", num_envs=8)
"""

from swaygym._core import (
    DEFAULT_DISTURBANCE_STD,
    Batch,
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
    "Batch",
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

from swaygym.envs import (  # noqa: E402 (after the core, which the envs import)
    ENV_IDS,
    TASKS,
    ForwardSwayEnv,
    PushRecoveryEnv,
    QuietStandingEnv,
    QuietStandingSoleusEnv,
    SwayEnv,
    register_envs,
)
from swaygym.vector import SwayVectorEnv  # noqa: E402

register_envs()
__all__ += [
    "ENV_IDS",
    "TASKS",
    "ForwardSwayEnv",
    "PushRecoveryEnv",
    "QuietStandingEnv",
    "QuietStandingSoleusEnv",
    "SwayEnv",
    "SwayVectorEnv",
    "register_envs",
]

from swaygym.controllers import (  # noqa: E402 (after the core, which the controllers import)
    ConstantController,
    DelayCompensatedLQRController,
    LQGController,
    LQRController,
    SwitchingController,
)

__all__ += [
    "ConstantController",
    "DelayCompensatedLQRController",
    "LQGController",
    "LQRController",
    "SwitchingController",
]

# The wrappers and the saved agents were first written in swaygym.frame, whose names users import
# (``from swaygym.frame import load_sb3``). The frame module now holds the frame's equations alone
# and imports neither (they depend on it), so their old names are bound here, where the package
# has imported all three.
from swaygym import agents as _agents  # noqa: E402
from swaygym import frame as _frame  # noqa: E402
from swaygym import wrappers as _wrappers  # noqa: E402

_frame.ReferenceFrameWrapper = _wrappers.ReferenceFrameWrapper  # type: ignore[attr-defined]
_frame.ReferenceFrameVectorWrapper = _wrappers.ReferenceFrameVectorWrapper  # type: ignore[attr-defined]
_frame.SavedAgent = _agents.SavedAgent  # type: ignore[attr-defined]
_frame.load_sb3 = _agents.load_sb3  # type: ignore[attr-defined]
