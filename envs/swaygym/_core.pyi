"""Type stubs for the Rust extension ``swaygym._core`` (hand-written; see src/python/)."""

from typing import Any, final

import numpy as np
import numpy.typing as npt
from numpy.typing import ArrayLike

FloatArray = npt.NDArray[np.float64]

__all__ = [
    "Model",
    "Batch",
    "Equilibrium",
    "SwitchingLaw",
    "Controller",
    "lqr",
    "care",
    "eigenvalues",
    "controllability_rank",
    "parameter_table",
    "batch_defaults",
    "task_facts",
    "expert_defaults",
    "profile",
    "force_length",
    "force_length_optimum",
    "force_length_params",
    "force_length_names",
    "DEFAULT_DISTURBANCE_STD",
    "DEFAULT_DISTURBANCE_TAU",
    "END_REASONS",
]

DEFAULT_DISTURBANCE_STD: float
DEFAULT_DISTURBANCE_TAU: float
END_REASONS: tuple[str, ...]

@final
class Equilibrium:
    @property
    def state(self) -> FloatArray: ...
    @property
    def excitation(self) -> FloatArray: ...
    @property
    def torque(self) -> float: ...

@final
class SwitchingLaw:
    def __new__(cls, kp: float, kd: float, theta0: float) -> SwitchingLaw: ...
    @staticmethod
    def ga_fit() -> SwitchingLaw: ...
    @staticmethod
    def table_b3() -> SwitchingLaw: ...
    @property
    def kp(self) -> float: ...
    @property
    def kd(self) -> float: ...
    @property
    def theta0(self) -> float: ...
    def __call__(self, theta: float, omega: float, theta_ref: float = 0.0) -> float: ...

@final
class Controller:
    @staticmethod
    def constant(u: FloatArray) -> Controller: ...
    @staticmethod
    def linear(x_e: FloatArray, u_e: FloatArray, k: FloatArray) -> Controller: ...
    @staticmethod
    def gated(
        x_e: FloatArray, u_e: FloatArray, k: FloatArray, law: SwitchingLaw, gated: int = 0
    ) -> Controller: ...

@final
class Model:
    def __new__(
        cls,
        variant: str = "MG+SOL",
        *,
        force_length: str | tuple[str, str] = "asymmetric_gaussian",
        method: str = "sdirk3",
        max_step: float = 0.01,
        **params: float,
    ) -> Model: ...
    @property
    def variant(self) -> str: ...
    @property
    def state_names(self) -> list[str]: ...
    @property
    def muscles(self) -> list[str]: ...
    @property
    def params(self) -> dict[str, Any]: ...
    @property
    def inertia(self) -> float: ...
    @property
    def gbar(self) -> float: ...
    def derivatives(self, y: FloatArray, u: FloatArray, disturbance: float = 0.0) -> FloatArray: ...
    def residual(
        self, ydot: FloatArray, y: FloatArray, u: FloatArray, disturbance: float = 0.0
    ) -> FloatArray: ...
    def residual_jacobian(
        self, ydot: FloatArray, y: FloatArray, u: FloatArray, branch: str = "auto"
    ) -> tuple[FloatArray, FloatArray, FloatArray]: ...
    def equilibrium(self, a: float) -> Equilibrium: ...
    def equilibrium_activations(self, a_mg: float, a_sol: float) -> Equilibrium: ...
    def linearize(
        self, y: FloatArray, u: FloatArray, branch: str = "activation"
    ) -> tuple[FloatArray, FloatArray]: ...
    def condition_7_17(self, y: FloatArray) -> float: ...
    def ankle_torque(self, y: FloatArray) -> float: ...
    def muscle_quantities(self, y: FloatArray) -> dict[str, list[float]]: ...
    def integrate(
        self,
        y0: FloatArray,
        u: FloatArray,
        dt: float,
        disturbance: FloatArray | None = None,
    ) -> tuple[FloatArray, dict[str, int]]: ...
    def simulate(
        self,
        controller: Controller,
        y0: FloatArray,
        duration: float = 5.0,
        *,
        dt: float = 0.01,
        delay: float = 0.0,
        disturbance_std: float = 0.0,
        disturbance_tau: float = 0.2,
        seed: int = 0,
        fall_min: float = ...,  # -0.035 rad (pyo3's signature writes a negative default as ...)
        fall_max: float = 0.26,
    ) -> dict[str, Any]: ...

def lqr(a: FloatArray, b: FloatArray, q: FloatArray, r: FloatArray) -> FloatArray: ...
def care(a: FloatArray, b: FloatArray, q: FloatArray, r: FloatArray) -> FloatArray: ...
def eigenvalues(a: FloatArray) -> npt.NDArray[np.complex128]: ...
def controllability_rank(a: FloatArray, b: FloatArray) -> int: ...
def parameter_table() -> list[dict[str, Any]]: ...
def batch_defaults() -> dict[str, Any]: ...
def task_facts() -> dict[str, dict[str, Any]]: ...
def expert_defaults() -> dict[str, Any]: ...
def profile(
    task: str = "QuietStanding",
    num_envs: int = 4096,
    excitation: str = "random",
    warmup: int = 20,
    steps: int = 200,
    seed: int = 0,
) -> dict[str, Any]: ...
def force_length(
    name: str, l: ArrayLike, params: ArrayLike | None = None
) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]: ...
def force_length_optimum(name: str, params: ArrayLike | None = None) -> tuple[float, float]: ...
def force_length_params(name: str) -> list[float]: ...
def force_length_names() -> list[str]: ...

@final
class Batch:
    def __new__(
        cls,
        task: str,
        num_envs: int,
        *,
        num_threads: int | None = None,
        dt: float = 0.01,
        max_steps: int = 1000,
        obs_delay: float = 0.0,
        obs_noise: float | ArrayLike | None = 0.0,
        disturbance_std: float = 0.64,
        symmetric: bool = False,
        autoreset: str = "next_step",
        randomize: bool | dict[str, tuple[float, float]] | None = None,
        recoverable_starts: bool = False,
        params: dict[str, float] | None = None,
        force_length: str | tuple[str, str] = "asymmetric_gaussian",
        method: str = "sdirk3",
        max_step: float = 0.01,
        observation: str = "state",
        sensors: dict[str, dict[str, float] | None] | None = None,
        lanes: bool = False,
    ) -> Batch: ...
    @property
    def init_kwargs(self) -> dict[str, Any]: ...
    @property
    def num_envs(self) -> int: ...
    @property
    def obs_dim(self) -> int: ...
    @property
    def act_dim(self) -> int: ...
    @property
    def muscles(self) -> list[str]: ...
    @property
    def task(self) -> str: ...
    @property
    def dt(self) -> float: ...
    @property
    def max_steps(self) -> int: ...
    @property
    def autoreset(self) -> str: ...
    @property
    def num_threads(self) -> int: ...
    @property
    def obs_names(self) -> list[str]: ...
    @property
    def obs_low(self) -> npt.NDArray[np.float32]: ...
    @property
    def obs_high(self) -> npt.NDArray[np.float32]: ...
    @property
    def act_low(self) -> npt.NDArray[np.float32]: ...
    @property
    def act_high(self) -> npt.NDArray[np.float32]: ...
    def reset(
        self, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[npt.NDArray[np.float32], dict[str, Any]]: ...
    def reset_envs(
        self, mask: ArrayLike, seed: int | None = None, params: dict[str, Any] | None = None
    ) -> tuple[npt.NDArray[np.float32], dict[str, Any]]: ...
    def step(
        self, actions: ArrayLike, info: bool = True
    ) -> tuple[
        npt.NDArray[np.float32],
        FloatArray,
        npt.NDArray[np.bool_],
        npt.NDArray[np.bool_],
        dict[str, Any],
    ]: ...
    def render_state(self, index: int) -> dict[str, Any]: ...
    def params(self, index: int) -> dict[str, Any]: ...
    def state(self) -> FloatArray: ...
    def reference_state(self) -> FloatArray: ...
    def reference_excitation(self) -> FloatArray: ...
    def reference_observation(self) -> FloatArray: ...
    def _set_state(self, index: int, state: ArrayLike) -> None: ...
    def expert_step(
        self,
        x_e: ArrayLike,
        u_e: ArrayLike,
        k: ArrayLike,
        plan: ArrayLike,
        *,
        knot_steps: int = 10,
        knots: int = 3,
        tail_steps: int = 50,
        samples: int = 16,
        iterations: int = 3,
        elites: int = 4,
        sigma: float = 0.1,
        clairvoyant: bool = False,
    ) -> tuple[FloatArray, FloatArray, FloatArray]: ...
    def stats(self) -> dict[str, int]: ...
    @staticmethod
    def default_ranges() -> dict[str, tuple[float, float]]: ...
    def __getnewargs_ex__(self) -> tuple[tuple[str, int], dict[str, Any]]: ...
