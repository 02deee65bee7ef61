"""The multi-seed study and its scheduler: seeds from keys, resuming, and the same files on a local
Ray and on a two-node cluster."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

ray = pytest.importorskip("ray")
pytest.importorskip("rliable")

from baselines import study  # noqa: E402
from baselines.schedule import Job, job_seed, run_jobs  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent

#: A small plan: PPO on QuietStanding, two training seeds, a few hundred steps, four episodes.
SMALL = study.Plan(
    tasks=("QuietStanding",),
    arms=(("ppo", 0.0),),
    train_seeds=(0, 1),
    timesteps={"ppo": 256, "sac": 256},
    eval_seeds=(0, 1, 2, 3),
    episode_steps=200,
)


@pytest.fixture
def no_ray():
    """Leave no Ray connection behind (each test starts its own)."""
    yield
    ray.shutdown()


def test_job_seed_depends_on_the_key_alone():
    a = job_seed("ppo", "QuietStanding", "0ms", "0")
    assert a == job_seed("ppo", "QuietStanding", "0ms", "0")
    others = {
        job_seed("ppo", "QuietStanding", "0ms", "1"),
        job_seed("sac", "QuietStanding", "0ms", "0"),
        job_seed("ppo", "ForwardSway", "0ms", "0"),
        job_seed("ppo", "QuietStanding", "58ms", "0"),
    }
    assert a not in others and len(others) == 4
    assert 0 <= a < 2**31
    # The plan seeds each run from its key, not from its position in the plan.
    seeds = {j.key: j.kwargs["seed"] for j in SMALL.train_jobs()}
    reordered = study.Plan(**{**SMALL.__dict__, "train_seeds": (1, 0)})
    assert {j.key: j.kwargs["seed"] for j in reordered.train_jobs()} == seeds


def test_duplicate_job_keys_are_refused(tmp_path):
    job = Job(key=("a",), fn=study.train_job)
    with pytest.raises(ValueError, match="same key"):
        run_jobs([job, job], tmp_path)


def test_intervals_lie_inside_the_metric_ranges():
    """Score ∈ [−0.7, 1] (a step pays ≤ 1 and costs ≤ 0.7), fall rate ∈ [0, 1], and every
    interval holds its point, on bimodal made-up runs."""
    rng = np.random.default_rng(0)

    def run(controller, seed, falls):
        ret = np.where(falls, rng.uniform(-100, 200, 20), rng.uniform(950, 1000, 20))
        ep = {"return": ret, "fall": falls, "rms_sway_deg": np.where(falls, np.nan, 0.1)}
        ep["effort"] = rng.uniform(0, 0.1, 20)
        return study.Run("QuietStanding", 0.0, controller, seed, ep, None)

    runs = [run("ppo", k, rng.random(20) < 0.5) for k in range(5)]
    runs.append(run("lqr", None, np.zeros(20, bool)))
    for row in study.per_task(runs):
        lo, hi = {"score": (-0.7, 1.0), "fall_rate": (0, 1), "fall_pooled": (0, 1)}.get(
            row["metric"], (0.0, np.inf)
        )
        assert lo <= row["ci_low"] <= row["mean"] <= row["ci_high"] <= hi, row
    for row in study.aggregate(runs, ["QuietStanding"]):
        assert -0.7 <= row["ci_low"] <= row["point"] <= row["ci_high"] <= 1.0, row
    for row in study.probability_of_improvement(runs, ["QuietStanding"]):
        assert 0.0 <= row["ci_low"] <= row["point"] <= row["ci_high"] <= 1.0, row


def _aggregate_files(out: Path) -> dict[str, bytes]:
    return {name: (out / name).read_bytes() for name in ("aggregate.csv", "per_task.csv")}


@pytest.mark.slow
def test_two_node_cluster_gives_the_local_files(tmp_path, no_ray):
    """The same plan on a local Ray and on a two-node cluster (one CPU each) writes byte-identical
    aggregate tables."""
    from ray.cluster_utils import Cluster

    local = tmp_path / "local"
    runs = study.run_study(SMALL, local, progress=False)
    study.write_study(SMALL, local, runs, wall_s=0.0)
    ray.shutdown()

    cluster = Cluster(initialize_head=True, head_node_args={"num_cpus": 1})
    cluster.add_node(num_cpus=1)
    try:
        remote = tmp_path / "cluster"
        runs = study.run_study(SMALL, remote, address=cluster.address, progress=False)
        nodes = {json.loads(p.read_text())["node"] for p in remote.rglob("done.json")}
        study.write_study(SMALL, remote, runs, wall_s=0.0)
        assert len(nodes) == 2, "the jobs should have run on both nodes"
    finally:
        ray.shutdown()
        cluster.shutdown()
    assert _aggregate_files(remote) == _aggregate_files(local)


@pytest.mark.slow
def test_an_interrupted_study_resumes_without_retraining(tmp_path):
    """Kill a study after its first training job finishes; the rerun keeps that job's files
    untouched and trains only the others."""
    out = tmp_path / "study"
    cmd = [sys.executable, "-m", "baselines.study", "--tasks", "QuietStanding", "--algos", "ppo"]
    cmd += ["--train-seeds", "3", "--timesteps", "2048", "--eval-seeds", "2", "--out", str(out)]
    cmd += ["--no-progress"]
    env = {**os.environ, "RAY_ADDRESS": ""}
    # One CPU, so the three training jobs run one after the other.
    # A shell that started the suite in the background ignores SIGINT, and a Python started
    # with SIGINT ignored installs no KeyboardInterrupt handler: restore it for the child.
    first = subprocess.Popen(
        [*cmd[:3], "--cpus", "1", *cmd[3:]],
        cwd=ROOT,
        env=env,
        stderr=subprocess.DEVNULL,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    models = out / "models" / "QuietStanding" / "0ms" / "ppo"
    deadline = time.monotonic() + 240
    while not any(models.glob("seed*/done.json")):
        assert first.poll() is None, "the study ended before any job finished"
        assert time.monotonic() < deadline, "no training job finished in time"
        time.sleep(0.2)
    first.send_signal(signal.SIGINT)  # Ctrl-C: the driver cancels its jobs and stops Ray
    try:
        first.wait(timeout=60)
    except subprocess.TimeoutExpired:
        first.kill()
        first.wait()
    done = {
        p.parent.name: (p.read_bytes(), p.stat().st_mtime_ns) for p in models.glob("*/done.json")
    }
    zips = {p.parent.name: p.read_bytes() for p in models.glob("*/model.zip")}
    assert 1 <= len(done) < 3
    subprocess.run(cmd, cwd=ROOT, env=env, check=True, capture_output=True)
    for seed, (data, mtime) in done.items():
        p = models / seed / "done.json"
        assert p.read_bytes() == data and p.stat().st_mtime_ns == mtime, f"{seed} was retrained"
        assert (models / seed / "model.zip").read_bytes() == zips[seed]
    assert sorted(p.parent.name for p in models.glob("*/done.json")) == ["seed0", "seed1", "seed2"]
    assert (out / "aggregate.csv").exists()
