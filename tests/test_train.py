"""The agents' frame and the saved-model round trip of ``baselines.train``.

Expected values come from the model's own definition of an equilibrium (its residual is zero
there, so holding its excitation keeps the body still without a disturbance), from the SB3
model's predictions before saving, and from the frame's stated formulas, not from printed output.
"""

import json

import numpy as np
import pytest
import swaygym
import swaygym.sb3
from stable_baselines3 import PPO

from baselines.train import (
    OBS_CLIP,
    OBS_SCALE,
    AgentFrame,
    AgentFrameVecEnv,
    load,
    make_env,
    train,
)


def _frame(task="QuietStanding"):
    venv = swaygym.sb3.make_vec_env(f"swaygym/{task}-v0", 1, seed=0, symmetric=True)
    return AgentFrame.for_task(task, list(venv.batch.obs_names)), venv


def test_reference_state_is_the_origin_and_zero_action_its_excitation():
    frame, _ = _frame()
    eq = swaygym.Model("MG+SOL").equilibrium(0.13)
    np.testing.assert_array_equal(frame.observation(eq.state), np.zeros(6, dtype=np.float32))
    u = (frame.env_action(np.zeros(2)) + 1.0) / 2.0
    np.testing.assert_allclose(u, eq.excitation, atol=1e-7)


def test_scales_are_the_documented_physical_ones():
    frame, _ = _frame("ForwardSway")
    eq = swaygym.Model("MG+SOL").equilibrium(0.52)
    one = np.radians(0.5)
    obs = np.array(eq.state.tolist() + [eq.state[0]]) + np.array(
        [one, np.radians(2.0), 5e-4, 5e-4, 0.05, 0.05, -one]
    )
    np.testing.assert_allclose(frame.observation(obs), [1, 1, 1, 1, 1, 1, -1], rtol=1e-6)
    assert OBS_SCALE["theta"] == pytest.approx(np.pi / 360)
    far = frame.observation(obs + 1.0)
    assert far.max() == OBS_CLIP


def test_actions_are_offsets_clipped_into_the_excitation_range():
    frame, _ = _frame()
    u_ref = frame.u_ref
    u = (frame.env_action(np.array([[0.1, -0.1], [1.0, -1.0], [5.0, -5.0]])) + 1.0) / 2.0
    np.testing.assert_allclose(u[0], u_ref + [0.1, -0.1], atol=1e-7)
    np.testing.assert_allclose(u[1], [1.0, 0.0], atol=1e-7)
    np.testing.assert_allclose(u[2], [1.0, 0.0], atol=1e-7)


def test_a_fresh_episode_starts_at_the_reference_but_for_its_lean():
    # QuietStanding starts at the reference equilibrium with θ + N(0, 0.2°) (src/task.rs).
    env = make_env("QuietStanding", n_envs=64, seed=0)
    z = env.reset()
    assert np.abs(z[:, 1:]).max() < 1e-4  # θ̇, fibre lengths, activations: the reference
    lean = z[:, 0] * 0.5  # degrees
    assert 0.12 < lean.std() < 0.28 and abs(lean.mean()) < 0.08


def test_wrapper_rejects_the_unit_action_space_and_maps_terminal_observations():
    frame, _ = _frame()
    plain = swaygym.sb3.make_vec_env("swaygym/QuietStanding-v0", 1, seed=0)
    with pytest.raises(ValueError, match="symmetric"):
        AgentFrameVecEnv(plain, frame)
    env = make_env("QuietStanding", n_envs=2, seed=3)
    env.reset()
    for _ in range(400):  # the constant reference excitation falls within ~2 s
        _, _, dones, infos = env.step(np.zeros((2, 2), dtype=np.float32))
        if dones.any():
            i = int(np.flatnonzero(dones)[0])
            term = infos[i]["terminal_observation"]
            assert term.dtype == np.float32 and np.abs(term).max() <= OBS_CLIP
            # the fall left θ at least 2° from the reference: 4 or more units of 0.5°
            assert abs(term[0]) >= 4.0
            return
    pytest.fail("the constant excitation did not fall in 4 s")


def test_saved_model_predicts_as_before_saving(tmp_path):
    path = train("ppo", "QuietStanding", 2048, seed=1, run_dir=tmp_path, n_envs=2, progress=False)
    frame = AgentFrame.from_json(json.loads((path.parent / "frame.json").read_text()))
    model = PPO.load(path, device="cpu")
    loaded = load(path)
    obs = np.asarray(swaygym.sb3.make_vec_env("swaygym/QuietStanding-v0", 4, seed=5).reset())
    raw, _ = model.predict(frame.observation(obs), deterministic=True)
    act, _ = loaded.predict(obs)
    np.testing.assert_array_equal(act, frame.env_action(raw))
    assert act.shape == (4, 2) and act.dtype == np.float32
    (path.parent / "frame.json").unlink()
    with pytest.raises(FileNotFoundError, match="frame.json"):
        load(path)


@pytest.mark.parametrize("algo, steps", [("ppo", 2048), ("sac", 2400)])
def test_training_with_the_same_seed_gives_the_same_weights(tmp_path, algo, steps):
    # SAC's 2400 steps pass its 2000 learning_starts, so gradient steps are taken and compared.
    import torch
    from stable_baselines3 import SAC

    cls = {"ppo": PPO, "sac": SAC}[algo]
    weights = []
    for k in range(2):
        path = train(
            algo,
            "QuietStanding",
            steps,
            seed=4,
            run_dir=tmp_path / str(k),
            n_envs=2,
            progress=False,
        )
        weights.append(cls.load(path, device="cpu").policy.state_dict())
    assert weights[0].keys() == weights[1].keys()
    for key in weights[0]:
        assert torch.equal(weights[0][key], weights[1][key]), key
    other = train(
        algo, "QuietStanding", steps, seed=5, run_dir=tmp_path / "other", n_envs=2, progress=False
    )
    changed = cls.load(other, device="cpu").policy.state_dict()
    assert any(not torch.equal(weights[0][k], changed[k]) for k in changed)
