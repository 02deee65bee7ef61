"""`swaygym.recurrent.SequenceLstmPolicy` computes what sb3-contrib's `MlpLstmPolicy` computes:
on the minibatches of a real rollout that holds episode starts (where sb3-contrib steps its LSTM
one time step at a time), the values, log-probabilities and entropies of both policies, with the
same weights, agree to float32 rounding; and during rollout collection the actions are equal."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("sb3_contrib")

import torch as th  # noqa: E402
from sb3_contrib import RecurrentPPO  # noqa: E402
from sb3_contrib.common.recurrent.policies import RecurrentActorCriticPolicy  # noqa: E402
from swaygym.recurrent import SequenceLstmPolicy  # noqa: E402
from swaygym.sb3 import make_vec_env  # noqa: E402


def _model():
    env = make_vec_env("swaygym/PushRecovery-v0", 4, seed=3, max_steps=60, num_threads=1)
    kwargs = {"lstm_hidden_size": 16, "net_arch": [16]}
    model = RecurrentPPO(
        SequenceLstmPolicy, env, n_steps=128, batch_size=64, n_epochs=1, seed=0,
        device="cpu", policy_kwargs=kwargs,
    )  # fmt: skip
    model.learn(512)
    reference = RecurrentActorCriticPolicy(
        env.observation_space, env.action_space, lambda _: 3e-4, **kwargs
    )
    reference.load_state_dict(model.policy.state_dict())
    return model, reference


def test_training_pass_is_sb3_contribs():
    model, reference = _model()
    starts_inside = 0
    for batch in model.rollout_buffer.get(batch_size=64):
        starts_inside += int(batch.episode_starts[1:].sum())
        with th.no_grad():
            ours = model.policy.evaluate_actions(
                batch.observations, batch.actions, batch.lstm_states, batch.episode_starts
            )
            theirs = reference.evaluate_actions(
                batch.observations, batch.actions, batch.lstm_states, batch.episode_starts
            )
        for a, b in zip(ours, theirs, strict=True):
            np.testing.assert_allclose(a.numpy(), b.numpy(), rtol=1e-5, atol=1e-6)
    assert starts_inside > 0  # episodes of 60 steps end inside rollouts of 128: the loop ran


def test_collection_pass_is_sb3_contribs_exactly():
    model, reference = _model()
    obs = model.env.reset()
    state_ours = state_theirs = None
    starts = np.ones(4, dtype=bool)
    for _ in range(70):  # across an episode end (60 steps)
        a, state_ours = model.policy.predict(obs, state_ours, starts, deterministic=True)
        b, state_theirs = reference.predict(obs, state_theirs, starts, deterministic=True)
        np.testing.assert_array_equal(a, b)
        obs, _, dones, _ = model.env.step(a)
        starts = dones
