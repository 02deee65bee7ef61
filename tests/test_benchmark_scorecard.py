"""The score card: a plain SB3 agent scored without the harness, bad AGENTs refused by name, and
the card's numbers equal to evaluate + stats."""

from __future__ import annotations

import csv
import json
import subprocess
import sys
import types
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from swaygym.benchmark import protocol, stats
from swaygym.benchmark.cli import main
from swaygym.benchmark.evaluate import evaluate
from swaygym.benchmark.scorecard import AgentError, check_policy, load_agent
from swaygym.controllers import LQRController
from swaygym.frame import load_sb3

ROOT = Path(__file__).resolve().parents[1]
PPO_SEED0 = ROOT / "docs/study/models/PushRecovery/0ms/ppo/seed0/model.zip"


def _card(out: Path) -> list[dict[str, str]]:
    with open(out / "scorecard.csv", newline="") as fh:
        return list(csv.DictReader(fh))


def test_the_benchmark_package_never_imports_the_harness() -> None:
    import ast

    for path in (ROOT / "envs" / "swaygym" / "benchmark").glob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            names = []
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and node.module:
                names = [node.module]
            assert not any(n.split(".")[0] == "baselines" for n in names), (path.name, names)


# A fresh interpreter importing torch and SB3: 45 s measured on the shared 2-core box.
@pytest.mark.slow
def test_a_plain_sb3_ppo_is_scored_without_the_harness(tmp_path: Path) -> None:
    from stable_baselines3 import PPO

    model = PPO("MlpPolicy", gym.make("swaygym/QuietStanding-v0"), n_steps=128, batch_size=64,
                n_epochs=1, seed=0, device="cpu")  # fmt: skip
    model.learn(256)
    model.save(tmp_path / "plain.zip")
    # A fresh interpreter, as a user's: the card runs and never imports the harness.
    script = (
        "import sys\n"
        "from swaygym.benchmark.cli import main\n"
        f"rc = main(['score', {str(tmp_path / 'plain.zip')!r}, '--tasks', 'QuietStanding',"
        f" '--episodes', '8', '--out', {str(tmp_path / 'card')!r}, '--no-progress'])\n"
        "assert 'baselines' not in sys.modules, 'the score card imported the harness'\n"
        "sys.exit(rc)\n"
    )
    done = subprocess.run([sys.executable, "-c", script], cwd=tmp_path, capture_output=True,
                          text=True, timeout=300)  # fmt: skip
    assert done.returncode == 0, done.stderr
    assert "QuietStanding at 0ms" in done.stdout and "| plain | 1 × 8 |" in done.stdout
    (row,) = _card(tmp_path / "card")
    assert row["task"] == "QuietStanding" and row["arm"] == "plain"
    assert int(row["episodes"]) == 8 and int(row["first_seed"]) == protocol.TEST_SEEDS[0]
    assert 0.0 <= float(row["fall_low"]) <= float(row["fall_rate"]) <= float(row["fall_high"]) <= 1
    assert (tmp_path / "card" / "scorecard.json").exists()


def test_module_callable_lqr_scores_one(tmp_path: Path) -> None:
    rc = main(["score", "swaygym.controllers:LQRController.for_task", "--tasks", "PushRecovery",
               "--out", str(tmp_path), "--no-progress"])  # fmt: skip
    assert rc == 0
    (row,) = _card(tmp_path)
    # LQR on the test seeds is the normalisation's 1 (its actions in [0, 1] here, the
    # reference's in [-1, 1]: equal up to rounding), and it equals itself paired.
    assert float(row["normalised"]) == pytest.approx(1.0, abs=1e-6)
    assert float(row["vs_lqr"]) == pytest.approx(0.0, abs=1e-6)
    # Both files name the releases that made the card, as the modules report themselves.
    (card,) = json.loads((tmp_path / "scorecard.json").read_text())
    for software in (row["software"], card["software"]):
        assert f"gymnasium {gym.__version__}" in software
        assert f"numpy {np.__version__}" in software


def _bad(tmp_path: Path, agent: str, capsys: pytest.CaptureFixture[str], task: str) -> str:
    rc = main(["score", agent, "--tasks", task, "--episodes", "4", "--out", str(tmp_path),
               "--no-progress"])  # fmt: skip
    assert rc == 2
    return capsys.readouterr().err


def test_bad_agents_are_refused_by_name(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from stable_baselines3 import PPO

    missing = str(tmp_path / "nope.zip")
    assert missing in _bad(tmp_path, missing, capsys, "QuietStanding")
    PPO("MlpPolicy", gym.make("swaygym/QuietStandingSoleus-v0"), device="cpu").save(
        tmp_path / "soleus.zip"
    )
    err = _bad(tmp_path, str(tmp_path / "soleus.zip"), capsys, "QuietStanding")
    assert "soleus.zip" in err and "observation shape (4,)" in err
    assert "not callable" in _bad(
        tmp_path, "swaygym.benchmark.protocol:VERSION", capsys, "QuietStanding"
    )
    assert "no attribute" in _bad(
        tmp_path, "swaygym.benchmark.protocol:nothing", capsys, "QuietStanding"
    )
    assert "cannot import" in _bad(tmp_path, "no_such_module_x:f", capsys, "QuietStanding")
    (tmp_path / "empty").mkdir()
    assert "not supported" in _bad(tmp_path, str(tmp_path / "empty"), capsys, "QuietStanding")


def test_wrong_action_space_is_refused() -> None:
    wide = types.SimpleNamespace(
        symmetric=True, predict=lambda obs, deterministic=True: (np.zeros((len(obs), 3)), None)
    )
    with pytest.raises(AgentError, match=r"'wide'.*shape \(2, 3\)"):
        check_policy(wide, "wide", "QuietStanding")
    big = types.SimpleNamespace(
        symmetric=True, predict=lambda obs, deterministic=True: (np.full((len(obs), 2), 5.0), None)
    )
    with pytest.raises(AgentError, match=r"'big'.*leave the action space \[-1, 1\]"):
        check_policy(big, "big", "QuietStanding")
    boxed = types.SimpleNamespace(
        action_space=gym.spaces.Discrete(3), predict=lambda o, deterministic=True: (o, None)
    )
    with pytest.raises(AgentError, match="'boxed': action space Discrete"):
        check_policy(boxed, "boxed", "QuietStanding")


def test_card_numbers_equal_evaluate_and_stats(tmp_path: Path) -> None:
    rc = main(["score", str(PPO_SEED0), "--tasks", "PushRecovery", "--episodes", "20",
               "--out", str(tmp_path), "--no-progress"])  # fmt: skip
    assert rc == 0
    (row,) = _card(tmp_path)
    seeds = protocol.TEST_SEEDS[:20]
    ev = evaluate(load_sb3(PPO_SEED0), "PushRecovery", 0.0, seeds, progress=False)
    lqr = evaluate(LQRController.for_task("PushRecovery", symmetric=True), "PushRecovery", 0.0,
                   seeds, progress=False)  # fmt: skip
    norm = ev.episodes["normalised"][None, :]
    iv = stats.eval_seed_bootstrap(norm[0])
    assert [float(row[k]) for k in ("normalised", "normalised_low", "normalised_high")] == list(iv)
    falls = ev.episodes["fall"]
    w = stats.wilson_interval(float(falls.sum()), falls.size)
    assert [float(row[k]) for k in ("fall_rate", "fall_low", "fall_high")] == list(w)
    d = stats.paired_difference(norm, lqr.episodes["normalised"][None, :])
    assert [float(row[k]) for k in ("vs_lqr", "vs_lqr_low", "vs_lqr_high")] == list(d)
    assert float(row["delay_s"]) == 0.0  # the agent's own delay (its run.json)


def test_load_agent_reads_the_run_json() -> None:
    agent = load_agent(str(PPO_SEED0.parent), "PushRecovery")
    assert agent.env_kwargs["reference_frame"] and agent.env_id == "swaygym/PushRecovery-v0"


@pytest.mark.slow
def test_shipped_ppo_row_is_the_score_card_of_the_committed_models() -> None:
    from swaygym.benchmark.scorecard import baseline_rows, score_task

    paths = sorted((PPO_SEED0.parents[1]).glob("seed*/model.zip"))
    policies = [load_agent(str(p), "PushRecovery") for p in paths]
    row, _, _ = score_task(policies, "ppo", "PushRecovery", 0.0, progress=False)
    (shipped,) = [
        r for r in baseline_rows()
        if (r["task"], r["arm"], r["delay_s"]) == ("PushRecovery", "ppo", 0.0)
    ]  # fmt: skip
    for key in ("normalised", "normalised_low", "normalised_high", "fall_rate", "fall_low",
                "fall_high", "vs_lqr", "vs_lqr_low", "vs_lqr_high", "p_above_lqr"):  # fmt: skip
        # The policies compute in float32, whose last bits differ between torch releases (the
        # shipped file against torch 2.16: 5.5e-8 at most, no fall changed): 1e-6, not 1e-12.
        assert row[key] == pytest.approx(shipped[key], abs=1e-6), key
