"""The checker's geometry: depth of overlaps, and one sheet's parts checked.

This is the checker's own code path: shapely (GEOS) predicates and
constructions on the rebuilt polygons, nothing from the solver or the
nesting, so a bug there cannot hide itself here.

Depth (the one rule, ALGORITHM.md §7)
    The *depth* of a region R (an overlap of two parts, or the part of a part
    beyond the sheet) is, for each connected piece of R,
    ``2 · area / perimeter``, and the largest over the pieces. For a thin
    sliver of width w this is about w (w·L/(w+L) for a w × L strip); for a
    disk or a regular polygon it is the inradius; for any convex piece it lies
    between the inradius and twice it.
    An overlap is a problem exactly when its depth exceeds
    ``Tolerance.position``: overlaps thinner than that are touching. The same
    rule decides parts outside the sheet and in its holes or defects.
    Depth measures thickness, not reach: a needle-thin spike that pokes far
    into a neighbour but is nowhere thicker than the tolerance is touching,
    as ALGORITHM.md §7 has it ("overlaps thinner than it count as touching").

Distances (spacing, margin) are shapely's float distances between the
closed regions (within 1e-12 of the exact distance in
tests/test_check_pairs.py); a gap is a problem when it is less than
``spacing - tol.position``, a margin when less than ``margin - tol.position``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import shapely
from shapely.errors import GEOSException

from ..geometry import Tolerance
from .report import PartRef, Problem, ProblemKind

__all__ = [
    "depths",
    "overlap_depths",
    "PlacedPart",
    "SheetRegion",
    "SheetResult",
    "check_sheet",
]

_POLYGON = 3  # shapely type id


def depths(geoms) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per geometry: its depth (``2·area/perimeter`` of its deepest polygon piece), its area,
    and a point inside that piece (None where the geometry has no area).

    Lines and points (what touching leaves) have no area and depth 0.
    """
    geoms = np.asarray(geoms, dtype=object)
    n = len(geoms)
    depth = np.zeros(n)
    area = np.zeros(n)
    where = np.full(n, None, dtype=object)
    if n == 0:
        return depth, area, where
    parts, idx = shapely.get_parts(geoms, return_index=True)
    if len(parts) == 0:
        return depth, area, where
    keep = shapely.get_type_id(parts) == _POLYGON
    parts, idx = parts[keep], idx[keep]
    a = shapely.area(parts)
    per = shapely.length(parts)
    d = np.where(per > 0, 2.0 * a / np.where(per > 0, per, 1.0), 0.0)
    np.add.at(area, idx, a)
    # deepest piece per geometry: sort by depth, last write wins
    order = np.argsort(d, kind="stable")
    best = np.full(n, -1)
    best[idx[order]] = order
    has = best >= 0
    depth[has] = d[best[has]]
    if has.any():
        where[has] = shapely.point_on_surface(parts[best[has]])
    return depth, area, where


def _safe(op, a, b):
    """A vectorized shapely construction; pairs GEOS cannot do are retried made valid."""
    try:
        return op(a, b)
    except GEOSException:
        out = np.empty(len(a), dtype=object)
        for k, (x, y) in enumerate(zip(a, b)):
            try:
                out[k] = op(x, y)
            except GEOSException:
                out[k] = op(shapely.make_valid(x), shapely.make_valid(y))
        return out


def overlap_depths(a, b) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Depth, area and a witness point of ``a[k] ∩ b[k]`` for every k (vectorized).

    Only pairs whose interiors meet (DE-9IM ``T********``, decided exactly on the
    floats by GEOS's relate) are intersected: pairs that only touch, the most
    common pairs of a tight layout, cost a relate, half an intersection.
    """
    a = np.asarray(a, dtype=object)
    b = np.asarray(b, dtype=object)
    n = len(a)
    try:
        meet = np.asarray(shapely.relate_pattern(a, b, "T********"), dtype=bool)
    except GEOSException:
        meet = np.ones(n, dtype=bool)
    if meet.all():
        return depths(_safe(shapely.intersection, a, b))
    depth, area = np.zeros(n), np.zeros(n)
    where = np.full(n, None, dtype=object)
    if meet.any():
        d, ar, wh = depths(_safe(shapely.intersection, a[meet], b[meet]))
        depth[meet], area[meet], where[meet] = d, ar, wh
    return depth, area, where


@dataclass(frozen=True)
class PlacedPart:
    """One placed copy: its reference and its polygon in sheet coordinates."""

    ref: PartRef
    shape: object  # shapely Polygon


@dataclass(frozen=True)
class SheetRegion:
    """Where parts may go on one sheet.

    ``region`` is the allowed area (the sheet with its holes and defects cut
    out), ``outer`` the sheet's outline filled, ``holes`` its holes and
    defects (a MultiPolygon or empty), ``edges`` the lines a margin is kept
    from (for a strip: its left, bottom and top sides, not the open end).
    """

    index: int
    region: object
    outer: object
    holes: object
    edges: object
    tol: Tolerance
    strip_length: float | None = None  # strip only: the length the layout reports
    strip_xmin: float = 0.0


@dataclass
class SheetResult:
    problems: list[Problem] = field(default_factory=list)
    least_gap: float | None = None
    least_margin: float | None = None
    pairs_tested: int = 0  # pairs that touch, overlap or lie closer than the spacing: examined one by one


def _point(p) -> tuple[float, float] | None:
    if p is None:
        return None
    return (float(shapely.get_x(p)), float(shapely.get_y(p)))


def _pairs(tree: shapely.STRtree, geoms, predicate: str, distance: float | None = None) -> np.ndarray:
    """Index pairs (i < j) of geoms that meet ``predicate``."""
    if predicate == "dwithin":
        ij = tree.query(geoms, predicate="dwithin", distance=distance)
    else:
        ij = tree.query(geoms, predicate=predicate)
    ij = ij[:, ij[0] < ij[1]]
    return ij


def check_sheet(sheet: SheetRegion, parts: list[PlacedPart], *, spacing: float = 0.0,
                margin: float = 0.0, part_in_part: bool = True) -> SheetResult:
    """Every problem of the parts on one sheet, and the least gap and margin measured."""
    tol = sheet.tol.position
    res = SheetResult()
    n = len(parts)
    if n == 0:
        return res
    geoms = np.array([p.shape for p in parts], dtype=object)
    shapely.prepare(geoms)
    refs = [p.ref for p in parts]

    def add(kind, members, measure, where, area=None, detail=""):
        res.problems.append(Problem(kind=kind, sheet=sheet.index, parts=tuple(members),
                                    measure=float(measure), where=_point(where),
                                    area=None if area is None else float(area), detail=detail))

    valid = shapely.is_valid(geoms)
    for k in np.flatnonzero(~valid):
        reason = shapely.is_valid_reason(geoms[k])
        add(ProblemKind.INVALID, (refs[k],), 0.0, shapely.point_on_surface(geoms[k]),
            detail=f"the rebuilt polygon is not valid ({reason}): its checks prove nothing")

    # -- parts against parts ---------------------------------------------------
    tree = shapely.STRtree(geoms)
    overlapping: set[tuple[int, int]] = set()
    ij = _pairs(tree, geoms, "intersects")
    n_meeting = res.pairs_tested = int(ij.shape[1])
    if ij.shape[1]:
        i, j = ij
        d, ar, wh = overlap_depths(geoms[i], geoms[j])
        for k in np.flatnonzero(d > tol):
            overlapping.add((int(i[k]), int(j[k])))
            add(ProblemKind.OVERLAP, (refs[i[k]], refs[j[k]]), d[k], wh[k], ar[k],
                f"overlap {d[k]:.6g} deep, area {ar[k]:.6g}")
    if not part_in_part:
        # parts count as filled: a part in another's hole is a problem of its own kind
        filled = shapely.polygons(shapely.get_exterior_ring(geoms))
        fij = _pairs(shapely.STRtree(filled), filled, "intersects")
        rest = np.array([(int(a), int(b)) not in overlapping for a, b in zip(*fij)], dtype=bool)
        if rest.any():
            fi, fj = fij[0][rest], fij[1][rest]
            d, ar, wh = overlap_depths(filled[fi], filled[fj])
            for k in np.flatnonzero(d > tol):
                overlapping.add((int(fi[k]), int(fj[k])))
                add(ProblemKind.PART_IN_PART, (refs[fi[k]], refs[fj[k]]), d[k], wh[k], ar[k],
                    "one part lies in a hole of the other, and part-in-part is off")

    if n > 1:
        res.least_gap = _least_gap(tree, geoms, touching=n_meeting > 0, spacing=spacing)
    if spacing > tol and n > 1:
        limit = spacing - tol
        ij = _pairs(tree, geoms, "dwithin", limit)
        res.pairs_tested = max(res.pairs_tested, int(ij.shape[1]))  # these include the touching ones
        if ij.shape[1]:
            i, j = ij
            dist = shapely.distance(geoms[i], geoms[j])
            for k in np.flatnonzero(dist < limit):
                if (int(i[k]), int(j[k])) in overlapping:
                    continue
                pa, pb = shapely.shortest_line(geoms[i[k]], geoms[j[k]]).coords
                add(ProblemKind.GAP, (refs[i[k]], refs[j[k]]), dist[k],
                    shapely.Point((pa[0] + pb[0]) / 2, (pa[1] + pb[1]) / 2),
                    detail=f"gap {dist[k]:.6g} < spacing {spacing:.6g}")

    # -- parts against the sheet -----------------------------------------------
    region = sheet.region
    shapely.prepare(region)
    covered = shapely.covers(region, geoms)
    bad = set()
    for k in np.flatnonzero(~covered):
        g = geoms[k]
        out = _safe(shapely.difference, np.array([g], dtype=object), np.array([sheet.outer], dtype=object))
        d, ar, wh = depths(out)
        if d[0] > tol:
            bad.add(int(k))
            add(ProblemKind.OUTSIDE, (refs[k],), d[0], wh[0], ar[0], f"{d[0]:.6g} deep beyond the sheet's edge")
        if not shapely.is_empty(sheet.holes):
            inn = _safe(shapely.intersection, np.array([g], dtype=object), np.array([sheet.holes], dtype=object))
            d, ar, wh = depths(inn)
            if d[0] > tol:
                bad.add(int(k))
                add(ProblemKind.IN_HOLE, (refs[k],), d[0], wh[0], ar[0],
                    f"{d[0]:.6g} deep in a hole or defect of the sheet")

    if sheet.strip_length is not None:
        bounds = shapely.bounds(geoms)
        k = int(np.argmax(bounds[:, 2]))
        used = float(bounds[k, 2]) - sheet.strip_xmin
        if abs(used - sheet.strip_length) > tol:
            add(ProblemKind.LENGTH, (refs[k],), abs(used - sheet.strip_length),
                shapely.Point(float(bounds[k, 2]), float(bounds[k, 1])),
                detail=f"the placed geometry's length is {used:.6g}, the layout says {sheet.strip_length:.6g}")

    # margin: distance to the sheet's edges, holes and defects
    edges = np.asarray(shapely.get_parts(sheet.edges), dtype=object)
    if len(edges):
        etree = shapely.STRtree(_chunks(edges))
        near, nd = etree.query_nearest(geoms, return_distance=True, all_matches=False)
        mdist = np.full(n, np.inf)
        mdist[near[0]] = nd
        inside = np.array([k not in bad for k in range(n)], dtype=bool)
        if inside.any():
            res.least_margin = float(mdist[inside].min())
        if margin > tol:
            limit = margin - tol
            for k in np.flatnonzero((mdist < limit) & inside):
                pa, pb = shapely.shortest_line(geoms[k], sheet.edges).coords
                add(ProblemKind.MARGIN, (refs[k],), mdist[k], shapely.Point(*pa),
                    detail=f"{mdist[k]:.6g} from the sheet's edge or a hole < margin {margin:.6g}")
    return res


def _least_gap(tree: shapely.STRtree, geoms, *, touching: bool, spacing: float) -> float:
    """The least distance between two parts: 0 when some meet; else the least distance among
    pairs within the spacing plus 5 % of a typical part's size, which is the least of all
    when there is such a pair (the index's nearest-neighbour search, slow on parts that
    crowd each other, only when there is none)."""
    if touching:
        return 0.0
    b = shapely.bounds(geoms)
    size = float(np.median(np.maximum(b[:, 2] - b[:, 0], b[:, 3] - b[:, 1])))
    reach = max(spacing, 0.0) + 0.05 * size
    ij = _pairs(tree, geoms, "dwithin", reach)
    if ij.shape[1]:
        return float(shapely.distance(geoms[ij[0]], geoms[ij[1]]).min())
    _near, dist = tree.query_nearest(geoms, exclusive=True, return_distance=True, all_matches=False)
    return float(dist.min())


def _chunks(lines, size: int = 32) -> np.ndarray:
    """Lines cut into runs of at most ``size`` segments, for a useful spatial index."""
    out = []
    for line in lines:
        c = shapely.get_coordinates(line)
        if len(c) <= size + 1:
            out.append(line)
            continue
        for s in range(0, len(c) - 1, size):
            out.append(shapely.LineString(c[s:s + size + 1]))
    return np.array(out, dtype=object)
