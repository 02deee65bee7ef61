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
    """An equilibrium: `state`, `excitation` and ankle `torque` (N m)."""
    @property
    def state(self) -> FloatArray: ...
    @property
    def excitation(self) -> FloatArray: ...
    @property
    def torque(self) -> float: ...

@final
class SwitchingLaw:
    """The switching law of eq. 6.1: s = H(k_p(θ − θ_ref − θ_0) + k_d θ̇)."""
    def __new__(cls, kp: float, kd: float, theta0: float) -> SwitchingLaw: ...
    @staticmethod
    def ga_fit() -> SwitchingLaw:
        """Ch. 6's GA fit: k_p = 1.264, k_d = 1.57, θ_0 = −0.0011 rad (§6.1.4)."""
    @staticmethod
    def table_b3() -> SwitchingLaw:
        """Table B.3's parameters: k_p = 0.92, k_d = 0.23, with Ch. 6's θ_0."""
    @property
    def kp(self) -> float: ...
    @property
    def kd(self) -> float: ...
    @property
    def theta0(self) -> float: ...
    def __call__(self, theta: float, omega: float, theta_ref: float = 0.0) -> float: ...

@final
class Controller:
    """A feedback law: `Controller.constant(u)`, `Controller.linear(x_e, u_e, K)` or
    `Controller.gated(x_e, u_e, K, law, gated=0)`.
    """
    @staticmethod
    def constant(u: FloatArray) -> Controller:
        """Constant excitation u (open loop)."""
    @staticmethod
    def linear(x_e: FloatArray, u_e: FloatArray, k: FloatArray) -> Controller:
        """u = u_e − K(x − x_e), clipped to [0, 1]."""
    @staticmethod
    def gated(
        x_e: FloatArray, u_e: FloatArray, k: FloatArray, law: SwitchingLaw, gated: int = 0
    ) -> Controller:
        """Linear feedback with muscle `gated`'s excitation switched by `law` about θ_ref = x_e[0]."""

@final
class Model:
    """The musculoskeletal model of the thesis: "SOL", "MG" or "MG+SOL". Any parameter as a keyword."""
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
    def state_names(self) -> list[str]:
        """Names of the state components, in order."""
    @property
    def muscles(self) -> list[str]:
        """Muscle names in excitation order."""
    @property
    def params(self) -> dict[str, Any]:
        """Every parameter after the §4.3.1.5 tuning, by its keyword name."""
    @property
    def inertia(self) -> float:
        """I_a (kg m²) and ḡ (N m) of eq. 4.4."""
    @property
    def gbar(self) -> float: ...
    def derivatives(self, y: FloatArray, u: FloatArray, disturbance: float = 0.0) -> FloatArray:
        """dy/dt of the implicit model at state y and excitation u (in [0, 1])."""
    def residual(
        self, ydot: FloatArray, y: FloatArray, u: FloatArray, disturbance: float = 0.0
    ) -> FloatArray:
        """The residual F(ẏ, y, u) of the implicit model (eqs. 5.2-5.5 / 5.8-5.13)."""
    def residual_jacobian(
        self, ydot: FloatArray, y: FloatArray, u: FloatArray, branch: str = "auto"
    ) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Analytic Jacobians (F_ydot, F_y, F_u) of the residual."""
    def equilibrium(self, a: float) -> Equilibrium:
        """Equilibrium at activation `a`: the muscle's own (one muscle, eqs. 5.6-5.7) or the MG's
        with equal relative fibre lengths (MG+SOL, eqs. 5.14-5.17).
        """
    def equilibrium_activations(self, a_mg: float, a_sol: float) -> Equilibrium:
        """MG+SOL equilibrium with both activations given (eqs. 5.14-5.16, no eq. 5.17)."""
    def linearize(
        self, y: FloatArray, u: FloatArray, branch: str = "activation"
    ) -> tuple[FloatArray, FloatArray]:
        """(A, B) of the linearisation at state y and excitation u. `branch` ("activation",
        "deactivation" or "auto") picks the side of eq. 4.15 where u = a.
        """
    def condition_7_17(self, y: FloatArray) -> float:
        """Left-hand side of condition 7.17, ∂(Σ f_t r)/∂θ − ḡ cos θ at fixed fibre lengths (N m/rad):
        positive where a static feedback without θ̇ could stabilise the equilibrium at state y.
        """
    def ankle_torque(self, y: FloatArray) -> float:
        """Ankle torque Σ f_m0 f_t r (N m) at state y."""
    def muscle_quantities(self, y: FloatArray) -> dict[str, list[float]]:
        """Tendon force (N), moment arm (m), tendon and muscle-tendon lengths (m) per muscle at y."""
    def integrate(
        self,
        y0: FloatArray,
        u: FloatArray,
        dt: float,
        disturbance: FloatArray | None = None,
    ) -> tuple[FloatArray, dict[str, int]]:
        """Integrate from y0 under the excitations u (T x M, one row per interval of dt seconds,
        held constant), returning the (T + 1) x N states and the integrator's work counters.
        """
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
    ) -> dict[str, Any]:
        """Closed-loop simulation of `controller` from y0 with zero-order hold at `dt`, optional
        feedback `delay` (s) and disturbance torque of stationary std `disturbance_std` (N m).
        """

def lqr(a: FloatArray, b: FloatArray, q: FloatArray, r: FloatArray) -> FloatArray:
    """K = R⁻¹BᵀP for u = u_e − K(x − x_e), from the CARE solved in Rust."""

def care(a: FloatArray, b: FloatArray, q: FloatArray, r: FloatArray) -> FloatArray:
    """The stabilising solution P of AᵀP + PA − PBR⁻¹BᵀP + Q = 0."""

def eigenvalues(a: FloatArray) -> npt.NDArray[np.complex128]:
    """Eigenvalues of a square matrix (complex128), from nalgebra's real Schur form."""

def controllability_rank(a: FloatArray, b: FloatArray) -> int:
    """Rank of the controllability matrix [B, AB, ..., A^{n−1}B]."""

def parameter_table() -> list[dict[str, Any]]:
    """Every parameter: name (as a `Model` keyword), unit, MG and SOL defaults, source and meaning."""

def batch_defaults() -> dict[str, Any]:
    """The default of every `Batch` keyword (`None` where the keyword's default is `None`: one thread
    per core, no randomisation, the default subject), from the core's constants.
    """

def task_facts() -> dict[str, dict[str, Any]]:
    """Each task's facts from the core's task table (`env::Task`): model variant, muscles, reference
    and start activations (the MG's for two muscles), whether the target is observed, observation
    names; the fall band (rad), the reward weights (`upright`, `sway`, `effort`, and `sway_scale`
    in rad), the score range (return / steps) and the state layout's slices (`theta`, `omega`,
    `fiber`, `activation`: (start, stop) into the state).
    """

def expert_defaults() -> dict[str, Any]:
    """The expert's default settings (`env::DEFAULT_EXPERT`), and the most knots a plan may have."""

def profile(
    task: str = "QuietStanding",
    num_envs: int = 4096,
    excitation: str = "random",
    warmup: int = 20,
    steps: int = 200,
    seed: int = 0,
) -> dict[str, Any]:
    """Where one env-step's time goes on one thread (`swaygym::env::profile`): a batch of `task`
    with every setting at its default, `warmup` untimed then `steps` timed control steps under
    "random" or "constant" excitations. Returns {"rows": [(part, ns per env-step)], "residuals":
    per env-step, "jacobians": per env-step}.
    """

def force_length(
    name: str, l: ArrayLike, params: ArrayLike | None = None
) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
    """Value f and slope df/dl of curve `name` at each length of `l` (1-D). With `params` (the
    thesis's own, in its units) the raw curve; without, the normalised one the muscle uses.
    """

def force_length_optimum(name: str, params: ArrayLike | None = None) -> tuple[float, float]:
    """(l_m, f_m): the optimal length and force of curve `name` (as for `force_length`)."""

def force_length_params(name: str) -> list[float]:
    """The thesis's fitted parameters of curve `name` on its simulated data (§A.2)."""

def force_length_names() -> list[str]:
    """The curve names, in the order of chapter 3."""

@final
class Batch:
    """N environments of one task stepped in Rust (see `swaygym.vector` and `swaygym.sb3`)."""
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
    def init_kwargs(self) -> dict[str, Any]:
        """Keyword arguments that rebuild this batch: `Batch(**b.init_kwargs)`."""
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
    def obs_names(self) -> list[str]:
        """Names of the observation components."""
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
    ) -> tuple[npt.NDArray[np.float32], dict[str, Any]]:
        """Reset every env. Env i's stream is seeded from seed + i; seed None keeps the streams (or
        draws one from the OS on the first reset). options={"params": {...}} fixes parameters.
        """
    def reset_envs(
        self, mask: ArrayLike, seed: int | None = None, params: dict[str, Any] | None = None
    ) -> tuple[npt.NDArray[np.float32], dict[str, Any]]:
        """Reset only the envs where `mask` is true (optionally reseeding just those, from seed + i).
        `params` (a dict of `Model` keywords) fixes the subject of those envs' next episode, as
        options={"params": ...} does for `reset`: several calls give envs different subjects.
        """
    def step(
        self, actions: ArrayLike, info: bool = True
    ) -> tuple[
        npt.NDArray[np.float32],
        FloatArray,
        npt.NDArray[np.bool_],
        npt.NDArray[np.bool_],
        dict[str, Any],
    ]:
        """Step every env; returns (obs, reward, terminated, truncated, info). With info=False the
        info dict is empty (no "final_obs" either) and is not evaluated, for callers that never
        read it (random search, evaluation sweeps).
        """
    def render_state(self, index: int) -> dict[str, Any]:
        """What a renderer needs for env `index`."""
    def params(self, index: int) -> dict[str, Any]:
        """Model parameters of env `index` (its current subject)."""
    def state(self) -> FloatArray:
        """The true (undelayed, noiseless) state of every env, `(num_envs, n_states)` float64: what
        `render_state` gives for one env, for all of them in one call.
        """
    def reference_state(self) -> FloatArray:
        """Each env's reference equilibrium state (its current subject's), `(num_envs, n_states)`."""
    def reference_excitation(self) -> FloatArray:
        """Each env's reference excitation (its current subject's), `(num_envs, n_muscles)`."""
    def reference_observation(self) -> FloatArray:
        """Each env's observation at its reference equilibrium and excitation (its current
        subject's), noiseless and undelayed, `(num_envs, obs_dim)`: the agents' frame's origin.
        """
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
    ) -> tuple[FloatArray, FloatArray, FloatArray]:
        """The expert's excitations now (`env::expert`): every env's plan optimised on its own true
        state and model, correcting the per-env feedback u = u_e − K(x − x_e) (`x_e` (n, S),
        `u_e` (n, M), `k` (n, M, S)), warm-started from `plan` (n, knots, M). Returns the
        excitations (n, M) in [0, 1], the plans to pass back next step and the predicted returns
        (n,; NaN between replanning instants). The settings are `expert_defaults()`'s keywords;
        the text signature spells out `DEFAULT_EXPERT` and tests/test_core_facts.py holds it to it.
        """
    def stats(self) -> dict[str, int]:
        """Integrator work counters summed over envs since construction."""
    @staticmethod
    def default_ranges() -> dict[str, tuple[float, float]]:
        """Default per-env parameter ranges for `randomize=True`."""
    def __getnewargs_ex__(self) -> tuple[tuple[str, int], dict[str, Any]]: ...
