"""Pictures of a layout: an SVG (always) and a PNG (when matplotlib is installed).

Every used sheet is drawn one above the other in layout units, y up: the
sheet with its holes and defects, each placed part filled (its conservative
nesting polygon, the one the solver saw) in a colour of its part type, with
its name and copy number.
"""

from __future__ import annotations

import colorsys
import zlib
from pathlib import Path
from xml.sax.saxutils import escape

import numpy as np

from ..errors import InputError
from ..model import Layout

__all__ = ["layout_svg", "layout_png", "part_colour"]


def part_colour(name: str) -> str:
    """A stable, light colour per part name."""
    h = (zlib.crc32(name.encode("utf-8")) % 360) / 360.0
    r, g, b = colorsys.hls_to_rgb(h, 0.75, 0.55)
    return f"#{int(r * 255):02x}{int(g * 255):02x}{int(b * 255):02x}"


def _d(rings) -> str:
    return " ".join("M" + " L".join(f"{x:.6g},{y:.6g}" for x, y in np.asarray(r)) + " Z" for r in rings if len(r))


def _sheet_rings(sl):
    if sl.sheet.shape is not None:
        return sl.sheet.shape.rings
    x0, y0, x1, y1 = sl.bounds()
    return [np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]])]


def _rows(layout: Layout):
    """(sheet layout, vertical offset) with a gap between sheets."""
    y = 0.0
    rows = []
    for sl in layout.sheets:
        if not sl.placements:
            continue
        x0, y0, x1, y1 = sl.bounds()
        rows.append((sl, y - y0))
        y += (y1 - y0) * 1.08
    return rows


def layout_svg(layout: Layout) -> str:
    """The SVG text of a picture of every used sheet of ``layout``."""
    rows = _rows(layout)
    if not rows:
        return '<svg xmlns="http://www.w3.org/2000/svg" width="1" height="1"/>\n'
    xs0 = min(sl.bounds()[0] for sl, _ in rows)
    xs1 = max(sl.bounds()[2] for sl, _ in rows)
    top = max(sl.bounds()[3] + off for sl, off in rows)
    bottom = min(sl.bounds()[1] + off for sl, off in rows)
    w, h = xs1 - xs0, top - bottom
    pad = 0.02 * max(w, h)
    stroke = 0.0015 * max(w, h)
    font = 0.015 * max(w, h)
    out = ['<?xml version="1.0" encoding="UTF-8"?>',
           f'<svg xmlns="http://www.w3.org/2000/svg" viewBox="{xs0 - pad:.6g} {-(top + pad):.6g} {w + 2 * pad:.6g} '
           f'{h + 2 * pad:.6g}" width="1000" height="{1000 * (h + 2 * pad) / (w + 2 * pad):.0f}">',
           f"<title>layout, {escape(layout.units)}</title>"]
    for sl, off in rows:
        out.append(f'<g class="sheet" id="sheet-{sl.index}" transform="translate(0 {-off:.6g}) scale(1 -1)">')
        out.append(f'<path d="{_d(_sheet_rings(sl))}" fill="#f3f4f6" fill-rule="evenodd" stroke="#374151" '
                   f'stroke-width="{stroke:.4g}"/>')
        for p in sl.placements:
            shp = p.placed_shape()
            out.append(f'<path d="{_d(shp.rings)}" fill="{part_colour(p.part.name)}" fill-rule="evenodd" '
                       f'stroke="#111827" stroke-width="{stroke * 0.6:.4g}"><title>{escape(p.part.name)} '
                       f'#{p.copy}</title></path>')
        out.append("</g>")
        for p in sl.placements:
            x0, y0, x1, y1 = p.placed_shape().bounds
            cx, cy = (x0 + x1) / 2, (y0 + y1) / 2 + off
            out.append(f'<text x="{cx:.6g}" y="{-cy:.6g}" font-size="{font:.4g}" text-anchor="middle" '
                       f'font-family="sans-serif">{escape(p.part.name)} #{p.copy}</text>')
        x0, y0, x1, y1 = sl.bounds()
        out.append(f'<text x="{x0:.6g}" y="{-(y1 + off) - font * 0.4:.6g}" font-size="{font:.4g}" '
                   f'font-family="sans-serif">sheet {sl.index}: {escape(sl.sheet.name or sl.sheet.source)}, '
                   f'{100 * sl.utilization():.1f} %</text>')
    out += ["</svg>", ""]
    return "\n".join(out)


def layout_png(layout: Layout, path: str | Path, *, dpi: int = 120) -> Path:
    """Write a PNG picture of ``layout``; InputError when matplotlib is not installed."""
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        from matplotlib.patches import PathPatch
        from matplotlib.path import Path as MPath
    except ImportError:
        raise InputError("a PNG picture needs matplotlib: pip install 'polyplace[plot]'") from None

    def patch(rings, **kw):
        verts, codes = [], []
        for r in rings:
            r = np.asarray(r)
            verts += [*r, r[0]]
            codes += [MPath.MOVETO] + [MPath.LINETO] * (len(r) - 1) + [MPath.CLOSEPOLY]
        return PathPatch(MPath(verts, codes), **kw)

    rows = _rows(layout)
    fig, ax = plt.subplots(figsize=(10, 10 * max(0.2, min(3.0, _aspect(rows)))))
    for sl, off in rows:
        ax.add_patch(patch([r + (0, off) for r in _sheet_rings(sl)], facecolor="#f3f4f6", edgecolor="#374151"))
        for p in sl.placements:
            ax.add_patch(patch([r + (0, off) for r in p.placed_shape().rings], facecolor=part_colour(p.part.name),
                               edgecolor="#111827", linewidth=0.5))
    ax.set_aspect("equal")
    ax.autoscale_view()
    ax.set_title(f"layout ({layout.units})")
    path = Path(path)
    import io as _io

    from ..io.atomic import write_atomic

    buf = _io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi, bbox_inches="tight")
    plt.close(fig)
    return write_atomic(path, buf.getvalue())


def _aspect(rows) -> float:
    if not rows:
        return 1.0
    x0 = min(sl.bounds()[0] for sl, _ in rows)
    x1 = max(sl.bounds()[2] for sl, _ in rows)
    y0 = min(sl.bounds()[1] + off for sl, off in rows)
    y1 = max(sl.bounds()[3] + off for sl, off in rows)
    return (y1 - y0) / max(x1 - x0, 1e-12)
