"""Augmented Random Search with its candidates batched (baselines/ars.py): each candidate's return
is that of its linear policy run alone through the protocol's evaluation (LQR's law written as
W = −K diag(s) returns LQR's returns, which also checks the frame's conversion that
:func:`baselines.ars.gain` inverts)."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("sb3_contrib")

import torch as th  # noqa: E402
from swaygym.benchmark.evaluate import evaluate  # noqa: E402
from swaygym.controllers import ConstantController, LQRController  # noqa: E402

from baselines.ars import BatchedARS, gain  # noqa: E402
from baselines.train import make_env  # noqa: E402

TASK = "QuietStanding"


def _model(n_envs: int, episodes: int) -> BatchedARS:
    env = make_env(TASK, n_envs, seed=0)
    return BatchedARS(
        "LinearPolicy", env, n_delta=1, n_eval_episodes=episodes, seed=0, device="cpu"
    )


def test_each_candidate_returns_what_its_policy_scores_alone():
    model = _model(4, 2)
    frame = model.env.unwrapped.reference_frame
    lqr = LQRController.for_task(TASK, symmetric=True)
    w_lqr = -lqr.k * frame.scale[None, :]  # b = W z with z = (x - x_e) / s: W = -K diag(s)
    weights = th.as_tensor(np.stack([w_lqr.ravel(), np.zeros(w_lqr.size)]), dtype=th.float32)
    _, callback = model._setup_learn(total_timesteps=1)  # what learn() sets up first
    model.env.seed(0)  # the next reset (the candidates') starts envs 0..3 from seeds 0..3
    returns = model.evaluate_candidates(weights, callback, None).numpy()
    # candidate 0 (LQR's law) on envs 0, 1 (seeds 0, 1); candidate 1 (u = u_ref) on seeds 2, 3
    alone = evaluate(lqr, TASK, seeds=[0, 1], progress=False).episodes["return"].sum()
    const = evaluate(ConstantController.for_task(TASK, symmetric=True), TASK, seeds=[2, 3],
                     progress=False).episodes  # fmt: skip
    assert const["fall"].all()
    np.testing.assert_allclose(returns, [alone, const["return"].sum()], rtol=1e-4)
    # and gain() reads LQR's K back from its W
    np.testing.assert_allclose(gain(w_lqr, frame.scale), lqr.k, rtol=1e-12)
    # every env steps until the last episode (LQR's, 1000 steps) ends
    assert model.num_timesteps == 4 * 1000


def test_the_env_count_must_match_the_candidates():
    with pytest.raises(ValueError, match="needs 2 n_delta n_eval_episodes = 4 envs, not 3"):
        _model(3, 2)


def test_random_search_writes_its_run(tmp_path):
    from baselines import random_search

    k_lqr = LQRController.for_task(TASK, symmetric=True).k
    names = ["theta", "omega", "l_mg", "l_sol", "a_mg", "a_sol"]
    r = random_search.Result(TASK, 0, 128, names=names)
    r.curve = [(1, 1280, 0.5, 1.0, 100, 0.15), (2, 2560, 1.0, 2.0, 0, 0.99)]
    r.stood, r.test_falls, r.test_score, r.test_normalised = True, 0, 0.99, 0.98
    r.lqr_dev_falls, r.lqr_test_falls, r.lqr_test_score = 0, 0, 0.993
    r.k_ars, r.k_lqr = 0.5 * k_lqr, k_lqr
    md = random_search.write(tmp_path, [r], "1.00, 1.00, 1.00")
    assert f"| {TASK} | 0 | yes (0) | 2 | 2,560 | 1 | 2 | 0/20 (0) | 0.9900 (0.9930) |" in md
    rows = (tmp_path / f"gain_{TASK}.csv").read_text().splitlines()
    assert rows[0] == "muscle,state,k_ars,k_lqr,ratio"
    assert len(rows) == 1 + 2 * 6 and rows[1].startswith("mg,theta,") and rows[1].endswith(",0.5")
