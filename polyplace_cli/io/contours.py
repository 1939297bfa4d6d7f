"""From curves to parts and sheets: closing chains, even-odd nesting, repairs.

Glossary:

- *curve*: the pieces of one original entity (a LINE, a closed LWPOLYLINE,
  an SVG subpath …), open or closed;
- *chain*: open curves whose ends meet within the gap tolerance;
- *ring*: a closed contour, from a closed curve or a face of the chains;
- *depth*: how many rings contain a ring. Even-odd: a ring of even depth is
  the outline of a part (or sheet), the rings of odd depth directly inside
  are its holes, and a ring inside a hole is a part of its own.

Rings come from closed curves (``rings``) and from the faces of the chains
(``chains``). The nesting polygon is made conservative by the pieces'
flattening bound (``pieces``): a part's polygon is united with the band of
every curved piece of its boundary (tangent triangles on arcs, a band of
width ``tol`` on splines), so it contains the true outline and lies inside
the true holes while straight edges stay exact; a sheet's polygon has the
bands taken away. The true area is exact from the pieces' integrals, or
(``regions_with_area``) from a finer flattening where it cannot be.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import shapely
from shapely.geometry import Polygon
from shapely.validation import explain_validity

from ..errors import GeometryError, InputError
from .chains import ChainReader
from .report import ReadReport
from .rings import Curve, Ring, flatten, fmt, ring_polygon

__all__ = ["Curve", "Region", "assemble", "regions_with_area"]


@dataclass
class Region:
    """One part or sheet: its polygon (conservative at ``tol``), true area, entities."""

    polygon: Polygon
    raw: Polygon
    specs: tuple[int, ...]
    labels: tuple[str, ...]
    order: tuple
    area: float = 0.0
    curved: list = field(default_factory=list)
    #: True when ``area`` is exact (from the pieces' integrals), not from a finer flattening
    exact: bool = False


class _Assembler(ChainReader):
    def __init__(self, curves: list[Curve], *, tol: float, gap: float, where: str,
                 report: ReadReport, role: str, frame: str, bands: bool = True) -> None:
        self.bands = bands
        self.curves = curves
        self.tol = tol
        self.gap = gap
        self.where = where
        self.report = report
        self.role = role
        self.frame = frame

    # -- rings ------------------------------------------------------------------
    def _closed_ring(self, c: Curve) -> Ring | None:
        f = flatten(c, self.tol, self.bands)
        poly = ring_polygon(f.pts)
        exact = abs(f.integral) / 2
        if not poly.is_empty and not poly.is_valid:
            poly = self._repair_self_intersection(poly, c.label)
            exact = None
        if poly.is_empty or poly.area <= self.gap * max(poly.length, self.gap) * 0.5:
            self.report.skip("contour", "degenerate (no area)")
            return None
        return Ring(poly, [c.label], set(c.specs), f.bands, c.group, c.fallback, exact=exact)

    def _repair_self_intersection(self, poly: Polygon, label: str) -> Polygon:
        why = explain_validity(poly)
        fixed = shapely.make_valid(poly)
        polys = sorted((g for g in getattr(fixed, "geoms", [fixed]) if isinstance(g, Polygon) and g.area > 0),
                       key=lambda g: -g.area)
        total = sum(g.area for g in polys)
        if total <= self.gap * max(poly.length, self.gap) * 0.5:
            return Polygon()  # a speck: reported as degenerate
        if polys and polys[0].area >= (1.0 - 1e-3) * total:
            main = Polygon(polys[0].exterior)
            lost = abs(poly.area - main.area) + total - polys[0].area
            self.report.repair(f"{self.where}: {label} crosses itself ({why}); kept its main loop "
                               f"(area changed by {lost:.3g})")
            return main
        raise GeometryError(f"{self.where}: {label} crosses itself ({why}) into {len(polys)} loops "
                            f"of comparable size; redraw it as separate closed contours")

    def _dedupe(self, rings: list[Ring]) -> list[Ring]:
        """A contour drawn twice is cut twice: keep one, report the other."""
        if len(rings) < 2:
            return rings
        tree = shapely.STRtree([r.poly for r in rings])
        drop = set()
        for i, r in enumerate(rings):
            if i in drop:
                continue
            band = self.gap * r.poly.length
            for j in tree.query(r.poly):
                j = int(j)
                if j <= i or j in drop:
                    continue
                o = rings[j].poly
                if abs(o.area - r.poly.area) <= band and o.symmetric_difference(r.poly).area <= band:
                    drop.add(j)
                    r.specs |= rings[j].specs
                    self.report.repair(f"{self.where}: {self._name(rings[j])} repeats {self._name(r)} "
                                       f"(drawn twice, would be cut twice); read once")
        return [r for k, r in enumerate(rings) if k not in drop]

    def _nest(self, rings: list[Ring]) -> list[Ring]:
        rings.sort(key=lambda r: -r.poly.area)
        polys = [r.poly for r in rings]
        tree = shapely.STRtree(polys)
        for i, r in enumerate(rings):
            # candidates that may contain ring i: bigger rings whose box meets its box
            for j in sorted(int(k) for k in tree.query(r.poly) if k < i):
                if self._inside(r, rings[j]):
                    r.parent = j  # the smallest container wins: later j are smaller
            r.depth = 0 if r.parent is None else rings[r.parent].depth + 1
        return rings

    def _inside(self, inner: Ring, outer: Ring) -> bool:
        a, b = inner.poly, outer.poly
        if not a.boundary.intersects(b.boundary):
            return b.contains(a.representative_point())
        band = self.gap * a.length
        common = a.intersection(b).area
        tiny = 1e-9 * a.area
        if common <= band:
            if common > tiny:
                self._sliver(inner, outer, common, "outside")
            return False  # touching from outside
        if a.area - common <= band:
            if a.area - common > tiny:
                self._sliver(inner, outer, a.area - common, "inside")
            return True  # inside, touching
        x = a.boundary.intersection(b.boundary)
        p = shapely.get_coordinates(x)[0]
        raise GeometryError(
            f"{self.where}: {self._name(inner)} crosses {self._name(outer)} at {fmt(p)}: "
            f"{common:.6g} of its area {a.area:.6g} lies inside; a hole must lie inside its outline"
        )

    def _sliver(self, inner: Ring, outer: Ring, area: float, side: str) -> None:
        p = shapely.get_coordinates(inner.poly.boundary.intersection(outer.poly.boundary))
        at = f" at {fmt(p[0])}" if len(p) else ""
        self.report.repair(f"{self.where}: {self._name(inner)} crosses {self._name(outer)}{at} by a sliver "
                           f"of area {area:.3g} (within the gap tolerance): read as touching it from {side}")

    @staticmethod
    def _name(r: Ring) -> str:
        return r.labels[0] if len(r.labels) == 1 else f"the contour of {', '.join(r.labels[:3])}"

    def _drop_frame(self, rings: list[Ring]) -> list[Ring]:
        """A rectangle drawn around every other contour, in a layer/colour of its own, is a sheet frame.

        Contours of the frame's layer or colour directly inside it (defects
        drawn with the sheet) go with it; the rest must be parts that share
        a layer or colour among themselves.
        """
        if self.frame == "keep" or len(rings) < 2:
            return rings
        top = [i for i, r in enumerate(rings) if r.depth == 0]
        if len(top) != 1:
            return rings
        fi = top[0]
        f = rings[fi]
        rect = f.poly.minimum_rotated_rectangle
        if abs(rect.area - f.poly.area) > 1e-6 * f.poly.area or len(shapely.simplify(f.poly, 0).exterior.coords) != 5:
            return rings
        mine = [k for k, r in enumerate(rings) if r is not f and r.group == f.group]
        if any(rings[k].parent != fi or any(r.parent == k for r in rings) for k in mine):
            return rings
        others = [r.group for k, r in enumerate(rings) if r is not f and k not in mine]
        if not others or len(set(others)) == len(others):
            return rings  # the frame must stand apart from parts that share a layer or colour
        b = f.poly.bounds
        kind = "layer" if self.where.lower().endswith(".dxf") else "colour"
        self.report.repair(f"{self.where}: left out {f.labels[0]}, a {b[2] - b[0]:.6g} x {b[3] - b[1]:.6g} "
                           f"rectangle drawn around all {len(others)} other contours in its own {kind} "
                           f"({f.group or 'none'}){f' with {len(mine)} defect(s)' if mine else ''}: read as a "
                           f"sheet frame, not a part (sheet_frame='keep' keeps it)")
        self.report.skip("sheet frame", "rectangle around all parts", 1 + len(mine))
        keep = [r for k, r in enumerate(rings) if r is not f and k not in mine]
        return self._nest([Ring(r.poly, r.labels, r.specs, r.curved, r.group, r.fallback, exact=r.exact)
                           for r in keep])

    def _use_fallbacks(self, rings: list[Ring]) -> list[Ring]:
        """HATCH boundaries count only where no outline ring coincides with them."""
        outlines = [r for r in rings if not r.fallback]
        out = list(outlines)
        used = 0
        for r in rings:
            if not r.fallback:
                continue
            band = self.gap * r.poly.length + 1e-3 * r.poly.area
            if any(o.poly.symmetric_difference(r.poly).area <= band for o in outlines
                   if o.poly.intersects(r.poly)):
                continue
            out.append(r)
            used += 1
        if used:
            self.report.warn(f"{self.where}: used {used} HATCH boundary path(s) as outlines: no outline drawn there")
        return out

    # -- regions -------------------------------------------------------------------
    def run(self) -> list[Region]:
        closed, open_ = [], []
        for c in self.curves:
            (closed if c.closed else open_).append(c)
        rings = [r for r in (self._closed_ring(c) for c in closed) if r is not None]
        rings += self._chain_rings([c for c in open_ if not c.fallback])
        rings = self._dedupe(self._use_fallbacks(rings))
        for k, r in enumerate(rings):
            r.order = k
        if not rings:
            return []
        rings = self._nest(rings)
        if self.role == "parts":
            rings = self._drop_frame(rings)
        regions = []
        children: dict = {}  # parent -> its holes in ring order (a scan per ring was n^2: 20 s for 20,000 discs)
        for h in rings:
            children.setdefault(h.parent, []).append(h)
        for i, r in enumerate(rings):
            if r.depth % 2:
                continue
            holes = children.get(i, [])
            shell = r.poly
            if holes:
                shell = shell.difference(shapely.union_all([h.poly for h in holes]))
            members = [r] + holes
            pieces = [g for g in getattr(shell, "geoms", [shell]) if isinstance(g, Polygon) and not g.is_empty]
            if len(pieces) > 1:
                self.report.warn(f"{self.where}: the holes of {self._name(r)} cut it into {len(pieces)} pieces; "
                                 f"each is a part of its own")
            exact = None
            if len(pieces) == 1 and r.exact is not None and all(h.exact is not None for h in holes):
                # exact only when the holes neither touch the outline nor each other
                if abs(pieces[0].area - (r.poly.area - sum(h.poly.area for h in holes))) <= 1e-9 * r.poly.area:
                    exact = r.exact - sum(h.exact for h in holes)
            for k, piece in enumerate(sorted(pieces, key=lambda g: -g.area)):
                specs = set().union(*(m.specs for m in members))
                curved = [q for m in members for q in m.curved]
                order = (min(r.specs) if r.specs else 0, round(piece.bounds[0], 9), round(piece.bounds[1], 9), k)
                regions.append(Region(piece, piece, tuple(sorted(specs)), tuple(r.labels), order,
                                      area=exact if exact is not None else 0.0, curved=curved))
                regions[-1].exact = exact is not None
        regions.sort(key=lambda g: g.order)
        return regions


def _conservative(region: Region, tol: float, role: str) -> Polygon:
    """Add (parts) or take away (sheets) the bands of the curved pieces: exact where edges are straight."""
    bands = [g for b in region.curved if not b.is_empty for g in getattr(b, "geoms", [b])]
    if not bands or tol <= 0:
        return region.raw
    band = shapely.union_all(np.array(bands, dtype=object))
    if role == "parts":
        g = shapely.union_all([region.raw, band])
    else:
        g = region.raw.difference(band)
    polys = sorted((p for p in getattr(g, "geoms", [g]) if isinstance(p, Polygon) and not p.is_empty),
                   key=lambda p: -p.area)
    if not polys:
        return region.raw
    main = polys[0]
    if role == "parts":
        # the union may leave specks between triangles: a hole stays only where the drawing has one
        raw_holes = shapely.union_all([Polygon(i) for i in region.raw.interiors])
        floor = 1e-9 * region.raw.area

        def real(ring) -> bool:
            h = Polygon(ring)
            return h.area > floor and h.intersection(raw_holes).area >= 0.5 * h.area

        main = Polygon(main.exterior, [i for i in main.interiors if real(i)])
    # a flattening vertex between two tangent segments is collinear with them: drop it
    slim = shapely.simplify(main, 1e-6 * tol, preserve_topology=True)
    return slim if isinstance(slim, Polygon) and not slim.is_empty else main


def assemble(curves: list[Curve], *, tol: float, gap: float, where: str, report: ReadReport,
             role: str = "parts", frame: str = "auto") -> list[Region]:
    """The parts (``role="parts"``) or sheets of a file's curves, in a stable order.

    Raises GeometryError for a contour that crosses itself or another one in a
    way no single repair explains; reports every repair and left-out piece.
    """
    if role not in ("parts", "sheets"):
        raise InputError(f"unknown role {role!r}")
    regions = _Assembler(curves, tol=tol, gap=gap, where=where, report=report, role=role, frame=frame).run()
    for r in regions:
        r.polygon = _conservative(r, tol, role)
    return regions


def regions_with_area(curves: list[Curve], coarse: list[Region], *, tol: float, gap: float, where: str,
                      role: str, frame: str) -> None:
    """Fill in the true area of each region not known exactly, from a finer flattening of the same curves."""
    if all(c.exact for c in coarse):
        return
    scratch = ReadReport(where)
    try:
        fine = _Assembler(curves, tol=tol, gap=gap, where=where, report=scratch, role=role, frame=frame,
                          bands=False).run()
    except InputError:
        fine = []
    if len(fine) == len(coarse) and all(
        f.raw.intersects(c.raw.representative_point()) for f, c in zip(fine, coarse)
    ):
        pairs = zip(coarse, fine)
    else:
        pairs = []
        for c in coarse:
            p = c.raw.representative_point()
            match = next((f for f in fine if f.raw.intersects(p)), None)
            pairs.append((c, match))
    for c, f in pairs:
        if not c.exact:
            c.area = float(f.raw.area) if f is not None else float(c.raw.area)
