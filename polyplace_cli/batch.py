"""Run many jobs: one job per worker process, each job's results in its own folder.

The division of labour makes local and distributed runs write the same bytes:

- a *worker* (a local process, or a Dask worker through
  :mod:`polyplace_cli.distributed`) runs :func:`execute` on a :class:`Task`:
  it resolves the job, nests it, has :func:`polyplace_cli.io.write_layout`
  write into a private temporary folder, and returns every file's bytes in
  memory in a :class:`JobResult`. It writes nothing the client can see.
- the *client* (:func:`run_batch`) writes each job's files once, whole, into
  ``OUT/<job>/`` (a temporary folder renamed into place), and ``batch.json``
  by an atomic replace. A worker that dies mid-job loses nothing: the job
  runs again elsewhere and its files are written by the one result that came
  back.

Exit codes (INTERFACE.md, extended to a batch): 0 when every job placed
every part, 1 when some job left parts unplaced, 2 when some job's input was
invalid (the others still run), 3 when some job hit an internal error, 130
when the batch was interrupted.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import signal
import socket
import tempfile
import time
import uuid
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass, field
from enum import Enum
from pathlib import Path
from typing import Callable, Iterable

from ._version import __version__
from .errors import InputError, PolyplaceError
from .job import Job, load_job

__all__ = [
    "Status",
    "Task",
    "JobResult",
    "BatchReport",
    "make_tasks",
    "expand_jobs",
    "execute",
    "run_batch",
    "write_job_files",
    "write_summary",
    "default_workers",
    "BATCH_FILE",
    "ATTEMPTS",
]

#: the summary file written at the top of ``--out``
BATCH_FILE = "batch.json"
#: how many times a job is started before a dying worker counts as its result
ATTEMPTS = 3


class Status(Enum):
    """How a job ended, with the batch exit code it implies."""

    OK = "ok"  # every part placed
    UNPLACED = "unplaced"  # finished, some parts left out
    INVALID = "invalid"  # its input could not be read (exit 2)
    ERROR = "error"  # an internal error, or its worker kept dying (exit 3)
    INTERRUPTED = "interrupted"  # the batch was stopped (Ctrl-C) before the job finished (exit 130)

    @property
    def exit_code(self) -> int:
        return {"ok": 0, "unplaced": 1, "invalid": 2, "error": 3, "interrupted": 130}[self.value]


@dataclass(frozen=True)
class Task:
    """One job as sent to a worker.

    ``inputs``, when given, carries the job's input files with it (for workers
    that cannot see the client's folders): ``{original path: bytes}`` for
    files, with folders expanded. ``None`` means the worker reads ``job``'s
    paths itself.
    """

    index: int
    name: str
    job: Job
    inputs: dict[Path, bytes] | None = None
    version: str = __version__


@dataclass
class JobResult:
    """What came back from one job. ``files`` maps names to bytes (not in the summary)."""

    index: int
    name: str
    job: str
    status: Status
    message: str | None = None
    sheets: int = 0
    parts: int = 0
    placed: int = 0
    unplaced: int = 0
    utilization: float = 0.0
    evaluations: int = 0
    seconds: float = 0.0
    attempts: int = 1
    #: ``host:pid`` of the process that ran the job (not in the summary: it differs run to run)
    worker: str = ""
    files: dict[str, bytes] = field(default_factory=dict, repr=False)
    #: the folder under ``--out`` once the client wrote the files (and let go of their bytes)
    out: str | None = None

    def summary(self) -> dict:
        """The job's entry of ``batch.json``."""
        return {
            "name": self.name,
            "job": self.job,
            "status": self.status.value,
            "out": self.out,
            "sheets": self.sheets,
            "parts": self.parts,
            "placed": self.placed,
            "unplaced": self.unplaced,
            "utilization": round(self.utilization, 6),
            "evaluations": self.evaluations,
            "seconds": round(self.seconds, 3),
            "message": self.message,
        }


@dataclass
class BatchReport:
    """Every job's result, in the order the jobs were given."""

    results: list[JobResult]
    out: Path
    workers: int
    where: str

    @property
    def exit_code(self) -> int:
        return max((r.status.exit_code for r in self.results), default=0)

    def to_json(self) -> dict:
        counts = {s.value: sum(r.status is s for r in self.results) for s in Status}
        return {
            "format": "polyplace.batch",
            "version": 1,
            "jobs": [r.summary() for r in self.results],
            "stats": {"jobs": len(self.results), **counts, "exit_code": self.exit_code},
        }


# --------------------------------------------------------------------------- tasks


def _folder_names(paths: list[Path]) -> list[str]:
    """One folder name per job: the file's stem, ``-2``, ``-3``… for repeats."""
    names: list[str] = []
    seen: dict[str, int] = {}
    for p in paths:
        stem = re.sub(r"[^\w.-]+", "_", p.stem) or "job"
        if stem in (BATCH_FILE,) or stem.startswith("."):
            stem = f"job{stem}"
        n = seen.get(stem.lower(), 0) + 1
        seen[stem.lower()] = n
        names.append(stem if n == 1 else f"{stem}-{n}")
    return names


def make_tasks(paths: Iterable[str | Path], out: str | Path, *,
               send_inputs: bool | None = False) -> tuple[list[Task], list[JobResult]]:
    """Load every job file: tasks for the valid ones, INVALID results for the rest.

    Each job's layout will name its files relative to ``out/<job>/``, where
    it is written (so ``polyplace check`` finds them). With ``send_inputs``
    each task carries the bytes of the files its job reads; with
    ``send_inputs=None`` it carries none and names them by absolute paths
    (for workers on shared storage).
    """
    paths = [Path(p) for p in paths]
    tasks: list[Task] = []
    invalid: list[JobResult] = []
    for index, (path, name) in enumerate(zip(paths, _folder_names(paths))):
        try:
            job = load_job(path).for_output(Path(out) / name)
            if send_inputs is None:
                job, inputs = job.absolute(), None
            else:
                inputs = {f: f.read_bytes() for f in job.input_files()} if send_inputs else None
        except InputError as err:
            invalid.append(JobResult(index, name, str(path), Status.INVALID, message=str(err), attempts=0))
            continue
        except OSError as err:
            invalid.append(JobResult(index, name, str(path), Status.INVALID,
                                     message=f"{err.filename}: cannot read: {err.strerror}", attempts=0))
            continue
        tasks.append(Task(index, name, job, inputs))
    return tasks, invalid


# --------------------------------------------------------------------------- worker side


def execute(task: Task) -> JobResult:
    """Run one job on this worker and return its files in memory. Never raises."""
    start = time.monotonic()
    result = JobResult(task.index, task.name, str(task.job.path), Status.ERROR,
                       worker=f"{socket.gethostname()}:{os.getpid()}")
    try:
        if task.version != __version__:  # an environment to fix, not the job's input: ERROR
            raise PolyplaceError(f"this worker runs polyplace {__version__}, the client {task.version}: "
                                 "install the same version on both")
        with tempfile.TemporaryDirectory(prefix="polyplace-job-", dir=_SCRATCH) as tmp:
            job = task.job if task.inputs is None else _materialize(task, Path(tmp) / "in")
            layout = _nest(job, start)
            out = Path(tmp) / "out"
            out.mkdir()
            from .io import write_layout

            write_layout(layout, out)
            result.files = {p.relative_to(out).as_posix(): p.read_bytes()
                            for p in sorted(out.rglob("*")) if p.is_file()}
        result.sheets = len(layout.sheets)
        result.placed = len(layout.placements)
        result.unplaced = len(layout.unplaced)
        result.parts = result.placed + result.unplaced
        result.utilization = float(layout.utilization())
        result.evaluations = int(layout.evaluations)
        result.status = Status.UNPLACED if layout.unplaced else Status.OK
    except PolyplaceError as err:
        result.status = Status.INVALID if isinstance(err, InputError) else Status.ERROR
        result.message = str(err)
        result.files = {}
    except Exception as err:  # noqa: BLE001 - reported per job; the batch goes on
        result.status = Status.ERROR
        result.message = f"internal error: {type(err).__name__}: {err}"
        result.files = {}
    result.seconds = time.monotonic() - start
    return result


def _nest(job: Job, started: float):
    """Resolve and nest; a time limit counts from ``started``, as in ``polyplace nest``."""
    from .api import nest
    from .nesting import oversized_parts

    sheets, parts, options = job.resolve()
    too_big = oversized_parts(sheets, parts, options)
    if too_big:  # invalid input, as for `polyplace nest` (exit 2), not a part left unplaced
        p = too_big[0]
        b = p.shape.bounds
        raise InputError(f"{p.source}: part {p.name!r} ({b[2] - b[0]:.6g} x {b[3] - b[1]:.6g}, area {p.area:.6g}) "
                         f"is larger than every sheet at its allowed angles")
    return nest(sheets, parts, options, started=started)


def _materialize(task: Task, root: Path) -> Job:
    """Write the task's input files under ``root`` and point the job at them."""
    job = task.job
    moved: dict[Path, Path] = {}
    specs = [s.path for s in job.sheets if s.path is not None] + [p.path for p in job.parts]
    for k, spec in enumerate(dict.fromkeys(specs)):
        folder = root / str(k)
        folder.mkdir(parents=True)
        members = [f for f in task.inputs if f == spec or f.parent == spec]
        for f in members:
            (folder / f.name).write_bytes(task.inputs[f])
        moved[spec] = folder / spec.name if spec in task.inputs else folder
    return job.rebased(moved)


# --------------------------------------------------------------------------- client side


def _refuse_unsafe_folders(tasks: list[Task], out: Path) -> tuple[list[Task], list[JobResult]]:
    """Tasks whose folder ``out/<job>`` is safe to replace, and INVALID results for the others.

    A results folder must not hold any job's input, and an existing folder
    is replaced only when it is an earlier result (it holds a layout.json).
    """
    inputs = [f.resolve() for t in tasks for f in (t.job.path, *t.job.input_files())]
    safe: list[Task] = []
    refused: list[JobResult] = []
    for t in tasks:
        final = (out / t.name).resolve()
        why = None
        clash = next((f for f in inputs if f == final or final in f.parents), None)
        if clash is not None:
            why = f"its results folder {out / t.name} would hold the input {clash}: choose another --out"
        elif final.exists() and not (final.is_dir() and (final / "layout.json").is_file()
                                     or final.is_dir() and not any(final.iterdir())):
            why = f"{out / t.name} exists and is no earlier result (no layout.json): refusing to replace it"
        if why is None:
            safe.append(t)
        else:
            refused.append(JobResult(t.index, t.name, str(t.job.path), Status.INVALID, message=why, attempts=0))
    return safe, refused


def write_job_files(out: Path, result: JobResult) -> None:
    """Put ``result.files`` in ``out/<name>/`` whole or not at all.

    The files go to a hidden temporary folder first, which is then renamed
    into place; an earlier run's folder is replaced only after the new one is
    complete. A job without files (invalid, error) removes an earlier run's
    results, so that no stale layout sits beside its entry in batch.json.
    """
    out.mkdir(parents=True, exist_ok=True)
    final = out / result.name
    old = out / f".{result.name}.old-{uuid.uuid4().hex[:8]}"
    if not result.files:
        if (final / "layout.json").is_file():
            final.rename(old)
            shutil.rmtree(old, ignore_errors=True)
        return
    tmp = out / f".{result.name}.tmp-{uuid.uuid4().hex[:8]}"
    try:
        for rel, data in result.files.items():
            target = tmp / rel
            target.parent.mkdir(parents=True, exist_ok=True)
            with open(target, "wb") as fh:
                fh.write(data)
                fh.flush()
                os.fsync(fh.fileno())
        if final.exists():
            final.rename(old)
        tmp.rename(final)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        if old.exists() and not final.exists():
            old.rename(final)
        raise
    shutil.rmtree(old, ignore_errors=True)


def write_summary(report: BatchReport) -> Path:
    """Write ``batch.json`` by an atomic replace and return its path."""
    report.out.mkdir(parents=True, exist_ok=True)
    path = report.out / BATCH_FILE
    tmp = path.with_name(f".{BATCH_FILE}.tmp-{uuid.uuid4().hex[:8]}")
    tmp.write_text(json.dumps(report.to_json(), indent=2) + "\n", encoding="utf-8")
    os.replace(tmp, path)
    return path


Progress = Callable[[JobResult, int, int], None]


def default_workers() -> int:
    """The cores this process may use."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not on Linux
        return max(1, os.cpu_count() or 1)


def expand_jobs(items: Iterable[str | Path]) -> list[Path]:
    """Job files as given, a folder giving every ``*.toml`` inside it in sorted order."""
    jobs: list[Path] = []
    for item in items:
        p = Path(item)
        if p.is_dir():
            found = sorted(q for q in p.iterdir() if q.is_file() and q.suffix.lower() == ".toml")
            if not found:
                raise InputError(f"{p}: the folder holds no .toml job file")
            jobs.extend(found)
        else:
            jobs.append(p)
    return jobs


def run_batch(
    jobs: Iterable[str | Path],
    out: str | Path = "batch-out",
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    shared_storage: bool = False,
    progress: Progress | None = None,
    started: Callable[[int], None] | None = None,
) -> BatchReport:
    """Run every job file (a folder: its ``*.toml``); write ``OUT/<job>/`` per job and ``OUT/batch.json``.

    Locally, ``workers`` processes (the cores by default) each run one job at
    a time; with ``scheduler`` (a Dask scheduler's address) the jobs go to
    that cluster instead, their input files sent with them, or with
    ``shared_storage`` read by the workers at their absolute paths. ``progress`` is
    called once per finished job with ``(result, finished, total)``, and
    ``started`` once with the number of jobs, before any runs.
    Invalid jobs are reported and the others still run; see
    :attr:`BatchReport.exit_code`.
    """
    out = Path(out)
    jobs = expand_jobs(jobs)
    if not jobs:
        raise InputError("batch: give at least one job file")
    if workers is not None and workers < 1:
        raise InputError(f"--workers: expected a whole number ≥ 1, got {workers}")
    if scheduler is not None:  # a wrong address or a missing extra fails before anything is written
        from .distributed import check_address, require_dask

        require_dask()
        check_address(scheduler)
    if shared_storage and scheduler is None:
        raise InputError("--shared-storage applies to --scheduler runs only")
    send = None if shared_storage else scheduler is not None
    tasks, invalid = make_tasks(jobs, out, send_inputs=send)
    tasks, refused = _refuse_unsafe_folders(tasks, out)
    invalid += refused
    total = len(tasks) + len(invalid)
    results: dict[int, JobResult] = {}
    report = BatchReport([], out, 0, scheduler or "local")
    if started is not None:
        started(total)

    def finish(result: JobResult) -> None:
        write_job_files(out, result)
        # the bytes are on disk now: keep the summary, not a batch's worth of layouts in memory
        result.out, result.files = (result.name if result.files else None), {}
        results[result.index] = result
        if progress is not None:
            progress(result, len(results), total)

    try:
        for r in invalid:
            finish(r)
        if tasks:
            if scheduler is not None:
                from .distributed import run_on_cluster

                report.workers = run_on_cluster(tasks, scheduler, finish)
            else:
                report.workers = min(workers or default_workers(), len(tasks))
                _run_local(tasks, report.workers, finish)
    finally:
        # also when interrupted: batch.json then tells which jobs finished
        for t in tasks:
            if t.index not in results:
                results[t.index] = JobResult(t.index, t.name, str(t.job.path), Status.INTERRUPTED,
                                             message="the batch was stopped before this job finished", attempts=0)
        report.results = [results[i] for i in sorted(results)]
        write_summary(report)
    return report


#: set in each local worker by ``_init_worker``: which jobs it started, and where its scratch folders go
_STARTED = None
_SCRATCH: str | None = None


def _init_worker(started, scratch: str) -> None:
    """A local worker leaves Ctrl-C and SIGTERM to the batch's own process, which stops it.

    A terminal sends SIGINT to the whole process group, and a cluster's
    scheduler often SIGTERM. A KeyboardInterrupt in the worker could land in a
    finalizer (a temporary folder's), where Python prints a traceback and goes
    on; the batch's process kills its workers instead, and removes their
    scratch folders, which all lie in ``scratch``.
    """
    global _STARTED, _SCRATCH
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, signal.SIG_IGN)
    _STARTED, _SCRATCH = started, scratch


def _execute_tracked(task: Task) -> JobResult:
    """:func:`execute`, noting in shared memory that this job started, so that
    a process death is blamed on the job that was running, not on the queue."""
    _STARTED[task.index] = 1
    return execute(task)


def _run_local(tasks: list[Task], workers: int, finish: Callable[[JobResult], None]) -> None:
    """One job per process; a pool whose worker died is replaced and its unfinished jobs rerun.

    Only a job that had started when its pool broke counts an attempt; after
    ``ATTEMPTS`` of them it is an ERROR, and the jobs queued behind it still run.
    """
    import multiprocessing

    context = multiprocessing.get_context()
    started = context.Array("b", max(t.index for t in tasks) + 1, lock=False)
    scratch = tempfile.mkdtemp(prefix="polyplace-batch-")
    attempts = {t.index: 0 for t in tasks}
    pending = list(tasks)
    try:
        while pending:
            for t in pending:
                started[t.index] = 0
            pool = ProcessPoolExecutor(max_workers=min(workers, len(pending)), mp_context=context,
                                       initializer=_init_worker, initargs=(started, scratch))
            try:
                pending = _run_pool(pool, pending, attempts, started, finish)
            except BaseException:  # Ctrl-C: stop the running jobs now, not once they finish
                _kill_workers(pool)
                raise
            finally:
                pool.shutdown(wait=True, cancel_futures=True)
            pending.sort(key=lambda t: t.index)
    finally:
        shutil.rmtree(scratch, ignore_errors=True)


def _run_pool(pool: ProcessPoolExecutor, tasks: list[Task], attempts: dict[int, int], started,
              finish: Callable[[JobResult], None]) -> list[Task]:
    """Run ``tasks`` on ``pool``; return those to run again on a new pool (their worker died)."""
    futures = {pool.submit(_execute_tracked, t): t for t in tasks}
    again: list[Task] = []
    remaining = set(futures)
    while remaining:
        done, remaining = wait(remaining, return_when=FIRST_COMPLETED)
        for f in done:
            t = futures[f]
            try:
                result = f.result()
            except BrokenProcessPool:
                attempts[t.index] += started[t.index]
                if attempts[t.index] >= ATTEMPTS:
                    finish(JobResult(t.index, t.name, str(t.job.path), Status.ERROR,
                                     message=f"its worker process died {ATTEMPTS} times",
                                     attempts=attempts[t.index]))
                else:
                    again.append(t)
                continue
            result.attempts = attempts[t.index] + 1
            finish(result)
    return again


def _kill_workers(pool: ProcessPoolExecutor) -> None:
    """SIGKILL the pool's processes: no Python runs in them after, so none can print a traceback."""
    for process in list((getattr(pool, "_processes", None) or {}).values()):
        try:
            process.kill()
        except (OSError, ValueError):  # already gone, or closed
            pass
