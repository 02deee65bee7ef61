"""Train stable-baselines3 PPO and SAC on the swaygym tasks, and load the saved models.

    from baselines.train import train, load
    path = train("ppo", "QuietStanding", 100_000, seed=0, run_dir="runs/compare")
    model = load(path)  # model.predict(raw_obs) -> (actions in [-1, 1], None)

Each run trains on ``swaygym.sb3.make_vec_env(f"swaygym/{task}-v0", n_envs, seed=seed,
symmetric=True, num_threads=1)`` seen through the :class:`AgentFrame` (observations relative to
the task's reference equilibrium over physical scales; actions are excitation offsets from the
reference excitation) under ``VecMonitor``, seeded through ``seed=`` on the model and
``set_random_seed``, with ``torch.set_num_threads(1)``: one run per core (``baselines.compare``
runs two at a time), and the batch of 8-16 envs steps serially anyway (below its 64-env
threshold). It writes to ``run_dir/<task>/<algo>/``:

- ``model.zip``: the SB3 model;
- ``frame.json``: its :class:`AgentFrame` (reference, scales), read back by :func:`load`;
- ``run.json``: algo, task, timesteps, seed, n_envs and obs_delay of the run;
- ``progress.csv``: SB3's CSV logger;
- ``monitor.csv``: every finished training episode (timesteps at its end, return, length);
- ``learning_curve.csv``: ``timesteps, mean_return, n_episodes``, the mean return of the training
  episodes finished in each of about 50 equal slices of the run.

Hyperparameters (:data:`HYPERPARAMS`), chosen for a 10 ms control step and 1000-step (10 s)
episodes whose per-step reward lies in [0.3, 1] while standing. What decides success is the
exploration noise: LQR itself falls on 19 of 20 seeds when N(0, 0.1²) is added to its
excitations, so a policy must end with σ ≲ 0.05 in excitation, yet ForwardSway and PushRecovery
need σ ≈ 0.4 early on to discover cutting or saturating the excitation (with σ = 0.05 from the
start PPO fell on every seed of both).

- PPO: 16 envs × ``n_steps`` 1024 (16 episodes per rollout), minibatch 256, 10 epochs, γ = 0.99
  (a 1 s horizon: a fall is felt ~100 steps ahead), GAE λ = 0.95, lr 3e-4, clip 0.2, entropy
  0, policy/value nets [64, 64] (tanh), initial log std −1 (σ ≈ 0.37), which PPO shrinks as it
  learns.
- SAC: 8 envs, lr 3e-4, buffer 2·10⁵, batch 256, ``learning_starts`` 2000, ``train_freq`` 1
  vector step (8 transitions) with 4 gradient steps, 5-step returns, τ = 0.005, γ = 0.99, nets
  [64, 64] (a gradient step of [256, 256] nets takes 3× longer on this CPU), entropy
  coefficient learned from 0.1 towards the target entropy −4, i.e. −2 per muscle: σ ≈ 0.03
  once converged, where SB3's −dim(A) would leave σ ≈ 0.09 and topple the body. SAC starts
  from σ ≈ 1 and narrows, so it explores broadly early on.
"""

from __future__ import annotations

import csv
import json
import math
import multiprocessing
import time
from collections.abc import Callable
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from pathlib import Path
from typing import Any, cast

import gymnasium as gym
import numpy as np
import swaygym  # noqa: F401  (registers the ids)
import swaygym.sb3
import torch
from stable_baselines3 import PPO, SAC
from stable_baselines3.common.buffers import NStepReplayBuffer
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.logger import configure
from stable_baselines3.common.utils import set_random_seed
from stable_baselines3.common.vec_env import VecEnv, VecEnvWrapper, VecMonitor
from swaygym.analysis import state_matches
from swaygym.controllers import reference_equilibrium
from tqdm.auto import tqdm

__all__ = [
    "ALGOS",
    "HYPERPARAMS",
    "AgentFrame",
    "AgentFrameVecEnv",
    "LoadedModel",
    "load",
    "make_env",
    "model_dir",
    "train",
    "train_many",
]

ALGOS: dict[str, type[PPO] | type[SAC]] = {"ppo": PPO, "sac": SAC}

#: Keyword arguments of each algorithm (see the module docstring for the reasons).
HYPERPARAMS: dict[str, dict[str, Any]] = {
    "ppo": {
        "n_steps": 1024,
        "batch_size": 256,
        "n_epochs": 10,
        "gamma": 0.99,
        "gae_lambda": 0.95,
        "learning_rate": 3e-4,
        "clip_range": 0.2,
        "ent_coef": 0.0,
        "policy_kwargs": {"net_arch": [64, 64], "log_std_init": -1.0},
    },
    "sac": {
        "learning_rate": 3e-4,
        "buffer_size": 200_000,
        "batch_size": 256,
        "learning_starts": 2000,
        "train_freq": 1,
        "gradient_steps": 4,
        # 5-step returns; set up explicitly (SB3's n_steps=5 warns when the model is loaded)
        "replay_buffer_class": NStepReplayBuffer,
        "replay_buffer_kwargs": {"n_steps": 5, "gamma": 0.99},
        "tau": 0.005,
        "gamma": 0.99,
        "ent_coef": "auto_0.1",
        "target_entropy": -4.0,
        "policy_kwargs": {"net_arch": [64, 64]},
    },
}

#: Envs per training run.
N_ENVS = {"ppo": 16, "sac": 8}

#: Slices of a run's learning curve.
CURVE_POINTS = 50

# --- the agents' frame -------------------------------------------------------------------------

#: Scale of each observation component in the agents' frame (SI units, radians), by name prefix:
#: about the quiet-standing excursion of each under LQR, so that a unit of observation means the
#: same to the network in every component.
OBS_SCALE: dict[str, float] = {
    "theta": math.radians(0.5),  # rad: 0.5° of lean (quiet stance sways ~0.1-0.3°)
    "omega": math.radians(2.0),  # rad/s: 2°/s
    "l_": 5e-4,  # m: 0.5 mm of fibre length
    "a_": 0.05,  # activation (dimensionless)
}
#: The agents' observations are clipped to ±OBS_CLIP (ForwardSway starts 5° = 10 units away).
OBS_CLIP = 30.0


def _scale_of(name: str) -> float:
    if name == "theta_target":
        return OBS_SCALE["theta"]
    for pattern, value in OBS_SCALE.items():
        if state_matches(name, pattern):
            return value
    raise ValueError(f"observation component {name!r} has no scale in OBS_SCALE")


class AgentFrame:
    """The agents' view of a task: what the model-based controllers know, and no more.

    - Observation z = (o − o_ref) / scale, clipped to ±:data:`OBS_CLIP`, with o_ref the task's
      reference equilibrium (the same one LQR is designed at, :func:`reference_equilibrium`;
      ForwardSway's target angle is taken relative to θ_ref) and the scales of
      :data:`OBS_SCALE`.
    - Action b ∈ [−1, 1] per muscle: the excitation offset from the reference excitation,
      u = clip(u_ref + b, 0, 1), returned to the env as its symmetric action 2u − 1.

    Why: the raw state mixes radians, metres and activations whose informative variations are
    0.1° and 0.1 mm, and its running statistics (``VecNormalize``) are dominated by falls; and the
    absolute excitation puts the untrained policy's mean at u = 0.5, which topples the body in a
    second. With the raw interface PPO and SAC fell on every seed after 4·10⁵ and 3·10⁴ steps;
    in this frame PPO stands on QuietStanding after ~4·10⁵ (see the closing note of issue 4).
    """

    def __init__(self, names: list[str], o_ref: np.ndarray, scale: np.ndarray, u_ref: np.ndarray):
        self.names = list(names)
        self.o_ref = np.asarray(o_ref, dtype=np.float64)
        self.scale = np.asarray(scale, dtype=np.float64)
        self.u_ref = np.asarray(u_ref, dtype=np.float64)
        if self.o_ref.shape != (len(self.names),) or self.scale.shape != self.o_ref.shape:
            raise ValueError(f"o_ref and scale must have one entry per name {self.names}")
        if not np.all(self.scale > 0.0):
            raise ValueError(f"scale = {self.scale} must be positive")

    @classmethod
    def for_task(cls, task: str, obs_names: list[str]) -> AgentFrame:
        """The frame of ``task`` (default subject) for observations named ``obs_names``."""
        model, eq = reference_equilibrium(task)
        state = dict(zip(model.state_names, np.asarray(eq.state, dtype=np.float64), strict=True))
        state["theta_target"] = state["theta"]
        try:
            o_ref = np.array([state[name] for name in obs_names])
        except KeyError as err:
            raise ValueError(f"observation {err} is not a state of {task}") from None
        scale = np.array([_scale_of(name) for name in obs_names])
        return cls(obs_names, o_ref, scale, np.asarray(eq.excitation, dtype=np.float64))

    def observation(self, obs: np.ndarray) -> np.ndarray:
        """The agents' observation of raw env observations ``(..., D)``, float32."""
        z = (np.asarray(obs, dtype=np.float64) - self.o_ref) / self.scale
        return np.clip(z, -OBS_CLIP, OBS_CLIP).astype(np.float32)

    def env_action(self, action: np.ndarray) -> np.ndarray:
        """The env's symmetric action 2u − 1 for agent actions ``(..., M)``, float32."""
        b = np.clip(np.asarray(action, dtype=np.float64), -1.0, 1.0)
        u = np.clip(self.u_ref + b, 0.0, 1.0)
        return (2.0 * u - 1.0).astype(np.float32)

    def to_json(self) -> dict[str, Any]:
        return {
            "names": self.names,
            "o_ref": self.o_ref.tolist(),
            "scale": self.scale.tolist(),
            "u_ref": self.u_ref.tolist(),
        }

    @classmethod
    def from_json(cls, d: dict[str, Any]) -> AgentFrame:
        return cls(d["names"], np.array(d["o_ref"]), np.array(d["scale"]), np.array(d["u_ref"]))


class AgentFrameVecEnv(VecEnvWrapper):
    """A symmetric-action swaygym SB3 VecEnv seen through an :class:`AgentFrame` (terminal
    observations in ``infos`` included)."""

    def __init__(self, venv: VecEnv, frame: AgentFrame) -> None:
        space = venv.action_space
        if not isinstance(space, gym.spaces.Box) or float(space.low.min()) != -1.0:
            raise ValueError("AgentFrameVecEnv needs the env's symmetric action space [-1, 1]")
        d = len(frame.names)
        obs_space = gym.spaces.Box(-OBS_CLIP, OBS_CLIP, shape=(d,), dtype=np.float32)
        super().__init__(venv, observation_space=obs_space)
        self.frame = frame

    def reset(self) -> np.ndarray:
        return self.frame.observation(np.asarray(self.venv.reset()))

    def step_async(self, actions: np.ndarray) -> None:
        self.venv.step_async(self.frame.env_action(actions))

    def step_wait(self) -> Any:
        obs, rewards, dones, infos = self.venv.step_wait()
        for info in infos:
            if "terminal_observation" in info:
                info["terminal_observation"] = self.frame.observation(info["terminal_observation"])
        return self.frame.observation(np.asarray(obs)), rewards, dones, infos


def env_id(task: str) -> str:
    """The registered id of ``task`` (``"QuietStanding"`` -> ``"swaygym/QuietStanding-v0"``)."""
    return task if task.startswith("swaygym/") else f"swaygym/{task}-v0"


def make_env(task: str, n_envs: int = 8, seed: int = 0, obs_delay: float = 0.0) -> VecMonitor:
    """The training env: ``task``'s symmetric-action SB3 VecEnv (observations delayed by
    ``obs_delay`` s) in the :class:`AgentFrame`, under ``VecMonitor``."""
    venv = swaygym.sb3.make_vec_env(
        env_id(task), n_envs, seed=seed, symmetric=True, num_threads=1, obs_delay=obs_delay
    )
    frame = AgentFrame.for_task(task, list(venv.batch.obs_names))
    return VecMonitor(AgentFrameVecEnv(venv, frame))


def model_dir(run_dir: str | Path, task: str, algo: str) -> Path:
    """``run_dir/<task>/<algo>``."""
    return Path(run_dir) / task / algo


class _Progress(BaseCallback):
    """The run's progress (a tqdm bar, or ``report(timesteps)`` about every 1% of the run from a
    worker process), and the finished episodes for the learning curve (``progress_bar=True``
    would need ``rich``)."""

    def __init__(
        self, total: int, desc: str, show: bool, report: Callable[[int], None] | None = None
    ) -> None:
        super().__init__()
        self.total, self.desc, self.show, self.report = int(total), desc, bool(show), report
        self.bar: Any = None
        self.reported = 0
        self.episodes: list[tuple[int, float, int]] = []

    def _on_training_start(self) -> None:
        self.bar = tqdm(total=self.total, desc=self.desc, unit="step", disable=not self.show)

    def _on_step(self) -> bool:
        for info in self.locals.get("infos", []):
            ep = info.get("episode")
            if ep is not None:
                self.episodes.append((self.num_timesteps, float(ep["r"]), int(ep["l"])))
        if self.report is not None and self.num_timesteps - self.reported >= self.total // 100:
            self.reported = self.num_timesteps
            self.report(self.num_timesteps)
        if self.bar is not None:
            self.bar.update(self.num_timesteps - self.bar.n)
            if self.episodes:
                recent = [r for _, r, _ in self.episodes[-20:]]
                self.bar.set_postfix(ep_return=f"{np.mean(recent):.1f}", refresh=False)
        return True

    def _on_training_end(self) -> None:
        if self.report is not None:
            self.report(self.num_timesteps)
        if self.bar is not None:
            self.bar.close()


def _write_curves(out: Path, episodes: list[tuple[int, float, int]], total: int) -> None:
    with open(out / "monitor.csv", "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["timesteps", "return", "length"])
        w.writerows(episodes)
    edges = np.linspace(0, total, CURVE_POINTS + 1)
    steps = np.array([e[0] for e in episodes], dtype=np.float64)
    returns = np.array([e[1] for e in episodes], dtype=np.float64)
    with open(out / "learning_curve.csv", "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["timesteps", "mean_return", "n_episodes"])
        for lo, hi in zip(edges[:-1], edges[1:], strict=True):
            sel = (steps > lo) & (steps <= hi)
            if sel.any():
                w.writerow([int(hi), f"{returns[sel].mean():.6g}", int(sel.sum())])


def train(
    algo: str,
    task: str,
    timesteps: int,
    seed: int,
    run_dir: str | Path,
    n_envs: int | None = None,
    progress: bool = True,
    report: Callable[[int], None] | None = None,
    obs_delay: float = 0.0,
) -> Path:
    """Train ``algo`` (``"ppo"`` or ``"sac"``) on ``task`` for ``timesteps`` env steps, with
    observations delayed by ``obs_delay`` s (the thesis's feedback delay is 0.058).

    ``progress`` shows a tqdm bar; ``report(timesteps)``, if given, is called about every 1% of
    the run instead (for a worker process whose parent shows the bars).

    Returns:
        The path of the saved ``model.zip`` (in ``run_dir/<task>/<algo>/``).
    """
    if algo not in ALGOS:
        raise ValueError(f"algo = {algo!r} is not one of {list(ALGOS)}")
    torch.set_num_threads(1)
    set_random_seed(seed)
    out = model_dir(run_dir, task, algo)
    out.mkdir(parents=True, exist_ok=True)
    n_envs = N_ENVS[algo] if n_envs is None else int(n_envs)
    env = make_env(task, n_envs, seed, obs_delay)
    model = ALGOS[algo]("MlpPolicy", env, seed=seed, device="cpu", verbose=0, **HYPERPARAMS[algo])
    model.set_logger(configure(str(out), ["csv"]))
    total = int(timesteps)
    if algo == "ppo":  # PPO always completes its rollouts of n_steps × n_envs
        chunk = HYPERPARAMS["ppo"]["n_steps"] * n_envs
        total = -(-total // chunk) * chunk
    cb = _Progress(total, f"{algo.upper()} {task}", progress and report is None, report)
    model.learn(total_timesteps=int(timesteps), callback=cb)
    model.logger.close()  # flushes and closes progress.csv
    path = out / "model.zip"
    model.save(path)
    frame = cast(AgentFrameVecEnv, env.venv).frame
    (out / "frame.json").write_text(json.dumps(frame.to_json(), indent=1) + "\n")
    run = {"algo": algo, "task": task, "timesteps": int(model.num_timesteps), "seed": seed}
    run |= {"n_envs": n_envs, "obs_delay": float(obs_delay)}
    (out / "run.json").write_text(json.dumps(run, indent=1) + "\n")
    _write_curves(out, cb.episodes, max(total, model.num_timesteps))
    env.close()
    return path


class LoadedModel:
    """A saved model with ``predict`` on raw env observations, returning the env's symmetric
    actions (both through the model's :class:`AgentFrame`)."""

    #: Actions are in [−1, 1] (the env's ``symmetric=True``).
    symmetric = True

    def __init__(self, model: Any, frame: AgentFrame):
        self.model = model
        self.frame = frame

    def predict(
        self,
        observation: np.ndarray,
        state: Any = None,
        episode_start: Any = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, Any]:
        """Symmetric env actions 2u − 1 for raw observations ``(n_envs, D)`` or ``(D,)``."""
        action, state = self.model.predict(
            self.frame.observation(observation), state, episode_start, deterministic=deterministic
        )
        return self.frame.env_action(action), state


def load(path: str | Path) -> LoadedModel:
    """Load ``model.zip`` (PPO or SAC, from its directory name or by trying both) with the
    ``frame.json`` beside it."""
    torch.set_num_threads(1)
    path = Path(path)
    frame_path = path.parent / "frame.json"
    if not frame_path.exists():
        raise FileNotFoundError(f"{frame_path} is missing: {path} was not saved by train()")
    frame = AgentFrame.from_json(json.loads(frame_path.read_text()))
    cls = ALGOS.get(path.parent.name)
    if cls is not None:
        return LoadedModel(cls.load(path, device="cpu"), frame)
    for cls in ALGOS.values():
        try:
            return LoadedModel(cls.load(path, device="cpu"), frame)
        except Exception:  # noqa: BLE001
            continue
    raise ValueError(f"{path} is neither a PPO nor a SAC model")


# --- several runs, one per core ----------------------------------------------------------------

#: One training run: ``(algo, task, timesteps)``.
Job = tuple[str, str, int]


def _worker(job: Job, seed: int, run_dir: str, obs_delay: float, queue: Any) -> tuple[Job, float]:
    algo, task, steps = job
    t0 = time.perf_counter()

    def report(n: int) -> None:
        queue.put((job, n))

    train(algo, task, steps, seed, run_dir, report=report, obs_delay=obs_delay)
    return job, time.perf_counter() - t0


def train_many(
    jobs: list[Job],
    seed: int,
    run_dir: str | Path,
    workers: int = 2,
    progress: bool = True,
    obs_delay: float = 0.0,
) -> dict[Job, float]:
    """Run :func:`train` for each job (with ``obs_delay``), ``workers`` at a time in spawned
    processes (one per core), with a progress bar per job in this process.

    Each run is seeded by ``seed`` alone, so the models do not depend on the scheduling.

    Returns:
        Each job's wall time (s).
    """
    if workers < 1:
        raise ValueError(f"workers = {workers} must be at least 1")
    ctx = multiprocessing.get_context("spawn")
    times: dict[Job, float] = {}
    with ctx.Manager() as manager:
        queue = manager.Queue()
        bars: dict[Job, Any] = {}

        def bar_of(job: Job) -> Any:  # opened at the run's first report, so its clock is the run's
            if job not in bars:
                bars[job] = tqdm(
                    total=job[2],
                    desc=f"{job[0].upper()} {job[1]}",
                    unit="step",
                    position=jobs.index(job),
                    disable=not progress,
                )
            return bars[job]

        with ProcessPoolExecutor(workers, mp_context=ctx) as pool:
            futures = [
                pool.submit(_worker, job, seed, str(run_dir), obs_delay, queue) for job in jobs
            ]
            pending = set(futures)
            while pending:
                done, pending = wait(pending, timeout=0.25, return_when=FIRST_COMPLETED)
                while not queue.empty():
                    job, n = queue.get()
                    bar_of(job).update(min(n, job[2]) - bar_of(job).n)
                for future in done:
                    job, seconds = future.result()  # re-raises a worker's exception
                    bar_of(job).update(job[2] - bar_of(job).n)
                    times[job] = seconds
        for bar in bars.values():
            bar.close()
    return times
