"""Ray RLlib on SwayGym: the native Rust batch on every EnvRunner, the agents' frame, an agent.

RLlib's new API stack builds each EnvRunner's env with ``gymnasium.make_vec(config.env,
num_envs_per_env_runner, vectorization_mode=config.gym_env_vectorize_mode, **env_config)``.
:func:`rllib_config` fills an ``AlgorithmConfig`` so that this gives SwayGym's own vector env
(:class:`swaygym.vector.SwayVectorEnv`, one Rust batch; ``"vector_entry_point"``, ray >= 2.52),
in the agents' frame (:mod:`swaygym.frame`) if asked:

>>> from swaygym.rllib import rllib_config
>>> config = rllib_config("swaygym/QuietStanding-v0", num_env_runners=2)  # doctest: +SKIP
>>> algo = config.build_algo()  # doctest: +SKIP
>>> algo.train()  # doctest: +SKIP

What it sets, and why:

- ``config.env`` is ``"swaygym:swaygym/<Task>-v0"``. Every EnvRunner is its own process (on
  any node), where the plain id is unknown until something imports ``swaygym``; Gymnasium's
  ``"module:id"`` form imports the module first, which registers the ids. (Another way, for a
  config built by hand: ``ray.init(runtime_env={"worker_process_setup_hook":
  "swaygym.register_envs"})``.)
- ``gym_env_vectorize_mode="vector_entry_point"`` (or ``"sync"``: Gymnasium's ``SyncVectorEnv``
  over single :class:`swaygym.envs.SwayEnv`, for comparison). The envs autoreset in
  ``NEXT_STEP`` mode and say so in ``metadata["autoreset_mode"]``, as RLlib expects; their
  dict-of-arrays infos are what RLlib's ``DictInfoToList`` converts.
- ``env_config["num_threads"]`` = the EnvRunner's CPUs (``num_cpus_per_env_runner``, at least
  1). The batch's default is one thread per core of the machine; inside an EnvRunner that would
  oversubscribe a node running one EnvRunner per CPU. (Batches of fewer than 64 envs step on one
  thread anyway.)
- ``env_config["reference_frame"] = True`` by default: observations relative to each env's
  reference, actions offsets from its reference excitation, in [−1, 1] (what makes PPO stand).
- ``env_runner_cls`` = :class:`TimedEnvRunner`, RLlib's own EnvRunner that also logs its
  sampling time, for the sampling throughput in env steps per second.

:class:`SwayPPOModule` is RLlib's default PPO module with a state-independent log std starting
at ``log_std_init`` (SB3's ``log_std_init``) and a near-zero initial mean: RLlib's default
(a log std output by the net, ≈ 0, so σ ≈ 1) topples any policy in a second. :class:`RLlibAgent`
runs a trained module on raw observations with SB3's ``predict`` (the harness's evaluation
protocol, ``baselines.evaluate.rollout``); :func:`load_agent` reads one saved by
:func:`save_agent`.

Needs ``pip install "swaygym[rllib]"`` (``ray[rllib]``, which pins its own Gymnasium).
"""

from __future__ import annotations

import math
import time
from pathlib import Path
from typing import Any

import numpy as np

from swaygym.agents import env_id_of, frame_of, read_run, write_run
from swaygym.frame import ReferenceFrame
from swaygym.options import ENV_IDS, REGISTERED_IDS

try:
    import torch
    from ray.rllib.algorithms.algorithm_config import AlgorithmConfig
    from ray.rllib.algorithms.ppo import PPOConfig
    from ray.rllib.algorithms.ppo.torch.default_ppo_torch_rl_module import (
        DefaultPPOTorchRLModule,
    )
    from ray.rllib.core.rl_module.rl_module import RLModule, RLModuleSpec
    from ray.rllib.env.single_agent_env_runner import SingleAgentEnvRunner
except ImportError as exc:  # pragma: no cover (the test suite skips without ray[rllib])
    raise ImportError(
        f"swaygym.rllib needs Ray RLlib ({exc}): pip install 'swaygym[rllib]'"
    ) from exc

__all__ = [
    "VECTORIZE_MODES",
    "SAMPLE_TIME",
    "RLlibAgent",
    "SwayPPOModule",
    "TimedEnvRunner",
    "env_name",
    "load_agent",
    "ppo_module_spec",
    "rllib_config",
    "save_agent",
]

#: The ``gym_env_vectorize_mode`` values :func:`rllib_config` takes: SwayGym's own batch, or
#: Gymnasium's ``SyncVectorEnv`` over single envs.
VECTORIZE_MODES = ("vector_entry_point", "sync")
#: Initial log std of :class:`SwayPPOModule` (σ ≈ 0.37), as the SB3 agents (``baselines.train``).
LOG_STD_INIT = -1.0
#: Gain of the orthogonal initialisation of the policy's mean layer (SB3's ``ortho_init``).
MEAN_GAIN = 0.01


#: The metric :class:`TimedEnvRunner` logs: wall time in ``sample()`` (s), summed over the
#: EnvRunners and calls of one iteration (``result["env_runners"][SAMPLE_TIME]``).
SAMPLE_TIME = "sample_time_s"


def env_name(env_id: str) -> str:
    """``"swaygym:swaygym/<Task>-v0"`` of an id, task name or already prefixed id.

    Raises:
        ValueError: ``env_id`` names no SwayGym task.
    """
    name = env_id.removeprefix("swaygym:")
    if name in REGISTERED_IDS:
        return f"swaygym:{name}"
    for task, registered in ENV_IDS.items():
        if name == task:
            return f"swaygym:{registered}"
    raise ValueError(f"env_id = {env_id!r} is not a SwayGym id or task: {list(REGISTERED_IDS)}")


class SwayPPOModule(DefaultPPOTorchRLModule):
    """RLlib's default PPO torch module with SB3's policy start: a free (state-independent) log
    std set to ``model_config["log_std_init"]`` and the mean layer initialised orthogonally with
    gain ``model_config["mean_gain"]`` and zero bias, so that the initial policy acts near
    b = 0 (the reference excitation) with σ = exp(log_std_init)."""

    def setup(self) -> None:
        super().setup()
        # RLlib hands a custom module its model_config as a dict (the DefaultModelConfig
        # dataclass is for its own default modules): hence the ignores.
        config = self.model_config or {}
        log_std_init = float(config.get("log_std_init", LOG_STD_INIT))  # type: ignore[union-attr]
        gain = float(config.get("mean_gain", MEAN_GAIN))  # type: ignore[union-attr]
        with torch.no_grad():
            self.pi.log_std.fill_(log_std_init)
            last = [m for m in self.pi.net.modules() if isinstance(m, torch.nn.Linear)][-1]
            torch.nn.init.orthogonal_(last.weight, gain=gain)
            torch.nn.init.zeros_(last.bias)


class TimedEnvRunner(SingleAgentEnvRunner):
    """RLlib's ``SingleAgentEnvRunner`` that also logs the wall time of each ``sample()`` call
    under :data:`SAMPLE_TIME`, reduced by sum, so that one iteration's
    ``env_runners/num_env_steps_sampled / env_runners/sample_time_s`` is the EnvRunners' sampling
    throughput (env steps per EnvRunner-second). RLlib's own timers are exponential moving
    averages (coefficient 0.01), which mostly remember the first, warm-up iteration."""

    def sample(self, **kwargs: Any) -> Any:
        start = time.perf_counter()
        episodes = super().sample(**kwargs)
        seconds = time.perf_counter() - start
        self.metrics.log_value(SAMPLE_TIME, seconds, reduce="sum")
        self.last_sample = (sum(len(e) for e in episodes), seconds)
        return episodes

    def timed_sample(self, **kwargs: Any) -> tuple[int, float]:
        """``sample(**kwargs)``, returning its env steps and wall time (s) instead of the
        episodes (for a benchmark: nothing to send back)."""
        self.sample(**kwargs)
        return self.last_sample


def ppo_module_spec(
    hiddens: tuple[int, ...] = (64, 64),
    activation: str = "tanh",
    log_std_init: float = LOG_STD_INIT,
    mean_gain: float = MEAN_GAIN,
) -> RLModuleSpec:
    """The :class:`SwayPPOModule` spec: separate policy and value nets of ``hiddens`` units
    (``activation``), the policy's σ starting at exp(``log_std_init``)."""
    if not math.isfinite(log_std_init):
        raise ValueError(f"log_std_init = {log_std_init!r} must be finite")
    if not hiddens or any(int(h) < 1 for h in hiddens):
        raise ValueError(f"hiddens = {hiddens!r} must be positive layer sizes")
    model_config = {
        "fcnet_hiddens": [int(h) for h in hiddens],
        "fcnet_activation": activation,
        "vf_share_layers": False,
        "free_log_std": True,
        "log_std_init": float(log_std_init),
        "mean_gain": float(mean_gain),
    }
    return RLModuleSpec(module_class=SwayPPOModule, model_config=model_config)


def rllib_config(
    env_id: str,
    config: AlgorithmConfig | None = None,
    *,
    num_env_runners: int = 1,
    num_envs_per_env_runner: int = 16,
    num_cpus_per_env_runner: float = 1,
    vectorize_mode: str = "vector_entry_point",
    reference_frame: bool = True,
    log_std_init: float | None = LOG_STD_INIT,
    **env_kwargs: Any,
) -> AlgorithmConfig:
    """An RLlib config that samples SwayGym ``env_id`` on its native vector env.

    Args:
        env_id: A SwayGym id or task (``"swaygym/QuietStanding-v0"``, ``"QuietStanding"``).
        config: The config to fill (a copy is returned; default ``PPOConfig()``).
        num_env_runners: Remote EnvRunners (0: sample in the driver).
        num_envs_per_env_runner: Envs in each EnvRunner's batch.
        num_cpus_per_env_runner: CPUs Ray gives each EnvRunner; the batch's ``num_threads``
            follows it (its floor, at least 1).
        vectorize_mode: ``"vector_entry_point"`` (SwayGym's batch) or ``"sync"``
            (``SyncVectorEnv`` over single envs).
        reference_frame: Train in the agents' frame (:mod:`swaygym.frame`).
        log_std_init: For PPO, the :class:`SwayPPOModule` with this initial log std (``None``:
            the config's own module).
        **env_kwargs: Further env options for ``env_config`` (``symmetric``, ``obs_delay``,
            ``randomize``, ...); not ``num_threads``, which follows the CPUs.

    Raises:
        ValueError: An unknown id or mode, a bad count, ``num_threads`` in ``env_kwargs``, or
            ``log_std_init`` for an algorithm other than PPO.
    """
    name = env_name(env_id)
    if vectorize_mode not in VECTORIZE_MODES:
        raise ValueError(f"vectorize_mode = {vectorize_mode!r} is not one of {VECTORIZE_MODES}")
    for what, value, low in (
        ("num_env_runners", num_env_runners, 0),
        ("num_envs_per_env_runner", num_envs_per_env_runner, 1),
    ):
        if isinstance(value, bool) or int(value) != value or value < low:
            raise ValueError(f"{what} = {value!r} must be an integer >= {low}")
    if not (math.isfinite(num_cpus_per_env_runner) and num_cpus_per_env_runner > 0):
        raise ValueError(f"num_cpus_per_env_runner = {num_cpus_per_env_runner!r} must be > 0")
    if "num_threads" in env_kwargs:
        raise ValueError(
            f"num_threads = {env_kwargs['num_threads']!r}: the batch's threads follow "
            "num_cpus_per_env_runner; pass that instead"
        )
    config = PPOConfig() if config is None else config.copy(copy_frozen=False)
    env_config = {"reference_frame": bool(reference_frame), **env_kwargs}
    if vectorize_mode == "vector_entry_point":  # a single SwayEnv takes no num_threads
        env_config["num_threads"] = max(1, math.floor(num_cpus_per_env_runner))
    config.environment(name, env_config=env_config)
    config.env_runners(
        env_runner_cls=TimedEnvRunner,
        num_env_runners=int(num_env_runners),
        num_envs_per_env_runner=int(num_envs_per_env_runner),
        # Ray resources may be fractions; RLlib's annotation says int: hence the ignore.
        num_cpus_per_env_runner=num_cpus_per_env_runner,  # type: ignore[arg-type]
        gym_env_vectorize_mode=vectorize_mode,
    )
    if log_std_init is not None:
        if not isinstance(config, PPOConfig):
            raise ValueError(
                f"log_std_init = {log_std_init!r} sets up PPO's module; {type(config).__name__} "
                "has its own: pass log_std_init=None"
            )
        config.rl_module(rl_module_spec=ppo_module_spec(log_std_init=log_std_init))
    return config


class RLlibAgent:
    """A trained RLlib module with SB3's ``predict`` on raw env observations, returning the env's
    symmetric actions 2u − 1, through the :class:`swaygym.frame.ReferenceFrame` of the task's
    default subject (as ``baselines.train.LoadedModel``); deterministic actions are the
    distribution's mode, clipped to [−1, 1] as RLlib's module-to-env connector does.

    Args:
        module: The RLlib module (trained in the frame, actions in [−1, 1]).
        env_id: Its SwayGym id or task.
        obs_delay: The observation delay it was trained with (s).
    """

    #: Actions are in [−1, 1] (the env's ``symmetric=True``).
    symmetric = True

    def __init__(self, module: RLModule, env_id: str, obs_delay: float = 0.0) -> None:
        self.module = module
        self.env_id = env_name(env_id).removeprefix("swaygym:")
        self.frame: ReferenceFrame = frame_of(self.env_id, obs_delay)
        self.dist_cls = module.get_inference_action_dist_cls()

    def predict(
        self,
        observation: np.ndarray,
        state: Any = None,
        episode_start: Any = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, Any]:
        """Symmetric env actions for raw observations ``(n_envs, D)`` or ``(D,)``."""
        z = self.frame.observation(observation)
        batch = torch.from_numpy(np.atleast_2d(z))
        with torch.no_grad():
            out = self.module.forward_inference({"obs": batch})
            dist = self.dist_cls.from_logits(out["action_dist_inputs"])
            if deterministic:
                dist = dist.to_deterministic()
            b = dist.sample().numpy().astype(np.float64)  # type: ignore[union-attr]  # a tensor
        b = np.clip(b, -1.0, 1.0).reshape(z.shape[:-1] + b.shape[-1:])
        return self.frame.action(b), state


def save_agent(algo: Any, path: str | Path, env_id: str, **run: Any) -> Path:
    """Save ``algo``'s trained module to ``path`` (RLlib's checkpoint format) with a
    ``run.json`` (``env_id``, ``run``) that :func:`load_agent` reads; returns ``path``."""
    path = Path(path).absolute()
    path.mkdir(parents=True, exist_ok=True)
    module = algo.get_module()
    module.save_to_path(path / "module")
    write_run(path, {"env_id": env_name(env_id).removeprefix("swaygym:"), **run})
    return path


def load_agent(path: str | Path) -> RLlibAgent:
    """The :class:`RLlibAgent` saved by :func:`save_agent` at ``path``."""
    path = Path(path).absolute()
    run = read_run(path)
    torch.set_num_threads(1)
    module = RLModule.from_checkpoint(path / "module")
    return RLlibAgent(module, env_id_of(run), float(run.get("obs_delay", 0.0)))
