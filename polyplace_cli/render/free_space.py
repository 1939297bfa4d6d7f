"""Pictures of a fixed-angle free space: SVG and DXF.

What is drawn, in the sheet's coordinates: the sheet (after the margin), the
placed parts (after the spacing), the free space of the part's reference
point — 2-D regions filled, exact-fit segments as thick lines, exact-fit
points as visible markers (a ring and a cross, never an invisible dot) — and
the part itself once, at the bottom-left vertex.
"""

from __future__ import annotations

import io as _io
import math
from xml.sax.saxutils import escape

import numpy as np


__all__ = ["free_space_svg", "free_space_dxf"]

COLOURS = {"sheet": "#1f2937", "placed": "#9ca3af", "region": "#34d399", "segment": "#dc2626",
           "point": "#dc2626", "part": "#2563eb"}


def _path(rings) -> str:
    out = []
    for r in rings:
        r = np.asarray(r)
        if len(r) == 0:
            continue
        out.append("M" + " L".join(f"{x:.6g},{y:.6g}" for x, y in r) + " Z")
    return " ".join(out)


def _bounds(result) -> tuple[float, float, float, float]:
    b = np.array([c.bounds for c in result.containers] + [result.sheet.shape.bounds])
    return float(b[:, 0].min()), float(b[:, 1].min()), float(b[:, 2].max()), float(b[:, 3].max())


def free_space_svg(result, slice_index: int = 0) -> bytes:
    """An SVG of one slice, y up, in the sheet's units (physical size when mm/cm/in)."""
    x0, y0, x1, y1 = _bounds(result)
    w, h = x1 - x0, y1 - y0
    pad = 0.03 * max(w, h)
    vb = (x0 - pad, y0 - pad, w + 2 * pad, h + 2 * pad)
    unit = {"mm": "mm", "cm": "cm", "in": "in", "inch": "in"}.get(result.units, "")
    stroke = 0.002 * max(w, h)
    marker = 0.012 * max(w, h)
    s = result.slices[slice_index] if result.slices else None
    parts = [
        '<?xml version="1.0" encoding="UTF-8"?>',
        f'<svg xmlns="http://www.w3.org/2000/svg" width="{vb[2]:.6g}{unit}" height="{vb[3]:.6g}{unit}" '
        f'viewBox="{vb[0]:.6g} {-(vb[1] + vb[3]):.6g} {vb[2]:.6g} {vb[3]:.6g}">',
        f"<title>free space of {escape(result.part.name)} on {escape(result.sheet.source)}"
        f"{'' if s is None else f' at {math.degrees(s.angle):g} deg'}</title>",
        '<g transform="scale(1,-1)">',
        f'<path id="sheet" d="{_path(result.sheet.shape.rings)}" fill="#f9fafb" fill-rule="evenodd" '
        f'stroke="{COLOURS["sheet"]}" stroke-width="{stroke:.4g}"/>',
    ]
    for c in result.containers:
        parts.append(f'<path class="container" d="{_path(c.rings)}" fill="none" stroke="{COLOURS["sheet"]}" '
                     f'stroke-dasharray="{4 * stroke:.4g}" stroke-width="{stroke:.4g}"/>')
    for p in result.placed:
        parts.append(f'<path class="placed" d="{_path(p.rings)}" fill="{COLOURS["placed"]}" fill-rule="evenodd" '
                     f'stroke="#4b5563" stroke-width="{stroke:.4g}"/>')
    if s is not None:
        for r in s.regions:
            parts.append(f'<path class="region" d="{_path([r.shell, *r.holes])}" fill="{COLOURS["region"]}" '
                         f'fill-opacity="0.6" fill-rule="evenodd" stroke="#059669" stroke-width="{stroke:.4g}"/>')
        for g in s.segments:
            parts.append(f'<line class="segment" x1="{g.start[0]:.9g}" y1="{g.start[1]:.9g}" x2="{g.end[0]:.9g}" '
                         f'y2="{g.end[1]:.9g}" stroke="{COLOURS["segment"]}" stroke-width="{3 * stroke:.4g}" '
                         f'stroke-linecap="round"/>')
        for p in s.points:
            parts.append(f'<g class="point"><circle cx="{p.x:.9g}" cy="{p.y:.9g}" r="{marker:.4g}" fill="none" '
                         f'stroke="{COLOURS["point"]}" stroke-width="{1.5 * stroke:.4g}"/>'
                         f'<path d="M{p.x - marker:.9g},{p.y:.9g} H{p.x + marker:.9g} M{p.x:.9g},{p.y - marker:.9g} '
                         f'V{p.y + marker:.9g}" stroke="{COLOURS["point"]}" stroke-width="{stroke:.4g}"/></g>')
    bl = result.bottom_left
    if bl is not None:
        placed = result.part.shape.placed(bl.angle, bl.x, bl.y)
        parts.append(f'<path class="part" d="{_path(placed.rings)}" fill="{COLOURS["part"]}" fill-opacity="0.35" '
                     f'fill-rule="evenodd" stroke="{COLOURS["part"]}" stroke-width="{stroke:.4g}"/>')
        parts.append(f'<circle class="reference" cx="{bl.x:.9g}" cy="{bl.y:.9g}" r="{marker / 2:.4g}" '
                     f'fill="{COLOURS["part"]}"/>')
    parts += ["</g>", "</svg>", ""]
    return "\n".join(parts).encode()


def free_space_dxf(result, slice_index: int = 0) -> bytes:
    """A DXF (R2000) of one slice: one layer per kind of thing drawn."""
    import ezdxf

    from ..io.units import INSUNITS_CODE

    doc = ezdxf.new("R2000", setup=False)
    code = INSUNITS_CODE.get(result.units, 0)
    doc.header["$INSUNITS"] = code
    doc.header["$MEASUREMENT"] = 0 if result.units in ("in", "inch", "ft") else 1
    for name, colour in (("SHEET", 7), ("PLACED", 8), ("FREE_REGION", 3), ("FREE_SEGMENT", 1),
                         ("FREE_POINT", 1), ("PART", 5)):
        doc.layers.add(name, color=colour)
    msp = doc.modelspace()

    def rings(shape_rings, layer):
        for r in shape_rings:
            msp.add_lwpolyline([tuple(map(float, p)) for p in r], close=True, dxfattribs={"layer": layer})

    rings(result.sheet.shape.rings, "SHEET")
    for p in result.placed:
        rings(p.rings, "PLACED")
    s = result.slices[slice_index] if result.slices else None
    x0, y0, x1, y1 = _bounds(result)
    marker = 0.012 * max(x1 - x0, y1 - y0)
    if s is not None:
        for r in s.regions:
            rings([r.shell, *r.holes], "FREE_REGION")
        for g in s.segments:
            msp.add_line(g.start, g.end, dxfattribs={"layer": "FREE_SEGMENT"})
        for p in s.points:
            msp.add_point((p.x, p.y), dxfattribs={"layer": "FREE_POINT"})
            msp.add_circle((p.x, p.y), marker, dxfattribs={"layer": "FREE_POINT"})
    if result.bottom_left is not None:
        bl = result.bottom_left
        rings(result.part.shape.placed(bl.angle, bl.x, bl.y).rings, "PART")
    buf = _io.StringIO()
    doc.write(buf)
    return buf.getvalue().encode()
