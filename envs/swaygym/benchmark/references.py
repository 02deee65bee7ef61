"""Protocol v2's references and shipped baselines, measured on seeds of their own.

For every setting of :data:`~swaygym.benchmark.protocol.SETTINGS_V2`:

- the normalisation's open loop and LQR on :data:`~swaygym.benchmark.protocol.REFERENCE_SEEDS_V2`
  (1,000 episodes), disjoint from the v2 and v1 test seeds and from development's 0-999;
- the expert and the clairvoyant reference on the first
  :data:`~swaygym.benchmark.protocol.N_EXPERT_REFERENCE_EPISODES_V2` of them;
- the static bound (:func:`swaygym.benchmark.suite.static_bound`; on a cohort, the mean of the
  subjects' own);

then every baseline of :func:`swaygym.benchmark.suite.baselines` on the v2 test seeds, normalised
with those references, each a card row: the normalised score, falls, the paired differences from
LQR and from the expert, the share of the gap from LQR to the expert that it closes (where the
expert is detectably above LQR), and P(arm > LQR).

The expert reads the envs' true states, so its episodes on the state at 0 and 58 ms and on the
senses of one task and subjects are the same episodes (tests/test_expert.py): they are run once
per task and subjects and scored on each setting.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping, Sequence
from functools import cache
from typing import Any

import numpy as np

from swaygym import options
from swaygym.benchmark import protocol, stats, suite
from swaygym.benchmark.evaluate import Evaluation
from swaygym.benchmark.protocol import Setting

__all__ = [
    "EXPERT_ARMS", "aggregate_rows", "card_row", "leaderboard_evaluations", "leaderboard_rows",
    "reference_row", "run", "score_setting", "shipped_episodes", "shipped_rows",
]  # fmt: skip

#: The arms whose episodes do not depend on what the envs observe.
EXPERT_ARMS = ("expert", "clairvoyant")
#: Threads of the expert's planning (the machine's 2 cores).
EXPERT_THREADS = 2

_Cache = dict[tuple[Any, ...], tuple[Evaluation, float]]
_Rows = list[dict[str, Any]]


def _evaluate(
    s: Setting, arm: str, policy: Any, on_state: bool, seeds: Sequence[int], cache: _Cache,
    progress: bool,
) -> tuple[Evaluation, float]:  # fmt: skip
    """The arm's evaluation on ``seeds`` and its wall time (s), once per task and subjects for the
    expert's arms."""
    key = (s.task, s.env_id, s.cohort, arm, tuple(seeds)) if arm in EXPERT_ARMS else None
    if key is not None and key in cache:
        return cache[key]
    t0 = time.perf_counter()
    threads = EXPERT_THREADS if arm in EXPERT_ARMS else 1
    ev = suite.evaluate_setting(
        policy, s, seeds, on_state=on_state, progress=progress, num_threads=threads
    )
    out = (ev, time.perf_counter() - t0)
    if key is not None:
        cache[key] = out
    return out


def _static_bound(s: Setting) -> float:
    """The static bound of ``s``: the subject's, or the mean over the cohort's subjects."""
    if s.cohort is None:
        return suite.static_bound(s.task)
    return float(np.mean([suite.static_bound(s.task, p) for p in suite._cohort(s.cohort, s.task)]))


def reference_row(
    s: Setting, cache: _Cache, progress: bool = False, log: Callable[[str], None] = print
) -> tuple[dict[str, Any], list[dict[str, Any]]]:
    """Setting ``s``'s reference scores (mean score on the reference seeds) and their episodes."""
    arms = suite.baselines(s)
    seeds = protocol.REFERENCE_SEEDS_V2
    n_exp = protocol.N_EXPERT_REFERENCE_EPISODES_V2
    row: dict[str, Any] = {"setting": s.name}
    episodes: list[dict[str, Any]] = []
    for arm in ("open_loop", "lqr", *EXPERT_ARMS):
        policy, on_state = arms[arm]
        use = seeds[:n_exp] if arm in EXPERT_ARMS else seeds
        ev, wall = _evaluate(s, arm, policy, on_state, use, cache, progress)
        log(f"  reference {s.name} {arm}: {len(use)} episodes, {wall:.0f} s")
        row[arm] = float(ev.episodes["score"].mean())
        row[f"{arm}_episodes"] = len(use)
        episodes += [
            {"setting": s.name, "arm": arm, "seed": int(sd), "score": float(sc), "fall": bool(f)}
            for sd, sc, f in zip(ev.episodes["seed"], ev.episodes["score"], ev.episodes["fall"],
                                 strict=True)
        ]  # fmt: skip
    row["static_bound"] = _static_bound(s)
    row["first_seed"] = seeds[0]
    return row, episodes


def card_row(
    arm: str, s: Setting, runs: Sequence[Evaluation], lqr: Evaluation, expert: Evaluation,
    extra: dict[str, Any] | None = None,
) -> dict[str, Any]:  # fmt: skip
    """One v2 card row of ``arm``'s runs (one per training seed) on setting ``s``, paired with
    LQR's and the expert's episodes on the same test seeds."""
    from swaygym.benchmark.scorecard import summary_rows

    row = {"setting": s.name} | summary_rows(arm, s.task, s.delay, runs, lqr, extra)
    norm = np.stack([np.asarray(r.episodes["normalised"], float) for r in runs])
    e = np.asarray(expert.episodes["normalised"], float)[None, :]
    l_ = np.asarray(lqr.episodes["normalised"], float)[None, :]
    d = stats.paired_difference(norm, e)
    row |= {"vs_expert": d.point, "vs_expert_low": d.low, "vs_expert_high": d.high}
    margin = stats.paired_difference(e, l_)
    row["expert_above_lqr"] = bool(margin.low > 0.0)
    if row["expert_above_lqr"]:
        g = stats.gap_closed(norm, l_, e)
        row |= {"gap_closed": g.point, "gap_closed_low": g.low, "gap_closed_high": g.high}
    else:
        row |= {"gap_closed": float("nan"), "gap_closed_low": float("nan"),
                "gap_closed_high": float("nan")}  # fmt: skip
    return row


def _normalised(score: Any, ref: dict[str, Any]) -> Any:
    """(score − s_open) / (s_LQR − s_open) with the references ``ref`` of :func:`reference_row`
    (as :func:`~swaygym.benchmark.protocol.normalise_v2` does with the shipped ones)."""
    return (score - ref["open_loop"]) / (ref["lqr"] - ref["open_loop"])


def _normalise(ev: Evaluation, ref: dict[str, Any]) -> None:
    ev.episodes["normalised"] = _normalised(ev.episodes["score"], ref)


def baseline_rows(
    s: Setting, ref: dict[str, Any], cache: _Cache, progress: bool = False,
    log: Callable[[str], None] = print,
) -> tuple[list[dict[str, Any]], list[dict[str, Any]], dict[str, Evaluation]]:  # fmt: skip
    """Every baseline of setting ``s`` on the v2 test seeds: card rows, episodes, evaluations."""
    seeds = protocol.TEST_SEEDS_V2
    evals: dict[str, Evaluation] = {}
    walls: dict[str, float] = {}
    for arm, (policy, on_state) in suite.baselines(s).items():
        ev, walls[arm] = _evaluate(s, arm, policy, on_state, seeds, cache, progress)
        # a copy: the expert's cached evaluation is normalised on each setting anew
        ev = Evaluation(ev.task, ev.delay, ev.dt, {k: v.copy() for k, v in ev.episodes.items()})
        _normalise(ev, ref)
        evals[arm] = ev
        log(f"  test {s.name} {arm}: {walls[arm]:.0f} s")
    rows, episodes = [static_bound_row(s, ref)], []
    for arm, ev in evals.items():
        budget = (
            f"model; {walls[arm] / len(seeds):.2f} s per episode" if arm in EXPERT_ARMS else "model"
        )
        rows.append(card_row(arm, s, [ev], evals["lqr"], evals["expert"], {"budget": budget}))
        episodes += episode_rows(s, arm, "", ev)
    return rows, episodes, evals


def static_bound_row(s: Setting, ref: dict[str, Any]) -> dict[str, Any]:
    """The static bound of setting ``s`` as a baseline row: its normalised value (with the
    references ``ref``), no episodes and no interval (it is a bound, not a run)."""
    value = _normalised(ref["static_bound"], ref)
    return {"setting": s.name, "task": s.task, "delay_s": s.delay, "arm": "static_bound",
            "runs": 0, "episodes": 0, "normalised": value, "score": ref["static_bound"],
            "budget": "bound: the best still posture (suite.static_bound)"}  # fmt: skip


def episode_rows(s: Setting, arm: str, train_seed: Any, ev: Evaluation) -> list[dict[str, Any]]:
    """The per-episode rows of one evaluation on setting ``s`` (one field count for every task:
    the metrics every task has)."""
    keys = ("seed", "score", "normalised", "fall", "rms_sway_deg", "effort", "mg_duty",
            "mg_switch_rate")  # fmt: skip
    n = len(ev.episodes["seed"])
    return [
        {"setting": s.name, "arm": arm, "train_seed": train_seed}
        | {k: (bool(ev.episodes[k][i]) if k == "fall" else ev.episodes[k][i].item()) for k in keys}
        for i in range(n)
    ]


def run(
    settings: Sequence[Setting] = protocol.SETTINGS_V2, progress: bool = False,
    log: Callable[[str], None] = print,
) -> tuple[_Rows, _Rows, _Rows, _Rows]:  # fmt: skip
    """References, reference episodes, baseline rows and test episodes of ``settings``."""
    cache: _Cache = {}
    refs, ref_eps, rows, eps = [], [], [], []
    for s in settings:
        log(s.name)
        ref, e = reference_row(s, cache, progress, log)
        refs.append(ref)
        ref_eps += e
        r, e2, _ = baseline_rows(s, ref, cache, progress, log)
        rows += r
        eps += e2
    return refs, ref_eps, rows, eps


# --- scoring an agent on the suite ---------------------------------------------------------------

#: The shipped per-episode test scores of the arms an agent is paired with (package data).
EPISODES_FILE = "benchmark_v2_episodes.csv"
#: The shipped v2 baseline rows (package data).
BASELINES_FILE = "benchmark_v2_baselines.csv"
#: The arms whose test episodes ship in :data:`EPISODES_FILE`.
PAIRED_ARMS = ("lqr", "expert")


@cache
def _package_csv(name: str) -> tuple[dict[str, str], ...]:
    """The rows of package data file ``name``, read once per process (a card reads the episodes
    file for each of its settings; ``baselines --suite v2`` clears the cache when it rewrites)."""
    import csv
    from importlib import resources

    res = resources.files("swaygym").joinpath("data", name)
    if not res.is_file():
        raise FileNotFoundError(f"swaygym/data/{name} is not shipped: run the v2 baselines")
    return tuple(csv.DictReader(res.read_text().splitlines()))


def shipped_episodes(setting_name: str, arm: str) -> Evaluation:
    """The shipped test episodes (score, fall) of ``arm`` on v2 setting ``setting_name``,
    normalised with the setting's references, in test-seed order."""
    s = protocol.setting(setting_name)
    rows = [r for r in _package_csv(EPISODES_FILE) if r["setting"] == s.name and r["arm"] == arm]
    if [int(r["seed"]) for r in rows] != list(protocol.TEST_SEEDS_V2):
        raise ValueError(f"{EPISODES_FILE} lacks {arm}'s test episodes on {s.name}")
    return _csv_evaluation(s, rows)


def _csv_evaluation(s: Setting, rows: Sequence[Mapping[str, str]]) -> Evaluation:
    """The :class:`Evaluation` on setting ``s`` of per-episode CSV rows in test-seed order
    (``seed``, ``score``, ``fall`` as ``"True"``/``"False"``, and ``normalised`` where the rows
    keep it, else normalised with the setting's shipped references) and ``rms_sway_deg`` where
    the rows keep it (NaN where they do not, or the episode fell)."""
    score = np.array([float(r["score"]) for r in rows])
    if rows and "normalised" in rows[0]:
        normalised = np.array([float(r["normalised"]) for r in rows])
    else:
        normalised = np.asarray(protocol.normalise_v2(score, s.name))
    episodes = {
        "seed": np.array([int(r["seed"]) for r in rows]), "score": score,
        "normalised": normalised, "fall": np.array([r["fall"] == "True" for r in rows]),
        "rms_sway_deg": np.array([float(r.get("rms_sway_deg") or "nan") for r in rows]),
    }  # fmt: skip
    return Evaluation(s.task, s.delay, float(options.CORE_DEFAULTS["dt"]), episodes)


def shipped_rows() -> list[dict[str, Any]]:
    """The shipped v2 baseline rows (strings become numbers where they are)."""
    out = []
    for r in _package_csv(BASELINES_FILE):
        row: dict[str, Any] = {}
        for k, v in r.items():
            try:
                row[k] = v if k in ("setting", "task", "arm", "budget") else float(v)
            except ValueError:
                row[k] = v
        out.append(row)
    return out


def score_setting(
    policies: Sequence[Any], arm: str, s: Setting, seeds: Sequence[int] = protocol.TEST_SEEDS_V2,
    progress: bool = False,
) -> tuple[dict[str, Any], list[Evaluation]]:  # fmt: skip
    """The v2 card row of ``policies`` (one per training seed) on setting ``s``, paired with the
    shipped LQR and expert episodes on the same test seeds, and the runs' evaluations."""
    runs = [suite.evaluate_setting(p, s, seeds, progress=progress) for p in policies]
    lqr, expert = (shipped_episodes(s.name, a) for a in PAIRED_ARMS)
    if len(seeds) != len(lqr.episodes["seed"]):
        idx = [list(protocol.TEST_SEEDS_V2).index(sd) for sd in seeds]
        for ev in (lqr, expert):
            ev.episodes = {k: v[idx] for k, v in ev.episodes.items()}
    return card_row(arm, s, runs, lqr, expert), runs


def aggregate_rows(arm: str, runs: Mapping[str, Sequence[Evaluation]]) -> list[dict[str, Any]]:
    """IQM and mean of the normalised scores over the settings in ``runs`` (setting → the runs'
    evaluations), with the crossed bootstrap stratified by setting (rliable's aggregates)."""
    mats = [np.stack([np.asarray(r.episodes["normalised"], float) for r in rs])
            for rs in runs.values()]  # fmt: skip
    out = []
    for est in ("iqm", "mean"):
        iv = stats.aggregate(mats, est)
        out.append({"arm": arm, "aggregate": est, "settings": len(mats),
                    "value": iv.point, "low": iv.low, "high": iv.high})  # fmt: skip
    return out


# --- the committed learned agents ----------------------------------------------------------------

#: Where the committed models lie under a checkout: (directory, the arms it holds).
MODEL_DIRS = (
    ("docs/study/models", ("ppo", "sac")),
    ("docs/sensing/models", ("ppo", "ppo_stack", "rppo")),
    ("docs/cohort/models", ("ppo_dr",)),
    ("docs/benchmark/models_v2", ("ppo",)),
)


def _task_dir(s: Setting, root: str) -> str:
    """The task directory of ``s`` under a model root: PushRecovery-v1's own models are under
    ``PushRecovery-v1`` (``models_v2``), the others were trained on PushRecovery-v0's starts."""
    name = s.name.split("/")[0]
    if name == "PushRecovery-v1" and not root.endswith("models_v2"):
        return "PushRecovery"
    return name


def learned_agents(s: Setting, checkout: Any) -> dict[str, list[Any]]:
    """The committed models of setting ``s`` under ``checkout``: arm → its ``model.zip`` paths
    (one per training seed). On the state and the senses, the models trained on that observation
    and delay; on a cohort, those trained at 0 ms on the nominal subject and, where committed,
    with domain randomisation (``ppo_dr``). A PushRecovery-v1 arm trained on v0's starts is
    ``<arm>@v0``."""
    from pathlib import Path

    tag = "0ms" if s.cohort else s.name.split("/")[1]
    out: dict[str, list[Any]] = {}
    for root, arms in MODEL_DIRS:
        task = _task_dir(s, root)
        for arm in arms:
            d = Path(checkout) / root / task / tag / arm
            paths = sorted(d.glob("seed*/model.zip"), key=lambda p: p.parent.name)
            if not paths or (arm == "ppo_dr" and not s.cohort):
                continue
            label = f"{arm}@v0" if task == "PushRecovery" and s.task == "PushRecovery" else arm
            out.setdefault(label, paths)
    return out


def _budget(paths: Sequence[Any]) -> str:
    import json

    steps, walls = set(), []
    for p in paths:
        steps.add(int(json.loads((p.parent / "run.json").read_text())["timesteps"]))
        done = p.parent / "done.json"
        if done.exists():
            wall = json.loads(done.read_text())["result"].get("train_wall_s")
            walls += [float(wall)] if wall is not None else []
    text = ", ".join(f"{n:,}" for n in sorted(steps)) + " env steps"
    return text + (f", {min(walls):.0f}-{max(walls):.0f} s training" if walls else "")


def learned_rows(
    s: Setting, checkout: Any, progress: bool = False, log: Callable[[str], None] = print
) -> tuple[list[dict[str, Any]], list[dict[str, Any]]]:
    """The card rows and test episodes of every committed learned agent of setting ``s``
    (:func:`learned_agents`), paired with the shipped LQR and expert episodes, then the rows of
    the leaderboard's learners (:func:`leaderboard_rows`; their episodes are the leaderboard's
    own ``episodes.csv``)."""
    from swaygym.benchmark.scorecard import load_agent, training_subjects

    rows, episodes = [], []
    for arm, paths in learned_agents(s, checkout).items():
        t0 = time.perf_counter()
        policies = [load_agent(str(p), s.task, trust=False) for p in paths]
        row, runs = score_setting(policies, arm, s, progress=progress)
        row |= {"budget": _budget(paths), "training_subjects": training_subjects(policies[0])}
        rows.append(row)
        for p, ev in zip(paths, runs, strict=True):
            episodes += episode_rows(s, arm, int(p.parent.name.removeprefix("seed")), ev)
        log(f"  test {s.name} {arm}: {len(paths)} runs, {time.perf_counter() - t0:.0f} s")
    rows += leaderboard_rows(s, _leaderboard_csv(checkout, "episodes.csv"),
                             _leaderboard_csv(checkout, "runs.csv"))  # fmt: skip
    return rows, episodes


# --- the leaderboard's learners (docs/leaderboard.md) ---------------------------------------------

#: Where the leaderboard's per-episode scores and run budgets lie under a checkout.
LEADERBOARD_DIR = "docs/leaderboard"
#: The env steps of the leaderboard's reported models.
LEADERBOARD_STEPS = 1_000_000
#: The fewest finished training runs (K) of a learner on a setting that the leaderboard and the
#: score card show: fewer runs' interval is not a learner's (the brief's at least 5 seeds).
LEADERBOARD_MIN_RUNS = 5


def _leaderboard_csv(checkout: Any, name: str) -> list[dict[str, str]]:
    import csv
    from pathlib import Path

    path = Path(checkout) / LEADERBOARD_DIR / name
    if not path.exists():
        return []
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


def leaderboard_evaluations(
    s: Setting, episodes: Sequence[Mapping[str, str]], budget: int = LEADERBOARD_STEPS,
    min_runs: int = LEADERBOARD_MIN_RUNS,
) -> dict[str, list[Evaluation]]:  # fmt: skip
    """Learner → one :class:`Evaluation` per training run on setting ``s`` at ``budget`` env
    steps, from the leaderboard's ``episodes.csv`` rows; a learner with fewer than ``min_runs``
    runs there (still training) is left out."""
    groups: dict[tuple[str, str], list[Mapping[str, str]]] = {}
    for r in episodes:
        if r["setting"] == s.name and int(r["budget"]) == budget:
            groups.setdefault((r["learner"], r["k"]), []).append(r)
    out: dict[str, list[Evaluation]] = {}
    for (learner, k), rows in sorted(groups.items(), key=lambda g: (g[0][0], int(g[0][1]))):
        rows = sorted(rows, key=lambda r: int(r["seed"]))
        if [int(r["seed"]) for r in rows] != list(protocol.TEST_SEEDS_V2):
            raise ValueError(f"{learner} k={k} on {s.name} at {budget}: not the v2 test seeds")
        out.setdefault(learner, []).append(_csv_evaluation(s, rows))
    return {learner: evs for learner, evs in out.items() if len(evs) >= min_runs}


def leaderboard_rows(
    s: Setting, episodes: Sequence[Mapping[str, str]], runs: Sequence[Mapping[str, str]]
) -> list[dict[str, Any]]:
    """The card row (arm ``zoo_<learner>``) of every leaderboard learner on setting ``s`` at
    :data:`LEADERBOARD_STEPS`, from its ``episodes.csv`` and ``runs.csv`` rows, paired with the
    shipped LQR and expert episodes; its budget names the env steps, the CPU seconds per run and
    the rl-zoo3 file of its hyperparameters."""
    evals = leaderboard_evaluations(s, episodes)
    if not evals:
        return []
    lqr, expert = (shipped_episodes(s.name, a) for a in PAIRED_ARMS)
    rows = []
    for learner, evs in evals.items():
        cpu = [float(r["cpu_s"]) for r in runs if r["setting"] == s.name
               and r["learner"] == learner and int(r["budget"]) == LEADERBOARD_STEPS]  # fmt: skip
        budget = f"{LEADERBOARD_STEPS:,} env steps"
        if cpu:
            budget += f", {min(cpu):.0f}-{max(cpu):.0f} CPU s per run"
        budget += f"; rl-zoo3 hyperparameters (swaygym/data/rl_zoo3/, {learner})"
        extra = {"budget": budget, "training_subjects": "nominal"}
        row = card_row(f"zoo_{learner}", s, evs, lqr, expert, extra)
        if cpu:
            row |= {"cpu_s_median": float(np.median(cpu)), "cpu_s_min": min(cpu),
                    "cpu_s_max": max(cpu)}  # fmt: skip
        rows.append(row)
    return rows
