"""Virtual cohorts (swaygym.cohort) and the generalisation protocol (baselines.cohort)."""

from __future__ import annotations

import math
from importlib import resources

import gymnasium as gym
import numpy as np
import pytest
from swaygym import Model, cohort
from swaygym._core import Batch, task_facts
from swaygym.controllers import LQRController, SwitchingController

from baselines import cohort as protocol


@pytest.fixture(scope="module")
def shipped() -> dict[str, list[cohort.Subject]]:
    return {name: cohort.load(name) for name in cohort.COHORTS}


@pytest.mark.parametrize("name", list(cohort.COHORTS))
def test_the_cohort_file_regenerates_byte_for_byte(name):
    text = resources.files("swaygym").joinpath("data", cohort.filename(name)).read_text()
    assert cohort.to_csv(cohort.generate(name)) == text
    assert cohort.to_csv(cohort.from_csv(text)) == text


def test_cohorts_are_as_declared(shipped):
    for name, subjects in shipped.items():
        spec = cohort.COHORTS[name]
        assert len(subjects) == spec.size >= 200
        assert [s.id for s in subjects] == [f"{name}-{i:03d}" for i in range(spec.size)]
        box = cohort.ranges(name)
        for s in subjects:
            assert set(s.drawn) == set(box)
            for k, (lo, hi) in box.items():
                assert lo <= s.drawn[k] <= hi, (s.id, k)
        draws = [s.draw for s in subjects]
        assert draws == sorted(set(draws)), "draw indices increase"
    # the aged cohort's tendons: the upper part of Zajac's 2-9% (§5.1.4's 0.055 and up)
    for s in shipped["aged"]:
        assert 0.055 <= s.drawn["mg_eps0"] <= 0.09 and 0.055 <= s.drawn["sol_eps0"] <= 0.09
    assert min(s.drawn["mg_eps0"] for s in shipped["test"]) < 0.04
    defaults = Batch.default_ranges()
    assert cohort.ranges("test") == defaults


def test_every_subject_is_tuned_and_stands_at_its_own_equilibrium(shipped):
    """§4.3.1.5's tuning redone from the drawn parameters alone gives the stored φ and l_t0; the
    stored reference is an equilibrium of that subject's ODE (ẏ = 0) with the QuietStanding
    reference activation a_MG = 0.13."""
    a_ref = task_facts()[cohort.TASK]["reference_activation"]
    for subjects in shipped.values():
        for s in subjects:
            tuned = Model("MG+SOL", **s.drawn).params
            for k in cohort.TUNED:
                assert tuned[k] == pytest.approx(s.tuned[k], rel=1e-12), (s.id, k)
            model = Model("MG+SOL", **s.params)
            y = np.array(s.reference_state)
            ydot = model.derivatives(y, np.array(s.reference_excitation))
            assert np.max(np.abs(ydot)) < 1e-8, (s.id, ydot)
            assert y[4] == pytest.approx(a_ref, abs=1e-12)
            assert abs(y[1]) == 0.0


def test_the_env_runs_each_subject_at_the_file_reference(shipped):
    """A masked reset with a subject's params gives that env the subject and its reference;
    the other envs keep theirs."""
    subjects = shipped["test"][:3]
    envs = gym.make_vec(
        "swaygym/QuietStanding-v0",
        num_envs=4,
        vectorization_mode="vector_entry_point",
        autoreset_mode=gym.vector.AutoresetMode.DISABLED,
    )
    envs.reset(seed=0)
    default = envs.params(3)["reference_state"]
    for i, s in enumerate(subjects):
        mask = np.zeros(4, dtype=bool)
        mask[i] = True
        envs.reset(seed=0, options={"reset_mask": mask, "params": s.params})
    for i, s in enumerate(subjects):
        np.testing.assert_allclose(envs.params(i)["reference_state"], s.reference_state, atol=1e-12)
        assert envs.params(i)["mass"] == s.drawn["mass"]
    assert envs.params(3)["reference_state"] == default
    with pytest.raises(ValueError, match="mass"):
        envs.reset(options={"reset_mask": np.ones(4, dtype=bool), "params": {"mass": -1.0}})
    assert envs.params(0)["mass"] == subjects[0].drawn["mass"], "a refused reset changes nothing"
    with pytest.raises(ValueError, match="cannot be combined"):
        envs.reset(options={"reset_mask": np.ones(4, dtype=bool), "bogus": 1})
    envs.close()


def test_the_tendon_claim_of_section_5_1_4():
    """θ_max at full activation falls as the tendons grow compliant, near the thesis's 9.07° and
    6.17° (Table 5.2, §5.1.4) at ε0 = 0.033 and 0.055."""
    rows = protocol.tendon_claim()
    assert [r["thesis_deg"] for r in rows] == [9.07, 6.17]
    for r in rows:
        assert r["theta_max_deg"] == pytest.approx(r["thesis_deg"], abs=0.5)
    assert rows[1]["theta_max_deg"] < rows[0]["theta_max_deg"] - 2.0


def test_per_subject_feedback_is_each_subjects_controller(shipped):
    """The batched laws act on each env as the package's one-subject controllers would."""
    subjects = shipped["test"][:4]
    rng = np.random.default_rng(0)
    obs = np.array([s.reference_state for s in subjects]).repeat(2, axis=0)
    obs = obs + rng.normal(0, 1e-3, obs.shape)
    oracle = protocol.model_based("lqr_oracle", subjects, 2)
    switch = protocol.model_based("switching", subjects, 2)
    nominal_k = LQRController.for_task(cohort.TASK).k
    for j, s in enumerate(np.repeat(subjects, 2)):
        own = LQRController.for_task(cohort.TASK, symmetric=True, params=s.params)
        np.testing.assert_allclose(oracle.predict(obs)[0][j], own.predict(obs[j])[0], atol=1e-6)
        gated = SwitchingController(own.x_e, own.u_e, nominal_k, "ga_fit", symmetric=True)
        np.testing.assert_allclose(switch.predict(obs)[0][j], gated.predict(obs[j])[0], atol=1e-6)
    with pytest.raises(ValueError, match="controller"):
        protocol.model_based("pid", subjects, 1)


def _result(falls: np.ndarray, name: str = "x") -> protocol.Result:
    k, n, _ = falls.shape
    return protocol.Result("test", name, [f"s{i}" for i in range(n)], {"fall": falls})


def test_intervals_stay_in_range_and_hold_the_estimate():
    rng = np.random.default_rng(1)
    falls = (rng.random((3, 50, 5)) < 0.1).astype(float)
    mean, lo, hi = protocol.interval(_result(falls), "fall")
    assert mean == pytest.approx(falls.mean())
    assert 0.0 <= lo <= mean <= hi <= 1.0
    assert protocol.interval(_result(np.zeros((2, 10, 3))), "fall") == (0.0, 0.0, 0.0)
    m, lo, hi = protocol.any_fall_interval(_result(falls))
    assert m == pytest.approx((falls > 0).any(axis=2).mean())
    assert 0.0 <= lo <= m <= hi <= 1.0


def test_gap_closed_is_the_share_of_the_gap():
    n = 40
    ppo = _result(np.tile((np.arange(n) < 20).astype(float)[None, :, None], (2, 1, 4)))  # 0.5
    dr = _result(np.tile((np.arange(n) < 10).astype(float)[None, :, None], (2, 1, 4)))  # 0.25
    oracle = _result(np.zeros((1, n, 4)))
    mean, lo, hi = protocol.gap_closed(ppo, dr, oracle)
    assert mean == pytest.approx(0.5)
    assert lo <= mean <= hi
    d, lo, hi = protocol.difference(ppo, dr)
    assert d == pytest.approx(0.25) and lo <= d <= hi


def test_the_logistic_fit_recovers_known_coefficients():
    """Falls drawn from a known logistic model (independent of the fit) are explained by it."""
    rng = np.random.default_rng(2)
    z = rng.normal(size=(4000, 3))
    beta = np.array([-1.0, 1.5, 0.0, -0.8])
    p = 1.0 / (1.0 + np.exp(-(beta[0] + z @ beta[1:])))
    y = (rng.random(4000) < p).astype(float)
    fit = protocol.logistic_fit(z, y, ridge=0.0)
    np.testing.assert_allclose(fit, beta, atol=0.15)


@pytest.mark.parametrize(
    "argv, message",
    [
        (["--cohorts", "young"], "young"),
        (["--subjects", "1"], "--subjects 1"),
        (["--train-seeds", "1"], "--train-seeds 1"),
        (["--episodes", "0"], "--episodes 0"),
        (["--timesteps", "0"], "--timesteps 0"),
    ],
)
def test_bad_options_are_refused_by_name(argv, message, capsys):
    with pytest.raises(SystemExit):
        protocol._args(argv)
    assert message in capsys.readouterr().err


def test_the_nominal_ppo_runs_are_the_studys():
    """The protocol's nominal PPO training jobs are the multi-seed study's, key and settings, so
    that the study's models are reused rather than retrained."""
    from baselines.study import DEFAULT_PLAN

    study = {j.key: j.kwargs for j in DEFAULT_PLAN.train_jobs()}
    mine = [j for j in protocol.Plan(train_seeds=(0, 1, 2)).train_jobs() if j.key[3] == "ppo"]
    assert len(mine) == 3
    for j in mine:
        assert study[j.key] == j.kwargs
    dr = [j for j in protocol.Plan(train_seeds=(0, 1, 2)).train_jobs() if j.key[3] == "ppo_dr"]
    assert all(j.kwargs["randomize"] for j in dr)
    assert {j.kwargs["seed"] for j in dr}.isdisjoint({j.kwargs["seed"] for j in mine})


@pytest.mark.slow
def test_the_quick_protocol_runs_end_to_end(tmp_path):
    """A tiny plan trains, evaluates and reports: every table row, interval and plot."""
    plan = protocol.Plan(
        train_seeds=(0, 1), timesteps=2000, subjects=3, episodes=1, nominal_episodes=2
    )
    protocol.run(plan, tmp_path, progress=False, num_cpus=2)
    md = protocol.write_report(plan, tmp_path, 0.0)
    table = (tmp_path / "cohort_table.csv").read_text().splitlines()
    assert len(table) == 1 + 3 * len(protocol.CONTROLLERS)  # test, aged, nominal
    for name in ("sensitivity.png", "tendon.png", "sensitivity.csv", "tendon.csv"):
        assert (tmp_path / name).stat().st_size > 0
    assert "### The tendon claim" in md and "9.07" in md
    assert not math.isnan(float(table[1].split(",")[5]))


def test_cohort_intervals_are_the_crossed_bootstrap_over_seeds_and_subjects():
    """Every run falls in every episode of subject 0 of 20 and nowhere else. A bootstrap over
    the runs alone would give [0.05, 0.05]; the crossed bootstrap redraws the subjects too, so a
    resample's rate is K/20 with K ~ Binomial(20, 1/20) copies of subject 0: the interval is
    [0, 0.15] (K's 2.5% and 97.5% quantiles are 0 and 3)."""
    from scipy import stats as sps

    falls = np.zeros((5, 20, 3))
    falls[:, 0, :] = 1.0
    k = sps.binom(20, 1 / 20)
    want = (0.05, 0.0, 0.05 * k.ppf(0.975))
    assert protocol.interval(_result(falls), "fall") == pytest.approx(want)
    assert protocol.any_fall_interval(_result(falls)) == pytest.approx(want)
    # Two cohorts with the same falls: their difference is 0 and, drawn independently, its
    # interval is that of the difference of two independent K/20 (±0.15 at most, holding 0).
    d, lo, hi = protocol.cohort_difference(_result(falls), _result(falls))
    assert d == 0.0 and -0.15 <= lo < 0.0 < hi <= 0.15
    # Paired on the same subjects, the same falls differ by exactly 0.
    assert protocol.difference(_result(falls), _result(falls)) == (0.0, 0.0, 0.0)
