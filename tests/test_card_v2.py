"""Protocol v2's score card on a plain SB3 agent saved outside the harness, and the shipped v2
data checked against fresh runs and against the claims the docs make of it."""

import json
import subprocess
import sys
from importlib import resources

import gymnasium as gym
import numpy as np
import pandas as pd
import pytest
from swaygym.benchmark import protocol, references, suite
from swaygym.controllers import LQRController

STATE = [s.name for s in protocol.SETTINGS_V2 if s.observation == "state"]
SENSORY = [s.name for s in protocol.SETTINGS_V2 if s.observation == "sensory"]


@pytest.mark.slow
def test_a_plain_ppo_zip_is_scored_on_every_state_setting_it_fits(tmp_path):
    from stable_baselines3 import PPO

    PPO("MlpPolicy", gym.make("swaygym/QuietStanding-v0"), device="cpu").save(tmp_path / "plain")
    out = tmp_path / "card"
    done = subprocess.run(
        [sys.executable, "-m", "swaygym.benchmark", "score", str(tmp_path / "plain.zip"),
         "--suite", "v2", "--out", str(out), "--no-progress"],
        capture_output=True, text=True, timeout=600,
    )  # fmt: skip
    assert done.returncode == 0, done.stderr
    card = pd.read_csv(out / "scorecard_v2.csv")
    scored = set(card.loc[card["skipped"].isna(), "setting"])
    # its (6,) observations fit QuietStanding's and PushRecovery's state, not ForwardSway's (7,)
    assert scored == {n for n in STATE if not n.startswith("ForwardSway")}
    skipped = dict(zip(card["setting"], card["skipped"], strict=True))
    for name in SENSORY:
        assert "observation shape (6,) does not fit the (1" in skipped[name]
        assert f"- {name}: AGENT" in done.stdout
    for name in scored:
        assert f"| {name} | 1 × {protocol.N_TEST_EPISODES_V2} |" in done.stdout
    assert np.all(card.loc[card["skipped"].isna(), "episodes"] == protocol.N_TEST_EPISODES_V2)
    refs = pd.read_csv(str(resources.files("swaygym") / "data" / protocol.REFERENCES_FILE_V2))
    for _, row in card[card["skipped"].isna()].iterrows():  # the ceilings, from the references
        ref = refs.set_index("setting").loc[row["setting"]]
        want = (ref["expert"] - ref["open_loop"]) / (ref["lqr"] - ref["open_loop"])
        assert row["expert_normalised"] == pytest.approx(want, rel=1e-12)
    data = json.loads((out / "scorecard_v2.json").read_text())
    assert {r["setting"] for r in data["rows"]} == scored and data["aggregate"]
    assert len(pd.read_csv(out / "scorecard_v2_aggregate.csv")) == 2  # IQM and mean


def test_the_shipped_lqr_episodes_are_what_lqr_does_on_the_test_seeds():
    s = protocol.setting("PushRecovery-v1/58ms")
    ev = suite.evaluate_setting(LQRController.for_task("PushRecovery", symmetric=True), s)
    shipped = references.shipped_episodes(s.name, "lqr")
    np.testing.assert_allclose(ev.episodes["score"], shipped.episodes["score"], rtol=1e-12)
    np.testing.assert_array_equal(ev.episodes["fall"], shipped.episodes["fall"])


def test_on_every_setting_the_expert_is_at_least_lqr_and_the_references_have_their_counts():
    refs = pd.read_csv(str(resources.files("swaygym") / "data" / protocol.REFERENCES_FILE_V2))
    assert list(refs["setting"]) == [s.name for s in protocol.SETTINGS_V2]
    assert (refs["lqr_episodes"] >= 1000).all() and (refs["expert_episodes"] >= 200).all()
    assert (refs["clairvoyant_episodes"] >= 200).all()
    for s in protocol.SETTINGS_V2:
        lqr = references.shipped_episodes(s.name, "lqr").episodes["score"]
        expert = references.shipped_episodes(s.name, "expert").episodes["score"]
        assert np.mean(expert - lqr) > 0.0, s.name


def test_the_readme_and_the_docs_show_the_generated_ceilings_table():
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    table = (root / "docs" / "benchmark" / "ceilings_v2.md").read_text().strip()
    for page in ("README.md", "docs/benchmark.md"):
        assert table in (root / page).read_text(), f"{page} lacks docs/benchmark/ceilings_v2.md"


def test_each_committed_model_is_scored_where_it_was_trained():
    """The learned rows' models: on the state and the senses those trained on that observation
    and delay, on a cohort those trained at 0 ms, PushRecovery-v0's marked @v0 on v1's starts."""
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]

    def arms(name):
        found = references.learned_agents(protocol.setting(name), root)
        for paths in found.values():
            assert len(paths) >= 5 and all(p.name == "model.zip" for p in paths)
        return {a: {p.parents[2].name for p in paths} for a, paths in found.items()}

    assert arms("QuietStanding/58ms") == {"ppo": {"58ms"}, "ppo_stack": {"58ms"}, "rppo": {"58ms"}}
    sensory = arms("PushRecovery-v1/sensory")
    assert set(sensory) == {"ppo@v0", "ppo_stack@v0", "rppo@v0"}
    assert all(tags == {"sensory"} for tags in sensory.values())
    push = references.learned_agents(protocol.setting("PushRecovery-v1/0ms"), root)
    assert {p.parents[3].name for p in push["ppo"]} == {"PushRecovery-v1"}
    assert {p.parents[3].name for p in push["ppo@v0"]} == {"PushRecovery"}
    assert "ppo_dr" in arms("QuietStanding/cohort") and "ppo_dr" not in arms("QuietStanding/0ms")
