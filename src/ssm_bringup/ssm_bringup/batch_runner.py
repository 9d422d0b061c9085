"""One runner for every batch of independent runs (study, safety suite, sweeps): local processes or Ray.

    records = run_batch(run_one, specs, backend="local", jobs=2, results_path=out / "runs.jsonl")

A run is a pure function of its spec, ``fn(spec) -> result``: ``fn`` must be a module-level function (it is
pickled by reference), ``spec`` picklable and JSON-serializable (a dataclass, a mapping or plain values),
the result JSON-serializable (an object with ``as_dict()``, a dataclass or plain values). The runner ships
specs, collects results and nothing else:

- ``backend="local"`` (default): a pool of ``jobs`` processes on this machine (forkserver), or this process
  for jobs <= 1; ``backend="ray"``: Ray tasks, one CPU each, on a local Ray instance started and stopped
  here (``address=None``, ``jobs`` CPUs) or on an existing cluster (``address="auto"``, ``"ray://host:10001"``);
- each finished run is appended at once to ``results_path`` as one JSON line (``Record``; Python's JSON, so
  NaN and infinities round-trip); ``resume=True`` keeps the records already there and runs only the specs
  without a ``done`` record (failed runs are run again). Results come back in ``specs`` order, every one
  decoded from its JSON line, so a resumed batch gives the same values as an uninterrupted one;
- a run that raises is recorded ``failed`` with its traceback and spec, and the others go on; a backend
  lost mid-batch (a worker pool that broke, a cluster that went away) raises ``BatchInterrupted``: the
  records written so far are complete lines, and ``resume=True`` continues from them.

Pure: no rclpy; Ray is imported only for ``backend="ray"``.
"""

from __future__ import annotations

import concurrent.futures as futures
import dataclasses
import hashlib
import json
import logging
import multiprocessing
import os
import socket
import sys
import time
import traceback
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

BACKENDS = ("local", "ray")
RECORD_SCHEMA = "ssm_batch_record/1"
RESULTS_FILE = "runs.jsonl"  # the results file's name in an output folder (study, sweep)
KEY_HEX_DIGITS = 16  # 64 bits of SHA-256: a collision among 10^6 runs has probability ~3e-8
RAY_IN_FLIGHT_PER_CPU = 2  # Ray tasks submitted ahead per cluster CPU: busy workers, small lists to wait on
RAY_WAIT_TIMEOUT_S = 1.0  # how often the Ray loop wakes up without a finished run (responsive to Ctrl-C)
# Ray's switch for multi-node clusters (ray._private.ray_constants.ENABLE_RAY_CLUSTERS_ENV_VAR): "0" keeps
# a local instance on 127.0.0.1 instead of the machine's network address (it is never joined by other nodes).
RAY_LOOPBACK_ENV = ("RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER", "0")
RAY_TASK_ERRORS = ("RayTaskError", "WorkerCrashedError", "OutOfMemoryError", "TaskCancelledError")
# ^ Ray errors of one task (recorded as that run's failure); any other error means the cluster is lost


class BatchError(ValueError):
    """Bad runner options: unknown backend, Ray missing or unreachable, a spec that is not JSON."""


class BatchInterrupted(RuntimeError):
    """The backend was lost mid-batch; the results file holds every run finished so far (resumable)."""


@dataclass
class Record:
    """One finished run as stored in the results file (one JSON line, ``as_dict``).

    ``status``: "done" or "failed"; ``result``: the run's result as JSON (None if failed); ``error``: the
    traceback of a failed run; ``meta``: where and how long it ran (not deterministic); ``resumed``: read
    from the results file rather than run now (not stored)."""

    key: str
    status: str
    spec: Any
    result: Any = None
    error: str = ""
    meta: dict = field(default_factory=dict)
    resumed: bool = False

    @property
    def ok(self) -> bool:
        return self.status == "done"

    def as_dict(self) -> dict:
        d = dataclasses.asdict(self)
        d.pop("resumed")
        return {"schema": RECORD_SCHEMA, **d}

    @classmethod
    def from_dict(cls, d: Mapping, resumed: bool = False) -> Record:
        return cls(
            key=str(d["key"]),
            status=str(d["status"]),
            spec=d.get("spec"),
            result=d.get("result"),
            error=str(d.get("error") or ""),
            meta=dict(d.get("meta") or {}),
            resumed=resumed,
        )


@dataclass(frozen=True)
class Progress:
    """What a progress callback gets after every finished run (resumed runs first)."""

    record: Record
    done: int  # finished runs so far, resumed included
    total: int
    resumed: int  # runs taken from the results file
    elapsed_s: float  # since this batch started


# ----- specs and keys ---------------------------------------------------------------------------------------
def to_json(value: Any) -> Any:
    """The JSON form of a spec or result: ``as_dict()`` if it has one, a dataclass as a dict, tuples as lists."""
    if hasattr(value, "as_dict") and callable(value.as_dict):
        value = value.as_dict()
    elif dataclasses.is_dataclass(value) and not isinstance(value, type):
        value = dataclasses.asdict(value)
    return json.loads(json.dumps(value, default=_json_default))


def spec_json(spec: Any) -> Any:
    """The JSON form of a spec, every field included (a dataclass's ``as_dict()`` may leave some out)."""
    if dataclasses.is_dataclass(spec) and not isinstance(spec, type):
        spec = dataclasses.asdict(spec)
    return json.loads(json.dumps(spec, default=_json_default))


def _json_default(value: Any) -> Any:
    if isinstance(value, Path):
        return str(value)
    if hasattr(value, "item"):  # numpy scalars
        return value.item()
    if hasattr(value, "tolist"):  # numpy arrays
        return value.tolist()
    raise TypeError(f"{type(value).__name__} is not JSON-serializable")


def spec_key(spec: Any) -> str:
    """A stable key of a run: the SHA-256 of its spec's canonical JSON (sorted keys), first 16 hex digits."""
    try:
        text = json.dumps(spec_json(spec), sort_keys=True, separators=(",", ":"))
    except (TypeError, ValueError) as exc:
        raise BatchError(f"a spec must be JSON-serializable: {exc}") from exc
    return hashlib.sha256(text.encode()).hexdigest()[:KEY_HEX_DIGITS]


# ----- one run (in a worker) --------------------------------------------------------------------------------
def execute(fn: Callable[[Any], Any], spec: Any, key: str, backend: str) -> str:
    """Run ``fn(spec)`` and return its record as one JSON line; an exception makes a ``failed`` record."""
    start = time.perf_counter()
    try:
        record = Record(key, "done", spec_json(spec), result=to_json(fn(spec)))
    except Exception:  # any error of a run is that run's outcome; the batch goes on
        record = Record(key, "failed", spec_json(spec), error=traceback.format_exc())
    record.meta = {
        "backend": backend,
        "host": socket.gethostname(),
        "pid": os.getpid(),
        "wall_s": time.perf_counter() - start,
    }
    return json.dumps(record.as_dict())


def failed_line(key: str, spec: Any, error: str, backend: str) -> str:
    """The record of a run whose worker died (the error the backend reported), as one JSON line."""
    return json.dumps(
        Record(key, "failed", spec_json(spec), error=error, meta={"backend": backend}).as_dict()
    )


# ----- the results file -------------------------------------------------------------------------------------
class ResultsFile:
    """The append-only JSON-lines file of a batch: one ``Record`` per line, written whole and at once."""

    def __init__(self, path: str | Path | None, resume: bool) -> None:
        self.path = Path(path) if path else None
        self.fd: int | None = None
        self.previous: dict[str, Record] = {}
        if self.path is None:
            return
        self.path.parent.mkdir(parents=True, exist_ok=True)
        if resume and self.path.exists():
            self.previous = self._read_and_repair()
        self.fd = os.open(self.path, os.O_WRONLY | os.O_CREAT | os.O_APPEND | (0 if resume else os.O_TRUNC))

    def _read_and_repair(self) -> dict[str, Record]:
        """The records of the file by key (the last one of a key wins); a torn last line (a kill while
        writing) is cut off, so that appending goes on at a line start."""
        data = self.path.read_bytes()
        end = data.rfind(b"\n") + 1
        if end < len(data):
            os.truncate(self.path, end)
        records: dict[str, Record] = {}
        for line in data[:end].splitlines():
            try:
                d = json.loads(line)
                if d.get("schema") == RECORD_SCHEMA:
                    records[str(d["key"])] = Record.from_dict(d, resumed=True)
            except (ValueError, KeyError, TypeError, AttributeError):
                continue  # not a record of this runner: ignored, kept in the file
        return records

    def append(self, line: str) -> Record:
        """Write one record line (one write call of the whole line) and return the record read back."""
        if self.fd is not None:
            os.write(self.fd, (line + "\n").encode())
        return Record.from_dict(json.loads(line))

    def close(self) -> None:
        if self.fd is not None:
            os.close(self.fd)
            self.fd = None


# ----- the runner -------------------------------------------------------------------------------------------
def clock_text(seconds: float) -> str:
    """m:ss for a progress line ("--:--" for NaN, e.g. an ETA before the first run)."""
    if seconds != seconds:
        return "--:--"
    m, s = divmod(int(round(seconds)), 60)
    return f"{m}:{s:02d}"


def available_cores() -> int:
    """CPUs this process may run on."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:
        return os.cpu_count() or 1


def run_batch(
    fn: Callable[[Any], Any],
    specs: Sequence[Any],
    *,
    backend: str = "local",
    address: str | None = None,
    jobs: int | None = None,
    results_path: str | Path | None = None,
    resume: bool = False,
    key: Callable[[Any], str] = spec_key,
    priority: Callable[[Any], float] | None = None,
    progress: Callable[[Progress], None] | None = None,
) -> list[Record]:
    """Run ``fn`` on every spec (module docstring); the records in ``specs`` order (one per spec; specs with
    the same key run once and share the record). ``priority``: higher runs are started first (e.g. the
    expected length, for load balancing); ``progress``: called after every finished run."""
    if backend not in BACKENDS:
        raise BatchError(f"backend must be one of {BACKENDS}, got {backend!r}")
    if jobs is not None and int(jobs) < 1:
        raise BatchError(f"jobs must be >= 1, got {jobs}")
    if address and backend != "ray":
        raise BatchError("an address is for the ray backend (--backend ray)")
    if backend == "ray":
        import_ray(local=address is None)  # missing: BatchError before the results file is touched
    keys = [key(s) for s in specs]
    unique = dict(zip(keys, specs, strict=True))
    file = ResultsFile(results_path, resume)
    start = time.perf_counter()
    records = {k: r for k, r in file.previous.items() if k in unique and r.ok}
    todo = [k for k in unique if k not in records]
    if priority is not None:
        todo.sort(key=lambda k: -priority(unique[k]))
    counter = _Counter(len(unique), len(records), start, progress)
    for r in records.values():
        counter.report(r)
    try:
        lines = _run_local if backend == "local" else _run_ray
        for line in lines(fn, [(k, unique[k]) for k in todo], jobs, address) if todo else ():
            record = file.append(line)
            records[record.key] = record
            counter.report(record)
    finally:
        file.close()
    return [records[k] for k in keys]


@dataclass
class _Counter:
    total: int
    resumed: int
    start: float
    callback: Callable[[Progress], None] | None
    done: int = 0

    def report(self, record: Record) -> None:
        self.done += 1
        if self.callback:
            self.callback(
                Progress(record, self.done, self.total, self.resumed, time.perf_counter() - self.start)
            )


def _run_local(fn, work: list[tuple[str, Any]], jobs: int | None, address: str | None) -> Iterator[str]:
    """Record lines of the runs on this machine: in this process for one job, else a process pool."""
    jobs = max(1, min(int(jobs or available_cores()), len(work)))
    if jobs <= 1:
        for k, spec in work:
            yield execute(fn, spec, k, "local")
        return
    ctx = multiprocessing.get_context("forkserver" if sys.platform.startswith("linux") else "spawn")
    pool = futures.ProcessPoolExecutor(max_workers=jobs, mp_context=ctx)
    try:
        pending = {pool.submit(execute, fn, spec, k, "local"): k for k, spec in work}
        yield from _pool_lines(pending)
    finally:
        pool.shutdown(wait=True, cancel_futures=True)


def _pool_lines(pending: dict[futures.Future, str]) -> Iterator[str]:
    """The lines of the pool's runs as they finish; if a worker process died (``execute`` itself never
    raises), the lines of the runs that finished anyway, then BatchInterrupted."""
    yielded = set()
    for future in futures.as_completed(pending):
        if future.exception() is not None:
            for f in pending:
                if f not in yielded and f.done() and not f.cancelled() and f.exception() is None:
                    yield f.result()
            raise BatchInterrupted(f"the worker processes died ({future.exception()})")
        yielded.add(future)
        yield future.result()


def _run_ray(fn, work: list[tuple[str, Any]], jobs: int | None, address: str | None) -> Iterator[str]:
    """Record lines of the runs as Ray tasks (one CPU each), a bounded number in flight."""
    ray = import_ray(local=address is None)
    started_here = not ray.is_initialized()
    if started_here:
        connect_ray(ray, address, jobs)
    try:
        task = ray.remote(num_cpus=1)(execute)
        fn_ref = ray.put(fn)
        window = max(1, RAY_IN_FLIGHT_PER_CPU * int(ray.cluster_resources().get("CPU", 1)))
        queue = list(reversed(work))
        pending: dict[Any, tuple[str, Any]] = {}
        while queue or pending:
            while queue and len(pending) < window:
                k, spec = queue.pop()
                pending[task.remote(fn_ref, spec, k, "ray")] = (k, spec)
            yield from _ray_collect(ray, pending)
    finally:
        if started_here:
            ray.shutdown()


def _ray_collect(ray, pending: dict) -> Iterator[str]:
    """The lines of the Ray tasks that finished within ``RAY_WAIT_TIMEOUT_S`` (removed from ``pending``)."""
    try:
        ready, _ = ray.wait(list(pending), num_returns=1, timeout=RAY_WAIT_TIMEOUT_S)
    except Exception as exc:  # the cluster itself is gone
        raise BatchInterrupted(f"lost the Ray cluster: {exc}") from exc
    for ref in ready:
        k, spec = pending.pop(ref)
        try:
            yield ray.get(ref)
        except Exception as exc:  # this task's error or the cluster's: sorted below
            if type(exc).__name__ not in RAY_TASK_ERRORS:
                raise BatchInterrupted(f"lost the Ray cluster: {exc}") from exc
            yield failed_line(k, spec, f"{type(exc).__name__}: {exc}", "ray")


def import_ray(local: bool = False):
    """The ray module, or BatchError with how to install it. ``local``: for a local instance, which then
    listens on the loopback address only (``RAY_LOOPBACK_ENV``; read when ray is first imported)."""
    if local:
        os.environ.setdefault(*RAY_LOOPBACK_ENV)
    try:
        import ray
    except ImportError as exc:
        raise BatchError(
            "--backend ray needs the ray package (requirements/ray.txt; make setup installs it)"
        ) from exc
    return ray


def connect_ray(ray, address: str | None, jobs: int | None) -> None:
    """Start a local Ray instance (``address`` None; ``jobs`` CPUs, default the available cores) or connect
    to a cluster (``"auto"``, ``"ray://host:port"``, ``"host:port"``); BatchError if that fails."""
    options: dict[str, Any] = {"logging_level": logging.WARNING}
    if address is None:  # options of a new instance only (Ray refuses them when connecting)
        options.update(num_cpus=int(jobs or available_cores()), include_dashboard=False)
    try:
        ray.init(address=address or "local", **options)  # "local": a new instance, never a running one
    except (ConnectionError, RuntimeError, ValueError) as exc:
        raise BatchError(f"cannot start or reach Ray at {address or 'a local instance'}: {exc}") from exc
