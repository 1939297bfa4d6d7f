"""``write_layout``: layout.json and a DXF and an SVG per used sheet, all or nothing."""

from __future__ import annotations

import contextlib
import os
import re
import shutil
import signal
import tempfile
from pathlib import Path

from ..model import Layout, SheetKind
from .atomic import refuse_inputs, write_atomic
from .layout_json import dumps

__all__ = ["write_layout"]

_OURS = re.compile(r"sheet-(\d+)\.(dxf|svg)$")


def _strip_count(source: str) -> str:
    m = re.fullmatch(r"(.+):(\d+)", source)
    return m.group(1) if m and not Path(source).exists() else source


def write_layout(layout: Layout, out_dir, *, dxf_explode: bool = False, inputs=()) -> list[Path]:
    """Write ``layout.json`` and ``sheet-<k>.dxf``/``.svg`` for each sheet with placements.

    All or nothing, as one set: every file is rendered in memory, then
    written whole into a staging folder inside ``out_dir``; only when all of
    them are there are they moved into place, with interrupts held off for
    those few renames. A failure or an interrupt before that leaves
    ``out_dir`` exactly as it was. Raises InputError before writing anything
    when a target is an input file (a part or sheet source, or one of
    ``inputs``). Sheet files of an earlier run with numbers beyond this
    layout's are removed, so the folder holds one run's set.
    """
    from .dxf_write import sheet_dxf
    from .svg_write import sheet_svg

    out = Path(out_dir)
    files: dict[Path, bytes | str] = {out / "layout.json": dumps(layout)}
    for s in (s for s in layout.sheets if s.placements):
        files[out / f"sheet-{s.index}.dxf"] = sheet_dxf(s, layout.units, explode=dxf_explode)
        files[out / f"sheet-{s.index}.svg"] = sheet_svg(s, layout.units)
    sources = {_strip_count(p.part.source) for p in layout.placements}
    sources |= {_strip_count(u.part.source) for u in layout.unplaced}
    sources |= {_strip_count(s.sheet.source) for s in layout.sheets if s.sheet.kind is SheetKind.FILE}
    refuse_inputs(files, [*sources, *inputs])
    out.mkdir(parents=True, exist_ok=True)
    stage = Path(tempfile.mkdtemp(prefix=".polyplace-staging-", dir=out))
    try:
        staged = [(write_atomic(stage / p.name, data), p) for p, data in files.items()]
        stale = [old for old in out.iterdir() if _OURS.fullmatch(old.name) and out / old.name not in files]
        with _interrupts_held():
            for tmp, final in staged:
                os.replace(tmp, final)
            for old in stale:
                try:
                    old.unlink()
                except OSError:
                    pass
    finally:
        shutil.rmtree(stage, ignore_errors=True)
    return list(files)


@contextlib.contextmanager
def _interrupts_held():
    """SIGINT and SIGTERM wait until the block is done (only possible in the main thread)."""
    held = (signal.SIGINT, signal.SIGTERM)
    try:
        old = signal.pthread_sigmask(signal.SIG_BLOCK, held)
    except (AttributeError, ValueError, OSError):
        old = None
    try:
        yield
    finally:
        if old is not None:
            signal.pthread_sigmask(signal.SIG_SETMASK, old)
