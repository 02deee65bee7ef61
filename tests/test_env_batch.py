"""The Rust batch ``swaygym._core.Batch`` against its documentation (docs/environments.md,
src/task.rs).

Every expected value comes from the documentation's formulas and constants, from a second,
independently configured batch (seed, thread count, batch size, batches of one), or from
``swaygym.Model`` (the model core, which has its own tests against the thesis).
"""

import math
from pathlib import Path

import numpy as np
import pytest
import swaygym
from conftest_env import (
    ACT_DIM,
    FALL_MAX,
    FALL_MIN,
    OBS_DIM,
    TASKS,
    assert_recordings_equal,
    effort_reward,
    record,
    rows,
    sway_reward,
)
from scipy import stats
from swaygym._core import Batch

#: Model variant and reference (and start) MG/SOL activation of each task (docs/environments.md).
VARIANT = {
    "QuietStanding": "MG+SOL",
    "QuietStandingSoleus": "SOL",
    "ForwardSway": "MG+SOL",
    "PushRecovery": "MG+SOL",
}
REFERENCE_ACTIVATION = {
    "QuietStanding": 0.13,
    "QuietStandingSoleus": 0.23,
    "ForwardSway": 0.52,
    "PushRecovery": 0.13,
}
START_ACTIVATION = {**REFERENCE_ACTIVATION, "ForwardSway": 0.13}
#: docs/environments.md's approximate reference angles (deg).
REFERENCE_THETA_DEG = {
    "QuietStanding": 1.98,
    "QuietStandingSoleus": 2.0,
    "ForwardSway": 6.97,
    "PushRecovery": 1.98,
}
#: Bounds per observation component kind (docs/environments.md).
BOUNDS = {"theta": (-0.5, 0.5), "omega": (-10, 10), "l": (0, 0.25), "a": (0, 1)}


def expected_bounds(task):
    m = ACT_DIM[task]
    kinds = ["theta", "omega"] + ["l"] * m + ["a"] * m
    if task == "ForwardSway":
        kinds.append("theta")
    return np.array([BOUNDS[k] for k in kinds], dtype=np.float32).T


def actions_for(task, steps, n, seed, scale=1.0):
    rng = np.random.default_rng(seed)
    return scale * rng.uniform(0.0, 1.0, size=(steps, n, ACT_DIM[task]))


def state_of(batch, i):
    """Env i's (float64) state from ``render_state``, in observation order."""
    s = batch.render_state(i)
    return np.array([s["theta"], s["omega"], *s["l"], *s["a"]])


# --- spaces and starting states -----------------------------------------------------------------


@pytest.mark.parametrize("task", TASKS)
def test_dimensions_and_bounds_are_the_documented_ones(task):
    b = Batch(task, 3, num_threads=1)
    assert (b.obs_dim, b.act_dim, b.num_envs) == (OBS_DIM[task], ACT_DIM[task], 3)
    lo, hi = expected_bounds(task)
    np.testing.assert_array_equal(b.obs_low, lo)
    np.testing.assert_array_equal(b.obs_high, hi)
    np.testing.assert_array_equal(b.act_low, np.zeros(ACT_DIM[task]))
    np.testing.assert_array_equal(b.act_high, np.ones(ACT_DIM[task]))
    sym = Batch(task, 3, num_threads=1, symmetric=True)
    np.testing.assert_array_equal(sym.act_low, -np.ones(ACT_DIM[task]))
    obs, _ = b.reset(seed=0)
    assert obs.shape == (3, OBS_DIM[task]) and obs.dtype == np.float32


@pytest.mark.parametrize("task", TASKS)
def test_reference_is_the_model_equilibrium_at_the_task_activation(task):
    eq = swaygym.Model(VARIANT[task]).equilibrium(REFERENCE_ACTIVATION[task])
    b = Batch(task, 2, num_threads=1)
    _, info = b.reset(seed=0)
    p = b.params(1)
    np.testing.assert_allclose(p["reference_state"], eq.state, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(p["reference_excitation"], eq.excitation, rtol=1e-12)
    np.testing.assert_allclose(info["theta_ref"], eq.state[0], rtol=1e-12)
    assert math.degrees(eq.state[0]) == pytest.approx(REFERENCE_THETA_DEG[task], abs=0.01)


@pytest.mark.parametrize("task", ["QuietStanding", "QuietStandingSoleus", "ForwardSway"])
def test_quiet_start_is_the_start_equilibrium_with_a_gaussian_lean(task):
    """Quiet tasks start at the (start) equilibrium with theta + N(0, 0.2 deg)."""
    n = 4000
    start = swaygym.Model(VARIANT[task]).equilibrium(START_ACTIVATION[task]).state
    b = Batch(task, n, num_threads=2)
    obs, info = b.reset(seed=11)
    states = np.array([state_of(b, i) for i in range(n)])
    np.testing.assert_allclose(states[:, 1:], np.broadcast_to(start[1:], (n, len(start) - 1)))
    lean = np.degrees(states[:, 0] - start[0])
    assert abs(lean.mean()) < 5 * 0.2 / math.sqrt(n)
    assert lean.std() == pytest.approx(0.2, rel=0.06)
    assert stats.kstest(lean / 0.2, "norm").pvalue > 1e-4
    np.testing.assert_array_equal(obs[:, : len(start)], states.astype(np.float32))
    if task == "ForwardSway":
        target = swaygym.Model("MG+SOL").equilibrium(0.52).state[0]
        np.testing.assert_allclose(obs[:, 6], np.float32(target))
        np.testing.assert_allclose(info["theta_ref"], target, rtol=1e-12)


def test_push_recovery_start_is_uniform_lean_and_velocity():
    """Lean theta ~ U(theta_ref, 5.9 deg), omega ~ U(-0.05, 0.25) rad/s, muscles at reference."""
    n = 4000
    ref = swaygym.Model("MG+SOL").equilibrium(0.13).state
    b = Batch("PushRecovery", n, num_threads=2)
    b.reset(seed=5)
    states = np.array([state_of(b, i) for i in range(n)])
    lo, hi = ref[0], math.radians(5.9)
    assert np.all((states[:, 0] >= lo) & (states[:, 0] <= hi))
    assert stats.kstest(states[:, 0], stats.uniform(lo, hi - lo).cdf).pvalue > 1e-4
    assert np.all((states[:, 1] >= -0.05) & (states[:, 1] <= 0.25))
    assert stats.kstest(states[:, 1], stats.uniform(-0.05, 0.3).cdf).pvalue > 1e-4
    np.testing.assert_allclose(states[:, 2:], np.broadcast_to(ref[2:], (n, 4)))


# --- determinism ---------------------------------------------------------------------------------

STEPS = 300


def falling_actions(task, n, seed):
    """Random excitations; PushRecovery's are weak (below 0.2), so its envs fall forward."""
    return actions_for(task, STEPS, n, seed, scale=0.2 if task == "PushRecovery" else 1.0)


@pytest.mark.parametrize("lanes", [False, True], ids=["scalar", "lanes"])
@pytest.mark.parametrize("autoreset", ["next_step", "same_step"])
@pytest.mark.parametrize("task", TASKS)
def test_thread_count_batch_size_and_slot_do_not_change_results(task, autoreset, lanes):
    """Env i depends only on seed + i: bit-identical whatever the threads or the batch size, on
    the scalar step and on the SIMD lanes (``lanes=True``, four envs to a group)."""
    kw = {"max_steps": 60, "autoreset": autoreset, "lanes": lanes}
    acts = falling_actions(task, 64, seed=3)
    ref = record(Batch(task, 64, num_threads=2, **kw), acts, seed=100)
    terms = np.array([s["term"] for s in ref[1:]])
    truncs = np.array([s["trunc"] for s in ref[1:]])
    assert (terms | truncs).sum() >= 2 * 64  # episodes end, on average twice per env
    if task == "PushRecovery":
        assert terms.sum() >= 64 and truncs.sum() >= 64  # both ways
    assert_recordings_equal(record(Batch(task, 64, num_threads=1, **kw), acts, 100), ref)
    assert_recordings_equal(record(Batch(task, 64, num_threads=3, **kw), acts, 100), ref)
    assert_recordings_equal(
        record(Batch(task, 8, num_threads=2, **kw), acts[:, :8], 100), rows(ref, slice(0, 8))
    )
    for i in (0, 37):
        single = record(Batch(task, 1, num_threads=1, **kw), acts[:, i : i + 1], 100 + i)
        assert_recordings_equal(single, rows(ref, slice(i, i + 1)))


@pytest.mark.parametrize("task", TASKS)
def test_different_seeds_give_different_trajectories(task):
    acts = falling_actions(task, 16, seed=4)[:50]
    a = record(Batch(task, 16, num_threads=1), acts, seed=0)
    b = record(Batch(task, 16, num_threads=1), acts, seed=1000)
    c = record(Batch(task, 16, num_threads=1), acts, seed=0)
    assert_recordings_equal(a, c)
    for t in (0, 50):
        # Every env differs: the initial lean or the disturbance is drawn from another stream.
        assert np.all(np.any(a[t]["obs"] != b[t]["obs"], axis=1)), t
    assert np.all(a[50]["info.disturbance"] != b[50]["info.disturbance"])


def test_reset_without_seed_continues_the_streams():
    acts = actions_for("QuietStanding", 20, 4, seed=1)
    b = Batch("QuietStanding", 4, num_threads=1)
    first = record(b, acts, seed=7)
    second = [b.reset()[0]]
    c = Batch("QuietStanding", 4, num_threads=1)
    record(c, acts, seed=7)
    np.testing.assert_array_equal(c.reset()[0], second[0])  # same continuation
    assert np.all(np.any(second[0] != first[0]["obs"], axis=1))  # a new episode, new draws


def test_unseeded_batches_differ():
    """Seed None on the first reset draws from the OS: two fresh batches start differently."""
    a, _ = Batch("QuietStanding", 8, num_threads=1).reset()
    b, _ = Batch("QuietStanding", 8, num_threads=1).reset()
    assert np.any(a != b)


def test_reset_envs_reseeds_only_masked_envs_from_seed_plus_index():
    task = "PushRecovery"
    b = Batch(task, 6, num_threads=1)
    twin = Batch(task, 6, num_threads=1)
    acts = actions_for(task, 10, 6, seed=2)
    record(b, acts, seed=3)
    ref = record(twin, acts, seed=3)
    mask = np.array([True, False, True, False, False, True])
    obs, info = b.reset_envs(mask, seed=50)
    for i in np.flatnonzero(mask):
        single_obs, _ = Batch(task, 1, num_threads=1).reset(seed=50 + int(i))
        np.testing.assert_array_equal(obs[i], single_obs[0])
        assert info["episode_step"][i] == 0
    np.testing.assert_array_equal(obs[~mask], ref[-1]["obs"][~mask])
    np.testing.assert_array_equal(info["episode_step"][~mask], 10)
    # The envs that were not reset go on exactly as the twin's.
    out = b.step(acts[0])
    twin_out = twin.step(acts[0])
    np.testing.assert_array_equal(out[0][~mask], twin_out[0][~mask])
    np.testing.assert_array_equal(out[1][~mask], twin_out[1][~mask])


# --- autoreset against batches of one reset by hand ----------------------------------------------


def manual_singles(task, n, seed, kw):
    singles = [Batch(task, 1, num_threads=1, autoreset="disabled", **kw) for _ in range(n)]
    first = [s.reset(seed=seed + i) for i, s in enumerate(singles)]
    return singles, first


@pytest.mark.parametrize("task", ["PushRecovery", "QuietStandingSoleus"])
def test_next_step_autoreset_equals_manual_reset_on_the_following_step(task):
    n, kw = 6, {"max_steps": 45}
    acts = falling_actions(task, n, seed=8)
    vec = Batch(task, n, num_threads=2, autoreset="next_step", **kw)
    obs, _ = vec.reset(seed=20)
    singles, first = manual_singles(task, n, 20, kw)
    np.testing.assert_array_equal(obs, np.concatenate([f[0] for f in first]))
    done = np.zeros(n, dtype=bool)
    resets = 0
    for a in acts:
        obs, rew, term, trunc, info = vec.step(a)
        for i, s in enumerate(singles):
            if done[i]:  # the step after the end: reset, reward 0, action ignored
                o, inf = s.reset()
                r, te, tr = 0.0, False, False
                resets += 1
            else:
                o, r, te, tr, inf = s.step(a[i : i + 1])
                r, te, tr = r[0], te[0], tr[0]
            np.testing.assert_array_equal(obs[i], o[0])
            assert (rew[i], term[i], trunc[i]) == (r, te, tr)
            for key, value in inf.items():
                np.testing.assert_array_equal(info[key][i], value[0], err_msg=key)
        done = term | trunc
    assert resets >= 2 * n


@pytest.mark.parametrize("task", ["PushRecovery", "ForwardSway"])
def test_same_step_autoreset_returns_final_obs_and_the_reset_obs(task):
    n, kw = 6, {"max_steps": 45}
    acts = falling_actions(task, n, seed=9)
    vec = Batch(task, n, num_threads=2, autoreset="same_step", **kw)
    vec.reset(seed=30)
    singles, _ = manual_singles(task, n, 30, kw)
    ends = 0
    for a in acts:
        obs, rew, term, trunc, info = vec.step(a)
        for i, s in enumerate(singles):
            o, r, te, tr, inf = s.step(a[i : i + 1])
            assert (rew[i], term[i], trunc[i]) == (r[0], te[0], tr[0])
            assert info["_final_obs"][i] == (te[0] or tr[0])
            assert info["_final_info"][i] == (te[0] or tr[0])
            if te[0] or tr[0]:
                ends += 1
                np.testing.assert_array_equal(info["final_obs"][i], o[0])
                for key, value in inf.items():
                    np.testing.assert_array_equal(info["final_info"][key][i], value[0], key)
                o, inf = s.reset()
            np.testing.assert_array_equal(obs[i], o[0])
            for key, value in inf.items():
                np.testing.assert_array_equal(info[key][i], value[0], err_msg=key)
    assert ends >= 2 * n


@pytest.mark.parametrize("max_steps", [1, 7])
def test_truncation_after_max_steps(max_steps):
    b = Batch("QuietStanding", 3, num_threads=1, max_steps=max_steps, autoreset="next_step")
    b.reset(seed=0)
    a = np.full((3, 2), 0.15)
    for k in range(1, 3 * (max_steps + 1)):
        _, rew, term, trunc, info = b.step(a)
        step_in_episode = k % (max_steps + 1)  # next-step autoreset spends one step resetting
        assert not term.any()
        np.testing.assert_array_equal(info["episode_step"], step_in_episode)
        np.testing.assert_array_equal(trunc, step_in_episode == max_steps)
        if step_in_episode == 0:
            np.testing.assert_array_equal(rew, 0.0)


# --- observation options -------------------------------------------------------------------------


def gentle_actions(steps, seed):
    """Excitations around the QuietStanding reference (0.13, 0.17): the body does not fall."""
    rng = np.random.default_rng(seed)
    return 0.15 + rng.uniform(-0.05, 0.05, size=(steps, 1, 2))


def states_and_obs(batch, acts, seed):
    obs0, _ = batch.reset(seed=seed)
    states, obs, rewards = [state_of(batch, 0)], [obs0[0]], []
    for a in acts:
        o, r, term, trunc, _ = batch.step(a)
        states.append(state_of(batch, 0))
        obs.append(o[0])
        rewards.append(r[0])
        assert not (term[0] or trunc[0])
    return np.array(states), np.array(obs), np.array(rewards)


def test_integer_obs_delay_shows_the_state_five_steps_earlier():
    acts = gentle_actions(60, seed=12)
    x, o_plain, r_plain = states_and_obs(Batch("QuietStanding", 1, num_threads=1), acts, 4)
    _, o_del, r_del = states_and_obs(
        Batch("QuietStanding", 1, num_threads=1, obs_delay=0.05), acts, 4
    )
    np.testing.assert_array_equal(o_plain, x.astype(np.float32))
    np.testing.assert_allclose(o_del[5:], o_plain[:-5], rtol=1e-6, atol=1e-9)
    np.testing.assert_array_equal(o_del[:5], np.broadcast_to(o_plain[0], (5, 6)))
    np.testing.assert_array_equal(r_del, r_plain)  # the delay only touches the observation


def test_fractional_obs_delay_interpolates_linearly_between_control_samples():
    """58 ms = 5.8 steps: obs_k = 0.8 x_{k-6} + 0.2 x_{k-5}, with x_j = x_0 for j < 0."""
    acts = gentle_actions(60, seed=13)
    x, _, _ = states_and_obs(Batch("QuietStanding", 1, num_threads=1), acts, 6)
    _, o_del, _ = states_and_obs(Batch("QuietStanding", 1, num_threads=1, obs_delay=0.058), acts, 6)
    padded = np.concatenate([np.repeat(x[:1], 6, axis=0), x])  # padded[k + 6] = x_k
    k = np.arange(len(x))
    expected = 0.8 * padded[k] + 0.2 * padded[k + 1]
    np.testing.assert_allclose(o_del, expected, rtol=2e-6, atol=1e-8)


def test_obs_noise_has_the_requested_std_per_component():
    n = 4000
    sigma = np.array([1e-3, 1e-2, 1e-4, 2e-4, 1e-3, 3e-3])
    clean, _ = Batch("QuietStanding", n, num_threads=2).reset(seed=1)
    noisy, _ = Batch("QuietStanding", n, num_threads=2, obs_noise=sigma).reset(seed=1)
    z = (noisy.astype(np.float64) - clean) / sigma
    assert np.all(np.abs(z.mean(axis=0)) < 5 / math.sqrt(n))
    np.testing.assert_allclose(z.std(axis=0), 1.0, rtol=0.06)
    scalar, _ = Batch("QuietStanding", n, num_threads=2, obs_noise=1e-3).reset(seed=1)
    assert (scalar.astype(np.float64) - clean).std(axis=0) == pytest.approx(
        np.full(6, 1e-3), rel=0.06
    )


def test_obs_noise_is_clipped_into_the_bounds():
    b = Batch("QuietStanding", 200, num_threads=1, obs_noise=5.0)
    obs, _ = b.reset(seed=0)
    lo, hi = expected_bounds("QuietStanding")
    assert np.all((obs >= lo) & (obs <= hi))
    assert np.any(obs == lo) and np.any(obs == hi)  # noise this large hits both bounds


def test_obs_noise_does_not_change_the_dynamics():
    acts = actions_for("QuietStanding", 50, 4, seed=14)
    clean = Batch("QuietStanding", 4, num_threads=1)
    noisy = Batch("QuietStanding", 4, num_threads=1, obs_noise=1e-3)
    rc, rn = record(clean, acts, seed=2), record(noisy, acts, seed=2)
    for t in range(1, len(rc)):
        np.testing.assert_array_equal(rn[t]["rew"], rc[t]["rew"])
        np.testing.assert_array_equal(rn[t]["info.disturbance"], rc[t]["info.disturbance"])


# --- reward --------------------------------------------------------------------------------------


@pytest.mark.parametrize("symmetric", [False, True])
@pytest.mark.parametrize("task", TASKS)
def test_reward_terms_follow_the_documented_formulas(task, symmetric):
    n = 16
    rng = np.random.default_rng(15)
    lo = -1.0 if symmetric else 0.0
    b = Batch(task, n, num_threads=1, symmetric=symmetric, autoreset="next_step", max_steps=80)
    b.reset(seed=40)
    prev_done = np.zeros(n, dtype=bool)
    falls = 0
    for _ in range(200):
        # Mostly inside the action box, some outside it (clipped), PushRecovery weak so it falls.
        a = rng.uniform(lo - 0.3, 1.3, size=(n, ACT_DIM[task]))
        if task == "PushRecovery":
            a = np.minimum(a, lo + 0.2)
        obs, rew, term, trunc, info = b.step(a)
        thetas = np.array([b.render_state(i)["theta"] for i in range(n)])
        stepped = ~prev_done
        u = np.clip((a + 1) / 2 if symmetric else a, 0.0, 1.0)
        np.testing.assert_allclose(info["excitation"][stepped], u[stepped], rtol=1e-15)
        np.testing.assert_allclose(
            rew, info["reward_upright"] + info["reward_sway"] + info["reward_effort"], atol=1e-12
        )
        fallen = (thetas < FALL_MIN) | (thetas > FALL_MAX)
        np.testing.assert_array_equal(term[stepped], fallen[stepped])
        np.testing.assert_array_equal(info["reward_upright"][stepped], 1.0 - fallen[stepped])
        np.testing.assert_allclose(
            info["reward_sway"][stepped],
            sway_reward(obs[stepped, 0], info["theta_ref"][stepped]),
            rtol=1e-6,
            atol=1e-8,
        )
        np.testing.assert_allclose(
            info["reward_effort"][stepped], effort_reward(u[stepped]), rtol=1e-12
        )
        # The reset step of next-step autoreset pays nothing.
        np.testing.assert_array_equal(rew[prev_done], 0.0)
        falls += int(term.sum())
        prev_done = term | trunc
    if task == "PushRecovery":
        assert falls >= n


# --- domain randomisation ------------------------------------------------------------------------


def survey_ranges():
    """Min and max of each parameter over swaygym/data/anatomical_survey.csv ("min;max" cells)."""
    text = (Path(swaygym.__file__).parent / "data" / "anatomical_survey.csv").read_text()
    lines = [line for line in text.splitlines() if line.strip() and not line.startswith("#")]
    header = lines[0].split(",")
    values = {}
    for line in lines[1:]:
        cells = dict(zip(header, line.split(","), strict=True))
        muscle = cells["muscle"].lower()
        for column, name, scale in [
            ("lm0_m", "lm0", 1.0),
            ("alpha0_deg", "alpha0", math.pi / 180),
            ("fm0_n", "fm0", 1.0),
            ("lt0_m", "lt0", 1.0),
        ]:
            for v in filter(None, cells[column].split(";")):
                values.setdefault(f"{muscle}_{name}", []).append(float(v) * scale)
    return {k: (min(v), max(v)) for k, v in values.items()}


def test_default_ranges_are_the_survey_zajac_and_robinovitch_ranges():
    ranges = Batch.default_ranges()
    survey = survey_ranges()
    # The SOL's tendon slack length is solved for each subject (§4.3.1.5), so it is not sampled.
    del survey["sol_lt0"]
    expected = {
        **survey,
        "mg_eps0": (0.02, 0.09),
        "sol_eps0": (0.02, 0.09),
        "mass": (54.0, 106.0),
        "stature": (1.51, 1.97),
    }
    assert ranges.keys() == expected.keys()
    for name, (lo, hi) in expected.items():
        assert ranges[name] == pytest.approx((lo, hi), rel=1e-12), name


PARAM_ONLY = ("obs_delay", "disturbance_std", "reference_state", "reference_excitation")


@pytest.mark.parametrize("task", TASKS)
def test_randomised_subjects_are_distinct_in_range_and_at_equilibrium(task):
    n = 48
    ranges = Batch.default_ranges()
    b = Batch(task, n, num_threads=2, randomize=True)
    b.reset(seed=21)
    params = [b.params(i) for i in range(n)]
    names = [k for k in ranges if k in params[0]]
    if task == "QuietStandingSoleus":
        assert not any(k.startswith("mg_") for k in params[0])
    assert {"mass", "stature", "sol_lm0"} <= set(names)
    for name in names:
        values = np.array([p[name] for p in params])
        lo, hi = ranges[name]
        assert np.all((values >= lo) & (values <= hi)), name
        assert len(set(values)) == n, name  # each env its own subject (no fallback to the base)
    for p in params:
        kw = {k: v for k, v in p.items() if k not in PARAM_ONLY}
        model = swaygym.Model(VARIANT[task], **kw)
        y, u = np.array(p["reference_state"]), np.array(p["reference_excitation"])
        np.testing.assert_allclose(model.derivatives(y, u), 0.0, atol=1e-9)
        assert y[2 + ACT_DIM[task]] == pytest.approx(REFERENCE_ACTIVATION[task], abs=1e-12)
        eq = model.equilibrium(REFERENCE_ACTIVATION[task])
        np.testing.assert_allclose(y, eq.state, rtol=1e-9, atol=1e-12)
    # The reward's reference follows the subject.
    _, _, _, _, info = b.step(np.full((n, ACT_DIM[task]), 0.2))
    np.testing.assert_array_equal(info["theta_ref"], [p["reference_state"][0] for p in params])


def test_randomisation_is_seeded_and_redrawn_at_each_reset():
    a = Batch("QuietStanding", 8, num_threads=1, randomize=True)
    b = Batch("QuietStanding", 8, num_threads=2, randomize=True)
    a.reset(seed=3)
    b.reset(seed=3)
    first = [a.params(i)["mass"] for i in range(8)]
    assert first == [b.params(i)["mass"] for i in range(8)]
    a.reset()
    assert all(a.params(i)["mass"] != first[i] for i in range(8))
    single = Batch("QuietStanding", 1, num_threads=1, randomize=True)
    single.reset(seed=3 + 5)
    assert single.params(0)["mass"] == first[5]


def test_custom_ranges_vary_only_their_parameters():
    base = Batch("QuietStanding", 1, num_threads=1)
    base.reset(seed=0)
    ref = base.params(0)
    ranges = {"mass": (60.0, 62.0), "obs_delay": (0.02, 0.04), "disturbance_std": (0.1, 0.2)}
    b = Batch("QuietStanding", 16, num_threads=1, randomize=ranges)
    b.reset(seed=0)
    for i in range(16):
        p = b.params(i)
        for name, (lo, hi) in ranges.items():
            assert lo <= p[name] <= hi, name
        for name in ("stature", "mg_lm0", "sol_fm0", "foot_angle", "sol_lt0"):
            assert p[name] == ref[name], name


# --- bad input -----------------------------------------------------------------------------------


def nan_action(b):
    a = np.full((4, 2), 0.2)
    a[2, 1] = np.nan
    return b.step(a)


def inf_action(b):
    a = np.full((4, 2), 0.2)
    a[3, 0] = -np.inf
    return b.step(a)


BAD_CALLS = {
    "nan action": (nan_action, r"env 2: action\[1\] = NaN"),
    "inf action": (inf_action, r"env 3: action\[0\] = -inf"),
    "too many muscles": (lambda b: b.step(np.zeros((4, 3))), r"shape \[4, 3\]"),
    "too few envs": (lambda b: b.step(np.zeros((3, 2))), r"shape \[3, 2\]"),
    "flat actions": (lambda b: b.step(np.zeros(8)), r"shape \[8\]"),
    "negative seed": (lambda b: b.reset(seed=-1), "seed = -1"),
    "float seed": (lambda b: b.reset(seed=1.5), "seed = 1.5"),
    "str seed": (lambda b: b.reset(seed="3"), "seed = 3"),
    "bool seed": (lambda b: b.reset(seed=True), "seed = True"),
    "huge seed": (lambda b: b.reset(seed=2**64), "seed = 18446744073709551616"),
    "unknown option param": (
        lambda b: b.reset(options={"params": {"foo": 1.0}}),
        'unknown parameter "foo"',
    ),
    "bad option param": (lambda b: b.reset(options={"params": {"mass": -1.0}}), "mass = -1"),
    "unsolvable option param": (
        lambda b: b.reset(options={"params": {"mg_lm0": 0.5}}),
        "foot-angle tuning",
    ),
    "mask length": (lambda b: b.reset_envs(np.ones(3)), "mask has length 3"),
    "mask seed": (lambda b: b.reset_envs(np.ones(4), seed=-2), "seed = -2"),
    "render index": (lambda b: b.render_state(4), "index = 4"),
    "params index": (lambda b: b.params(7), "index = 7"),
}


def twin_batches():
    kw = {"num_threads": 2, "max_steps": 30, "autoreset": "next_step"}
    return Batch("QuietStanding", 4, **kw), Batch("QuietStanding", 4, **kw)


def assert_twins_agree(b, twin, acts):
    for a in acts:
        out, ref = b.step(a), twin.step(a)
        for x, y in zip(out[:4], ref[:4], strict=True):
            np.testing.assert_array_equal(x, y)
        for key in ref[4]:
            np.testing.assert_array_equal(out[4][key], ref[4][key], err_msg=key)


@pytest.mark.parametrize("name", list(BAD_CALLS))
def test_bad_call_raises_value_error_and_leaves_the_batch_as_it_was(name):
    call, message = BAD_CALLS[name]
    b, twin = twin_batches()
    acts = actions_for("QuietStanding", 40, 4, seed=16)
    b.reset(seed=9)
    twin.reset(seed=9)
    assert_twins_agree(b, twin, acts[:10])
    with pytest.raises(ValueError, match=message):
        call(b)
    assert_twins_agree(b, twin, acts[10:])


def test_failed_seeded_reset_leaves_the_streams_alone():
    b, twin = twin_batches()
    acts = actions_for("QuietStanding", 20, 4, seed=17)
    b.reset(seed=9)
    twin.reset(seed=9)
    assert_twins_agree(b, twin, acts[:5])
    with pytest.raises(ValueError, match="foot-angle tuning"):
        b.reset(seed=99, options={"params": {"mg_lm0": 0.5}})
    assert_twins_agree(b, twin, acts[5:])


BAD_CONSTRUCTORS = {
    "task": ({"task": "Foo"}, 'task = "Foo"'),
    "num_envs 0": ({"num_envs": 0}, "num_envs = 0"),
    "num_envs negative": ({"num_envs": -3}, "num_envs = -3"),
    "num_threads": ({"num_threads": 0}, "num_threads = 0"),
    "unknown param": ({"params": {"foo": 1.0}}, 'unknown parameter "foo"'),
    "non-numeric param": ({"params": {"mass": "x"}}, r'params\["mass"\] = x'),
    "non-physical param": ({"params": {"mass": -1.0}}, "mass = -1"),
    "nan param": ({"params": {"stature": float("nan")}}, "stature = NaN"),
    "reversed range": ({"randomize": {"mass": (80.0, 60.0)}}, r"\(80, 60\)"),
    "nan range": ({"randomize": {"mass": (float("nan"), 60.0)}}, r"\(NaN, 60\)"),
    "non-physical range": ({"randomize": {"mass": (-5.0, 60.0)}}, "mass = -5"),
    "unknown range": ({"randomize": {"foo": (1.0, 2.0)}}, 'unknown parameter "foo"'),
    "scalar range": ({"randomize": {"mass": 5}}, r'randomize\["mass"\] = 5'),
    "range type": ({"randomize": "yes"}, "randomize = yes"),
    "negative delay range": ({"randomize": {"obs_delay": (-1.0, 0.1)}}, "-1 must be >= 0"),
    "negative noise": ({"obs_noise": -1.0}, "component -1"),
    "noise length": ({"obs_noise": [0.1, 0.2]}, "obs_noise has 2 components"),
    "nan noise": ({"obs_noise": float("nan")}, "component NaN"),
    "negative delay": ({"obs_delay": -0.1}, "obs_delay = -0.1"),
    "zero dt": ({"dt": 0.0}, "dt = 0"),
    "max_steps": ({"max_steps": 0}, "max_steps = 0"),
    "autoreset": ({"autoreset": "foo"}, 'autoreset = "foo"'),
    "negative disturbance": ({"disturbance_std": -1.0}, "disturbance_std = -1"),
}


@pytest.mark.parametrize("name", list(BAD_CONSTRUCTORS))
def test_bad_constructor_argument_raises_value_error_naming_it(name):
    overrides, message = BAD_CONSTRUCTORS[name]
    b, twin = twin_batches()
    b.reset(seed=9)
    twin.reset(seed=9)
    kw = {"task": "QuietStanding", "num_envs": 4, "num_threads": 1, **overrides}
    task, num_envs = kw.pop("task"), kw.pop("num_envs")
    with pytest.raises(ValueError, match=message):
        Batch(task, num_envs, **kw)
    # A batch built before the failure is untouched by it.
    assert_twins_agree(b, twin, actions_for("QuietStanding", 5, 4, seed=18))


def test_init_kwargs_rebuild_an_identical_batch():
    kw = {"num_threads": 2, "max_steps": 20, "obs_delay": 0.03, "randomize": {"mass": (60, 70)}}
    b = Batch("ForwardSway", 5, **kw)
    c = Batch(**b.init_kwargs)
    acts = actions_for("ForwardSway", 30, 5, seed=19)
    assert_recordings_equal(record(b, acts, 1), record(c, acts, 1))
