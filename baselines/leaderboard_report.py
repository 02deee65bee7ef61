"""The leaderboard's data, tables, curves and page, from its runs (:mod:`baselines.leaderboard`).

    python -m baselines.leaderboard_report collect [--runs runs/leaderboard] [--out DIR]
        [--keep-gathered]
    python -m baselines.leaderboard_report report [--out docs/leaderboard]
    python -m baselines.leaderboard_report recheck [--runs runs/leaderboard] [--out DIR]
        [--settings S1,S2]
    python -m baselines.leaderboard_report rescore [--runs runs/leaderboard]

``collect`` gathers the finished runs' per-episode scores and budgets into
``docs/leaderboard/episodes.csv`` (learner, setting, k, budget, env steps, test seed, score,
normalised score, fall, RMS sway) and ``runs.csv`` (each run's training seed, envs and, at each
budget, env steps, CPU and wall seconds), with ``--keep-gathered`` keeping the runs already in
them that have no directory under ``--runs``; ``report`` reads only those two files and writes:

- ``table.csv``: per setting and learner at 10⁶ env steps, protocol v2's card row (normalised
  score with the crossed bootstrap over training seeds × test seeds, falls, the paired
  difference from LQR and the share of the gap from LQR to the expert, on the same test seeds)
  with the score at 10⁵ and the CPU seconds;
- ``curves.csv``: per setting, learner and budget, the normalised score and its interval, and
  the median CPU seconds; and per stage, learner and budget the IQM over the stage's settings;
- ``pairs.csv``: at 10⁶, every learner against every other on each setting, paired on the test
  seeds;
- ``curves.png`` (normalised score against env steps and against CPU seconds, on the state
  settings; ``curves_memory.png`` the same on the memory settings) and ``profile.png``
  (rliable's performance profile over the state settings at 10⁶, and the IQM curve);
- ``docs/leaderboard.md``, the page.

``rescore`` scores every finished run's kept agents on the test seeds again and adds to the run's
``episodes.csv`` the columns it was scored without (``rms_sway_deg``), only where the stored scores
are reproduced exactly.

``recheck`` scores the models at 10⁶ again on seeds nothing has seen (:data:`RECHECK_SEEDS`) and
writes ``recheck.csv``: each learner's normalised score and each paired verdict beside the
published one, and whether the verdict held.
"""

from __future__ import annotations

import csv
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from baselines.learners import BUDGETS, EPISODE_COLUMNS, LEARNERS, STAGES, ZOO_NAMES, best_learners

#: Columns of ``runs.csv``.
RUN_COLUMNS = ("learner", "setting", "k", "train_seed", "n_envs", "budget", "timesteps",
               "cpu_s", "wall_s")  # fmt: skip
#: Columns of ``pairs.csv``.
PAIR_COLUMNS = ("setting", "a", "b", "difference", "low", "high", "sign", "verdict")
#: The budget of the reported model and the early one shown beside it.
FINAL, EARLY = 1_000_000, 100_000


def collect(runs: Path, out: Path, keep_gathered: bool = False) -> tuple[int, int, int]:
    """Gather the finished runs under ``runs`` (those with ``done.json``) into ``out``'s
    ``episodes.csv`` and ``runs.csv``; returns (runs gathered, runs kept, episodes written).

    With ``keep_gathered``, the runs already in ``out``'s two files that have no finished run
    under ``runs`` stay (runs trained on another machine, or whose directory is gone); a run in
    both is taken from ``runs``. Without it, the two files hold the runs under ``runs`` only."""
    import json

    episodes, facts = [], []
    for done in sorted(runs.glob("*/*/seed*/done.json")):
        result = json.loads(done.read_text())["result"]
        with open(done.parent / "episodes.csv", newline="") as fh:
            rows = list(csv.DictReader(fh))
        episodes += rows
        learner, setting, k = rows[0]["learner"], rows[0]["setting"], rows[0]["k"]
        for budget, f in sorted(result["budgets"].items(), key=lambda kv: int(kv[0])):
            facts.append(
                {
                    "learner": learner,
                    "setting": setting,
                    "k": k,
                    "train_seed": result["seed"],
                    "n_envs": result["n_envs"],
                    "budget": budget,
                    "timesteps": f["timesteps"],
                    "cpu_s": f"{f['cpu_s']:.1f}",
                    "wall_s": f"{f['wall_s']:.1f}",
                }
            )
    gathered = {_run_key(r) for r in facts}
    kept: set[tuple[str, str, str]] = set()
    if keep_gathered and (out / "runs.csv").exists():
        old_facts = [r for r in _read(out / "runs.csv") if _run_key(r) not in gathered]
        kept = {_run_key(r) for r in old_facts}
        facts += old_facts
        episodes += [r for r in _read(out / "episodes.csv") if _run_key(r) in kept]
    out.mkdir(parents=True, exist_ok=True)
    order = {name: i for i, name in enumerate(LEARNERS)}

    def key(r: Mapping[str, Any]) -> tuple:
        return (r["setting"], order[r["learner"]], int(r["k"]), int(r["budget"]))

    _write(
        out / "episodes.csv",
        EPISODE_COLUMNS,
        sorted(episodes, key=lambda r: (*key(r), int(r["seed"]))),
    )
    _write(out / "runs.csv", RUN_COLUMNS, sorted(facts, key=key))
    return len(gathered), len(kept), len(episodes)


def _run_key(row: Mapping[str, Any]) -> tuple[str, str, str]:
    """A run's (learner, setting, k) in a row of ``runs.csv`` or ``episodes.csv``."""
    return (row["learner"], row["setting"], str(row["k"]))


def rescore(runs: Path, progress: bool = True) -> tuple[int, int]:
    """:func:`baselines.learners.rescore` on every finished run under ``runs``: the runs
    scored before a column of their ``episodes.csv`` was kept gain it, each only if its stored
    scores are reproduced exactly; returns (finished runs, runs rewritten)."""
    from tqdm import tqdm

    from baselines import learners

    done = sorted(runs.glob("*/*/seed*/done.json"))
    wrote = sum(learners.rescore(d.parent) for d in tqdm(done, "rescore", disable=not progress))
    return len(done), wrote


def _write(path: Path, columns: Sequence[str], rows: Sequence[Mapping[str, Any]]) -> None:
    with open(path, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(columns), extrasaction="ignore")
        w.writeheader()
        w.writerows(rows)


def _read(path: Path) -> list[dict[str, str]]:
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


def evaluations(episodes: Sequence[Mapping[str, str]]) -> dict[tuple[str, str, int], list[Any]]:
    """(setting, learner, budget) → one :class:`~swaygym.benchmark.evaluate.Evaluation` per
    training run (:func:`swaygym.benchmark.references.leaderboard_evaluations`)."""
    from swaygym.benchmark import protocol, references

    out: dict[tuple[str, str, int], list[Any]] = {}
    budgets = sorted({int(r["budget"]) for r in episodes})
    for s in protocol.SETTINGS_V2:
        for budget in budgets:
            for learner, evs in references.leaderboard_evaluations(s, episodes, budget).items():
                out[(s.name, learner, budget)] = evs
    return out


def _cpu(facts: Sequence[Mapping[str, str]], setting: str, learner: str, budget: int) -> list:
    return [float(f["cpu_s"]) for f in facts if f["setting"] == setting
            and f["learner"] == learner and int(f["budget"]) == budget]  # fmt: skip


def hyperparameter_source(learner: str) -> str:
    """Where a learner's hyperparameters come from and what the leaderboard changed: the lines
    its rl-zoo3 file marks as the budget, and rl-zoo3's keys it drops."""
    from baselines.learners import zoo_file

    text = zoo_file(learner).read_text()
    marked = [ln.split(":")[0].strip() for ln in text.splitlines()
              if "the leaderboard's budget" in ln and not ln.startswith("#")]  # fmt: skip
    dropped = [ln.split("`")[1] for ln in text.splitlines() if ln.startswith("# Dropped:")]
    entry = "PendulumNoVel-v1" if learner == "rppo" else "Pendulum-v1"
    out = f"rl-zoo3 2.9.2 {ZOO_NAMES[learner]}.yml, {entry}; budget: {', '.join(marked)}"
    return out + (f"; dropped: {', '.join(dropped)}" if dropped else "")


def table_rows(
    evals: Mapping[tuple[str, str, int], list[Any]], episodes: Sequence[Mapping[str, str]],
    facts: Sequence[Mapping[str, str]],
) -> list[dict[str, Any]]:  # fmt: skip
    """The card row at :data:`FINAL` of every (setting, learner)
    (:func:`swaygym.benchmark.references.leaderboard_rows`, as the score card ships them), with
    the score at :data:`EARLY` and the training seeds' share of the variance of the score at
    :data:`FINAL` (:func:`swaygym.benchmark.stats.variance_shares`)."""
    from swaygym.benchmark import protocol, references, stats

    rows = []
    for s in protocol.SETTINGS_V2:
        for row in references.leaderboard_rows(s, episodes, facts):
            learner = row["arm"].removeprefix("zoo_")
            final = evals[(s.name, learner, FINAL)]
            if len(final) > 1:
                shares = stats.variance_shares(np.stack([r.episodes["normalised"] for r in final]))
                row["training_share"] = shares.training
            early = evals.get((s.name, learner, EARLY), [])
            if len(early) == int(row["runs"]):
                iv = _interval(early)
                row |= {"normalised_1e5": iv.point, "normalised_1e5_low": iv.low,
                        "normalised_1e5_high": iv.high}  # fmt: skip
            rows.append(row)
    order = list(LEARNERS)
    names = [s.name for s in protocol.SETTINGS_V2]
    return sorted(rows, key=lambda r: (names.index(r["setting"]), order.index(r["arm"][4:])))


def _interval(runs: Sequence[Any]) -> Any:
    from swaygym.benchmark import stats

    return stats.crossed_bootstrap(np.stack([r.episodes["normalised"] for r in runs]))


def curve_rows(
    evals: Mapping[tuple[str, str, int], list[Any]], facts: Sequence[Mapping[str, str]]
) -> list[dict[str, Any]]:
    """Per setting, learner and budget: the normalised score with its crossed interval, the fall
    rate and the median CPU seconds; then per stage (:data:`~baselines.learners.STAGES`),
    learner and budget the IQM over the stage's settings, where the learner has runs on every
    one of them (rliable's, stratified by setting; the stages are never pooled)."""
    from swaygym.benchmark import stats

    rows = []
    for (setting, learner, budget), runs in sorted(evals.items(), key=_curve_order):
        iv = _interval(runs)
        falls = float(np.mean([r.episodes["fall"].mean() for r in runs]))
        rows.append(
            {
                "setting": setting,
                "learner": learner,
                "budget": budget,
                "runs": len(runs),
                "normalised": iv.point,
                "low": iv.low,
                "high": iv.high,
                "fall_rate": falls,
                "cpu_s_median": float(np.median(_cpu(facts, setting, learner, budget))),
            }
        )
    for stage, names in STAGES.items():
        for learner in LEARNERS:
            for budget in BUDGETS:
                mats = [np.stack([r.episodes["normalised"] for r in evals[(s, learner, budget)]])
                        for s in names if (s, learner, budget) in evals]  # fmt: skip
                if len(mats) < len(names):
                    continue
                iv = stats.aggregate(mats, "iqm")
                rows.append({"setting": iqm_label(stage), "learner": learner, "budget": budget,
                             "runs": sum(len(m) for m in mats), "normalised": iv.point,
                             "low": iv.low, "high": iv.high})  # fmt: skip
    return rows


def iqm_label(stage: str) -> str:
    """The ``setting`` of a stage's IQM rows in ``curves.csv``: "IQM over 3 state settings"."""
    return f"IQM over {len(STAGES[stage])} {stage} settings"


def _curve_order(item: tuple[tuple[str, str, int], Any]) -> tuple:
    from swaygym.benchmark import protocol

    (setting, learner, budget), _ = item
    names = [s.name for s in protocol.SETTINGS_V2]
    return (names.index(setting), list(LEARNERS).index(learner), budget)


def _sign(d: Any) -> int:
    """What a paired difference's interval allows one to say: 1 above, −1 below, 0 neither."""
    return 1 if d.low > 0 else -1 if d.high < 0 else 0


def _verdict(a: str, b: str, sign: int) -> str:
    """The sentence of :func:`_sign`'s ``sign`` for ``a`` − ``b``."""
    return {1: f"{a} above {b}", -1: f"{a} below {b}", 0: "not told apart"}[sign]


def pair_rows(evals: Mapping[tuple[str, str, int], list[Any]]) -> list[dict[str, Any]]:
    """At :data:`FINAL`, every ordered pair of learners on each setting: mean(A) − mean(B) of
    the normalised score, paired on the test seeds (the paired crossed bootstrap), and what it
    allows one to say."""
    from swaygym.benchmark import stats

    rows = []
    for setting in dict.fromkeys(k[0] for k in evals):
        names = [n for n in LEARNERS if (setting, n, FINAL) in evals]
        for i, a in enumerate(names):
            for b in names[i + 1 :]:
                x, y = (np.stack([r.episodes["normalised"] for r in evals[(setting, n, FINAL)]])
                        for n in (a, b))  # fmt: skip
                d = stats.paired_difference(x, y)
                sign = _sign(d)
                rows.append({"setting": setting, "a": a, "b": b, "difference": d.point,
                             "low": d.low, "high": d.high, "sign": sign,
                             "verdict": _verdict(a, b, sign)})  # fmt: skip
    return rows


def _colours() -> dict[str, Any]:
    import matplotlib

    cmap = matplotlib.colormaps["tab10"]
    return {name: cmap(i) for i, name in enumerate(LEARNERS)}


def by_panel(curves: Sequence[Mapping[str, Any]]) -> dict[tuple[str, str], list[Any]]:
    """The curve points of each (setting, learner), in budget order as ``curves`` has them."""
    out: dict[tuple[str, str], list[Any]] = {}
    for r in curves:
        out.setdefault((r["setting"], r["learner"]), []).append(r)
    return out


def curve_labels(
    panels: Mapping[tuple[str, str], Sequence[Any]], settings: Sequence[str]
) -> dict[str, str]:
    """The legend's label of every learner with a curve on any of ``settings``: its K on each,
    in the panels' order, "–" where it has none yet (``TQC (K=5/5/–)``). ``panels`` is the
    curve points grouped by :func:`by_panel`."""
    out = {}
    for learner in LEARNERS:
        ks = []
        for setting in settings:
            pts = panels.get((setting, learner))
            ks.append(str(pts[-1]["runs"]) if pts else "–")
        if any(k != "–" for k in ks):
            out[learner] = f"{LEARNERS[learner].label} (K={'/'.join(ks)})"
    return out


def plot_curves(
    curves: Sequence[Mapping[str, Any]], path: Path, settings: Sequence[str] | None = None
) -> None:
    """Normalised score against env steps (top) and against median CPU seconds (bottom), one
    panel per setting of ``settings`` that has curves (default: every setting in ``curves``),
    with the crossed interval as a band and LQR's 1 and the expert's ceiling as lines."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from swaygym.benchmark import card

    have = list(dict.fromkeys(r["setting"] for r in curves if "/" in r["setting"]))
    settings = have if settings is None else [s for s in settings if s in have]
    fig, axes = plt.subplots(2, len(settings), figsize=(4.2 * len(settings), 6.4), squeeze=False)
    colours = _colours()
    panels = by_panel(curves)
    labels = curve_labels(panels, settings)
    for j, setting in enumerate(settings):
        for learner in LEARNERS:
            pts = panels.get((setting, learner))
            if not pts:
                continue
            y = np.array([r["normalised"] for r in pts])
            lo, hi = np.array([r["low"] for r in pts]), np.array([r["high"] for r in pts])
            for ax, x in ((axes[0, j], [r["budget"] for r in pts]),
                          (axes[1, j], [r["cpu_s_median"] for r in pts])):  # fmt: skip
                ax.plot(x, y, "o-", color=colours[learner], label=labels[learner], ms=3)
                ax.fill_between(x, lo, hi, color=colours[learner], alpha=0.2, lw=0)
        expert = card.ceilings(setting)["expert_normalised"]
        for ax in axes[:, j]:
            ax.axhline(1.0, color="k", lw=0.8, ls="--")
            ax.axhline(expert, color="k", lw=0.8, ls=":")
            ax.set_xscale("log")
            ax.set_ylim(-0.2, max(1.1, expert + 0.05))
        axes[0, j].set_title(setting)
        axes[0, j].set_xlabel("env steps")
        axes[1, j].set_xlabel("CPU seconds (median over runs)")
    for ax in axes[:, 0]:
        ax.set_ylabel("normalised score")
    fig.suptitle("v2 test seeds, 95% crossed-bootstrap bands; LQR = 1 (dashed), the expert "
                 "(dotted)", fontsize=9)  # fmt: skip
    lines = {line.get_label(): line for ax in axes[0] for line in ax.get_lines()}
    legend = list(labels.values())  # every learner with a curve, on whichever panel it has one
    axes[0, -1].legend([lines[t] for t in legend], legend, fontsize=7, loc="lower right")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_profile(
    evals: Mapping[tuple[str, str, int], list[Any]], curves: Sequence[Mapping[str, Any]],
    path: Path,
) -> None:  # fmt: skip
    """rliable's performance profile over the state settings at :data:`FINAL` (the share of run
    scores above τ, with its stratified bootstrap band), beside the IQM curve over them."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from rliable import library as rly  # type: ignore[import-untyped]

    colours = _colours()
    fig, (left, right) = plt.subplots(1, 2, figsize=(10, 3.8))
    for learner in LEARNERS:
        pts = [r for r in curves if r["learner"] == learner and r["setting"] == iqm_label("state")]
        if pts:
            x = [r["budget"] for r in pts]
            left.plot(x, [r["normalised"] for r in pts], "o-", color=colours[learner],
                      label=LEARNERS[learner].label, ms=3)  # fmt: skip
            left.fill_between(x, [r["low"] for r in pts], [r["high"] for r in pts],
                              color=colours[learner], alpha=0.2, lw=0)  # fmt: skip
    scores = _run_scores(evals)
    if scores:
        taus = np.linspace(-0.2, 1.2, 57)
        # rliable's bootstrap draws from NumPy's legacy global generator and takes no seed:
        # seeded here (and restored) so that the figure is the same on every report
        saved = np.random.get_state()  # noqa: NPY002
        np.random.seed(0)  # noqa: NPY002
        profiles, bands = rly.create_performance_profile(scores, taus, reps=2000)
        np.random.set_state(saved)  # noqa: NPY002
        for learner, p in profiles.items():
            label = f"{LEARNERS[learner].label} (K={len(scores[learner])} each)"
            right.plot(taus, p, color=colours[learner], label=label)
            right.fill_between(taus, bands[learner][0], bands[learner][1],
                               color=colours[learner], alpha=0.2, lw=0)  # fmt: skip
    left.axhline(1.0, color="k", lw=0.8, ls="--")
    left.set(xscale="log", xlabel="env steps", ylabel=f"{iqm_label('state')}, normalised",
             ylim=(-0.2, 1.15))  # fmt: skip
    right.set(xlabel="normalised score τ", ylabel="share of runs with score > τ",
              title=f"performance profile at {FINAL:,} env steps")  # fmt: skip
    left.legend(fontsize=7)
    right.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _run_scores(evals: Mapping[tuple[str, str, int], list[Any]]) -> dict[str, np.ndarray]:
    """Learner → (runs, settings) mean normalised scores at :data:`FINAL` (rliable's score
    matrix), for the learners with runs on every state setting: the runs k = 0, …, K − 1 of
    each, K the fewest that any of its settings has (a learner at K = 10 on one setting and 5 on
    another is profiled on its first 5 on each, so that a row is one training seed index)."""
    from baselines.learners import STATE_SETTINGS

    out = {}
    for learner in LEARNERS:
        cols = [evals.get((s, learner, FINAL), []) for s in STATE_SETTINGS]
        if all(cols):
            k = min(len(c) for c in cols)
            out[learner] = np.array([[r.episodes["normalised"].mean() for r in c[:k]]
                                     for c in cols]).T  # fmt: skip
    return out


def _interval_text(iv: tuple[float, float, float], fmt: str = "{:.3f}") -> str:
    """A (point, low, high) interval as the page writes it: ``0.992 [0.982, 0.998]``."""
    point, low, high = (fmt.format(float(v)) for v in iv)
    return f"{point} [{low}, {high}]"


def _cell(row: Mapping[str, Any], key: str, fmt: str = "{:.3f}") -> str:
    v = row.get(key)
    if v is None or not np.isfinite(float(v)):
        return "–"
    return _interval_text((v, row[key + "_low"], row[key + "_high"]), fmt)


def _table_lines(rows: Sequence[Mapping[str, Any]]) -> list[str]:
    head = (
        "| setting | learner | runs | normalised at 10⁶ | falls | RMS sway (°) | vs LQR | gap to "
        "expert closed | normalised at 10⁵ | CPU s per run |"
    )
    lines = [head, "|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        fall = f"{r['fall_rate']:.3f} [{r['fall_low']:.3f}, {r['fall_high']:.3f}]"
        sway = "–"
        if np.isfinite(float(r.get("rms_sway_deg", np.nan))):
            sway = f"{r['rms_sway_deg']:.3f} [{r['sway_low']:.3f}, {r['sway_high']:.3f}]"
        vs = f"{r['vs_lqr']:+.3f} [{r['vs_lqr_low']:+.3f}, {r['vs_lqr_high']:+.3f}]"
        cpu = f"{r['cpu_s_median']:.0f} ({r['cpu_s_min']:.0f}-{r['cpu_s_max']:.0f})"
        label = LEARNERS[r["arm"].removeprefix("zoo_")].label
        lines.append(f"| {r['setting']} | {label} | {int(r['runs'])} | {_cell(r, 'normalised')} "
                     f"| {fall} | {sway} | {vs} | {_cell(r, 'gap_closed')} | "
                     f"{_cell(r, 'normalised_1e5')} | {cpu} |")  # fmt: skip
    return lines


_BUDGET = """Every learner gets 10⁶ env steps (10⁴ s of standing at 10 ms a step: 1,000 episodes
of 10 s if none falls). The off-policy learners take 1 gradient step per 16 env steps (16 envs,
rl-zoo3's and SB3's `train_freq` 1 and `gradient_steps` 1), chosen so that the leaderboard's 120
runs on the state settings fit in about 12 hours of 2 cores: measured before the runs, at 1
gradient step per 8 env steps their 10⁶ env steps took 22 (SAC), 22 (TD3), 40 (TQC) and 33
(CrossQ) CPU- minutes on this machine (one torch thread), and at 1 per env step, as rl-zoo3 runs
Pendulum, they would take 3-5 CPU-hours each. The on-policy learners keep rl-zoo3's envs and
rollouts. Each run's own CPU seconds (`time.process_time` of its process, the replay of a
resumed run left out) are in `runs.csv` and the table above. One run is one Ray task of one CPU,
with one torch thread and one batch thread.
"""


def _sway_lines(rows: Sequence[Mapping[str, Any]]) -> list[str]:
    """What the table's RMS sway is, beside LQR's on the same test seeds (the shipped card)."""
    from swaygym.benchmark import references

    lqr = {r["setting"]: r["rms_sway_deg"] for r in references.shipped_rows() if r["arm"] == "lqr"}
    shown = dict.fromkeys(r["setting"] for r in rows)
    beside = ", ".join(f"{s} {float(lqr[s]):.3f}°" for s in shown if s in lqr)
    text = (
        "RMS sway: of θ − θ_ref over the second half of each test episode that stands "
        "(`swaygym.benchmark.evaluate`), the mean over runs × test seeds with its crossed "
        f"interval; – where no episode stands. LQR's on the same test seeds: {beside}."
    )
    return ["", text]


def _gap_lines(rows: Sequence[Mapping[str, Any]]) -> list[str]:
    """What the table's gap to the expert is, with the expert's lead over LQR per setting: the
    same on every row of a setting (both are fixed controllers on the same test seeds), it is
    the row's difference from LQR less its difference from the expert."""
    lead = {str(r["setting"]): float(r["vs_lqr"]) - float(r["vs_expert"]) for r in rows}
    beside = ", ".join(f"{s} {g:.3f}" for s, g in lead.items())
    text = (
        "Gap to expert closed: (learner − LQR) / (expert − LQR) on the same test seeds, "
        "protocol v2's share (1 = the expert's score, 0 = LQR's). The expert is above LQR by "
        f"{beside} of the normalised scale, so a learner below LQR reads as many such gaps "
        "below 0; the difference from LQR is the column that says how far."
    )
    return ["", text]


#: The settings in which the leaderboard's PPO and RecurrentPPO (rl-zoo3's) and the study's
#: (:data:`baselines.train.HYPERPARAMS`) are set beside each other (:func:`study_differences`).
COMPARED = ("n_envs", "gamma", "learning_rate", "batch_size", "use_sde", "log_std_init")


def _default(cls: type, key: str) -> Any:
    """SB3's default of ``key``: the first ``__init__`` along ``cls``'s MRO that takes it."""
    import inspect

    for c in cls.__mro__:
        try:
            params = inspect.signature(c).parameters  # its __init__, less self
        except (TypeError, ValueError):  # a builtin without one
            continue
        if key in params:
            return params[key].default
    raise KeyError(f"{cls.__name__} takes no {key!r}")


def study_differences(name: str) -> dict[str, tuple[Any, Any]]:
    """Key of :data:`COMPARED` → (rl-zoo3's value, the study's) where the leaderboard's learner
    ``name`` and the study's agent of that name (:func:`baselines.train.learner`) differ; a key
    that either leaves out is SB3's default (of the class, or of its policy for
    ``log_std_init``)."""
    from baselines.learners import zoo_learner
    from baselines.train import learner as study_learner

    def value(spec: Any, key: str) -> Any:
        if key == "n_envs":
            return spec.n_envs
        if key == "log_std_init":
            policy = spec.policy
            policy = spec.cls.policy_aliases[policy] if isinstance(policy, str) else policy
            return (spec.kwargs.get("policy_kwargs") or {}).get(key, _default(policy, key))
        v = spec.kwargs.get(key, _default(spec.cls, key))
        return getattr(v, "val", v)  # rl-zoo3 wraps a constant learning rate in a schedule

    zoo, study = zoo_learner(name), study_learner(name)
    pairs = {key: (value(zoo, key), value(study, key)) for key in COMPARED}
    return {key: (a, b) for key, (a, b) in pairs.items() if a != b}


def _study_lines(settings: Sequence[str]) -> list[str]:
    """What the study's PPO and RecurrentPPO (the v2 card's ``ppo`` and ``rppo`` rows, on the
    same test seeds) score on ``settings``, and where their settings differ from rl-zoo3's."""
    from swaygym.benchmark import references

    card = {(r["setting"], r["arm"]): r for r in references.shipped_rows()}
    parts = []
    for name in ("ppo", "rppo"):
        rows = [card[(s, name)] for s in settings if (s, name) in card]
        if not rows:
            continue
        ivs = [(r["normalised"], r["normalised_low"], r["normalised_high"]) for r in rows]
        scores = "; ".join(f"{r['setting']} {_interval_text(iv)}, falls {percent(r['fall_rate'])}"
                           for r, iv in zip(rows, ivs, strict=True))  # fmt: skip
        diff = ", ".join(f"{k} {b} (rl-zoo3 {a})" for k, (a, b) in study_differences(name).items())
        parts.append(f"the study's {LEARNERS[name].label} ({rows[0]['budget']}): {scores}; its "
                     f"settings: {diff}")  # fmt: skip
    if not parts:
        return []
    text = (
        "The rows measure rl-zoo3's published settings (its Pendulum entries) on SwayGym, not "
        "the best the algorithms do here. On the same test seeds (the v2 card's rows, "
        "docs/benchmark.md), " + "; and ".join(parts) + ". Which of the differences matters "
        "was not tested."
    )
    return ["", text]


def _budget_lines() -> list[str]:
    lines = [_BUDGET, "| learner | class | envs | gradient steps per env step | hyperparameters |",
             "|---|---|---|---|---|"]  # fmt: skip
    from baselines.learners import zoo_learner

    for learner, info in LEARNERS.items():
        spec = zoo_learner(learner)
        grad = "–"
        if not info.on_policy:
            g = int(spec.kwargs.get("gradient_steps", 1))
            freq = int(spec.kwargs.get("train_freq", 1))
            grad = f"{g} per {freq * spec.n_envs}"
        cls = "ARS, batched" if learner == "ars" else spec.cls.__name__
        lines.append(f"| {info.label} | {cls} ({info.package}) | {spec.n_envs} "
                     f"| {grad} | {hyperparameter_source(learner)} |")  # fmt: skip
    return lines


def _stage_status(
    finals: Sequence[Mapping[str, str]], learners: Sequence[str], settings: Sequence[str]
) -> tuple[list[str], list[str]]:
    """Per learner, its runs finished at :data:`FINAL` on each of ``settings`` out of K (or out
    of K = 10 past K); and per learner short of K somewhere, the runs and CPU-hours left, at its
    median CPU seconds a run on ``settings`` (:func:`_run_cpu_s`)."""
    from baselines.learners import SEEDS, SEEDS_K10

    lines, left = [], []
    for learner in learners:
        info = LEARNERS[learner]
        have = {s: sum(f["learner"] == learner and f["setting"] == s for f in finals)
                for s in settings}  # fmt: skip
        done = ", ".join(f"{s} {n}/{len(SEEDS) if n <= len(SEEDS) else len(SEEDS_K10)}"
                         for s, n in have.items())  # fmt: skip
        lines.append(f"- {info.label}: {done}")
        todo = sum(max(0, len(SEEDS) - n) for n in have.values())
        cpu = _run_cpu_s(finals, learner, settings)
        if todo and cpu:
            med, basis = cpu
            left.append(f"{info.label} {todo} runs (about {todo * med / 3600:.1f} CPU-hours at "
                        f"{med:.0f} s a run, {basis})")  # fmt: skip
        elif todo:
            left.append(f"{info.label} {todo} runs (none timed yet)")
    return lines, left


def _median_cpu_s(
    finals: Sequence[Mapping[str, str]], learner: str, settings: Sequence[str], inside: bool
) -> float | None:
    """The median CPU seconds of ``learner``'s runs in ``finals`` on ``settings`` (``inside``)
    or on the other settings; None if it has none there."""
    cpu = [float(f["cpu_s"]) for f in finals
           if f["learner"] == learner and (f["setting"] in settings) == inside]  # fmt: skip
    return float(np.median(cpu)) if cpu else None


def _run_cpu_s(
    finals: Sequence[Mapping[str, str]], learner: str, settings: Sequence[str]
) -> tuple[float, str] | None:
    """The CPU seconds a run of ``learner`` on ``settings`` may take, and what that rests on:
    its median there; else its median elsewhere, times the median ratio (there / elsewhere) of
    the learners timed on both (a run's CPU seconds depend on the machine it ran on, and the
    sessions that trained the stages had different machines); else that median alone; None if
    never timed."""

    def median(name: str, here: bool) -> float | None:
        return _median_cpu_s(finals, name, settings, inside=here)

    own = median(learner, True)
    if own is not None:
        return own, "its median on these settings"
    other = median(learner, False)
    if other is None:
        return None
    ratios = []
    for name in sorted({f["learner"] for f in finals} - {learner}):
        here, there = median(name, True), median(name, False)
        if here is not None and there is not None:
            ratios.append(here / there)
    if not ratios:
        return other, "its median on the other settings"
    ratio = float(np.median(ratios))
    return other * ratio, (f"its median of {other:.0f} s on the other settings times "
                           f"{ratio:.2f}, the median ratio of the {len(ratios)} learners "
                           "timed on both")  # fmt: skip


def _status_lines(facts: Sequence[Mapping[str, str]], best: Sequence[str]) -> list[str]:
    """The runs finished and still to run on each stage, and the compute so far; ``best`` the
    memory stage's learners besides RecurrentPPO (:func:`~baselines.learners.best_learners`)."""
    from baselines.learners import MEMORY_SETTINGS, N_BEST, SEEDS, STATE_SETTINGS

    finals = [f for f in facts if int(f["budget"]) == FINAL]
    state = [n for n in LEARNERS if n != "rppo"]
    lines, left = _stage_status(finals, state, STATE_SETTINGS)
    cpu = sum(float(f["cpu_s"]) for f in finals)
    lines.append(f"\nCompute so far: {len(finals)} runs of 10⁶ env steps, {cpu / 3600:.1f} "
                 "CPU-hours of training (the sum of the runs' CPU seconds).")  # fmt: skip
    if left:
        lines.append(f"\nStill to run for K = {len(SEEDS)} on the state settings: "
                     + "; ".join(left) + ".")  # fmt: skip
    names = ", ".join(LEARNERS[n].label for n in best)
    lines.append(f"\nThe memory stage, RecurrentPPO and the {N_BEST} best learners on the state "
                 f"settings ({names or 'not yet known'}), per memory setting:\n")  # fmt: skip
    memory, left = _stage_status(finals, ["rppo", *best], MEMORY_SETTINGS)
    lines += memory
    if left:
        lines.append(f"\nStill to run for K = {len(SEEDS)} on the memory settings: "
                     + "; ".join(left) + ".")  # fmt: skip
    return lines


def _pair_lines(pairs: Sequence[Mapping[str, Any]]) -> list[str]:
    lines = ["| setting | A − B | difference [95% interval] | reads |", "|---|---|---|---|"]
    for p in pairs:
        a, b = (LEARNERS[p[k]].label for k in ("a", "b"))
        verdict = p["verdict"].replace(p["a"], a).replace(p["b"], b)
        lines.append(f"| {p['setting']} | {a} − {b} | {p['difference']:+.3f} "
                     f"[{p['low']:+.3f}, {p['high']:+.3f}] | {verdict} |")  # fmt: skip
    return lines


def _intro() -> str:
    """The page's opening paragraph, its checkpoints and K taken from :mod:`baselines.learners`."""
    from baselines.learners import SEEDS, SEEDS_K10

    marks = [steps(b) for b in BUDGETS]
    return f"""# Leaderboard

The standard learners on protocol v2 ([benchmark.md](benchmark.md)), each with rl-zoo3's
published hyperparameters, unchanged but for the declared budget, for {steps(FINAL)} env steps,
K = {len(SEEDS)} training seeds per setting ({len(SEEDS_K10)} where the training seeds carry most of
the variance), scored on the setting's 200 v2 test seeds at {", ".join(marks[:-1])} and {marks[-1]}
env steps. The model reported is the one at {steps(FINAL)}; no checkpoint is chosen by its test
score. Intervals are 95% crossed-bootstrap intervals over training seeds × test seeds;
comparisons are paired on the test seeds. Normalised: open loop 0, LQR 1 (on v2's reference
seeds); the expert's ceiling is in [benchmark.md](benchmark.md). Generated by
`python -m baselines.leaderboard_report report` from `docs/leaderboard/episodes.csv` and
`runs.csv`.
"""


_COMMANDS = """## Commands

```bash
# train and score every run that has not finished (Ray: a local one, or --address auto)
python -m baselines.leaderboard train --learners ppo,a2c,trpo,ars,sac,td3,tqc,crossq
python -m baselines.leaderboard_report rescore   # runs scored before the RMS sway was kept
python -m baselines.leaderboard_report collect   # runs/leaderboard -> docs/leaderboard/*.csv
python -m baselines.leaderboard_report report    # the tables, curves and this page
python -m baselines.leaderboard train --stage memory  # best three, RecurrentPPO: 58 ms, senses
python -m baselines.leaderboard_report recheck   # the models at 10^6 on 200 unseen seeds
python -m swaygym.benchmark baselines --suite v2 --learned-only  # the rows into the score card
```

A rerun trains only the runs that have not finished; a run that was stopped resumes from its
latest checkpoint (`runs/leaderboard/<setting>/<learner>/seed<k>/checkpoint/`, at most a minute
of training lost; ARS's runs, which keep none, start again). Runs trained elsewhere (another
machine, or a run directory since lost) join with `collect --keep-gathered`, which keeps the runs
already gathered that have no finished run under `runs/leaderboard`; `recheck --settings S1,S2`
rechecks those settings and keeps the other rows of `recheck.csv` (a recheck needs the models).

The same hyperparameters as rl-zoo3 files for the SwayGym ids ship in the package
(`swaygym/data/rl_zoo3/<algo>.yml`, one per learner). rl-zoo3 trains with them as users run it:

```bash
python -m rl_zoo3.train --algo tqc --env swaygym/QuietStanding-v0 --gym-packages swaygym \\
  --conf-file envs/swaygym/data/rl_zoo3/tqc.yml
python -m swaygym.benchmark score \\
  logs/tqc/swaygym-QuietStanding-v0_1/swaygym-QuietStanding-v0.zip \\
  --suite v2 --settings QuietStanding/0ms
```
"""


def muscles_off(evals: Mapping[tuple[str, str, int], list[Any]]) -> dict[str, list[str]]:
    """Learner → the settings where every run's test episodes at :data:`FINAL` score exactly as
    both muscles off (zero excitation held: swaygym's ConstantController at u = 0), i.e. where
    its deterministic action is zero excitation throughout."""
    from swaygym.benchmark import protocol, suite
    from swaygym.controllers import ConstantController

    out: dict[str, list[str]] = {}
    for s in protocol.SETTINGS_V2:
        runs = {k[1]: v for k, v in evals.items() if k[0] == s.name and k[2] == FINAL}
        if not runs:
            continue
        off = ConstantController([0.0, 0.0], symmetric=True)
        score = suite.evaluate_setting(off, s).episodes["score"]
        for learner, evs in runs.items():
            if all(np.allclose(e.episodes["score"], score, rtol=0, atol=1e-9) for e in evs):
                out.setdefault(learner, []).append(s.name)
    return out


#: A run "stands" on a setting where it falls on at most this share of the test episodes, and
#: "falls" where on at least 1 − this share (:func:`split_runs`).
SPLIT_SHARE = 0.1


def split_runs(evals: Mapping[tuple[str, str, int], list[Any]]) -> dict[str, list[str]]:
    """Learner → where its runs at :data:`FINAL` split into some that stand and some that fall
    (:data:`SPLIT_SHARE`), as a clause: there the training seed, not the test seed, decides."""
    out: dict[str, list[str]] = {}
    for (setting, learner, budget), evs in evals.items():
        if budget != FINAL:
            continue
        rates = [float(np.mean(e.episodes["fall"])) for e in evs]
        fall = sum(r >= 1 - SPLIT_SHARE for r in rates)
        stand = sum(r <= SPLIT_SHARE for r in rates)
        if fall and stand:
            out.setdefault(learner, []).append(
                f"{setting} ({fall} of {len(rates)} runs fall on ≥ {1 - SPLIT_SHARE:.0%} of the "
                f"test episodes, {stand} on ≤ {SPLIT_SHARE:.0%})"
            )
    return out


def steps(n: int) -> str:
    """An env-step budget of the form m·10ᵉ as the page writes it: 300000 → "3·10⁵"."""
    e = len(str(int(n))) - 1
    m, rest = divmod(int(n), 10**e)
    if rest:
        raise ValueError(f"budget = {n} is not of the form m·10^e")
    power = "10" + str(e).translate(str.maketrans("0123456789", "⁰¹²³⁴⁵⁶⁷⁸⁹"))
    return power if m == 1 else f"{m}·{power}"


def unlearned(evals: Mapping[tuple[str, str, int], list[Any]]) -> dict[str, list[str]]:
    """Learner → where its score at :data:`FINAL` is below its score at the checkpoint before
    (3·10⁵ env steps; fixed in advance, not the best earlier one), as a clause: the difference
    of the same runs on the same test seeds, its interval the crossed bootstrap of the
    per-episode differences, said only where that interval is below 0."""
    from swaygym.benchmark import stats

    before = BUDGETS[BUDGETS.index(FINAL) - 1]
    out: dict[str, list[str]] = {}
    for (setting, learner, budget), final in evals.items():
        earlier = evals.get((setting, learner, before))
        if budget != FINAL or earlier is None or len(earlier) != len(final):
            continue
        x, y = (np.stack([r.episodes["normalised"] for r in runs]) for runs in (final, earlier))
        d = stats.crossed_bootstrap(x - y)
        if d.high < 0:
            a, b = _interval_text(_interval(earlier)), _interval_text(_interval(final))
            out.setdefault(learner, []).append(
                f"on {setting} it loses what it had learned: {a} at {steps(before)} env steps, "
                f"{b} at {steps(FINAL)} (the same runs, {_interval_text(d, '{:+.3f}')})"
            )
    return out


def run_notes(evals: Mapping[tuple[str, str, int], list[Any]]) -> dict[str, list[str]]:
    """Learner → the clauses its finding adds: where it acts as both muscles off
    (:func:`muscles_off`), where its runs split (:func:`split_runs`) and where it loses at
    10⁶ what it had at the checkpoint before (:func:`unlearned`)."""
    out: dict[str, list[str]] = {}
    for learner, settings in muscles_off(evals).items():
        out.setdefault(learner, []).append(
            f"on {', '.join(settings)} every run scores, episode for episode, as both muscles "
            "off: its deterministic action is zero excitation"
        )
    for learner, where in split_runs(evals).items():
        out.setdefault(learner, []).append(f"its runs split on {'; '.join(where)}")
    for learner, clauses in unlearned(evals).items():
        out.setdefault(learner, []).extend(clauses)
    return out


def percent(share: float | str) -> str:
    """``share`` as a percentage, to a tenth below 1% so that a few falls do not read as none."""
    v = float(share)
    return f"{v:.1%}" if 0 < v < 0.00995 else f"{v:.0%}"


def _finding_lines(
    rows: Sequence[Mapping[str, Any]], notes: Mapping[str, Sequence[str]] | None = None
) -> list[str]:
    """One generated sentence per learner, saying no more than its intervals: on how many
    settings it is detectably above or below LQR (the paired interval excludes 0), its falls,
    and the learner's ``notes`` (:func:`run_notes`)."""
    notes = notes or {}
    out = []
    for learner, info in LEARNERS.items():
        mine = [r for r in rows if r["arm"] == f"zoo_{learner}"]
        if not mine:
            continue
        below = [r["setting"] for r in mine if float(r["vs_lqr_high"]) < 0]
        above = [r["setting"] for r in mine if float(r["vs_lqr_low"]) > 0]
        falls = ", ".join(f"{r['setting']} {percent(r['fall_rate'])} "
                          f"[{percent(r['fall_low'])}, {percent(r['fall_high'])}]"
                          for r in mine)  # fmt: skip
        runs = "/".join(str(int(float(r["runs"]))) for r in mine)
        if len(mine) == 1:  # a learner whose first setting has its K runs, the others not yet
            reads = "below LQR" if below else "above LQR" if above else "not told apart from LQR"
            text = f"- **{info.label}** (K = {runs} on {mine[0]['setting']} only): at 10⁶ env "
            text += f"steps {reads} there"
        else:
            text = f"- **{info.label}** (K = {runs} on {len(mine)} settings): at 10⁶ env steps "
            text += f"below LQR on {len(below)} of {len(mine)} settings, above it on {len(above)}"
        text += f"; falls on {falls} of the test episodes"
        for note in notes.get(learner, ()):
            text += f"; {note}"
        out.append(text + ".")
    return out or ["No run has finished yet."]


def _k10_lines(rows: Sequence[Mapping[str, Any]]) -> list[str]:
    """Where the training seeds carry most of the variance of the score at 10⁶, K = 10."""
    from baselines.learners import SEEDS_K10

    def name(r: Mapping[str, Any]) -> str:
        return f"{LEARNERS[r['arm'][4:]].label} on {r['setting']} ({r['training_share']:.0%})"

    done = [name(r) for r in rows if int(r["runs"]) >= len(SEEDS_K10)]
    due = [name(r) for r in rows if int(r["runs"]) < len(SEEDS_K10)
           and float(r.get("training_share", 0.0)) > 0.5]  # fmt: skip
    text = (
        "Where training seeds carried over half the variance of the score at 10⁶ with K = 5 "
        "(two-way ANOVA of runs × test seeds, `stats.variance_shares`; the share now in "
        "brackets), K = 10 (seeds 0-9) is run: "
    )
    text += ("; ".join(done) if done else "none yet") + ". It is due for: "
    return ["", text + ("; ".join(due) if due else "none") + "."]


def held_verdicts(rows: Sequence[Mapping[str, Any]]) -> list[bool]:
    """Whether each paired verdict of ``recheck.csv``'s ``rows`` held; rows without a verdict
    are left out. ``held`` is a bool where :func:`recheck` made the row, its text where the row
    was read back from the file."""
    return [str(r["held"]) == "True" for r in rows if str(r.get("held", "")) in ("True", "False")]


def _recheck_lines(path: Path) -> list[str]:
    """The recheck on unseen seeds (``recheck.csv``, where it was run)."""
    if not path.exists():
        return []
    rows = _read(path)
    held = held_verdicts(rows)
    lines = ["", f"## Rechecked on {len(RECHECK_SEEDS)} unseen seeds "
             f"({RECHECK_SEEDS[0]}-{RECHECK_SEEDS[-1]})", "",
             f"{sum(held)} of {len(held)} paired verdicts held on the unseen seeds "
             "(`docs/leaderboard/recheck.csv`)"
             + ("" if all(held) else "; those that did not are marked **no**") + ".", "",
             "| setting | figure | unseen seeds | published (test seeds) | published verdict "
             "| held |", "|---|---|---|---|---|---|"]  # fmt: skip
    for r in rows:
        u, p = (f"{float(r[k]):+.3f} [{float(r[k + '_low']):+.3f}, {float(r[k + '_high']):+.3f}]"
                for k in ("unseen", "published"))  # fmt: skip
        held_cell = {"True": "yes", "False": "**no**"}.get(r["held"], "–")
        lines.append(f"| {r['setting']} | {r['what']} | {u} | {p} | {r['verdict'] or '–'} "
                     f"| {held_cell} |")  # fmt: skip
    return lines


def _memory_lines(
    rows: Sequence[Mapping[str, Any]], notes: Mapping[str, Sequence[str]] | None,
    best: Sequence[str],
) -> list[str]:  # fmt: skip
    """The memory stage's section: its findings, table and curves, as the state stage's."""
    from baselines.learners import MEMORY_SETTINGS, N_BEST

    memory = [r for r in rows if r["setting"] in MEMORY_SETTINGS]
    names = ", ".join(LEARNERS[n].label for n in best) or "not yet known"
    lines = ["", "## The memory stage: a 58 ms delay, and the senses", "",
             f"RecurrentPPO and the {N_BEST} best learners at 10⁶ env steps on the state settings "
             f"(the IQM over them, `best_learners`: {names}) on {', '.join(MEMORY_SETTINGS)}: "
             "the state seen τ_d = 58 ms late (Mohammed 2017, Fig. 7.1), or through the senses "
             "(docs/environments.md). The budgets, hyperparameters, test seeds and normalisation "
             "are the state stage's; the two stages are never pooled.", ""]  # fmt: skip
    if not memory:
        return lines + ["No run of the memory stage has finished yet.", ""]
    lines += _finding_lines(memory, notes) + [""] + _table_lines(memory)
    lines += _sway_lines(memory) + _gap_lines(memory)
    lines += _study_lines(MEMORY_SETTINGS) + _k10_lines(memory)
    return lines + ["", "![learning curves, memory stage](leaderboard/curves_memory.png)", ""]


def _widest_cpu_spread(finals: Sequence[Mapping[str, str]]) -> tuple[float, str, str] | None:
    """The largest ratio of the slowest to the fastest run in CPU seconds among one learner's
    runs on one setting at :data:`FINAL` (:func:`_cpu`), with that learner and setting; None if
    none has two runs."""
    spreads = []
    for learner, setting in sorted({(f["learner"], f["setting"]) for f in finals}):
        cpu = _cpu(finals, setting, learner, FINAL)
        if len(cpu) > 1 and min(cpu) > 0:
            spreads.append((max(cpu) / min(cpu), learner, setting))
    return max(spreads, default=None)


def _machine_lines(facts: Sequence[Mapping[str, str]]) -> list[str]:
    """Why the CPU seconds of two rows compare only roughly: the medians a run of each learner
    timed on both stages took on each."""
    from baselines.learners import MEMORY_SETTINGS, STATE_SETTINGS

    finals = [f for f in facts if int(f["budget"]) == FINAL]
    parts = []
    for learner, info in LEARNERS.items():
        state, memory = (_median_cpu_s(finals, learner, settings, inside=True)
                         for settings in (STATE_SETTINGS, MEMORY_SETTINGS))  # fmt: skip
        if state is not None and memory is not None:
            parts.append(f"{info.label}, {state:.0f} s on the state settings and {memory:.0f} s "
                         f"on the memory ones ({memory / state:.1f}×)")  # fmt: skip
    text = ("A run's CPU seconds depend on the machine that trained it and on what else ran "
            "on that machine meanwhile. The runs were trained over several sessions on machines "
            "of one kind (2 cores) but not all of one speed, and `runs.csv` does not say which "
            "machine ran which, so CPU seconds compare rows only roughly.")  # fmt: skip
    spread = _widest_cpu_spread(finals)
    if spread is not None:
        ratio, learner, setting = spread
        text += (f" Even one learner's runs on one setting differ by up to {ratio:.1f}× "
                 f"({LEARNERS[learner].label} on {setting}).")  # fmt: skip
    if parts:
        text += (" Per run, the learners timed on both stages took a median of: "
                 + "; ".join(parts) + ". Yet on one machine a SAC training step cost the same on "
                 "QuietStanding/0ms and QuietStanding/58ms (1.05 and 1.06 ms of CPU).")  # fmt: skip
    return ["", text]


def write_page(
    path: Path, rows: Sequence[Mapping[str, Any]], pairs: Sequence[Mapping[str, Any]],
    facts: Sequence[Mapping[str, str]],
    notes: Mapping[str, Mapping[str, Sequence[str]]] | None = None, best: Sequence[str] = (),
) -> None:  # fmt: skip
    """``docs/leaderboard.md``; ``notes`` the :func:`run_notes` of each stage."""
    from baselines.learners import STATE_SETTINGS

    notes = notes or {}
    state = [r for r in rows if r["setting"] in STATE_SETTINGS]
    lines = [_intro(), "## Status", "", "Runs finished at 10⁶ env steps, per state setting:", ""]
    lines += _status_lines(facts, best)
    lines += ["", "## What the intervals allow one to say", ""]
    lines += _finding_lines(state, notes.get("state"))
    lines += ["", "## At 10⁶ env steps", ""] + _table_lines(state)
    lines += _sway_lines(state) + _gap_lines(state)
    lines += _study_lines(STATE_SETTINGS) + _k10_lines(state)
    lines += ["", "![learning curves](leaderboard/curves.png)", "",
              "![IQM and performance profile](leaderboard/profile.png)"]  # fmt: skip
    lines += _memory_lines(rows, notes.get("memory"), best)
    lines += ["## Learners compared, paired on the test seeds (10⁶ env steps)", ""]
    lines += _pair_lines(pairs)
    lines += _recheck_lines(path.parent / "leaderboard" / "recheck.csv")
    lines += ["", "## Budgets and hyperparameters", ""] + _budget_lines() + _machine_lines(facts)
    lines += ["", _COMMANDS]
    path.write_text("\n".join(lines).rstrip() + "\n")


#: The README's leaderboard block lies between these markers (:func:`readme_table` writes it).
README_MARKERS = ("<!-- leaderboard-table -->", "<!-- /leaderboard-table -->")


def readme_table(rows: Sequence[Mapping[str, Any]]) -> str:
    """The README's leaderboard table from ``table.csv``'s rows: per learner, its normalised
    score at 10⁶ with its interval and the falls on each state setting, and its median CPU
    seconds per run on them; the memory stage's rows are the page's alone."""
    from baselines.learners import STATE_SETTINGS

    cells: dict[str, dict[str, Mapping[str, Any]]] = {}
    for r in rows:
        if str(r["setting"]) in STATE_SETTINGS:
            cells.setdefault(str(r["arm"]).removeprefix("zoo_"), {})[str(r["setting"])] = r
    head = "| learner | " + " | ".join(STATE_SETTINGS) + " | CPU s per run |"
    lines = [head, "|---|" + "---|" * (len(STATE_SETTINGS) + 1)]
    for learner, by in sorted(cells.items(), key=lambda kv: list(LEARNERS).index(kv[0])):
        parts = []
        for setting in STATE_SETTINGS:
            cell = by.get(setting)
            if cell is None:
                parts.append("–")
                continue
            lo, hi = float(cell["normalised_low"]), float(cell["normalised_high"])
            runs, falls = int(float(cell["runs"])), float(cell["fall_rate"])
            mean = float(cell["normalised"])
            parts.append(f"{mean:.3f} [{lo:.3f}, {hi:.3f}], falls {percent(falls)}, K={runs}")
        cpu = np.median([float(r["cpu_s_median"]) for r in by.values()])
        lines.append(f"| {LEARNERS[learner].label} | " + " | ".join(parts) + f" | {cpu:.0f} |")
    return "\n".join(lines)


def write_readme(path: Path, rows: Sequence[Mapping[str, Any]]) -> None:
    """Put :func:`readme_table` between the README's :data:`README_MARKERS`."""
    text = path.read_text()
    start, end = (text.index(m) for m in README_MARKERS)
    block = f"{README_MARKERS[0]}\n{readme_table(rows)}\n"
    path.write_text(text[:start] + block + text[end:])


def report(out: Path, page: Path, readme: Path | None = None) -> None:
    """Everything of the module docstring from ``out``'s ``episodes.csv`` and ``runs.csv``."""
    from swaygym.benchmark.cli import write_rows

    facts, episodes = _read(out / "runs.csv"), _read(out / "episodes.csv")
    evals = evaluations(episodes)
    rows = table_rows(evals, episodes, facts)
    curves = curve_rows(evals, facts)
    pairs = pair_rows(evals)
    write_rows(out / "table.csv", rows)
    write_rows(out / "curves.csv", curves)
    _write(out / "pairs.csv", PAIR_COLUMNS, pairs)
    plot_curves(curves, out / "curves.png", STAGES["state"])
    if any(r["setting"] in STAGES["memory"] for r in curves):
        plot_curves(curves, out / "curves_memory.png", STAGES["memory"])
    plot_profile(evals, curves, out / "profile.png")
    notes = {stage: run_notes({k: v for k, v in evals.items() if k[0] in names})
             for stage, names in STAGES.items()}  # fmt: skip
    write_page(page, rows, pairs, facts, notes, best_learners(episodes))
    if readme is not None:
        write_readme(readme, _read(out / "table.csv"))


#: Seeds that no result of the project has used (disjoint from every declared set), on which
#: ``recheck`` scores the models at 10⁶ again.
RECHECK_SEEDS = range(61_000, 61_200)
#: Columns of ``recheck.csv``.
RECHECK_COLUMNS = ("setting", "what", "runs", "unseen", "unseen_low", "unseen_high", "published",
                   "published_low", "published_high", "verdict", "held")  # fmt: skip


def recheck(runs: Path, out: Path, settings: Sequence[str] | None = None) -> list[dict[str, Any]]:
    """Score every run's model at :data:`FINAL` (under ``runs``) and LQR on
    :data:`RECHECK_SEEDS`, and set beside each published learner figure, its difference from LQR
    and each paired verdict between learners (``table.csv``, ``pairs.csv`` under ``out``) the
    same on the unseen seeds; writes ``recheck.csv`` and returns its rows.

    With ``settings``, only those are rechecked and the rows of the others stay as
    ``recheck.csv`` has them (settings whose models are not under ``runs``)."""
    from swaygym.benchmark import protocol, stats, suite
    from swaygym.benchmark.scorecard import load_agent

    names = [s.name for s in protocol.SETTINGS_V2]
    for name in settings or ():
        if name not in names:
            raise ValueError(f"setting = {name!r} is not one of protocol v2's {names}")
    published = {(r["setting"], r["arm"]): r for r in _read(out / "table.csv")}
    rows: list[dict[str, Any]] = []
    if settings is not None and (out / "recheck.csv").exists():
        rows = [r for r in _read(out / "recheck.csv") if r["setting"] not in settings]
    for s in protocol.SETTINGS_V2:
        if settings is not None and s.name not in settings:
            continue
        mats: dict[str, np.ndarray] = {}
        lqr_unseen = None
        for learner in LEARNERS:
            models = [m for m in sorted(runs.glob(f"{s.name.replace('/', '-')}/{learner}/seed*/"
                                                  f"budgets/{FINAL}/model.zip"))
                      if (m.parents[2] / "done.json").exists()]  # fmt: skip
            pub = published.get((s.name, f"zoo_{learner}"))
            if pub is None or not models:
                continue
            if len(models) != int(pub["runs"]):
                raise ValueError(f"{learner} on {s.name}: {len(models)} finished runs under "
                                 f"{runs}, the table has {pub['runs']}; collect and report "
                                 "first")  # fmt: skip
            evs = [suite.evaluate_setting(load_agent(str(m), s.task), s, RECHECK_SEEDS)
                   for m in models]  # fmt: skip
            mats[learner] = np.stack([e.episodes["normalised"] for e in evs])
            rows.append(_recheck_row(s.name, f"{learner} normalised", len(evs),
                                     stats.crossed_bootstrap(mats[learner]),
                                     _published(pub, "normalised")))  # fmt: skip
            if lqr_unseen is None:
                lqr, on_state = suite.baselines(s)["lqr"]
                lqr_unseen = suite.evaluate_setting(lqr, s, RECHECK_SEEDS, on_state=on_state)
            rows.append(_recheck_lqr(s.name, learner, mats[learner], lqr_unseen, pub))
        rows += _recheck_pairs(s.name, mats, _read(out / "pairs.csv"))
    rows.sort(key=lambda r: names.index(r["setting"]))
    _write(out / "recheck.csv", RECHECK_COLUMNS, rows)
    return rows


def _recheck_lqr(
    setting: str, learner: str, mat: np.ndarray, lqr: Any, pub: Mapping[str, str]
) -> dict[str, Any]:
    """The learner's paired difference from LQR on the unseen seeds beside the published one
    (``table.csv``'s ``vs_lqr``), and whether its verdict (above, below, not told apart) held."""
    from swaygym.benchmark import stats

    d = stats.paired_difference(mat, np.asarray(lqr.episodes["normalised"], float)[None, :])
    published = _published(pub, "vs_lqr")
    sign = _sign(published)
    return _recheck_row(setting, f"{learner} - lqr", len(mat), d, published,
                        _verdict(learner, "lqr", sign), _sign(d) == sign)  # fmt: skip


def _recheck_pairs(
    setting: str, mats: Mapping[str, np.ndarray], pairs: Sequence[Mapping[str, str]]
) -> list[dict[str, Any]]:
    """Each published paired verdict of ``setting`` beside the same difference on the unseen
    seeds, and whether it ``held`` (the same verdict)."""
    from swaygym.benchmark import stats

    out = []
    for p in pairs:
        if p["setting"] != setting or p["a"] not in mats or p["b"] not in mats:
            continue
        d = stats.paired_difference(mats[p["a"]], mats[p["b"]])
        published = stats.Interval(float(p["difference"]), float(p["low"]), float(p["high"]))
        out.append(_recheck_row(setting, f"{p['a']} - {p['b']}", len(mats[p["a"]]), d, published,
                                p["verdict"], _sign(d) == int(p["sign"])))  # fmt: skip
    return out


def _published(row: Mapping[str, str], column: str) -> Any:
    """The published interval of ``column`` in a ``table.csv`` row (``column``, ``_low``,
    ``_high``)."""
    from swaygym.benchmark import stats

    return stats.Interval(float(row[column]), float(row[f"{column}_low"]),
                          float(row[f"{column}_high"]))  # fmt: skip


def _recheck_row(
    setting: str,
    what: str,
    runs: int,
    unseen: Any,
    published: Any,
    verdict: str | None = None,
    held: bool | None = None,
) -> dict[str, Any]:
    """One row of ``recheck.csv``: a figure on the unseen seeds beside the published one, and
    for a paired difference its published ``verdict`` and whether it ``held``."""
    row: dict[str, Any] = {
        "setting": setting,
        "what": what,
        "runs": runs,
        "unseen": unseen.point,
        "unseen_low": unseen.low,
        "unseen_high": unseen.high,
        "published": published.point,
        "published_low": published.low,
        "published_high": published.high,
    }
    if verdict is not None:
        row |= {"verdict": verdict, "held": held}
    return row


def main(argv: list[str] | None = None) -> int:
    """The command line (module docstring); returns the exit status."""
    import argparse

    p = argparse.ArgumentParser(prog="python -m baselines.leaderboard_report", description=__doc__)
    sub = p.add_subparsers(dest="command", required=True)
    c = sub.add_parser("collect", help="gather the finished runs' episodes and budgets")
    c.add_argument("--runs", default="runs/leaderboard")
    c.add_argument("--out", default="docs/leaderboard")
    c.add_argument(
        "--keep-gathered",
        action="store_true",
        help="keep the runs already in --out that have no finished run under --runs",
    )
    r = sub.add_parser("report", help="the tables, curves and page from the gathered data")
    r.add_argument("--out", default="docs/leaderboard")
    r.add_argument("--page", default="docs/leaderboard.md")
    r.add_argument("--readme", default="README.md", help="'' to leave the README alone")
    k = sub.add_parser("recheck", help="the published figures on unseen seeds")
    k.add_argument("--runs", default="runs/leaderboard")
    k.add_argument("--out", default="docs/leaderboard")
    k.add_argument(
        "--settings",
        default=None,
        help="comma-separated: recheck these only, keep the other rows of recheck.csv",
    )
    s = sub.add_parser("rescore", help="add the columns a finished run's episodes.csv lacks")
    s.add_argument("--runs", default="runs/leaderboard")
    s.add_argument("--no-progress", action="store_true")
    args = p.parse_args(argv)
    if args.command == "rescore":
        n, wrote = rescore(Path(args.runs), progress=not args.no_progress)
        print(f"rescored {n} finished runs under {args.runs}; {wrote} rewritten, every stored "
              "score reproduced")  # fmt: skip
    elif args.command == "recheck":
        chosen = args.settings.split(",") if args.settings else None
        rows = recheck(Path(args.runs), Path(args.out), chosen)
        held = held_verdicts(rows)
        print(f"wrote {args.out}/recheck.csv: {sum(held)} of {len(held)} paired verdicts held")
    elif args.command == "collect":
        n_runs, n_kept, n_eps = collect(Path(args.runs), Path(args.out), args.keep_gathered)
        print(f"gathered {n_runs} runs from {args.runs}, kept {n_kept} already in {args.out}: "
              f"{n_eps} episodes")  # fmt: skip
    else:
        report(Path(args.out), Path(args.page), Path(args.readme) if args.readme else None)
        print(f"wrote {args.out}/{{table,curves,pairs}}.csv, the figures and {args.page}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
