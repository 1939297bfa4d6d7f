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
from .native import non_finite, spec
from .report import ReadReport
from .units import MM_PER_UNIT, normalize_units
from .xml_safety import check_xml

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


#: deeper element nesting is refused (the readers walk the tree recursively)
MAX_DEPTH = 256
#: more elements than this once every <use> is expanded are refused
MAX_ELEMENTS = 1_000_000
_HREF = ("{http://www.w3.org/1999/xlink}href", "href")
_TRANSFORMS = ("transform", "gradientTransform", "patternTransform")


def _check_tree(root, where: str) -> None:
    """Refuse trees too deep to walk, <use> chains that expand without bound, non-finite transforms."""
    stack = [(root, 1)]
    ids = {}
    while stack:
        el, depth = stack.pop()
        if depth > MAX_DEPTH:
            raise InputError(f"{where}: elements nested more than {MAX_DEPTH} deep; refused")
        i = el.get("id")
        if i:
            ids[i] = el
        for name in _TRANSFORMS:
            t = el.get(name)
            if t and re.search(r"nan|inf", t, re.IGNORECASE):
                tag = _local(el.tag)
                raise InputError(f"{where}: <{tag}{f' id={i!r}' if i else ''}> {name}={t!r} is not finite")
        stack.extend((ch, depth + 1) for ch in el)
    memo: dict[int, int] = {}

    def size(el, depth: int, trail: frozenset) -> int:
        key = id(el)
        if key in memo:
            return memo[key]
        if depth > MAX_DEPTH:
            raise InputError(f"{where}: <use> references nested more than {MAX_DEPTH} deep; refused")
        n = 1
        for ch in el:
            n += size(ch, depth + 1, trail)
        if _local(el.tag) == "use":
            ref = next((el.get(h) for h in _HREF if el.get(h)), "")
            target = ids.get(ref[1:]) if ref.startswith("#") else None
            if target is not None:
                if id(target) in trail:
                    raise InputError(f"{where}: <use> {ref!r} refers to itself through its own content; refused")
                n += size(target, depth + 1, trail | {key, id(target)})
        if n > MAX_ELEMENTS:
            raise InputError(f"{where}: more than {MAX_ELEMENTS} elements once <use> references are expanded; "
                             f"refused")
        memo[key] = n
        return n

    size(root, 1, frozenset())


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


class _Frame:
    """The affine map from an element's raw coordinates to the y-up mm frame."""

    def __init__(self, matrix, k: float, H: float) -> None:
        a, b, c, d, e, f = (float(matrix.a), float(matrix.b), float(matrix.c), float(matrix.d),
                            float(matrix.e), float(matrix.f))
        # raw -> px: x' = a x + c y + e, y' = b x + d y + f; px -> mm y-up: (k x', H - k y')
        self.L = np.array([[k * a, k * c], [-k * b, -k * d]])
        self.t = np.array([k * e, H - k * f])

    def p(self, q) -> np.ndarray:
        return self.L @ np.array([float(q[0]), float(q[1])]) + self.t

    def v(self, q) -> np.ndarray:
        return self.L @ np.array([float(q[0]), float(q[1])])


def _arc_param(seg, F: _Frame):
    """An svgelements Arc (raw coordinates) as centre, conjugate half-axes A, B and params in the frame."""
    c = np.array([float(seg.center[0]), float(seg.center[1])])
    A = np.array([float(seg.prx[0]), float(seg.prx[1])]) - c
    B = np.array([float(seg.pry[0]), float(seg.pry[1])]) - c
    M = np.column_stack([A, B])

    def theta(q):
        cs = np.linalg.solve(M, np.array([float(q[0]), float(q[1])]) - c)
        return math.atan2(cs[1], cs[0])

    t0, tm, t1 = theta(seg.start), theta(seg.point(0.5)), theta(seg.end)
    sweep = (t1 - t0) % _TAU
    if not ((tm - t0) % _TAU) < sweep:
        sweep -= _TAU  # the arc runs the other way round
    if abs(sweep) < 1e-15:
        sweep = _TAU if abs(float(seg.sweep)) > math.pi else 0.0
    return F.p(c), F.v(A), F.v(B), t0, sweep


def _principal(A: np.ndarray, B: np.ndarray, t0: float, sweep: float):
    """Conjugate half-axes -> (major, ratio, start_param, end_param) of a CCW DXF ellipse."""
    U, S, Vt = np.linalg.svd(np.column_stack([A, B]))
    if np.linalg.det(Vt) < 0:
        Vt[1] *= -1
        U[:, 1] *= -1
    phi = math.atan2(Vt[0, 1], Vt[0, 0])
    t0 -= phi
    major, minor = U[:, 0] * S[0], U[:, 1] * S[1]
    if major[0] * minor[1] - major[1] * minor[0] < 0:
        t0, sweep = -t0, -sweep
    if sweep < 0:
        t0, sweep = t0 + sweep, -sweep
    ratio = S[1] / S[0] if S[0] > 0 else 1.0
    return major, float(ratio), t0 % _TAU, (t0 + sweep) % _TAU


class _Subpath:
    """Collects the segments of one subpath into specs: polyline runs (with bulges), splines, ellipses."""

    def __init__(self, attribs: dict, label: str) -> None:
        self.attribs = attribs
        self.label = label
        self.run: list[list[float]] = []  # (x, y, 0, 0, bulge) of the current LWPOLYLINE run
        self.specs = []
        self.arcs = []  # (centre, radius) of circular arcs, to spot full circles
        self.only_arcs = True
        self.start = None
        self.pos = None

    def move(self, p) -> None:
        self.start = self.pos = p

    def _vertex(self, p, bulge: float = 0.0) -> None:
        if not self.run:
            self.run.append([self.pos[0], self.pos[1], 0.0, 0.0, 0.0])
        self.run[-1][4] = bulge
        self.run.append([p[0], p[1], 0.0, 0.0, 0.0])
        self.pos = p

    def line(self, p) -> None:
        self.only_arcs = False
        if np.array_equal(p, self.pos):
            return
        self._vertex(p)

    def _flush(self) -> None:
        if len(self.run) >= 2:
            self.specs.append(spec("LWPOLYLINE", self.label, points=[tuple(v) for v in self.run], flags=0,
                                   **self.attribs))
        self.run = []

    def bezier(self, pts) -> None:
        self.only_arcs = False
        self._flush()
        d = len(pts) - 1
        self.specs.append(spec("SPLINE", self.label, degree=d, flags=8, control_points=[tuple(q) for q in pts],
                               knots=[0.0] * (d + 1) + [1.0] * (d + 1), **self.attribs))
        self.pos = pts[-1]

    def arc(self, c, A, B, t0, sweep, end) -> None:
        la, lb = float(np.hypot(*A)), float(np.hypot(*B))
        circular = abs(la - lb) <= 1e-9 * max(la, lb) and abs(float(A @ B)) <= 1e-9 * la * lb
        if circular and abs(sweep) < _TAU - 1e-12:
            orient = 1.0 if A[0] * B[1] - A[1] * B[0] > 0 else -1.0
            self.arcs.append((c, la))
            self._vertex(end, math.tan(orient * sweep / 4.0))
            return
        self.only_arcs = False
        self._flush()
        major, ratio, s0, s1 = _principal(A, B, t0, sweep)
        self.specs.append(spec("ELLIPSE", self.label, center=(c[0], c[1], 0.0), major_axis=(major[0], major[1], 0.0),
                               ratio=ratio, start_param=s0, end_param=s1, **self.attribs))
        self.pos = end

    def snap_end(self) -> None:
        """The subpath ends a rounding error away from its start: make it end there exactly."""
        self.pos = self.start
        if self.run:
            self.run[-1][0], self.run[-1][1] = self.start[0], self.start[1]
        elif self.specs and self.specs[-1].dxftype == "SPLINE":
            last = self.specs[-1]
            cps = list(last.control_points)
            cps[-1] = (self.start[0], self.start[1], 0.0)
            self.specs[-1] = type(last)(last.dxftype, last.attribs, last.points, tuple(cps), last.knots,
                                        last.weights, last.fit_points, last.label)

    def _merge_ellipses(self) -> None:
        """Consecutive arcs of one ellipse (a transformed <circle> gives four) become one ELLIPSE."""
        out = []
        for s in self.specs:
            if out and s.dxftype == "ELLIPSE" and out[-1].dxftype == "ELLIPSE":
                a = out[-1]
                same = (np.allclose(a.get("center"), s.get("center"), rtol=0, atol=1e-9 * (1 + abs(a.get("ratio"))))
                        and np.allclose(a.get("major_axis"), s.get("major_axis"), rtol=1e-9, atol=1e-12)
                        and abs(a.get("ratio") - s.get("ratio")) <= 1e-9)
                if same and abs((a.get("end_param") - s.get("start_param") + math.pi) % _TAU - math.pi) < 1e-9:
                    sweep = (a.get("end_param") - a.get("start_param")) % _TAU + (
                        s.get("end_param") - s.get("start_param")) % _TAU
                    start = a.get("start_param")
                    end = start + sweep
                    if abs(sweep - _TAU) < 1e-9:
                        start, end = 0.0, _TAU
                    out[-1] = a.with_attribs(start_param=start, end_param=end % _TAU if end < _TAU - 1e-12
                                             or end > _TAU + 1e-12 else _TAU)
                    continue
            out.append(s)
        self.specs = out

    def close(self) -> bool:
        """Finish; True when the subpath is closed."""
        self._merge_ellipses()
        closed = self.start is not None and self.pos is not None and np.allclose(self.pos, self.start, rtol=0,
                                                                               atol=0)
        if self.only_arcs and self.arcs and not self.specs and closed:
            c0, r0 = self.arcs[0]
            if all(np.allclose(c, c0, rtol=0, atol=1e-9 * r0) and abs(r - r0) <= 1e-9 * r0 for c, r in self.arcs):
                self.run = []
                self.specs = [spec("CIRCLE", self.label, center=(c0[0], c0[1], 0.0), radius=r0, **self.attribs)]
                return True
        if closed and not self.specs and len(self.run) >= 3:
            # one closed polyline run: a closed LWPOLYLINE
            self.run.pop()
            self.specs.append(spec("LWPOLYLINE", self.label, points=[tuple(v) for v in self.run], flags=1,
                                   **self.attribs))
            self.run = []
            return True
        self._flush()
        return closed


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
    _check_tree(root, str(path))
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
        F = _Frame(el.transform, k, H)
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


def _add_path(se, d: Drawing, el, F: _Frame, attribs: dict, label: str, colour: str, report: ReadReport) -> None:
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
            sub = _Subpath(attribs, label)
            sub.move(F.p(seg.end))
            continue
        if sub is None:
            sub = _Subpath(attribs, label)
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
                c, A, B, t0, sweep = _arc_param(seg, F)
            except np.linalg.LinAlgError:
                sub.line(F.p(seg.end))
                continue
            sub.arc(c, A, B, t0, sweep, F.p(seg.end))
    finish()
