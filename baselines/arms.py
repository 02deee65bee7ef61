"""The benchmark's arms and their report: the controllers of each task, the agents' switching-law
fit and the intermittency criterion, the per-controller summary and the plots (the library behind
``python -m baselines.compare``, whose docstring describes the benchmark, and the study's).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
from swaygym import SwitchingLaw
from swaygym.benchmark import protocol
from swaygym.benchmark.intermittency import CRITERION, assess
from swaygym.benchmark.intermittency import intermittent as bench_intermittent
from swaygym.controllers import switching_law

TASKS = protocol.TASKS
#: The learned arms of the published runs (compare's and the study's default).
DEFAULT_ALGOS = ("ppo", "sac")
#: Every learned arm: also the agents with memory (``baselines.train``: RecurrentPPO, and PPO on
#: a stack of past observations and actions), for ``--algos``.
ALGOS = (*DEFAULT_ALGOS, "rppo", "ppo_stack")
#: Training timesteps per algorithm in the default run. Two runs at a time on the 2-core
#: machine, PPO takes ~6,500 env-steps/s and SAC ~420, so each run takes about 2.5 minutes
#: and the six about 8 (measured; see docs/results.md). The memory agents get PPO's budget.
DEFAULT_TIMESTEPS = {"ppo": 1_000_000, "sac": 60_000, "rppo": 1_000_000, "ppo_stack": 1_000_000}
QUICK_TIMESTEPS = 2_000
EPISODE_STEPS = protocol.EPISODE_STEPS

#: Metrics in table order: (key, column heading, format).
METRICS = [
    ("normalised", "normalised score", "{:.3f}"),
    ("vs_lqr", "minus LQR (paired)", "{:+.3f}"),
    ("fall", "fall rate", "{:.2f}"),
    ("fall_vs_lqr", "falls minus LQR (paired)", "{:+.2f}"),
    ("rms_sway_deg", "RMS sway (°)", "{:.3f}"),
    ("p2p_sway_deg", "p2p sway (°)", "{:.3f}"),
    ("cop_rms_mm", "CoP RMS (mm)", "{:.2f}"),
    ("cop_mean_velocity_mm_s", "CoP vel. (mm/s)", "{:.1f}"),
    ("effort", "effort Σu²", "{:.3f}"),
    ("effort_mg", "effort MG", "{:.3f}"),
    ("effort_sol", "effort SOL", "{:.3f}"),
    ("mg_duty", "MG duty", "{:.2f}"),
    ("mg_switch_rate", "MG switches/s", "{:.1f}"),
    ("return", "return", "{:.1f}"),
]
FORWARD_METRICS = [
    ("settling_time_s", "settling (s)", "{:.2f}"),
    ("overshoot_deg", "overshoot (°)", "{:.2f}"),
]

#: The thesis's figures beside each controller (§7.2; Ch. 6's 0.127° sway at equilibrium).
THESIS = {
    "lqr": "0.127° p2p sway at equilibrium (§7.2)",
    "lqr_no_omega": "falls (§7.2.3)",
    "lqr_no_l_a": "stands (§7.2.3)",
    "switch_ga_fit": "stands (Fig. 7.10)",
    "constant": "falls (§7.2.1)",
}


def _law(law: Any) -> dict[str, float]:
    return {"kp": law.kp, "kd": law.kd, "theta0": law.theta0}


#: Ch. 6's GA fit of eq. 6.1 and Table B.3's parameters (``src/control.rs``), for comparison.
GA_FIT = _law(SwitchingLaw.ga_fit())
TABLE_B3 = _law(SwitchingLaw.table_b3())


#: The sensory observation model (``observation="sensory"``, docs/environments.md) as a study
#: arm's observation setting, beside the state's delays in s.
SENSORY = "sensory"


def controllers(task: str, obs: float | str = 0.0) -> dict[str, Any]:
    """The model-based controllers of ``task`` by name (symmetric actions, as the agents) for an
    env that observes ``obs``: the state at that delay (s), or the sensory channels
    (:data:`SENSORY`).

    On the state: LQR, its ablations, the switching laws of the MG+SOL tasks and the open loop;
    with a delay, also the delay-compensated LQR (``lqr_comp``) and the LQG (``lqg``) designed
    for it (docs/sensing.md). On the sensory channels, which do not include the activations
    that LQR feeds back: ``lqr_comp`` on every channel's linearised map, and ``lqg`` on the
    channels that are states (θ, θ̇, the fibre lengths), whose map is exact (docs/sensing.md:
    the curved and kinked ones, the tendon forces and fibre velocities, make it fall)."""
    from swaygym._core import task_facts
    from swaygym.controllers import (
        ConstantController,
        DelayCompensatedLQRController,
        LQGController,
        LQRController,
        SwitchingController,
    )

    if obs == SENSORY:
        return {
            "lqr_comp": DelayCompensatedLQRController.for_task(
                task, symmetric=True, observation=SENSORY
            ),
            "lqg": LQGController.for_task(
                task, symmetric=True, observation=SENSORY, channels="states"
            ),
        }
    delay = float(obs)
    out: dict[str, Any] = {"lqr": LQRController.for_task(task, symmetric=True)}
    if delay > 0.0:
        out["lqr_comp"] = DelayCompensatedLQRController.for_task(
            task, symmetric=True, obs_delay=delay
        )
        out["lqg"] = LQGController.for_task(task, symmetric=True, obs_delay=delay)
    out["lqr_no_omega"] = LQRController.for_task(task, symmetric=True, drop=("omega",))
    out["lqr_no_l_a"] = LQRController.for_task(task, symmetric=True, drop=("l_", "a_"))
    if task_facts()[task]["variant"] == "MG+SOL":
        for law in ("ga_fit", "table_b3"):
            out[f"switch_{law}"] = SwitchingController.for_task(task, law=law, symmetric=True)
    out["constant"] = ConstantController.for_task(task, symmetric=True)
    return out


def controller_names(task: str, obs: float | str = 0.0) -> list[str]:
    """The names of :func:`controllers` of ``task`` at ``obs``, in table order."""
    return list(controllers(task, obs))


def _finite(values: Any) -> np.ndarray:
    v = np.asarray(values, dtype=np.float64).ravel()
    return v[np.isfinite(v)]


def summarize_metrics(
    m: dict[str, np.ndarray], ranges: dict[str, tuple[float, float]] | None = None
) -> dict[str, tuple[float, float, float, int]]:
    """``metric -> (mean, lo, hi, n)`` over the finite per-episode values
    (:func:`baselines.evaluate.summarize`).

    Args:
        m: Per-episode metrics (:func:`baselines.evaluate.metrics`).
        ranges: ``metric -> (low, high)`` (:func:`baselines.evaluate.metric_ranges`): a value
            outside its metric's range raises ``ValueError`` naming the metric and the value.
    """
    from baselines.evaluate import summarize

    out = {}
    for key, values in m.items():
        finite = _finite(values)
        if ranges is not None and key in ranges:
            low, high = ranges[key]
            bad = finite[(finite < low) | (finite > high)]
            if bad.size:
                raise ValueError(
                    f"metric {key!r} = {float(bad[0])!r} is outside its range [{low}, {high}]"
                )
        n = int(finite.size)
        if n == 0:
            out[key] = (math.nan, math.nan, math.nan, 0)
            continue
        mean, lo, hi = summarize(values)  # a bool array (fall) gets a Wilson interval
        out[key] = (float(mean), float(lo), float(hi), n)
    return out


#: The protocol's intermittency criterion (:data:`swaygym.benchmark.intermittency.CRITERION`:
#: eq. 6.1's fit agreeing beyond chance, Cohen's κ, and beating the better constant law).
INTERMITTENT = CRITERION


def intermittent(fit: dict[str, Any]) -> bool:
    """Whether ``fit`` (of :func:`fit_agent`) meets the protocol's criterion
    (:func:`swaygym.benchmark.intermittency.intermittent`)."""
    return bench_intermittent(fit)


def observed_angle(ro: Any) -> tuple[np.ndarray, np.ndarray]:
    """(θ, θ̇) as the policy saw them when it chose each step's excitation (the observation at
    the step's start, delayed and noisy as the env's), which is what a switching law acts on."""
    names = list(ro.obs_names)
    return ro.obs[..., names.index("theta")], ro.obs[..., names.index("omega")]


def fit_agent(ro: Any, switch_rate: float | None = None) -> dict[str, Any]:
    """The protocol's intermittency row of a rollout (:func:`swaygym.benchmark.intermittency.
    assess`: eq. 6.1 fitted to the agent's MG on/off, ``ro.switch``, against the observed θ, θ̇,
    with Cohen's κ, the MG duty, its switching rate and the fall rate). ``switch_rate`` (1/s), if
    given, replaces the rate the row computes from the same series."""
    theta, omega = observed_angle(ro)
    row = assess(theta, omega, ro.switch, ro.theta_ref, ro.dt, ro.fell, seed=0)
    if switch_rate is not None:
        row["switch_rate"] = float(switch_rate)
        row["intermittent"] = bench_intermittent(row)
    return row


def _ratio(fit: dict[str, Any]) -> str:
    """k_p/k_d of a fit, −(its boundary's slope); ∞ for k_d = 0."""
    return f"{fit['kp_over_kd']:.3f}" if np.isfinite(fit["kp_over_kd"]) else "∞"


def _fmt(stat: tuple[float, float, float, int], fmt: str) -> str:
    mean, lo, hi, n = stat
    if n == 0 or not np.isfinite(mean):
        return "–"
    return f"{fmt.format(mean)} [{fmt.format(lo)}, {fmt.format(hi)}]"


def markdown(
    results: dict[str, dict[str, dict[str, tuple[float, float, float, int]]]],
    fits: dict[tuple[str, str], dict[str, Any]],
    seeds: Any,
    obs_delay: float = 0.0,
) -> str:
    """The Markdown tables of ``results`` (task -> controller -> metric -> stat) and ``fits``."""
    seeds = list(range(seeds)) if isinstance(seeds, int) else list(seeds)
    kind = "the protocol's test seeds" if seeds[0] >= protocol.TEST_SEEDS[0] else "seeds"
    lines = [
        f"Evaluation on {kind} {seeds[0]}..{seeds[-1]} ({len(seeds)} episodes of "
        f"{EPISODE_STEPS} steps, 10 s"
        + (f", observations delayed by {obs_delay * 1e3:g} ms" if obs_delay > 0 else "")
        + "); mean [95% CI: Wilson for the fall rate, the percentile bootstrap over evaluation "
        "seeds for the rest; against LQR, paired differences on the same seeds "
        "(swaygym.benchmark.stats)]. Normalised score: open loop 0, LQR 1 (protocol v1).",
        "",
    ]
    for task, table in results.items():
        cols = METRICS + (FORWARD_METRICS if task == "ForwardSway" else [])
        cols = [c for c in cols if any(c[0] in stats for stats in table.values())]
        lines.append(f"### {task}-v0")
        lines.append("")
        lines.append("| controller | " + " | ".join(c[1] for c in cols) + " | thesis |")
        lines.append("|---" * (len(cols) + 2) + "|")
        for name, stats in table.items():
            cells = [_fmt(stats.get(k, (math.nan,) * 3 + (0,)), f) for k, _, f in cols]
            lines.append(f"| {name} | " + " | ".join(cells) + f" | {THESIS.get(name, '')} |")
        lines.append("")
    if fits:
        lines.append(
            "### Switching law (eq. 6.1) fitted to the agents' MG on/off "
            "(and, as a check of the fit, to the thesis's laws' own gates)"
        )
        lines.append("")
        lines.append(
            "MG on while its excitation is at least half its reference excitation, against the "
            "observed θ and θ̇; fitted by differential evolution. On/off data fix only k_p/k_d "
            "and θ_0 (eq. 6.1 is a Heaviside step, so (k_p, k_d) scale freely): Ch. 6's GA has "
            f"k_p = {GA_FIT['kp']}, k_d = {GA_FIT['kd']} (k_p/k_d = "
            f"{GA_FIT['kp'] / GA_FIT['kd']:.3f}/s), θ_0 = {GA_FIT['theta0']} rad; Table B.3 "
            f"k_p/k_d = {TABLE_B3['kp'] / TABLE_B3['kd']:.3f}/s."
        )
        lines.append("")
        lines.append(
            "| task | agent | k_p | k_d | k_p/k_d (1/s) | θ_0 (rad) | agreement | κ | MG on "
            "| MG switches/s | n | intermittent? |"
        )
        lines.append("|---|---|---|---|---|---|---|---|---|---|---|---|")
        for (task, algo), fit in fits.items():
            lines.append(
                f"| {task} | {algo} | {fit['kp']:.3f} | {fit['kd']:.3f} | {_ratio(fit)} | "
                f"{fit['theta0']:.4f} | "
                f"{fit['agreement']:.3f} | {fit['kappa']:.2f} | {fit['duty']:.2f} | "
                f"{fit['switch_rate']:.1f} | {fit['n']:.0f} | "
                f"{'yes' if intermittent(fit) else 'no'} |"
            )
        lines.append("")
        lines.append(
            "Intermittent (swaygym.benchmark.intermittency, protocol v1): agreement ≥ 0.85, "
            "Cohen's κ ≥ 0.6 (agreement beyond chance: an always-on law has κ = 0), the fit "
            "removing at least half of the better constant law's disagreement, the MG on between "
            "5% and 95% of the time, 0.5 to 10 MG switches a second (the thesis's laws switch a "
            "few times a second; chatter at the control rate is not intermittent control), and "
            "the agent standing in most episodes."
        )
        lines.append("")
    return "\n".join(lines)


# --- plots -------------------------------------------------------------------------------------


def plot_learning_curves(
    out: Path,
    curves: dict[tuple[str, str], Path],
    tasks: list[str],
    algos: list[str],
    lqr_return: dict[str, float],
) -> None:
    """Each run's ``learning_curve.csv`` (``curves[(task, algo)]``) against LQR's return."""
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(tasks), figsize=(4.5 * len(tasks), 3.4), squeeze=False)
    for ax, task in zip(axes[0], tasks, strict=True):
        for algo in algos:
            path = curves.get((task, algo))
            if path is None or not path.exists():
                continue
            data = np.genfromtxt(path, delimiter=",", names=True, ndmin=1)
            if data.size:
                ax.plot(data["timesteps"], data["mean_return"], marker=".", label=algo.upper())
        ax.axhline(lqr_return[task], color="k", ls="--", lw=1, label="LQR")
        ax.set_xscale("log")  # SAC's runs are ~20× shorter than PPO's
        ax.set_title(f"{task}-v0")
        ax.set_xlabel("env steps (training episodes, stochastic policy)")
        ax.set_ylabel("episode return")
        ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out / "learning_curves.png", dpi=110)
    plt.close(fig)


def plot_traces(out: Path, task: str, rollouts: dict[str, Any]) -> None:
    """Seed 0 of each controller: θ, excitations, ankle and toppling torques (Fig. 7.10)."""
    import matplotlib.pyplot as plt

    names = list(rollouts)
    fig, axes = plt.subplots(
        3, len(names), figsize=(2.6 * len(names), 6.4), sharex=True, squeeze=False
    )
    for j, name in enumerate(names):
        ro = rollouts[name]
        t = ro.time[0]
        ax = axes[0, j]
        ax.plot(t, np.degrees(ro.theta[0]), lw=1, label="θ")
        ax.plot(t, np.degrees(ro.theta_ref[0]), "k--", lw=0.8, label="θ_ref")
        ax.set_title(name, fontsize=9)
        ax = axes[1, j]
        ax.plot(t, ro.excitation[0, :, 0], lw=0.8, label="u_MG")
        if ro.excitation.shape[2] > 1:
            ax.plot(t, ro.excitation[0, :, 1], lw=0.8, label="u_SOL")
        ax.set_ylim(-0.05, 1.05)
        ax = axes[2, j]
        ax.plot(t, ro.ankle_torque[0], lw=0.8, label="ankle")
        ax.plot(t, ro.toppling_torque[0], lw=0.8, label="toppling")
        ax.set_xlabel("t (s)")
    axes[0, 0].set_ylabel("θ (°)")
    axes[1, 0].set_ylabel("excitation")
    axes[2, 0].set_ylabel("torque (N m)")
    for i in range(3):
        axes[i, 0].legend(fontsize=7)
    fig.suptitle(f"{task}-v0, seed 0")
    fig.tight_layout()
    fig.savefig(out / f"traces_{task}.png", dpi=100)
    plt.close(fig)


def plot_phase(out: Path, task: str, algo: str, ro: Any, fit: dict[str, Any]) -> None:
    """The agent's (θ − θ_ref, θ̇) coloured by MG on/off, with the fitted boundary (Fig. 6.7)."""
    import matplotlib.pyplot as plt

    theta, omega = observed_angle(ro)
    valid = np.isfinite(theta) & np.isfinite(omega) & np.isfinite(ro.switch)
    x = np.degrees(theta[valid] - ro.theta_ref[valid])
    w = np.degrees(omega[valid])
    s = ro.switch[valid] > 0.5
    fig, ax = plt.subplots(figsize=(5, 4))
    kp, kd, th0 = fit["kp"], fit["kd"], fit["theta0"]
    if x.size:  # the central 99% of the states, so that the quiet-standing cloud shows
        xlim = np.percentile(x, [0.5, 99.5]) + np.array([-0.05, 0.05])
        ylim = np.percentile(w, [0.5, 99.5]) + np.array([-0.2, 0.2])
        gx, gy = np.meshgrid(np.linspace(xlim[0], xlim[1], 200), np.linspace(ylim[0], ylim[1], 200))
        law_on = switching_law(np.radians(gx), np.radians(gy), kp, kd, th0)
        ax.contourf(gx, gy, law_on, levels=[-0.5, 0.5, 1.5], colors=["#dde8f7", "#f7dddd"])
        if law_on.any() and not law_on.all():
            ax.contour(gx, gy, law_on.astype(float), levels=[0.5], colors="k", linewidths=1.2)
        ax.plot([], [], "k-", lw=1.2, label="fitted eq. 6.1 boundary (shaded: law's on/off)")
        ax.set_xlim(*xlim)
        ax.set_ylim(*ylim)
    ax.scatter(x[~s], w[~s], s=2, c="tab:blue", alpha=0.4, label="MG off")
    ax.scatter(x[s], w[s], s=2, c="tab:red", alpha=0.4, label="MG on")
    ax.set_xlabel("θ − θ_ref (°)")
    ax.set_ylabel("θ̇ (°/s)")
    ax.set_title(
        f"{task}-v0, {algo.upper()}: MG on {fit['duty']:.0%}, agreement {fit['agreement']:.3f}",
        fontsize=9,
    )
    ax.legend(fontsize=7, markerscale=4)
    fig.tight_layout()
    fig.savefig(out / f"phase_{task}_{algo}.png", dpi=110)
    plt.close(fig)
