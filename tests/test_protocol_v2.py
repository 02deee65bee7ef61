"""Protocol v2 (swaygym.benchmark.protocol, suite, references): its seed sets, its settings, the
gap closed against scipy's bootstrap, the static bound against a brute-force search, and the
cohort settings' subjects against the shipped cohort file."""

import numpy as np
import pytest
from scipy import stats as sps
from swaygym import Model, cohort, options
from swaygym.benchmark import protocol, stats, suite


def test_the_reference_v2_test_v1_test_and_development_seeds_are_disjoint():
    sets = {
        "reference v2": set(protocol.REFERENCE_SEEDS_V2),
        "test v2": set(protocol.TEST_SEEDS_V2),
        "test v1": set(protocol.TEST_SEEDS),
        "development": set(protocol.DEVELOPMENT_SEEDS),
        "expert development": set(protocol.EXPERT_DEVELOPMENT_SEEDS),
    }
    names = list(sets)
    for i, a in enumerate(names):
        for b in names[i + 1 :]:
            assert not sets[a] & sets[b], f"{a} and {b} share seeds"
    assert len(sets["reference v2"]) >= 1000
    assert protocol.N_EXPERT_REFERENCE_EPISODES_V2 >= 200
    # v1 is untouched: its version, seeds and reference file
    assert (protocol.VERSION, protocol.TEST_SEEDS[0], len(protocol.TEST_SEEDS)) == (
        "v1",
        10000,
        100,
    )
    assert protocol.REFERENCES_FILE == "benchmark_v1_references.csv"


def test_the_suite_has_every_task_on_every_observation_and_on_the_cohort():
    names = [s.name for s in protocol.SETTINGS_V2]
    assert len(names) == len(set(names)) == 12
    for task in ("QuietStanding", "ForwardSway", "PushRecovery-v1"):
        for tag in ("0ms", "58ms", "sensory", "cohort"):
            assert f"{task}/{tag}" in names
    push = protocol.setting("PushRecovery-v1/58ms")
    assert push.env_kwargs == {"recoverable_starts": True} and push.delay == 0.058
    assert protocol.setting("QuietStanding/sensory").lqr_delay == 0.0
    with pytest.raises(ValueError, match="'Nope' is not one of"):
        protocol.setting("Nope")


def test_gap_closed_agrees_with_scipys_paired_bootstrap():
    rng = np.random.default_rng(1)
    e = 200
    hard = rng.normal(0.0, 0.02, e)  # a shared start difficulty: the pairing matters
    lqr = 1.0 + hard + rng.normal(0, 0.002, e)
    expert = lqr + 0.01 + rng.normal(0, 0.002, e)
    agent = lqr + 0.004 + rng.normal(0, 0.003, e)
    got = stats.gap_closed(agent[None], lqr[None], expert[None])

    def share(a, lo, hi, axis=-1):
        return (a.mean(axis) - lo.mean(axis)) / (hi.mean(axis) - lo.mean(axis))

    ref = sps.bootstrap(
        (agent, lqr, expert), share, paired=True, vectorized=True, n_resamples=10_000,
        method="percentile", random_state=0,
    )  # fmt: skip
    assert got.point == pytest.approx(share(agent, lqr, expert), rel=1e-12)
    assert got.low == pytest.approx(ref.confidence_interval.low, abs=0.02)
    assert got.high == pytest.approx(ref.confidence_interval.high, abs=0.02)


def _reward(theta: float, theta_ref: float, a: np.ndarray) -> float:
    """The per-step reward of the task table (src/env/task.rs), written out here."""
    w = options.REWARD_WEIGHTS
    d = (theta - theta_ref) / np.deg2rad(2.0)
    return w["upright"] - w["sway"] * (1 - np.exp(-d * d)) - w["effort"] * float(np.mean(a**2))


def test_the_static_bound_is_the_best_still_posture_of_a_dense_search():
    model = Model("MG+SOL")
    theta_ref = float(model.equilibrium(0.13).state[0])  # QuietStanding's target (Table B.1)
    best = -np.inf
    for a_mg in np.linspace(0.0, 0.4, 81):
        for a_sol in np.linspace(0.0, 0.4, 81):
            try:
                eq = model.equilibrium_activations(a_mg, a_sol)
            except ValueError:
                continue
            best = max(best, _reward(float(eq.state[0]), theta_ref, np.array([a_mg, a_sol])))
    bound = suite.static_bound("QuietStanding")
    assert bound >= best - 1e-9
    assert bound - best < 2e-4


def test_a_cohort_setting_runs_episode_i_on_subject_i_of_the_shipped_cohort():
    subjects = cohort.load("test")
    s = protocol.setting("QuietStanding/cohort")
    seen = []

    class Spy:
        symmetric = True

        def bind(self, envs):
            seen.append(envs.unwrapped.batch.reference_state())

        def predict(self, obs, deterministic=True):
            return np.zeros((obs.shape[0], 2), np.float32), None

    suite.evaluate_setting(Spy(), s, range(3), progress=False)
    want = np.array([subjects[i].reference_state for i in range(3)])
    np.testing.assert_allclose(seen[0], want, atol=1e-9)
    # ForwardSway's target lean cannot be held by every subject: its setting runs those that can
    fs = suite.subjects_of(protocol.setting("ForwardSway/cohort"), range(400))
    assert fs is not None and 0 < len({repr(sorted(p.items())) for p in fs}) < len(subjects)
