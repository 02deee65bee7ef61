"""RecurrentPPO's LSTM policy (sb3-contrib) with each minibatch's LSTM pass run as one call.

sb3-contrib's ``RecurrentActorCriticPolicy._process_sequence`` steps the LSTM one time step at a
time, in Python, whenever a minibatch holds an episode start, so as to reset the LSTM state
there. Its rollout buffer cuts the sequences at every episode start (``create_sequencers``: a
sequence begins at an episode start, an env change or the minibatch's first step), so within a
padded sequence a start can only be the first step. Zeroing the initial state of the sequences
that begin with a start and running the LSTM over the whole padded batch at once is then the
same computation, in one call rather than one per time step. :class:`SequenceLstmPolicy` does
that, and falls back to sb3-contrib's loop for a start inside a sequence (which that buffer never
makes). During rollout collection (sequences of one step) it is sb3-contrib's pass exactly.

Why it matters here: PPO's rollouts of 1,024 steps hold the end of almost every 1,000-step
episode, so nearly every minibatch took the loop. With it RecurrentPPO trained 20x slower than
PPO on this 2-core machine (149 s against 7.3 s for 32,768 env steps of PushRecovery, 16 envs,
one thread: ~110,000 LSTM calls per rollout); see docs/sensing.md for the figures after.
"""

from __future__ import annotations

import torch as th
from sb3_contrib.common.recurrent.policies import RecurrentActorCriticPolicy
from torch import nn

__all__ = ["SequenceLstmPolicy"]


class SequenceLstmPolicy(RecurrentActorCriticPolicy):
    """sb3-contrib's ``MlpLstmPolicy`` with the LSTM run once per minibatch (module docstring)."""

    # sb3-contrib annotates its return as tuple[Tensor, Tensor], but returns (output, (h, c)),
    # as this override does: hence the ignore.
    @staticmethod
    def _process_sequence(  # type: ignore[override]
        features: th.Tensor,
        lstm_states: tuple[th.Tensor, th.Tensor],
        episode_starts: th.Tensor,
        lstm: nn.LSTM,
    ) -> tuple[th.Tensor, tuple[th.Tensor, th.Tensor]]:
        n_seq = lstm_states[0].shape[1]
        starts = episode_starts.reshape((n_seq, -1)).swapaxes(0, 1)
        if th.any(starts[1:] != 0.0):  # a start inside a sequence: sb3-contrib's step loop
            return RecurrentActorCriticPolicy._process_sequence(  # type: ignore[return-value]
                features, lstm_states, episode_starts, lstm
            )
        keep = (1.0 - starts[0]).view(1, n_seq, 1)  # reset where a sequence starts an episode
        sequence = features.reshape((n_seq, -1, lstm.input_size)).swapaxes(0, 1)
        output, states = lstm(sequence, (keep * lstm_states[0], keep * lstm_states[1]))
        return th.flatten(output.transpose(0, 1), start_dim=0, end_dim=1), states
