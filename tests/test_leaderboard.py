"""The leaderboard's learners (baselines.learners) against rl-zoo3's own hyperparameter files.

The independent source is the installed rl_zoo3 package: its ``hyperparams/<algo>.yml`` entries
for Pendulum-v1 (PendulumNoVel-v1 for ``ppo_lstm``), which the shipped files must repeat but for
the budget lines they mark, and its own ``eval`` of ``policy_kwargs``.
"""

from importlib import resources
from pathlib import Path

import pytest
import yaml

pytest.importorskip("rl_zoo3")

from baselines.learners import (  # noqa: E402  (after the skip)
    LEARNERS,
    ZOO_NAMES,
    jobs,
    policy_kwargs,
    zoo_entry,
    zoo_learner,
)

IDS = ("swaygym/QuietStanding-v0", "swaygym/ForwardSway-v0", "swaygym/PushRecovery-v1")
OFF_POLICY = ("sac", "td3", "tqc", "crossq")


def _rl_zoo3_entry(learner: str) -> dict:
    name = ZOO_NAMES[learner]
    text = resources.files("rl_zoo3").joinpath("hyperparams", f"{name}.yml").read_text()
    return yaml.safe_load(text)["PendulumNoVel-v1" if learner == "rppo" else "Pendulum-v1"]


@pytest.mark.parametrize("learner", list(LEARNERS))
def test_shipped_hyperparameters_are_rl_zoo3s_but_for_the_budget(learner):
    theirs = _rl_zoo3_entry(learner)
    for env_id in IDS:
        ours = zoo_entry(learner, env_id)
        assert ours["n_timesteps"] == 1e6
        assert ours["env_wrapper"] == "swaygym.wrappers.ReferenceFrameWrapper"
        if learner in OFF_POLICY:  # 1 gradient step per 16 env steps
            assert ours["n_envs"] == 16
            assert ours.get("train_freq", 1) == 1 and ours.get("gradient_steps", 1) == 1
        budget = {"n_timesteps", "env_wrapper"} | ({"n_envs"} if learner in OFF_POLICY else set())
        assert set(ours) - budget == set(theirs) - budget - {"normalize"}
        for key in set(ours) - budget:
            assert ours[key] == theirs[key], key


@pytest.mark.parametrize("learner", list(LEARNERS))
def test_policy_kwargs_read_as_rl_zoo3_evaluates_them(learner):
    from torch import nn  # rl-zoo3 evaluates the string with torch.nn as nn in scope

    text = _rl_zoo3_entry(learner).get("policy_kwargs")
    if text is None:
        pytest.skip("no policy_kwargs")
    assert policy_kwargs(text) == eval(text, {"nn": nn, "dict": dict})


def test_policy_kwargs_run_no_code():
    for text in ("__import__('os').system('true')", "dict(a=open('x'))", "[1, 2]"):
        with pytest.raises(ValueError):
            policy_kwargs(text)


def test_a_learner_is_built_with_its_entrys_values():
    from baselines.train import make_env

    a2c = zoo_learner("a2c")
    model = a2c.make(make_env("QuietStanding", a2c.n_envs, 0), 0)
    assert (model.gamma, model.n_steps, model.n_envs) == (0.9, 8, 8)
    assert model.lr_schedule(0.5) == pytest.approx(0.5 * 7e-4)  # rl-zoo3's lin_7e-4
    assert model.policy.log_std.detach().mean().item() == -2.0
    td3 = zoo_learner("td3")
    model = td3.make(make_env("QuietStanding", td3.n_envs, 0), 0)
    assert model.action_noise._sigma.tolist() == [0.1, 0.1]
    assert [m.out_features for m in model.actor.mu if hasattr(m, "out_features")] == [400, 300, 2]
    ars = zoo_learner("ars")
    assert ars.n_envs == 2 * 4  # one env per candidate: 2 × n_delta
    crossq = zoo_learner("crossq")
    assert crossq.kwargs["policy_delay"] == 2


def test_jobs_have_distinct_keys_and_training_seeds():
    todo = jobs(["ppo", "sac"], ["QuietStanding/0ms", "PushRecovery-v1/0ms"], [0, 1, 2])
    assert len({j.key for j in todo}) == len(todo) == 12
    assert len({j.kwargs["seed"] for j in todo}) == 12
    with pytest.raises(ValueError, match="not one of"):
        jobs(["dqn"], ["QuietStanding/0ms"])


def _episodes(
    learner: str, k: int, normalised, budget: int = 1_000_000, setting: str = "QuietStanding/0ms"
) -> list[dict]:
    from swaygym.benchmark import protocol

    common = {
        "learner": learner,
        "setting": setting,
        "k": str(k),
        "budget": str(budget),
        "timesteps": str(budget),
        "score": "0.9",
        "fall": "False",
    }
    pairs = zip(protocol.TEST_SEEDS_V2, normalised, strict=True)
    return [common | {"seed": str(seed), "normalised": str(v)} for seed, v in pairs]


def test_a_leaderboard_row_is_the_card_row_of_its_runs_with_their_budget():
    import numpy as np
    from swaygym.benchmark import protocol, references

    s = protocol.setting("QuietStanding/0ms")
    rng = np.random.default_rng(0)
    values = [0.9 + 0.01 * rng.standard_normal(200) for _ in range(5)]
    episodes = [e for k, v in enumerate(values) for e in _episodes("sac", k, v)]
    episodes += _episodes("sac", 0, values[0] - 1.0, budget=100_000)  # another budget: left out
    episodes += [e for k in range(4) for e in _episodes("td3", k, values[k])]  # 4 runs: left out
    runs = [{"learner": "sac", "setting": s.name, "budget": "1000000", "cpu_s": c}
            for c in ("600.0", "900.0", "700.0", "800.0", "650.0")]  # fmt: skip
    (row,) = references.leaderboard_rows(s, episodes, runs)
    assert row["arm"] == "zoo_sac" and int(row["runs"]) == 5
    assert row["normalised"] == pytest.approx(np.mean(values))
    assert "600-900 CPU s per run" in row["budget"] and "1,000,000 env steps" in row["budget"]
    with pytest.raises(ValueError, match="not the v2 test seeds"):
        references.leaderboard_rows(s, episodes[1:], runs)


def test_the_readmes_leaderboard_is_the_shipped_table():
    import csv

    from baselines.leaderboard_report import README_MARKERS, readme_table

    root = Path(__file__).resolve().parents[1]
    with open(root / "docs" / "leaderboard" / "table.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    text = (root / "README.md").read_text()
    start, end = (text.index(m) for m in README_MARKERS)
    assert text[start + len(README_MARKERS[0]) : end].strip() == readme_table(rows)
    assert len(rows) == len({(r["setting"], r["arm"]) for r in rows}) > 0


def test_the_readmes_cpu_column_is_the_median_over_the_state_settings_only():
    from baselines.leaderboard_report import readme_table

    def row(setting: str, cpu: str) -> dict[str, str]:
        return {"arm": "zoo_ars", "setting": setting, "normalised": "0.9", "runs": "5",
                "normalised_low": "0.8", "normalised_high": "1.0", "fall_rate": "0.0",
                "cpu_s_median": cpu}  # fmt: skip

    state = [row("QuietStanding/0ms", "10"), row("ForwardSway/0ms", "20"),
             row("PushRecovery-v1/0ms", "15")]  # fmt: skip
    memory = [row("QuietStanding/58ms", "40"), row("PushRecovery-v1/sensory", "50"),
              {**row("QuietStanding/58ms", "900"), "arm": "rppo"}]  # fmt: skip
    (ars,) = [line for line in readme_table(state + memory).splitlines() if "ARS" in line]
    assert ars.endswith("| 15 |")  # median of 10, 20, 15, not of all five
    assert "RecurrentPPO" not in readme_table(state + memory)  # no state row: not listed


def test_the_best_learners_are_those_of_highest_iqm_with_every_run():
    from baselines.learners import STATE_SETTINGS, best_learners

    means = {"ppo": 0.9, "a2c": 0.8, "sac": 0.7, "td3": 0.95}
    k_runs = {"td3": 4, "a2c": 10}  # td3 lacks a run: not eligible; a2c has K = 10: eligible
    episodes = []
    for learner, mean in means.items():
        for setting in STATE_SETTINGS:
            for k in range(k_runs.get(learner, 5)):
                episodes += _episodes(learner, k, [mean + 0.001 * k] * 200, setting=setting)
    assert best_learners(episodes, n=2) == ["ppo", "a2c"]


def test_k10_is_reported_run_where_ten_seeds_ran_and_due_where_five_did_and_seeds_dominate():
    from baselines.leaderboard_report import _k10_lines

    rows = [
        {"arm": "zoo_ars", "setting": "QuietStanding/0ms", "runs": 10, "training_share": 0.9},
        {"arm": "zoo_ppo", "setting": "QuietStanding/0ms", "runs": 5, "training_share": 0.7},
        {"arm": "zoo_sac", "setting": "QuietStanding/0ms", "runs": 5, "training_share": 0.2},
        {"arm": "zoo_td3", "setting": "QuietStanding/0ms", "runs": 10, "training_share": 0.3},
    ]
    run, due = _k10_lines(rows)[1].split("is due for:")
    assert "ARS on QuietStanding/0ms (90%)" in run and "TD3 on QuietStanding/0ms (30%)" in run
    assert "PPO" not in run and "SAC" not in run
    assert "PPO on QuietStanding/0ms (70%)" in due and "ARS" not in due and "SAC" not in due


def test_the_recheck_refuses_runs_the_published_table_does_not_hold(tmp_path):
    from baselines.leaderboard_report import recheck

    for k in (0, 1):  # two finished runs, and one still training (no done.json)
        run = tmp_path / "runs" / "QuietStanding-0ms" / "ppo" / f"seed{k}"
        (run / "budgets" / "1000000").mkdir(parents=True)
        (run / "budgets" / "1000000" / "model.zip").write_bytes(b"")
        (run / "done.json").write_text("{}")
    (tmp_path / "runs" / "QuietStanding-0ms" / "ppo" / "seed2" / "budgets" / "1000000").mkdir(
        parents=True
    )
    out = tmp_path / "out"
    out.mkdir()
    (out / "table.csv").write_text("setting,arm,runs\nQuietStanding/0ms,zoo_ppo,1\n")
    (out / "pairs.csv").write_text("setting,a,b,difference,low,high,sign,verdict\n")
    with pytest.raises(ValueError, match="2 finished runs .* the table has 1"):
        recheck(tmp_path / "runs", out)


def test_a_few_falls_do_not_read_as_none():
    from baselines.leaderboard_report import percent

    assert [percent(v) for v in (0.0, 0.001, "0.003", 0.2, 1.0)] == ["0%", "0.1%", "0.3%", "20%",
                                                                     "100%"]  # fmt: skip


def test_a_learner_on_one_setting_reads_on_that_setting_only():
    from baselines.leaderboard_report import _finding_lines

    def row(setting, low, high):
        return {"arm": "zoo_crossq", "setting": setting, "runs": "5", "vs_lqr_low": low,
                "vs_lqr_high": high, "fall_rate": 0, "fall_low": 0, "fall_high": 0}  # fmt: skip

    (one,) = _finding_lines([row("QuietStanding/0ms", -0.018, -0.001)])
    assert "(K = 5 on QuietStanding/0ms only): at 10⁶ env steps below LQR there;" in one
    (tied,) = _finding_lines([row("QuietStanding/0ms", -0.003, 0.002)])
    assert "not told apart from LQR there" in tied
    (two,) = _finding_lines([row("QuietStanding/0ms", -0.018, -0.001),
                             row("ForwardSway/0ms", 0.01, 0.02)])  # fmt: skip
    both = "(K = 5/5 on 2 settings): at 10⁶ env steps below LQR on 1 of 2 settings, above it on 1"
    assert both in two


def test_the_recheck_sets_a_learners_difference_from_lqr_beside_the_published_one():
    from types import SimpleNamespace

    import numpy as np

    from baselines.leaderboard_report import _recheck_lqr

    rng = np.random.default_rng(1)
    lqr = SimpleNamespace(episodes={"normalised": 1.0 + 0.01 * rng.standard_normal(200)})
    above = lqr.episodes["normalised"][None, :] + 0.1 + 0.01 * rng.standard_normal((5, 200))
    said_above = {"vs_lqr": "0.1", "vs_lqr_low": "0.09", "vs_lqr_high": "0.11"}
    said_neither = {"vs_lqr": "0.0", "vs_lqr_low": "-0.01", "vs_lqr_high": "0.01"}
    row = _recheck_lqr("QuietStanding/0ms", "sac", above, lqr, said_above)
    assert row["unseen"] == pytest.approx(0.1, abs=0.005) and row["unseen_low"] > 0
    assert row["verdict"] == "sac above lqr" and row["held"] and row["runs"] == 5
    row = _recheck_lqr("QuietStanding/0ms", "sac", above, lqr, said_neither)
    assert row["verdict"] == "not told apart" and not row["held"]


def _finished_run(tmp_path, stored_score=None):
    """A finished leaderboard run of a committed agent (the cohort's PPO_DR on QuietStanding
    with its frame, kept at 10⁶) whose ``episodes.csv`` is in the form of the runs scored before
    the RMS sway was kept; the scores are the suite's own (``suite.evaluate_setting``), the first
    replaced by ``stored_score`` where given."""
    import csv
    import json
    import shutil

    from swaygym.benchmark import suite
    from swaygym.benchmark.scorecard import load_agent

    run = tmp_path / "QuietStanding-0ms" / "ppo" / "seed0"
    run.mkdir(parents=True)
    shutil.copytree(Path("docs/cohort/models/QuietStanding/0ms/ppo_dr/seed0"),
                    run / "budgets" / "1000000")  # fmt: skip
    (run / "budgets.json").write_text(json.dumps({"1000000": {"timesteps": 1_000_000}}))
    (run / "done.json").write_text("{}")
    policy = load_agent(str(run / "budgets" / "1000000" / "model.zip"), "QuietStanding")
    e = suite.evaluate_setting(policy, "QuietStanding/0ms").episodes
    with open(run / "episodes.csv", "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["learner", "setting", "k", "budget", "timesteps", "seed", "score",
                    "normalised", "fall"])  # fmt: skip
        for i, seed in enumerate(e["seed"]):
            score = stored_score if i == 0 and stored_score is not None else f"{e['score'][i]:.9g}"
            w.writerow(["ppo", "QuietStanding/0ms", 0, 1_000_000, 1_000_000, int(seed), score,
                        f"{e['normalised'][i]:.9g}", bool(e["fall"][i])])  # fmt: skip
    return run, e


def test_a_rescored_run_gains_its_rms_sway_only_where_its_scores_are_reproduced(tmp_path):
    import numpy as np
    import pandas as pd

    from baselines.leaderboard_report import rescore

    run, e = _finished_run(tmp_path)
    assert rescore(tmp_path, progress=False) == (1, 1)
    got = pd.read_csv(run / "episodes.csv")
    assert list(got["seed"]) == list(e["seed"])
    np.testing.assert_allclose(got["rms_sway_deg"], e["rms_sway_deg"], rtol=1e-8)
    assert (got["rms_sway_deg"].isna() == got["fall"]).all() and got["rms_sway_deg"].notna().any()
    assert rescore(tmp_path, progress=False) == (1, 0)  # nothing left to add

    before = _finished_run(tmp_path / "tampered", stored_score="0.5")[0]
    text = (before / "episodes.csv").read_bytes()
    with pytest.raises(ValueError, match="seed 40000, score was 0.5 and scores .* again"):
        rescore(tmp_path / "tampered", progress=False)
    assert (before / "episodes.csv").read_bytes() == text


def test_leaderboard_episodes_keep_their_rms_sway_where_the_rows_have_it():
    import math

    from swaygym.benchmark import protocol
    from swaygym.benchmark.references import _csv_evaluation

    s = protocol.setting("QuietStanding/0ms")
    rows = [{"seed": "1", "score": "0.9", "normalised": "0.95", "fall": "False",
             "rms_sway_deg": "0.25"},
            {"seed": "2", "score": "0.1", "normalised": "0.0", "fall": "True",
             "rms_sway_deg": "nan"},
            {"seed": "3", "score": "0.9", "normalised": "0.95", "fall": "False",
             "rms_sway_deg": ""}]  # fmt: skip
    sway = _csv_evaluation(s, rows).episodes["rms_sway_deg"]
    assert sway[0] == 0.25 and math.isnan(sway[1]) and math.isnan(sway[2])
    old = [{k: v for k, v in r.items() if k != "rms_sway_deg"} for r in rows]
    assert all(math.isnan(v) for v in _csv_evaluation(s, old).episodes["rms_sway_deg"])


def test_the_leaderboard_table_has_a_cell_under_every_heading():
    import math

    from baselines.leaderboard_report import _table_lines

    base = {"setting": "QuietStanding/0ms", "runs": 5, "normalised": 0.9, "normalised_low": 0.8,
            "normalised_high": 1.0, "fall_rate": 0.0, "fall_low": 0.0, "fall_high": 0.0,
            "vs_lqr": -0.1, "vs_lqr_low": -0.2, "vs_lqr_high": 0.0, "cpu_s_median": 600,
            "cpu_s_min": 590, "cpu_s_max": 610}  # fmt: skip
    stands = base | {"arm": "zoo_sac", "rms_sway_deg": 0.2, "sway_low": 0.1, "sway_high": 0.3}
    falls = base | {"arm": "zoo_ppo", "rms_sway_deg": math.nan, "sway_low": math.nan,
                    "sway_high": math.nan}  # fmt: skip
    head, rule, *rows = _table_lines([stands, falls])
    cells = [line.strip("|").split(" | ") for line in (head, *rows)]
    assert {len(c) for c in cells} == {head.count("|") - 1} == {rule.count("---")}
    sway = cells[0].index("RMS sway (°)")
    assert cells[1][sway] == "0.200 [0.100, 0.300]" and cells[2][sway] == "–"


def test_runs_that_split_into_standing_and_falling_are_named():
    from types import SimpleNamespace

    import numpy as np

    from baselines.leaderboard_report import FINAL, split_runs

    def run(falls):  # a run falling on `falls` of 200 test episodes
        return SimpleNamespace(episodes={"fall": np.arange(200) < falls})

    evals = {
        ("QuietStanding/0ms", "td3", FINAL): [run(200), run(190), run(0), run(20), run(100)],
        ("ForwardSway/0ms", "td3", FINAL): [run(200), run(100), run(21)],  # none stands
        ("PushRecovery-v1/0ms", "td3", 100_000): [run(200), run(0)],  # not the reported budget
        ("QuietStanding/0ms", "sac", FINAL): [run(0), run(3)],
    }
    assert split_runs(evals) == {
        "td3": ["QuietStanding/0ms (2 of 5 runs fall on ≥ 90% of the test episodes, 2 on ≤ 10%)"]
    }


def test_a_learner_that_loses_at_the_last_checkpoint_what_it_had_at_the_one_before_is_named():
    """Constant scores make every bootstrap interval a point, known without the bootstrap."""
    from types import SimpleNamespace

    import numpy as np

    from baselines.leaderboard_report import FINAL, unlearned

    def run(score):
        return SimpleNamespace(episodes={"normalised": np.full(200, score)})

    qs, fs = "QuietStanding/0ms", "ForwardSway/0ms"
    evals = {
        (fs, "crossq", 300_000): [run(0.8)] * 3,
        (fs, "crossq", FINAL): [run(0.0)] * 3,
        (qs, "crossq", 300_000): [run(0.5)] * 3,
        (qs, "crossq", FINAL): [run(0.9)] * 3,  # it goes on learning
        (fs, "td3", 300_000): [run(0.9), run(0.1)],
        (fs, "td3", FINAL): [run(0.1), run(0.9)],  # the runs swap: one −0.8, one +0.8
        (qs, "sac", 100_000): [run(0.9)],
        (qs, "sac", FINAL): [run(0.1)],  # not the checkpoint before 10^6
    }
    assert unlearned(evals) == {
        "crossq": [
            f"on {fs} it loses what it had learned: 0.800 [0.800, 0.800] at 3·10⁵ env steps, "
            "0.000 [0.000, 0.000] at 10⁶ (the same runs, -0.800 [-0.800, -0.800])"
        ]
    }


def test_budgets_are_written_as_powers_of_ten():
    import pytest

    from baselines.leaderboard_report import steps

    assert [steps(n) for n in (10_000, 30_000, 300_000, 1_000_000)] == [
        "10⁴", "3·10⁴", "3·10⁵", "10⁶"
    ]  # fmt: skip
    with pytest.raises(ValueError, match="budget = 120000"):
        steps(120_000)


def test_the_profile_takes_the_training_seeds_every_setting_has():
    from types import SimpleNamespace

    import numpy as np

    from baselines.leaderboard_report import FINAL, _run_scores
    from baselines.learners import STATE_SETTINGS

    def run(k, j):  # run k on setting j, its mean normalised score 10 j + k
        return SimpleNamespace(episodes={"normalised": np.full(200, 10.0 * j + k)})

    evals = {(s, "sac", FINAL): [run(k, j) for k in range(10 if j < 2 else 5)]
             for j, s in enumerate(STATE_SETTINGS)}  # fmt: skip
    evals[(STATE_SETTINGS[0], "td3", FINAL)] = [run(k, 0) for k in range(5)]  # one setting only
    scores = _run_scores(evals)
    assert set(scores) == {"sac"}
    np.testing.assert_array_equal(scores["sac"], [[k, 10 + k, 20 + k] for k in range(5)])


def test_the_curves_legend_names_every_learner_with_a_curve_on_any_panel(tmp_path):
    """TQC with runs on the first two settings only is in the legend (it was left out when the
    legend was the last panel's), with its K on each setting and a dash where it has none."""
    from baselines.leaderboard_report import by_panel, curve_labels, plot_curves
    from baselines.learners import STATE_SETTINGS

    def point(setting, learner, budget, runs):
        return {"setting": setting, "learner": learner, "budget": budget, "runs": runs,
                "normalised": 0.5, "low": 0.4, "high": 0.6,
                "cpu_s_median": budget / 1e3}  # fmt: skip

    curves = [point(s, "sac", b, 10 if j < 2 else 5) for j, s in enumerate(STATE_SETTINGS)
              for b in (10_000, 1_000_000)]  # fmt: skip
    curves += [point(s, "tqc", b, 5) for s in STATE_SETTINGS[:2] for b in (10_000, 1_000_000)]
    labels = curve_labels(by_panel(curves), list(STATE_SETTINGS))
    assert labels == {"sac": "SAC (K=10/10/5)", "tqc": "TQC (K=5/5/–)"}
    plot_curves(curves, tmp_path / "curves.png")  # the legend takes the handles of every panel
    assert (tmp_path / "curves.png").stat().st_size > 0


def test_the_iqm_is_taken_per_stage_and_never_pools_the_memory_settings_with_the_state_ones():
    """ARS on both stages has one IQM per stage, each scipy's 25%-trimmed mean of the run scores
    of that stage's settings only; SAC, on the state settings only, has the state one alone."""
    from types import SimpleNamespace

    import numpy as np
    from scipy import stats as sps

    from baselines.leaderboard_report import curve_rows, iqm_label
    from baselines.learners import BUDGETS, MEMORY_SETTINGS, STATE_SETTINGS

    rng = np.random.default_rng(3)

    def runs(centre):
        return [SimpleNamespace(episodes={"normalised": centre + rng.normal(0, 0.05, 50),
                                          "fall": np.zeros(50, bool)})
                for _ in range(5)]  # fmt: skip

    evals, facts = {}, []
    for learner, settings in (("ars", STATE_SETTINGS + MEMORY_SETTINGS), ("sac", STATE_SETTINGS)):
        for j, s in enumerate(settings):
            for b in BUDGETS:
                evals[(s, learner, b)] = runs(0.9 - 0.02 * j if s in STATE_SETTINGS else 0.1 * j)
                facts.append({"setting": s, "learner": learner, "budget": str(b), "cpu_s": "1"})
    iqm = {(r["setting"], r["learner"], r["budget"]): r for r in curve_rows(evals, facts)
           if r["setting"].startswith("IQM")}  # fmt: skip
    assert {k[:2] for k in iqm} == {(iqm_label("state"), "ars"), (iqm_label("memory"), "ars"),
                                    (iqm_label("state"), "sac")}  # fmt: skip
    for stage, settings in (("state", STATE_SETTINGS), ("memory", MEMORY_SETTINGS)):
        means = [r.episodes["normalised"].mean() for s in settings
                 for r in evals[(s, "ars", BUDGETS[-1])]]  # fmt: skip
        got = iqm[(iqm_label(stage), "ars", BUDGETS[-1])]
        assert got["normalised"] == pytest.approx(sps.trim_mean(means, 0.25), abs=1e-12)
        assert got["runs"] == 5 * len(settings)


def test_the_study_differences_are_the_shipped_rl_zoo3_file_against_the_studys_settings():
    """PPO's differences are the shipped rl-zoo3 file's values against baselines.train's, with
    SB3's documented defaults (PPO: batch_size 64, use_sde False; its policy: log_std_init 0)
    where the file leaves a key out."""
    import yaml

    from baselines.leaderboard_report import study_differences
    from baselines.learners import zoo_file
    from baselines.train import HYPERPARAMS, N_ENVS

    zoo = yaml.safe_load(zoo_file("ppo").read_text())["swaygym/QuietStanding-v0"]
    ours = HYPERPARAMS["ppo"]
    assert study_differences("ppo") == {
        "n_envs": (zoo["n_envs"], N_ENVS["ppo"]),
        "gamma": (zoo["gamma"], ours["gamma"]),
        "learning_rate": (zoo["learning_rate"], ours["learning_rate"]),
        "batch_size": (64, ours["batch_size"]),
        "use_sde": (zoo["use_sde"], False),
        "log_std_init": (0.0, ours["policy_kwargs"]["log_std_init"]),
    }


def _done_run(runs: Path, learner: str, k: int, normalised: float, setting="QuietStanding/0ms"):
    """A finished run directory as ``train_job`` leaves it: ``done.json`` and ``episodes.csv``."""
    import csv
    import json

    from baselines.learners import EPISODE_COLUMNS, setting_dir

    run = runs / setting_dir(setting) / learner / f"seed{k}"
    run.mkdir(parents=True)
    budgets = {"1000000": {"timesteps": 1_000_000, "cpu_s": 100.0 + k, "wall_s": 60.0}}
    result = {"budgets": budgets, "seed": 7 + k, "n_envs": 4}
    (run / "done.json").write_text(json.dumps({"result": result}))
    with open(run / "episodes.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=EPISODE_COLUMNS, extrasaction="ignore")
        w.writeheader()
        w.writerows(_episodes(learner, k, [normalised] * 200, setting=setting))


def test_collect_keeps_the_gathered_runs_it_has_no_directory_for_only_when_asked(tmp_path):
    import pandas as pd

    from baselines.leaderboard_report import collect

    out = tmp_path / "docs"
    _done_run(tmp_path / "first", "ppo", 0, 0.5)
    _done_run(tmp_path / "first", "ppo", 1, 0.6)
    assert collect(tmp_path / "first", out) == (2, 0, 400)
    _done_run(tmp_path / "later", "ppo", 1, 0.9)  # ppo k = 1 again, trained anew
    _done_run(tmp_path / "later", "a2c", 0, 0.7)
    assert collect(tmp_path / "later", out, keep_gathered=True) == (2, 1, 600)
    runs, eps = pd.read_csv(out / "runs.csv"), pd.read_csv(out / "episodes.csv")
    assert sorted(zip(runs["learner"], runs["k"], runs["cpu_s"], strict=True)) == [
        ("a2c", 0, 100.0), ("ppo", 0, 100.0), ("ppo", 1, 101.0)]  # fmt: skip
    means = eps.groupby(["learner", "k"])["normalised"].agg(["mean", "size"])
    assert means.loc[("ppo", 0)].tolist() == [0.5, 200]
    assert means.loc[("ppo", 1)].tolist() == [0.9, 200]  # the later run, not both
    assert means.loc[("a2c", 0)].tolist() == [0.7, 200]
    assert collect(tmp_path / "later", out) == (2, 0, 400)  # without it: what is under runs
    runs = pd.read_csv(out / "runs.csv")
    assert sorted(zip(runs["learner"], runs["k"], strict=True)) == [("a2c", 0), ("ppo", 1)]


def test_a_recheck_of_some_settings_keeps_the_other_settings_rows(tmp_path, capsys):
    import pandas as pd

    from baselines.leaderboard_report import RECHECK_COLUMNS, main, recheck

    out = tmp_path / "out"
    out.mkdir()
    (out / "table.csv").write_text("setting,arm,runs\n")
    (out / "pairs.csv").write_text("setting,a,b,difference,low,high,sign,verdict\n")
    kept = {"setting": "ForwardSway/0ms", "what": "ppo - a2c", "runs": 5, "unseen": 0.1,
            "unseen_low": 0.05, "unseen_high": 0.15, "published": 0.12, "published_low": 0.07,
            "published_high": 0.17, "verdict": "ppo above a2c", "held": True}  # fmt: skip
    gone = kept | {"setting": "QuietStanding/58ms"}
    pd.DataFrame([gone, kept], columns=RECHECK_COLUMNS).to_csv(out / "recheck.csv", index=False)
    # QuietStanding/58ms is rechecked: no model of it under runs, so its old row goes
    assert recheck(tmp_path / "runs", out, ["QuietStanding/58ms"]) == [
        {k: str(v) for k, v in kept.items()}]  # fmt: skip
    again = pd.read_csv(out / "recheck.csv")
    assert again["setting"].tolist() == ["ForwardSway/0ms"] and bool(again["held"][0])
    # the command line counts the kept verdict, read back as text, with the new ones
    args = ["recheck", "--runs", str(tmp_path / "runs"), "--out", str(out)]
    assert main([*args, "--settings", "QuietStanding/58ms"]) == 0
    assert "1 of 1 paired verdicts held" in capsys.readouterr().out
    with pytest.raises(ValueError, match="'Nowhere/0ms' is not one of protocol v2's"):
        recheck(tmp_path / "runs", out, ["Nowhere/0ms"])


def test_the_gap_to_the_expert_is_read_beside_the_experts_lead_over_lqr():
    from baselines.leaderboard_report import _gap_lines

    # the learner is 0.2 below LQR and 0.204 below the expert: the expert leads LQR by 0.004
    rows = [{"setting": "QuietStanding/58ms", "vs_lqr": "-0.2", "vs_expert": "-0.204"}]
    (text,) = [line for line in _gap_lines(rows) if line]
    assert "QuietStanding/58ms 0.004 of the normalised scale" in text


def test_the_runs_left_are_costed_at_the_stages_own_median_or_at_the_other_stages_scaled():
    from baselines.leaderboard_report import _stage_status

    def run(learner, setting, cpu):
        return {"learner": learner, "setting": setting, "cpu_s": str(cpu)}

    state, memory = "QuietStanding/0ms", "QuietStanding/58ms"
    finals = [run("sac", state, 100), run("sac", state, 200),  # no memory run: median 150 s
              run("ars", state, 10), run("ars", memory, 20),  # memory / state = 2
              run("tqc", state, 30), run("tqc", memory, 30),  # memory / state = 1
              run("td3", memory, 360)]  # fmt: skip
    _, left = _stage_status(finals, ["sac", "td3"], [memory])
    # SAC: 5 runs at 150 s times the median ratio 1.5 = 225 s a run, 1125 s in all
    assert left[0].startswith("SAC 5 runs (about 0.3 CPU-hours at 225 s a run")
    assert "median ratio of the 2 learners timed on both" in left[0]
    # TD3 has its own memory run (360 s): its 4 runs left take 4 × 360 s = 0.4 CPU-hours
    want = "TD3 4 runs (about 0.4 CPU-hours at 360 s a run, its median on these settings)"
    assert left[1] == want


def test_the_cpu_seconds_are_set_beside_each_learners_median_on_both_stages():
    from baselines.leaderboard_report import FINAL, _machine_lines

    def run(learner, setting, cpu, budget=FINAL):
        return {"learner": learner, "setting": setting, "cpu_s": str(cpu), "budget": str(budget)}

    facts = [run("ars", "QuietStanding/0ms", 10), run("ars", "ForwardSway/0ms", 20),
             run("ars", "QuietStanding/58ms", 45), run("ars", "QuietStanding/58ms", 5, 10**5),
             run("sac", "QuietStanding/0ms", 700),
             run("sac", "QuietStanding/0ms", 1050)]  # fmt: skip
    text = _machine_lines(facts)[1]
    # ARS: median 15 s at 10⁶ on the state settings, 45 s on the memory one, 3.0 times; the run
    # at 10⁵ is not a run's cost; SAC has no memory run and is not named
    assert "ARS, 15 s on the state settings and 45 s on the memory ones (3.0×)." in text
    assert text.count("s on the state settings") == 1
    # the widest spread within one learner and setting at 10⁶ is SAC's 1050 / 700 s; ARS's run
    # at 10⁵ (5 s beside 45 s) is not counted
    assert "differ by up to 1.5× (SAC on QuietStanding/0ms)." in text
