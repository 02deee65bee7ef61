"""The study survives its cluster: a lost worker, a lost node, a killed driver, a job that raises
and stored files that were damaged, each against an undisturbed run of the same plan.

The plan trains PPO on QuietStanding with two seeds for two rollouts (so a checkpoint exists
between them) and evaluates every arm on two of the protocol's test seeds. "Byte-identical" is
the study's tables (``aggregate.csv``, ``per_task.csv``) and every ``episodes.csv``; the trained
model is compared by its parameters and optimizer states (SB3's ``model.zip`` also holds
wall-clock fields and zip time stamps, which differ between any two runs).
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

ray = pytest.importorskip("ray")
pytest.importorskip("rliable")
torch = pytest.importorskip("torch")

from conftest import bit_identical, saved_state  # noqa: E402

from baselines import schedule, study  # noqa: E402
from baselines.schedule import Job, JobContext, JobsFailed, run_jobs  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent

#: The command line of the plan (two PPO rollouts of 16 envs × 1024 steps, two test seeds).
ARGS = ["--tasks", "QuietStanding", "--algos", "ppo", "--train-seeds", "2"]
ARGS += ["--timesteps", "32768", "--eval-seeds", "2", "--no-progress"]
PLAN = study._args(ARGS)[1]
TABLES = ("aggregate.csv", "per_task.csv")

pytestmark = pytest.mark.slow


def _processes(title: str) -> list[int]:
    """The pids whose process title (Ray names a task's worker ``ray::<task name>``) starts
    with ``title``."""
    pids = []
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                cmdline = (entry / "cmdline").read_bytes().split(b"\0")[0].decode()
            except OSError:
                continue
            if cmdline.startswith(title):
                pids.append(int(entry.name))
    return pids


def _parent(pid: int) -> int:
    return int((Path("/proc") / str(pid) / "stat").read_text().rsplit(")", 1)[1].split()[1])


def _outputs(out: Path) -> dict[str, bytes]:
    """The study's tables and every evaluation's episodes, by path."""
    files = {name: (out / name).read_bytes() for name in TABLES}
    for p in sorted(out.glob("eval/**/episodes.csv")):
        files[str(p.relative_to(out))] = p.read_bytes()
    return files


def _model(out: Path, seed: int) -> Path:
    return out / "models" / "QuietStanding" / "0ms" / "ppo" / f"seed{seed}"


def _run(out: Path, **kw) -> None:
    runs = study.run_study(PLAN, out, progress=False, **kw)
    study.write_study(PLAN, out, runs, wall_s=0.0)


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """The plan undisturbed, without checkpoints (default interval, longer than its jobs), on a
    local Ray of two CPUs that the module's in-process tests share."""
    out = tmp_path_factory.mktemp("reference") / "study"
    schedule.connect(num_cpus=2)
    _run(out)
    yield out
    ray.shutdown()


def _kill_when_checkpointed(out: Path, kill, found: dict) -> threading.Thread:
    """A thread that waits for a training job's first checkpoint on disk and then calls
    ``kill(seed)``, which returns whether it killed something."""

    def watch() -> None:
        deadline = time.monotonic() + 300
        while time.monotonic() < deadline and "seed" not in found:
            for seed in PLAN.train_seeds:
                if (_model(out, seed) / "checkpoint" / "manifest.json").exists() and kill(seed):
                    found["seed"] = seed
                    return
            time.sleep(0.05)

    thread = threading.Thread(target=watch, daemon=True)
    thread.start()
    return thread


def _assert_same_as(out: Path, reference: Path, resumed_seed: int) -> None:
    assert _outputs(out) == _outputs(reference)
    for seed in PLAN.train_seeds:
        ours, theirs = _model(out, seed) / "model.zip", _model(reference, seed) / "model.zip"
        assert bit_identical(saved_state(ours), saved_state(theirs)), f"seed {seed}'s model differs"
        assert not (_model(out, seed) / "checkpoint").exists(), "a finished job keeps no checkpoint"
    done = json.loads((_model(out, resumed_seed) / "done.json").read_text())
    assert done["attempts"] == 2 and done["resumed"], done


def test_a_worker_killed_mid_training_is_retried_from_its_checkpoint(tmp_path, reference):
    """SIGKILL a training job's worker after its first checkpoint: the study finishes, its
    tables and models equal the undisturbed run's, and the job ran twice, resuming."""
    out = tmp_path / "study"

    def kill(seed: int) -> bool:
        pids = _processes(f"ray::PPO QuietStanding 0ms seed {seed}")
        for pid in pids:
            os.kill(pid, signal.SIGKILL)
        return bool(pids)

    found: dict = {}
    watcher = _kill_when_checkpointed(out, kill, found)
    _run(out, checkpoint_s=0.0)
    watcher.join(timeout=1)
    assert "seed" in found, "no training worker was killed mid-training"
    _assert_same_as(out, reference, found["seed"])


def test_damaged_stored_files_are_detected_and_redone(tmp_path, reference, capsys):
    """A truncated model.zip and an edited episodes.csv in a finished study: the rerun says
    so, redoes those jobs (and the evaluation of the retrained model), leaves the rest, and
    writes the same tables."""
    out = tmp_path / "study"
    shutil.copytree(reference, out)
    model = _model(out, 0) / "model.zip"
    model.write_bytes(model.read_bytes()[:1000])
    episodes = out / "eval" / "QuietStanding" / "0ms" / "lqr" / "episodes.csv"
    episodes.write_text(episodes.read_text().replace("1", "2", 1))
    before = {p: p.stat().st_mtime_ns for p in out.rglob("done.json")}
    _run(out)
    err = capsys.readouterr().err
    assert "model.zip (changed: SHA-256 differs)" in err and "episodes.csv (changed" in err
    redone = {
        p.relative_to(out).parent.as_posix() for p in before if p.stat().st_mtime_ns != before[p]
    }
    assert redone == {
        "models/QuietStanding/0ms/ppo/seed0",
        "eval/QuietStanding/0ms/ppo/seed0",  # its input, the model, changed
        "eval/QuietStanding/0ms/lqr",
    }
    assert _outputs(out) == _outputs(reference)
    assert bit_identical(saved_state(model), saved_state(_model(reference, 0) / "model.zip"))


def test_a_missing_file_or_torn_done_json_is_not_trusted(tmp_path, reference, capsys):
    out = tmp_path / "study"
    shutil.copytree(reference, out)
    (out / "eval" / "QuietStanding" / "0ms" / "constant" / "episodes.csv").unlink()
    torn = out / "eval" / "QuietStanding" / "0ms" / "lqr" / "done.json"
    torn.write_text(torn.read_text()[:50])
    _run(out)
    err = capsys.readouterr().err
    assert "episodes.csv (missing)" in err and "unreadable" in err
    assert _outputs(out) == _outputs(reference)


def _toy(work: Path, report, *, name: str, flag: str | None) -> dict:
    """A job that raises while the file ``flag`` exists (its "bug")."""
    if flag is not None and Path(flag).exists():
        raise RuntimeError(f"toy job {name} cannot run while {flag} exists")
    (work / "out.txt").write_text(name)
    report(1)
    return {"name": name}


def test_a_job_that_raises_fails_alone_and_a_rerun_runs_only_it(tmp_path, reference):
    """The other jobs finish; the error names the job and carries its traceback; after the
    fix, a rerun runs that job only."""
    ray.cloudpickle.register_pickle_by_value(sys.modules[__name__])  # the workers lack tests/
    flag = tmp_path / "bug"
    flag.touch()
    jobs = [
        Job(key=("toy", n), fn=_toy, kwargs={"name": n, "flag": str(flag) if n == "b" else None})
        for n in "abc"
    ]
    root = tmp_path / "root"
    with pytest.raises(JobsFailed) as failed:
        run_jobs(jobs, root, progress=False)
    assert list(failed.value.failures) == ["toy/b"]
    assert ", in _toy" in failed.value.failures["toy/b"]  # the traceback
    assert "\x1b[" not in failed.value.failures["toy/b"]  # without the terminal colours
    assert "toy job b cannot run" in str(failed.value)
    assert not (root / "toy" / "b" / "done.json").exists()
    kept = {n: (root / "toy" / n / "done.json").stat().st_mtime_ns for n in "ac"}
    flag.unlink()  # the fix
    results = run_jobs(jobs, root, progress=False)
    assert {k[1]: r["name"] for k, r in results.items()} == {"a": "a", "b": "b", "c": "c"}
    assert {n: (root / "toy" / n / "done.json").stat().st_mtime_ns for n in "ac"} == kept


def _sleeper(work: Path, report, *, seconds: float, fail: bool) -> dict:
    if fail:
        raise ValueError("the bug")
    time.sleep(seconds)
    return {}


class _SlowTracker:
    """A tracker whose checkpoint store answers after 0.75 s (a busy driver)."""

    def checkpoint(self, key):
        time.sleep(0.75)

    def put_checkpoint(self, key, files):
        time.sleep(0.75)


def _checkpointing_task(tracker) -> tuple[float, float]:
    start = time.time()
    context = JobContext(("ckpt",), tracker, 0.0)
    assert context.latest() is None
    context.save({"a": b"1"})
    time.sleep(0.5)
    return start, time.time()


def test_a_job_waiting_on_its_checkpoints_keeps_its_cpu(reference):
    """A Ray task blocked in ``ray.get`` lends its CPU to the next pending task, which then runs
    beside it: a job's checkpoint calls to the driver must not. Three one-CPU jobs on the
    module's two CPUs, each waiting on two slow checkpoint calls, run two at a time."""
    ray.cloudpickle.register_pickle_by_value(sys.modules[__name__])
    tracker = ray.remote(num_cpus=0)(_SlowTracker).remote()
    task = ray.remote(num_cpus=1)(_checkpointing_task)
    spans = ray.get([task.remote(tracker) for _ in range(3)])
    most = max(sum(s <= t < e for s, e in spans) for t, _ in spans)
    assert most == 2, f"{most} jobs ran at once on 2 CPUs: {sorted(spans)}"


def test_fail_fast_stops_at_the_first_failure(tmp_path, reference):
    """With ``fail_fast`` the first failure ends the run and cancels the jobs still running."""
    ray.cloudpickle.register_pickle_by_value(sys.modules[__name__])
    jobs = [
        Job(key=("slow", n), fn=_sleeper, kwargs={"seconds": 60.0, "fail": False}) for n in "ac"
    ]
    jobs.insert(1, Job(key=("slow", "b"), fn=_sleeper, kwargs={"seconds": 0.0, "fail": True}))
    start = time.monotonic()
    with pytest.raises(JobsFailed, match="slow/b: ValueError: the bug"):
        run_jobs(jobs, tmp_path, progress=False, fail_fast=True)
    assert time.monotonic() - start < 30, "the run waited for the jobs it should have cancelled"
    assert not list(tmp_path.rglob("done.json"))


def test_a_failed_study_exits_non_zero_naming_the_jobs(monkeypatch, capsys):
    def failing(*args, **kwargs):
        raise JobsFailed({"PPO QuietStanding 0ms seed 1": "Traceback ...\nValueError: boom"})

    monkeypatch.setattr(study, "run_study", failing)
    assert study.main(ARGS + ["--out", "unused"]) == 1
    err = capsys.readouterr().err
    assert "PPO QuietStanding 0ms seed 1: ValueError: boom" in err and "Rerun" in err


def test_a_killed_driver_and_a_rerun_give_the_same_tables(tmp_path, reference, capsys):
    """SIGKILL the driver mid-training: its local Ray goes with it, and the rerun resumes the
    training jobs from their checkpoints on disk and writes the undisturbed run's files."""
    out = tmp_path / "study"
    cmd = [sys.executable, "-m", "baselines.study", *ARGS, "--out", str(out)]
    env = {**os.environ, "RAY_ADDRESS": ""}
    driver = subprocess.Popen(
        [*cmd, "--checkpoint-every", "0"], cwd=ROOT, env=env, stderr=subprocess.DEVNULL
    )
    found: dict = {}

    def kill(seed: int) -> bool:
        driver.kill()
        return True

    _kill_when_checkpointed(out, kill, found).join(timeout=300)
    driver.wait(timeout=60)
    assert "seed" in found, "the driver was not killed mid-training"
    deadline = time.monotonic() + 60
    while _processes("ray::PPO QuietStanding") and time.monotonic() < deadline:
        time.sleep(0.5)
    assert not _processes("ray::PPO QuietStanding"), "the dead driver's workers live on"
    _run(out)  # the rerun, in this process (the same command but for its progress bars)
    assert "resuming from the checkpoint" in capsys.readouterr().err
    assert _outputs(out) == _outputs(reference)
    for seed in PLAN.train_seeds:
        ours, theirs = _model(out, seed) / "model.zip", _model(reference, seed) / "model.zip"
        assert bit_identical(saved_state(ours), saved_state(theirs)), f"seed {seed}'s model differs"


def test_a_node_removed_mid_study_is_survived(tmp_path, reference):
    """A two-node ``Cluster`` (one CPU each; the driver and its tracker on the head): remove the
    other node while a job trains there. The job is retried on the head from its checkpoint
    and the study writes the local run's files."""
    from ray.cluster_utils import Cluster

    ray.shutdown()  # the module's local Ray
    cluster = Cluster(initialize_head=True, head_node_args={"num_cpus": 1})
    worker = cluster.add_node(num_cpus=1)
    raylet = worker.all_processes["raylet"][0].process.pid
    out = tmp_path / "study"

    def remove(seed: int) -> bool:
        pids = _processes(f"ray::PPO QuietStanding 0ms seed {seed}")
        if not any(_parent(pid) == raylet for pid in pids):
            return False
        cluster.remove_node(worker)
        return True

    found: dict = {}
    watcher = _kill_when_checkpointed(out, remove, found)
    try:
        _run(out, address=cluster.address, checkpoint_s=0.0)
    finally:
        ray.shutdown()
        cluster.shutdown()
    watcher.join(timeout=1)
    assert "seed" in found, "no job was training on the removed node after a checkpoint"
    _assert_same_as(out, reference, found["seed"])
