"""The multi-seed study and its scheduler: seeds from keys, the crossed statistics and the test
seeds. What it survives (lost workers and nodes, a killed driver, failed jobs, damaged files, and
a two-node cluster against a local Ray) is tests/test_study_faults.py."""

from __future__ import annotations

import numpy as np
import pytest

ray = pytest.importorskip("ray")
pytest.importorskip("rliable")

from swaygym.benchmark import protocol  # noqa: E402

from baselines import study  # noqa: E402
from baselines.schedule import Job, job_seed, run_jobs  # noqa: E402

#: A small plan: PPO on QuietStanding, two training seeds, a few hundred steps, four episodes.
SMALL = study.Plan(
    tasks=("QuietStanding",),
    arms=(("ppo", 0.0),),
    train_seeds=(0, 1),
    timesteps={"ppo": 256, "sac": 256},
    eval_seeds=(0, 1, 2, 3),
    episode_steps=200,
)


def test_job_seed_depends_on_the_key_alone():
    a = job_seed("ppo", "QuietStanding", "0ms", "0")
    assert a == job_seed("ppo", "QuietStanding", "0ms", "0")
    others = {
        job_seed("ppo", "QuietStanding", "0ms", "1"),
        job_seed("sac", "QuietStanding", "0ms", "0"),
        job_seed("ppo", "ForwardSway", "0ms", "0"),
        job_seed("ppo", "QuietStanding", "58ms", "0"),
    }
    assert a not in others and len(others) == 4
    assert 0 <= a < 2**31
    # The plan seeds each run from its key, not from its position in the plan.
    seeds = {j.key: j.kwargs["seed"] for j in SMALL.train_jobs()}
    reordered = study.Plan(**{**SMALL.__dict__, "train_seeds": (1, 0)})
    assert {j.key: j.kwargs["seed"] for j in reordered.train_jobs()} == seeds


def test_duplicate_job_keys_are_refused(tmp_path):
    job = Job(key=("a",), fn=study.train_job)
    with pytest.raises(ValueError, match="same key"):
        run_jobs([job, job], tmp_path)


def test_intervals_lie_inside_the_metric_ranges():
    """Score ∈ [−0.7, 1] (a step pays ≤ 1 and costs ≤ 0.7), fall rate ∈ [0, 1], and every
    interval holds its point, on bimodal made-up runs."""
    rng = np.random.default_rng(0)

    def run(controller, seed, falls):
        ret = np.where(falls, rng.uniform(-100, 200, 20), rng.uniform(950, 1000, 20))
        ep = {"return": ret, "fall": falls, "rms_sway_deg": np.where(falls, np.nan, 0.1)}
        ep["effort"] = rng.uniform(0, 0.1, 20)
        return study.Run("QuietStanding", 0.0, controller, seed, ep, None)

    runs = [run("ppo", k, rng.random(20) < 0.5) for k in range(5)]
    runs.append(run("lqr", None, np.zeros(20, bool)))
    # The normalised score's range is the score's mapped by (s − s_open) / (s_LQR − s_open).
    nlo, nhi = (float(protocol.normalise(v, "QuietStanding")) for v in (-0.7, 1.0))
    ranges = {
        "score": (-0.7, 1.0),
        "fall_rate": (0, 1),
        "normalised": (nlo, nhi),
        "vs_lqr": (nlo - nhi, nhi - nlo),
        "fall_vs_lqr": (-1, 1),
        "p_above_lqr": (0, 1),
    }
    metrics = set()
    for row in study.per_task(runs):
        lo, hi = ranges.get(row["metric"], (0.0, np.inf))
        assert lo <= row["ci_low"] <= row["mean"] <= row["ci_high"] <= hi, row
        metrics.add(row["metric"])
    assert set(ranges) <= metrics
    for row in study.aggregate(runs, ["QuietStanding"]):
        assert nlo <= row["ci_low"] <= row["point"] <= row["ci_high"] <= nhi, row
    for row in study.probability_of_improvement(runs, ["QuietStanding"]):
        assert 0.0 <= row["ci_low"] <= row["point"] <= row["ci_high"] <= 1.0, row


def _crossed_runs(falls_on: int = 3, n_runs: int = 5, n_eval: int = 20) -> list:
    """Five PPO runs that all fall on the same evaluation seed (and only there) and an LQR run
    that never falls; a standing episode returns 990 and a fall 100 (per-episode values that
    share the evaluation-seed effect exactly, the study's crossed design)."""
    falls = np.zeros(n_eval, bool)
    falls[falls_on] = True

    def run(controller, seed, f):
        ep = {"return": np.where(f, 100.0, 990.0), "fall": f.copy()}
        ep["rms_sway_deg"] = np.where(f, np.nan, 0.1)
        ep["effort"] = np.full(n_eval, 0.05)
        return study.Run("QuietStanding", 0.0, controller, seed, ep, None)

    runs = [run("ppo", k, falls) for k in range(n_runs)]
    runs.append(run("lqr", None, np.zeros(n_eval, bool)))
    return runs


def _metric(rows, arm, metric):
    (row,) = [r for r in rows if r["arm"] == arm and r["metric"] == metric]
    return row


def test_fall_interval_is_the_crossed_one_not_the_per_seed_bootstrap():
    """Every run falls on evaluation seed 3 of 20. A bootstrap over the five run means sees five
    equal rates and gives [0.05, 0.05]; the crossed bootstrap redraws the evaluation seeds too,
    so its resampled rate is K/20 with K ~ Binomial(20, 1/20) copies of seed 3, whatever runs
    are drawn: the 2.5% and 97.5% quantiles are K = 0 and K = 3 (P(K ≤ 2) = 0.925 < 0.975 <
    P(K ≤ 3) = 0.984), the interval [0, 0.15]."""
    from scipy import stats as sps

    k = sps.binom(20, 1 / 20)
    assert k.ppf(0.025) == 0 and k.ppf(0.975) == 3
    rows = study.per_task(_crossed_runs())
    fall = _metric(rows, "ppo", "fall_rate")
    assert (fall["mean"], fall["ci_low"], fall["ci_high"]) == pytest.approx((0.05, 0.0, 0.15))
    assert fall["n"] == 5
    # LQR (one deterministic run) gets the evaluation-seed bootstrap: it never falls.
    lqr = _metric(rows, "lqr", "fall_rate")
    assert (lqr["mean"], lqr["ci_low"], lqr["ci_high"]) == (0.0, 0.0, 0.0)


def test_differences_with_lqr_are_paired_on_the_evaluation_seeds():
    """PPO falls on seed 3 where LQR stands. Paired on the seeds, each resample's difference is
    −(K/20)·Δ with Δ LQR's normalised standing score minus a fall's and K ~ Binomial(20, 1/20)
    as above, so the interval is [−0.15 Δ, 0]; the fall-rate difference is [0.0, 0.15]."""
    runs = _crossed_runs()
    rows = study.per_task(runs)
    stand, fall = (float(protocol.normalise(v / 1000, "QuietStanding")) for v in (990.0, 100.0))
    delta = stand - fall
    diff = _metric(rows, "ppo", "vs_lqr")
    assert diff["mean"] == pytest.approx(-0.05 * delta)
    assert (diff["ci_low"], diff["ci_high"]) == pytest.approx((-0.15 * delta, 0.0))
    falls = _metric(rows, "ppo", "fall_vs_lqr")
    assert (falls["mean"], falls["ci_low"], falls["ci_high"]) == pytest.approx((0.05, 0.0, 0.15))
    # With LQR a little better on every seed (995 against 990), every PPO run is below LQR in
    # every resample: P(PPO > LQR) = 0 with the interval [0, 0].
    runs[-1].episodes["return"] = np.full(20, 995.0)
    p = _metric(study.per_task(runs), "ppo", "p_above_lqr")
    assert (p["mean"], p["ci_low"], p["ci_high"]) == (0.0, 0.0, 0.0)
    # Identical episodes: the paired difference is exactly 0 with a zero-width interval, which
    # an unpaired comparison of two 20-seed samples would not give.
    same = _crossed_runs(n_runs=1)
    same[0].episodes = same[1].episodes
    d = _metric(study.per_task(same), "ppo", "vs_lqr")
    assert (d["mean"], d["ci_low"], d["ci_high"]) == (0.0, 0.0, 0.0)


def test_the_study_evaluates_on_the_test_seeds_by_default():
    from baselines.study import _args

    _, plan = _args([])
    assert plan.eval_seeds == protocol.TEST_SEEDS and len(plan.eval_seeds) >= 100
    _, dev = _args(["--dev-seeds", "--eval-seeds", "20"])
    assert dev.eval_seeds == tuple(range(20))
    assert not set(dev.eval_seeds) & set(protocol.TEST_SEEDS)


def test_the_sensing_plan_covers_every_observation_setting():
    """Issue 21's plan (``--sensing``): PPO, RecurrentPPO and the stacked PPO on the state at 0
    and 58 ms and on the sensory channels, with the model-based arms each setting can run; the
    state's jobs keep the keywords of the published study, so its stored models are reused."""
    from baselines.multiseed import DEFAULT_PLAN
    from baselines.study import _args

    _, plan = _args(["--sensing"])
    train = {j.key: j.kwargs for j in plan.train_jobs()}
    assert len(train) == 3 * 3 * 3 * 5
    sensory = train[("models", "PushRecovery", "sensory", "rppo", "seed4")]
    assert sensory["observation"] == "sensory" and sensory["obs_delay"] == 0.0
    published = {j.key: j.kwargs for j in DEFAULT_PLAN.train_jobs()}
    for key, kwargs in published.items():
        if key in train:
            assert train[key] == kwargs  # the same job: reused, not retrained
    seeds = {train[("models", "QuietStanding", tag, "ppo", "seed0")]["seed"] for tag in
             ("0ms", "58ms", "sensory")}  # fmt: skip
    assert len(seeds) == 3
    evals = {j.key: j.kwargs for j in plan.eval_jobs()}
    for tag in ("58ms", "sensory"):
        for name in ("lqr_comp", "lqg"):
            assert evals[("eval", "ForwardSway", tag, name)]["controller"] == name
    assert evals[("eval", "ForwardSway", "sensory", "lqg")]["observation"] == "sensory"
    assert ("eval", "ForwardSway", "sensory", "lqr") not in evals  # LQR needs the activations
    assert ("eval", "ForwardSway", "0ms", "lqg") not in evals
    with pytest.raises(SystemExit):
        _args(["--obs-delay", "0.058,vision"])


def test_sensory_runs_are_scored_against_the_undelayed_state():
    """Open loop 0 and LQR on the whole undelayed state 1: the protocol's 0 ms references."""
    from baselines.multiseed import _lqr_of, _normalised

    returns = np.array([400.0, 900.0])
    got = _normalised({"return": returns}, "PushRecovery", "sensory")
    want = protocol.normalise(returns / protocol.EPISODE_STEPS, "PushRecovery", 0.0)
    np.testing.assert_array_equal(got, want)
    assert _lqr_of("ppo@sensory") == "lqr" and _lqr_of("ppo@58ms") == "lqr@58ms"


def test_a_kept_rollout_on_the_senses_is_the_evaluated_episode(tmp_path):
    """The rollout kept for the plots observes what the evaluation observed: its returns are
    the protocol's per-episode scores (score = return / T)."""
    from baselines.multiseed import evaluate_job, load_rollout, read_episodes

    seeds, steps = [10000, 10001], 200
    evaluate_job(
        tmp_path,
        lambda n: None,
        task="QuietStanding",
        controller="lqg",
        obs_delay=0.0,
        seeds=seeds,
        episode_steps=steps,
        keep_rollout=True,
        observation="sensory",
    )
    episodes = read_episodes(tmp_path / "episodes.csv")
    ro = load_rollout(tmp_path / "rollout.npz")
    assert ro.obs.shape[-1] == 10  # the sensory channels, not the six states
    returns = np.nansum(np.asarray(ro.reward), axis=-1) / steps
    np.testing.assert_allclose(returns, episodes["score"], rtol=1e-12)


def test_observation_costs_are_paired_score_and_fall_differences():
    """Runs built so that every difference is known: PPO at 58 ms returns 100 less than PPO on
    every seed (score −0.1), the stacked PPO at 58 ms gets 60 of it back (+0.06 against PPO at
    58 ms) and returns 30 less than itself at 0 ms (−0.03), and the LQG at 58 ms falls where LQR
    does not on one seed in four (+0.25)."""
    from baselines.multiseed import Run, observation_costs

    rng = np.random.default_rng(3)
    base = rng.uniform(500.0, 900.0, size=4)

    def run(name, delay, seed, returns, falls=(0, 0, 0, 0)):
        episodes = {"return": np.asarray(returns, float), "fall": np.asarray(falls, bool)}
        episodes |= {k: np.zeros(4) for k in ("rms_sway_deg", "effort")}
        return Run("QuietStanding", delay, name, seed, episodes, None, eval_seeds=(0, 1, 2, 3))

    runs = [run("ppo", 0.0, k, base) for k in range(2)]
    runs += [run("ppo", 0.058, k, base - 100.0) for k in range(2)]
    runs += [run("ppo_stack", 0.058, k, base - 40.0) for k in range(2)]
    runs += [run("ppo_stack", 0.0, k, base - 10.0) for k in range(2)]
    runs += [run("lqr", 0.0, None, base), run("lqr", 0.058, None, base)]
    runs += [run("lqg", 0.058, None, base, falls=(0, 1, 0, 0))]
    rows = {(r["arm"], r["against"], r["metric"]): r for r in observation_costs(runs)}
    for key, want in {
        ("ppo@58ms", "ppo", "score"): -0.1,
        ("ppo_stack@58ms", "ppo", "score"): -0.04,
        ("ppo_stack@58ms", "ppo@58ms", "score"): 0.06,
        ("ppo_stack@58ms", "ppo_stack", "score"): -0.03,
        ("ppo_stack", "ppo", "score"): -0.01,
        ("lqg@58ms", "lqr@58ms", "fall_rate"): 0.25,
        ("lqg@58ms", "lqr", "score"): 0.0,
    }.items():
        r = rows[key]
        assert r["mean"] == pytest.approx(want, abs=1e-12)
        assert r["ci_low"] <= want + 1e-12 and r["ci_high"] >= want - 1e-12
    assert rows[("ppo_stack@58ms", "ppo@58ms", "score")]["kind"] == "answer"
    assert rows[("ppo@58ms", "ppo", "score")]["kind"] == "cost"
    assert rows[("ppo_stack@58ms", "ppo_stack", "score")]["kind"] == "own_cost"
    assert not any(r[1] == "lqg" for r in rows)  # the LQG's own cost is its cost: LQR at 0 ms
    assert ("lqr", "lqr", "score") not in rows  # no setting, nothing to compare


def test_a_tracker_call_is_asked_again_while_the_actor_is_unavailable(monkeypatch):
    """Ray's ActorUnavailableError (a ping timed out on a loaded machine) ended a study's
    driver; the tracker's calls are now tried again, with waits, before it is raised."""
    ray = pytest.importorskip("ray")
    from ray.exceptions import ActorDiedError, ActorUnavailableError

    from baselines import schedule

    waits = []
    monkeypatch.setattr(schedule.time, "sleep", waits.append)
    monkeypatch.setattr(ray, "get", lambda ref: ref())
    calls = []

    def flaky():
        calls.append(1)
        if len(calls) < 3:
            raise ActorUnavailableError("ping timeout", None)
        return "snapshot"

    assert schedule._ask(lambda: flaky) == "snapshot"
    assert len(calls) == 3 and waits == [1.0, 2.0]

    def unavailable():
        raise ActorUnavailableError("ping timeout", None)

    with pytest.raises(ActorUnavailableError):
        schedule._ask(lambda: unavailable, tries=4)
    assert waits[2:] == [1.0, 2.0, 4.0]

    def died():
        raise ActorDiedError()

    with pytest.raises(ActorDiedError):
        schedule._ask(lambda: died)
    assert len(waits) == 5  # a dead actor is not waited for


def test_the_tables_name_the_releases_that_made_them():
    # The releases the imported modules report themselves (torch's without its local build tag).
    import gymnasium
    import torch

    from baselines.multiseed import markdown, software_text

    text = software_text()
    for name, version in (
        ("torch", torch.__version__.split("+")[0]),
        ("gymnasium", gymnasium.__version__),
        ("numpy", np.__version__),
    ):
        assert f"{name} {version}" in text
    tables = {k: [] for k in ("aggregate", "per_task", "improvement", "observation_costs")}
    tables |= {k: [] for k in ("intermittency", "intermittency_runs", "intermittency_sensitivity")}
    assert f"Software (the driver's): {text}." in markdown(SMALL, tables, 1.0)


def test_reuse_copies_finished_runs_with_the_same_settings_only(tmp_path):
    import json

    from baselines.schedule import DONE, finished, reuse, spec

    src, root = tmp_path / "published", tmp_path / "run"
    same, other = SMALL.train_jobs()[:2]
    for job, kwargs in ((same, dict(same.kwargs)), (other, {**other.kwargs, "timesteps": 1})):
        (src / job.path).mkdir(parents=True)
        (src / job.path / "model.zip").write_bytes(b"weights")
        stored = {
            "result": {"seed": job.kwargs["seed"]},
            "spec": {**spec(src, job), "kwargs": kwargs},
        }
        (src / job.path / DONE).write_text(json.dumps(stored))
    assert reuse(SMALL.train_jobs(), root, [tmp_path / "absent", src]) == 1
    assert (root / same.path / "model.zip").read_bytes() == b"weights"
    assert finished(root, same) == {"seed": same.kwargs["seed"]}  # verified as any stored run
    assert not (root / other.path).exists()  # other settings: trained again, not copied
    assert reuse(SMALL.train_jobs(), root, [src]) == 0  # already there


def test_the_published_models_are_reused_by_the_sensing_study(tmp_path):
    """Every model under docs/study and docs/sensing that the sensing plan trains has the plan's
    settings, so ``--reuse docs/study docs/sensing`` trains none of them again."""
    from pathlib import Path

    from baselines.schedule import reuse

    docs = Path(__file__).resolve().parents[1] / "docs"
    _, plan = study._args(["--sensing"])
    published = [
        j for j in plan.train_jobs() if any((docs / d / j.path / "done.json").exists()
                                            for d in ("study", "sensing"))
    ]  # fmt: skip
    assert len(published) >= 90  # PPO at 0 and 58 ms, on the senses, the memory agents' arms
    assert reuse(published, tmp_path, [docs / "study", docs / "sensing"]) == len(published)
