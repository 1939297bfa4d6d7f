"""Benchmark instances (jagua-rs / sparrow JSON) in and out of the model.

Strip packing: ``{name, strip_height, items: [{id, demand, allowed_orientations,
shape: {type: "simple_polygon", data: [[x, y], ...]}}]}``; bin packing (the
``bins/`` files): ``bins: [{id, cost, stock, shape: {type: "polygon", data:
{outer, inner}}, zones: [{quality, shape}]}]`` beside the items. Shapes are
exact polygons: no flattening and no growth. Each item is one Part named
``item<id>`` with ``quantity = demand`` and its allowed orientations
(absent: any angle). Zones are defects: holes of their bin.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from ..errors import InputError
from ..geometry import Shape
from ..model import Part, Rotations, Sheet, SheetKind
from .native import NativePart, spec
from .report import FileContents, ReadReport

__all__ = ["read_instance", "instance_shape"]


def _ring(data, where: str) -> np.ndarray:
    try:
        a = np.asarray(data, dtype=float)
    except (TypeError, ValueError):
        raise InputError(f"{where}: coordinates must be [[x, y], ...]") from None
    if a.ndim != 2 or a.shape[1] != 2:
        raise InputError(f"{where}: coordinates must be [[x, y], ...], got shape {a.shape}")
    if len(a) > 1 and np.array_equal(a[0], a[-1]):
        a = a[:-1]
    if len(a) < 3:
        raise InputError(f"{where}: a polygon needs at least 3 points: {a.tolist()}")
    if not np.isfinite(a).all():
        raise InputError(f"{where}: coordinates must be finite")
    return a


def instance_shape(shape: dict, where: str, report: ReadReport | None = None) -> Shape:
    """A Shape from an instance's ``{type, data}`` (simple_polygon or polygon with inner rings)."""
    if not isinstance(shape, dict) or "data" not in shape:
        raise InputError(f"{where}: 'shape' must be an object with 'type' and 'data'")
    kind = shape.get("type", "simple_polygon")
    data = shape["data"]
    if kind == "simple_polygon":
        s = Shape(_ring(data, where))
    elif kind == "polygon":
        if not isinstance(data, dict) or "outer" not in data:
            raise InputError(f"{where}: a 'polygon' shape needs data.outer")
        s = Shape(_ring(data["outer"], where), tuple(_ring(h, f"{where} inner {k}")
                                                       for k, h in enumerate(data.get("inner") or [])))
        if s.holes and not s.to_shapely().is_valid:
            # inner rings that touch or cross the outer one (defects at a hide's edge): take them away
            import shapely

            g = shapely.Polygon(s.outer).difference(shapely.union_all([shapely.Polygon(h) for h in s.holes]))
            pieces = sorted((q for q in getattr(g, "geoms", [g]) if q.geom_type == "Polygon"), key=lambda q: -q.area)
            if not pieces:
                raise InputError(f"{where}: its inner rings cover it")
            if len(pieces) > 1 and report is not None:
                report.repair(f"{where}: its inner rings cut it into {len(pieces)} pieces; kept the largest "
                              f"(area {pieces[0].area:.6g} of {g.area:.6g})")
            elif report is not None:
                report.repair(f"{where}: inner rings touch or cross the outer ring; taken away from it")
            s = Shape.from_shapely(pieces[0])
    else:
        raise InputError(f"{where}: shape type {kind!r} is not supported (simple_polygon, polygon)")
    poly = s.to_shapely()
    if not poly.is_valid:
        import shapely
        from shapely.validation import explain_validity

        why = explain_validity(poly)
        fixed = shapely.make_valid(poly)
        pieces = sorted((g for g in getattr(fixed, "geoms", [fixed]) if g.geom_type == "Polygon"),
                        key=lambda g: -g.area)
        if report is None or not pieces or pieces[0].area < 0.99 * sum(g.area for g in pieces):
            raise InputError(f"{where}: invalid polygon ({why})")
        report.repair(f"{where}: invalid polygon ({why}); kept its main piece, area {pieces[0].area:.6g} of "
                      f"{poly.area:.6g}")
        s = Shape.from_shapely(pieces[0])
    return s


def _native(s: Shape, src: str, units: str) -> NativePart:
    specs = tuple(spec("LWPOLYLINE", f"ring {k}", points=[(x, y, 0, 0, 0) for x, y in r], flags=1, layer="0")
                  for k, r in enumerate(s.rings))
    return NativePart(src, units, specs, "json")


def read_instance(path: str | Path, *, role: str = "parts", units: str | None = None, quantity: int = 1,
                  source: str | None = None) -> FileContents:
    """Parts (items) or sheets (the strip, or the bins) of a benchmark instance file."""
    from .units import normalize_units

    path = Path(path)
    where = str(path)
    src = source if source is not None else where
    try:
        doc = json.loads(path.read_text(encoding="utf-8"))
    except OSError as err:
        raise InputError(f"{where}: cannot read the file ({err.strerror})") from None
    except (json.JSONDecodeError, UnicodeDecodeError) as err:
        raise InputError(f"{where}: not valid JSON ({err})") from None
    if not isinstance(doc, dict) or not isinstance(doc.get("items"), list):
        raise InputError(f"{where}: not a benchmark instance: expected an object with an 'items' list")
    u = normalize_units(units) if units else "mm"
    report = ReadReport(where, format="instance", units=u, units_source="--units" if units else "assumed")
    out = FileContents(path=where, report=report)
    if role == "parts":
        for item in doc["items"]:
            iid = item.get("id")
            w = f"{where}: item {iid}"
            s = instance_shape(item.get("shape"), w, report)
            demand = item.get("demand", 1)
            if not isinstance(demand, int) or demand < 0:
                raise InputError(f"{w}: demand must be a whole number ≥ 0, got {demand!r}")
            if demand == 0:
                report.skip("item", "demand 0")
                continue
            orient = item.get("allowed_orientations")
            rot = Rotations.any() if orient is None else Rotations.of(orient)
            out.parts.append(Part(name=f"item{iid}", source=src, shape=s, area=s.area, unit_scale=1.0, units=u,
                                  native=_native(s, src, u), quantity=demand * quantity, rotations=rot,
                                  outline=s))
        return out
    if "strip_height" in doc:
        h = float(doc["strip_height"])
        if not h > 0:
            raise InputError(f"{where}: strip_height must be positive, got {h}")
        out.sheets.append(Sheet(source=f"strip:{h:g}", kind=SheetKind.STRIP, strip_height=h, units=u, count=None,
                                name=f"{doc.get('name', path.stem)} strip"))
    for b in doc.get("bins") or []:
        bid = b.get("id")
        w = f"{where}: bin {bid}"
        s = instance_shape(b.get("shape"), w, report)
        zones = [instance_shape(z.get("shape"), f"{w} zone {k}", report) for k, z in enumerate(b.get("zones") or [])]
        if zones:
            import shapely

            g = s.to_shapely().difference(shapely.union_all([z.to_shapely() for z in zones]))
            if g.geom_type != "Polygon":
                g = max(g.geoms, key=lambda q: q.area)
                report.warn(f"{w}: its defect zones cut it into pieces; kept the largest")
            s = Shape.from_shapely(g)
        stock = b.get("stock", 1)
        out.sheets.append(Sheet(source=src, kind=SheetKind.FILE, shape=s, units=u, count=stock,
                                name=f"bin{bid}", native=_native(s, src, u)))
    if not out.sheets:
        raise InputError(f"{where}: the instance has neither a strip_height nor bins")
    out.sheets.sort(key=lambda sh: -sh.area)
    return out
