"""Train stable-baselines3 PPO and SAC on the swaygym tasks, and load the saved models.

    from baselines.train import train, load
    path = train("ppo", "QuietStanding", 100_000, seed=0, run_dir="runs/compare")
    model = load(path)  # model.predict(raw_obs) -> (actions in [-1, 1], None)

Each run trains on ``swaygym.sb3.make_vec_env(f"swaygym/{task}-v0", n_envs, seed=seed,
symmetric=True, num_threads=1)`` (actions in [-1, 1], mapped to excitations by (a + 1)/2) under
``VecMonitor``, seeded through ``seed=`` on the model and ``set_random_seed``, with
``torch.set_num_threads(1)`` (the env and the networks share the machine's two cores). It writes
to ``run_dir/<task>/<algo>/``:

- ``model.zip``: the SB3 model;
- ``vecnormalize.pkl``: PPO's observation-normalisation statistics (``VecNormalize``; SAC
  trains on raw observations);
- ``progress.csv``: SB3's CSV logger;
- ``monitor.csv``: every finished training episode (timesteps at its end, return, length);
- ``learning_curve.csv``: ``timesteps, mean_return, n_episodes``, the mean return of the training
  episodes finished in each of about 50 equal slices of the run.

Hyperparameters (:data:`HYPERPARAMS`), chosen for a 10 ms control step and 1000-step (10 s)
episodes whose per-step reward lies in [0.3, 1] while standing:

- PPO: 8 envs × ``n_steps`` 1024 (one rollout holds about 8 episodes), minibatch 256, 10 epochs,
  γ = 0.99 (a 1 s horizon: a fall is felt ~100 steps ahead), GAE λ = 0.95, lr 3e-4, clip 0.2,
  entropy 0, policy/value nets [64, 64] (tanh), initial log std −1 (σ ≈ 0.37 in action units,
  so early exploration does not topple the body at once), observations normalised by
  ``VecNormalize`` (the state mixes rad, rad/s, mm-scale fibre lengths and activations; rewards
  are not normalised).
- SAC: lr 3e-4, buffer 2e5, batch 256, ``learning_starts`` 2000, ``train_freq`` 1 vector step
  (8 transitions) with 1 gradient step, τ = 0.005, γ = 0.99, automatic entropy coefficient,
  nets [256, 256].
"""

from __future__ import annotations

import csv
import pickle
from pathlib import Path
from typing import Any

import numpy as np
import swaygym  # noqa: F401  (registers the ids)
import swaygym.sb3
import torch
from stable_baselines3 import PPO, SAC
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.logger import configure
from stable_baselines3.common.utils import set_random_seed
from stable_baselines3.common.vec_env import VecMonitor, VecNormalize
from tqdm.auto import tqdm

__all__ = ["ALGOS", "HYPERPARAMS", "LoadedModel", "load", "make_env", "model_dir", "train"]

ALGOS = {"ppo": PPO, "sac": SAC}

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
        "gradient_steps": 1,
        "tau": 0.005,
        "gamma": 0.99,
        "ent_coef": "auto",
        "policy_kwargs": {"net_arch": [256, 256]},
    },
}

#: Slices of a run's learning curve.
CURVE_POINTS = 50


def env_id(task: str) -> str:
    """The registered id of ``task`` (``"QuietStanding"`` -> ``"swaygym/QuietStanding-v0"``)."""
    return task if task.startswith("swaygym/") else f"swaygym/{task}-v0"


def make_env(task: str, n_envs: int = 8, seed: int = 0) -> VecMonitor:
    """The training env: the symmetric-action SB3 VecEnv of ``task`` under ``VecMonitor``."""
    venv = swaygym.sb3.make_vec_env(env_id(task), n_envs, seed=seed, symmetric=True, num_threads=1)
    return VecMonitor(venv)


def model_dir(run_dir: str | Path, task: str, algo: str) -> Path:
    """``run_dir/<task>/<algo>``."""
    return Path(run_dir) / task / algo


class _Progress(BaseCallback):
    """A tqdm bar over the run's timesteps, and the finished episodes for the learning curve
    (``progress_bar=True`` would need ``rich``)."""

    def __init__(self, total: int, desc: str, show: bool) -> None:
        super().__init__()
        self.total, self.desc, self.show = int(total), desc, bool(show)
        self.bar: Any = None
        self.episodes: list[tuple[int, float, int]] = []

    def _on_training_start(self) -> None:
        self.bar = tqdm(total=self.total, desc=self.desc, unit="step", disable=not self.show)

    def _on_step(self) -> bool:
        for info in self.locals.get("infos", []):
            ep = info.get("episode")
            if ep is not None:
                self.episodes.append((self.num_timesteps, float(ep["r"]), int(ep["l"])))
        if self.bar is not None:
            self.bar.update(self.num_timesteps - self.bar.n)
            if self.episodes:
                recent = [r for _, r, _ in self.episodes[-20:]]
                self.bar.set_postfix(ep_return=f"{np.mean(recent):.1f}", refresh=False)
        return True

    def _on_training_end(self) -> None:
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
    n_envs: int = 8,
    progress: bool = True,
) -> Path:
    """Train ``algo`` (``"ppo"`` or ``"sac"``) on ``task`` for ``timesteps`` env steps.

    Returns:
        The path of the saved ``model.zip`` (in ``run_dir/<task>/<algo>/``).
    """
    if algo not in ALGOS:
        raise ValueError(f"algo = {algo!r} is not one of {list(ALGOS)}")
    torch.set_num_threads(1)
    set_random_seed(seed)
    out = model_dir(run_dir, task, algo)
    out.mkdir(parents=True, exist_ok=True)
    env: Any = make_env(task, n_envs, seed)
    if algo == "ppo":
        env = VecNormalize(env, norm_obs=True, norm_reward=False, gamma=HYPERPARAMS["ppo"]["gamma"])
    model = ALGOS[algo]("MlpPolicy", env, seed=seed, device="cpu", verbose=0, **HYPERPARAMS[algo])
    model.set_logger(configure(str(out), ["csv"]))
    total = int(timesteps)
    if algo == "ppo":  # PPO always completes its rollouts of n_steps × n_envs
        chunk = HYPERPARAMS["ppo"]["n_steps"] * n_envs
        total = -(-total // chunk) * chunk
    cb = _Progress(total, f"{algo.upper()} {task}", progress)
    model.learn(total_timesteps=int(timesteps), callback=cb)
    path = out / "model.zip"
    model.save(path)
    if isinstance(env, VecNormalize):
        env.save(str(out / "vecnormalize.pkl"))
    _write_curves(out, cb.episodes, max(total, model.num_timesteps))
    env.close()
    return path


class LoadedModel:
    """A saved model with ``predict`` on raw observations (normalised as in training)."""

    #: Actions are in [−1, 1] (the training env's ``symmetric=True``).
    symmetric = True

    def __init__(self, model: Any, obs_rms: Any = None, clip_obs: float = 10.0, eps: float = 1e-8):
        self.model = model
        self.obs_rms = obs_rms
        self.clip_obs = float(clip_obs)
        self.eps = float(eps)

    def normalize(self, observation: np.ndarray) -> np.ndarray:
        obs = np.asarray(observation, dtype=np.float32)
        if self.obs_rms is None:
            return obs
        z = (obs - self.obs_rms.mean) / np.sqrt(self.obs_rms.var + self.eps)
        return np.clip(z, -self.clip_obs, self.clip_obs).astype(np.float32)

    def predict(
        self,
        observation: np.ndarray,
        state: Any = None,
        episode_start: Any = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, Any]:
        """Actions in [−1, 1] (the training env's symmetric action space)."""
        return self.model.predict(
            self.normalize(observation), state, episode_start, deterministic=deterministic
        )


def load(path: str | Path) -> LoadedModel:
    """Load ``model.zip`` (PPO or SAC, from its directory name or by trying both) with the
    ``vecnormalize.pkl`` beside it, if any."""
    torch.set_num_threads(1)
    path = Path(path)
    algo = path.parent.name
    cls = ALGOS.get(algo)
    if cls is None:
        for cls in ALGOS.values():
            try:
                model = cls.load(path, device="cpu")
                break
            except Exception:  # noqa: BLE001
                continue
        else:
            raise ValueError(f"{path} is neither a PPO nor a SAC model")
    else:
        model = cls.load(path, device="cpu")
    norm = path.parent / "vecnormalize.pkl"
    if norm.exists():
        with open(norm, "rb") as fh:
            vn = pickle.load(fh)
        return LoadedModel(model, vn.obs_rms, vn.clip_obs, vn.epsilon)
    return LoadedModel(model)
