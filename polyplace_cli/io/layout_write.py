"""``write_layout``: layout.json and a DXF and an SVG per used sheet, all or nothing."""

from __future__ import annotations

import re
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

    Every file is rendered in memory first, then each is written through a
    temporary file and ``os.replace``: a failure leaves no half-written file.
    Raises InputError before writing anything when a target is an input file
    (a part or sheet source, or one of ``inputs``). Sheet files of an earlier
    run with numbers beyond this layout's are removed.
    """
    from .dxf_write import sheet_dxf
    from .svg_write import sheet_svg

    out = Path(out_dir)
    files: dict[Path, bytes | str] = {out / "layout.json": dumps(layout)}
    used = [s for s in layout.sheets if s.placements]
    for s in used:
        files[out / f"sheet-{s.index}.dxf"] = sheet_dxf(s, layout.units, explode=dxf_explode)
        files[out / f"sheet-{s.index}.svg"] = sheet_svg(s, layout.units)
    sources = {_strip_count(p.part.source) for p in layout.placements}
    sources |= {_strip_count(u.part.source) for u in layout.unplaced}
    sources |= {_strip_count(s.sheet.source) for s in layout.sheets if s.sheet.kind is SheetKind.FILE}
    refuse_inputs(files, [*sources, *inputs])
    written = [write_atomic(p, data) for p, data in files.items()]
    keep = {p.name for p in files}
    if out.is_dir():
        for old in out.iterdir():
            if _OURS.fullmatch(old.name) and old.name not in keep:
                try:
                    old.unlink()
                except OSError:
                    pass
    return written
