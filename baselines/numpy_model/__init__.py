"""The QuietStanding task in plain NumPy: "what a user would otherwise write".

The same MG+SOL model as the Rust core (docs/model.md), with the same parameters (read from
``swaygym.Model("MG+SOL").params``, so the tuned foot angle φ and SOL slack length come with
them), written the way a Python user would write it without swaygym: vectorised over a batch of
envs in NumPy and integrated with explicit RK4 at 1 ms substeps (10 per 10 ms control step).

Explicit form (eq. 4.3)
-----------------------
The Rust core integrates the implicit balance

    f_t = (a f_l f_v(l̇_m, a) + f_p + β l̇_m / l̇_max) cos α

and never divides by a·f_l or cos α. An explicit integrator needs l̇_m itself, so here the balance
is solved for the fibre velocity at each evaluation: with F = f_t / cos α − f_p (the force the
contractile element and the damper must carry) and c = a·f_l, solve

    c f_v(v) + (β / l̇_max) v = F

on the branch of eq. 4.12 that F picks (shortening if F ≤ c, since f_v(0) = 1). Each branch of
eq. 4.12 is a ratio of linear functions of v, so this is a quadratic in v, solved in closed form
(its numerically stable root); with β = 0 it is the textbook inversion v = f_v⁻¹(F / (a f_l)).
This is the same root the Rust Newton solve finds, except where one of the clamps the explicit
form needs binds:

- ``a·f_l ≥ MIN_ACTIVE_FORCE`` (0.01): at a → 0 or f_l → 0 (fibre shorter than ≈ 0.46 l_m0 on the
  asymmetric Gaussian) the inversion divides by a·f_l (with β = 0 it has no solution at all), so
  c is floored at 0.01 of f_m0.
- ``|l̇_m| ≤ l̇_max``: near the poles of the inverse (F/c → −a_f on shortening, F/c → f̄_l on
  lengthening) v runs off to ±∞; it is clipped to the muscle's maximum velocity l̇_max.
- After every 1 ms substep a is projected onto [0, 1] and l_m onto l_m ≥ 0.4 l_m0 (the Rust core
  projects the same way after each 10 ms step).

Neither clamp binds near the QuietStanding reference (a ≈ 0.13-0.17, f_l ≈ 1, |v| ≪ l̇_max), so
there the two implementations integrate the same ODE and differ only by integration error
(``python -m baselines.numpy_model`` checks this). In 1000 control steps of 256 envs under
uniform random excitations neither bound once (RK4 evaluations, per muscle); under bang-bang
excitations (u ∈ {0, 1}) the a·f_l floor bound in 18 of about 2·10⁷ evaluations (a → 0). The
|v| clip does bind at states off the trajectories (fibre lengths perturbed by 10 % at fixed θ,
where the Rust root lies beyond l̇_max, above all for the SOL with l̇_max = 2 l_m0/s).

The task
--------
As the Rust ``QuietStanding`` task (docs/environments.md, ``src/task.rs``, ``src/batch.rs``): start
at
the a_MG = 0.13 equilibrium with θ + N(0, (0.2°)²); an Ornstein-Uhlenbeck disturbance torque
(σ = 0.64 N m, τ = 0.2 s) started stationary, advanced with its exact transition once per
control step and held over it; excitations clipped to [0, 1]; reward = upright + sway + effort;
termination when θ leaves [−0.035, 0.26] rad or the state is not finite; truncation after
``max_steps``; observations are the state clipped into the same bounds, float32. The random
streams are NumPy's, not the Rust ChaCha8 streams, so trajectories match in distribution only.
Observation delay and sensor noise (both off by default in the Rust env) are not modelled.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, cast

import gymnasium as gym
import numpy as np
import numpy.typing as npt
import swaygym
from gymnasium import spaces
from swaygym.options import FALL_BAND, REWARD_WEIGHTS

__all__ = [
    "MIN_ACTIVE_FORCE",
    "MgSolNumpy",
    "NumpyQuietStanding",
    "NumpyQuietStandingEnv",
    "validate",
]

FloatArray = npt.NDArray[np.float64]

#: Floor on a·f_l in the explicit fibre-velocity inversion (normalised force).
MIN_ACTIVE_FORCE = 0.01
#: Shortest admissible fibre, as a fraction of l_m0 (as the Rust integrator's projection).
MIN_FIBER_RATIO = 0.4
#: Fall band (rad): a task fact, read from the core (:data:`swaygym.options.FALL_BAND`); the
#: physics below stays this module's own, an independent re-implementation.
FALL_MIN, FALL_MAX = FALL_BAND
#: Reward weights: task facts too (:data:`swaygym.options.REWARD_WEIGHTS`).
W_UPRIGHT, W_SWAY, W_EFFORT = (REWARD_WEIGHTS[k] for k in ("upright", "sway", "effort"))
SWAY_SCALE = math.radians(2.0)
START_THETA_STD = math.radians(0.2)
DISTURBANCE_TAU = 0.2
REFERENCE_ACTIVATION = 0.13
#: Observation bounds: θ, θ̇, l_MG, l_SOL, a_MG, a_SOL.
OBS_LOW = np.array([-0.5, -10.0, 0.0, 0.0, 0.0, 0.0], dtype=np.float32)
OBS_HIGH = np.array([0.5, 10.0, 0.25, 0.25, 1.0, 1.0], dtype=np.float32)

# Asymmetric Gaussian force-length fit of §A.2.0.4 (eq. 3.7), normalised by f_m = 2.300 and
# l_m = 2.052.
_FL_C = (0.144 / 2.300, 2.437 / 2.300, 2.041 / 2.052, 0.474 / 2.052, 0.200)
_MUSCLES = ("mg", "sol")


@dataclass(frozen=True)
class _Constants:
    """Per-muscle constants as arrays of shape (2,) (MG, SOL), plus the body's."""

    inertia: float
    gbar: float
    d0: float
    di: FloatArray
    psi0: FloatArray
    fm0: FloatArray
    lm0: FloatArray
    lt0: FloatArray
    vmax: FloatArray  # l̇_max in m/s
    af: FloatArray
    flen: FloatArray
    damping: FloatArray  # β / l̇_max (s/m)
    pen_h: FloatArray  # l_m0 sin α_0
    sin_max: float
    cos_max: float
    eps_t: FloatArray
    ft_toe: FloatArray
    k1_t: FloatArray
    k2_t: FloatArray
    kt_eps_t: FloatArray
    k1_p: FloatArray
    k2_p: FloatArray
    tau_a: FloatArray
    tau_d: FloatArray
    lm_min: FloatArray


def _constants(p: dict[str, Any]) -> _Constants:
    if p["force_length"] != "asymmetric_gaussian":
        raise ValueError(f"force_length = {p['force_length']!r}: only the default is implemented")

    def arr(name: str) -> FloatArray:
        return np.array([float(p[f"{m}_{name}"]) for m in _MUSCLES])

    length = p["com_ratio"] * p["stature"] - p["foot_height"]
    di = arr("origin_distance")
    lm0, af, vmax = arr("lm0"), arr("af"), arr("vmax") * arr("lm0")
    eps0, toe = arr("eps0"), arr("toe_ratio")
    eps_t = toe * eps0
    kt, ft_toe = arr("kt"), arr("ft_toe")
    kpf, eps_m = arr("kpf"), arr("eps_m")
    return _Constants(
        inertia=p["leg_share"] * (p["mass"] * length**2 + p["inertia_zz"]),
        gbar=p["leg_share"] * p["mass"] * p["gravity"] * length,
        d0=p["insertion_distance"],
        di=di,
        psi0=p["foot_angle"] - np.arctan(p["origin_offset"] / di),
        fm0=arr("fm0"),
        lm0=lm0,
        lt0=arr("lt0"),
        vmax=vmax,
        af=af,
        flen=arr("flen"),
        damping=p["fiber_damping"] / vmax,
        pen_h=lm0 * np.sin(arr("alpha0")),
        sin_max=math.sin(p["max_pennation"]),
        cos_max=math.cos(p["max_pennation"]),
        eps_t=eps_t,
        ft_toe=ft_toe,
        k1_t=arr("k_lin") / eps0,
        k2_t=ft_toe / np.expm1(kt),
        kt_eps_t=kt / eps_t,
        k1_p=1.0 / np.expm1(kpf),
        k2_p=kpf / eps_m,
        tau_a=arr("tau_a"),
        tau_d=arr("tau_d"),
        lm_min=MIN_FIBER_RATIO * lm0,
    )


class MgSolNumpy:
    """The MG+SOL model as an explicit ODE ẏ = f(y, u, T_d) over a batch, integrated by RK4.

    State rows y = [θ, θ̇, l_MG, l_SOL, a_MG, a_SOL] (shape (N, 6)), excitations u (N, 2),
    disturbance torque T_d (N,).
    """

    def __init__(self, substep: float = 0.001, **params: float) -> None:
        # (mypy matches a ** dict's values against every keyword of Model, the strings
        # force_length and method too; these are only the floats of **params.)
        model_params = cast("dict[str, Any]", params)
        #: The Rust model with the same parameters (for the equilibria and the cross-checks).
        self.rust = swaygym.Model("MG+SOL", **model_params)
        self.params: dict[str, Any] = self.rust.params
        self.k = _constants(self.params)
        self.substep = substep
        #: How often each clamp bound, summed over muscles and evaluations since the last reset.
        self.clamp_counts = {"a_fl_floor": 0, "v_max": 0, "projection": 0}
        self.count_clamps = False

    def derivatives(self, y: FloatArray, u: FloatArray, td: FloatArray) -> FloatArray:
        """ẏ of the explicit form at (y, u, T_d) for every row."""
        k = self.k
        theta = y[:, 0:1]
        lm = y[:, 2:4]
        a = y[:, 4:6]
        # Geometry, eqs. 4.9 and 4.11.
        ang = k.psi0 + theta
        dd = k.d0 * k.di
        lmt = np.sqrt(k.d0 * k.d0 + k.di * k.di - 2.0 * dd * np.cos(ang))
        arm = dd * np.sin(ang) / lmt
        # Pennation, eq. 4.8, held at α_max for very short fibres.
        proj = np.sqrt(np.maximum(lm * lm - k.pen_h * k.pen_h, 0.0))
        cos_a = np.where(lm * k.sin_max <= k.pen_h, k.cos_max, proj / lm)
        # Tendon, eq. 4.7 (0 when slack).
        eps = (lmt - lm * cos_a) / k.lt0 - 1.0
        toe = k.k2_t * np.expm1(k.kt_eps_t * np.clip(eps, 0.0, k.eps_t))
        ft = np.where(eps > k.eps_t, k.k1_t * (eps - k.eps_t) + k.ft_toe, toe)
        # Force-length (eq. 3.7, clipped at 0) and passive force (eq. 4.13).
        ln = lm / k.lm0
        z = (ln - _FL_C[2]) / (_FL_C[3] + _FL_C[4] * ln)
        fl = np.maximum(_FL_C[1] * np.exp(-z * z) - _FL_C[0], 0.0)
        fp = k.k1_p * np.expm1(k.k2_p * np.maximum(ln - 1.0, 0.0))
        # Explicit fibre velocity: c f_v(v) + b v = F (module docstring).
        force = ft / cos_a - fp
        c_raw = a * fl
        c = np.maximum(c_raw, MIN_ACTIVE_FORCE)
        b = k.damping
        s = (k.af + (1.0 - k.af) * a) * k.vmax
        with np.errstate(divide="ignore", invalid="ignore"):
            # Shortening (v ≤ 0): b v² − B v − C = 0, C ≥ 0; its root ≤ 0.
            bs = k.af * (c + b * s) + force
            cs = k.af * s * (c - force)
            disc = np.sqrt(bs * bs + 4.0 * b * cs)
            v_short = np.where(bs > 0.0, -2.0 * cs / (bs + disc), (bs - disc) / (2.0 * b))
            # Lengthening (v > 0): A v² + B v − C = 0, C > 0; its root > 0.
            kk = 2.0 * (1.0 + 1.0 / k.af)
            m = (k.flen - 1.0) * s
            al = b * kk
            bl = kk * (c * k.flen - force) + b * m
            cl = m * (force - c)
            disc = np.sqrt(bl * bl + 4.0 * al * cl)
            v_long = np.where(bl > 0.0, 2.0 * cl / (bl + disc), (disc - bl) / (2.0 * al))
        v = np.where(force <= c, v_short, v_long)
        v_clip = np.minimum(np.maximum(v, -k.vmax), k.vmax)
        if self.count_clamps:
            floor, vmax = c_raw < MIN_ACTIVE_FORCE, v_clip != v
            self.clamp_counts["a_fl_floor"] += int(np.count_nonzero(floor))
            self.clamp_counts["v_max"] += int(np.count_nonzero(vmax))
            #: Rows of the last evaluation where a clamp bound.
            self.last_clamped = (floor | vmax).any(axis=1)
        # Activation, eqs. 4.15-4.16.
        mult = 0.5 + 1.5 * a
        rate = np.where(u > a, 1.0 / (k.tau_a * mult), mult / k.tau_d)
        out = np.empty_like(y)
        out[:, 0] = y[:, 1]
        torque = (k.fm0 * ft * arm).sum(axis=1)
        out[:, 1] = (k.gbar * np.sin(y[:, 0]) - torque + td) / k.inertia
        out[:, 2:4] = v_clip
        out[:, 4:6] = (u - a) * rate
        return out

    def _project(self, y: FloatArray) -> FloatArray:
        if self.count_clamps:
            bad = (y[:, 2:4] < self.k.lm_min) | (y[:, 4:6] < 0.0) | (y[:, 4:6] > 1.0)
            self.clamp_counts["projection"] += int(np.count_nonzero(bad))
        np.maximum(y[:, 2:4], self.k.lm_min, out=y[:, 2:4])
        np.minimum(np.maximum(y[:, 4:6], 0.0), 1.0, out=y[:, 4:6])
        return y

    def advance(self, y: FloatArray, u: FloatArray, td: FloatArray, dt: float) -> FloatArray:
        """RK4 from y over dt with u and T_d held, in substeps of at most ``substep``."""
        n = max(1, round(dt / self.substep))
        h = dt / n
        f = self.derivatives
        for _ in range(n):
            k1 = f(y, u, td)
            k2 = f(y + (0.5 * h) * k1, u, td)
            k3 = f(y + (0.5 * h) * k2, u, td)
            k4 = f(y + h * k3, u, td)
            y = self._project(y + (h / 6.0) * (k1 + 2.0 * (k2 + k3) + k4))
        return y

    def integrate(self, y0: FloatArray, u: FloatArray, dt: float) -> FloatArray:
        """As ``swaygym.Model.integrate``: u is T x 2 (held per interval); (T + 1) x 6 states."""
        y = np.asarray(y0, dtype=np.float64).reshape(1, 6).copy()
        u = np.asarray(u, dtype=np.float64).reshape(-1, 2)
        out = [y[0].copy()]
        td = np.zeros(1)
        for row in u:
            y = self.advance(y, row.reshape(1, 2), td, dt)
            out.append(y[0].copy())
        return np.array(out)


class NumpyQuietStanding:
    """N QuietStanding envs as one NumPy batch (next-step autoreset, as the Rust batch).

    ``reset(seed)`` returns the observations (N, 6); ``step(actions)`` takes (N, 2) excitations
    and returns (obs, reward, terminated, truncated). An env that ended in one step is reset by
    the next ``step`` call, which returns its first observation with reward 0 and both flags
    False (Gymnasium's ``AutoresetMode.NEXT_STEP``, the Rust batch's default). With
    ``autoreset=False`` the caller resets (used by :class:`NumpyQuietStandingEnv`).
    """

    def __init__(
        self,
        num_envs: int,
        *,
        dt: float = 0.01,
        substep: float = 0.001,
        max_steps: int = 1000,
        disturbance_std: float = swaygym.DEFAULT_DISTURBANCE_STD,
        autoreset: bool = True,
        params: dict[str, float] | None = None,
    ) -> None:
        if num_envs < 1:
            raise ValueError(f"num_envs = {num_envs} must be >= 1")
        self.num_envs = num_envs
        self.dt = dt
        self.max_steps = max_steps
        self.disturbance_std = disturbance_std
        self.autoreset = autoreset
        self.model = MgSolNumpy(substep=substep, **(params or {}))
        ref = self.model.rust.equilibrium(REFERENCE_ACTIVATION)
        #: The reference equilibrium state (6,) and its excitations (2,).
        self.reference = np.asarray(ref.state, dtype=np.float64)
        self.reference_excitation = np.asarray(ref.excitation, dtype=np.float64)
        self.theta_ref = float(self.reference[0])
        self._phi = math.exp(-dt / DISTURBANCE_TAU)
        self.rng = np.random.default_rng()
        self.y = np.tile(self.reference, (num_envs, 1))
        self.td = np.zeros(num_envs)
        self.count = np.zeros(num_envs, dtype=np.int64)
        self.needs_reset = np.ones(num_envs, dtype=bool)

    def _reset_rows(self, rows: npt.NDArray[np.bool_]) -> None:
        k = int(np.count_nonzero(rows))
        if k == 0:
            return
        y = np.tile(self.reference, (k, 1))
        y[:, 0] += START_THETA_STD * self.rng.standard_normal(k)
        self.y[rows] = y
        if self.disturbance_std > 0.0:
            self.td[rows] = self.disturbance_std * self.rng.standard_normal(k)
        else:
            self.td[rows] = 0.0
        self.count[rows] = 0
        self.needs_reset[rows] = False

    def observe(self) -> npt.NDArray[np.float32]:
        """The state, clipped into the observation bounds, as float32 (non-finite values: 0)."""
        obs = np.nan_to_num(self.y, nan=0.0, posinf=0.0, neginf=0.0).astype(np.float32)
        return np.clip(obs, OBS_LOW, OBS_HIGH)

    def reset(self, seed: int | None = None) -> npt.NDArray[np.float32]:
        """Reset every env (seeding the batch's NumPy generator when ``seed`` is given)."""
        if seed is not None:
            self.rng = np.random.default_rng(seed)
        self._reset_rows(np.ones(self.num_envs, dtype=bool))
        return self.observe()

    def step(
        self, actions: npt.ArrayLike
    ) -> tuple[npt.NDArray[np.float32], FloatArray, npt.NDArray[np.bool_], npt.NDArray[np.bool_]]:
        """One 10 ms control step of every env."""
        u = np.clip(np.asarray(actions, dtype=np.float64).reshape(self.num_envs, 2), 0.0, 1.0)
        restart = self.needs_reset.copy() if self.autoreset else np.zeros(self.num_envs, bool)
        self.y = self.model.advance(self.y, u, self.td, self.dt)
        if self.disturbance_std > 0.0:
            noise = self.rng.standard_normal(self.num_envs)
            self.td = (
                self._phi * self.td + self.disturbance_std * math.sqrt(1.0 - self._phi**2) * noise
            )
        self.count += 1
        theta = self.y[:, 0]
        finite = np.isfinite(self.y).all(axis=1)
        with np.errstate(invalid="ignore"):
            fallen = ~finite | (theta < FALL_MIN) | (theta > FALL_MAX)
        d = (theta - self.theta_ref) / SWAY_SCALE
        reward = (
            np.where(fallen, 0.0, W_UPRIGHT)
            - W_SWAY * (1.0 - np.exp(-d * d))
            - W_EFFORT * (u * u).mean(axis=1)
        )
        truncated = ~fallen & (self.count >= self.max_steps)
        terminated = fallen
        if self.autoreset:
            self._reset_rows(restart)
            reward[restart] = 0.0
            terminated[restart] = False
            truncated[restart] = False
            self.needs_reset |= terminated | truncated
        return self.observe(), np.nan_to_num(reward), terminated, truncated


class NumpyQuietStandingEnv(gym.Env[npt.NDArray[np.float32], npt.NDArray[np.floating[Any]]]):
    """One NumPy QuietStanding env (a batch of one) for ``gymnasium.vector.SyncVectorEnv``."""

    metadata: dict[str, Any] = {"render_modes": []}

    def __init__(self, **kwargs: Any) -> None:
        self.sim = NumpyQuietStanding(1, autoreset=False, **kwargs)
        self.observation_space = spaces.Box(OBS_LOW, OBS_HIGH, dtype=np.float32)
        self.action_space = spaces.Box(0.0, 1.0, shape=(2,), dtype=np.float32)
        self._seeded = False

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[npt.NDArray[np.float32], dict[str, Any]]:
        super().reset(seed=seed)
        if seed is None and not self._seeded:
            # First reset without a seed: draw one from Gymnasium's np_random, as SwayEnv does.
            seed = int(self.np_random.integers(2**63 - 1))
        self._seeded = True
        return self.sim.reset(seed)[0], {}

    def step(
        self, action: npt.NDArray[np.floating[Any]]
    ) -> tuple[npt.NDArray[np.float32], float, bool, bool, dict[str, Any]]:
        obs, reward, terminated, truncated = self.sim.step(np.asarray(action).reshape(1, 2))
        return obs[0], float(reward[0]), bool(terminated[0]), bool(truncated[0]), {}


def validate(verbose: bool = True) -> dict[str, float]:
    """Check the NumPy model against the Rust one (see the module docstring); returns the errors.

    1. ẏ at the reference and at perturbed states against ``Model.derivatives`` (the implicit
       balance solved by Newton), where no clamp binds.
    2. From the a_MG = 0.13 equilibrium with its excitations and no disturbance: max |Δθ| over 1 s.
    3. A constant excitation step from that equilibrium: θ(t) over 1 s against
       ``Model.integrate`` (SDIRK3 at 10 ms, the env's integrator, and at 1 ms).
    4. The task: the NumPy batch against the Rust batch from the same start states.
    """
    say = print if verbose else (lambda *a, **k: None)
    model = MgSolNumpy()
    eq = model.rust.equilibrium(REFERENCE_ACTIVATION)
    y_e, u_e = np.asarray(eq.state), np.asarray(eq.excitation)
    res: dict[str, float] = {}
    res |= _check_derivatives(model, y_e, u_e, say)
    res |= _check_equilibrium(model, y_e, u_e, say)
    res |= _check_step(model, y_e, u_e, say)
    res |= _check_task(u_e, say)
    ok = (
        res["derivative_rel_err"] < 1e-8
        and res["equilibrium_dtheta"] < 1e-4
        and res["step_err_sdirk3_10ms"] < 1e-3
        and res["task_same_end"] == 1.0
        and res["task_flags_equal"] == 1.0
        and res["task_reward_err"] < 1e-4
    )
    say("PASS" if ok else "FAIL")
    res["ok"] = float(ok)
    return res


Say = Callable[..., None]


def _check_derivatives(
    model: MgSolNumpy, y_e: FloatArray, u_e: FloatArray, say: Say
) -> dict[str, float]:
    """Check 1: ẏ at 200 random states against ``Model.derivatives``."""
    rust = model.rust
    rng = np.random.default_rng(0)
    lm0 = model.k.lm0
    rel, rel_clamped, n_clamped = 0.0, 0.0, 0
    model.count_clamps = True
    for _ in range(200):
        y = y_e.copy()
        y[0] += rng.uniform(-0.02, 0.05)
        y[1] = rng.uniform(-0.3, 0.3)
        y[2:4] *= 1.0 + rng.uniform(-0.1, 0.1, 2)
        y[4:6] = rng.uniform(0.05, 0.6, 2)
        u = rng.uniform(0.0, 1.0, 2)
        td = rng.uniform(-2.0, 2.0)
        d_np = model.derivatives(y.reshape(1, 6), u.reshape(1, 2), np.array([td]))[0]
        d_rs = np.asarray(rust.derivatives(y, u, td))
        scale = np.array([1.0, 1.0, lm0[0], lm0[1], 1.0, 1.0])
        e = float(np.max(np.abs(d_np - d_rs) / (scale * (1.0 + np.abs(d_rs / scale)))))
        if model.last_clamped[0]:
            rel_clamped, n_clamped = max(rel_clamped, e), n_clamped + 1
        else:
            rel = max(rel, e)
    say(
        f"1. dy/dt vs Model.derivatives at 200 random states (θ_e − 0.02..+0.05 rad, l_m ± 10%, "
        f"a, u random): max relative error {rel:.2e} where no clamp binds; "
        f"{n_clamped} states where |v| ≤ l̇_max bound (the Rust root lies beyond l̇_max), "
        f"max error {rel_clamped:.2e} there"
    )
    say(f"   clamp counts (per muscle and evaluation): {model.clamp_counts}")
    d_eq = model.derivatives(y_e.reshape(1, 6), u_e.reshape(1, 2), np.zeros(1))[0]
    say(f"   at the equilibrium: |dy/dt| max {np.max(np.abs(d_eq)):.2e}")
    return {"derivative_rel_err": rel}


def _check_equilibrium(
    model: MgSolNumpy, y_e: FloatArray, u_e: FloatArray, say: Say
) -> dict[str, float]:
    """Check 2: the equilibrium holds for 1 s without disturbance."""
    steps, dt = 100, 0.01
    traj = model.integrate(y_e, np.tile(u_e, (steps, 1)), dt)
    dtheta = float(np.max(np.abs(traj[:, 0] - y_e[0])))
    say(
        f"2. a_MG = 0.13 equilibrium (θ_e = {y_e[0]:.6f} rad), u = u_e = {u_e.round(6)}, "
        f"no disturbance, 1 s: max |Δθ| = {dtheta:.2e} rad, max |Δy| = "
        f"{np.max(np.abs(traj - y_e)):.2e}"
    )
    return {"equilibrium_dtheta": dtheta}


def _check_step(model: MgSolNumpy, y_e: FloatArray, u_e: FloatArray, say: Say) -> dict[str, float]:
    """Check 3: θ(t) after an excitation step against the Rust integrator at 10 ms and 1 ms."""
    steps, dt = 100, 0.01
    du = np.array([0.02, 0.02])
    u_step = np.tile(u_e + du, (steps, 1))
    model.clamp_counts = dict.fromkeys(model.clamp_counts, 0)
    th_np = model.integrate(y_e, u_step, dt)[:, 0]
    th_rs, _ = model.rust.integrate(y_e, u_step, dt)
    th_rs = np.asarray(th_rs)[:, 0]
    fine = swaygym.Model("MG+SOL", max_step=0.001)
    th_fine = np.asarray(fine.integrate(y_e, u_step, dt)[0])[:, 0]
    err = float(np.max(np.abs(th_np - th_rs)))
    err_fine = float(np.max(np.abs(th_np - th_fine)))
    say(f"3. excitation step u = u_e + {du} for 1 s from the equilibrium:")
    say("   t (s)   θ NumPy RK4 1 ms   θ Rust SDIRK3 10 ms   θ Rust SDIRK3 1 ms   NumPy − Rust")
    for i in range(0, steps + 1, 10):
        say(
            f"   {i * dt:4.2f}   {th_np[i]:+.8f}        {th_rs[i]:+.8f}           "
            f"{th_fine[i]:+.8f}          {th_np[i] - th_rs[i]:+.2e}"
        )
    say(
        f"   max |θ_NumPy − θ_Rust| = {err:.2e} rad (SDIRK3 10 ms), {err_fine:.2e} rad "
        f"(SDIRK3 1 ms); clamps that bound: {model.clamp_counts}"
    )
    return {"step_err_sdirk3_10ms": err, "step_err_sdirk3_1ms": err_fine}


def _check_task(u_e: FloatArray, say: Say) -> dict[str, float]:
    """Check 4: the same start states as the Rust batch, no disturbance, open loop at u_e."""
    n, steps = 64, 300
    rb = swaygym.Batch("QuietStanding", n, num_threads=1, disturbance_std=0.0)
    rb.reset(seed=1)
    nb = NumpyQuietStanding(n, disturbance_std=0.0)
    nb.reset(seed=1)
    nb.y[:, 0] = rb.state()[:, 0]
    act = np.tile(u_e, (n, 1))
    first = np.full((2, n), steps)
    d_obs = d_rew = 0.0
    flags_equal = True
    for t in range(steps):
        o_r, r_r, te_r, tr_r, _ = rb.step(act)
        o_n, r_n, te_n, tr_n = nb.step(act)
        live = (first[0] >= t) & (first[1] >= t)  # both still in their first episode
        d_obs = max(d_obs, float(np.max(np.abs(o_r - o_n)[live], initial=0.0)))
        d_rew = max(d_rew, float(np.max(np.abs(r_r - r_n)[live], initial=0.0)))
        flags_equal &= bool(np.all((te_r == te_n)[live]) and np.all((tr_r == tr_n)[live]))
        for k, done in enumerate((te_r | tr_r, te_n | tr_n)):
            first[k] = np.where(done & (first[k] == steps), t, first[k])
    same_end = bool(np.all(first[0] == first[1]))
    say(
        f"4. task: {n} envs from the Rust batch's start states (seed 1), no disturbance, u = u_e, "
        f"{steps} steps: first episodes end at the same step in every env: {same_end} "
        f"({int(np.sum(first[0] < steps))} fall, at steps {int(first[0].min())}-"
        f"{int(first[0][first[0] < steps].max(initial=0))}); terminated/truncated "
        f"agree: {flags_equal}; max |Δobs| {d_obs:.1e} (float32), max |Δreward| {d_rew:.1e}"
    )
    return {
        "task_obs_err": d_obs,
        "task_reward_err": d_rew,
        "task_same_end": float(same_end),
        "task_flags_equal": float(flags_equal),
    }
