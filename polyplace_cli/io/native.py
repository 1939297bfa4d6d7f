"""The original entities of a part, kept for the writers (picklable, ezdxf-free).

A part's ``native`` is a :class:`NativePart`: the entities it was drawn
with, each an :class:`EntitySpec` in the part's file frame and file units
(DXF world coordinates, or for SVG the y-up millimetre frame of
``svg_read``). Specs are plain tuples so a Part pickles into a batch worker;
:func:`build_entity` turns one back into an ezdxf entity, arcs still arcs.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

__all__ = ["EntitySpec", "NativePart", "spec", "snapshot", "build_entity", "specs_from_path", "non_finite",
           "Unsupported", "CURVE_TYPES"]

#: the entity types a spec can hold
CURVE_TYPES = ("LINE", "ARC", "CIRCLE", "ELLIPSE", "LWPOLYLINE", "SPLINE")

_DROP = {"handle", "owner", "reactors", "extrusion_is_default"}


class Unsupported(Exception):
    """An entity that cannot become a spec; ``args[0]`` says why (for the report)."""


@dataclass(frozen=True)
class EntitySpec:
    """One original entity as plain data.

    ``attribs`` are its DXF attributes (vectors as tuples); ``points`` the
    LWPOLYLINE vertices as ``(x, y, start_width, end_width, bulge)``;
    ``control_points``, ``knots``, ``weights``, ``fit_points`` a SPLINE's data.
    ``label`` names it in messages: a DXF handle or an SVG id.
    """

    dxftype: str
    attribs: tuple[tuple[str, Any], ...]
    points: tuple[tuple[float, ...], ...] = ()
    control_points: tuple[tuple[float, float, float], ...] = ()
    knots: tuple[float, ...] = ()
    weights: tuple[float, ...] = ()
    fit_points: tuple[tuple[float, float, float], ...] = ()
    label: str = ""

    def get(self, name: str, default: Any = None) -> Any:
        for k, v in self.attribs:
            if k == name:
                return v
        return default

    @property
    def layer(self) -> str:
        return str(self.get("layer", "0"))

    def with_attribs(self, **changes: Any) -> "EntitySpec":
        d = dict(self.attribs)
        d.update(changes)
        return EntitySpec(self.dxftype, tuple(sorted(d.items())), self.points, self.control_points,
                          self.knots, self.weights, self.fit_points, self.label)


@dataclass(frozen=True)
class NativePart:
    """What the writers need to write a part's original entities back."""

    source: str
    units: str
    entities: tuple[EntitySpec, ...] = field(default_factory=tuple)
    format: str = "dxf"


def _plain(value: Any) -> Any:
    if hasattr(value, "x") and hasattr(value, "y") and not isinstance(value, (int, float, str)):
        z = getattr(value, "z", 0.0)
        return (float(value.x), float(value.y), float(z))
    if isinstance(value, float):
        return float(value)
    return value


def spec(dxftype: str, label: str = "", **attribs: Any) -> EntitySpec:
    """A spec from keyword attributes (the SVG reader and the tests build specs this way)."""
    points = attribs.pop("points", ())
    cps = attribs.pop("control_points", ())
    knots = attribs.pop("knots", ())
    weights = attribs.pop("weights", ())
    fits = attribs.pop("fit_points", ())
    attrs = tuple(sorted((k, _plain(v)) for k, v in attribs.items()))
    return EntitySpec(dxftype, attrs, tuple(tuple(float(c) for c in p) for p in points),
                      tuple(_xyz(p) for p in cps), tuple(float(k) for k in knots),
                      tuple(float(w) for w in weights), tuple(_xyz(p) for p in fits), label)



def _xyz(p) -> tuple[float, float, float]:
    p = tuple(float(c) for c in p)
    return p + (0.0,) * (3 - len(p)) if len(p) < 3 else p[:3]


def snapshot(entity) -> EntitySpec:
    """The spec of an ezdxf entity (virtual or not), made upright; raises Unsupported."""
    from ezdxf import upright

    t = entity.dxftype()
    label = str(entity.dxf.get("handle") or "")
    if t == "POLYLINE":
        return _polyline_spec(entity, label)
    if t not in CURVE_TYPES:
        raise Unsupported(f"unsupported type {t}")
    if t != "LINE" and t != "SPLINE":
        try:
            upright.upright(entity)
        except Exception:  # noqa: BLE001 - ezdxf raises several kinds here
            pass
    ext = entity.dxf.get("extrusion", None) if entity.dxf.is_supported("extrusion") else None
    if ext is not None and (abs(ext[0]) > 1e-9 or abs(ext[1]) > 1e-9 or ext[2] <= 0):
        raise Unsupported("not in the XY plane")
    attribs = {k: _plain(v) for k, v in entity.dxfattribs(drop=_DROP).items()}
    attribs.pop("extrusion", None)
    if t in ("LINE",):
        if abs(attribs["start"][2]) > 1e-9 or abs(attribs["end"][2]) > 1e-9:
            attribs["start"] = attribs["start"][:2] + (0.0,)
            attribs["end"] = attribs["end"][:2] + (0.0,)
    if t == "LWPOLYLINE":
        attribs.pop("count", None)
        pts = tuple(tuple(float(c) for c in p) for p in entity.get_points("xyseb"))
        return EntitySpec(t, tuple(sorted(attribs.items())), pts, label=label)
    if t == "SPLINE":
        if entity.dxf.is_supported("extrusion"):
            attribs.pop("extrusion", None)
        cps = tuple(_xyz(p) for p in entity.control_points)
        if any(abs(p[2]) > 1e-9 for p in cps) or any(abs(float(p[2])) > 1e-9 for p in entity.fit_points):
            raise Unsupported("not in the XY plane")
        for k in ("n_knots", "n_control_points", "n_fit_points"):
            attribs.pop(k, None)
        return EntitySpec(t, tuple(sorted(attribs.items())), (), cps,
                          tuple(float(k) for k in entity.knots), tuple(float(w) for w in entity.weights),
                          tuple(_xyz(p) for p in entity.fit_points), label)
    return EntitySpec(t, tuple(sorted(attribs.items())), label=label)


def _polyline_spec(entity, label: str) -> EntitySpec:
    """A 2-D (or flat 3-D) POLYLINE as an LWPOLYLINE spec; meshes are unsupported."""
    if entity.is_poly_face_mesh or entity.is_polygon_mesh:
        raise Unsupported("mesh")
    verts = list(entity.vertices)
    zs = {round(float(v.dxf.location[2]), 9) for v in verts}
    if entity.is_3d_polyline and len(zs) > 1:
        raise Unsupported("not in the XY plane")
    if entity.dxf.is_supported("extrusion"):
        ext = entity.dxf.get("extrusion", (0, 0, 1))
        if abs(ext[0]) > 1e-9 or abs(ext[1]) > 1e-9:
            raise Unsupported("not in the XY plane")
        mirror = ext[2] < 0
    else:
        mirror = False
    pts = []
    for v in verts:
        if v.dxf.get("flags", 0) & 16:  # spline frame control point: not on the curve
            continue
        x, y = float(v.dxf.location[0]), float(v.dxf.location[1])
        b = float(v.dxf.get("bulge", 0.0))
        if mirror:
            x, b = -x, -b
        pts.append((x, y, 0.0, 0.0, b))
    attribs = {k: _plain(v) for k, v in entity.dxfattribs(drop=_DROP).items()
               if k in ("layer", "color", "linetype", "lineweight", "true_color", "ltscale")}
    attribs["flags"] = 1 if entity.is_closed else 0
    return EntitySpec("LWPOLYLINE", tuple(sorted(attribs.items())), tuple(pts), label=label)


def _attribs_for_build(s: EntitySpec) -> dict:
    d = {}
    for k, v in s.attribs:
        d[k] = v
    return d


def build_entity(s: EntitySpec, layout=None):
    """An ezdxf entity from a spec: added to ``layout`` when given, else virtual."""
    from ezdxf.entities import factory

    attribs = _attribs_for_build(s)
    if layout is not None:
        e = layout.new_entity(s.dxftype, attribs)
    else:
        e = factory.new(s.dxftype, attribs)
    if s.dxftype == "LWPOLYLINE":
        # all at once: ezdxf's set_points appends point by point, each a np.concatenate,
        # quadratic (100,000 vertices took 30 s); the specs hold full (x, y, s, e, b) rows
        e.lwpoints.set([tuple(map(float, p)) + (0.0,) * (5 - len(p)) for p in s.points])
        e.closed = bool(attribs.get("flags", 0) & 1)
    elif s.dxftype == "SPLINE":
        if s.control_points:
            e.control_points = list(s.control_points)
            e.knots = list(s.knots)
            if s.weights:
                e.weights = list(s.weights)
        if s.fit_points:
            e.fit_points = list(s.fit_points)
    return e


def specs_from_path(path, attribs: dict, label: str = "") -> list[EntitySpec]:
    """LINE and SPLINE (Bézier) specs along an ezdxf Path (used for HATCH boundaries)."""
    from ezdxf.path import Command

    out = []
    start = path.start
    for cmd in path.commands():
        if cmd.type == Command.MOVE_TO:
            start = cmd.end
            continue
        if cmd.type == Command.LINE_TO:
            if (cmd.end - start).magnitude > 0:
                out.append(spec("LINE", label, start=start, end=cmd.end, **attribs))
        elif cmd.type == Command.CURVE3_TO:
            out.append(spec("SPLINE", label, degree=2, flags=8, control_points=[start, cmd.ctrl, cmd.end],
                            knots=[0, 0, 0, 1, 1, 1], **attribs))
        elif cmd.type == Command.CURVE4_TO:
            out.append(spec("SPLINE", label, degree=3, flags=8,
                            control_points=[start, cmd.ctrl1, cmd.ctrl2, cmd.end],
                            knots=[0, 0, 0, 0, 1, 1, 1, 1], **attribs))
        start = cmd.end
    return out



def non_finite(s: EntitySpec) -> str:
    """The first number of a spec that is not finite, as text ('' when all are)."""
    for k, v in s.attribs:
        vals = v if isinstance(v, tuple) else (v,)
        if any(isinstance(x, float) and not math.isfinite(x) for x in vals):
            return f"{k} = {v}"
    for p in (*s.points, *s.control_points, *s.fit_points):
        if not all(math.isfinite(float(x)) for x in p):
            return f"vertex {tuple(p[:2])}"
    return ""
