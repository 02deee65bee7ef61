"""PPO on PushRecovery-v1 (its starts inside the physical limit), K = 5 training seeds: the learned
row of protocol v2's PushRecovery-v1 settings (issue 29).

    python -m baselines.push_v1 [--seeds 0,1,2,3,4] [--timesteps 1000000] [--jobs 2]
        [--out docs/benchmark/models_v2]

Each run is :func:`baselines.train.train` with the study's PPO settings (its hyperparameters, 16
envs, the agents' frame, symmetric actions, 10⁶ env steps; a finished run's ``done.json`` makes
a rerun skip it), on ``swaygym/PushRecovery-v1`` at 0 ms on the nominal subject; the
runs are independent processes, ``--jobs`` at a time, each with one torch thread. Training seeds
are development seeds; the models are scored on protocol v2's test seeds by ``python -m
swaygym.benchmark score <out>/PushRecovery-v1/0ms/ppo/seed*/model.zip --suite v2``. This module is a
leaf: nothing imports it.
"""

from __future__ import annotations

import argparse
import json
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

ENV_ID = "swaygym/PushRecovery-v1"


def train_one(seed: int, timesteps: int, out: Path) -> dict[str, float]:
    """One training run; its directory gets ``done.json`` with the training's wall time."""
    from baselines.train import train

    run_dir = out / "PushRecovery-v1" / "0ms" / "ppo" / f"seed{seed}"
    if (run_dir / "done.json").exists():
        return json.loads((run_dir / "done.json").read_text())["result"]
    t0 = time.perf_counter()
    train("ppo", ENV_ID, timesteps, seed, run_dir, progress=False)
    result = {"train_wall_s": time.perf_counter() - t0, "seed": seed}
    (run_dir / "done.json").write_text(json.dumps({"result": result}, indent=1) + "\n")
    return result


def main(argv: list[str] | None = None) -> int:
    """Train the runs; returns the exit status."""
    p = argparse.ArgumentParser(
        prog="python -m baselines.push_v1", description=__doc__.split("\n")[0]
    )
    p.add_argument("--seeds", default="0,1,2,3,4")
    p.add_argument("--timesteps", type=int, default=1_000_000)
    p.add_argument("--jobs", type=int, default=2)
    p.add_argument("--out", default="docs/benchmark/models_v2")
    args = p.parse_args(argv)
    seeds = [int(s) for s in args.seeds.split(",")]
    out = Path(args.out)
    with ProcessPoolExecutor(max_workers=args.jobs) as pool:
        futures = {s: pool.submit(train_one, s, args.timesteps, out) for s in seeds}
        for s, f in futures.items():
            print(f"seed {s}: {f.result()}", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
