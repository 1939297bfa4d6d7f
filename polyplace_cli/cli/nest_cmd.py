"""``polyplace nest``: read, nest, write, report, exit code (INTERFACE.md).

Exit codes: 0 every part placed; 1 some could not be (results written, each
unplaced part listed with its reason); 2 invalid command line or input (a
part larger than every sheet included; nothing is written); 3 internal error.

Ctrl+C (or SIGTERM) stops the search: the best complete layout found so far
is written and the run says so; a second Ctrl+C ends at once, writing nothing.
"""

from __future__ import annotations

import json
import os
import signal
import sys
import time
from pathlib import Path
from typing import List, Optional

import typer

from ..errors import InputError
from ..model import NestOptions, Order, Rotations
from ._app import app, guarded
from ._clock import run_started

__all__ = ["nest_command", "summary"]


class _Interrupt:
    """First SIGINT/SIGTERM asks the search to stop; a second SIGINT ends the process at once.

    Python runs a signal handler between bytecodes, once however many signals
    arrived meanwhile: two Ctrl+C during one long C call (a solver step) would
    look like one. A wakeup fd receives one byte per signal at C level, so the
    handler counts them. The second Ctrl+C calls ``os._exit(130)`` rather than
    raising, so it also ends the run where an exception could not propagate
    (a weakref or GC callback). Nothing is being written while these handlers
    are installed (the results are written after), so nothing is left half
    written.
    """

    def __init__(self) -> None:
        self.asked = False
        self._old: dict = {}
        self._pipe: tuple[int, int] | None = None
        self._old_wakeup = -1

    def __call__(self) -> bool:
        return self.asked

    def _sigints_waiting(self) -> int:
        if self._pipe is None:
            return 0
        try:
            data = os.read(self._pipe[0], 512)
        except (BlockingIOError, InterruptedError, OSError):
            return 0
        return data.count(bytes([int(signal.SIGINT)]))

    def _handler(self, signum, frame) -> None:
        sigints = self._sigints_waiting() if signum == signal.SIGINT else 0
        if signum == signal.SIGINT and (self.asked or sigints >= 2):
            sys.stderr.write("polyplace: interrupted again: quitting at once, nothing written\n")
            sys.stderr.flush()
            os._exit(130)
        self.asked = True
        typer.echo("polyplace: stopping: finishing with the best layout found so far "
                   "(Ctrl+C again to quit at once)", err=True)

    def __enter__(self) -> "_Interrupt":
        for sig in (signal.SIGINT, signal.SIGTERM):
            try:
                self._old[sig] = signal.signal(sig, self._handler)
            except ValueError:  # not the main thread (embedded use): no handlers
                pass
        if self._old:
            r, w = os.pipe()
            os.set_blocking(r, False)
            os.set_blocking(w, False)
            try:
                self._old_wakeup = signal.set_wakeup_fd(w)
                self._pipe = (r, w)
            except ValueError:
                os.close(r)
                os.close(w)
        return self

    def __exit__(self, *exc) -> None:
        for sig, old in self._old.items():
            signal.signal(sig, old)
        if self._pipe is not None:
            signal.set_wakeup_fd(self._old_wakeup)
            for fd in self._pipe:
                os.close(fd)
            self._pipe = None


class _Display:
    """The rich progress line on stderr, only when stderr is a terminal."""

    def __init__(self, enabled: bool) -> None:
        self.enabled = enabled
        self._live = None
        self._last = 0.0

    def __enter__(self) -> "_Display":
        if self.enabled:
            from rich.console import Console
            from rich.live import Live

            self._live = Live("", console=Console(stderr=True), transient=True, refresh_per_second=8)
            self._live.__enter__()
        return self

    def __exit__(self, *exc) -> None:
        if self._live is not None:
            self._live.__exit__(*exc)

    def __call__(self, p) -> None:
        if self._live is None:
            return
        now = time.monotonic()
        if now - self._last < 0.1 and p.phase != "done" and not p.improved:
            return
        self._last = now
        from rich.text import Text

        best = f"length {p.length:.6g}" if p.length is not None else f"{p.sheets} sheet(s)"
        left = []
        if p.time_limit is not None:
            left.append(f"{max(0.0, p.time_limit - p.elapsed):.0f} s left")
        if p.evaluation_limit is not None:
            left.append(f"{max(0, p.evaluation_limit - p.evaluations)} evaluations left")
        line = (f"{p.phase}: {p.placed}/{p.parts} placed, {best}, utilization {100 * p.utilization:.2f} %, "
                f"{p.evaluations} evaluations, {p.elapsed:.1f} s" + (", " + ", ".join(left) if left else ""))
        self._live.update(Text(line, style="bold" if p.improved else ""))


def summary(layout, out: Path | None, interrupted: bool = False) -> dict:
    """The ``--json`` summary: the layout's stats, the unplaced parts and where files went."""
    lengths = [s.length() for s in layout.sheets if s.length() is not None]
    return {
        "out": str(out) if out is not None else None,
        "parts": len(layout.placements) + len(layout.unplaced),
        "placed": len(layout.placements),
        "sheets": len(layout.sheets),
        "utilization": layout.utilization(),
        "length": max(lengths) if lengths else None,
        "unplaced": [{"part": u.part.name, "source": u.part.source, "copy": u.copy, "reason": u.reason}
                     for u in layout.unplaced],
        "evaluations": layout.evaluations,
        "seconds": layout.seconds,
        "interrupted": interrupted,
        "options": layout.options,
    }


def _order(value: Optional[str]) -> Optional[Order]:
    if value is None:
        return None
    try:
        return Order(value.lower())
    except ValueError:
        raise InputError(f"--order: expected one of {', '.join(o.value for o in Order)}, got {value!r}") from None


@app.command("nest")
@guarded
def nest_command(
    sheet: Optional[str] = typer.Argument(None, metavar="SHEET",
                                          help="DXF/SVG file or folder (file.dxf:N for N copies), WIDTHxHEIGHT, or strip:HEIGHT."),
    parts: Optional[List[str]] = typer.Argument(None, metavar="PARTS...",
                                                help="Part files or folders; bracket.dxf:12 for 12 copies."),
    job: Optional[Path] = typer.Option(None, "--job", help="A job file (TOML); the options given here override it."),
    out: Optional[Path] = typer.Option(None, "--out", help="Where results are written (default: nest-out)."),
    spacing: Optional[float] = typer.Option(None, "--spacing", help="Least distance between parts (default: 0)."),
    margin: Optional[float] = typer.Option(None, "--margin", help="Least distance to sheet edges, holes and defects (default: 0)."),
    rotations: Optional[str] = typer.Option(None, "--rotations", help="0 none; 0,90,180 a list; N every 360/N; any (default: 4)."),
    mirror: Optional[bool] = typer.Option(None, "--mirror/--no-mirror", help="Parts may also be placed mirrored (default: off)."),
    sheets: Optional[int] = typer.Option(None, "--sheets", help="At most N sheets (default: unlimited)."),
    part_in_part: Optional[bool] = typer.Option(None, "--part-in-part/--no-part-in-part",
                                                help="Parts may go into holes of parts (default: on)."),
    time_limit: Optional[float] = typer.Option(None, "--time-limit", help="Wall-clock budget of the whole run in seconds (default: the constructive pass alone)."),
    evaluations: Optional[int] = typer.Option(None, "--evaluations", help="Budget counted in solver questions over the whole run (0: the constructive pass alone)."),
    seed: Optional[int] = typer.Option(None, "--seed", help="Seed of the search (default: 0)."),
    order: Optional[str] = typer.Option(None, "--order", help="Order of the constructive pass: area, length, input (default: area)."),
    units: Optional[str] = typer.Option(None, "--units", help="Units of the files (default: from the files, else mm)."),
    layer: Optional[str] = typer.Option(None, "--layer", help="Regex of the layers holding cut geometry (default: all)."),
    svg_dpi: Optional[float] = typer.Option(None, "--svg-dpi", help="DPI of SVG files without physical units (default: 96)."),
    as_json: bool = typer.Option(False, "--json", help="Print the summary as JSON on stdout."),
    dxf_explode: bool = typer.Option(False, "--dxf-explode", help="Write the DXF with exploded geometry instead of blocks."),
) -> None:
    """Nest PARTS on SHEET and write DIR/layout.json and per sheet a DXF and an SVG."""
    started = run_started()  # in its own process: Python's start and the imports count
    given = dict(spacing=spacing, margin=margin, rotations=rotations, mirror=mirror, sheets=sheets,
                 part_in_part=part_in_part, time_limit=time_limit, evaluations=evaluations, seed=seed,
                 order=order, units=units, layer=layer, svg_dpi=svg_dpi)
    from .. import api, io, nesting

    if job is not None:
        if sheet is not None or parts:
            raise InputError("nest --job takes no SHEET or PARTS arguments: the job names them")
        from ..job import load_job

        loaded = load_job(job).with_overrides(**given)
        out_dir = out or loaded.out or Path("nest-out")
        # the layout names its sources relative to its own folder, where `check` looks
        loaded = loaded.for_output(out_dir)
        sheet_objs, part_objs, options = loaded.resolve()
    else:
        if sheet is None or not parts:
            raise InputError("nest needs a SHEET and at least one PART (or --job JOB.toml)")
        options = _options(given)
        sheet_objs = api.read_sheet_args([sheet], options)
        target = next((s.units for s in sheet_objs if s.kind.value == "file"), None)
        part_objs = api.read_part_args(parts, options, target)
        out_dir = out or Path("nest-out")

    too_big = nesting.oversized_parts(sheet_objs, part_objs, options)
    if too_big:
        p = too_big[0]
        b = p.shape.bounds
        raise InputError(f"{p.source}: part {p.name!r} ({b[2] - b[0]:.6g} x {b[3] - b[1]:.6g}, area {p.area:.6g}) "
                         f"is larger than every sheet at its allowed angles")

    io.prepare_writers()  # before the run: what follows a Ctrl+C is only the writing
    stop = _Interrupt()
    with stop, _Display(sys.stderr.isatty()) as display:
        layout = nesting.nest(sheet_objs, part_objs, options, progress=display, stop=stop, started=started)
    io.write_layout(layout, out_dir, dxf_explode=dxf_explode)

    if stop.asked:
        typer.echo(f"polyplace: interrupted: wrote the best layout found so far "
                   f"({layout.evaluations} evaluations) to {out_dir}", err=True)
    if as_json:
        typer.echo(json.dumps(summary(layout, out_dir, stop.asked), indent=2))
    else:
        _print_summary(layout, out_dir)
    raise typer.Exit(1 if layout.unplaced else 0)


def _options(given: dict) -> NestOptions:
    changes = {}
    for key, value in given.items():
        if value is None:
            continue
        if key == "rotations":
            value = Rotations.parse(value)
        elif key == "order":
            value = _order(value)
        changes[key] = value
    return NestOptions().with_changes(**changes)


def _print_summary(layout, out_dir: Path) -> None:
    s = summary(layout, out_dir)
    line = f"placed {s['placed']}/{s['parts']} parts on {s['sheets']} sheet(s), utilization {100 * s['utilization']:.2f} %"
    if s["length"] is not None:
        line += f", length {s['length']:.6g}"
    typer.echo(line + f"; {s['evaluations']} evaluations in {s['seconds']:.2f} s; written to {out_dir}")
    for u in s["unplaced"]:
        typer.echo(f"  not placed: {u['part']} copy {u['copy']} ({u['source']}): {u['reason']}")
