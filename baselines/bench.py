"""Throughput of the swaygym envs against a NumPy re-implementation and a familiar yardstick.

    python -m baselines.bench                  # full run (~2-3 min on a 2-core machine)
    python -m baselines.bench --quick          # smoke run (seconds)
    python -m baselines.bench --seconds 2 --floor-ns 3400

Every number is env-steps per second (control steps of 10 ms times envs), measured in this run,
the median of ``--repeats`` (5) timed repeats of at least ``--seconds`` each, after a warm-up:

(a) the Rust VectorEnv (``gymnasium.make_vec(..., vectorization_mode="vector_entry_point")``, or
    ``swaygym._core.Batch`` where the vector env is not available) at N = 1, 16, 256, 4096 with
    1 and 2 threads, with constant near-equilibrium excitations [0.13, 0.167] and with random
    excitations (a pre-drawn pool of uniform [0, 1] action arrays, so drawing is not timed);
    and at N = 4096 once more with ``lanes=True`` (the envs stepped four at a time on SIMD
    lanes, issue 20), the rows marked ", lanes", which issue 20's goal table sets beside the
    default scalar step;
(b) the Stable-Baselines3 VecEnv ``swaygym.sb3.make_vec_env(id, 16)``, ``step()``;
(c) one ``gymnasium.make("swaygym/QuietStanding-v0")`` env stepped in a Python loop (reset on
    done);
(d) the NumPy model of :mod:`baselines.numpy_model` (explicit RK4, 1 ms substeps) as one batch
    at N = 16 and 4096, and as single envs under ``gymnasium.vector.SyncVectorEnv`` at N = 16;
(e) Gymnasium's ``Pendulum-v1`` under ``SyncVectorEnv`` (N = 16) and as one ``gymnasium.make``
    env in a Python loop;
(f) EnvPool's ``Pendulum-v1`` and ``Hopper-v4`` (``envpool.make_gymnasium``, random actions) at
    the Rust rows' N >= 64 and threads, when EnvPool is installed (``pip install swaygym[bench]``;
    skipped with a note otherwise);
(g) at N = 64, 256, 4096 with random excitations, in separate processes and in alternation
    (three rounds, so that all three see the same load): one batch on 1 thread, one on 2
    threads, and two independent 1-thread processes at once. The last, summed, over the first
    is what the two cores give without any threading, the yardstick of the 2-thread speed-up.

After the table it prints issue 20's goal table and, unless ``--no-profile``, the profile of one
env-step at N = 4096 on one thread (``swaygym._core.profile``: the integrator's residuals,
Jacobians, LU and solves, its rest, RNG, delay line, observation, reward, info, autoresets) with
the Python boundary above it (the gather into NumPy, the info dict, Gymnasium's VectorEnv); then
issue 11's goal table (throughput, cost of random against constant
excitations, growth of the per-env cost with N, the 1 -> 2 thread speed-up) from this run's
medians, and, unless ``--no-accuracy``, the integrator's error against scipy's Radau from
:mod:`baselines.accuracy` (smooth LQR closed loops, random excitations).

Episodes end and reset inside the timed loops as they would in training (autoreset for the
vector envs). ``--floor-ns X`` takes the criterion cost of one control step's residual and
Jacobian work (``cargo bench --features bench --bench step``, not run here) and prints the
achieved per-env step time at N = 4096, 1 thread, as a multiple of it. The Rust rows also list
the integrator's work per integrated step (residuals, Jacobians, step splits, from
``Batch.stats()``): random excitations cost several times the Newton work of near-equilibrium
ones, and the criterion step need not match either; ``--residual-ns R --jacobian-ns J`` prints
a floor scaled to that work.

Other processes on the machine slow the numbers, and not all alike (the 2-thread rows most):
the load average is printed at start and end.
"""

from __future__ import annotations

import argparse
import itertools
import os
import platform
import statistics
import subprocess
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, cast

import gymnasium as gym
import numpy as np
import swaygym
from tqdm import tqdm

from baselines.numpy_model import NumpyQuietStanding, NumpyQuietStandingEnv

if TYPE_CHECKING:
    from swaygym.vector import SwayVectorEnv

ENV_ID = "swaygym/QuietStanding-v0"
U_EQ = np.array([0.13, 0.167])
RUST_NS = (1, 16, 64, 256, 4096)
THREADS = (1, 2)
ENVPOOL_NS = (64, 256, 4096)
ENVPOOL_TASKS = ("Pendulum-v1", "Hopper-v4")
INDEPENDENT_NS = (64, 256, 4096)
NUMPY_NS = (16, 4096)
POOL = 16  # pre-drawn random action arrays, cycled
#: Suffix of the Rust rows stepped on SIMD lanes (``lanes=True``, issue 20).
LANES_SUFFIX = ", lanes"

Step = Callable[[], object]
Stats = Callable[[], dict[str, int]] | None
Setup = Callable[[], tuple[Step, Callable[[], None], Stats]]


@dataclass
class Case:
    group: str
    impl: str
    n: int
    setup: Setup
    threads: int | str = "-"
    actions: str = "constant"
    rates: list[float] = field(default_factory=list)
    #: Rust integrator work per integrated control step over the timed repeats (res, jac, splits).
    work: tuple[float, float, float] | None = None

    @property
    def key(self) -> tuple[str, int, int | str, str]:
        return (self.impl, self.n, self.threads, self.actions)

    @property
    def median(self) -> float:
        return statistics.median(self.rates) if self.rates else float("nan")


def have_vector() -> bool:
    """Whether ``gymnasium.make_vec`` reaches the Rust VectorEnv (``swaygym.vector``)."""
    try:
        spec = gym.spec(ENV_ID)
    except gym.error.Error:
        return False
    return spec.vector_entry_point is not None


def have_sb3() -> bool:
    try:
        import swaygym.sb3  # noqa: F401
    except ImportError:
        return False
    return True


def action_source(n: int, kind: str, dtype: type, seed: int = 0) -> Callable[[], np.ndarray]:
    """Constant equilibrium excitations, or a cycle through POOL pre-drawn random arrays."""
    if kind == "constant":
        a: np.ndarray = np.tile(U_EQ, (n, 1)).astype(dtype)
        return lambda: a
    rng = np.random.default_rng(seed)
    arrays: list[np.ndarray] = [rng.uniform(0.0, 1.0, (n, 2)).astype(dtype) for _ in range(POOL)]
    pool = itertools.cycle(arrays)
    return lambda: next(pool)


def have_envpool() -> bool:
    try:
        import envpool  # type: ignore[import-not-found]  # noqa: F401  (optional yardstick)
    except ImportError:
        return False
    return True


def envpool_case(task: str, n: int, threads: int) -> Case:
    def setup() -> tuple[Step, Callable[[], None], Stats]:
        import envpool

        env = envpool.make_gymnasium(task, num_envs=n, num_threads=threads, seed=0)
        env.reset()
        space = env.action_space
        rng = np.random.default_rng(0)
        pool = itertools.cycle(
            [
                rng.uniform(space.low, space.high, (n, *space.shape)).astype(space.dtype)
                for _ in range(POOL)
            ]
        )
        return (lambda: env.step(next(pool))), env.close, None

    return Case("f", f"EnvPool {task}", n, setup, threads=threads, actions="random")


def rust_vector_case(
    n: int,
    threads: int,
    kind: str,
    use_vector: bool,
    method: str | None = None,
    lanes: bool = False,
) -> Case:
    kw: dict[str, Any] = {} if method is None else {"method": method}
    if lanes:
        kw["lanes"] = True

    def setup() -> tuple[Step, Callable[[], None], Stats]:
        if use_vector:
            env = gym.make_vec(
                ENV_ID,
                num_envs=n,
                vectorization_mode="vector_entry_point",
                num_threads=threads,
                **kw,
            )
            env.reset(seed=0)
            act = action_source(n, kind, np.float32)
            batch = cast("SwayVectorEnv", env.unwrapped).batch  # make_vec's vector_entry_point
            return (lambda: env.step(act())), env.close, batch.stats
        batch = swaygym.Batch("QuietStanding", n, num_threads=threads, **kw)
        batch.reset(seed=0)
        act = action_source(n, kind, np.float64)
        return (lambda: batch.step(act())), (lambda: None), batch.stats

    impl = "Rust VectorEnv (make_vec)" if use_vector else "Rust _core.Batch"
    return Case("a", impl + LANES_SUFFIX * lanes, n, setup, threads=threads, actions=kind)


def sb3_case(n: int) -> Case:
    def setup() -> tuple[Step, Callable[[], None], Stats]:
        from swaygym.sb3 import make_vec_env

        venv = make_vec_env(ENV_ID, n, seed=0)
        venv.reset()
        act = action_source(n, "constant", np.float32)
        return (lambda: venv.step(act())), venv.close, None

    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    return Case("b", "SB3 VecEnv (swaygym.sb3)", n, setup, threads=f"default ({cores})")


def single_env_case(group: str, impl: str, make: Callable[[], gym.Env], action: np.ndarray) -> Case:
    def setup() -> tuple[Step, Callable[[], None], Stats]:
        env = make()
        env.reset(seed=0)

        def step() -> None:
            _, _, terminated, truncated, _ = env.step(action)
            if terminated or truncated:
                env.reset()

        return step, env.close, None

    return Case(group, impl, 1, setup)


def numpy_batch_case(n: int) -> Case:
    def setup() -> tuple[Step, Callable[[], None], Stats]:
        sim = NumpyQuietStanding(n)
        sim.reset(seed=0)
        act = action_source(n, "constant", np.float64)
        return (lambda: sim.step(act())), (lambda: None), None

    return Case("d", "NumPy batch (RK4, 1 ms)", n, setup)


def sync_case(
    group: str, impl: str, n: int, make: Callable[[], gym.Env], action: np.ndarray
) -> Case:
    def setup() -> tuple[Step, Callable[[], None], Stats]:
        env = gym.vector.SyncVectorEnv([make for _ in range(n)])
        env.reset(seed=0)
        a = np.tile(action, (n, 1)).astype(np.float32)
        return (lambda: env.step(a)), env.close, None

    return Case(group, impl, n, setup)


def build_cases(method: str | None = None) -> tuple[list[Case], list[str]]:
    notes: list[str] = []
    use_vector = have_vector()
    if not use_vector:
        notes.append("gymnasium.make_vec does not reach swaygym.vector: (a) used _core.Batch")
    cases = [
        rust_vector_case(n, t, kind, use_vector, method)
        for kind in ("constant", "random")
        for n in RUST_NS
        for t in THREADS
    ]
    cases += [
        rust_vector_case(4096, t, kind, use_vector, method, lanes=True)
        for kind in ("constant", "random")
        for t in THREADS
    ]
    if have_envpool():
        cases += [
            envpool_case(task, n, t) for task in ENVPOOL_TASKS for n in ENVPOOL_NS for t in THREADS
        ]
    else:
        notes.append("EnvPool is not installed (pip install swaygym[bench]): (f) skipped")
    if have_sb3():
        cases.append(sb3_case(16))
    else:
        notes.append("swaygym.sb3 is not available: (b) skipped")
    try:
        gym.spec(ENV_ID)
        cases.append(
            single_env_case(
                "c",
                "swaygym gymnasium.make, Python loop",
                lambda: gym.make(ENV_ID),
                U_EQ.astype(np.float32),
            )
        )
    except gym.error.Error:
        notes.append(f"{ENV_ID} is not registered: (c) skipped")
    cases += [numpy_batch_case(n) for n in NUMPY_NS]
    cases.append(sync_case("d", "NumPy env, SyncVectorEnv", 16, NumpyQuietStandingEnv, U_EQ))
    zero = np.zeros(1, dtype=np.float32)
    cases.append(
        sync_case("e", "Pendulum-v1, SyncVectorEnv", 16, lambda: gym.make("Pendulum-v1"), zero)
    )
    cases.append(
        single_env_case(
            "e", "Pendulum-v1 gymnasium.make, Python loop", lambda: gym.make("Pendulum-v1"), zero
        )
    )
    return cases, notes


def timed(step: Step, n: int, seconds: float, min_steps: int) -> float:
    """Env-steps per second of calling ``step`` for at least ``seconds`` and ``min_steps``."""
    clock = time.perf_counter
    k = 0
    t0 = clock()
    while True:
        step()
        k += 1
        elapsed = clock() - t0
        if elapsed >= seconds and k >= min_steps:
            return k * n / elapsed


def run(cases: list[Case], seconds: float, repeats: int) -> None:
    bar = tqdm(total=len(cases) * repeats, unit="run", file=sys.stderr, dynamic_ncols=True)
    for case in cases:
        bar.set_description(f"{case.impl[:28]} N={case.n} T={case.threads} {case.actions}")
        step, close, stats = case.setup()
        timed(step, case.n, 0.2 * seconds, 2)  # warm-up
        before = stats() if stats else None
        for _ in range(repeats):
            case.rates.append(timed(step, case.n, seconds, 2))
            bar.update()
        if stats and before:
            after = stats()
            steps = max(after["steps"] - before["steps"], 1)
            case.work = tuple(  # type: ignore[assignment]
                (after[k] - before[k]) / steps for k in ("residuals", "jacobians", "splits")
            )
        close()
    bar.close()


def worker(n: int, threads: int, seconds: float, repeats: int, method: str | None) -> float:
    """Median env-steps/s of one Rust batch under random excitations."""
    kw: dict[str, Any] = {} if method is None else {"method": method}
    batch = swaygym.Batch("QuietStanding", n, num_threads=threads, **kw)
    batch.reset(seed=0)
    act = action_source(n, "random", np.float64)
    step = lambda: batch.step(act())  # noqa: E731
    timed(step, n, 0.2 * seconds, 2)
    return statistics.median(timed(step, n, seconds, 2) for _ in range(repeats))


def independent(
    ns: tuple[int, ...], seconds: float, repeats: int, method: str | None, rounds: int = 3
) -> dict[int, tuple[float, float, float]]:
    """Per N, median env-steps/s (random excitations) of one process on 1 thread, one process on
    2 threads, and two 1-thread processes at once (summed), measured in alternation, ``rounds``
    times, so that all three see the same load."""

    def launch(n: int, threads: int, copies: int) -> float:
        cmd = [sys.executable, "-m", "baselines.bench", "--worker", str(n), "--threads"]
        cmd += [str(threads), "--seconds", str(seconds), "--repeats", str(repeats)]
        if method is not None:
            cmd += ["--method", method]
        procs = [subprocess.Popen(cmd, stdout=subprocess.PIPE, text=True) for _ in range(copies)]
        return sum(float(p.communicate()[0].split()[-1]) for p in procs)

    out: dict[int, tuple[float, float, float]] = {}
    for n in ns:
        runs = [(launch(n, 1, 1), launch(n, 2, 1), launch(n, 1, 2)) for _ in range(rounds)]
        out[n] = tuple(statistics.median(r[i] for r in runs) for i in range(3))  # type: ignore[assignment]
    return out


def fmt_rate(r: float) -> str:
    return f"{r:,.0f}" if r >= 100 else f"{r:,.1f}"


def table(cases: list[Case], repeats: int) -> str:
    head = (
        f"| | implementation | N | threads | actions | env-steps/s (median of {repeats}) "
        "| min - max | µs per env-step | residuals / Jacobians / splits per step |"
    )
    lines = [head, "|---|---|---|---|---|---|---|---|---|"]
    for c in cases:
        lo, hi = min(c.rates), max(c.rates)
        work = "" if c.work is None else "{:.1f} / {:.2f} / {:.3f}".format(*c.work)
        lines.append(
            f"| {c.group} | {c.impl} | {c.n} | {c.threads} | {c.actions} | "
            f"{fmt_rate(c.median)} | {fmt_rate(lo)} - {fmt_rate(hi)} | {1e6 / c.median:.2f} "
            f"| {work} |"
        )
    return "\n".join(lines)


def ratios(
    cases: list[Case],
    floor_ns: float | None,
    residual_ns: float | None = None,
    jacobian_ns: float | None = None,
) -> list[str]:
    by = {c.key: c.median for c in cases}
    rust = next((c.impl for c in cases if c.group == "a"), "")
    out: list[str] = []

    def get(impl: str, n: int, t: int | str = "-", kind: str = "constant") -> float | None:
        return by.get((impl, n, t, kind))

    for kind in ("constant", "random"):
        for n in (256, 4096):
            one, two = get(rust, n, 1, kind), get(rust, n, 2, kind)
            if one and two:
                out.append(f"speed-up 1 -> 2 threads, N = {n}, {kind} actions: {two / one:.2f}x")
    for n in NUMPY_NS:
        npy = get("NumPy batch (RK4, 1 ms)", n)
        for t in THREADS:
            r = get(rust, n, t)
            if r and npy:
                out.append(
                    f"Rust ({t} thread{'s' if t > 1 else ''}) vs NumPy batch, N = {n}: "
                    f"{r / npy:.1f}x"
                )
    r16, sync = get(rust, 16, 1), get("NumPy env, SyncVectorEnv", 16)
    if r16 and sync:
        out.append(f"Rust VectorEnv (1 thread) vs NumPy SyncVectorEnv, N = 16: {r16 / sync:.0f}x")
    sb3 = next((c.median for c in cases if c.group == "b"), None)
    r16d = get(rust, 16, 2)
    if sb3 and r16d:
        out.append(f"SB3 VecEnv vs Rust VectorEnv (2 threads), N = 16: {sb3 / r16d:.2f}x")
    single = next((c.median for c in cases if c.group == "c"), None)
    pend = get("Pendulum-v1 gymnasium.make, Python loop", 1)
    if single and pend:
        out.append(f"swaygym single env vs Pendulum-v1 single env: {single / pend:.2f}x")
    psync = get("Pendulum-v1, SyncVectorEnv", 16)
    if r16 and psync:
        out.append(
            f"Rust VectorEnv (1 thread) vs Pendulum-v1 SyncVectorEnv, N = 16: {r16 / psync:.2f}x"
        )
    for kind in ("constant", "random"):
        case = next((c for c in cases if c.key == (rust, 4096, 1, kind)), None)
        if case is None:
            continue
        achieved = 1e9 / case.median
        if floor_ns is not None:
            out.append(
                f"floor ({kind} actions): per-env step at N = 4096, 1 thread = {achieved:.0f} ns "
                f"against the criterion residual+Jacobian cost {floor_ns:.0f} ns: "
                f"{achieved / floor_ns:.2f}x"
            )
        if residual_ns is not None and jacobian_ns is not None and case.work is not None:
            res, jac, _ = case.work
            floor = res * residual_ns + jac * jacobian_ns
            out.append(
                f"workload floor ({kind} actions): {res:.1f} residuals x {residual_ns:g} ns + "
                f"{jac:.2f} Jacobians x {jacobian_ns:g} ns = {floor:.0f} ns per step; achieved "
                f"{achieved:.0f} ns = {achieved / floor:.2f}x"
            )
    return out


def yes(ok: bool) -> str:
    return "yes" if ok else "no"


def goal_table(cases: list[Case], two_procs: dict[int, tuple[float, float, float]]) -> list[str]:
    """The issue's goal table from this run's medians (a missing row says why)."""
    by = {c.key: c.median for c in cases}
    rust = next((c.impl for c in cases if c.group == "a"), "")
    lines = ["| measure | goal | measured | met |", "|---|---|---|---|"]
    r4096 = by.get((rust, 4096, 2, "random"))
    pend = by.get(("EnvPool Pendulum-v1", 4096, 2, "random"))
    if r4096:
        vs = f"; {r4096 / pend:.2f}x EnvPool Pendulum-v1 ({fmt_rate(pend)})" if pend else ""
        met = r4096 >= 1e6 and (pend is None or r4096 >= 3 * pend)
        lines.append(
            "| env-steps/s, N = 4096, 2 threads, random excitations | >= 1,000,000 and >= 3x "
            f"EnvPool Pendulum-v1 | {fmt_rate(r4096)}{vs} | {yes(met)} |"
        )
    for t in THREADS:
        rnd, cst = by.get((rust, 4096, t, "random")), by.get((rust, 4096, t, "constant"))
        if rnd and cst:
            lines.append(
                f"| random / constant excitation step cost, N = 4096, {t} thread(s) | <= 1.2 "
                f"| {cst / rnd:.2f} | {yes(cst / rnd <= 1.2)} |"
            )
    for kind in ("constant", "random"):
        big, small = by.get((rust, 4096, 1, kind)), by.get((rust, 256, 1, kind))
        if big and small:
            lines.append(
                f"| per-env step cost N = 4096 / N = 256, 1 thread, {kind} | <= 1.1 "
                f"| {small / big:.2f} | {yes(small / big <= 1.1)} |"
            )
    for n, (one, two, procs) in two_procs.items():
        met = two / one >= 1.6 or two >= 0.9 * procs
        lines.append(
            f"| speed-up 1 -> 2 threads, N = {n}, random (processes in alternation, (g)) "
            f"| >= 1.6x or within 10% of two 1-thread processes | {two / one:.2f}x; two "
            f"processes {procs / one:.2f}x | {yes(met)} |"
        )
    for kind in ("random", "constant"):
        for n in INDEPENDENT_NS:
            single, double = by.get((rust, n, 1, kind)), by.get((rust, n, 2, kind))
            if single and double:
                lines.append(
                    f"| speed-up 1 -> 2 threads, N = {n}, {kind} (table (a)) | >= 1.6x "
                    f"| {double / single:.2f}x | {yes(double / single >= 1.6)} |"
                )
    return lines


def boundary_ns(n: int, kind: str, seconds: float, repeats: int) -> tuple[float, float, float]:
    """ns per env-step at N = n, 1 thread, of ``_core.Batch.step(a, info=False)``,
    ``_core.Batch.step(a)`` and the Gymnasium VectorEnv's ``step``, timed in alternation."""
    batch = swaygym.Batch("QuietStanding", n, num_threads=1)
    batch.reset(seed=0)
    act64 = action_source(n, kind, np.float64)
    venv = gym.make_vec(ENV_ID, num_envs=n, vectorization_mode="vector_entry_point", num_threads=1)
    venv.reset(seed=0)
    act32 = action_source(n, kind, np.float32)
    steps: list[Step] = [
        lambda: batch.step(act64(), info=False),
        lambda: batch.step(act64()),
        lambda: venv.step(act32()),
    ]
    rates: list[list[float]] = [[], [], []]
    for step in steps:
        timed(step, n, 0.2 * seconds, 2)
    for _ in range(repeats):
        for rate, step in zip(rates, steps, strict=True):
            rate.append(timed(step, n, seconds, 2))
    venv.close()
    return tuple(1e9 / statistics.median(r) for r in rates)  # type: ignore[return-value]


def profile_table(seconds: float, repeats: int, quick: bool) -> list[str]:
    """Where one env-step's time goes at N = 4096 on one thread (``swaygym._core.profile``),
    and the Python boundary above it: NumPy gather (``Batch.step(a, info=False)`` less the core
    step), the info dict (``Batch.step(a)`` less that) and Gymnasium's VectorEnv (its ``step``
    less ``Batch.step``). Each column is its own measurement, so the boundary rows carry the
    noise of two (and can come out negative)."""
    from swaygym import _core

    n = 256 if quick else 4096
    warmup, steps = (5, 10) if quick else (20, 200)
    cols = {}
    for kind in ("random", "constant"):
        prof = _core.profile("QuietStanding", n, kind, warmup, steps, 0)
        noinfo, info, vec = boundary_ns(n, kind, seconds, repeats)
        core = dict(prof["rows"])["whole env-step"]
        rows = list(prof["rows"])
        rows += [
            ("Python: gather into NumPy (step(a, info=False) less the core step)", noinfo - core),
            ("Python: info dict (step(a) less step(a, info=False))", info - noinfo),
            ("Python: Gymnasium VectorEnv (make_vec step less Batch.step)", vec - info),
            ("whole VectorEnv step", vec),
        ]
        work = f"{prof['residuals']:.2f} / {prof['jacobians']:.2f}"
        cols[kind] = (rows, work)
    lines = [
        f"| part (ns per env-step, N = {n}, 1 thread) | random | constant |",
        "|---|---:|---:|",
    ]
    for (name, r), (_, c) in zip(cols["random"][0], cols["constant"][0], strict=True):
        lines.append(f"| {name} | {r:.0f} | {c:.0f} |")
    lines.append(
        f"| residuals / Jacobians per env-step | {cols['random'][1]} | {cols['constant'][1]} |"
    )
    return lines


def print_issue20(
    cases: list[Case], seconds: float, repeats: int, quick: bool, profile: bool
) -> None:
    """Issue 20's goal table and, with ``profile``, the profile of one step."""
    print("\n".join(issue20_goals(cases)))
    print()
    if profile and have_vector():
        print("\n".join(profile_table(seconds, repeats, quick)))
        print()


def issue20_goals(cases: list[Case]) -> list[str]:
    """Issue 20's speed goals from this run's medians."""
    by = {c.key: c.median for c in cases}
    rust = next((c.impl for c in cases if c.group == "a"), "")
    lines = ["| measure (issue 20) | goal | measured | met |", "|---|---|---|---|"]
    pend = [by.get(("EnvPool Pendulum-v1", 4096, t, "random")) for t in THREADS]
    best = max((p for p in pend if p), default=None)
    for impl, label in ((rust, "lanes off"), (rust + LANES_SUFFIX, "lanes on")):
        rnd2 = by.get((impl, 4096, 2, "random"))
        if rnd2:
            vs = f"; {rnd2 / best:.2f}x EnvPool Pendulum-v1 ({fmt_rate(best)})" if best else ""
            met = rnd2 >= 1e6 and (best is None or rnd2 >= 2 * best)
            lines.append(
                f"| env-steps/s, N = 4096, 2 threads, random, {label} | >= 1,000,000 and >= 2x "
                f"EnvPool Pendulum-v1 at its best thread count | {fmt_rate(rnd2)}{vs} "
                f"| {yes(met)} |"
            )
        rnd1 = by.get((impl, 4096, 1, "random"))
        if rnd1:
            us = 1e6 / rnd1
            lines.append(
                f"| µs per env-step, N = 4096, 1 thread, random, {label} | <= 2.0 | {us:.2f} "
                f"| {yes(us <= 2.0)} |"
            )
        cst2 = by.get((impl, 4096, 2, "constant"))
        if cst2:
            lines.append(
                f"| env-steps/s, N = 4096, 2 threads, constant, {label} | >= 2,000,000 "
                f"| {fmt_rate(cst2)} | {yes(cst2 >= 2e6)} |"
            )
    for kind in ("random", "constant"):
        for t in THREADS:
            off = by.get((rust, 4096, t, kind))
            on = by.get((rust + LANES_SUFFIX, 4096, t, kind))
            if off and on:
                lines.append(
                    f"| lanes on / off, N = 4096, {t} thread(s), {kind} | (ratio) "
                    f"| {on / off:.2f}x | - |"
                )
    return lines


def accuracy_rows(method: str | None, starts: int) -> list[str]:
    """The accuracy goals, against Radau (baselines.accuracy)."""
    from baselines.accuracy import lqr_closed_loop, random_excitations

    kw: dict[str, Any] = {} if method is None else {"method": method}
    lines = []
    for variant, a_from, a_to in (("SOL", 0.2, 0.8), ("MG+SOL", 0.12, 0.47)):
        glob, local = lqr_closed_loop(variant, a_from, a_to, **kw)
        lines.append(
            f"| vs Radau, LQR loop {variant} {a_from} -> {a_to}, 5 s | < 1e-3 deg, per interval "
            f"<= 1e-5 deg | {glob:.1e} deg, per interval {local:.1e} deg "
            f"| {yes(glob < 1e-3 and local <= 1e-5)} |"
        )
    settings: list[tuple[float | None, str]] = [(None, "default 10 ms")]
    settings += [(0.0025, "2.5 ms"), (0.000625, "0.625 ms")]
    for variant in ("SOL", "MG+SOL"):
        for max_step, label in settings:
            mkw = dict(kw) if max_step is None else {**kw, "max_step": max_step}
            e = random_excitations(variant, starts, seed=1, **mkw)
            met = e["theta_deg"] <= 1e-3 and max(e["omega"], e["fiber"], e["activation"]) <= 1e-3
            lines.append(
                f"| vs Radau, random excitations {variant}, {starts} starts x 1 s, step {label} "
                f"| <= 1e-3 deg and 1e-3 of each scale | θ {e['theta_deg']:.1e} deg, θ̇ "
                f"{e['omega']:.1e} rad/s, l_m {e['fiber']:.1e} l_m0, a {e['activation']:.1e}; "
                f"{e['jacobians_per_control_step']:.1f} Jacobians per step | {yes(met)} |"
            )
    return lines


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="smoke run: 0.05 s x 3 repeats")
    ap.add_argument("--seconds", type=float, default=None, help="per measurement (default 1)")
    ap.add_argument("--repeats", type=int, default=None, help="repeats per case (default 5)")
    ap.add_argument(
        "--floor-ns",
        type=float,
        default=None,
        help="criterion residual+Jacobian cost of one control step (ns), from "
        "`cargo bench --features bench --bench step` (not run here)",
    )
    ap.add_argument(
        "--residual-ns",
        type=float,
        default=None,
        help="criterion cost of one residual (ns); with --jacobian-ns, prints a floor scaled to "
        "the residuals and Jacobians the measured steps actually used",
    )
    ap.add_argument(
        "--jacobian-ns", type=float, default=None, help="criterion cost of one Jacobian (ns)"
    )
    ap.add_argument(
        "--method", default=None, help="integrator of the Rust rows (default: the core's)"
    )
    ap.add_argument("--no-accuracy", action="store_true", help="skip the accuracy rows")
    ap.add_argument("--no-profile", action="store_true", help="skip the profile of one step")
    ap.add_argument("--worker", type=int, default=None, help=argparse.SUPPRESS)
    ap.add_argument("--threads", type=int, default=1, help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    seconds = args.seconds if args.seconds is not None else (0.05 if args.quick else 1.0)
    repeats = args.repeats if args.repeats is not None else (3 if args.quick else 5)
    if seconds <= 0 or repeats < 1:
        ap.error("--seconds must be > 0 and --repeats >= 1")
    if args.worker is not None:
        print(worker(args.worker, args.threads, seconds, repeats, args.method))
        return 0

    cases, notes = build_cases(args.method)
    load0 = os.getloadavg()
    print(
        f"swaygym throughput: {len(cases)} cases x {repeats} repeats x >= {seconds:g} s; "
        f"{os.cpu_count()} CPUs, Python {platform.python_version()}, NumPy {np.__version__}, "
        f"Gymnasium {gym.__version__}"
    )
    print(f"load average at start: {load0[0]:.2f} {load0[1]:.2f} {load0[2]:.2f}")
    t0 = time.perf_counter()
    run(cases, seconds, repeats)
    two_procs = independent(INDEPENDENT_NS, seconds, 3, args.method, 1 if args.quick else 3)
    load1 = os.getloadavg()
    print(
        f"load average at end: {load1[0]:.2f} {load1[1]:.2f} {load1[2]:.2f} "
        f"(wall {time.perf_counter() - t0:.0f} s; other processes on the machine slow the "
        "numbers)"
    )
    for note in notes:
        print(f"note: {note}")
    print()
    print(table(cases, repeats))
    print()
    for line in ratios(cases, args.floor_ns, args.residual_ns, args.jacobian_ns):
        print(f"- {line}")
    for n, (one, two, procs) in two_procs.items():
        print(
            f"- (g) N = {n}, random, separate processes in alternation: 1 thread "
            f"{fmt_rate(one)}, 2 threads {fmt_rate(two)}, two 1-thread processes together "
            f"{fmt_rate(procs)} env-steps/s"
        )
    print()
    goals = goal_table(cases, two_procs)
    print_issue20(cases, seconds, repeats, args.quick, not args.no_profile)
    if not args.no_accuracy:
        goals += accuracy_rows(args.method, 2 if args.quick else 6)
    print("\n".join(goals))
    if not args.no_accuracy:
        load2 = os.getloadavg()
        print(
            f"\nload average after the accuracy rows: {load2[0]:.2f} {load2[1]:.2f} {load2[2]:.2f}"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
