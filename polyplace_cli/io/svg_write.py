"""One SVG per sheet: physical size, y up through one flip, a group per placement.

The root holds one ``<g class="sheet">`` whose transform flips y about the
sheet's box, so everything inside is in layout coordinates with y up; the
sheet's outline and holes are drawn in it, and each placement is a
``<g class="placement">`` whose ``matrix(a c b d tx ty)`` is the placement's
matrix: its content is the part as drawn in its file (file frame and units).
Read back by ``svg_read``, a point (X, Y) of the sheet comes out at
``(X - xmin, Y - ymin)`` in millimetres (the page's lower-left corner is the
reader's origin).
"""

from __future__ import annotations

from xml.sax.saxutils import quoteattr

from ..model import SheetLayout
from .dxf_write import _sheet_specs, part_specs
from .native import EntitySpec, build_entity
from .units import MM_PER_UNIT

__all__ = ["sheet_svg", "spec_path_d"]

_SVG_UNITS = {"mm": "mm", "cm": "cm", "in": "in", "pt": "pt", "pc": "pc"}


def _n(v: float) -> str:
    s = f"{float(v):.12g}"
    return "0" if s == "-0" else s


def spec_path_d(s: EntitySpec) -> str:
    """SVG path data of one entity (lines exact; arcs and splines as Béziers)."""
    from ezdxf import path as ezpath

    p = ezpath.make_path(build_entity(s))
    out = []
    for sub in p.sub_paths() if p.has_sub_paths else [p]:
        st = sub.start
        out.append(f"M{_n(st.x)} {_n(st.y)}")
        for cmd in sub.commands():
            t = cmd.type.name
            if t == "LINE_TO":
                out.append(f"L{_n(cmd.end.x)} {_n(cmd.end.y)}")
            elif t == "CURVE3_TO":
                out.append(f"Q{_n(cmd.ctrl.x)} {_n(cmd.ctrl.y)} {_n(cmd.end.x)} {_n(cmd.end.y)}")
            elif t == "CURVE4_TO":
                out.append(f"C{_n(cmd.ctrl1.x)} {_n(cmd.ctrl1.y)} {_n(cmd.ctrl2.x)} {_n(cmd.ctrl2.y)} "
                           f"{_n(cmd.end.x)} {_n(cmd.end.y)}")
            elif t == "MOVE_TO":
                out.append(f"M{_n(cmd.end.x)} {_n(cmd.end.y)}")
        if sub.is_closed:
            out.append("Z")
    return " ".join(out)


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
