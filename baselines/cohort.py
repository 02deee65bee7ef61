"""Virtual cohorts: does a balance controller generalise to people it was not designed or trained
for, and what makes a subject fall?

    python -m baselines.cohort                  # 200 + 200 subjects, 5 controllers, K = 5
    python -m baselines.cohort --quick          # the CI smoke run (< 3 minutes)
    python -m baselines.cohort --address auto   # the same on a running Ray cluster

Every controller stands the QuietStanding task (10 s episodes, the default disturbance and sensor
noise) for each subject of the shipped cohorts (:mod:`swaygym.cohort`): ``test`` (200 subjects
from the thesis's ranges) and ``aged`` (200 with tendons more compliant, ε0 5.5-9%), and for the
nominal (default) subject, on the same episode seeds:

- ``lqr_nominal``: the LQR gain designed once for the nominal subject (Q = I, R = I, as
  ``baselines.compare``'s ``lqr``), the same gain for everyone: the robustness question;
- ``lqr_oracle``: LQR redesigned for each subject, at its own linearisation: privileged knowledge;
- ``switching``: the nominal gain with the MG gated by the thesis's switching law (eq. 6.1, the
  GA fit of Ch. 6) about the subject's reference angle;
- ``ppo``: PPO trained on the nominal subject only (the multi-seed study's QuietStanding models);
- ``ppo_dr``: PPO trained with a subject drawn at every episode from the same ranges
  (domain randomisation, ``randomize=True``): a draw disjoint from the test cohort.

Every controller knows the subject's reference equilibrium: the agents act in the frame of each
env's own reference (:mod:`swaygym.frame`), and the LQR-based laws regulate about it. What
differs is the feedback: one gain for all, a gain per subject, or a learned policy.

Training and evaluation are jobs of :mod:`baselines.schedule` (Ray tasks of one CPU, resumable,
local or on a cluster) keyed as the multi-seed study's, so the study's nominal PPO models are
reused (``--reuse``, default ``docs/study`` and ``docs/cohort``, copies finished runs in).
Statistics (:mod:`swaygym.benchmark.stats`): every controller runs on the same subjects and
episode seeds, a crossed design, so fall rates, sway and scores get the percentile intervals of
the crossed two-way bootstrap over training seeds × subjects (one run for a model-based
controller: the bootstrap over subjects), which cannot leave the metric's range, and comparisons
are paired on the subjects; the fall probability against
each subject parameter, binned and by a logistic fit on standardised parameters; θ_max, the
equilibrium angle at full activation, against the tendon strain ε0 beside §5.1.4's claim.
"""

from __future__ import annotations

import argparse
import csv
import math
import sys
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from swaygym.benchmark import protocol, stats
from swaygym.cohort import theta_max_deg

from baselines.arms import DEFAULT_TIMESTEPS, QUICK_TIMESTEPS
from baselines.multiseed import (
    MODEL_FILES,
    cell,
    delay_tag,
    job_seconds,
    train_job,
)
from baselines.multiseed import write_csv as study_write_csv
from baselines.schedule import Job, JobsFailed, job_seed, reuse, run_jobs

#: The task of the protocol.
TASK = "QuietStanding"
#: The cohorts evaluated, and the nominal subject as a cohort of one.
COHORTS = ("test", "aged")
NOMINAL = "nominal"
#: The controllers, in table order; the agents are trained, the others designed.
CONTROLLERS = ("lqr_nominal", "lqr_oracle", "switching", "ppo", "ppo_dr")
AGENTS = {"ppo": False, "ppo_dr": True}  # name -> trained with randomised subjects
#: Episode length (control steps: 10 s) and score range, the protocol's.
EPISODE_STEPS = protocol.EPISODE_STEPS
SCORE_MIN = protocol.SCORE_RANGE[0]
#: Where finished training runs are copied from by default (the study's and this protocol's).
REUSE = ("docs/study", "docs/cohort")


@dataclass(frozen=True)
class Plan:
    """What the protocol trains and evaluates."""

    train_seeds: tuple[int, ...] = (0, 1, 2, 3, 4)
    timesteps: int = DEFAULT_TIMESTEPS["ppo"]
    cohorts: tuple[str, ...] = COHORTS
    #: Subjects of each cohort (the first n; ``None``: all).
    subjects: int | None = None
    #: Episodes per subject (seeds s, s + 1, ...), and on the nominal subject.
    episodes: int = 5
    nominal_episodes: int = 100
    episode_steps: int = EPISODE_STEPS
    #: The first episode seed: the protocol's first test seed (env j of a cohort's batch is
    #: seeded from first_seed + j; ``--dev-seeds``: 0, the development seeds).
    first_seed: int = protocol.TEST_SEED_START

    def train_jobs(self) -> list[Job]:
        """The agents' training runs. The nominal PPO's key and settings are the multi-seed
        study's (``models/QuietStanding/0ms/ppo/seed<k>``), so the study's runs are reused."""
        jobs = []
        for k in self.train_seeds:
            for algo, randomize in AGENTS.items():
                kwargs: dict[str, Any] = {
                    "algo": "ppo",
                    "task": TASK,
                    "timesteps": self.timesteps,
                    "seed": job_seed(algo, TASK, delay_tag(0.0), str(k)),
                    "obs_delay": 0.0,
                }
                if randomize:
                    kwargs["randomize"] = True
                jobs.append(
                    Job(
                        key=("models", TASK, delay_tag(0.0), algo, f"seed{k}"),
                        fn=train_job,
                        kwargs=kwargs,
                        total=self.timesteps,
                        label=f"{algo.upper()} {TASK} seed {k}",
                    )
                )
        return jobs

    def eval_jobs(self) -> list[Job]:
        """One job per (cohort, controller, training seed for the agents)."""
        jobs = []
        models = {(j.key[3], j.key[4]): j for j in self.train_jobs()}
        for cohort in (*self.cohorts, NOMINAL):
            common = {
                "cohort": cohort,
                "subjects": 1 if cohort == NOMINAL else self.subjects,
                "episodes": self.nominal_episodes if cohort == NOMINAL else self.episodes,
                "episode_steps": self.episode_steps,
                "first_seed": self.first_seed,
            }
            for name in CONTROLLERS:
                if name not in AGENTS:
                    jobs.append(
                        Job(
                            key=("cohort", cohort, name),
                            fn=evaluate_job,
                            kwargs={**common, "controller": name},
                            label=f"evaluate {name} on {cohort}",
                        )
                    )
                    continue
                for k in self.train_seeds:
                    train = models[(name, f"seed{k}")]
                    jobs.append(
                        Job(
                            key=("cohort", cohort, name, f"seed{k}"),
                            fn=evaluate_job,
                            kwargs={**common, "controller": name},
                            inputs={f: train.path / f for f in MODEL_FILES},
                            label=f"evaluate {name} seed {k} on {cohort}",
                        )
                    )
        return jobs


# --- the controllers ----------------------------------------------------------------------------


def subjects_of(cohort: str, n: int | None = None) -> list[Any]:
    """The first ``n`` subjects of ``cohort`` (all for ``None``); the nominal cohort is one
    subject, the default one, with its reference from the env."""
    from swaygym import cohort as cohorts
    from swaygym._core import Batch

    if cohort != NOMINAL:
        return cohorts.load(cohort)[:n]
    b = Batch(TASK, 1)
    b.reset(seed=0)
    p = b.params(0)
    return [
        cohorts.Subject(
            id="nominal",
            draw=0,
            drawn={},
            tuned={},
            reference_state=tuple(p["reference_state"]),
            reference_excitation=tuple(p["reference_excitation"]),
            theta_max_deg=math.nan,
        )
    ]


def model_based(name: str, subjects: Sequence[Any], episodes: int) -> Any:
    """Controller ``name`` for each env: subject ``j // episodes`` of ``subjects``, each env
    regulated about its own subject's reference (a package controller with per-env references
    and gains: the nominal gain, or each subject's own for the oracle)."""
    from swaygym.controllers import LQRController, SwitchingController

    nominal = LQRController.for_task(TASK, symmetric=True)
    gains = []
    for s in subjects:
        if name == "lqr_oracle":
            own = LQRController.for_task(TASK, symmetric=True, params=s.params)
            if not np.allclose(own.x_e, s.reference_state, rtol=0.0, atol=1e-9):
                raise ValueError(
                    f"subject {s.id}: its LQR design point {own.x_e} is not the cohort file's "
                    f"reference {s.reference_state}: regenerate the cohort"
                )
            gains.append(own.k)
        else:
            gains.append(nominal.k)
    rep = np.repeat(np.arange(len(subjects)), episodes)
    x_e = np.array([s.reference_state for s in subjects])[rep]
    u_e = np.array([s.reference_excitation for s in subjects])[rep]
    k = np.array(gains)[rep]
    if name == "switching":
        law = SwitchingController.for_task(TASK, symmetric=True).law
        return SwitchingController(x_e, u_e, k, law, symmetric=True)
    if name in ("lqr_nominal", "lqr_oracle"):
        return LQRController(x_e, u_e, k, symmetric=True)
    raise ValueError(f"controller = {name!r} is not one of {list(CONTROLLERS)}")


#: The per-episode metrics kept (of :func:`baselines.evaluate.metrics`).
EPISODE_METRICS = ("fall", "rms_sway_deg", "cop_rms_mm", "effort", "return")


def evaluate_job(
    work: Path,
    report: Any,
    *,
    cohort: str,
    controller: str,
    subjects: int | None,
    episodes: int,
    episode_steps: int,
    first_seed: int = 0,
) -> dict[str, Any]:
    """Run ``controller`` (an agent's ``work/model.zip``, or a model-based law) for ``episodes``
    episodes on each subject of ``cohort``, all in one batch (env j is subject j // episodes,
    seed first_seed + j); writes ``episodes.csv`` (subject, seed and :data:`EPISODE_METRICS`)."""
    from swaygym.agents import load_sb3

    from baselines.evaluate import metrics, rollout

    subs = subjects_of(cohort, subjects)
    n = len(subs) * episodes
    seeds = list(range(first_seed, first_seed + n))
    per_env = None if cohort == NOMINAL else [subs[j // episodes].params for j in range(n)]
    if controller in AGENTS:
        policy: Any = load_sb3(work / "model.zip").model
        kw: dict[str, Any] = {"reference_frame": True}
    else:
        policy, kw = model_based(controller, subs, episodes), {}
    ro = rollout(policy, TASK, seeds, episode_steps=episode_steps, subjects=per_env, **kw)
    if per_env is not None:  # the envs ran the cohort's subjects, with the file's references
        got = np.array([p["reference_state"] for p in ro.params])
        want = np.array([subs[j // episodes].reference_state for j in range(n)])
        if not np.allclose(got, want, rtol=0.0, atol=1e-9):
            raise RuntimeError("the envs' references differ from the cohort file's")
    m = metrics(ro)
    with open(work / "episodes.csv", "w", newline="") as fh:
        w = csv.writer(fh, lineterminator="\n")
        w.writerow(["subject", "seed", *EPISODE_METRICS])
        for j in range(n):
            row = [float(m[k][j]) for k in EPISODE_METRICS]
            w.writerow([subs[j // episodes].id, seeds[j], *(f"{v:.9g}" for v in row)])
    report(1)
    return {"episodes": n, "subjects": len(subs)}


# --- the statistics ----------------------------------------------------------------------------


@dataclass
class Result:
    """One controller on one cohort: per-episode metrics as (runs, subjects, episodes) arrays
    (runs: training seeds for an agent, one for a model-based controller)."""

    cohort: str
    controller: str
    subjects: list[str]
    values: dict[str, np.ndarray] = field(default_factory=dict)

    @property
    def runs(self) -> int:
        return int(self.values["fall"].shape[0])


def read_results(plan: Plan, root: Path) -> dict[tuple[str, str], Result]:
    """Every evaluation of ``plan`` under ``root``, by (cohort, controller)."""
    out: dict[tuple[str, str], Result] = {}
    for job in plan.eval_jobs():
        _, cohort, name, *_ = job.key
        with open(root / job.path / "episodes.csv", newline="") as fh:
            rows = list(csv.DictReader(fh))
        ids = list(dict.fromkeys(r["subject"] for r in rows))
        e = len(rows) // len(ids)
        arrays = {
            k: np.array([float(r[k]) for r in rows]).reshape(len(ids), e) for k in EPISODE_METRICS
        }
        res = out.setdefault((cohort, name), Result(cohort, name, ids))
        if res.subjects != ids:
            raise ValueError(f"{job.path}: its subjects differ from the other runs'")
        for k, v in arrays.items():
            res.values[k] = np.concatenate([res.values[k], v[None]]) if k in res.values else v[None]
    return out


def _rng(*key: str) -> np.random.Generator:
    return np.random.default_rng(job_seed("bootstrap", *key))


def per_subject(res: Result, metric: str) -> np.ndarray:
    """The ``(runs, subjects)`` matrix of each run's mean ``metric`` over each subject's finite
    episodes (NaN where none is finite, such as the sway of a subject that always falls): the
    crossed design of a cohort, every run evaluated on the same subjects and episode seeds."""
    v = res.values[metric]
    ok = np.isfinite(v)
    total, count = np.where(ok, v, 0.0).sum(axis=2), ok.sum(axis=2)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(count > 0, total / np.maximum(count, 1), np.nan)


def interval(res: Result, metric: str, scale: float = 1.0) -> tuple[float, float, float]:
    """The mean of ``metric`` over runs and subjects (each subject's mean over its episodes),
    with the 95% percentile interval of the crossed two-way bootstrap over training seeds ×
    subjects (:func:`swaygym.benchmark.stats.crossed_bootstrap`; a model-based controller, one
    run, gets the bootstrap over subjects); inside the metric's range because every resample is
    a mean of its values."""
    x = per_subject(res, metric) * scale
    if not np.isfinite(x).any():
        return math.nan, math.nan, math.nan
    return tuple(stats.crossed_bootstrap(x))  # type: ignore[return-value]


def any_fall_interval(res: Result) -> tuple[float, float, float]:
    """The fraction of subjects that fall in at least one episode (averaged over runs), with the
    crossed bootstrap over runs and subjects."""
    anyfall = (res.values["fall"] > 0).any(axis=2).astype(np.float64)
    return tuple(stats.crossed_bootstrap(anyfall, bounds=(0.0, 1.0)))  # type: ignore[return-value]


def _falls(r: Result) -> np.ndarray:
    return r.values["fall"].mean(axis=2)  # (runs, subjects)


def _resampled_rates(
    f: np.ndarray, cols: np.ndarray | None, rng: np.random.Generator
) -> tuple[np.ndarray, np.ndarray]:
    """The engine's (:mod:`swaygym.benchmark.stats`) resampled means of a (runs, subjects)
    matrix: its rows drawn afresh, its columns ``cols`` (shared with another arm: paired) or
    drawn afresh; returns the means and the columns."""
    rows, own = stats.crossed_counts(f.shape[0], f.shape[1], stats.N_RESAMPLES, rng)
    cols = own if cols is None else cols
    return stats.resampled_means(f, rows, cols), cols


def difference(
    a: Result, b: Result, a0: Result | None = None, b0: Result | None = None
) -> tuple[float, float, float]:
    """Fall rate of ``a`` minus ``b``, paired on the subjects (the crossed bootstrap with the
    subjects drawn once for both and each one's runs drawn apart,
    :func:`swaygym.benchmark.stats.paired_difference`), less the same on the reference cohort
    ``a0``/``b0`` if given (the difference in degradation between two independent cohorts: the
    reference's subjects are drawn independently of the first cohort's)."""
    fa, fb = _falls(a), _falls(b)
    if a0 is None or b0 is None:
        return tuple(stats.paired_difference(fa, fb))  # type: ignore[return-value]
    rng = _rng(a.cohort, a.controller, b.controller, "diff")
    ba, cols = _resampled_rates(fa, None, rng)
    bb, _ = _resampled_rates(fb, cols, rng)
    f0a, f0b = _falls(a0), _falls(b0)
    b0a, cols0 = _resampled_rates(f0a, None, rng)
    b0b, _ = _resampled_rates(f0b, cols0, rng)
    mean = (fa.mean() - fb.mean()) - (f0a.mean() - f0b.mean())
    lo, hi = np.percentile((ba - bb) - (b0a - b0b), [2.5, 97.5])
    return float(mean), float(lo), float(hi)


def cohort_difference(a: Result, b: Result) -> tuple[float, float, float]:
    """Fall rate of ``a`` minus ``b`` for two independent cohorts (different subjects): the
    crossed bootstrap of each drawn independently (runs and subjects), with the engine of
    :mod:`swaygym.benchmark.stats`."""
    rng = _rng(a.cohort, b.cohort, a.controller, b.controller, "cohorts")
    fa, fb = _falls(a), _falls(b)
    ba, _ = _resampled_rates(fa, None, rng)
    bb, _ = _resampled_rates(fb, None, rng)
    lo, hi = np.percentile(ba - bb, [2.5, 97.5])
    return float(fa.mean() - fb.mean()), float(lo), float(hi)


def gap_closed(ppo: Result, dr: Result, oracle: Result) -> tuple[float, float, float]:
    """(F_ppo − F_dr) / (F_ppo − F_oracle): the share of the fall-rate gap between nominal PPO
    and the per-subject LQR oracle that domain randomisation closes, with the paired crossed
    bootstrap (the subjects drawn once for all three, each agent's runs apart; the engine of
    :mod:`swaygym.benchmark.stats`); NaN where the gap vanishes."""
    rng = _rng(ppo.cohort, "gap")
    f = {k: _falls(r) for k, r in (("p", ppo), ("d", dr), ("o", oracle))}
    boot, cols = {}, None
    for k, v in f.items():
        boot[k], cols = _resampled_rates(v, cols, rng)
    with np.errstate(invalid="ignore", divide="ignore"):
        ratio = (boot["p"] - boot["d"]) / (boot["p"] - boot["o"])
        mean = (f["p"].mean() - f["d"].mean()) / (f["p"].mean() - f["o"].mean())
    if not np.isfinite(mean):
        return math.nan, math.nan, math.nan
    lo, hi = np.nanpercentile(ratio, [2.5, 97.5])
    return float(mean), float(lo), float(hi)


def _standardised(subjects: Sequence[Any]) -> tuple[list[str], np.ndarray]:
    names = list(subjects[0].drawn)
    x = np.array([[s.drawn[k] for k in names] for s in subjects])
    return names, (x - x.mean(axis=0)) / x.std(axis=0)


def logistic_fit(z: np.ndarray, y: np.ndarray, ridge: float = 1e-2) -> np.ndarray:
    """Intercept and coefficients of P(fall) = σ(b0 + z·b), maximum likelihood with a small ridge
    (λ/2 |b|², so that a controller that never or always falls gives finite coefficients)."""
    from scipy.optimize import minimize

    x = np.column_stack([np.ones(len(z)), z])

    def nll(b: np.ndarray) -> tuple[float, np.ndarray]:
        t = x @ b
        p = 1.0 / (1.0 + np.exp(-t))
        f = np.sum(np.logaddexp(0.0, t) - y * t) + 0.5 * ridge * np.sum(b[1:] ** 2)
        g = x.T @ (p - y)
        g[1:] += ridge * b[1:]
        return float(f), g

    return np.asarray(minimize(nll, np.zeros(x.shape[1]), jac=True, method="L-BFGS-B").x)


def sensitivity(res: Result, subjects: Sequence[Any], reps: int = 200) -> list[dict[str, Any]]:
    """Each parameter's logistic coefficient (per standard deviation of the cohort) on the
    episodes' falls, pooled over runs, with a 95% bootstrap interval over subjects."""
    names, z = _standardised(subjects)
    falls = res.values["fall"]  # (runs, subjects, episodes)
    k, n, e = map(int, falls.shape)  # (ints: rng.integers(0, n, size=n) is an array)
    y = falls.transpose(1, 0, 2).reshape(n, k * e)  # per subject, its episodes

    def fit(idx: np.ndarray) -> np.ndarray:
        return logistic_fit(np.repeat(z[idx], k * e, axis=0), y[idx].ravel())

    coef = fit(np.arange(n))
    rng = _rng(res.cohort, res.controller, "logit")
    boot = np.array([fit(rng.integers(0, n, size=n)) for _ in range(reps)])
    lo, hi = np.percentile(boot, [2.5, 97.5], axis=0)
    return [
        {
            "cohort": res.cohort,
            "controller": res.controller,
            "parameter": name,
            "coef": float(coef[i + 1]),
            "ci_low": float(lo[i + 1]),
            "ci_high": float(hi[i + 1]),
        }
        for i, name in enumerate(names)
    ]


# --- the tendon claim (§5.1.4) -----------------------------------------------------------------

#: §5.1.4 and Table 5.2: θ_max (deg) at a_MG = a_SOL = 1 for both tendons' ε0.
THESIS_THETA_MAX = {0.033: 9.07, 0.055: 6.17}


def tendon_claim() -> list[dict[str, Any]]:
    """θ_max of the default subject at the thesis's two tendon strains, beside its values."""
    return [
        {
            "eps0": eps,
            "theta_max_deg": theta_max_deg({"mg_eps0": eps, "sol_eps0": eps}),
            "thesis_deg": thesis,
        }
        for eps, thesis in THESIS_THETA_MAX.items()
    ]


def _slopes(x: np.ndarray, theta: np.ndarray, i: np.ndarray) -> np.ndarray:
    """Least-squares slopes of θ_max on each column of x (rows i), per 0.01 of the column."""
    a = np.column_stack([np.ones(len(i)), x[i]])
    return np.linalg.lstsq(a, theta[i], rcond=None)[0][1:] * 0.01


def tendon_cohort(cohorts: Mapping[str, Sequence[Any]], reps: int = 2000) -> list[dict[str, Any]]:
    """Per cohort: the median θ_max (bootstrap interval over subjects), and the least-squares
    slope of θ_max on each tendon's ε0 (deg per 1% strain) with the other drawn parameters
    held in the regression, with a bootstrap interval over subjects."""
    rows = []
    for name, subs in cohorts.items():
        theta = np.array([s.theta_max_deg for s in subs])
        params = list(subs[0].drawn)
        x = np.array([[s.drawn[k] for k in params] for s in subs])
        ok = np.isfinite(theta)
        theta, x = theta[ok], x[ok]
        rng = _rng(name, "tendon")
        idx = rng.integers(0, len(theta), size=(reps, len(theta)))
        med = np.median(theta[idx], axis=1)

        full = _slopes(x, theta, np.arange(len(theta)))
        boot = np.array([_slopes(x, theta, i) for i in idx[:500]])
        row: dict[str, Any] = {
            "cohort": name,
            "subjects": int(ok.sum()),
            "median_theta_max_deg": float(np.median(theta)),
            "ci_low": float(np.percentile(med, 2.5)),
            "ci_high": float(np.percentile(med, 97.5)),
        }
        for eps in ("mg_eps0", "sol_eps0"):
            j = params.index(eps)
            lo, hi = np.percentile(boot[:, j], [2.5, 97.5])
            row[f"slope_{eps}_deg_per_pct"] = float(full[j])
            row[f"slope_{eps}_ci"] = f"[{lo:.2f}, {hi:.2f}]"
        rows.append(row)
    return rows


# --- tables and plots --------------------------------------------------------------------------


def cohort_table(results: dict[tuple[str, str], Result]) -> list[dict[str, Any]]:
    """Per cohort and controller: fall rate, subjects that fall, sway and score."""
    rows = []
    for (cohort, name), res in results.items():
        fall = interval(res, "fall")
        anyf = any_fall_interval(res)
        sway = interval(res, "rms_sway_deg")
        score = interval(res, "return", 1.0 / EPISODE_STEPS)
        rows.append(
            {
                "cohort": cohort,
                "controller": name,
                "runs": res.runs,
                "subjects": len(res.subjects),
                "episodes": int(res.values["fall"].size),
                **{f"fall_rate{s}": v for s, v in zip(("", "_lo", "_hi"), fall, strict=True)},
                **{
                    f"subjects_falling{s}": v for s, v in zip(("", "_lo", "_hi"), anyf, strict=True)
                },
                **{f"rms_sway_deg{s}": v for s, v in zip(("", "_lo", "_hi"), sway, strict=True)},
                **{f"score{s}": v for s, v in zip(("", "_lo", "_hi"), score, strict=True)},
            }
        )
    return rows


def write_csv(path: Path, rows: list[dict[str, Any]]) -> None:
    """Rows as CSV, floats to 6 significant digits (:func:`baselines.study.write_csv`)."""
    study_write_csv(path, rows, float_format=lambda v: f"{v:.6g}")


#: Display units of the drawn parameters: (label, scale from SI).
_UNITS = {
    "mass": ("mass (kg)", 1.0),
    "stature": ("stature (m)", 1.0),
    "mg_lm0": ("MG l_m0 (mm)", 1e3),
    "mg_alpha0": ("MG α0 (°)", 180 / math.pi),
    "mg_fm0": ("MG f_m0 (N)", 1.0),
    "mg_lt0": ("MG l_t0 (mm)", 1e3),
    "sol_lm0": ("SOL l_m0 (mm)", 1e3),
    "sol_alpha0": ("SOL α0 (°)", 180 / math.pi),
    "sol_fm0": ("SOL f_m0 (N)", 1.0),
    "mg_eps0": ("MG ε0 (%)", 100.0),
    "sol_eps0": ("SOL ε0 (%)", 100.0),
}


def quantile_bins(v: np.ndarray, bins: int) -> list[np.ndarray]:
    """Masks of ``v``'s finite values in ``bins`` quantile bins (the empty ones left out)."""
    ok = np.isfinite(v)
    edges = np.quantile(v[ok], np.linspace(0, 1, bins + 1))
    which = np.clip(np.searchsorted(edges, v, side="right") - 1, 0, bins - 1)
    masks = [ok & (which == b) for b in range(bins)]
    return [m for m in masks if m.any()]


def plot_sensitivity(
    path: Path,
    results: dict[tuple[str, str], Result],
    subjects: Sequence[Any],
    cohort: str,
    bins: int = 5,
) -> None:
    """Fall probability against each drawn parameter (quantile bins of the cohort), one line per
    controller, with Wilson intervals."""
    import matplotlib.pyplot as plt

    from baselines.evaluate import wilson_interval

    names = list(subjects[0].drawn)
    cols = 4
    rows = -(-(len(names) + 1) // cols)
    fig, axes = plt.subplots(rows, cols, figsize=(3.2 * cols, 2.5 * rows), sharey=True)
    axes = axes.ravel()
    for ax, name in zip(axes, names, strict=False):
        label, scale = _UNITS.get(name, (name, 1.0))
        v = np.array([s.drawn[name] for s in subjects]) * scale
        masks = quantile_bins(v, bins)
        centre = [float(np.median(v[m])) for m in masks]
        for i, ctrl in enumerate(CONTROLLERS):
            res = results.get((cohort, ctrl))
            if res is None:
                continue
            f = res.values["fall"]  # (runs, subjects, episodes)
            p, lo, hi = [], [], []
            for m in masks:
                sel = f[:, m, :]
                k, n = float(sel.sum()), int(sel.size)
                p.append(k / n)
                w = wilson_interval(k, n)
                lo.append(k / n - w[0])
                hi.append(w[1] - k / n)
            ax.errorbar(
                centre,
                p,
                yerr=[lo, hi],
                marker="o",
                ms=3,
                capsize=2,
                lw=1,
                label=ctrl,
                color=f"C{i}",
            )
        ax.set_xlabel(label)
        ax.grid(alpha=0.3)
    for ax in axes[::cols]:
        ax.set_ylabel("fall probability")
    handles, labels = axes[0].get_legend_handles_labels()
    for ax in axes[len(names) :]:
        ax.axis("off")
    axes[len(names)].legend(handles, labels, loc="center", fontsize=9)
    fig.suptitle(
        f"Falls against each subject parameter ({cohort} cohort, quintile bins, Wilson 95%)"
    )
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def plot_tendon(
    path: Path, cohorts: Mapping[str, Sequence[Any]], results: dict[tuple[str, str], Result]
) -> None:
    """θ_max against ε0 across the cohorts, beside §5.1.4's two points and the default subject's
    curve; and the fall probability against θ_max per controller."""
    import matplotlib.pyplot as plt

    fig, (a, b) = plt.subplots(1, 2, figsize=(11, 4))
    for i, (name, subs) in enumerate(cohorts.items()):
        eps = np.array([(s.drawn["mg_eps0"] + s.drawn["sol_eps0"]) / 2 for s in subs]) * 100
        a.scatter(
            eps,
            [s.theta_max_deg for s in subs],
            s=8,
            alpha=0.6,
            color=f"C{i}",
            label=f"{name} cohort",
        )
    grid = np.linspace(0.02, 0.09, 15)
    a.plot(
        grid * 100,
        [theta_max_deg({"mg_eps0": e, "sol_eps0": e}) for e in grid],
        "k-",
        lw=1.5,
        label="default subject, both ε0",
    )
    a.plot(
        [e * 100 for e in THESIS_THETA_MAX],
        list(THESIS_THETA_MAX.values()),
        "r*",
        ms=12,
        label="thesis §5.1.4",
    )
    a.set_xlabel("mean tendon strain at f_m0, ε0 (%)")
    a.set_ylabel("θ_max at a_MG = a_SOL = 1 (°)")
    a.legend(fontsize=8)
    a.grid(alpha=0.3)
    subs = [s for c in cohorts.values() for s in c]
    theta = np.array([s.theta_max_deg for s in subs])
    masks = quantile_bins(theta, 6)
    for i, ctrl in enumerate(CONTROLLERS):
        falls = [
            results[(c, ctrl)].values["fall"].mean(axis=(0, 2))
            for c in cohorts
            if (c, ctrl) in results
        ]
        if not falls:
            continue
        f = np.concatenate(falls)
        b.plot(
            [np.median(theta[m]) for m in masks],
            [f[m].mean() for m in masks],
            "o-",
            ms=3,
            color=f"C{i}",
            label=ctrl,
        )
    b.set_xlabel("θ_max (°), sextile bins of both cohorts")
    b.set_ylabel("fall probability")
    b.legend(fontsize=8)
    b.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


# --- the report --------------------------------------------------------------------------------


def _job_seconds(plan: Plan, root: Path) -> str:
    names = {"train": "training", "evaluate": "evaluation"}
    seconds = job_seconds(plan, root)  # type: ignore[arg-type]  # any plan with jobs
    return ", ".join(f"{names[kind]} {n} jobs {t:,.0f} s" for kind, (n, t) in seconds.items())


def write_report(plan: Plan, root: Path, wall_s: float) -> str:
    """Write the tables (CSV), plots (PNG) and ``results.md`` under ``root``; returns the
    Markdown."""
    import matplotlib

    matplotlib.use("Agg")
    results = read_results(plan, root)
    cohorts = {c: subjects_of(c, plan.subjects) for c in plan.cohorts}
    table = cohort_table(results)
    write_csv(root / "cohort_table.csv", table)
    sens = [
        row
        for c in plan.cohorts
        for name in CONTROLLERS
        for row in sensitivity(results[(c, name)], cohorts[c])
    ]
    write_csv(root / "sensitivity.csv", sens)
    claim, tendon = tendon_claim(), tendon_cohort(cohorts)
    write_csv(root / "tendon.csv", tendon)
    first = plan.cohorts[0]
    plot_sensitivity(root / "sensitivity.png", results, cohorts[first], first)
    plot_tendon(root / "tendon.png", cohorts, results)
    lines = [_summary_line(plan, root, cohorts, wall_s), ""]
    lines += _falls_table(table)
    lines += _gap_table(plan, results)
    lines += _sensitivity_table(sens, first)
    lines += _tendon_tables(claim, tendon)
    md = "\n".join(lines) + "\n"
    (root / "results.md").write_text(md)
    write_episodes(root / "episodes.csv", plan, root)
    return md


def write_episodes(path: Path, plan: Plan, root: Path) -> None:
    """Every evaluation's episodes in one CSV: ``cohort, controller, train_seed`` and the job's
    ``episodes.csv`` columns (subject, seed, :data:`EPISODE_METRICS`): the data behind every
    table of the report."""
    with open(path, "w", newline="") as out:
        w = csv.writer(out, lineterminator="\n")
        w.writerow(["cohort", "controller", "train_seed", "subject", "seed", *EPISODE_METRICS])
        for job in plan.eval_jobs():
            _, cohort, name, *seed = job.key
            train_seed = seed[0].removeprefix("seed") if seed else ""
            with open(root / job.path / "episodes.csv", newline="") as fh:
                for r in csv.DictReader(fh):
                    row = [r["subject"], r["seed"], *(r[k] for k in EPISODE_METRICS)]
                    w.writerow([cohort, name, train_seed, *row])


def _summary_line(
    plan: Plan, root: Path, cohorts: Mapping[str, Sequence[Any]], wall_s: float
) -> str:
    """The report's opening paragraph: the protocol, the intervals and the time taken."""
    k = len(plan.train_seeds)
    return (
        f"QuietStanding, {plan.episode_steps}-step episodes; {plan.episodes} episodes per subject "
        f"of each cohort ({', '.join(f'{c}: {len(v)} subjects' for c, v in cohorts.items())}) "
        f"and {plan.nominal_episodes} on the nominal subject, on the same seeds for every "
        f"controller (episode seeds from {plan.first_seed}); agents: {k} training seeds of "
        f"{plan.timesteps:,} steps. Intervals: 95% percentile intervals of the crossed two-way "
        "bootstrap over training seeds × subjects (swaygym.benchmark.stats, "
        f"{stats.N_RESAMPLES:,} resamples; one run for a model-based controller: the bootstrap "
        "over subjects); comparisons on one cohort are paired on its subjects. This invocation's "
        "wall time "
        f"{wall_s:.0f} s; job time (one CPU each): {_job_seconds(plan, root)}."
    )


def _falls_table(table: list[dict[str, Any]]) -> list[str]:
    """Falls and sway of every controller on every cohort (:func:`cohort_table`'s rows)."""
    lines = [
        "### Falls and sway across the cohorts",
        "",
        "| cohort | controller | runs | fall rate | subjects falling | RMS sway, standing (°) "
        "| score |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in table:

        def c3(key: str, fmt: str = "{:.3f}", r: dict[str, Any] = r) -> str:
            return cell(r[key], r[f"{key}_lo"], r[f"{key}_hi"], fmt)

        lines.append(
            f"| {r['cohort']} | {r['controller']} | {r['runs']} | {c3('fall_rate')} | "
            f"{c3('subjects_falling', '{:.2f}')} | {c3('rms_sway_deg')} | {c3('score')} |"
        )
    return lines


def _gap_table(plan: Plan, results: dict[tuple[str, str], Result]) -> list[str]:
    """PPO's degradation against LQR's, and the share of the gap domain randomisation closes."""
    lines = ["", "### Degradation and the domain-randomisation gap", ""]
    lines += ["| cohort | quantity | value |", "|---|---|---|"]
    for c in plan.cohorts:
        ppo, lqr = results[(c, "ppo")], results[(c, "lqr_nominal")]
        ppo0, lqr0 = results[(NOMINAL, "ppo")], results[(NOMINAL, "lqr_nominal")]
        d = difference(ppo, lqr, ppo0, lqr0)
        lines.append(
            f"| {c} | degradation of nominal PPO minus nominal LQR (fall rate on the cohort less "
            f"on the nominal subject) | {cell(*d)} |"
        )
        gap = gap_closed(ppo, results[(c, "ppo_dr")], results[(c, "lqr_oracle")])
        lines.append(
            f"| {c} | share of the PPO-to-oracle fall-rate gap closed by domain randomisation | "
            f"{cell(*gap, '{:.2f}')} |"
        )
        dr = difference(results[(c, "ppo_dr")], results[(c, "lqr_oracle")])
        lines.append(f"| {c} | fall rate of PPO-DR minus the LQR oracle | {cell(*dr)} |")
    pairs = [(a, b) for i, a in enumerate(plan.cohorts) for b in plan.cohorts[i + 1 :]]
    for a, b in pairs:
        for name in CONTROLLERS:
            d = cohort_difference(results[(b, name)], results[(a, name)])
            lines.append(
                f"| {b} − {a} | fall rate of {name} on {b} minus on {a} (independent cohorts) "
                f"| {cell(*d)} |"
            )
    return lines


def _sensitivity_table(sens: list[dict[str, Any]], first: str) -> list[str]:
    """The three parameters whose coefficient most predicts a fall, per controller."""
    lines = ["", f"### What makes a subject fall ({first} cohort)", ""]
    lines += [
        "Logistic regression of each episode's fall on the standardised drawn parameters "
        "(coefficient per standard deviation of the cohort; 95% bootstrap over subjects); the "
        "three largest |coefficients| per controller:",
        "",
        "| controller | 1st | 2nd | 3rd |",
        "|---|---|---|---|",
    ]
    for name in CONTROLLERS:
        rows = [r for r in sens if r["cohort"] == first and r["controller"] == name]
        top = sorted(rows, key=lambda r: -abs(r["coef"]))[:3]
        cells = [
            f"{r['parameter']} {r['coef']:+.2f} [{r['ci_low']:+.2f}, {r['ci_high']:+.2f}]"
            for r in top
        ]
        lines.append(f"| {name} | " + " | ".join(cells) + " |")
    return lines


def _tendon_tables(claim: list[dict[str, Any]], tendon: list[dict[str, Any]]) -> list[str]:
    """The thesis's tendon claim (§5.1.4) against this model, and across the cohorts."""
    lines = ["", "### The tendon claim (§5.1.4)", ""]
    lines += ["| ε0 (both tendons) | θ_max, this model (°) | thesis (°) |", "|---|---|---|"]
    lines += [f"| {r['eps0']} | {r['theta_max_deg']:.2f} | {r['thesis_deg']:.2f} |" for r in claim]
    lines += [
        "",
        "| cohort | subjects | median θ_max (°) | dθ_max/dε0_MG (° per 1%) | dθ_max/dε0_SOL "
        "(° per 1%) |",
        "|---|---|---|---|---|",
    ]
    for r in tendon:
        lines.append(
            f"| {r['cohort']} | {r['subjects']} | "
            f"{cell(r['median_theta_max_deg'], r['ci_low'], r['ci_high'], '{:.2f}')} | "
            f"{r['slope_mg_eps0_deg_per_pct']:.2f} {r['slope_mg_eps0_ci']} | "
            f"{r['slope_sol_eps0_deg_per_pct']:.2f} {r['slope_sol_eps0_ci']} |"
        )
    return lines


# --- the command -------------------------------------------------------------------------------


def run(
    plan: Plan,
    out: str | Path,
    *,
    sources: Sequence[Path] = (),
    address: str | None = None,
    num_cpus: int | None = None,
    progress: bool = True,
) -> None:
    """Train and evaluate ``plan`` under ``out``, resuming finished jobs."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    reuse(plan.train_jobs(), out, sources)
    kw: dict[str, Any] = {"address": address, "num_cpus": num_cpus, "progress": progress}
    run_jobs(plan.train_jobs(), out, desc="train", **kw)
    run_jobs(plan.eval_jobs(), out, desc="evaluate", **kw)


def _args(argv: list[str] | None) -> tuple[argparse.Namespace, Plan]:
    from swaygym.cohort import COHORTS as SHIPPED

    p = argparse.ArgumentParser(
        prog="python -m baselines.cohort", description=__doc__.split("\n")[0]
    )
    p.add_argument(
        "--quick",
        action="store_true",
        help="CI smoke run: 8 subjects, 2 episodes, 2 tiny training seeds",
    )
    p.add_argument("--train-seeds", type=int, default=None, help="K per agent (default 5)")
    p.add_argument("--timesteps", type=int, default=None, help="PPO training steps (default 1e6)")
    p.add_argument("--subjects", type=int, default=None, help="first N subjects of each cohort")
    p.add_argument("--episodes", type=int, default=None, help="episodes per subject (default 5)")
    p.add_argument("--cohorts", default=None, help=f"comma-separated of {list(SHIPPED)}")
    p.add_argument("--out", default="runs/cohort", help="directory (default runs/cohort)")
    p.add_argument(
        "--reuse",
        nargs="*",
        default=list(REUSE),
        help="directories whose finished training runs are copied in "
        f"(default {' '.join(REUSE)}; none: --reuse)",
    )
    p.add_argument("--address", default=None, help="Ray cluster address (default: local Ray)")
    p.add_argument("--cpus", type=int, default=None, help="CPUs of a local Ray (default: all)")
    p.add_argument(
        "--dev-seeds",
        action="store_true",
        help="episode seeds 0, 1, ... (development) instead of the protocol's from 10000",
    )
    p.add_argument("--no-progress", action="store_true", help="no progress bars")
    a = p.parse_args(argv)
    cohorts = tuple(c.strip() for c in (a.cohorts or ",".join(COHORTS)).split(",") if c.strip())
    bad = [c for c in cohorts if c not in SHIPPED]
    if bad or not cohorts:
        p.error(f"--cohorts {a.cohorts!r}: {bad} not among {list(SHIPPED)}")
    k = a.train_seeds if a.train_seeds is not None else (2 if a.quick else 5)
    if k < 2:
        p.error(f"--train-seeds {k} must be at least 2 (claims across seeds need several)")
    steps = (
        a.timesteps
        if a.timesteps is not None
        else (QUICK_TIMESTEPS if a.quick else DEFAULT_TIMESTEPS["ppo"])
    )
    if steps < 1:
        p.error(f"--timesteps {steps} must be at least 1")
    subjects = a.subjects if a.subjects is not None else (8 if a.quick else None)
    if subjects is not None and not 2 <= subjects <= 200:
        p.error(f"--subjects {subjects} must be between 2 and 200")
    episodes = a.episodes if a.episodes is not None else (2 if a.quick else 5)
    if episodes < 1:
        p.error(f"--episodes {episodes} must be at least 1")
    if a.cpus is not None and a.cpus < 1:
        p.error(f"--cpus {a.cpus} must be at least 1")
    plan = Plan(
        train_seeds=tuple(range(k)),
        timesteps=int(steps),
        cohorts=cohorts,
        subjects=subjects,
        episodes=int(episodes),
        nominal_episodes=4 if a.quick else 100,
        first_seed=0 if a.dev_seeds else protocol.TEST_SEED_START,
    )
    return a, plan


def main(argv: list[str] | None = None) -> int:
    args, plan = _args(argv)
    start = time.perf_counter()
    out = Path(args.out)
    try:
        run(
            plan,
            out,
            sources=args.reuse,
            address=args.address,
            num_cpus=args.cpus,
            progress=not args.no_progress,
        )
    except JobsFailed as error:  # the other jobs ran; a rerun runs only the failed ones
        print(error, file=sys.stderr)
        return 1
    md = write_report(plan, out, time.perf_counter() - start)
    print(md)
    print(f"wrote {out}/ in {time.perf_counter() - start:.0f} s", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
