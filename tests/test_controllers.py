"""Model-based controllers (swaygym.controllers) behind SB3's predict interface.

The closed-loop checks run 20 envs of QuietStanding-v0 (env i seeded i) for 1000 steps (10 s, the
episode length) and count the envs whose episode terminated (fell). Reference values come from
swaygym.Model.equilibrium, swaygym.lqr and swaygym.SwitchingLaw directly, not from the module.
"""

import gymnasium as gym
import numpy as np
import pytest
import swaygym
from stable_baselines3.common.evaluation import evaluate_policy
from stable_baselines3.common.vec_env import VecMonitor
from swaygym.sb3 import make_vec_env

ENV_ID = "swaygym/QuietStanding-v0"
N_SEEDS = 20
STEPS = 1000
DELAY = 0.058  # s, the thesis's feedback delay (§7.2.4)

#: Task -> (variant, reference activation, observation length), from docs/environments.md's task
#: table.
TASKS = {
    "QuietStanding": ("MG+SOL", 0.13, 6),
    "QuietStandingSoleus": ("SOL", 0.23, 4),
    "ForwardSway": ("MG+SOL", 0.52, 7),
    "PushRecovery": ("MG+SOL", 0.13, 6),
}

CONTROLLERS = {
    "lqr": lambda: swaygym.LQRController.for_task(ENV_ID),
    "lqr_no_omega": lambda: swaygym.LQRController.for_task(ENV_ID, drop=("omega",)),
    "constant": lambda: swaygym.ConstantController.for_task(ENV_ID),
    "switching_ga_fit": lambda: swaygym.SwitchingController.for_task(ENV_ID, law="ga_fit"),
}


def rollout(controller, n=N_SEEDS, steps=STEPS, **env_kwargs):
    """First-episode outcome of each env over ``steps`` steps: (fell, return), env i seeded i."""
    envs = gym.make_vec(ENV_ID, num_envs=n, vectorization_mode="vector_entry_point", **env_kwargs)
    obs, _ = envs.reset(seed=0)
    done = np.zeros(n, dtype=bool)
    fell = np.zeros(n, dtype=bool)
    ret = np.zeros(n)
    for _ in range(steps):
        action, _ = controller.predict(obs)
        assert action.dtype == np.float32 and action.shape == (n, 2)
        obs, reward, terminated, truncated, _ = envs.step(action)
        ret += np.where(done, 0.0, reward)
        fell |= terminated & ~done
        done |= terminated | truncated
    envs.close()
    assert done.all() or steps < STEPS, "every first episode ends within max_steps"
    return fell, ret


@pytest.fixture(scope="module")
def outcomes():
    """Rollouts of every controller without delay, computed once."""
    return {name: rollout(make()) for name, make in CONTROLLERS.items()}


@pytest.mark.parametrize(
    ("name", "falls"),
    [("lqr", 0), ("lqr_no_omega", N_SEEDS), ("constant", N_SEEDS), ("switching_ga_fit", 0)],
)
def test_falls_over_20_seeds(outcomes, name, falls):
    """LQR and the Ch. 6 switching law never fall; no-θ̇ LQR and the open loop always do."""
    fell, ret = outcomes[name]
    assert fell.sum() == falls
    if falls == 0:
        # A standing step pays between 0.3 and 1 (docs/environments.md), near 1 close to the
        # reference.
        assert ret.min() > 0.98 * STEPS


@pytest.mark.parametrize("name", ["lqr", "switching_ga_fit"])
def test_falls_with_the_thesis_delay(name):
    """With the 58 ms observation delay LQR and the switching law still stand on every seed."""
    fell, ret = rollout(CONTROLLERS[name](), obs_delay=DELAY)
    assert fell.sum() == 0
    assert ret.min() > 0.98 * STEPS


@pytest.mark.parametrize(
    ("task", "kind"),
    [
        (task, kind)
        for task in TASKS
        for kind in ("lqr", "switching", "constant")
        if not (kind == "switching" and TASKS[task][0] == "SOL")  # no MG to gate
    ],
)
def test_predict_shapes_dtype_and_bounds(task, kind):
    make = {
        "lqr": swaygym.LQRController.for_task,
        "switching": swaygym.SwitchingController.for_task,
        "constant": swaygym.ConstantController.for_task,
    }[kind]
    envs = gym.make_vec(f"swaygym/{task}-v0", num_envs=5, vectorization_mode="vector_entry_point")
    obs, _ = envs.reset(seed=3)
    space = envs.single_action_space
    ctrl = make(task)
    rng = np.random.default_rng(0)
    # Observations far from the reference too: the clip must hold the action inside the space.
    lo, hi = envs.single_observation_space.low, envs.single_observation_space.high
    wild = rng.uniform(lo, hi, size=(7, lo.shape[0])).astype(np.float32)
    for batch in (obs, wild):
        actions, state = ctrl.predict(batch, state=None, episode_start=np.ones(len(batch)))
        assert state is None
        assert actions.shape == (len(batch), space.shape[0]) and actions.dtype == np.float32
        assert all(space.contains(a) for a in actions)
        single, _ = ctrl.predict(batch[0])
        assert single.shape == space.shape and single.dtype == np.float32
        np.testing.assert_array_equal(single, actions[0])
    envs.close()


@pytest.mark.parametrize("task", list(TASKS))
def test_lqr_at_the_reference_gives_the_reference_excitation(task):
    variant, activation, obs_dim = TASKS[task]
    eq = swaygym.Model(variant).equilibrium(activation)
    obs = np.zeros(obs_dim, dtype=np.float32)
    obs[: eq.state.shape[0]] = eq.state
    if obs_dim > eq.state.shape[0]:
        obs[-1] = eq.state[0]  # ForwardSway's target angle
    ctrl = swaygym.LQRController.for_task(task)
    action, _ = ctrl.predict(obs)
    # float32 rounding of the state (fibre lengths ~ 0.04 m) times gains of O(10^3).
    np.testing.assert_allclose(action, eq.excitation, atol=2e-4)
    np.testing.assert_allclose(ctrl.u_e, eq.excitation, rtol=0, atol=1e-12)
    np.testing.assert_allclose(ctrl.x_e, eq.state, rtol=0, atol=1e-12)


def test_lqr_law_gain_and_ablation_columns():
    """K is the LQR gain for Q = I, R = I (swaygym.lqr); u = clip(u_e − K(x − x_e)); drop zeroes
    exactly the named columns."""
    model = swaygym.Model("MG+SOL")
    eq = model.equilibrium(0.13)
    a, b = model.linearize(eq.state, eq.excitation, branch="activation")
    k = swaygym.lqr(a, b, 2.0 * np.eye(6), 0.5 * np.eye(2))
    ctrl = swaygym.LQRController.for_task("QuietStanding", q=2.0, r=0.5)
    np.testing.assert_allclose(ctrl.k, k, rtol=1e-12)
    rng = np.random.default_rng(1)
    x = eq.state + rng.normal(0, 1, (10, 6)) * [0.003, 0.02, 1e-4, 1e-4, 0.01, 0.01]
    expected = np.clip(eq.excitation - (x - eq.state) @ k.T, 0, 1)
    np.testing.assert_allclose(ctrl.excitation(x), expected, rtol=1e-12, atol=1e-12)

    no_omega = swaygym.LQRController.for_task("QuietStanding", drop=("omega",))
    no_la = swaygym.LQRController.for_task("QuietStanding", drop=("l_", "a_"))
    full = swaygym.LQRController.for_task("QuietStanding")
    assert np.all(no_omega.k[:, 1] == 0) and np.array_equal(
        np.delete(no_omega.k, 1, axis=1), np.delete(full.k, 1, axis=1)
    )
    assert np.all(no_la.k[:, 2:] == 0) and np.array_equal(no_la.k[:, :2], full.k[:, :2])
    with pytest.raises(ValueError, match="theta_dot"):
        swaygym.LQRController.for_task("QuietStanding", drop=("theta_dot",))


def test_explicit_constructor():
    x_e, u_e = np.array([0.1, 0.0]), np.array([0.5])
    ctrl = swaygym.LQRController(x_e, u_e, [[10.0, 1.0]])
    action, _ = ctrl.predict(np.array([[0.11, 0.0], [0.1, -0.2]], dtype=np.float32))
    np.testing.assert_allclose(action[:, 0], [0.4, 0.7], atol=1e-6)
    with pytest.raises(ValueError, match="shape"):
        swaygym.LQRController(x_e, u_e, np.ones((2, 2)))
    with pytest.raises(ValueError, match="shape"):
        ctrl.predict(np.zeros((3, 1), dtype=np.float32))


def test_symmetric_mapping():
    plain = swaygym.LQRController.for_task(ENV_ID)
    sym = swaygym.LQRController.for_task(ENV_ID, symmetric=True)
    envs = gym.make_vec(ENV_ID, num_envs=4, vectorization_mode="vector_entry_point", symmetric=True)
    from_space = swaygym.SwitchingController.for_task(ENV_ID, action_space=envs.single_action_space)
    assert sym.symmetric and from_space.symmetric and not plain.symmetric
    obs, _ = envs.reset(seed=0)
    obs = np.concatenate([obs, obs * np.float32(1.05)])
    u, _ = plain.predict(obs)
    a, _ = sym.predict(obs)
    np.testing.assert_allclose(a, 2 * u - 1, atol=1e-6)
    assert np.all((a >= -1) & (a <= 1))
    # The env maps (a + 1) / 2 back: the same rollout as the plain controller on a plain env.
    _, sym_ret = rollout(sym, n=4, steps=300, symmetric=True)
    _, ret = rollout(plain, n=4, steps=300)
    np.testing.assert_allclose(sym_ret, ret, rtol=1e-5)
    c = swaygym.ConstantController.for_task(ENV_ID, symmetric=True)
    np.testing.assert_allclose(c.predict(obs[0])[0], 2 * c.u - 1, atol=1e-6)
    envs.close()


def test_switch_is_eq_6_1_about_the_reference_and_gates_only_the_mg():
    ctrl = swaygym.SwitchingController.for_task(ENV_ID, law="table_b3")
    lqr = swaygym.LQRController.for_task(ENV_ID)
    law = swaygym.SwitchingLaw.table_b3()
    theta_ref = swaygym.Model("MG+SOL").equilibrium(0.13).state[0]
    rng = np.random.default_rng(2)
    obs = np.tile(ctrl.x_e, (200, 1))
    obs[:, 0] += rng.normal(0, 0.005, 200)
    obs[:, 1] = rng.normal(0, 0.02, 200)
    obs = obs.astype(np.float32)
    s = ctrl.switch(obs)
    expected = [law(float(o[0]), float(o[1]), theta_ref) for o in obs]
    assert s.shape == (200,)
    np.testing.assert_array_equal(s, expected)
    assert 0 < s.mean() < 1
    assert ctrl.switch(obs[0]) == expected[0]
    u, _ = ctrl.predict(obs)
    u_lqr, _ = lqr.predict(obs)
    np.testing.assert_array_equal(u[:, 1], u_lqr[:, 1])
    np.testing.assert_array_equal(u[:, 0], u_lqr[:, 0] * s.astype(np.float32))
    assert np.all(lqr.switch(obs) == 1)
    ga = swaygym.SwitchingController.for_task(ENV_ID)
    assert (ga.law.kp, ga.law.kd, ga.law.theta0) == (1.264, 1.57, -0.0011)
    with pytest.raises(ValueError, match="MG"):
        swaygym.SwitchingController.for_task("swaygym/QuietStandingSoleus-v0")
    with pytest.raises(ValueError, match="law"):
        swaygym.SwitchingController.for_task(ENV_ID, law="thesis")


def test_constant_holds_the_equilibrium_excitation():
    ctrl = swaygym.ConstantController.for_task("ForwardSway")
    eq = swaygym.Model("MG+SOL").equilibrium(0.52)
    obs = np.random.default_rng(3).uniform(0, 0.1, (6, 7)).astype(np.float32)
    action, _ = ctrl.predict(obs)
    np.testing.assert_allclose(action, np.tile(eq.excitation, (6, 1)), atol=1e-7)
    with pytest.raises(ValueError, match="7 components"):
        ctrl.predict(obs[:, :6])


def test_drop_in_for_evaluate_policy():
    """SB3's evaluate_policy runs the controller, and its returns are the env rollout's."""
    ctrl = swaygym.LQRController.for_task(ENV_ID)
    venv = VecMonitor(make_vec_env(ENV_ID, 4, seed=0))
    rewards, lengths = evaluate_policy(
        ctrl, venv, n_eval_episodes=4, deterministic=True, return_episode_rewards=True
    )
    assert lengths == [STEPS] * 4
    _, ret = rollout(ctrl, n=4)
    np.testing.assert_allclose(sorted(rewards), sorted(ret), rtol=1e-5)
    mean, std = evaluate_policy(ctrl, venv, n_eval_episodes=4)
    assert mean > 0.98 * STEPS
    venv.close()


def test_per_env_references_and_gains_act_as_one_controller_per_env():
    # two envs, each with its own reference and gain: row j is env j's own law, worked by hand
    x_e = np.array([[0.1, 0.0], [0.2, 0.0]])
    u_e = np.array([[0.5], [0.3]])
    k = np.array([[[10.0, 1.0]], [[5.0, 0.0]]])
    ctrl = swaygym.LQRController(x_e, u_e, k)
    u = ctrl.excitation(np.array([[0.11, 0.0], [0.1, -0.2]]))
    np.testing.assert_allclose(u[:, 0], [0.5 - 10.0 * 0.01, 0.3 - 5.0 * (-0.1)], atol=1e-12)
    shared = swaygym.LQRController(x_e, u_e, [[10.0, 1.0]])  # one gain, repeated
    np.testing.assert_allclose(shared.k[1], [[10.0, 1.0]])
    with pytest.raises(ValueError, match="2 envs"):
        ctrl.predict(np.zeros((3, 2), dtype=np.float32))
    with pytest.raises(ValueError, match="n_envs"):
        swaygym.LQRController(x_e, u_e[:1], k)
    gated = swaygym.SwitchingController(x_e, u_e, k, "ga_fit")
    np.testing.assert_allclose(gated.theta_ref, [0.1, 0.2])
    law = swaygym.SwitchingLaw.ga_fit()
    obs = np.array([[0.1, -1.0], [0.2, 1.0]])  # θ at each reference: the sign of θ̇ decides
    s = gated.switch(obs)
    want = [float(law.kp * -law.theta0 + law.kd * w >= 0.0) for w in (-1.0, 1.0)]
    np.testing.assert_array_equal(s, want)
