"""Gymnasium environments: one env of the Rust batch, as :class:`SwayEnv` and one class per task.

Each env is a :class:`swaygym._core.Batch` of one (one thread, no autoreset), so a single env and
slot i of a :class:`swaygym.vector.SwayVectorEnv` seeded with ``s`` follow the same trajectory when
the single env is reset with ``s + i``. The tasks:

| id | class | muscles | goal |
|---|---|---|---|
| ``swaygym/QuietStanding-v0`` | :class:`QuietStandingEnv` | MG+SOL | hold a_MG = 0.13 (θ ≈ 1.98°) |
| ``swaygym/QuietStandingSoleus-v0`` | :class:`QuietStandingSoleusEnv` | SOL | hold θ ≈ 2.00° |
| ``swaygym/ForwardSway-v0`` | :class:`ForwardSwayEnv` | MG+SOL | lean from 1.98° to 6.97° |
| ``swaygym/PushRecovery-v0`` | :class:`PushRecoveryEnv` | MG+SOL | recover a lean up to 5.9° |
| ``swaygym/PushRecovery-v1`` | :class:`PushRecoveryEnv` | MG+SOL | the same, recoverable starts |

``SwayEnv(task=...)`` returns the task's class, so ``gymnasium.make(id).unwrapped`` documents its
task in its docstring.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from typing import Any, ClassVar

import gymnasium as gym
import numpy as np

from swaygym._core import Batch
from swaygym.frame import ReferenceFrame
from swaygym.options import (
    CORE_DEFAULTS,
    FACTS,
    FALL_BAND,
    ActArray,
    EnvOptions,
    ObsArray,
    takes_env_options,
)
from swaygym.options import DEFAULT_TASK as DEFAULT_TASK  # re-exported: read from the core
from swaygym.options import ENV_IDS as ENV_IDS
from swaygym.options import REGISTERED_IDS as REGISTERED_IDS
from swaygym.options import RENDER_FPS as RENDER_FPS
from swaygym.options import TASKS as TASKS
from swaygym.options import BatchView as BatchView
from swaygym.options import action_space as action_space
from swaygym.options import observation_space as observation_space
from swaygym.render import RENDER_MODES, Geometry, SwayRenderer

__all__ = [
    "ENV_IDS",
    "BatchView",
    "TASKS",
    "ForwardSwayEnv",
    "PushRecoveryEnv",
    "QuietStandingEnv",
    "QuietStandingSoleusEnv",
    "SwayEnv",
    "register_envs",
]


class SwayEnv(BatchView, gym.Env[ObsArray, ActArray]):
    """
    ## Description

    Upright standing as the thesis's single inverted pendulum about the ankle (ch. 4-5), held up
    by Hill-type calf muscles, medial gastrocnemius (MG) and soleus (SOL), each with activation
    dynamics, a compliant tendon and pennation. The agent sets the muscles' neural excitations
    every control step ``dt``; the implicit muscle-tendon ODE is integrated in Rust (SDIRK3), and
    an Ornstein-Uhlenbeck torque (σ = 0.64 N m, τ = 0.2 s, §7.2.4) disturbs the body. There is no
    dorsiflexor: the calf muscles can only pull the body back.

    ``SwayEnv(task=...)`` builds the task's own class; each documents its task in full:
    :class:`QuietStandingEnv`, :class:`QuietStandingSoleusEnv`, :class:`ForwardSwayEnv`,
    :class:`PushRecoveryEnv`. The sections below are common to all of them.

    ## Action Space

    A `ndarray` of shape `(M,)`, float32: the excitation u_i ∈ [0, 1] of each muscle (MG, SOL;
    SOL only for QuietStandingSoleus). With `symmetric=True` the action is in [−1, 1] and
    u = (a + 1) / 2. Values outside the bounds are clipped; a NaN or a wrong shape raises
    `ValueError`.

    ## Observation Space

    A `ndarray` of shape `(D,)`, float32: the model state [θ, θ̇, l_m,i..., a_i...] (plus the
    target angle for ForwardSway), delayed by `obs_delay`, with Gaussian noise of `obs_noise`
    and clipped into the bounds of the task's table.

    ## Rewards

    r = r_upright + r_sway + r_effort per control step, each term in `info`:

    - r_upright = 1 while the body has not fallen, 0 on the step that falls;
    - r_sway = −0.5 (1 − exp(−((θ − θ_ref) / 2°)²)), θ_ref the task's reference angle;
    - r_effort = −0.2 · mean_i u_i², over the excitations applied (after mapping and clipping).

    ## Starting State

    See the task classes.

    ## Episode End

    1. Termination: θ leaves [{LO}, {HI}] rad (−2°: there is no dorsiflexor, §5.1; ≈ 15°: the
       static recovery limit of Robinovitch et al. 2002), or the state is no longer finite.
    2. Truncation: `max_steps` control steps (default {STEPS}, {SECS}) without a fall. The batch
       truncates by itself, so the ids are registered with `max_episode_steps=None` and
       `gymnasium.make` adds no `TimeLimit` wrapper.

    `info["end_reason"]` gives the reason as a code (`swaygym._core.END_REASONS` names them),
    `info["integrator_failures"]` counts the episode's integrator steps that did not converge.

    ## Arguments

    {ARGUMENTS_TASK}

    `randomize=True` draws each episode's subject from `swaygym._core.Batch.default_ranges()`
    (the thesis's anatomical survey, App. C; ε_0 over 2-9%; body mass and stature of
    Robinovitch et al. 2002); a dict `{name: (low, high)}` of `Model` keywords, `obs_delay` or
    `disturbance_std` draws those uniformly. `reset(seed=..., options={"params": {...}})` fixes
    parameters for that episode.

    `force_length` picks the active force-length curve of both muscles, or `(mg, sol)` per
    muscle, from `swaygym.force_length.CURVES` (chapter 3's seven and Thelen's; see
    docs/force_length.md); the reference equilibrium is found on that curve.

    ## Vectorized environment

    `gymnasium.make_vec(id, num_envs=N)` builds a :class:`swaygym.vector.SwayVectorEnv`, one Rust
    batch stepped on a thread pool; `vectorization_mode="sync"` vectorises this class instead.
    For Stable-Baselines3, :func:`swaygym.sb3.make_vec_env` builds the batch as a `VecEnv`.

    ## Version History

    * v0: Initial release.
    """

    metadata: dict[str, Any] = {
        "render_modes": list(RENDER_MODES),
        "render_fps": RENDER_FPS,
    }
    #: The task of this class (``None`` for :class:`SwayEnv` itself, which takes ``task``).
    task_name: ClassVar[str | None] = None

    def __new__(cls, task: str | None = None, *args: Any, **kwargs: Any) -> SwayEnv:
        """``SwayEnv(task=...)`` makes an instance of the task's class (an unknown task is left to
        ``__init__`` to reject)."""
        if cls is SwayEnv:
            cls = _TASK_CLASSES.get(task if task is not None else DEFAULT_TASK, cls)
        return super().__new__(cls)

    @takes_env_options
    def __init__(self, task: str | None = None, **options: Any) -> None:
        fixed = type(self).task_name
        if task is None:
            task = fixed or DEFAULT_TASK
        elif fixed is not None and task != fixed:
            raise ValueError(f"task = {task!r}, but {type(self).__name__} is the {fixed} task")
        opts = EnvOptions.of(options)
        #: The constructor arguments (what pickling rebuilds the env from).
        self.init_kwargs: dict[str, Any] = opts.init_kwargs(task=task)
        #: The Rust batch of one env behind this env.
        self.batch = Batch(task, 1, num_threads=1, autoreset="disabled", **opts.batch_kwargs())
        #: The agents' frame of ``reference_frame=True`` (:mod:`swaygym.frame`), else ``None``.
        self.reference_frame = ReferenceFrame(self.batch) if opts.reference_frame else None
        self.observation_space, self.action_space = opts.spaces(self.batch, self.reference_frame)
        self.render_mode = opts.render_mode
        self._action_shape = (self.batch.act_dim,)
        self._has_reset = False
        self._renderer: SwayRenderer | None = None
        self._geometry: Geometry | None = None

    @property
    def dt(self) -> float:
        """Control step (s)."""
        return self.batch.dt

    @property
    def max_steps(self) -> int:
        """Control steps before truncation."""
        return self.batch.max_steps

    def params(self) -> dict[str, Any]:
        """The model parameters of the current episode's subject, with its reference state."""
        return self.batch.params(0)

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[ObsArray, dict[str, Any]]:
        """Start an episode.

        Args:
            seed: Seeds the env's stream. ``None`` continues the stream; on the first reset it
                draws a seed from :attr:`np_random`, so Gymnasium's seeding governs it.
            options: ``{"params": {...}}`` fixes model parameters for this episode.

        Returns:
            The first observation and the info of the starting state.
        """
        super().reset(seed=seed)
        if seed is None and not self._has_reset:
            seed = int(self.np_random.integers(2**63 - 1))
        obs, info = self.batch.reset(seed=seed, options=options)
        if self.reference_frame is not None:
            obs = self.reference_frame.reset(obs)
        self._has_reset = True
        self._geometry = None
        if self.render_mode == "human":
            self.render()
        return obs[0], _first(info)

    def step(self, action: ActArray) -> tuple[ObsArray, float, bool, bool, dict[str, Any]]:
        """Apply one action (the muscles' excitations) for one control step."""
        if not self._has_reset:
            raise gym.error.ResetNeeded("Cannot call SwayEnv.step() before calling reset()")
        a = np.asarray(action, dtype=np.float64)
        if a.shape != self._action_shape:
            raise ValueError(f"action has shape {a.shape}, expected {self._action_shape}")
        if self.reference_frame is not None:
            a = self.reference_frame.action(a)
        obs, reward, terminated, truncated, info = self.batch.step(a.reshape(1, -1))
        if self.reference_frame is not None:
            obs = self.reference_frame.step(obs, info)
        if self.render_mode == "human":
            self.render()
        return obs[0], float(reward[0]), bool(terminated[0]), bool(truncated[0]), _first(info)

    def render(self) -> np.ndarray | None:
        """The frame (``"rgb_array"``), or draw it in the window (``"human"``)."""
        if self.render_mode is None:
            gym.logger.warn(
                "You are calling render method without specifying any render mode. "
                "You can specify the render_mode at initialization, "
                f'e.g. gym.make("{ENV_IDS[self.task]}", render_mode="rgb_array")'
            )
            return None
        if self._renderer is None:
            self._renderer = SwayRenderer(self.render_mode, fps=self.metadata["render_fps"])
        if self._geometry is None:
            self._geometry = Geometry.from_params(self.batch.params(0), self.batch.muscles)
        return self._renderer.render(self.batch.render_state(0), self._geometry)

    def close(self) -> None:
        """Close the render window, if any."""
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    def __getstate__(self) -> dict[str, Any]:
        """Pickle the constructor arguments (and the spec); the episode is not kept."""
        return {"init_kwargs": self.init_kwargs, "spec": self.spec}

    def __setstate__(self, state: dict[str, Any]) -> None:
        """Rebuild from the constructor arguments: the env needs a reset."""
        self.__init__(**state["init_kwargs"])  # type: ignore[misc]
        self.spec = state["spec"]


def _first(info: Mapping[str, Any]) -> dict[str, Any]:
    """Env 0's entries of a batch info dict: NumPy scalars and 1-D arrays, and flags as Python
    bools (which Gymnasium's vector envs batch into bool arrays, as the batch has them)."""
    return {
        key: bool(value[0]) if value.dtype == np.bool_ else value[0] for key, value in info.items()
    }


# Sections shared by the task classes' docstrings, written once (:func:`_document` fills them
# in; each starts where its ``{NAME}`` token stands, indented as the docstring).
_SHARED_DOC = {
    "    {EPISODE_END}": """\
    1. Termination: θ leaves [{LO}, {HI}] rad (−2°: there is no dorsiflexor, §5.1; ≈ 15°: the
       static recovery limit of Robinovitch et al. 2002), or the state is no longer finite.
    2. Truncation: `max_steps` control steps (default {STEPS}, {SECS}) without a fall. The batch
       truncates by itself, so the id is registered with `max_episode_steps=None` and
       `gymnasium.make` adds no `TimeLimit` wrapper.

    `info["end_reason"]` gives the reason as a code, decoded by `swaygym._core.END_REASONS`:
    0 running, 1 fell backward (θ < {LO} rad), 2 fell forward (θ > {HI} rad), 3 non-finite
    state, 4 time limit.""",
    "    {PARAMETERS}": """\
    {ARGUMENTS}

    `randomize=True` draws each episode's subject from `swaygym._core.Batch.default_ranges()`
    (the thesis's anatomical survey, App. C; ε_0 over 2-9%; body mass and stature of
    Robinovitch et al. 2002); a dict `{name: (low, high)}` of `Model` keywords, `obs_delay` or
    `disturbance_std` draws those uniformly. `reset(seed=..., options={"params": {...}})` fixes
    parameters for that episode. The info of
    `reset` and `step` holds `ankle_torque`, `toppling_torque`, `disturbance` (N m),
    `tendon_force` (N), `moment_arm`, `tendon_length` (m), `excitation` (per muscle),
    `theta_ref` (rad), the three reward terms, `episode_step`, `end_reason` (see Episode End),
    `integrator_failures` (integrator steps of this episode that did not converge and held the
    state; 0 in a healthy run) and `subject_fallback` (True when no randomised subject could be
    drawn and the episode uses the base subject).""",
    # QuietStanding and PushRecovery share the a_MG = 0.13 reference, hence these sections.
    "    {MG_SOL_SPACES}": """\
    A `ndarray` of shape `(2,)`, float32: the neural excitations [u_MG, u_SOL] ∈ [0, 1]² for the
    next control step `dt`. With `symmetric=True` the action is in [−1, 1]² and u = (a + 1) / 2.
    Values outside the bounds are clipped; a NaN or a wrong shape raises `ValueError`.

    ## Observation Space

    A `ndarray` of shape `{N}`, float32: the model state, delayed by `obs_delay`, with Gaussian
    noise of standard deviation `obs_noise`, clipped into these bounds (the state is not):

    {OBS_TABLE}

    `env.unwrapped.obs_names` lists them: {OBS_NAMES}.

    ## Rewards

    r = r_upright + r_sway + r_effort per control step, each term in `info` (`"reward_upright"`,
    `"reward_sway"`, `"reward_effort"`):

    - r_upright = 1 while the body has not fallen, 0 on the step that falls;
    - r_sway = −0.5 (1 − exp(−((θ − θ_ref) / 2°)²)), with θ_ref = 1.98° (`info["theta_ref"]`);
    - r_effort = −0.2 · (u_MG² + u_SOL²) / 2, over the excitations applied (after mapping and
      clipping).

    A step pays between 0.3 and 1 while upright, so standing always pays and a fall forfeits
    every later step.""",
}


#: How each observation component reads in the Observation Space tables: (label, unit).
_OBS_DOC = {
    "theta": ("Ankle angle θ (positive forward)", "rad"),
    "omega": ("Angular velocity θ̇", "rad/s"),
    "l_mg": ("MG fibre length l_MG", "m"),
    "l_sol": ("SOL fibre length l_SOL", "m"),
    "a_mg": ("MG activation a_MG", "-"),
    "a_sol": ("SOL activation a_SOL", "-"),
    "theta_target": ("Target angle θ_ref", "rad"),
}


def _number(value: float) -> str:
    """A fact as the docstrings print it: shortest form, a typographic minus."""
    return f"{float(value):g}".replace("-", "−")


def _default(value: Any) -> str:
    """A default as the Arguments tables print it (a Python literal in backticks)."""
    return f'`"{value}"`' if isinstance(value, str) else f"`{value!r}`"


def _obs_table(task: str) -> str:
    """The Observation Space table of ``task``: the core's names and bounds (a batch of one)."""
    batch = Batch(task, 1, num_threads=1)
    rows = [
        "| Num | Observation                         | Min   | Max  | Unit  |",
        "|-----|-------------------------------------|-------|------|-------|",
    ]
    for i, name in enumerate(batch.obs_names):
        label, unit = _OBS_DOC[name]
        low, high = (f"{float(b[i]):g}" for b in (batch.obs_low, batch.obs_high))
        pad = " " * (35 - len(label) + label.count("\u0307"))  # a combining dot takes no column
        rows.append(f"| {i:<3} | {label}{pad} | {low:<5} | {high:<4} | {unit:<5} |")
    return "\n    ".join(rows)


#: The Arguments table's rows: (keyword, type, description); the defaults are
#: :class:`swaygym.options.EnvOptions`'s, which are the core's.
_ARGUMENTS = (
    ("render_mode", "str or None", '`"human"` (matplotlib window) or `"rgb_array"`.'),
    ("dt", "float", "Control step (s)."),
    ("max_steps", "int", "Control steps before truncation."),
    ("obs_delay", "float", "Observation delay (s); the thesis's feedback delay is 0.058."),
    ("obs_noise", "float or sequence", "Sensor-noise std, per component or for all (SI)."),
    ("disturbance_std", "float", "Stationary std of the disturbance torque (N m)."),
    ("symmetric", "bool", "Actions in [−1, 1], mapped onto [0, 1]."),
    ("randomize", "None, bool or dict", "Subject drawn at each reset (see below)."),
    ("recoverable_starts", "bool", "Starts inside the physical limit only (PushRecovery-v1)."),
    ("params", "dict or None", "Fixed `swaygym.Model` keywords (`parameter_table()`)."),
    ("force_length", "str or pair", "Force-length curve(s) (below)."),
    ("reference_frame", "bool", "Obs and actions about the reference (`swaygym.frame`)."),
    ("observation", "str", '`"state"` or `"sensory"` (docs/environments.md).'),
    ("sensors", "dict or None", 'Sensory channels\' `{"delay", "noise"}`, or None to drop.'),
)


def _arguments_table(with_task: bool) -> str:
    """The Arguments table (with the ``task`` row for :class:`SwayEnv` itself)."""
    defaults = {f.name: f.default for f in dataclasses.fields(EnvOptions)}
    rows = ["| Parameter | Type | Default | Description |", "|---|---|---|---|"]
    if with_task:
        task = _default(DEFAULT_TASK)
        rows.append(
            f"| `task` | str | {task} | Task name (fixed by each task class and registered id). |"
        )
    for name, kind, text in _ARGUMENTS:
        rows.append(f"| `{name}` | {kind} | {_default(defaults[name])} | {text} |")
    rows.append(
        "| `**batch_kwargs` | | | To `swaygym._core.Batch`: `method`, `max_step` (integrator). |"
    )
    return "\n    ".join(rows)


def _facts(task: str | None) -> dict[str, str]:
    """The docstring tokens of the core's facts and defaults (and of ``task``'s spaces)."""
    out = {
        "{LO}": _number(FALL_BAND[0]),
        "{HI}": _number(FALL_BAND[1]),
        "{STEPS}": str(CORE_DEFAULTS["max_steps"]),
        "{SECS}": f"{CORE_DEFAULTS['max_steps'] * CORE_DEFAULTS['dt']:g} s",
        "{ARGUMENTS_TASK}": _arguments_table(with_task=True),
        "{ARGUMENTS}": _arguments_table(with_task=False),
    }
    if task is not None:
        names = FACTS[task]["obs_names"]
        out |= {
            "{OBS_TABLE}": _obs_table(task),
            "{N}": f"({len(names)},)",
            "{OBS_NAMES}": ", ".join(names),
        }
    return out


def _document(cls: type[SwayEnv]) -> type[SwayEnv]:
    """Fill :data:`_SHARED_DOC` into a class's docstring, then the facts of the core and of the
    class's task (:func:`_facts`): the docstring tables are generated, not typed."""
    doc = cls.__doc__ or ""
    for token, text in _SHARED_DOC.items():
        doc = doc.replace(token, text)
    for token, text in _facts(cls.task_name).items():
        doc = doc.replace(token, text)
    cls.__doc__ = doc
    return cls


_document(SwayEnv)


@_document
class QuietStandingEnv(SwayEnv):
    """
    ## Description

    Quiet standing with both calf muscles (thesis ch. 4-5, §7.2): keep the body near the
    reference equilibrium with a_MG = 0.13 (θ_ref = 1.98°, a_SOL = 0.167) against the
    Ornstein-Uhlenbeck disturbance torque (σ = 0.64 N m, τ = 0.2 s, §7.2.4). The body is a single
    inverted pendulum about the ankle held up by Hill-type medial gastrocnemius (MG) and soleus
    (SOL) units with activation dynamics, compliant tendons and pennation, integrated as an
    implicit ODE in Rust. Open loop the equilibrium is unstable (one real eigenvalue at
    +2.96/s), and there is no dorsiflexor: the calf muscles can only pull the body back.

    ## Action Space

    {MG_SOL_SPACES}

    ## Starting State

    The reference equilibrium (θ̇ = 0, the equilibrium's fibre lengths and activations) with
    θ = θ_ref + N(0, (0.2°)²); the disturbance torque starts from its stationary distribution.

    ## Episode End

    {EPISODE_END}

    ## Arguments

    ```python
    >>> import gymnasium as gym
    >>> import swaygym
    >>> env = gym.make("swaygym/QuietStanding-v0", obs_delay=0.058, render_mode="rgb_array")
    >>> env
    <OrderEnforcing<PassiveEnvChecker<QuietStandingEnv<swaygym/QuietStanding-v0>>>>
    >>> obs, info = env.reset(seed=0)
    >>> obs.shape, sorted(info)[:3]
    ((6,), ['ankle_torque', 'disturbance', 'end_reason'])

    ```

    {PARAMETERS}

    ## Vectorized environment

    ```python
    >>> envs = gym.make_vec("swaygym/QuietStanding-v0", num_envs=8)
    >>> envs
    SwayVectorEnv(swaygym/QuietStanding-v0, num_envs=8)
    >>> envs = gym.make_vec("swaygym/QuietStanding-v0", num_envs=8, vectorization_mode="sync")
    >>> envs
    SyncVectorEnv(swaygym/QuietStanding-v0, num_envs=8)

    ```

    The first is one Rust batch stepped on a thread pool; slot i reset with seed s matches this
    env reset with seed s + i. For Stable-Baselines3, `swaygym.sb3.make_vec_env(id, n_envs)`.

    ## Version History

    * v0: Initial release.
    """

    task_name = "QuietStanding"


@_document
class QuietStandingSoleusEnv(SwayEnv):
    """
    ## Description

    Quiet standing with the soleus alone (thesis §5.1, §7.2, Table 5.1): keep the body near the
    reference equilibrium with a_SOL = 0.23 (θ_ref = 2.00°) against the Ornstein-Uhlenbeck
    disturbance torque (σ = 0.64 N m, τ = 0.2 s, §7.2.4). The body is a single inverted pendulum
    about the ankle held up by one Hill-type soleus (SOL) unit with activation dynamics, a
    compliant tendon and pennation, integrated as an implicit ODE in Rust. Open loop the
    equilibrium is unstable (one real eigenvalue at +2.91/s).

    ## Action Space

    A `ndarray` of shape `(1,)`, float32: the neural excitation u_SOL ∈ [0, 1] for the next
    control step `dt`. With `symmetric=True` the action is in [−1, 1] and u = (a + 1) / 2.
    Values outside the bounds are clipped; a NaN or a wrong shape raises `ValueError`.

    ## Observation Space

    A `ndarray` of shape `{N}`, float32: the model state, delayed by `obs_delay`, with Gaussian
    noise of standard deviation `obs_noise`, clipped into these bounds (the state is not):

    {OBS_TABLE}

    `env.unwrapped.obs_names` lists them: {OBS_NAMES}.

    ## Rewards

    r = r_upright + r_sway + r_effort per control step, each term in `info` (`"reward_upright"`,
    `"reward_sway"`, `"reward_effort"`):

    - r_upright = 1 while the body has not fallen, 0 on the step that falls;
    - r_sway = −0.5 (1 − exp(−((θ − θ_ref) / 2°)²)), with θ_ref = 2.00° (`info["theta_ref"]`);
    - r_effort = −0.2 · u_SOL², over the excitation applied (after mapping and clipping).

    A step pays between 0.3 and 1 while upright, so standing always pays and a fall forfeits
    every later step.

    ## Starting State

    The reference equilibrium (θ̇ = 0, the equilibrium's fibre length and activation) with
    θ = θ_ref + N(0, (0.2°)²); the disturbance torque starts from its stationary distribution.

    ## Episode End

    {EPISODE_END}

    ## Arguments

    ```python
    >>> import gymnasium as gym
    >>> import swaygym
    >>> env = gym.make("swaygym/QuietStandingSoleus-v0", symmetric=True)
    >>> env.action_space
    Box(-1.0, 1.0, (1,), float32)

    ```

    {PARAMETERS}

    ## Vectorized environment

    ```python
    >>> envs = gym.make_vec("swaygym/QuietStandingSoleus-v0", num_envs=8)
    >>> envs
    SwayVectorEnv(swaygym/QuietStandingSoleus-v0, num_envs=8)

    ```

    One Rust batch stepped on a thread pool; slot i reset with seed s matches this env reset with
    seed s + i. `vectorization_mode="sync"` vectorises this class instead. For
    Stable-Baselines3, `swaygym.sb3.make_vec_env(id, n_envs)`.

    ## Version History

    * v0: Initial release.
    """

    task_name = "QuietStandingSoleus"


@_document
class ForwardSwayEnv(SwayEnv):
    """
    ## Description

    Voluntary forward sway with both calf muscles (thesis §7.3, Fig. 7.10): from the quiet
    standing equilibrium with a_MG = 0.13 (θ = 1.98°), lean to and hold the target equilibrium
    with a_MG = 0.52 (θ_ref = 6.97°, a_SOL = 0.774; Fig. 7.10's ≈ 7°) against the
    Ornstein-Uhlenbeck disturbance torque (σ = 0.64 N m, τ = 0.2 s, §7.2.4). The body is a single
    inverted pendulum about the ankle held up by Hill-type medial gastrocnemius (MG) and soleus
    (SOL) units with activation dynamics, compliant tendons and pennation, integrated as an
    implicit ODE in Rust. The target angle is observed, so the task stays Markov when the
    subject (and with it the target) is randomised.

    ## Action Space

    A `ndarray` of shape `(2,)`, float32: the neural excitations [u_MG, u_SOL] ∈ [0, 1]² for the
    next control step `dt`. With `symmetric=True` the action is in [−1, 1]² and u = (a + 1) / 2.
    Values outside the bounds are clipped; a NaN or a wrong shape raises `ValueError`.

    ## Observation Space

    A `ndarray` of shape `{N}`, float32: the model state, delayed by `obs_delay`, and the target,
    with Gaussian noise of standard deviation `obs_noise`, clipped into these bounds (the state is
    not):

    {OBS_TABLE}

    `env.unwrapped.obs_names` lists them: {OBS_NAMES}.

    ## Rewards

    r = r_upright + r_sway + r_effort per control step, each term in `info` (`"reward_upright"`,
    `"reward_sway"`, `"reward_effort"`):

    - r_upright = 1 while the body has not fallen, 0 on the step that falls;
    - r_sway = −0.5 (1 − exp(−((θ − θ_ref) / 2°)²)), with the target θ_ref = 6.97°
      (`info["theta_ref"]`);
    - r_effort = −0.2 · (u_MG² + u_SOL²) / 2, over the excitations applied (after mapping and
      clipping).

    A step pays between 0.3 and 1 while upright; the sway term pays for reaching the target
    (it is ≈ −0.5 at the start, 5° away), and a fall forfeits every later step.

    ## Starting State

    The a_MG = 0.13 equilibrium (θ̇ = 0, its fibre lengths and activations) with
    θ = 1.98° + N(0, (0.2°)²); the disturbance torque starts from its stationary distribution.

    ## Episode End

    {EPISODE_END}

    ## Arguments

    ```python
    >>> import gymnasium as gym
    >>> import swaygym
    >>> env = gym.make("swaygym/ForwardSway-v0", obs_delay=0.058)
    >>> env.unwrapped.obs_names[-1]
    'theta_target'

    ```

    {PARAMETERS}

    ## Vectorized environment

    ```python
    >>> envs = gym.make_vec("swaygym/ForwardSway-v0", num_envs=8)
    >>> envs
    SwayVectorEnv(swaygym/ForwardSway-v0, num_envs=8)

    ```

    One Rust batch stepped on a thread pool; slot i reset with seed s matches this env reset with
    seed s + i. `vectorization_mode="sync"` vectorises this class instead. For
    Stable-Baselines3, `swaygym.sb3.make_vec_env(id, n_envs)`.

    ## Version History

    * v0: Initial release.
    """

    task_name = "ForwardSway"


@_document
class PushRecoveryEnv(SwayEnv):
    """
    ## Description

    Recovery from a forward push with both calf muscles: each episode starts leaning forward of
    the quiet standing equilibrium (a_MG = 0.13, θ_ref = 1.98°), by up to 5.9° (the dynamic
    recovery limit of Robinovitch et al. 2002, §5.1) and possibly still moving forward; bring the
    body back and hold it at the reference against the Ornstein-Uhlenbeck disturbance torque
    (σ = 0.64 N m, τ = 0.2 s, §7.2.4). The body is a single inverted pendulum about the ankle
    held up by Hill-type medial gastrocnemius (MG) and soleus (SOL) units with activation
    dynamics, compliant tendons and pennation, integrated as an implicit ODE in Rust.

    ## Action Space

    {MG_SOL_SPACES}

    ## Starting State

    The reference equilibrium's fibre lengths and activations, with the lean
    θ ~ U(θ_ref, 5.9°) and the angular velocity θ̇ ~ U(−0.05, 0.25) rad/s; the disturbance torque
    starts from its stationary distribution.

    In v1 (`recoverable_starts=True`) the starts are drawn inside the physical limit: a start is
    drawn again, from the same seeded stream, while both muscles at full excitation from the first
    step, without disturbance, let θ leave the fall band forward within 3 s (the core's
    `env::full_excitation_stops`, run on the episode's own subject, so randomised subjects get
    their own limit). Full excitation gives the largest backward torque at every muscle state, so
    no excitation history recovers a start it cannot. After 64 rejected draws the episode starts
    at the subject's equilibrium. v1's starts are the part of v0's box inside the limit (about
    80% of it for the default subject, `swaygym.benchmark.region`); the same seed gives the same
    start.

    ## Episode End

    {EPISODE_END}

    ## Arguments

    ```python
    >>> import gymnasium as gym
    >>> import swaygym
    >>> env = gym.make("swaygym/PushRecovery-v1", randomize=True)
    >>> obs, info = env.reset(seed=1)
    >>> bool(obs[0] >= info["theta_ref"])
    True

    ```

    {PARAMETERS}

    ## Vectorized environment

    ```python
    >>> envs = gym.make_vec("swaygym/PushRecovery-v1", num_envs=8)
    >>> envs
    SwayVectorEnv(swaygym/PushRecovery-v1, num_envs=8)

    ```

    One Rust batch stepped on a thread pool; slot i reset with seed s matches this env reset with
    seed s + i. `vectorization_mode="sync"` vectorises this class instead. For
    Stable-Baselines3, `swaygym.sb3.make_vec_env(id, n_envs)`.

    ## Version History

    * v1: Starts drawn inside the physical limit (`recoverable_starts=True`, see Starting
      State). About 16-22% of v0's starts cannot be recovered by any excitation history (full
      excitation of both muscles from the first step does not stop the forward fall;
      `swaygym.benchmark.region`), so v0's fall rate counts impossible episodes with the
      controller's failures. Spaces, rewards and episode ends are v0's.
    * v0: Initial release.
    """

    task_name = "PushRecovery"


_TASK_CLASSES: dict[str, type[SwayEnv]] = {
    cls.task_name: cls
    for cls in (QuietStandingEnv, QuietStandingSoleusEnv, ForwardSwayEnv, PushRecoveryEnv)
    if cls.task_name is not None
}


def register_envs() -> None:
    """Register the ids of :data:`swaygym.options.REGISTERED_IDS` with Gymnasium
    (``entry_point`` and ``vector_entry_point``): each task's v0 and ``PushRecovery-v1``.

    Ids already registered are left alone, so calling this again (or re-importing) is harmless.
    ``max_episode_steps`` is ``None``: the batch truncates after ``max_steps`` by itself.
    """
    for env_id, kwargs in REGISTERED_IDS.items():
        if env_id in gym.registry:
            continue
        gym.register(
            id=env_id,
            entry_point="swaygym.envs:SwayEnv",
            vector_entry_point="swaygym.vector:vector_entry_point",
            kwargs=dict(kwargs),
        )
