"""``python -m baselines.stepsize``: its comparison logic on hand-made runs, and the command on a
tiny case (one model and LQR, two test seeds), not the published numbers."""

from __future__ import annotations

import csv

import numpy as np
import pytest
from swaygym.benchmark import protocol, stats

from baselines import stepsize
from baselines.multiseed import Run

SEEDS = (10000, 10001)


def _run(seed: int, returns: list[float], falls: list[bool]) -> Run:
    n = len(returns)
    episodes = {
        "return": np.array(returns, float),
        "score": np.array(returns, float) / protocol.EPISODE_STEPS,
        "fall": np.array(falls, bool),
        "rms_sway_deg": np.where(falls, np.nan, 0.1),
        "effort": np.full(n, 0.04),
    }
    return Run("QuietStanding", 0.0, "ppo", seed, episodes, None, eval_seeds=SEEDS)


def test_an_unchanged_figure_agrees_and_a_moved_one_does_not():
    default = [_run(0, [990.0, 990.0], [False, False]), _run(1, [980.0, 980.0], [False, False])]
    same = stepsize.compare_per_task(default, default)
    assert all(r["agrees"] for r in same)
    assert all(r["diff_mean"] == 0.0 for r in same)
    # one episode of four falls at the fine step: the fall rate moves by 1/4, out of [0, 0]
    moved = [_run(0, [990.0, 300.0], [False, True]), _run(1, [980.0, 980.0], [False, False])]
    rows = {r["metric"]: r for r in stepsize.compare_per_task(default, moved)}
    fall = rows["fall_rate"]
    assert (fall["falls_default"], fall["falls_fine"], fall["episodes"], fall["flips"]) == (
        0,
        1,
        4,
        1,
    )
    assert fall["diff_mean"] == 0.25 and fall["fine_mean"] == 0.25
    assert not fall["agrees"]
    assert rows["score"]["diff_mean"] == (300.0 - 990.0) / 4 / protocol.EPISODE_STEPS
    # the sway of a fall is undefined: compared over the episodes that stand at both steps
    assert rows["rms_sway_deg"]["diff_mean"] == 0.0


def test_the_difference_is_paired_by_run():
    # two training seeds far apart, each moved by the same 1 at the fine step: the interval is
    # that of the shift, not of the spread between the seeds (columns-only pairing gave ±0.25)
    default = [_run(0, [990.0, 980.0], [False] * 2), _run(1, [500.0, 510.0], [False] * 2)]
    fine = [_run(0, [989.0, 979.0], [False] * 2), _run(1, [499.0, 509.0], [False] * 2)]
    score = {r["metric"]: r for r in stepsize.compare_per_task(default, fine)}["score"]
    shift = -1.0 / protocol.EPISODE_STEPS
    assert score["diff_low"] == pytest.approx(shift) and score["diff_high"] == pytest.approx(shift)
    unpaired = stats.paired_difference(
        np.array([[989.0, 979.0], [499.0, 509.0]]), np.array([[990.0, 980.0], [500.0, 510.0]])
    )
    assert unpaired.high - unpaired.low > 100


def test_runs_of_other_training_seeds_are_not_paired():
    default = [_run(0, [990.0, 990.0], [False, False])]
    with pytest.raises(ValueError, match="training seed"):
        stepsize.compare_per_task(default, [_run(1, [990.0, 990.0], [False, False])])


def test_the_default_step_is_the_control_step():
    from swaygym import options

    assert stepsize.DEFAULT_STEP == options.CORE_DEFAULTS["dt"] == 0.01
    assert stepsize.DEFAULT_STEP / stepsize.FINE_STEP == 16


def test_command_on_one_model_and_lqr(tmp_path):
    argv = ["--out", str(tmp_path), "--tasks", "QuietStanding", "--arms", "ppo"]
    argv += ["--controllers", "lqr", "--train-seeds", "1", "--seeds", "2", "--no-progress"]
    md = stepsize.run(stepsize._parser().parse_args(argv))
    assert "| QuietStanding | ppo | 0 → 0 / 2 |" in md
    assert "| QuietStanding | lqr | 0 → 0 / 2 |" in md
    with open(tmp_path / "episodes_default.csv") as fh:
        default = list(csv.DictReader(fh))
    with open(tmp_path / "episodes_fine.csv") as fh:
        fine = list(csv.DictReader(fh))
    assert [(r["arm"], r["eval_seed"]) for r in default] == [
        ("ppo", "10000"), ("ppo", "10001"), ("lqr", "10000"), ("lqr", "10001"),
    ]  # fmt: skip
    # LQR (no torch) reproduces the published episodes at the default step, to their 7 digits
    with open(stepsize.STUDY / "episodes.csv") as fh:
        published = {
            (r["eval_seed"]): r["return"]
            for r in csv.DictReader(fh)
            if (r["task"], r["arm"], r["delay_s"]) == ("QuietStanding", "lqr", "0")
        }
    for r in default[2:]:
        assert r["return"] == published[r["eval_seed"]]
    # the fine step reaches the integrator: LQR's score moves, by far less than a fall's
    with open(tmp_path / "comparison.csv") as fh:
        rows = {(r["arm"], r["metric"]): r for r in csv.DictReader(fh)}
    moved = float(rows[("lqr", "score")]["diff_mean"])
    assert moved != 0.0 and abs(moved) < 1e-3
    assert len(fine) == len(default)
    # --rerender reads the episodes back (7 digits) and gives the same counts and verdicts
    (tmp_path / "results.md").unlink()
    again = stepsize.run(stepsize._parser().parse_args([*argv, "--rerender"]))

    def counts(text: str) -> list[list[str]]:
        rows = [line.split(" | ") for line in text.splitlines() if line.startswith("| Quiet")]
        return [r[:3] + r[-1:] for r in rows]

    assert counts(again) == counts(md) and len(counts(md)) == 2


def test_the_published_episodes_of_the_sensing_study_are_read():
    # docs/sensing/episodes.csv holds rows on the senses, whose delay_s is "sensory".
    from pathlib import Path

    path = Path(__file__).resolve().parents[1] / "docs" / "sensing" / "episodes.csv"
    with open(path, newline="") as fh:
        rows = list(csv.DictReader(fh))
    episodes = stepsize.published_episodes(path)
    assert len(episodes) == len(rows)
    first = next(r for r in rows if r["delay_s"] == "sensory" and r["arm"] == "ppo")
    key = ("QuietStanding", "ppo@sensory", first["train_seed"], int(first["eval_seed"]))
    assert first["task"] == key[0]
    assert episodes[key]["return"] == float(first["return"])
