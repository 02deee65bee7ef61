"""swaygym.benchmark.protocol and .evaluate: the protocol's facts, the shipped references, and
per-episode metrics that reproduce the published study run for run."""

from __future__ import annotations

import csv
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
import swaygym
from swaygym.benchmark import protocol
from swaygym.benchmark.evaluate import evaluate
from swaygym.frame import load_sb3

ROOT = Path(__file__).resolve().parents[1]
MODELS = ROOT / "docs" / "study" / "models"


def test_test_seeds_are_disjoint_from_development_and_enough() -> None:
    assert len(protocol.TEST_SEEDS) >= 100
    assert not set(protocol.TEST_SEEDS) & set(protocol.DEVELOPMENT_SEEDS)
    assert list(protocol.TEST_SEEDS) == list(range(10_000, 10_100))  # consecutive
    assert protocol.DELAYS == (0.0, 0.058)
    assert protocol.EPISODE_STEPS == 1000 and protocol.DT == 0.01


def test_the_fall_band_is_where_the_env_terminates() -> None:
    # Open loop at the reference excitation is unstable (§7.2.1): PushRecovery falls forward.
    env = gym.make("swaygym/PushRecovery-v0")
    ctrl = swaygym.ConstantController.for_task("PushRecovery")
    obs, _ = env.reset(seed=3)
    batch = env.unwrapped.batch
    previous = float(batch.state()[0, 0])
    for _ in range(1000):
        obs, _, terminated, truncated, _ = env.step(ctrl.predict(obs)[0])
        theta = float(batch.state()[0, 0]) if not terminated else float(obs[0])
        if terminated:
            break
        previous = theta
    env.close()
    lo, hi = protocol.FALL_BAND
    assert terminated
    assert lo <= previous <= hi
    assert not lo <= theta <= hi


@pytest.mark.parametrize("task", ["QuietStanding", "PushRecovery"])
def test_shipped_references_are_recomputed(task: str) -> None:
    ref = protocol.reference(task, 0.0)
    lqr = evaluate(swaygym.LQRController.for_task(task, symmetric=True), task, progress=False)
    assert float(lqr.episodes["score"].mean()) == pytest.approx(ref.lqr, abs=1e-12)
    assert float(lqr.episodes["normalised"].mean()) == pytest.approx(1.0, abs=1e-9)
    ol = evaluate(swaygym.ConstantController.for_task(task, symmetric=True), task, progress=False)
    assert float(ol.episodes["score"].mean()) == pytest.approx(ref.open_loop, abs=1e-12)
    assert float(ol.episodes["normalised"].mean()) == pytest.approx(0.0, abs=1e-9)


def test_reference_refuses_a_delay_off_protocol() -> None:
    with pytest.raises(ValueError, match="delay 0.1"):
        protocol.reference("QuietStanding", 0.1)
    with pytest.raises(ValueError, match="QuietStandingSoleus"):
        protocol.task_name("QuietStandingSoleus")


def _published(task: str, arm: str, seed: int) -> dict[str, str]:
    with open(ROOT / "docs" / "study" / "runs.csv", newline="") as fh:
        for row in csv.DictReader(fh):
            if (row["task"], row["arm"], row["seed"]) == (task, arm, str(seed)):
                return row
    raise KeyError((task, arm, seed))


@pytest.mark.parametrize(("task", "delay", "algo"), [("PushRecovery", 0.0, "ppo")])
def test_a_committed_model_reproduces_the_published_run(task: str, delay: float, algo: str) -> None:
    # The published study evaluates each run on the protocol's test seeds: the same seeds give
    # its numbers. The tolerances allow for another torch release, whose float32 kernels differ
    # in the last bits: against torch 2.16 the score moved 5e-8, the effort 6e-7 and the RMS
    # sway 1.9e-6 deg (3.4e-5 of it); no fall changed.
    tag = protocol.delay_tag(delay)
    agent = load_sb3(MODELS / task / tag / algo / "seed2" / "model.zip")
    ev = evaluate(agent, task, delay, seeds=protocol.TEST_SEEDS, progress=False)
    row = _published(task, algo if delay == 0 else f"{algo}@{tag}", 2)
    assert float(ev.episodes["score"].mean()) == pytest.approx(float(row["score"]), abs=1e-6)
    assert float(ev.episodes["fall"].mean()) == float(row["fall_rate"])
    assert float(np.nanmean(ev.episodes["rms_sway_deg"])) == pytest.approx(
        float(row["rms_sway_deg"]), rel=3e-4
    )
    assert float(ev.episodes["effort"].mean()) == pytest.approx(float(row["effort"]), rel=3e-5)


def test_evaluation_is_deterministic_per_seed() -> None:
    ctrl = swaygym.SwitchingController.for_task("ForwardSway", symmetric=True)
    a = evaluate(ctrl, "ForwardSway", seeds=range(5, 9), episode_steps=300, progress=False)
    b = evaluate(ctrl, "ForwardSway", seeds=range(5, 9), episode_steps=300, progress=False)
    c = evaluate(ctrl, "ForwardSway", seeds=range(6, 10), episode_steps=300, progress=False)
    for key in a.episodes:
        np.testing.assert_array_equal(a.episodes[key], b.episodes[key])
    np.testing.assert_array_equal(a.episodes["return"][1:], c.episodes["return"][:-1])
    assert a.episodes["return"][0] != c.episodes["return"][0]
    assert {"settling_time_s", "overshoot_deg"} <= set(a.episodes)
    with pytest.raises(ValueError, match="consecutive"):
        evaluate(ctrl, "ForwardSway", seeds=[1, 3], progress=False)


class _Counting:
    """A policy with memory: the steps since its episode started, per env (SB3's ``state``)."""

    def __init__(self) -> None:
        self.seen: list[np.ndarray] = []

    def predict(self, observation, state=None, episode_start=None, deterministic=False):
        n = len(observation)
        steps = np.zeros(n, int) if state is None else np.asarray(state).copy()
        steps[np.asarray(episode_start, bool)] = 0
        self.seen.append(steps.copy())
        return np.full((n, 2), 0.3), steps + 1


def test_a_policy_with_memory_gets_its_state_and_episode_starts():
    policy = _Counting()
    evaluate(policy, "QuietStanding", seeds=[0, 1, 2], episode_steps=5, progress=False)
    # reset at the first step (no state yet), then carried over: 0, 1, 2, ... for every env
    assert [s.tolist() for s in policy.seen] == [[k, k, k] for k in range(5)]


def test_a_policy_without_memory_is_called_as_before():
    class Plain:
        def predict(self, observation, deterministic=True):
            return np.full((len(observation), 2), 0.3), None

    ev = evaluate(Plain(), "QuietStanding", seeds=[0, 1], episode_steps=5, progress=False)
    assert len(ev.episodes["seed"]) == 2
