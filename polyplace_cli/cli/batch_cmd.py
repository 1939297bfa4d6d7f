"""``polyplace batch JOB.toml... [--workers N] [--out DIR] [--scheduler ADDR] [--json]``."""

from __future__ import annotations

import contextlib
import json
import signal
import sys
from pathlib import Path
from typing import List, Optional

import typer

from ._app import app, guarded

__all__ = ["batch", "progress_line"]


def progress_line(result, done: int, total: int) -> str:
    """One line per finished job, the same on a terminal and in a CI log."""
    head = f"[{done}/{total}] {result.name}: {result.status.value}"
    if result.status.value not in ("ok", "unplaced"):
        return f"{head}: {result.message or 'no message'}"
    sheets = f"{result.sheets} sheet{'s' if result.sheets != 1 else ''}"
    return (f"{head}, {sheets}, {100 * result.utilization:.1f} % used, {result.unplaced} unplaced, "
            f"{result.evaluations} evaluations, {result.seconds:.1f} s")


@app.command("batch")
@guarded
def batch(
    jobs: List[Path] = typer.Argument(..., metavar="JOB.toml", help="Job files to run; a folder gives every .toml in it."),
    workers: Optional[int] = typer.Option(None, "--workers", "-w", min=1,
                                          help="Local worker processes, one job each (default: one per core)."),
    out: Path = typer.Option(Path("batch-out"), "--out", "-o",
                             help="Results go to OUT/<job>/ and the summary to OUT/batch.json."),
    scheduler: Optional[str] = typer.Option(None, "--scheduler", metavar="ADDRESS",
                                            help="Run on a Dask scheduler, e.g. tcp://10.0.0.5:8786."),
    shared_storage: bool = typer.Option(False, "--shared-storage",
                                        help="With --scheduler: workers read the part files at their absolute "
                                             "paths (the same on every machine) instead of receiving them."),
    as_json: bool = typer.Option(False, "--json", help="Print batch.json on stdout."),
) -> None:
    """Run many jobs, locally in parallel or on a Dask cluster; exit 0 only if every part of every job was placed."""
    from ..batch import run_batch

    live = _Display() if sys.stderr.isatty() else None

    def progress(result, done: int, total: int) -> None:
        if live is not None:
            live.update(progress_line(result, done, total), done, total)
        else:
            typer.echo(progress_line(result, done, total), err=True)

    try:
        with _sigterm_as_ctrl_c():
            report = run_batch(jobs, out, workers=workers, scheduler=scheduler, shared_storage=shared_storage,
                               progress=progress, started=live.start if live is not None else None)
    finally:
        if live is not None:
            live.close()
    summary = report.to_json()
    if as_json:
        typer.echo(json.dumps(summary, indent=2))
    counts = ", ".join(f"{summary['stats'][k]} {k}" for k in ("ok", "unplaced", "invalid", "error", "interrupted") if summary["stats"][k])
    typer.echo(f"{len(report.results)} jobs: {counts}; summary in {report.out / 'batch.json'}", err=True)
    raise typer.Exit(report.exit_code)


@contextlib.contextmanager
def _sigterm_as_ctrl_c():
    """SIGTERM (a cluster scheduler's time limit, ``kill``) stops the batch as Ctrl-C does:
    the workers are stopped, ``batch.json`` lists the unfinished jobs, exit 130."""

    def handler(signum, frame):
        raise KeyboardInterrupt

    try:
        old = signal.signal(signal.SIGTERM, handler)
    except ValueError:  # not the main thread (embedded use): leave signals alone
        yield
        return
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, old)


class _Display:
    """A progress bar on a terminal, with each finished job's line printed above it."""

    def __init__(self) -> None:
        from rich.console import Console
        from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

        self._progress = Progress(TextColumn("batch"), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn(),
                                  console=Console(stderr=True), transient=True)
        self._task = None

    def start(self, total: int) -> None:
        self._task = self._progress.add_task("batch", total=total)
        self._progress.start()

    def update(self, line: str, done: int, total: int) -> None:
        self._progress.console.print(line, markup=False, highlight=False)
        self._progress.update(self._task, completed=done)

    def close(self) -> None:
        self._progress.stop()
