"""SwayGym: upright-standing balance as a musculoskeletal inverted pendulum.

The model is the thesis's (``shared/seed/thesis.txt``, ch. 4-7): a single inverted pendulum about
the ankle held up by Hill-type medial gastrocnemius (MG) and soleus (SOL) units, integrated as an
implicit ODE in Rust. This package exposes the model core and its analysis:

>>> import swaygym
>>> m = swaygym.Model("MG+SOL")
>>> eq = m.equilibrium(0.2)
>>> A, B = m.linearize(eq.state, eq.excitation)

and registers the environments ``swaygym/QuietStanding-v0``,
``swaygym/QuietStandingSoleus-v0``, ``swaygym/ForwardSway-v0`` and ``swaygym/PushRecovery-v0``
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
    LQRController,
    SwitchingController,
)

__all__ += ["ConstantController", "LQRController", "SwitchingController"]
