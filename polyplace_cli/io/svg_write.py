"""One SVG per sheet: physical size, y up through one flip, a group per placement.

The root holds one ``<g class="sheet">`` whose transform flips y about the
sheet's box, so everything inside is in layout coordinates with y up; the
sheet's outline and holes are drawn in it, and each placement is a
``<g class="placement">`` whose ``matrix(a c b d tx ty)`` is the placement's
matrix: its content is the part as drawn in its file (file frame and units).
Arcs, circles, bulges and ellipses are SVG arcs and splines their Bézier
pieces, so the SVG holds the same curves as the DXF. Read back by
``svg_read``, a point (X, Y) of the sheet comes out at
``(X - xmin, Y - ymin)`` in millimetres (the page's lower-left corner is the
reader's origin).
"""

from __future__ import annotations

import math
from xml.sax.saxutils import quoteattr

import numpy as np

from ..model import SheetLayout
from .dxf_write import _sheet_specs, part_specs
from .native import EntitySpec, build_entity
from .units import MM_PER_UNIT

__all__ = ["sheet_svg", "spec_path_d"]

_SVG_UNITS = {"mm": "mm", "cm": "cm", "in": "in", "pt": "pt", "pc": "pc"}


def _n(v: float) -> str:
    s = f"{float(v):.12g}"
    return "0" if s == "-0" else s


def _arc_to(r: float, large: bool, ccw: bool, p, rx: float | None = None, rot_deg: float = 0.0) -> str:
    ry = r
    rx = r if rx is None else rx
    return (f"A{_n(rx)} {_n(ry)} {_n(rot_deg)} {1 if large else 0} {1 if ccw else 0} "
            f"{_n(p[0])} {_n(p[1])}")


def _bulge_d(p0, p1, bulge: float) -> str:
    if abs(bulge) < 1e-12:
        return f"L{_n(p1[0])} {_n(p1[1])}"
    theta = 4.0 * math.atan(bulge)
    c = math.hypot(p1[0] - p0[0], p1[1] - p0[1])
    if c == 0:
        return ""
    r = c / (2.0 * abs(math.sin(theta / 2.0)))
    return _arc_to(r, abs(theta) > math.pi, theta > 0, p1)


def _ellipse_d(s: EntitySpec) -> str:
    c = np.array(s.get("center")[:2], dtype=float)
    major = np.array(s.get("major_axis")[:2], dtype=float)
    ratio = float(s.get("ratio", 1.0))
    minor = ratio * np.array([-major[1], major[0]])
    t0 = float(s.get("start_param", 0.0))
    t1 = float(s.get("end_param", 2 * math.pi))
    sweep = (t1 - t0) % (2 * math.pi) or 2 * math.pi
    rx, ry = float(np.hypot(*major)), float(np.hypot(*major)) * ratio
    rot = math.degrees(math.atan2(major[1], major[0]))

    def at(t):
        return c + math.cos(t) * major + math.sin(t) * minor

    p0 = at(t0)
    out = [f"M{_n(p0[0])} {_n(p0[1])}"]
    steps = 2 if sweep > math.pi else 1  # an SVG arc of a full turn is empty: two halves
    for k in range(1, steps + 1):
        p = at(t0 + sweep * k / steps)
        out.append(f"A{_n(rx)} {_n(ry)} {_n(rot)} {1 if sweep / steps > math.pi else 0} 1 {_n(p[0])} {_n(p[1])}")
    if abs(sweep - 2 * math.pi) < 1e-12:
        out.append("Z")
    return " ".join(out)


def _spline_d(s: EntitySpec) -> str:
    e = build_entity(s)
    tool = e.construction_tool()
    out = []
    try:
        if tool.is_rational:
            raise ValueError("rational")
        beziers = list(tool.bezier_decomposition())
    except Exception:  # noqa: BLE001 - rational or unclamped: a fine polyline instead
        pts = [(v.x, v.y) for v in tool.flattening(1e-4 * max(1e-9, _size(tool)), segments=16)]
        return "M" + " L".join(f"{_n(x)} {_n(y)}" for x, y in pts)
    for k, b in enumerate(beziers):
        q = [(float(v[0]), float(v[1])) for v in b]
        if k == 0:
            out.append(f"M{_n(q[0][0])} {_n(q[0][1])}")
        if len(q) == 4:
            out.append("C" + " ".join(f"{_n(x)} {_n(y)}" for x, y in q[1:]))
        elif len(q) == 3:
            out.append("Q" + " ".join(f"{_n(x)} {_n(y)}" for x, y in q[1:]))
        elif len(q) == 2:
            out.append(f"L{_n(q[1][0])} {_n(q[1][1])}")
        else:
            from .pieces import Bezier

            pts = Bezier(np.asarray(q)).flatten(1e-4 * max(1e-9, _size(tool)))
            out.append("L" + " L".join(f"{_n(x)} {_n(y)}" for x, y in pts[1:]))
    return " ".join(out)


def _size(tool) -> float:
    cps = np.asarray([(p[0], p[1]) for p in tool.control_points])
    return float(np.ptp(cps, axis=0).max()) if len(cps) else 1.0


def spec_path_d(s: EntitySpec) -> str:
    """SVG path data of one entity: lines exact, arcs and ellipses as SVG arcs, splines as their Béziers."""
    t = s.dxftype
    if t == "LINE":
        a, b = s.get("start"), s.get("end")
        return f"M{_n(a[0])} {_n(a[1])} L{_n(b[0])} {_n(b[1])}"
    if t == "CIRCLE":
        c, r = s.get("center"), float(s.get("radius"))
        return (f"M{_n(c[0] + r)} {_n(c[1])} " + _arc_to(r, False, True, (c[0] - r, c[1])) + " "
                + _arc_to(r, False, True, (c[0] + r, c[1])) + " Z")
    if t == "ARC":
        c, r = s.get("center"), float(s.get("radius"))
        a0, a1 = math.radians(float(s.get("start_angle"))), math.radians(float(s.get("end_angle")))
        sweep = (a1 - a0) % (2 * math.pi) or 2 * math.pi
        p0 = (c[0] + r * math.cos(a0), c[1] + r * math.sin(a0))
        if sweep > math.pi:  # in two halves, so that a full turn is drawn too
            pm = (c[0] + r * math.cos(a0 + sweep / 2), c[1] + r * math.sin(a0 + sweep / 2))
            p1 = (c[0] + r * math.cos(a0 + sweep), c[1] + r * math.sin(a0 + sweep))
            return f"M{_n(p0[0])} {_n(p0[1])} " + _arc_to(r, False, True, pm) + " " + _arc_to(r, False, True, p1)
        p1 = (c[0] + r * math.cos(a1), c[1] + r * math.sin(a1))
        return f"M{_n(p0[0])} {_n(p0[1])} " + _arc_to(r, False, True, p1)
    if t == "LWPOLYLINE":
        pts = [p for p in s.points]
        if not pts:
            return ""
        closed = bool(int(s.get("flags", 0)) & 1)
        out = [f"M{_n(pts[0][0])} {_n(pts[0][1])}"]
        n = len(pts)
        for i in range(n - 1 + (1 if closed else 0)):
            a, b = pts[i], pts[(i + 1) % n]
            out.append(_bulge_d(a, b, float(a[4]) if len(a) > 4 else 0.0))
        if closed:
            out.append("Z")
        return " ".join(x for x in out if x)
    if t == "ELLIPSE":
        return _ellipse_d(s)
    if t == "SPLINE":
        return _spline_d(s)
    raise ValueError(f"unsupported DXF type: {t}")


def sheet_svg(sl: SheetLayout, units: str) -> str:
    """The text of ``sheet-<k>.svg`` for one sheet of a layout."""
    x0, y0, x1, y1 = (float(v) for v in sl.bounds())
    w, h = max(x1 - x0, 1e-12), max(y1 - y0, 1e-12)
    if units in _SVG_UNITS:
        size = f'width="{_n(w)}{_SVG_UNITS[units]}" height="{_n(h)}{_SVG_UNITS[units]}"'
    else:
        mm = MM_PER_UNIT[units]
        size = f'width="{_n(w * mm)}mm" height="{_n(h * mm)}mm"'
    k = sl.index
    lines = [
        '<?xml version="1.0" encoding="UTF-8"?>',
        f'<svg xmlns="http://www.w3.org/2000/svg" {size} viewBox="{_n(x0)} {_n(y0)} {_n(w)} {_n(h)}">',
        f'<g id="sheet-{k}" class="sheet" transform="matrix(1 0 0 -1 0 {_n(y0 + y1)})">',
    ]
    specs, scale = _sheet_specs(sl, units)
    d = " ".join(spec_path_d(s) for s in specs)
    lines.append(f'<path class="outline" transform="scale({_n(scale)})" d="{d}" fill="none" stroke="#ff0000" '
                 f'stroke-width="1" vector-effect="non-scaling-stroke" fill-rule="evenodd"/>')
    for j, p in enumerate(sl.placements, 1):
        (a, b, tx), (c, dd, ty) = p.matrix
        body = " ".join(spec_path_d(s) for s in part_specs(p.part))
        lines.append(
            f'<g id="sheet-{k}-p{j}" class="placement" data-part={quoteattr(p.part.name)} data-copy="{p.copy}" '
            f'data-source={quoteattr(p.part.source)} '
            f'transform="matrix({_n(a)} {_n(c)} {_n(b)} {_n(dd)} {_n(tx)} {_n(ty)})">'
            f'<path d="{body}" fill="none" stroke="#000000" stroke-width="1" '
            f'vector-effect="non-scaling-stroke" fill-rule="evenodd"/></g>'
        )
    lines += ["</g>", "</svg>", ""]
    return "\n".join(lines)
