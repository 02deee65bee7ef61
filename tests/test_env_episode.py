"""What the batch reports about each episode instead of failing silently: why it ended
(``info["end_reason"]``), integrator steps that failed (``info["integrator_failures"]``), a subject
drawn in vain (``info["subject_fallback"]``), and randomised or fixed parameters that the
§4.3.1.5 tuning would otherwise overwrite.

Expected values come from the documentation (docs/environments.md, src/task.rs: the fall band, the
reward
formulas, the end-reason codes) and from the definitions (one integrator failure per held
integrator step, ⌈dt / max_step⌉ steps per control step).
"""

import math

import numpy as np
import pytest
from conftest_env import FALL_MAX, FALL_MIN, W_EFFORT, W_SWAY
from swaygym._core import END_REASONS, Batch

DEG = math.pi / 180
#: The end-reason codes as documented (src/task.rs, the envs' Episode End section).
RUNNING, FELL_BACKWARD, FELL_FORWARD, NON_FINITE, TIME_LIMIT = range(5)


def test_end_reason_names_are_the_documented_codes():
    assert END_REASONS == ("running", "fell_backward", "fell_forward", "non_finite", "time_limit")


def disabled(n=3, **kw):
    b = Batch("QuietStanding", n, num_threads=1, autoreset="disabled", **kw)
    b.reset(seed=0)
    return b


def nan_state(b, index, component=0):
    y = b.state()[index].copy()
    y[component] = np.nan
    b._set_state(index, y)


# --- a non-finite state ---------------------------------------------------------------------


def test_a_non_finite_state_ends_the_episode_with_a_finite_reward():
    b = disabled()
    nan_state(b, 1)
    u = b.reference_excitation()
    _, reward, terminated, truncated, info = b.step(u)
    assert np.all(np.isfinite(reward)), reward
    assert terminated.tolist() == [False, True, False]
    assert not truncated.any()
    assert info["end_reason"].tolist() == [RUNNING, NON_FINITE, RUNNING]
    # upright 0, the full sway penalty, the effort of the (finite) applied excitations
    effort = -W_EFFORT * np.mean(u[1] ** 2)
    assert info["reward_upright"][1] == 0.0
    assert info["reward_sway"][1] == -W_SWAY
    assert info["reward_effort"][1] == pytest.approx(effort, rel=1e-12)
    assert reward[1] == pytest.approx(-W_SWAY + effort, rel=1e-12)


@pytest.mark.parametrize("component", [1, 3, 5])
def test_any_non_finite_component_ends_the_episode(component):
    b = disabled()
    nan_state(b, 2, component)
    _, reward, terminated, _, info = b.step(b.reference_excitation())
    assert np.all(np.isfinite(reward))
    assert terminated.tolist() == [False, False, True]
    assert info["end_reason"][2] == NON_FINITE


def test_state_hook_checks_the_index_and_the_shape():
    b = disabled()
    with pytest.raises(ValueError, match="index = 3"):
        b._set_state(3, np.zeros(6))
    with pytest.raises(ValueError, match=r"state has shape \(4,\)"):
        b._set_state(0, np.zeros(4))


# --- real falls and the time limit --------------------------------------------------------


@pytest.mark.parametrize(
    ("u", "code", "inside"),
    [
        # No excitation: the calf muscles let go and gravity topples the body forward.
        (0.0, FELL_FORWARD, lambda theta: theta > FALL_MAX),
        # Full excitation of both plantarflexors pulls the body back past −2°.
        (1.0, FELL_BACKWARD, lambda theta: theta < FALL_MIN),
    ],
)
def test_a_fall_gives_its_direction(u, code, inside):
    b = disabled(n=1, disturbance_std=0.0)
    for _ in range(1000):
        _, _, terminated, truncated, info = b.step(np.full((1, 2), u))
        if terminated[0]:
            break
        assert info["end_reason"][0] == RUNNING
    assert terminated[0] and not truncated[0]
    assert inside(b.state()[0, 0]), b.state()
    assert info["end_reason"][0] == code


def test_truncation_gives_the_time_limit_and_the_next_episode_runs_again():
    b = Batch("QuietStanding", 2, num_threads=1, max_steps=5, autoreset="next_step")
    b.reset(seed=1)
    u = b.reference_excitation()
    codes = [b.step(u)[4]["end_reason"].tolist() for _ in range(6)]
    assert codes == [[RUNNING] * 2] * 4 + [[TIME_LIMIT] * 2, [RUNNING] * 2]


def test_same_step_autoreset_keeps_the_end_reason_in_the_final_info():
    b = Batch("QuietStanding", 2, num_threads=1, autoreset="same_step")
    b.reset(seed=2)
    nan_state(b, 0)
    _, _, terminated, _, info = b.step(b.reference_excitation())
    assert terminated.tolist() == [True, False]
    assert info["final_info"]["end_reason"][0] == NON_FINITE
    assert info["end_reason"].tolist() == [RUNNING, RUNNING]  # env 0 was reset


# --- integrator failures ------------------------------------------------------------------


@pytest.mark.parametrize(("dt", "steps"), [(0.01, 1), (0.03, 3)])
def test_integrator_failures_count_the_held_steps_of_the_episode(dt, steps):
    # From a NaN state Newton cannot converge: each of the ⌈dt / max_step⌉ integrator steps of
    # the control step fails, and the state is held through it.
    b = disabled(dt=dt, max_step=0.01)
    assert b.reset(seed=0)[1]["integrator_failures"].tolist() == [0, 0, 0]
    nan_state(b, 1)
    info = b.step(b.reference_excitation())[4]
    assert info["integrator_failures"].tolist() == [0, steps, 0]
    assert b.stats()["failures"] == steps
    # a new episode counts afresh; the batch's totals keep them
    info = b.reset(seed=0)[1]
    assert info["integrator_failures"].tolist() == [0, 0, 0]
    assert b.stats()["failures"] == steps


# --- subjects: what was set stays set, and a failed draw is flagged --------------------------


@pytest.mark.parametrize(
    ("name", "low", "high"),
    [
        # Both ranges exclude the tuned value (φ ≈ 153.57°, SOL l_t0 ≈ 0.283 m).
        ("foot_angle", 154.0 * DEG, 155.0 * DEG),
        ("sol_lt0", 0.287, 0.297),
    ],
)
def test_randomised_tuned_parameter_keeps_its_drawn_value(name, low, high):
    b = Batch("QuietStanding", 6, num_threads=1, randomize={name: (low, high)})
    _, info = b.reset(seed=3)
    values = [b.params(i)[name] for i in range(6)]
    assert all(low <= v <= high for v in values), values
    assert len(set(values)) == 6
    assert not info["subject_fallback"].any()


@pytest.mark.parametrize(("name", "value"), [("foot_angle", 154.5 * DEG), ("sol_lt0", 0.29)])
def test_fixed_tuned_parameter_survives_randomisation(name, value):
    b = Batch("QuietStanding", 6, num_threads=1, randomize=True)
    b.reset(seed=3, options={"params": {name: value}})
    assert [b.params(i)[name] for i in range(6)] == [value] * 6
    masses = {b.params(i)["mass"] for i in range(6)}
    assert len(masses) > 1  # the other parameters are still drawn


def test_subject_fallback_is_flagged_when_no_draw_solves():
    # mg_lm0 in [0.5, 0.6] m is admissible but no foot angle reaches that rest length (§4.3.1.5):
    # every draw fails and the episode uses the base subject.
    b = Batch("QuietStanding", 3, num_threads=1, randomize={"mg_lm0": (0.5, 0.6)})
    _, info = b.reset(seed=0)
    assert info["subject_fallback"].tolist() == [True] * 3
    assert [b.params(i)["mg_lm0"] for i in range(3)] == [0.045] * 3  # Table B.3's
    info = b.step(b.reference_excitation())[4]
    assert info["subject_fallback"].tolist() == [True] * 3
    ok = Batch("QuietStanding", 3, num_threads=1, randomize={"mass": (60.0, 80.0)})
    assert ok.reset(seed=0)[1]["subject_fallback"].tolist() == [False] * 3
