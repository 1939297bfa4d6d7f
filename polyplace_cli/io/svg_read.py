"""SVG in: shapes with their transforms, in a y-up millimetre frame.

The frame of an SVG part (its "file frame and units", the one
``Placement.matrix`` maps from): millimetres, x to the right, **y up**, the
origin at the bottom-left corner of the page: a point (x, y) of the SVG
(y down, in CSS px) is ``(x·k, H - y·k)`` with k mm per px and H the page
height in mm (``-y·k`` when the page has no height). So a drawing looks the
same as in a y-up CAD program, and the SVG writer undoes exactly this flip.

k comes from the root's physical ``width``/``height`` (mm, cm, in, pt, pc):
then the size is exact whatever dpi is assumed; for a file without physical
units (unitless, ``px`` or ``%``) a px is 1/svg_dpi inch, with a warning
naming the dpi, or one ``--units`` unit when given.

Shapes are read through svgelements without ``reify``: each element's full
transform is applied here to the raw segments, so arcs stay exact ellipse
arcs under any affine map (conjugate diameters), lines keep exact ends, and
Béziers keep exact control points. Text, hidden elements and the content of
``<defs>``, ``<clipPath>``, ``<mask>``, ``<symbol>``, ``<marker>`` and
``<pattern>`` (except through ``<use>``) are skipped and reported.
"""

from __future__ import annotations

import math
import re
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from ..errors import InputError
from .drawing import Drawing
from .native import non_finite
from .report import ReadReport
from .units import MM_PER_UNIT, normalize_units
from .svg_path import Frame, Subpath, arc_param
from .xml_safety import check_tree, check_xml

__all__ = ["read_svg", "svg_frame"]

_PHYSICAL = {"mm": 1.0, "cm": 10.0, "in": 25.4, "pt": 25.4 / 72, "pc": 25.4 / 6, "q": 0.25}
_GEOMETRY = {"path", "rect", "circle", "ellipse", "polygon", "polyline", "line"}
_CONTAINERS = {"defs": "inside <defs>", "clipPath": "clip path", "mask": "mask", "symbol": "inside <symbol>",
               "marker": "marker", "pattern": "pattern"}
_TAU = 2 * math.pi


def _local(tag) -> str:
    return tag.rsplit("}", 1)[-1] if isinstance(tag, str) else ""


def _hidden(el) -> bool:
    style = el.get("style", "") or ""
    if el.get("display") == "none" or el.get("visibility") in ("hidden", "collapse"):
        return True
    return bool(re.search(r"(^|;)\s*display\s*:\s*none", style) or re.search(r"(^|;)\s*visibility\s*:\s*hidden", style))


def _report_unseen(root, report: ReadReport) -> None:
    """Count what svgelements does not draw, so that nothing is left out silently."""

    def walk(el, why):
        tag = _local(el.tag)
        if why is None:
            if tag in _CONTAINERS:
                why = _CONTAINERS[tag]
            elif _hidden(el):
                why = "hidden"
        if tag in ("text", "flowRoot"):
            report.skip("text", "text" if why is None else why)
            return
        if tag == "image":
            report.skip("image", "raster image" if why is None else why)
            return
        if why is not None and tag in _GEOMETRY:
            report.skip(tag, why)
        for ch in el:
            walk(ch, why)

    walk(root, None)


def svg_frame(svg, path: Path, svg_dpi: float, units: str | None, report: ReadReport) -> tuple[float, float]:
    """(k, H): mm per px and the page height in mm; sets the report's units."""
    width = str(svg.values.get("width") or "").strip()
    m = re.fullmatch(r"([-+0-9.eE]+)\s*([a-zA-Z%]*)", width)
    unit = m.group(2).lower() if m else ""
    report.units = "mm"
    if unit in _PHYSICAL and float(svg.width or 0) > 0:
        # mm per px from the stated width itself: svgelements' own mm-to-px constant is off by 5e-7
        k = float(m.group(1)) * _PHYSICAL[unit] / float(svg.width)
        report.units_source = "svg width"
        if units is not None:
            report.warn(f"{path}: the file's width is {width}; --units {units} ignored")
    elif units is not None:
        k = MM_PER_UNIT[normalize_units(units)]
        report.units_source = "--units"
    else:
        k = 25.4 / svg_dpi
        report.units_source = "assumed"
        w = float(svg.width or 0) * k
        h = float(svg.height or 0) * k
        alts = ", ".join(f"{w * svg_dpi / d:.6g} x {h * svg_dpi / d:.6g} mm at {d} dpi"
                         for d in (90, 96, 72) if d != svg_dpi)
        said = {"": "a unitless width", "px": "a width in px", "%": "a width in %"}.get(unit, f"width {width!r}")
        if not width:
            said = "no width"
        report.warn(f"{path}: {said}, no physical size: assumed {svg_dpi:g} dpi, a page of {w:.6g} x {h:.6g} mm "
                    f"({alts}); give --svg-dpi or --units to change")
    height = float(svg.height or 0) if svg.values.get("height") or svg.viewbox is not None else 0.0
    return k, height * k


def _colour(el) -> str:
    for name in ("stroke", "fill"):
        v = getattr(el, name, None)
        if v is not None and getattr(v, "value", None) is not None:
            return f"{name}:{v.hex}"
    return ""


def _visible(el) -> bool:
    s, f = getattr(el, "stroke", None), getattr(el, "fill", None)
    return (s is not None and getattr(s, "value", None) is not None) or (
        f is not None and getattr(f, "value", None) is not None)


def read_svg(path: str | Path, *, units: str | None = None, layer: str | None = None,
             svg_dpi: float = 96.0) -> Drawing:
    """The shapes of an SVG file as curves in its y-up millimetre frame (see the module doc)."""
    import svgelements as se

    path = Path(path)
    report = ReadReport(str(path), format="svg")
    if not (svg_dpi > 0 and math.isfinite(svg_dpi)):
        raise InputError(f"--svg-dpi must be positive, got {svg_dpi}")
    try:
        raw = path.read_bytes()
    except OSError as err:
        raise InputError(f"{path}: cannot read the file ({err.strerror})") from None
    check_xml(raw, str(path))
    try:
        root = ET.fromstring(raw)
    except ET.ParseError as err:
        raise InputError(f"{path}: not well-formed XML ({err})") from None
    if _local(root.tag) != "svg":
        raise InputError(f"{path}: the root element is <{_local(root.tag)}>, not <svg>")
    check_tree(root, str(path))
    _report_unseen(root, report)
    try:
        import io as _io

        svg = se.SVG.parse(_io.BytesIO(raw), reify=False, ppi=svg_dpi)
    except Exception as err:  # noqa: BLE001 - svgelements raises many kinds
        raise InputError(f"{path}: cannot read the SVG ({type(err).__name__}: {err})") from None
    k, H = svg_frame(svg, path, svg_dpi, units, report)
    layer_re = re.compile(layer, re.IGNORECASE) if layer else None
    d = Drawing(str(path), report)
    used = set()
    for n, el in enumerate(svg.elements()):
        if isinstance(el, (se.Text,)) or type(el).__name__ in ("SVGText", "Text"):
            continue  # counted from the XML above
        if not isinstance(el, se.Shape):
            continue
        tag = type(el).__name__.lower()
        eid = el.id or ""
        label = f"<{tag} id={eid!r}>" if eid else f"<{tag}> #{n}"
        group_layer = _inkscape_layer(el)
        if layer_re is not None and not layer_re.fullmatch(group_layer or "") and not (eid and layer_re.fullmatch(eid)):
            report.skip(tag, "not selected by --layer")
            report.layers_skipped.setdefault(group_layer or "(none)", "not selected by --layer")
            continue
        if (el.values.get("visibility") or "") in ("hidden", "collapse"):
            continue  # counted from the XML above
        if not _visible(el):
            report.skip(tag, "no fill, no stroke")
            continue
        F = Frame(el.transform, k, H)
        attribs = {"layer": group_layer or "0"}
        colour = _colour(el)
        _add_path(se, d, el, F, attribs, label, colour, report)
        used.add(group_layer or "0")
    report.layers_used = sorted(used)
    return d


def _inkscape_layer(el) -> str:
    """The label of the innermost Inkscape layer the element is in (or its group id), else ''."""
    p = getattr(el, "parent", None)
    while p is not None:
        v = getattr(p, "values", {}) or {}
        if v.get("inkscape:groupmode") == "layer" or v.get("{http://www.inkscape.org/namespaces/inkscape}groupmode") == "layer":
            return str(v.get("inkscape:label") or v.get("{http://www.inkscape.org/namespaces/inkscape}label") or p.id or "")
        p = getattr(p, "parent", None)
    return ""


def _add_path(se, d: Drawing, el, F: Frame, attribs: dict, label: str, colour: str, report: ReadReport) -> None:
    try:
        segs = list(se.Path(el))
    except Exception as err:  # noqa: BLE001
        report.skip(type(el).__name__.lower(), f"unreadable ({err})")
        return
    sub = None
    k = 0

    def finish():
        nonlocal sub, k
        if sub is None:
            return
        closed = sub.close()
        bad = next((b for b in (non_finite(q) for q in sub.specs) if b), "")
        if bad:
            raise InputError(f"{d.path}: {label}: a coordinate is not a finite number ({bad})")
        if sub.specs:
            k += 1
            lab = label if k == 1 else f"{label} subpath {k}"
            d.add_group(sub.specs, lab, colour, type(el).__name__.lower(), fallback=False, closed=closed)
        sub = None

    for seg in segs:
        if isinstance(seg, se.Move):
            finish()
            sub = Subpath(attribs, label)
            sub.move(F.p(seg.end))
            continue
        if sub is None:
            sub = Subpath(attribs, label)
            sub.move(F.p(seg.start))
        if isinstance(seg, se.Close):
            if float(np.hypot(*(sub.pos - sub.start))) <= 1e-9 * max(1.0, float(np.abs(sub.start).max())):
                sub.snap_end()
            else:
                sub.line(sub.start)
            finish()
            continue
        if isinstance(seg, se.Line):
            sub.line(F.p(seg.end))
        elif isinstance(seg, se.CubicBezier):
            sub.bezier([sub.pos, F.p(seg.control1), F.p(seg.control2), F.p(seg.end)])
        elif isinstance(seg, se.QuadraticBezier):
            sub.bezier([sub.pos, F.p(seg.control), F.p(seg.end)])
        elif isinstance(seg, se.Arc):
            if seg.start == seg.end:
                continue
            try:
                c, A, B, t0, sweep = arc_param(seg, F)
            except np.linalg.LinAlgError:
                sub.line(F.p(seg.end))
                continue
            sub.arc(c, A, B, t0, sweep, F.p(seg.end))
    finish()
