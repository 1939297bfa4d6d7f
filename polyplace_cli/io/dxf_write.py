"""One DXF per sheet: the parts' original entities in blocks, one INSERT per placement.

R2000 with ``$INSUNITS`` and ``$MEASUREMENT``; a block per part holds its
entities as drawn in its file (arcs, circles, splines, bulges, layers); an
INSERT per placement at the matrix's translation with the rotation in
degrees, ``xscale = -s`` when mirrored (s the unit scale). The sheet outline
and its holes are on layer ``SHEET``. ``explode=True`` writes each placement's
entities transformed and made upright instead (for CAM software that rejects
mirrored inserts), arcs and circles still arcs and circles. The same layout
gives the same bytes: ezdxf's time stamps and GUIDs are fixed.
"""

from __future__ import annotations

import base64
import re

from ..model import Part, SheetKind, SheetLayout
from .native import EntitySpec, build_entity, spec
from .units import INSUNITS_CODE, factor

__all__ = ["sheet_dxf", "SHEET_LAYER", "part_specs"]

SHEET_LAYER = "SHEET"
_METRIC = {"um", "mm", "cm", "dm", "m", "km"}


def part_specs(part: Part) -> tuple[EntitySpec, ...]:
    """The part's entities in its file frame and units; its outline polygon when it has no native."""
    native = part.native
    if native is not None and getattr(native, "entities", None):
        return tuple(native.entities)
    shape = part.outline or part.shape
    s = 1.0 / part.unit_scale
    return tuple(spec("LWPOLYLINE", f"{part.name} ring {k}", points=[(x * s, y * s, 0, 0, 0) for x, y in r],
                      flags=1, layer="0") for k, r in enumerate(shape.rings))


def _sheet_specs(sl: SheetLayout, units: str) -> tuple[list[EntitySpec], float]:
    """The sheet's entities and the scale from their units to the layout's."""
    sheet = sl.sheet
    if sheet.kind is SheetKind.FILE and sheet.native is not None and getattr(sheet.native, "entities", None):
        return list(sheet.native.entities), factor(sheet.native.units, units)
    if sheet.kind is SheetKind.STRIP:
        x0, y0, x1, y1 = sl.bounds()
        rings = [[(x0, y0), (x1, y0), (x1, y1), (x0, y1)]]
    else:
        rings = list(sheet.shape.rings)
    return [spec("LWPOLYLINE", f"sheet ring {k}", points=[(x, y, 0, 0, 0) for x, y in r], flags=1, layer="0")
            for k, r in enumerate(rings)], 1.0


def _block_name(part: Part, used: set[str]) -> str:
    base = re.sub(r"[^A-Za-z0-9_\-]", "_", part.name) or "part"
    name, k = base, 1
    while name.upper() in used:
        k += 1
        name = f"{base}_{k}"
    used.add(name.upper())
    return name


def _ensure_layer(doc, name: str) -> None:
    if name and not doc.layers.has_entry(name):
        doc.layers.add(name)


def _matrix44(m):
    from ezdxf.math import Matrix44

    (a, b, tx), (c, d, ty) = m
    return Matrix44([a, c, 0, 0, b, d, 0, 0, 0, 0, 1, 0, tx, ty, 0, 1])


def sheet_dxf(sl: SheetLayout, units: str, *, explode: bool = False) -> bytes:
    """The bytes of ``sheet-<k>.dxf`` for one sheet of a layout (the same bytes for the same layout)."""
    import ezdxf

    # ezdxf stamps the time, random GUIDs and "ezdxf @ <now>" into a new document and again when
    # writing it, unless told not to: the same layout must give the same bytes (INTERFACE.md)
    old = ezdxf.options.write_fixed_meta_data_for_testing
    ezdxf.options.write_fixed_meta_data_for_testing = True
    try:
        return _sheet_dxf(sl, units, explode)
    finally:
        ezdxf.options.write_fixed_meta_data_for_testing = old


def _sheet_dxf(sl: SheetLayout, units: str, explode: bool) -> bytes:
    import ezdxf
    from ezdxf import upright
    from ezdxf.math import Matrix44

    doc = ezdxf.new("R2000", setup=False)
    doc.header["$INSUNITS"] = INSUNITS_CODE.get(units, 0)
    doc.header["$MEASUREMENT"] = 1 if units in _METRIC else 0
    msp = doc.modelspace()
    if not doc.layers.has_entry(SHEET_LAYER):
        doc.layers.add(SHEET_LAYER, color=8)
    specs, scale = _sheet_specs(sl, units)
    for s in specs:
        e = build_entity(s.with_attribs(layer=SHEET_LAYER), msp)
        if scale != 1.0:
            e.transform(Matrix44.scale(scale, scale, scale))
    blocks: dict[tuple[str, str], str] = {}
    used: set[str] = set()
    for p in sl.placements:
        part = p.part
        pspecs = part_specs(part)
        for s in pspecs:
            _ensure_layer(doc, s.layer)
        if explode:
            m44 = _matrix44(p.matrix)
            for s in pspecs:
                e = build_entity(s, msp)
                e.transform(m44)
                if e.dxftype() != "LINE":
                    upright.upright(e)
            continue
        key = (part.source, part.name)
        if key not in blocks:
            name = _block_name(part, used)
            blk = doc.blocks.new(name)
            for s in pspecs:
                build_entity(s, blk)
            blocks[key] = name
        k = part.unit_scale
        m = p.matrix
        msp.add_blockref(blocks[key], (m[0][2], m[1][2]), dxfattribs={
            "rotation": p.angle_deg,
            "xscale": -k if p.mirrored else k,
            "yscale": k,
            "zscale": k,
            "layer": "0",
        })
    return base64.b64decode(doc.encode_base64())
