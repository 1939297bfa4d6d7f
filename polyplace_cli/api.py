"""The embedding API: ``nest`` on file names or model objects.

``polyplace_cli.nest(sheets, parts, options)`` is what ``polyplace nest``
does minus the writing: it reads what is given as a string through
``polyplace_cli.io`` (the same readers and the same rules as the command
line) and hands the model objects to ``polyplace_cli.nesting.nest``.
Sheets and parts may be mixed: strings and ``Sheet``/``Part`` objects.

- a sheet string is ``WIDTHxHEIGHT``, ``strip:HEIGHT``, or a DXF/SVG file or
  folder, with an optional ``:COUNT`` (``remnant.dxf:3``);
- a part string is a DXF/SVG file or folder (every ``.dxf``/``.svg`` inside,
  sorted), with an optional ``:QUANTITY`` (``bracket.dxf:12``).

Parts are read in the units of the first file sheet, so a layout has one unit;
with only rectangles and strips, in the units of the first part file.
"""

from __future__ import annotations

import time
from typing import Callable, Sequence

from .errors import InputError
from .model import Layout, NestOptions, Part, Sheet, SheetKind

__all__ = ["nest", "read_sheet_args", "read_part_args"]

def read_sheet_args(sheets: Sequence[str | Sheet], options: NestOptions) -> list[Sheet]:
    """Sheets as ``polyplace nest`` takes them (strings read through io, ``file:N`` for N copies)."""
    out: list[Sheet] = []
    for s in sheets:
        if isinstance(s, Sheet):
            out.append(s)
            continue
        spec = Sheet.parse_spec(str(s))
        if spec is not None:
            out.append(spec)
            continue
        from . import io

        for f in io.expand_sources([str(s)]):
            out.extend(io.read_sheets(f, units=options.units, layer=options.layer, svg_dpi=options.svg_dpi))
    if not out:
        raise InputError("no sheet given")
    return out


def read_part_args(parts: Sequence[str | Part], options: NestOptions, target_units: str | None) -> list[Part]:
    """Parts as ``polyplace nest`` takes them (strings read through io, ``file:N`` for N copies)."""
    out: list[Part] = []
    for p in parts:
        if isinstance(p, Part):
            out.append(p)
            continue
        from . import io

        for f in io.expand_sources([str(p)]):
            read = io.read_parts(f, units=options.units, layer=options.layer, svg_dpi=options.svg_dpi,
                                 target_units=target_units)
            if target_units is None and read:
                # no file sheet to take units from: the whole layout takes the first part file's
                target_units = read[0].units
            out.extend(read)
    if not out:
        raise InputError("no part given")
    return out


def nest(sheets: Sequence[str | Sheet], parts: Sequence[str | Part], options: NestOptions | None = None,
         progress: Callable | None = None, stop: Callable[[], bool] | None = None,
         started: float | None = None) -> Layout:
    """Read what is named, nest it, return the Layout (nothing is written)."""
    from . import nesting

    t0 = time.monotonic() if started is None else started
    options = options or NestOptions()
    sheet_objs = read_sheet_args(sheets, options)
    target = next((s.units for s in sheet_objs if s.kind is SheetKind.FILE), None)
    part_objs = read_part_args(parts, options, target)
    return nesting.nest(sheet_objs, part_objs, options, progress=progress, stop=stop, started=t0)
