"""The delay-compensated LQR and the LQG (swaygym.controllers, swaygym.estimation) against
control-theory facts and the env's own timing.

- the delay line's reading of the state (whole steps and the interpolated fraction) is the env's;
- the zero-order hold is scipy's ``cont2discrete``; the disturbance column is the model's own
  (a finite difference of ``Model.derivatives`` in T_d);
- on the linear discrete model with the delay, the delay-compensated closed loop and the LQG
  without noise reproduce the undelayed LQR closed loop's trajectory to round-off (also for a
  C with more channels than states and a delay of their own each);
- the steady-state Kalman gain and error covariances agree with scipy's solution of the filter
  Riccati equation to 1e-8, and the filter's P solves it (residual) with a stable error loop;
- predict: vectorised and single observations, episode starts, the memory as SB3's state,
  bad input named; on the nonlinear env at 58 ms no NaN, and without delay the compensation is
  the LQR itself.
"""

import gymnasium as gym
import numpy as np
import pytest
import scipy.linalg
import scipy.signal
import swaygym
from swaygym import controllers as ctl
from swaygym.benchmark.evaluate import evaluate
from swaygym.controllers import (
    ControllerMemory,
    DelayCompensatedLQRController,
    LQGController,
    LQRController,
)
from swaygym.estimation import DelayedModel, delay_steps, discretize

DT = 0.01
#: The thesis's feedback delay (s, §7.2.4), a fractional 5.8 control steps.
DELAY = 0.058
#: A realistic per-state sensor noise (rad, rad/s, m, m, activation, activation).
NOISE = np.array([1e-3, 1e-2, 1e-4, 1e-4, 1e-2, 1e-2])


def rel(a, b):
    return float(np.linalg.norm(np.asarray(a) - np.asarray(b)) / np.linalg.norm(b))


# --- the env's timing and the model -------------------------------------------------------------


@pytest.mark.parametrize("delay", [0.0, 0.03, DELAY, 0.07])
def test_delay_steps_read_the_state_as_the_env_does(delay):
    batch = swaygym.Batch("QuietStanding", 1, obs_delay=delay, disturbance_std=0.0)
    obs, _ = batch.reset(seed=3)
    states = [batch.state()[0].copy()]
    observed = [obs[0, :6].astype(np.float64)]
    for k in range(12):
        obs, *_ = batch.step(np.array([[0.2 + 0.02 * k, 0.3]]))
        states.append(batch.state()[0].copy())
        observed.append(obs[0, :6].astype(np.float64))
    d, f = delay_steps(delay, DT)
    for k, o in enumerate(observed):

        def x(j):
            return states[max(j, 0)]

        expected = (1.0 - f) * x(k - d) + f * x(k - d - 1)
        np.testing.assert_allclose(o, expected, rtol=1e-6, atol=1e-7)


def test_zero_order_hold_is_scipys_and_the_disturbance_column_the_models():
    _, model, eq, a, b, e, _ = ctl._design("QuietStanding", 1.0, 1.0, None, None)
    h = 1e-3  # N m: the derivatives are linear in T_d
    fd = (
        model.derivatives(eq.state, eq.excitation, h)
        - model.derivatives(eq.state, eq.excitation, -h)
    ) / (2 * h)
    np.testing.assert_allclose(e[:, 0], fd, rtol=1e-9, atol=1e-12)
    ad, bd, ed = discretize(a, b, e, DT)
    sys = scipy.signal.cont2discrete((a, np.hstack([b, e]), np.eye(6), 0.0), DT, "zoh")
    np.testing.assert_allclose(ad, sys[0], rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(np.hstack([bd, ed]), sys[1], rtol=1e-12, atol=1e-14)


# --- exactness on the linear delayed model -------------------------------------------------------


def linear_closed_loop(ctrl, x0, x_e, u_e, ad, bd, steps, c=None, delays=None):
    """The linear plant δx_{k+1} = A_d δx_k + B_d (u_k − u_e) under ``ctrl``, observed as the env's
    delay line (x_j = x_0 for j < 0) through rows of ``c`` with per-row ``delays`` (s; no C: the
    state, undelayed). The plant applies the float64 value of ctrl's float32 action."""
    xs = [np.asarray(x0, dtype=np.float64) - x_e]
    cm = np.eye(len(x_e)) if c is None else c
    tau = np.zeros(cm.shape[0]) if delays is None else np.asarray(delays)
    for k in range(steps):
        y = np.empty(cm.shape[0])
        for i in range(cm.shape[0]):
            d, f = delay_steps(float(tau[i]), DT)
            old = (1.0 - f) * xs[max(k - d, 0)] + f * xs[max(k - d - 1, 0)]
            y[i] = cm[i] @ (old + x_e)
        action, _ = ctrl.predict(y[None, :], episode_start=np.array([k == 0]))
        u = action[0].astype(np.float64)
        xs.append(ad @ xs[-1] + bd @ (u - u_e))
    return np.array(xs)


@pytest.mark.parametrize("task", ["QuietStanding", "PushRecovery"])
@pytest.mark.parametrize("delay", [DELAY, 0.05, 0.03, 0.0])
def test_compensation_recovers_the_undelayed_loop_on_the_linear_model(task, delay):
    lqr = LQRController.for_task(task)
    ad, bd, _ = discretize(*ctl._design(task, 1.0, 1.0, None, None)[3:6], DT)
    x0 = lqr.x_e.copy()
    x0[0] += 0.02  # lean forward 1.1°
    x0[1] += 0.05  # rad/s
    undelayed = linear_closed_loop(lqr, x0, lqr.x_e, lqr.u_e, ad, bd, 200)
    assert np.ptp(undelayed[:, 0]) > 0.01  # it moves
    for cls in (DelayCompensatedLQRController, LQGController):
        ctrl = cls.for_task(task, obs_delay=delay)
        delayed = linear_closed_loop(
            ctrl, x0, lqr.x_e, lqr.u_e, ad, bd, 200, delays=np.full(6, delay)
        )
        scale = np.abs(undelayed).max(axis=0)
        assert np.max(np.abs(delayed - undelayed) / scale) < 1e-9, cls.__name__


def test_compensation_is_exact_for_channels_with_delays_of_their_own():
    """The plug-in for an observation model: more channels than states, each with its delay."""
    _, _, eq, a, b, e, k = ctl._design("QuietStanding", 1.0, 1.0, None, None)
    rng = np.random.default_rng(0)
    c = np.vstack([np.eye(6), rng.normal(size=(2, 6))])
    delays = np.array([0.058, 0.02, 0.0, 0.035, 0.058, 0.01, 0.044, 0.03])
    model = DelayedModel.of(a, b, e, DT, delays, c=c)
    assert model.depth == 6
    lqr = LQRController(eq.state, eq.excitation, k)
    x0 = eq.state + np.array([0.02, 0.05, 0, 0, 0, 0])
    undelayed = linear_closed_loop(lqr, x0, eq.state, eq.excitation, model.ad, model.bd, 150)
    for ctrl in (
        DelayCompensatedLQRController(eq.state, eq.excitation, k, model),
        LQGController(eq.state, eq.excitation, k, model, 0.0, 0.0),
    ):
        delayed = linear_closed_loop(
            ctrl, x0, eq.state, eq.excitation, model.ad, model.bd, 150, c=c, delays=delays
        )
        scale = np.abs(undelayed).max(axis=0)
        assert np.max(np.abs(delayed - undelayed) / scale) < 1e-9, type(ctrl).__name__


def test_partial_channels_are_refused_by_the_compensation_only():
    _, _, eq, a, b, e, k = ctl._design("QuietStanding", 1.0, 1.0, None, None)
    model = DelayedModel.of(a, b, e, DT, DELAY, c=np.eye(6)[:2])  # θ and θ̇ alone
    with pytest.raises(ValueError, match="do not determine the 6 states"):
        DelayCompensatedLQRController(eq.state, eq.excitation, k, model)
    lqg = LQGController(eq.state, eq.excitation, k, model, [1e-3, 1e-2], 0.64)
    assert lqg.filter.spectral_radius() < 1.0


# --- the filter Riccati equation -----------------------------------------------------------------


@pytest.mark.parametrize(
    ("task", "delay", "noise"),
    [("QuietStanding", DELAY, NOISE), ("PushRecovery", 0.03, 1e-4), ("QuietStanding", 0.0, NOISE)],
)
def test_kalman_gain_and_covariance_are_scipys(task, delay, noise):
    kf = LQGController.for_task(task, obs_delay=delay, obs_noise=noise).filter
    p = scipy.linalg.solve_discrete_are(kf.f.T, kf.h.T, kf.w, kf.r)
    gain = p @ kf.h.T @ np.linalg.inv(kf.h @ p @ kf.h.T + kf.r)
    sigma = p - gain @ kf.h @ p
    assert rel(kf.p, p) < 1e-8
    assert rel(kf.gain, gain) < 1e-8
    assert rel(kf.sigma, sigma) < 1e-8


@pytest.mark.parametrize("noise", [0.0, NOISE])
def test_filter_covariance_solves_its_riccati_equation(noise):
    lqg = LQGController.for_task("PushRecovery", obs_delay=DELAY, obs_noise=noise)
    kf = lqg.filter
    assert kf.residual() < 1e-10
    assert kf.spectral_radius() < 1.0
    assert np.linalg.eigvalsh(kf.p).min() > -1e-12 * np.abs(kf.p).max()
    # the disturbance torque's prediction variance is at least its innovation's, σ²(1 − φ²)
    assert kf.p[-1, -1] >= kf.w[-1, -1] * (1 - 1e-12)
    np.testing.assert_allclose(lqg.filter.w[-1, -1], 0.64**2 * (1 - np.exp(-2 * DT / 0.2)))


def test_filter_error_covariance_is_the_error_it_makes():
    """On the linear model with its noises, the filtering error's sample covariance is Σ."""
    lqg = LQGController.for_task("QuietStanding", obs_delay=DELAY, obs_noise=NOISE)
    kf, n_env, steps = lqg.filter, 400, 600
    rng = np.random.default_rng(1)
    size = kf.f.shape[0]
    z = rng.multivariate_normal(np.zeros(size), kf.p, size=n_env, method="eigh")
    z_hat = np.zeros_like(z)  # the prior mean, with the prior covariance P
    errors = []
    noise_std = np.sqrt(np.diag(kf.r))
    w_std = np.sqrt(np.diag(kf.w))
    for k in range(steps):
        y = z @ kf.h.T + rng.normal(size=(n_env, len(noise_std))) * noise_std
        z_hat = z_hat + (y - z_hat @ kf.h.T) @ kf.gain.T
        if k >= 100:
            errors.append(z - z_hat)
        z = z @ kf.f.T + rng.normal(size=(n_env, size)) * w_std
        z_hat = z_hat @ kf.f.T
    err = np.concatenate(errors)
    for j in (0, 1, size - 1):  # θ, θ̇ and the disturbance torque
        assert np.var(err[:, j]) == pytest.approx(kf.sigma[j, j], rel=0.05)


# --- predict -------------------------------------------------------------------------------------


@pytest.mark.parametrize("cls", [DelayCompensatedLQRController, LQGController])
def test_predict_batches_restarts_and_passes_its_memory(cls):
    ctrl = cls.for_task("QuietStanding", obs_delay=DELAY, symmetric=True)
    envs = gym.make_vec(
        "swaygym/QuietStanding-v0", 3, vectorization_mode="vector_entry_point",
        obs_delay=DELAY, symmetric=True,
    )  # fmt: skip
    obs, _ = envs.reset(seed=0)
    for _ in range(20):
        action, mem = ctrl.predict(obs)
        obs, *_ = envs.step(action)
    assert isinstance(mem, ControllerMemory) and mem.n_envs == 3
    assert action.shape == (3, 2) and action.dtype == np.float32
    # the memory passed as SB3's state: the same action as the controller's own memory
    again, _ = ctrl.predict(obs, state=mem)
    ctrl.memory = mem
    np.testing.assert_array_equal(again, ctrl.predict(obs)[0])
    # an episode start forgets the env's past: as a fresh controller on that observation
    start = np.array([False, True, False])
    restarted, _ = ctrl.predict(obs, state=mem, episode_start=start)
    fresh, _ = cls.for_task("QuietStanding", obs_delay=DELAY, symmetric=True).predict(obs[1])
    assert fresh.shape == (2,)
    np.testing.assert_array_equal(restarted[1], fresh)
    assert not np.array_equal(restarted[0], fresh)
    np.testing.assert_array_equal(restarted[[0, 2]], again[[0, 2]])
    with pytest.raises(ValueError, match="memory has 3"):
        ctrl.predict(obs[:2], state=mem)
    with pytest.raises(ValueError, match="episode_start has shape"):
        ctrl.predict(obs, episode_start=[True])
    with pytest.raises(TypeError, match="ControllerMemory"):
        ctrl.predict(obs, state=(np.zeros(3),))
    with pytest.raises(TypeError, match="call predict"):
        ctrl.excitation(obs)
    ctrl.reset()
    assert ctrl.memory is None
    envs.close()


def test_without_delay_the_compensation_is_the_lqr():
    lqr = LQRController.for_task("PushRecovery", symmetric=True)
    comp = DelayCompensatedLQRController.for_task("PushRecovery", symmetric=True)
    batch = swaygym.Batch("PushRecovery", 4, symmetric=True)
    obs, _ = batch.reset(seed=5)
    for _ in range(200):
        a, _ = lqr.predict(obs)
        np.testing.assert_array_equal(comp.predict(obs)[0], a)
        obs, *_ = batch.step(a)


@pytest.mark.parametrize("cls", [DelayCompensatedLQRController, LQGController])
def test_for_env_reads_the_envs_settings(cls):
    env = gym.make(
        "swaygym/PushRecovery-v1", obs_delay=0.03, obs_noise=1e-3, disturbance_std=0.3,
        symmetric=True,
    )  # fmt: skip
    ctrl = cls.for_env(env)
    assert ctrl.task == "PushRecovery" and ctrl.symmetric
    np.testing.assert_array_equal(ctrl.model.delay, np.full(6, 0.03))
    if cls is LQGController:
        np.testing.assert_array_equal(ctrl.obs_noise, np.full(6, 1e-3))
        assert ctrl.disturbance_std == 0.3 and ctrl.disturbance_tau == 0.2
    with pytest.raises(ValueError, match="reference frame"):
        cls.for_env(gym.make("swaygym/QuietStanding-v0", reference_frame=True))
    with pytest.raises(ValueError, match="randomize"):
        cls.for_env(gym.make("swaygym/QuietStanding-v0", randomize=True))
    with pytest.raises(TypeError, match="not a swaygym env"):
        cls.for_env(object())


def test_bad_settings_are_named():
    with pytest.raises(ValueError, match="delay = -0.01 s"):
        DelayCompensatedLQRController.for_task("QuietStanding", obs_delay=-0.01)
    with pytest.raises(ValueError, match="dt = 0.0"):
        LQGController.for_task("QuietStanding", dt=0.0)
    with pytest.raises(ValueError, match="obs_noise has shape"):
        LQGController.for_task("QuietStanding", obs_noise=[0.1, 0.2])
    with pytest.raises(ValueError, match=r"obs_noise = \[-1"):
        LQGController.for_task("QuietStanding", obs_noise=-1.0)
    with pytest.raises(ValueError, match="disturbance_std = nan N m"):
        LQGController.for_task("QuietStanding", disturbance_std=float("nan"))
    with pytest.raises(ValueError, match="disturbance_tau = 0.0 s"):
        LQGController.for_task("QuietStanding", disturbance_tau=0.0)
    with pytest.raises(ValueError, match="delay has shape"):
        DelayedModel.of(np.eye(2), np.ones((2, 1)), np.ones((2, 1)), DT, [0.0, 0.1, 0.2])


# --- the nonlinear env ---------------------------------------------------------------------------


@pytest.mark.parametrize("task", ["QuietStanding", "PushRecovery"])
def test_on_the_env_at_58_ms_nothing_is_nan(task):
    for cls in (DelayCompensatedLQRController, LQGController):
        ctrl = cls.for_task(task, obs_delay=DELAY, symmetric=True)
        ev = evaluate(ctrl, task, DELAY, seeds=range(20), progress=False)
        for key in ("return", "effort"):
            assert np.all(np.isfinite(ev.episodes[key])), (cls.__name__, key)
        stood = ~ev.episodes["fall"]
        assert np.all(np.isfinite(ev.episodes["rms_sway_deg"][stood]))


# --- the sensory channels ------------------------------------------------------------------------

CHANNELS = ("theta", "omega", "l_mg", "l_sol", "v_mg", "v_sol", "f_mg", "f_sol")


def test_sensory_map_is_the_envs_channels_to_first_order():
    """The controllers' linearised map y ≈ y_e + C δx against the core's own channels: a
    sensory env without delay or noise observes its reset state (``batch.state()``), which
    lies 0.1-0.3° off the reference. θ, θ̇ and l_m are states (exact); a tendon force is a
    smooth function of (θ, l_m), so its error is second order: far below the increment."""
    sensors = {c: {"delay": 0.0, "noise": 0.0} for c in CHANNELS}
    ctrl = LQGController.for_task("QuietStanding", observation="sensory", sensors=sensors)
    c, y_e, x_e = ctrl.model.c, ctrl.y_e, ctrl.x_e
    assert c.shape == (8, 6) and ctrl.obs_dim == 10  # 8 channels and the efference copy
    np.testing.assert_array_equal(ctrl.model.delay, np.zeros(8))
    batch = swaygym.Batch("QuietStanding", 1, observation="sensory", sensors=sensors)
    reference = batch.reference_observation()[0][:8]
    for seed in range(5):
        obs = np.asarray(batch.reset(seed=seed)[0], dtype=np.float64).reshape(-1)[:8]
        x = np.asarray(batch.state(), dtype=np.float64).reshape(-1)
        assert abs(x[0] - x_e[0]) > 1e-4  # a real excursion
        increment = c @ (x - x_e)
        observed = obs - reference
        np.testing.assert_allclose(y_e, reference)
        exact = [0, 1, 2, 3]  # θ, θ̇, l_mg, l_sol: float32 rounding of the observation only
        np.testing.assert_allclose(observed[exact], increment[exact], atol=1e-8)
        for i in (6, 7):  # the tendon forces (N)
            assert abs(observed[i] - increment[i]) < 0.05 * abs(increment[i]) + 1e-3


def test_sensory_controllers_read_the_channels_settings():
    sensors = {"omega": None, "theta": {"delay": 0.05, "noise": 0.01}}
    env = gym.make("swaygym/PushRecovery-v1", observation="sensory", sensors=sensors)
    ctrl = LQGController.for_env(env)
    assert ctrl.model.p == 7 and ctrl.obs_dim == env.observation_space.shape[0] == 9
    assert ctrl.model.delay[0] == 0.05 and ctrl.obs_noise[0] == 0.01
    defaults = {f["name"]: f for f in swaygym._core.task_facts()["PushRecovery"]["sensors"]}
    np.testing.assert_array_equal(
        ctrl.model.delay[1:], [defaults[c]["delay"] for c in CHANNELS[2:]]
    )
    comp = DelayCompensatedLQRController.for_env(env)
    np.testing.assert_array_equal(comp.model.delay, ctrl.model.delay)
    with pytest.raises(ValueError, match="do not determine the 6 states"):
        DelayCompensatedLQRController.for_env(env, channels="states")  # 3 channels: refused
    with pytest.raises(ValueError, match="obs_delay = 0.058"):
        LQGController.for_task("QuietStanding", observation="sensory", obs_delay=0.058)
    with pytest.raises(ValueError, match="sensors and channels apply"):
        LQGController.for_task("QuietStanding", sensors={"theta": None})
    with pytest.raises(ValueError, match="observation = 'vision'"):
        LQGController.for_task("QuietStanding", observation="vision")
    with pytest.raises(ValueError, match="nose"):
        LQGController.for_task("QuietStanding", observation="sensory", sensors={"nose": None})


def test_the_filter_reads_the_channels_it_is_given():
    """``channels="states"`` reads θ, θ̇ and the fibre lengths, wherever they sit in the
    observation: the filter sees those columns alone (the others may be anything)."""
    env = gym.make("swaygym/QuietStanding-v0", observation="sensory", sensors={"omega": None})
    ctrl = LQGController.for_env(env, channels="states")
    names = env.unwrapped.obs_names
    assert [names[i] for i in ctrl.columns] == ["theta", "l_mg", "l_sol"]
    np.testing.assert_array_equal(np.abs(ctrl.model.c).sum(axis=1), np.ones(3))
    obs, _ = env.reset(seed=0)
    other = obs.copy()
    other[[i for i in range(len(names)) if i not in ctrl.columns]] += 1.0
    a, _ = ctrl.predict(obs, episode_start=[True])
    b, _ = LQGController.for_env(env, channels="states").predict(other, episode_start=[True])
    np.testing.assert_array_equal(a, b)
    with pytest.raises(ValueError, match="'omega'"):
        LQGController.for_env(env, channels=["theta", "omega"])
    with pytest.raises(ValueError, match="channels apply"):
        LQGController.for_task("QuietStanding", channels="states")
