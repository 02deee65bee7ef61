"""Ray RLlib on SwayGym (:mod:`swaygym.rllib`, :mod:`baselines.rllib`).

Runs where ``ray[rllib]`` is installed: ``.ci/rllib``'s venv, with RLlib's pinned Gymnasium
(1.2.2 for ray 2.54-2.61); skipped in the machine's Python, which has ray without the extra.

- The EnvRunners' env is SwayGym's own vector env (one Rust batch), not a SyncVectorEnv, in a
  remote EnvRunner and on a two-node cluster with one EnvRunner per node; PPO trains on it.
- The config: the module-prefixed id that a fresh process can make, the batch's threads from the
  EnvRunner's CPUs, clear errors for bad input.
- The agent: :class:`swaygym.rllib.RLlibAgent` on the evaluation protocol reproduces the
  constant-excitation controller when its policy's mean is a constant offset, samples with the
  configured initial σ, and survives save and load.
"""

import math
import os
import subprocess
import sys

import gymnasium as gym
import numpy as np
import pytest

pytest.importorskip("ray.rllib", reason="needs ray[rllib] (the .ci/rllib venv)")

import ray  # noqa: E402
import torch  # noqa: E402
from ray.rllib.algorithms.ppo import PPOConfig  # noqa: E402
from ray.rllib.algorithms.sac import SACConfig  # noqa: E402
from swaygym.controllers import ConstantController  # noqa: E402
from swaygym.rllib import (  # noqa: E402
    SAMPLE_TIME,
    RLlibAgent,
    SwayPPOModule,
    env_name,
    load_agent,
    ppo_module_spec,
    rllib_config,
    save_agent,
)
from swaygym.vector import SwayVectorEnv  # noqa: E402

from baselines.evaluate import rollout  # noqa: E402

ENV_ID = "swaygym/QuietStanding-v0"
#: A tiny PPO iteration: two iterations sample at least 2 × 256 env steps.
TINY = {"train_batch_size_per_learner": 256, "minibatch_size": 128, "num_epochs": 1}


def tiny_config(**kwargs):
    config = rllib_config(ENV_ID, num_envs_per_env_runner=4, symmetric=True, **kwargs)
    return config.training(**TINY).debugging(seed=0, log_level="ERROR")


def facts_of_runner():
    """A function that tells what a test needs to know about an EnvRunner's env, computed inside
    that EnvRunner (a nested function, which Ray pickles by value: the EnvRunners cannot import
    this test module)."""

    def facts(runner):
        env = runner.env.unwrapped
        batch = getattr(env, "batch", None)
        return {
            "cls": type(env),
            "sync": isinstance(env, gym.vector.SyncVectorEnv),
            "num_envs": env.num_envs,
            "num_threads": None if batch is None else batch.num_threads,
            "autoreset_mode": env.metadata.get("autoreset_mode"),
            "obs_space": env.single_observation_space,
            "pid": os.getpid(),
            "node": ray.get_runtime_context().get_node_id(),
        }

    return facts


def runner_facts(algo):
    """:func:`facts_of_runner` of each remote EnvRunner of ``algo``."""
    return algo.env_runner_group.foreach_env_runner(facts_of_runner(), local_env_runner=False)


@pytest.fixture(scope="module")
def local_ray():
    if ray.is_initialized():
        ray.shutdown()
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    yield
    ray.shutdown()


# --- the config --------------------------------------------------------------------------------


def test_env_name_prefixes_the_module():
    for given in ("QuietStanding", ENV_ID, f"swaygym:{ENV_ID}"):
        assert env_name(given) == "swaygym:swaygym/QuietStanding-v0"
    assert env_name("PushRecovery") == "swaygym:swaygym/PushRecovery-v0"


def test_the_prefixed_id_is_known_in_a_fresh_process_and_the_plain_one_is_not():
    """What an EnvRunner process sees: Gymnasium imports ``swaygym`` for the prefixed id."""
    code = (
        "import gymnasium as gym\n"
        "env = gym.make_vec({id!r}, 2, vectorization_mode='vector_entry_point')\n"
        "print(type(env).__name__, gym.__version__)\n"
    )
    env = {**os.environ, "PYTHONWARNINGS": "ignore"}
    done = subprocess.run(
        [sys.executable, "-c", code.format(id=env_name(ENV_ID))],
        capture_output=True,
        text=True,
        env=env,
        check=True,
    )
    assert done.stdout.split()[0] == "SwayVectorEnv"
    assert done.stdout.split()[1] == gym.__version__
    plain = subprocess.run(
        [sys.executable, "-c", code.format(id=ENV_ID)], capture_output=True, text=True, env=env
    )
    assert plain.returncode != 0
    assert "NamespaceNotFound" in plain.stderr or "NameNotFound" in plain.stderr


def test_config_sets_the_native_batch_with_the_runners_cpus_as_threads():
    config = rllib_config(ENV_ID, num_env_runners=3, num_envs_per_env_runner=32)
    assert config.env == "swaygym:swaygym/QuietStanding-v0"
    assert config.gym_env_vectorize_mode == "vector_entry_point"
    assert (config.num_env_runners, config.num_envs_per_env_runner) == (3, 32)
    assert config.env_config == {"reference_frame": True, "num_threads": 1}
    # The floor of the CPUs, at least one thread.
    assert rllib_config(ENV_ID, num_cpus_per_env_runner=2.5).env_config["num_threads"] == 2
    assert rllib_config(ENV_ID, num_cpus_per_env_runner=0.5).env_config["num_threads"] == 1
    assert rllib_config(ENV_ID, num_cpus_per_env_runner=3).num_cpus_per_env_runner == 3
    # A single SwayEnv (sync mode) takes no num_threads.
    sync = rllib_config(ENV_ID, vectorize_mode="sync", reference_frame=False, obs_delay=0.02)
    assert sync.gym_env_vectorize_mode == "sync"
    assert sync.env_config == {"reference_frame": False, "obs_delay": 0.02}
    # PPO gets the SB3-like start; the config passed in is left alone.
    base = PPOConfig()
    config = rllib_config(ENV_ID, base, log_std_init=-2.0)
    assert config.rl_module_spec.module_class is SwayPPOModule
    assert config.rl_module_spec.model_config["log_std_init"] == -2.0
    assert base.env is None


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"env_id": "swaygym/Nope-v0"}, "'swaygym/Nope-v0' is not a SwayGym id"),
        ({"vectorize_mode": "async"}, "vectorize_mode = 'async'"),
        ({"num_env_runners": -1}, "num_env_runners = -1"),
        ({"num_envs_per_env_runner": 0}, "num_envs_per_env_runner = 0"),
        ({"num_envs_per_env_runner": 2.5}, "num_envs_per_env_runner = 2.5"),
        ({"num_cpus_per_env_runner": 0}, "num_cpus_per_env_runner = 0"),
        ({"num_cpus_per_env_runner": math.nan}, "num_cpus_per_env_runner = nan"),
        ({"num_threads": 4}, "num_threads = 4"),
        ({"config": SACConfig()}, "log_std_init = -1.0 sets up PPO's module; SACConfig"),
    ],
)
def test_config_rejects_bad_input(kwargs, match):
    kwargs = {"env_id": ENV_ID, **kwargs}
    with pytest.raises(ValueError, match=match):
        rllib_config(**kwargs)


def test_module_spec_rejects_bad_input():
    with pytest.raises(ValueError, match="log_std_init = inf"):
        ppo_module_spec(log_std_init=math.inf)
    with pytest.raises(ValueError, match=r"hiddens = \(64, 0\)"):
        ppo_module_spec(hiddens=(64, 0))


# --- the agent ---------------------------------------------------------------------------------


def frame_module(bias=(0.0, 0.0), log_std_init=-1.0):
    """A :class:`SwayPPOModule` for QuietStanding's frame spaces whose mean is ``bias``."""
    env = gym.make(ENV_ID, reference_frame=True)
    spec = ppo_module_spec(log_std_init=log_std_init)
    spec.observation_space, spec.action_space = env.observation_space, env.action_space
    module = spec.build()
    last = [m for m in module.pi.net.modules() if isinstance(m, torch.nn.Linear)][-1]
    with torch.no_grad():
        last.weight.zero_()
        last.bias.copy_(torch.as_tensor(bias))
    return module


@pytest.mark.parametrize("bias", [(0.0, 0.0), (0.04, -0.03)])
def test_agent_with_a_constant_offset_is_the_constant_controller(bias):
    """Mean b whatever the observation: the excitation is u_ref + b, which is
    :class:`ConstantController` at the task's equilibrium excitation plus b."""
    agent = RLlibAgent(frame_module(bias), ENV_ID)
    base = ConstantController.for_task("QuietStanding", symmetric=True)
    ctrl = ConstantController(base.u + np.asarray(bias), base.n_states, symmetric=True)
    ours = rollout(agent, "QuietStanding", range(3), episode_steps=150)
    theirs = rollout(ctrl, "QuietStanding", range(3), episode_steps=150)
    np.testing.assert_allclose(ours.excitation, theirs.excitation, rtol=0, atol=1e-6)
    np.testing.assert_allclose(ours.theta, theirs.theta, rtol=0, atol=1e-9)
    np.testing.assert_array_equal(ours.length, theirs.length)


def test_agent_samples_with_the_initial_sigma():
    """deterministic=False draws b ~ N(mean, exp(log_std_init)²): its median is the mean and its
    84th percentile one σ above (above u = 0, where the frame clips, below u = 1)."""
    agent = RLlibAgent(frame_module(log_std_init=-1.0), ENV_ID)
    obs = np.tile(agent.frame.o_ref, (20_000, 1))
    torch.manual_seed(0)
    actions, _ = agent.predict(obs, deterministic=False)
    b = (actions.astype(np.float64) + 1.0) / 2.0 - agent.frame.u_ref
    assert actions.shape == (20_000, 2)
    np.testing.assert_allclose(np.median(b, axis=0), 0.0, atol=0.01)
    np.testing.assert_allclose(np.quantile(b, 0.8413, axis=0), math.exp(-1.0), atol=0.015)
    deterministic, _ = agent.predict(obs[:5])
    u_ref = np.broadcast_to(agent.frame.u_ref, deterministic.shape)
    np.testing.assert_allclose((deterministic + 1.0) / 2.0, u_ref, atol=1e-6)


# --- RLlib: remote EnvRunners ------------------------------------------------------------------


def test_remote_env_runner_trains_on_the_native_batch(local_ray, tmp_path):
    algo = tiny_config(num_env_runners=1).build_algo()
    try:
        results = [algo.train() for _ in range(2)]
        (facts,) = runner_facts(algo)
        assert facts["cls"] is SwayVectorEnv
        assert not facts["sync"]
        assert facts["pid"] != os.getpid()  # a remote EnvRunner, its own process
        assert facts["num_envs"] == 4
        assert facts["num_threads"] == 1  # one CPU per EnvRunner
        assert facts["autoreset_mode"] is gym.vector.AutoresetMode.NEXT_STEP
        assert facts["obs_space"] == gym.spaces.Box(-30.0, 30.0, (6,), np.float32)
        assert results[-1]["training_iteration"] == 2
        assert (
            results[-1]["num_env_steps_sampled_lifetime"]
            >= 2 * TINY["train_batch_size_per_learner"]
        )
        assert results[-1]["env_runners"][SAMPLE_TIME] > 0
        # The trained module, saved and loaded, acts as the one in memory.
        path = save_agent(algo, tmp_path / "agent", ENV_ID, obs_delay=0.0)
        obs = gym.make_vec(ENV_ID, 8, symmetric=True).reset(seed=3)[0]
        expected, _ = RLlibAgent(algo.get_module(), ENV_ID).predict(obs)
        loaded, _ = load_agent(path).predict(obs)
        np.testing.assert_array_equal(loaded, expected)
    finally:
        algo.stop()


def test_sync_mode_gives_gymnasiums_sync_vector_env(local_ray):
    """The counterpart: the same check tells the native batch from SyncVectorEnv."""
    algo = tiny_config(num_env_runners=1, vectorize_mode="sync").build_algo()
    try:
        (facts,) = runner_facts(algo)
        assert facts["sync"]
        assert facts["cls"] is gym.vector.SyncVectorEnv
        assert facts["num_envs"] == 4
    finally:
        algo.stop()


@pytest.mark.slow
def test_two_node_cluster_one_env_runner_per_node():
    from ray.cluster_utils import Cluster

    if ray.is_initialized():
        ray.shutdown()
    cluster = Cluster(initialize_head=True, head_node_args={"num_cpus": 1})
    try:
        cluster.add_node(num_cpus=1)
        cluster.wait_for_nodes()
        ray.init(address=cluster.address, log_to_driver=False)
        nodes = {n["NodeID"] for n in ray.nodes() if n["Alive"]}
        assert len(nodes) == 2
        algo = tiny_config(num_env_runners=2).build_algo()
        try:
            results = [algo.train() for _ in range(2)]
            facts = runner_facts(algo)
            assert {f["node"] for f in facts} == nodes  # one EnvRunner on each node
            assert all(f["cls"] is SwayVectorEnv and f["num_threads"] == 1 for f in facts)
            assert results[-1]["training_iteration"] == 2
        finally:
            algo.stop()
    finally:
        ray.shutdown()
        cluster.shutdown()


# --- the harness -------------------------------------------------------------------------------


def test_bench_table_gives_medians_and_their_ratio():
    from baselines.rllib import bench_table

    rates = {("vector_entry_point", 16): [300.0, 100.0, 200.0], ("sync", 16): [100.0, 50.0, 80.0]}
    row = bench_table(rates).splitlines()[-1]
    assert row == "| 16 | 200 | 80 | 2.50× |"


@pytest.mark.parametrize(
    ("argv", "match"),
    [
        (["--task", "Nope"], "--task 'Nope'"),
        (["--num-envs", "0"], "--num-envs 0"),
        (["--seeds", "1"], "--seeds 1"),
        (["--address", "auto", "--num-cpus", "2"], "--num-cpus is for a local Ray"),
        (["--load", "/nonexistent/agent"], "--load '/nonexistent/agent'"),
        (["--num-env-runners", "9", "--num-cpus", "2"], "--num-env-runners 9: a local Ray"),
    ],
)
def test_command_rejects_bad_options(argv, match, capsys):
    from baselines.rllib import main

    with pytest.raises(SystemExit) as exc:
        main(argv)
    assert exc.value.code == 2
    assert match in capsys.readouterr().err


@pytest.mark.slow
def test_command_quick_run_writes_the_agents_row_beside_lqr(tmp_path):
    """``python -m baselines.rllib --quick``: results.csv in baselines.compare's format, the LQR
    row equal to the evaluation protocol's own numbers for LQR on the same seeds."""
    import csv

    from baselines.compare import controllers, summarize_metrics
    from baselines.evaluate import metrics
    from baselines.rllib import NAME, main

    if ray.is_initialized():
        ray.shutdown()
    assert main(["--quick", "--num-cpus", "2", "--out", str(tmp_path)]) == 0
    with open(tmp_path / "results.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert list(rows[0]) == ["task", "controller", "metric", "mean", "ci_low", "ci_high", "n"]
    table = {(r["controller"], r["metric"]): r for r in rows}
    lqr = rollout(controllers("QuietStanding")["lqr"], "QuietStanding", range(4), symmetric=True)
    expected = summarize_metrics(metrics(lqr))
    for metric in ("fall", "return", "rms_sway_deg"):
        assert float(table[("lqr", metric)]["mean"]) == expected[metric][0]
    assert table[(NAME, "fall")]["n"] == "4"
    assert (tmp_path / "QuietStanding" / NAME / "run.json").exists()
    assert "| rllib_ppo |" in (tmp_path / "results.md").read_text()
