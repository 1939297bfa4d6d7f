"""Exact test oracles: polygon overlap, area and distance in rational arithmetic.

Everything here is computed with :class:`fractions.Fraction` (floats are
converted exactly, ``Fraction(0.1)`` is the double nearest 0.1), so the
answers are the truth for the coordinates given, with no tolerance at all.
They run on Python ints (both shapes of a question are put on one integer
grid, see "predicates" below): about 0.3 ms for a pair of 12-gons, slow next
to GEOS and meant as the referee for tests of the float code: the checker,
the solver, the nesting.

Shapes
    A *shape* is a polygon with holes given as any of: a shapely ``Polygon``,
    a ``polyplace_cli.geometry.Shape``, a ``(outer, holes)`` pair, or a bare
    outer ring. Rings are sequences of ``(x, y)``; a repeated closing vertex
    is dropped. Shapes must be valid (simple rings, holes inside the outer
    ring and apart from each other); :func:`exact_shape` orients the outer
    ring counter-clockwise and holes clockwise, so the interior is always on
    the *left* of every directed edge.

Glossary
    proper crossing
        two segments whose relative interiors meet in exactly one point, each
        passing from one side of the other to the other side.
    piece
        a maximal sub-segment of an edge of A that no edge of B meets in its
        relative interior (edges are split at every crossing, touching point
        and end of a collinear overlap). A piece lies wholly inside B, wholly
        outside B, or on B's boundary, so testing its midpoint classifies it.
    overlap
        the interiors of A and B meet (in a set of positive area). Touching
        along edges or at points, collinear shared edges with A and B on
        opposite sides, and a part inside another part's hole, are not
        overlaps.

The intersection of the interiors is bounded by the pieces of A inside B,
the pieces of B inside A, and the shared pieces where A and B lie on the same
side (edges of the same direction). :func:`overlap_area` sums Green's
formula over exactly those pieces; :func:`overlaps` stops at the first one.
"""

from __future__ import annotations

import math
from fractions import Fraction
from typing import Iterable, Sequence

import numpy as np

__all__ = [
    "ExactShape",
    "exact_shape",
    "orient",
    "segments_cross_properly",
    "point_in_shape",
    "overlaps",
    "overlap_area",
    "overlap_pieces",
    "overlap_perimeter",
    "overlap_depth",
    "distance_sq",
    "covers",
    "PAIR_KINDS",
    "random_pair",
    "random_star",
    "random_polyomino",
    "cells_polygon",
    "make_pairs",
    "compare_with_oracle",
]

Point = tuple[Fraction, Fraction]
Ring = list[Point]
#: a shape as rings with the interior on the left: outer first, then holes
ExactShape = list[Ring]


# -- conversion ---------------------------------------------------------------

def _fr(v) -> Fraction:
    if isinstance(v, Fraction):
        return v
    if isinstance(v, int):
        return Fraction(v)
    f = float(v)
    if not math.isfinite(f):
        raise ValueError(f"coordinate {v!r} is not finite")
    return Fraction(f)


def _ring(points: Iterable[Sequence]) -> Ring:
    ring = [(_fr(p[0]), _fr(p[1])) for p in points]
    if len(ring) > 1 and ring[0] == ring[-1]:
        ring = ring[:-1]
    # drop repeated consecutive vertices: they make zero-length edges
    out: Ring = []
    for p in ring:
        if not out or out[-1] != p:
            out.append(p)
    if len(out) > 1 and out[0] == out[-1]:
        out.pop()
    if len(out) < 3:
        raise ValueError(f"a ring needs at least 3 distinct vertices, got {out}")
    return out


def _twice_area(ring: Ring) -> Fraction:
    s = Fraction(0)
    n = len(ring)
    for i in range(n):
        x0, y0 = ring[i]
        x1, y1 = ring[(i + 1) % n]
        s += x0 * y1 - x1 * y0
    return s


def _oriented(ring: Ring, ccw: bool) -> Ring:
    a = _twice_area(ring)
    if a == 0:
        raise ValueError("a ring of zero area")
    return ring if (a > 0) == ccw else ring[::-1]


def exact_shape(shape) -> ExactShape:
    """Rings of ``shape`` in Fractions: outer counter-clockwise, holes clockwise."""
    if isinstance(shape, list) and shape and isinstance(shape[0], list) and shape[0] and \
            isinstance(shape[0][0], tuple) and isinstance(shape[0][0][0], Fraction):
        return shape  # already exact (and oriented by us)
    if hasattr(shape, "exterior"):  # shapely Polygon
        outer, holes = list(shape.exterior.coords), [list(r.coords) for r in shape.interiors]
    elif hasattr(shape, "outer") and hasattr(shape, "holes"):  # polyplace Shape
        outer, holes = shape.outer.tolist(), [h.tolist() for h in shape.holes]
    elif isinstance(shape, tuple) and len(shape) == 2 and not _is_point(shape[0]):
        outer, holes = shape
    else:
        outer, holes = shape, []
    return [_oriented(_ring(outer), True)] + [_oriented(_ring(h), False) for h in holes]


def _is_point(v) -> bool:
    return len(v) == 2 and not hasattr(v[0], "__len__")


def _edges(shape: ExactShape):
    for ring in shape:
        n = len(ring)
        for i in range(n):
            yield ring[i], ring[(i + 1) % n]


# -- predicates ---------------------------------------------------------------
#
# Inside, both shapes of a question are put on one integer grid: every
# coordinate is a Fraction (floats are dyadic), so multiplying by the least
# common denominator D makes them Python ints, and the predicates below run on
# ints. A point that is not a vertex (a piece's midpoint) is kept homogeneous,
# (X, Y, W) meaning (X / W, Y / W) with W > 0, so it stays in ints too.

def orient(a: Point, b: Point, c: Point) -> int:
    """Sign of the turn a -> b -> c: +1 left (counter-clockwise), -1 right, 0 collinear."""
    d = (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])
    return (d > 0) - (d < 0)


def _on_segment(p: Point, a: Point, b: Point) -> bool:
    """``p`` on the closed segment ab (exact)."""
    if orient(a, b, p) != 0:
        return False
    return min(a[0], b[0]) <= p[0] <= max(a[0], b[0]) and min(a[1], b[1]) <= p[1] <= max(a[1], b[1])


def segments_cross_properly(p1, p2, q1, q2) -> bool:
    """The relative interiors of p1p2 and q1q2 meet in one point, the segments crossing."""
    p1, p2, q1, q2 = ((_fr(p[0]), _fr(p[1])) for p in (p1, p2, q1, q2))
    o1, o2 = orient(p1, p2, q1), orient(p1, p2, q2)
    o3, o4 = orient(q1, q2, p1), orient(q1, q2, p2)
    return o1 * o2 < 0 and o3 * o4 < 0


def _grid(*shapes):
    """The shapes as int rings on one grid, and the grid's denominator D."""
    ex = [exact_shape(s) for s in shapes]
    d = 1
    for sh in ex:
        for ring in sh:
            for x, y in ring:
                d = math.lcm(d, x.denominator, y.denominator)
    ints = [[[(x.numerator * (d // x.denominator), y.numerator * (d // y.denominator)) for x, y in ring]
             for ring in sh] for sh in ex]
    return ints, d


def _pip_h(X: int, Y: int, W: int, shape) -> int:
    """+1 inside, 0 on the boundary, -1 outside for the point (X/W, Y/W) (even-odd rule)."""
    inside = False
    for (ax, ay), (bx, by) in _edges(shape):
        ayw, byw = ay * W, by * W
        above_a, above_b = ayw > Y, byw > Y
        if above_a == above_b and ayw != Y and byw != Y:
            continue  # wholly above or below: neither on the edge nor crossing it
        cross = (bx - ax) * (Y - ayw) - (by - ay) * (X - ax * W)
        if cross == 0 and min(ax, bx) * W <= X <= max(ax, bx) * W and min(ayw, byw) <= Y <= max(ayw, byw):
            return 0
        if above_a != above_b:  # half-open rule: each vertex counted once
            # the edge passes right of the point exactly when the turn a -> b -> p has b's side
            if (cross > 0) == (by > ay):
                inside = not inside
    return 1 if inside else -1


def point_in_shape(p, shape) -> int:
    """+1 strictly inside, 0 on the boundary, -1 outside (even-odd over all rings)."""
    (sh,), d = _grid(shape)
    px, py = _fr(p[0]) * d, _fr(p[1]) * d
    w = math.lcm(px.denominator, py.denominator)
    return _pip_h(px.numerator * (w // px.denominator), py.numerator * (w // py.denominator), w, sh)


# -- pieces -------------------------------------------------------------------

def _split_params(a, b, other) -> list[Fraction]:
    """Parameters in (0, 1) where edges of ``other`` meet segment ab, sorted."""
    ax, ay = a
    dx, dy = b[0] - ax, b[1] - ay
    len2 = dx * dx + dy * dy
    lo_x, hi_x = min(ax, b[0]), max(ax, b[0])
    lo_y, hi_y = min(ay, b[1]), max(ay, b[1])
    ts: set[Fraction] = set()
    for c, d in _edges(other):
        if max(c[0], d[0]) < lo_x or min(c[0], d[0]) > hi_x or \
                max(c[1], d[1]) < lo_y or min(c[1], d[1]) > hi_y:
            continue
        o1, o2 = orient(a, b, c), orient(a, b, d)
        if o1 == 0 and o2 == 0:
            # collinear: the ends of the overlap split ab
            for q in (c, d):
                num = (q[0] - ax) * dx + (q[1] - ay) * dy
                if 0 < num < len2:
                    ts.add(Fraction(num, len2))
            continue
        if o1 * o2 > 0:
            continue
        o3, o4 = orient(c, d, a), orient(c, d, b)
        if o3 * o4 > 0:
            continue
        # the lines meet in one point, on both closed segments
        ex, ey = d[0] - c[0], d[1] - c[1]
        den = dx * ey - dy * ex
        num = (c[0] - ax) * ey - (c[1] - ay) * ex
        t = Fraction(num, den)
        if 0 < t < 1:
            ts.add(t)
    return sorted(ts)


def _side_of_piece(X: int, Y: int, W: int, direction, other) -> str:
    """Where the piece with midpoint (X/W, Y/W) lies against ``other``.

    "in" (interior), "out", "same" (on an edge of ``other`` of the same
    direction: both interiors on its left) or "opposite".
    """
    for c, d in _edges(other):
        cxw, dxw, cyw, dyw = c[0] * W, d[0] * W, c[1] * W, d[1] * W
        if X < cxw and X < dxw or X > cxw and X > dxw or Y < cyw and Y < dyw or Y > cyw and Y > dyw:
            continue
        ex, ey = d[0] - c[0], d[1] - c[1]
        if ex * (Y - cyw) - ey * (X - cxw) == 0:  # the midpoint is on this edge
            if ex * direction[1] - ey * direction[0] == 0:  # parallel: the piece lies along it
                return "same" if ex * direction[0] + ey * direction[1] > 0 else "opposite"
    where = _pip_h(X, Y, W, other)
    if where == 0:  # on a vertex of other yet not along an edge: impossible for a midpoint
        raise AssertionError(f"piece midpoint {(X, Y, W)} on the boundary but on no parallel edge")
    return "in" if where > 0 else "out"


def _pieces(a, b):
    """Every piece of A's edges with its side against B: (p, q, t0, t1, side), grid units."""
    for p, q in _edges(a):
        ts = [Fraction(0), *_split_params(p, q, b), Fraction(1)]
        d = (q[0] - p[0], q[1] - p[1])
        for t0, t1 in zip(ts, ts[1:]):
            tm = (t0 + t1) / 2
            W = tm.denominator
            X = p[0] * W + tm.numerator * d[0]
            Y = p[1] * W + tm.numerator * d[1]
            yield p, q, t0, t1, _side_of_piece(X, Y, W, d, b)


def _bbox(shape):
    xs = [p[0] for p in shape[0]]
    ys = [p[1] for p in shape[0]]
    return min(xs), min(ys), max(xs), max(ys)


def _boxes_apart(a, b) -> bool:
    ax0, ay0, ax1, ay1 = _bbox(a)
    bx0, by0, bx1, by1 = _bbox(b)
    return ax1 <= bx0 or bx1 <= ax0 or ay1 <= by0 or by1 <= ay0


def _overlap_pieces_grid(a, b):
    """Boundary pieces of int(A) ∩ int(B) as (p, q, t0, t1) on the grid."""
    if _boxes_apart(a, b):
        return []
    out = [(p, q, t0, t1) for p, q, t0, t1, side in _pieces(a, b) if side in ("in", "same")]
    out += [(p, q, t0, t1) for p, q, t0, t1, side in _pieces(b, a) if side == "in"]
    return out


def _ends(p, q, t0, t1, scale):
    dx, dy = q[0] - p[0], q[1] - p[1]
    return ((Fraction(p[0]) + t0 * dx) / scale, (Fraction(p[1]) + t0 * dy) / scale), \
        ((Fraction(p[0]) + t1 * dx) / scale, (Fraction(p[1]) + t1 * dy) / scale)


def overlap_pieces(a, b) -> list[tuple[Point, Point]]:
    """The boundary of int(A) ∩ int(B) as directed segments (interior on the left)."""
    (ga, gb), d = _grid(a, b)
    return [_ends(p, q, t0, t1, d) for p, q, t0, t1 in _overlap_pieces_grid(ga, gb)]


def overlaps(a, b) -> bool:
    """The interiors of A and B meet (exact; touching is not overlapping)."""
    (a, b), _d = _grid(a, b)
    if _boxes_apart(a, b):
        return False
    for *_pq, side in _pieces(a, b):
        if side in ("in", "same"):
            return True
    for *_pq, side in _pieces(b, a):
        if side == "in":
            return True
    return False


def overlap_area(a, b) -> Fraction:
    """The exact area of int(A) ∩ int(B) (Green's formula over its boundary pieces)."""
    s = Fraction(0)
    for (x0, y0), (x1, y1) in overlap_pieces(a, b):
        s += x0 * y1 - x1 * y0
    return s / 2


def overlap_perimeter(a, b) -> float:
    """The length of the boundary of int(A) ∩ int(B) (float: lengths are square roots)."""
    return sum(math.hypot(float(e[0] - s[0]), float(e[1] - s[1])) for s, e in overlap_pieces(a, b))


def overlap_depth(a, b) -> float:
    """Depth of the overlap, ``2 · area / perimeter`` of int(A) ∩ int(B), 0 when none.

    The same quantity ``polyplace check`` calls depth (there per connected
    piece of the overlap; here over the whole of it, a weighted mean of the
    pieces' depths, so never more than the deepest piece's).
    """
    pieces = overlap_pieces(a, b)
    if not pieces:
        return 0.0
    area = Fraction(0)
    for (x0, y0), (x1, y1) in pieces:
        area += x0 * y1 - x1 * y0
    area /= 2
    per = sum(math.hypot(float(e[0] - s[0]), float(e[1] - s[1])) for s, e in pieces)
    return 2.0 * float(area) / per if per > 0 else 0.0


# -- distance -----------------------------------------------------------------

def _point_segment_dist_sq(p, a, b) -> Fraction:
    dx, dy = b[0] - a[0], b[1] - a[1]
    len2 = dx * dx + dy * dy
    t = Fraction((p[0] - a[0]) * dx + (p[1] - a[1]) * dy, len2)
    t = min(max(t, Fraction(0)), Fraction(1))
    qx, qy = a[0] + t * dx - p[0], a[1] + t * dy - p[1]
    return qx * qx + qy * qy


def _segments_meet(p1, p2, q1, q2) -> bool:
    o1, o2 = orient(p1, p2, q1), orient(p1, p2, q2)
    o3, o4 = orient(q1, q2, p1), orient(q1, q2, p2)
    if o1 * o2 < 0 and o3 * o4 < 0:
        return True
    return _on_segment(q1, p1, p2) or _on_segment(q2, p1, p2) or \
        _on_segment(p1, q1, q2) or _on_segment(p2, q1, q2)


def distance_sq(a, b) -> Fraction:
    """The exact squared distance between the closed regions A and B.

    0 when they touch or overlap, or one lies inside the other (not in a hole
    of it); otherwise the least squared distance between their edges, which
    for a part inside another's hole is the distance to the hole's boundary.
    """
    (a, b), dd = _grid(a, b)
    if _pip_h(*a[0][0], 1, b) >= 0 or _pip_h(*b[0][0], 1, a) >= 0:
        return Fraction(0)
    best: Fraction | None = None
    for p1, p2 in _edges(a):
        for q1, q2 in _edges(b):
            if _segments_meet(p1, p2, q1, q2):
                return Fraction(0)
            d = min(_point_segment_dist_sq(p1, q1, q2), _point_segment_dist_sq(p2, q1, q2),
                    _point_segment_dist_sq(q1, p1, p2), _point_segment_dist_sq(q2, p1, p2))
            if best is None or d < best:
                best = d
    return best / (dd * dd) if best is not None else Fraction(0)


def covers(container, shape) -> bool:
    """``shape`` lies in the closed region ``container`` (no part of it outside, exact).

    True exactly when int(shape) \\ container has no area: every piece of
    shape's boundary is inside or on container's boundary with the same
    side, and container's boundary nowhere enters shape's interior.
    """
    (c, s), _d = _grid(container, shape)
    for *_pq, side in _pieces(s, c):
        if side in ("out", "opposite"):
            return False
    for *_pq, side in _pieces(c, s):
        if side == "in":
            return False
    return True


# -- random shapes for tests ---------------------------------------------------
#
# Generators of valid polygons (shapely Polygons) and pairs of them on integer
# or half-integer coordinates, so that the oracle above is fast and the cases
# that defeat float code come up often: shared collinear edges, vertex on
# edge, vertex on vertex, a part in another's hole, containment.

def _valid(poly) -> bool:
    return poly.is_valid and not poly.is_empty and poly.geom_type == "Polygon" and poly.area > 0


def random_star(rng, cx: float, cy: float, r: float, n: int | None = None, rmin: float = 0.25):
    """A star-shaped (usually non-convex) polygon with integer vertices about (cx, cy)."""
    import shapely

    for _ in range(100):
        k = n or int(rng.integers(3, 13))
        ang = np.sort(rng.uniform(0, 2 * math.pi, k))
        rad = rng.uniform(rmin, 1.0, k) * r
        pts = np.column_stack((cx + rad * np.cos(ang), cy + rad * np.sin(ang))).round()
        poly = shapely.Polygon(pts)
        if _valid(poly):
            return poly
    return shapely.box(cx - 1, cy - 1, cx + 1, cy + 1)


def random_polyomino(rng, cells: int, grid: int = 8, origin=(0, 0), unit: int = 4):
    """A union of grid cells grown from one seed cell (it may have holes), largest piece."""
    taken = {(int(rng.integers(grid)), int(rng.integers(grid)))}
    while len(taken) < cells:
        x, y = list(taken)[int(rng.integers(len(taken)))]
        dx, dy = [(1, 0), (-1, 0), (0, 1), (0, -1)][int(rng.integers(4))]
        if 0 <= x + dx < grid and 0 <= y + dy < grid:
            taken.add((x + dx, y + dy))
    return cells_polygon(taken, origin, unit)


def cells_polygon(cells, origin=(0, 0), unit: int = 4):
    """The union of unit squares at ``cells`` (largest polygon of it)."""
    import shapely

    ox, oy = origin
    # the cells share edges exactly and never overlap: coverage union, 8x faster than union_all
    u = shapely.coverage_union_all([shapely.box(ox + x * unit, oy + y * unit, ox + (x + 1) * unit,
                                                oy + (y + 1) * unit) for x, y in sorted(set(cells))])
    if u.geom_type == "MultiPolygon":
        u = max(u.geoms, key=lambda g: g.area)
    return shapely.Polygon(u.exterior, list(u.interiors))


def _ring_with_hole(rng, cx, cy, r):
    """A star with a star-shaped hole about the same centre (radii kept apart)."""
    import shapely

    for _ in range(100):
        outer = random_star(rng, cx, cy, r, rmin=0.75)
        hole = random_star(rng, cx, cy, 0.55 * r, rmin=0.6)
        poly = shapely.Polygon(outer.exterior, [hole.exterior])
        if _valid(poly):
            return poly
    return shapely.Polygon(shapely.box(cx - r, cy - r, cx + r, cy + r).exterior,
                           [shapely.box(cx - r / 2, cy - r / 2, cx + r / 2, cy + r / 2).exterior])


PAIR_KINDS = ("random", "polyomino", "vertex_on_edge", "nested", "mirror_touch", "near_touch", "contained")


def random_pair(rng, kind: str, tol: float = 1e-7):
    """Two valid polygons of the given kind of relation (see ``PAIR_KINDS``).

    ``near_touch`` moves a touching polyomino pair by a multiple of ``tol``
    (a quarter, four times, or 1e-3 of its size): the tolerance cases.
    """
    import shapely
    import shapely.affinity as aff

    if kind == "random":
        a = random_star(rng, 50, 50, 30)
        b = random_star(rng, 50 + int(rng.integers(-50, 51)), 50 + int(rng.integers(-50, 51)), 30)
        return a, b
    if kind == "polyomino":
        cells = list({(int(rng.integers(8)), int(rng.integers(8))) for _ in range(40)})
        rng.shuffle(cells)
        cut = int(rng.integers(1, len(cells)))
        share = bool(rng.random() < 0.3)  # sometimes let the two sets share cells: overlap
        ca = cells[:cut]
        cb = cells[cut:] + (cells[: int(rng.integers(1, 3))] if share else [])
        if not cb:
            cb = [(9, 9)]
        return cells_polygon(ca, unit=12), cells_polygon(cb, unit=12)
    if kind == "vertex_on_edge":
        a = random_star(rng, 50, 50, 30)
        b = random_star(rng, 50, 50, 25)
        ca = np.asarray(a.exterior.coords)[:-1]
        cb = np.asarray(b.exterior.coords)[:-1]
        i = int(rng.integers(len(ca)))
        p, q = ca[i], ca[(i + 1) % len(ca)]
        t = [0.5, 0.25, 0.0][int(rng.integers(3))]  # mid-edge, quarter, or on a vertex
        target = p + t * (q - p)
        if rng.random() < 0.6:
            # B's vertex extreme against the edge's outward normal: B lies beyond the edge's line
            if a.exterior.is_ccw:
                normal = np.array([q[1] - p[1], p[0] - q[0]])
            else:
                normal = np.array([p[1] - q[1], q[0] - p[0]])
            v = cb[int(np.argmin(cb @ normal))]
        else:
            v = cb[int(rng.integers(len(cb)))]
        return a, aff.translate(b, *(target - v))
    if kind == "nested":
        a = _ring_with_hole(rng, 50, 50, 40)
        hole = shapely.Polygon(a.interiors[0])
        c = hole.representative_point()
        b = random_star(rng, round(c.x), round(c.y), float(rng.uniform(3, 25)))
        return a, b
    if kind == "mirror_touch":
        a = random_star(rng, 50, 50, 30)
        xmax = a.bounds[2]
        b = aff.scale(a, -1, 1, origin=(xmax, 0))  # touches a at its rightmost vertices
        b = shapely.Polygon(b.exterior)
        if rng.random() < 0.5:
            b = aff.translate(b, 0, int(rng.integers(-10, 11)))
        return a, b
    if kind == "near_touch":
        a, b = random_pair(rng, "polyomino")
        while a.intersection(b).area > 0:
            a, b = random_pair(rng, "polyomino")
        step = [0.25 * tol, 4.0 * tol, 1e-3 * 12][int(rng.integers(3))]
        d = [(1, 0), (-1, 0), (0, 1), (0, -1)][int(rng.integers(4))]
        return a, aff.translate(b, d[0] * step, d[1] * step)
    if kind == "contained":
        a = random_star(rng, 50, 50, 40, rmin=0.6)
        from shapely.ops import polylabel

        c = polylabel(a, 0.5)
        r = a.exterior.distance(c)
        b = random_star(rng, round(c.x), round(c.y), max(r - 1.0, 1.0))  # inside but for rounding
        return a, b
    raise ValueError(f"unknown pair kind {kind!r}; expected one of {PAIR_KINDS}")


def make_pairs(n: int, seed: int, tol: float):
    """``n`` pairs cycling through ``PAIR_KINDS`` (seeded), and their kinds."""
    rng = np.random.default_rng(seed)
    kinds = [PAIR_KINDS[k % len(PAIR_KINDS)] for k in range(n)]
    return [random_pair(rng, kind, tol) for kind in kinds], kinds


def compare_with_oracle(pairs, depth, tol: float, depth_every: int = 1) -> dict:
    """Judge a float overlap predicate (``depth[k] > tol`` flags pair k) by the oracle.

    Returns counts and offenders: ``missed`` (exact overlap deeper than
    2·tol not flagged), ``false_alarms`` (flagged, no exact overlap at all),
    ``tolerance_cases`` (exact overlap at most 2·tol deep, not flagged: the
    tolerance says touching), ``shallow_depth`` (flagged with a depth
    clearly less than the oracle's; judged on every ``depth_every``-th caught
    pair, the exact area being the slow part).
    """
    flagged = np.asarray(depth) > tol
    out = {"pairs": len(pairs), "overlapping": 0, "caught": 0, "missed": [], "false_alarms": [],
           "tolerance_cases": 0, "shallow_depth": []}
    for k, (pa, pb) in enumerate(pairs):
        exact = overlaps(pa, pb)
        out["overlapping"] += exact
        if exact and flagged[k]:
            out["caught"] += 1
            if out["caught"] % depth_every:
                continue
            d = overlap_depth(pa, pb)
            # a predicate's depth of the deepest piece is at least the oracle's mean over pieces
            if depth[k] < d * (1 - 1e-6) - tol:
                out["shallow_depth"].append((k, float(depth[k]), d))
        elif exact:
            d = overlap_depth(pa, pb)
            if d <= 2 * tol:
                out["tolerance_cases"] += 1
            else:
                out["missed"].append((k, d))
        elif flagged[k]:
            out["false_alarms"].append((k, float(depth[k])))
    return out
