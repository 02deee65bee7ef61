"""One scheduler for the harness: every training and evaluation run is a Ray task.

- :func:`connect` starts a local single-node Ray (``ray.init()``: this machine's CPUs) or joins
  a cluster (``address="auto"``, or the ``RAY_ADDRESS`` environment variable).
- A :class:`Job` asks for one CPU. Its function sets torch and the env batch to one thread each
  (``baselines.train`` does), so that nothing is oversubscribed: Ray runs as many jobs at once as
  there are CPUs.
- Each job is identified by its :attr:`Job.key` and seeded from it (:func:`job_seed`), so its
  result does not depend on where, in what order or in which attempt it ran.
- A job runs in a scratch directory on whichever node it lands on and returns the files it wrote,
  with a small JSON-able result; the driver writes them under ``root / job.path`` and marks the job
  finished with ``done.json``, written last, which holds the SHA-256 of every file. Nothing
  assumes a file system shared between the nodes: a job's input files (a trained model, for its
  evaluation) travel with it, and only the driver writes under ``root``.

What survives what (docs/study.md):

- **A lost worker or node** (SIGKILL, OOM kill, preemption): Ray runs the job again, up to
  ``max_retries`` times (:data:`MAX_RETRIES`); it is seeded from its key, so it gives the same
  result. A job that checkpoints (training does, through the :class:`JobContext` it is handed)
  resumes from its latest checkpoint, which the driver also keeps on disk
  (``root / job.path / checkpoint/``, with SHA-256s) and removes once the job has finished.
- **A job that raises** is not retried: it is reported with its traceback and the other jobs go
  on; :func:`run_jobs` then raises :class:`JobsFailed` naming every failed job (``fail_fast``
  stops at the first instead). A rerun runs only the jobs that have not finished.
- **Stored results are verified before reuse** (:func:`finished`): a job whose ``done.json`` is
  missing, unreadable or names a file that is missing or whose SHA-256 differs (truncated,
  edited) is run again, and the run says why; so is a job whose input files changed (the model
  it evaluates was retrained). A job stored with other settings is refused, not overwritten.
- **A killed driver** leaves at most a job whose files were half written, without its
  ``done.json`` (written last, atomically), or with a ``done.json`` whose hashes no longer match:
  either way the rerun redoes it. A local Ray started by the driver dies with it; on a cluster,
  the dead driver's tasks write nothing, since only the driver writes under ``root``.

Progress: one bar over the jobs and one per running job (fed by a small Ray actor) when standard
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
import re
import shutil
import sys
import tempfile
import time
import zlib
from collections.abc import Callable, Iterable, Mapping
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np

__all__ = [
    "CHECKPOINT_S",
    "MAX_RETRIES",
    "Job",
    "JobContext",
    "JobsFailed",
    "connect",
    "finished",
    "job_seed",
    "run_jobs",
]

#: The file that marks a finished job (its result, wall time, node and files' SHA-256), written
#: last.
DONE = "done.json"
#: The directory of a running job's latest checkpoint, beside its output files.
CHECKPOINT = "checkpoint"
#: Times Ray runs a job again whose worker or node died (not one that raised): Ray's own
#: default for tasks.
MAX_RETRIES = 3
#: Seconds between a job's checkpoints (at most a minute of training is lost to a dead worker).
CHECKPOINT_S = 60.0


def _sha256(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def _notice(text: str) -> None:
    """A line on standard error that does not break the progress bars."""
    from tqdm.auto import tqdm

    tqdm.write(text, file=sys.stderr)


class JobsFailed(RuntimeError):
    """Jobs that failed (raised, lost their worker more than ``max_retries`` times, or missed an
    input); every other job ran. ``failures`` maps each failed job's name to its error."""

    def __init__(self, failures: Mapping[str, str]) -> None:
        self.failures = dict(failures)
        lines = [f"{len(self.failures)} job(s) failed:"]
        lines += [f"  {name}: {_first_line(err)}" for name, err in self.failures.items()]
        lines.append("Rerun the same command to run only the jobs that did not finish.")
        super().__init__("\n".join(lines))


def _first_line(error: str) -> str:
    lines = [line for line in error.strip().splitlines() if line.strip()]
    return lines[-1].strip() if lines else "(no message)"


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
        name: _sha256((root / path).read_bytes()) for name, path in sorted(job.inputs.items())
    }
    return dict(json.loads(json.dumps({"kwargs": dict(job.kwargs), "inputs": inputs})))


def _changed_files(out: Path, hashes: Mapping[str, str]) -> list[str]:
    """The files of ``hashes`` under ``out`` that are missing or whose SHA-256 differs."""
    bad = []
    for name, digest in hashes.items():
        path = out / name
        if not path.is_file():
            bad.append(f"{name} (missing)")
        elif _sha256(path.read_bytes()) != digest:
            bad.append(f"{name} (changed: SHA-256 differs)")
    return bad


def reuse(jobs: Iterable[Job], root: Path, sources: Iterable[Path]) -> int:
    """Copy into ``root`` each job of ``jobs`` that is not finished there but is under one of
    ``sources`` (the first that has it), finished with the same settings (its stored spec);
    returns how many were copied, and says so on standard error. This is how a run starts
    from the published models (``docs/study``, ``docs/sensing``) instead of training them
    again; :func:`finished` then verifies each copy as it verifies any stored result."""
    sources = [Path(s) for s in sources]
    copied = 0
    for job in jobs:
        if (root / job.path / DONE).exists():
            continue
        for src in sources:
            done = src / job.path / DONE
            if done.exists() and json.loads(done.read_text()).get("spec") == spec(src, job):
                shutil.copytree(src / job.path, root / job.path, dirs_exist_ok=True)
                copied += 1
                break
    if copied:
        _notice(f"reusing {copied} finished training runs from {', '.join(map(str, sources))}")
    return copied


def finished(root: Path, job: Job) -> dict[str, Any] | None:
    """The stored result of ``job`` under ``root``, verified (``None``: run it, and a notice
    says why when a stored result is rejected).

    A stored result is rejected when its ``done.json`` is unreadable, when a file it lists is
    missing or its SHA-256 differs, or when the job's input files differ from those it ran on.
    A ``done.json`` written before hashes were kept is adopted: its files are hashed as they are.

    Raises:
        ValueError: The directory holds a finished job of the same key with other settings (say
            another ``timesteps``): its result would be wrong for this job, and it is not
            overwritten either.
    """
    out = root / job.path
    done = out / DONE
    if not done.exists():
        return None
    try:
        stored = json.loads(done.read_text())
        result = dict(stored["result"])
    except (ValueError, KeyError, TypeError) as error:
        _notice(f"{job.name}: {done} is unreadable ({error}); running the job again")
        return None
    want = spec(root, job)
    old = stored.get("spec", {})
    if old.get("kwargs") != want["kwargs"]:
        diff = {
            k: (old.get("kwargs", {}).get(k), v)
            for k, v in want["kwargs"].items()
            if old.get("kwargs", {}).get(k) != v
        }
        raise ValueError(
            f"{out} holds a finished job with other settings (stored, wanted: {diff}); use "
            "another output directory or delete that one"
        )
    if old.get("inputs") != want["inputs"]:
        changed = sorted(
            k for k in want["inputs"] if old.get("inputs", {}).get(k) != want["inputs"][k]
        )
        _notice(f"{job.name}: its inputs {changed} changed since it ran; running it again")
        return None
    if "files" not in stored:
        names = [str(p.relative_to(out)) for p in sorted(out.rglob("*")) if p.is_file()]
        hashes = {n: _sha256((out / n).read_bytes()) for n in names if n != DONE}
        _write_json(done, {**stored, "files": hashes})
        _notice(
            f"{job.name}: stored before files were hashed; adopted {len(hashes)} files as they are"
        )
        return result
    bad = _changed_files(out, stored["files"])
    if bad:
        _notice(f"{job.name}: {', '.join(bad)} in {out}; running the job again")
        return None
    return result


def _write_json(path: Path, data: Mapping[str, Any]) -> None:
    """Write ``data`` as JSON at ``path`` atomically (a reader sees the old file or the new)."""
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(json.dumps(data, indent=1) + "\n")
    tmp.replace(path)


def _write_marked(
    out: Path, files: Mapping[str, bytes], marker: str, content: Mapping[str, Any]
) -> None:
    """Write ``files`` under ``out``, then the JSON file ``marker``: ``content`` with each
    file's SHA-256. The marker goes first and comes back last, so that files half written are
    never taken for whole ones (``done.json`` of a job, ``manifest.json`` of a checkpoint)."""
    out.mkdir(parents=True, exist_ok=True)
    (out / marker).unlink(missing_ok=True)
    for name, data in files.items():
        target = out / name
        target.parent.mkdir(parents=True, exist_ok=True)
        target.write_bytes(data)
    hashes = {name: _sha256(data) for name, data in sorted(files.items())}
    _write_json(out / marker, {**content, "files": hashes})


def run_jobs(
    jobs: Iterable[Job],
    root: str | Path,
    *,
    address: str | None = None,
    num_cpus: int | None = None,
    progress: bool = True,
    desc: str = "jobs",
    fail_fast: bool = False,
    max_retries: int = MAX_RETRIES,
    checkpoint_s: float = CHECKPOINT_S,
) -> dict[tuple[str, ...], dict[str, Any]]:
    """Run every job that has not finished under ``root`` (:func:`finished`), as Ray tasks of
    one CPU each, on the cluster at ``address`` or a local Ray of ``num_cpus`` (see
    :func:`connect`).

    A job whose worker or node dies is run again up to ``max_retries`` times, from its latest
    checkpoint if it saved one (every ``checkpoint_s`` s at most). A job that raises, or misses
    an input file, fails; the others go on unless ``fail_fast``.

    Returns:
        Each job's result by key, the finished ones read back from ``done.json``.

    Raises:
        JobsFailed: Jobs failed (naming each), after every other job ran; with ``fail_fast``,
            at the first failure, the jobs still running cancelled. Finished jobs stay finished.
        ValueError: Two jobs share a key, or ``max_retries`` or ``checkpoint_s`` is negative.
    """
    root = Path(root)
    jobs = list(jobs)
    keys = [job.key for job in jobs]
    if len(set(keys)) != len(keys):
        dup = sorted({k for k in keys if keys.count(k) > 1})
        raise ValueError(f"jobs with the same key {dup}: each job needs its own key")
    if max_retries < 0 or not checkpoint_s >= 0:
        raise ValueError(
            f"max_retries = {max_retries} and checkpoint_s = {checkpoint_s} must be ≥ 0"
        )
    results: dict[tuple[str, ...], dict[str, Any]] = {}
    failures: dict[str, str] = {}
    pending = []
    for job in jobs:
        missing = [str(root / p) for p in job.inputs.values() if not (root / p).is_file()]
        if missing:
            failures[job.name] = f"not run: its input files {missing} are missing"
            continue
        result = finished(root, job)
        if result is None:
            pending.append(job)
        else:
            results[job.key] = result
    if failures and fail_fast:
        raise JobsFailed(failures)
    if pending:
        connect(address, num_cpus)
        with _Display(len(jobs), len(results), progress, desc) as display:
            run = _Run(root, results, failures, display, fail_fast)
            run.execute(pending, max_retries, checkpoint_s)
    if failures:
        raise JobsFailed(failures)
    return results


class _Run:
    """The driver's side of :func:`run_jobs`: submits the jobs, stores what they return and
    the checkpoints they send, and collects the failures."""

    def __init__(
        self,
        root: Path,
        results: dict[tuple[str, ...], dict[str, Any]],
        failures: dict[str, str],
        display: _Display,
        fail_fast: bool,
    ) -> None:
        self.root, self.results, self.failures = root, results, failures
        self.display, self.fail_fast = display, fail_fast
        self.seen_version = 0
        self.starts: dict[tuple[str, ...], int] = {}
        self.max_retries = 0

    def execute(self, pending: list[Job], max_retries: int, checkpoint_s: float) -> None:
        import ray

        # The tracker keeps progress and checkpoints; it lives on the head node (Ray gives the
        # head the resource below), so that losing any other node loses neither.
        head = {"node:__internal_head__": 0.001}
        # (Any: an actor handle's methods get their .remote at run time; Ray's stubs lack it.)
        tracker: Any = ray.remote(num_cpus=0, resources=head)(_Tracker).remote()
        self.by_key = {job.key: job for job in pending}
        for job in pending:
            stored = read_checkpoint(self.root / job.path, spec(self.root, job))
            if stored is not None:
                _ask(partial(tracker.put_checkpoint.remote, job.key, stored))
                _notice(f"{job.name}: resuming from the checkpoint in {self.root / job.path}")
        self.seen_version = _ask(tracker.version.remote)
        self.max_retries = max_retries
        task = ray.remote(num_cpus=1, max_retries=max_retries, retry_exceptions=False)(_run_one)
        refs = {}
        for job in pending:
            inputs = {name: (self.root / path).read_bytes() for name, path in job.inputs.items()}
            # The task's name is its worker's process title: `ps` shows "ray::<job name>".
            ref = task.options(name=job.name).remote(
                job.fn, dict(job.kwargs), inputs, job.key, tracker, checkpoint_s
            )
            refs[ref] = job
        waiting = list(refs)
        try:
            while waiting:
                ready, waiting = ray.wait(waiting, num_returns=1, timeout=0.5)
                self._poll(tracker)
                for ref in ready:
                    self._collect(refs[ref], ref, tracker)
        except BaseException:
            for ref in waiting:
                ray.cancel(ref, force=True)
            raise

    def _poll(self, tracker: Any) -> None:
        """Progress bars, and the checkpoints sent since the last poll written to disk."""

        snapshot, version, starts = _ask(tracker.snapshot.remote)
        self.display.update(snapshot, self.by_key)
        for key, n in starts.items():
            if n > self.starts.get(key, 1):
                job = self.by_key[tuple(key)]
                _notice(
                    f"{job.name}: its worker or node was lost; attempt {n} of "
                    f"{self.max_retries + 1} (from its latest checkpoint, if it saved one)"
                )
            self.starts[key] = n
        if version > self.seen_version:
            since = _ask(lambda: tracker.checkpoints_since.remote(self.seen_version))
            for key, files in since.items():
                job = self.by_key[tuple(key)]
                write_checkpoint(self.root / job.path, files, spec(self.root, job))
            self.seen_version = version

    def _collect(self, job: Job, ref: Any, tracker: Any) -> None:
        import ray

        try:
            files, result, wall, node = ray.get(ref)
        except Exception as error:  # the job raised, or its worker died max_retries + 1 times
            text = re.sub(r"\x1b\[[0-9;]*m", "", str(error))  # Ray colours the task's name
            self.failures[job.name] = text
            _notice(f"job {job.name} failed:\n{text}")
            self.display.failed(job)
            if self.fail_fast:
                raise JobsFailed(self.failures) from error
            return
        attempts, resumed = _ask(lambda: tracker.attempts.remote(job.key))
        tracker.forget.remote(job.key)
        meta = {"wall_s": wall, "node": node, "attempts": attempts, "resumed": resumed}
        _store(self.root / job.path, files, result, meta, spec(self.root, job))
        self.results[job.key] = result
        self.display.finished(job, wall)


def _store(
    out: Path,
    files: Mapping[str, bytes],
    result: dict[str, Any],
    meta: Mapping[str, Any],
    job_spec: dict[str, Any],
) -> None:
    """Write a job's files under ``out``, then ``done.json`` (atomically, last): its result,
    ``meta`` (wall time, node, attempts), :func:`spec` and each file's SHA-256; then drop its
    checkpoint. A job redone is not finished until its ``done.json`` is rewritten."""
    _write_marked(out, files, DONE, {"result": result, **meta, "spec": job_spec})
    shutil.rmtree(out / CHECKPOINT, ignore_errors=True)


#: The file of a checkpoint that lists its files' SHA-256 and the job's spec, written last.
MANIFEST = "manifest.json"


def write_checkpoint(out: Path, files: Mapping[str, bytes], job_spec: dict[str, Any]) -> None:
    """Keep ``files`` as the checkpoint of the job in ``out``: its manifest goes first and comes
    back last, so that a checkpoint half written is never read."""
    _write_marked(out / CHECKPOINT, files, MANIFEST, {"spec": job_spec})


def read_checkpoint(out: Path, job_spec: dict[str, Any]) -> dict[str, bytes] | None:
    """The checkpoint of the job in ``out`` if it is whole and of this job's settings."""
    ck = out / CHECKPOINT
    try:
        manifest = json.loads((ck / MANIFEST).read_text())
    except (OSError, ValueError):
        return None
    if manifest.get("spec") != job_spec or _changed_files(ck, manifest.get("files", {})):
        _notice(f"{ck}: incomplete or of other settings; not resumed from")
        return None
    return {name: (ck / name).read_bytes() for name in manifest["files"]}


#: Tries of a call to the tracker actor that Ray reports temporarily unavailable (its ping timed
#: out, as on a machine loaded past its cores), with waits of 1, 2, 4, ... s capped at 30 s in
#: between: about five minutes in all before the error is the study's.
TRACKER_TRIES = 12


def _ask(call: Callable[[], Any], tries: int = TRACKER_TRIES) -> Any:
    """``ray.get(call())``, called again while the actor is temporarily unavailable
    (``ActorUnavailableError``: the call may or may not have run; every tracker call can run
    twice). A dead actor (``ActorDiedError``) and every other error are raised at once."""
    import ray
    from ray.exceptions import ActorUnavailableError

    for attempt in range(tries):
        try:
            return ray.get(call())
        except ActorUnavailableError:
            if attempt == tries - 1:
                raise
            time.sleep(min(2.0**attempt, 30.0))
    raise AssertionError("unreachable")


class JobContext:
    """What a running job is handed besides its directory: ``report(done_units)`` for its
    progress bar, and the checkpoints of :class:`baselines.train.Checkpoints` (``due``,
    ``save``, ``latest``), kept by the driver so that a retried job resumes."""

    def __init__(self, key: tuple[str, ...], tracker: Any, checkpoint_s: float) -> None:
        self.key, self.tracker, self.checkpoint_s = key, tracker, float(checkpoint_s)
        self.last_report = 0.0
        self.last_save = time.monotonic()

    def __call__(self, done: int) -> None:
        now = time.monotonic()  # at most a few messages a second
        if now - self.last_report >= 0.25:
            self.last_report = now
            self.tracker.update.remote(self.key, int(done))

    def due(self) -> bool:
        return time.monotonic() - self.last_save >= self.checkpoint_s

    def save(self, files: Mapping[str, bytes]) -> None:
        _ask_from_job(lambda: self.tracker.put_checkpoint.remote(self.key, dict(files)))
        self.last_save = time.monotonic()

    def latest(self) -> dict[str, bytes] | None:
        return _ask_from_job(lambda: self.tracker.checkpoint.remote(self.key))


def _ask_from_job(call: Callable[[], Any]) -> Any:
    """:func:`_ask` from inside a job, waited for on a helper thread. A Ray task blocked in
    ``ray.get`` or ``ray.wait`` on its own thread lends its CPU to the next pending task, which
    goes on running beside it once the wait ends: every checkpoint would start one more job
    than there are CPUs (three trainings on two cores were seen). A wait on another thread
    keeps the CPU."""
    with ThreadPoolExecutor(1, thread_name_prefix="swaygym-tracker") as pool:
        return pool.submit(_ask, call).result()


def _run_one(
    fn: Callable[..., dict[str, Any]],
    kwargs: dict[str, Any],
    inputs: Mapping[str, bytes],
    key: tuple[str, ...],
    tracker: Any,
    checkpoint_s: float,
) -> tuple[dict[str, bytes], dict[str, Any], float, str]:
    """The Ray task: run ``fn`` in a scratch directory and return the files it wrote."""
    import ray

    start = time.perf_counter()
    tracker.started.remote(key)
    with tempfile.TemporaryDirectory(prefix="swaygym-job-") as tmp:
        work = Path(tmp)
        for name, data in inputs.items():
            (work / name).parent.mkdir(parents=True, exist_ok=True)
            (work / name).write_bytes(data)
        result = fn(work, JobContext(key, tracker, checkpoint_s), **kwargs)
        files = {
            str(p.relative_to(work)): p.read_bytes()
            for p in sorted(work.rglob("*"))
            if p.is_file() and str(p.relative_to(work)) not in inputs
        }
    node = ray.get_runtime_context().get_node_id()
    return files, result, time.perf_counter() - start, node


class _Tracker:
    """The running jobs' progress, attempts and latest checkpoints, by key (a Ray actor)."""

    def __init__(self) -> None:
        self.done: dict[tuple[str, ...], int] = {}
        self.starts: dict[tuple[str, ...], int] = {}
        self.resumed: set[tuple[str, ...]] = set()
        self.checkpoints: dict[tuple[str, ...], tuple[int, dict[str, bytes]]] = {}
        self.counter = 0

    def update(self, key: tuple[str, ...], done: int) -> None:
        self.done[tuple(key)] = done

    def started(self, key: tuple[str, ...]) -> None:
        self.starts[tuple(key)] = self.starts.get(tuple(key), 0) + 1

    def attempts(self, key: tuple[str, ...]) -> tuple[int, bool]:
        return self.starts.get(tuple(key), 0), tuple(key) in self.resumed

    def put_checkpoint(self, key: tuple[str, ...], files: dict[str, bytes]) -> None:
        self.counter += 1
        self.checkpoints[tuple(key)] = (self.counter, files)

    def checkpoint(self, key: tuple[str, ...]) -> dict[str, bytes] | None:
        entry = self.checkpoints.get(tuple(key))
        if entry is None:
            return None
        self.resumed.add(tuple(key))
        return entry[1]

    def forget(self, key: tuple[str, ...]) -> None:
        self.checkpoints.pop(tuple(key), None)

    def version(self) -> int:
        return self.counter

    def checkpoints_since(self, version: int) -> dict[tuple[str, ...], dict[str, bytes]]:
        return {k: files for k, (v, files) in self.checkpoints.items() if v > version}

    def snapshot(self) -> tuple[dict[tuple[str, ...], int], int, dict[tuple[str, ...], int]]:
        return dict(self.done), self.counter, dict(self.starts)


class _Display:
    """One bar over the jobs and one per running job on a terminal; plain lines otherwise."""

    def __init__(self, total: int, done: int, progress: bool, desc: str) -> None:
        from tqdm.auto import tqdm

        self.tqdm = tqdm
        self.total, self.done, self.desc = total, done, desc
        self.enabled = progress
        self.interactive = progress and sys.stderr.isatty()
        self.bars: dict[tuple[str, ...], Any] = {}
        #: Each open bar's terminal line, back to ``free`` when it closes.
        self.positions: dict[tuple[str, ...], int] = {}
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
                self.bars[job.key], self.positions[job.key] = bar, position
            bar.update(min(n, job.total) - bar.n)

    def _close_bar(self, job: Job) -> None:
        bar = self.bars.pop(job.key, None)
        if bar is not None:
            self.free.append(self.positions.pop(job.key))
            self.free.sort()
            bar.close()

    def failed(self, job: Job) -> None:
        self._close_bar(job)

    def finished(self, job: Job, wall: float) -> None:
        self.done += 1
        self._close_bar(job)
        if self.overall is not None:
            self.overall.update(1)
            self.overall.set_postfix_str(f"last: {job.name}", refresh=True)
        elif self.enabled:
            print(f"[{self.done}/{self.total}] {job.name}: {wall:.0f} s", file=sys.stderr)
