"""One scheduler for the harness: every training and evaluation run is a Ray task.

- :func:`connect` starts a local single-node Ray (``ray.init()``: this machine's CPUs) or joins
  a cluster (``address="auto"``, or the ``RAY_ADDRESS`` environment variable).
- A :class:`Job` asks for one CPU. Its function sets torch and the env batch to one thread each
  (``baselines.train`` does), so that nothing is oversubscribed: Ray runs as many jobs at once as
  there are CPUs.
- Each job is identified by its :attr:`Job.key` and seeded from it (:func:`job_seed`), so its
  result does not depend on where or in what order the jobs ran.
- A job runs in a scratch directory on whichever node it lands on and returns the files it wrote,
  with a small JSON-able result; the driver writes them under ``root / job.path`` and marks the job
  finished with ``done.json``, written last. :func:`run_jobs` skips the jobs that are finished, so
  rerunning an interrupted study retrains nothing that had finished. Nothing assumes a file system
  shared between the nodes: a job's input files (a trained model, for its evaluation) travel with
  it.
- Progress: one bar over the jobs and one per running job (fed by a small Ray actor) when standard
  error is a terminal; otherwise one plain line per finished job, so that a log file gets no
  interleaved bars.

>>> from baselines.schedule import job_seed
>>> job_seed("ppo", "QuietStanding", "0ms", "0") == job_seed("ppo", "QuietStanding", "0ms", "0")
True
>>> job_seed("ppo", "QuietStanding", "0ms", "0") != job_seed("ppo", "QuietStanding", "0ms", "1")
True
"""

from __future__ import annotations

import hashlib
import json
import logging
import os
import sys
import tempfile
import time
import zlib
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["Job", "connect", "job_seed", "run_jobs"]

#: The file that marks a finished job (its result, wall time and node), written last.
DONE = "done.json"


def job_seed(*key: str) -> int:
    """A 31-bit seed derived from a job's key alone (NumPy's ``SeedSequence`` over the CRC-32 of
    each part), the same on every node and in every order of execution."""
    entropy = [zlib.crc32(str(part).encode()) for part in key]
    return int(np.random.SeedSequence(entropy).generate_state(1)[0] >> 1)


@dataclass(frozen=True)
class Job:
    """One unit of work.

    ``fn(workdir, report, **kwargs)`` runs in a scratch directory ``workdir`` holding the job's
    :attr:`inputs`, writes its output files there, calls ``report(done_units)`` now and then, and
    returns a JSON-able dict. ``fn`` must be a module-level function (Ray pickles it by name).
    """

    #: Identifies the job; its output directory is ``root / "/".join(key)``.
    key: tuple[str, ...]
    fn: Callable[..., dict[str, Any]]
    kwargs: Mapping[str, Any] = field(default_factory=dict)
    #: Progress units of the job (env steps for training; 0: no per-job bar).
    total: int = 0
    #: Files the job needs, by the name it reads them under: paths under the driver's ``root``.
    inputs: Mapping[str, Path] = field(default_factory=dict)
    #: What the progress line calls it.
    label: str = ""

    @property
    def path(self) -> Path:
        return Path(*self.key)

    @property
    def name(self) -> str:
        return self.label or "/".join(self.key)


def connect(address: str | None = None, num_cpus: int | None = None) -> None:
    """Join the Ray cluster at ``address`` (``"auto"``, ``"ray://..."``; ``None``: the
    ``RAY_ADDRESS`` environment variable, or else a new local Ray on ``num_cpus`` CPUs, default
    all of this machine's). Does nothing if this process is already connected."""
    import ray

    if ray.is_initialized():
        return
    address = address or os.environ.get("RAY_ADDRESS") or None
    # Ray's start-up INFO lines would land between the progress bars; warnings still show.
    kwargs: dict[str, Any] = {
        "include_dashboard": False,
        "log_to_driver": True,
        "logging_level": logging.WARNING,
    }
    if address is None:
        # "local" starts a new Ray here; Ray's own default would join whichever cluster was
        # started last on this machine (ray start, or another program's cluster_utils.Cluster).
        address = "local"
        kwargs["num_cpus"] = num_cpus or os.cpu_count() or 1
    # Every node's workers import the harness (baselines/) from this copy, shipped by Ray; the
    # package itself (swaygym) must be installed on every node. A PYTHONPATH set here (a checkout
    # used without installing it) is passed on, which serves a cluster on this machine.
    runtime_env: dict[str, Any] = {"py_modules": [str(Path(__file__).resolve().parent)]}
    if os.environ.get("PYTHONPATH"):
        runtime_env["env_vars"] = {"PYTHONPATH": os.environ["PYTHONPATH"]}
    ray.init(address=address, runtime_env=runtime_env, **kwargs)


def spec(root: Path, job: Job) -> dict[str, Any]:
    """What determines a job's result: its keyword arguments and the SHA-256 of each input file
    (JSON-normalised, so that it compares with the stored one)."""
    inputs = {
        name: hashlib.sha256((root / path).read_bytes()).hexdigest()
        for name, path in sorted(job.inputs.items())
    }
    return dict(json.loads(json.dumps({"kwargs": dict(job.kwargs), "inputs": inputs})))


def finished(root: Path, job: Job) -> dict[str, Any] | None:
    """The stored result of ``job`` under ``root`` (``None`` if it has not finished).

    Raises:
        ValueError: The directory holds a finished job of the same key with other settings (say
            another ``timesteps``, or another model to evaluate): its result would be wrong for
            this job, and it is not overwritten either.
    """
    done = root / job.path / DONE
    if not done.exists():
        return None
    stored = json.loads(done.read_text())
    want = spec(root, job)
    if stored.get("spec") != want:
        old = stored.get("spec", {})
        diff = {
            k: (old.get("kwargs", {}).get(k), v)
            for k, v in want["kwargs"].items()
            if old.get("kwargs", {}).get(k) != v
        }
        if old.get("inputs") != want["inputs"]:
            diff["inputs"] = ("other files", "these files")
        raise ValueError(
            f"{root / job.path} holds a finished job with other settings (stored, wanted: "
            f"{diff}); use another output directory or delete that one"
        )
    return dict(stored["result"])


def run_jobs(
    jobs: Iterable[Job],
    root: str | Path,
    *,
    address: str | None = None,
    num_cpus: int | None = None,
    progress: bool = True,
    desc: str = "jobs",
) -> dict[tuple[str, ...], dict[str, Any]]:
    """Run every job that has not finished under ``root``, as Ray tasks of one CPU each, on the
    cluster at ``address`` or a local Ray of ``num_cpus`` (see :func:`connect`).

    Returns:
        Each job's result by key, the finished ones read back from ``done.json``.

    Raises:
        RuntimeError: A job failed (naming it). The jobs that had finished stay finished; the
            others are cancelled.
        ValueError: Two jobs share a key.
    """
    root = Path(root)
    jobs = list(jobs)
    keys = [job.key for job in jobs]
    if len(set(keys)) != len(keys):
        dup = sorted({k for k in keys if keys.count(k) > 1})
        raise ValueError(f"jobs with the same key {dup}: each job needs its own key")
    results: dict[tuple[str, ...], dict[str, Any]] = {}
    pending = []
    for job in jobs:
        result = finished(root, job)
        if result is None:
            pending.append(job)
        else:
            results[job.key] = result
    if not pending:
        return results
    connect(address, num_cpus)
    with _Display(len(jobs), len(results), progress, desc) as display:
        _execute_all(pending, root, results, display)
    return results


def _execute_all(
    pending: list[Job],
    root: Path,
    results: dict[tuple[str, ...], dict[str, Any]],
    display: _Display,
) -> None:
    import ray

    tracker = ray.remote(num_cpus=0)(_Tracker).remote()
    task = ray.remote(num_cpus=1, max_retries=0)(_run_one)
    refs = {}
    for job in pending:
        inputs = {name: (root / path).read_bytes() for name, path in job.inputs.items()}
        ref = task.remote(job.fn, dict(job.kwargs), inputs, job.key, tracker)
        refs[ref] = job
    waiting = list(refs)
    try:
        while waiting:
            ready, waiting = ray.wait(waiting, num_returns=1, timeout=0.5)
            display.update(ray.get(tracker.snapshot.remote()), {j.key: j for j in pending})
            for ref in ready:
                job = refs[ref]
                try:
                    files, result, wall, node = ray.get(ref)
                except Exception as error:
                    raise RuntimeError(f"job {job.name} failed: {error}") from error
                _store(root / job.path, files, result, wall, node, spec(root, job))
                results[job.key] = result
                display.finished(job, wall)
    except BaseException:
        for ref in waiting:
            ray.cancel(ref, force=True)
        raise


def _store(
    out: Path,
    files: Mapping[str, bytes],
    result: dict[str, Any],
    wall: float,
    node: str,
    job_spec: dict[str, Any],
) -> None:
    """Write a job's files under ``out``, then ``done.json`` (atomically, last): its result,
    wall time, node and :func:`spec`."""
    out.mkdir(parents=True, exist_ok=True)
    for name, data in files.items():
        target = out / name
        target.parent.mkdir(parents=True, exist_ok=True)
        target.write_bytes(data)
    tmp = out / (DONE + ".tmp")
    done = {"result": result, "wall_s": wall, "node": node, "spec": job_spec}
    tmp.write_text(json.dumps(done, indent=1) + "\n")
    tmp.replace(out / DONE)


def _run_one(
    fn: Callable[..., dict[str, Any]],
    kwargs: dict[str, Any],
    inputs: Mapping[str, bytes],
    key: tuple[str, ...],
    tracker: Any,
) -> tuple[dict[str, bytes], dict[str, Any], float, str]:
    """The Ray task: run ``fn`` in a scratch directory and return the files it wrote."""
    import ray

    start = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="swaygym-job-") as tmp:
        work = Path(tmp)
        for name, data in inputs.items():
            (work / name).parent.mkdir(parents=True, exist_ok=True)
            (work / name).write_bytes(data)
        last = [0.0]

        def report(done: int) -> None:  # at most a few messages a second
            now = time.perf_counter()
            if now - last[0] >= 0.25:
                last[0] = now
                tracker.update.remote(key, int(done))

        result = fn(work, report, **kwargs)
        files = {
            str(p.relative_to(work)): p.read_bytes()
            for p in sorted(work.rglob("*"))
            if p.is_file() and str(p.relative_to(work)) not in inputs
        }
    node = ray.get_runtime_context().get_node_id()
    return files, result, time.perf_counter() - start, node


class _Tracker:
    """Progress of the running jobs, by key (a Ray actor)."""

    def __init__(self) -> None:
        self.done: dict[tuple[str, ...], int] = {}

    def update(self, key: tuple[str, ...], done: int) -> None:
        self.done[tuple(key)] = done

    def snapshot(self) -> dict[tuple[str, ...], int]:
        return dict(self.done)


class _Display:
    """One bar over the jobs and one per running job on a terminal; plain lines otherwise."""

    def __init__(self, total: int, done: int, progress: bool, desc: str) -> None:
        from tqdm.auto import tqdm

        self.tqdm = tqdm
        self.total, self.done, self.desc = total, done, desc
        self.enabled = progress
        self.interactive = progress and sys.stderr.isatty()
        self.bars: dict[tuple[str, ...], Any] = {}
        self.free: list[int] = []
        self.overall = (
            tqdm(total=total, initial=done, desc=desc, unit="job", position=0, dynamic_ncols=True)
            if self.interactive
            else None
        )
        if progress and not self.interactive:
            print(f"{desc}: {total - done} to run, {done} already finished", file=sys.stderr)

    def __enter__(self) -> _Display:
        return self

    def __exit__(self, *exc: Any) -> None:
        for bar in self.bars.values():
            bar.close()
        if self.overall is not None:
            self.overall.close()

    def update(self, snapshot: Mapping[tuple[str, ...], int], jobs: Mapping[Any, Job]) -> None:
        if not self.interactive:
            return
        for key, n in snapshot.items():
            job = jobs.get(tuple(key))
            if job is None or job.total <= 0:
                continue
            bar = self.bars.get(job.key)
            if bar is None:
                position = self.free.pop(0) if self.free else len(self.bars) + 1
                bar = self.tqdm(
                    total=job.total,
                    desc=job.name,
                    unit="step",
                    position=position,
                    leave=False,
                    dynamic_ncols=True,
                )
                bar.position_ = position
                self.bars[job.key] = bar
            bar.update(min(n, job.total) - bar.n)

    def finished(self, job: Job, wall: float) -> None:
        self.done += 1
        bar = self.bars.pop(job.key, None)
        if bar is not None:
            self.free.append(bar.position_)
            self.free.sort()
            bar.close()
        if self.overall is not None:
            self.overall.update(1)
            self.overall.set_postfix_str(f"last: {job.name}", refresh=True)
        elif self.enabled:
            print(f"[{self.done}/{self.total}] {job.name}: {wall:.0f} s", file=sys.stderr)
