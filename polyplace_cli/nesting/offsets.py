"""Conservative offsets for spacing and margin.

A polygonal offset can only approximate the true (round) offset. shapely's
``buffer`` with round joins puts the vertices of each join arc *on* the
circle of the requested radius, so its chords cut inside the true offset and
a gap measured afterwards can come out smaller than asked (the complaint of
USERS.md item 4). We buffer by a larger radius so that the chord midpoints
lie on the circle of radius ``d``: the whole polygonal join then lies outside
the true offset and the true gap is never below the request.

GEOS divides a join of turning angle φ into ``round(φ / step)`` equal chords,
``step = π / (2 QUAD_SEGS)``, so one chord can span up to ``1.5 step`` (a
join of 1.49 steps drawn as one chord; found on a triangle's apex, the
regression case in the tests). The radius is therefore
``d / cos(1.5 step / 2)``; straight edges move by that radius, 2 % more than
asked with ``QUAD_SEGS = 6``.

Shrinking (a sheet by its margin) is a negative buffer by the same radius:
the removed band is a union of discs of that radius around the boundary,
each polygonal disc containing the true disc, so what is left lies inside the
true inward offset. The shrink of a sheet can fall apart into several pieces
(a narrow waist); every piece is kept.
"""

from __future__ import annotations

import math

from ..geometry import Shape

__all__ = ["QUAD_SEGS", "conservative_radius", "grow", "shrink"]

#: segments per quarter circle of a round join (vertex count versus overshoot)
QUAD_SEGS = 6


def conservative_radius(d: float) -> float:
    """The buffer radius whose polygonal joins lie outside the true offset by ``d``."""
    return float(d) / math.cos(1.5 * math.pi / (4 * QUAD_SEGS))


def _pieces(geom) -> list[Shape]:
    import shapely

    out = []
    for g in getattr(geom, "geoms", [geom]):
        if isinstance(g, shapely.Polygon) and not g.is_empty and g.area > 0:
            out.append(Shape.from_shapely(shapely.force_2d(g)))
    return out


def grow(shape: Shape, d: float) -> Shape:
    """``shape`` grown by at least ``d`` everywhere (holes shrink; vanishing holes close)."""
    if d <= 0:
        return shape
    poly = shape.to_shapely()
    g = poly.buffer(conservative_radius(d), quad_segs=QUAD_SEGS, join_style="round")
    pieces = _pieces(g)
    # growing a polygon keeps it connected
    return max(pieces, key=lambda s: s.area)


def shrink(shape: Shape, d: float) -> list[Shape]:
    """``shape`` shrunk by at least ``d`` everywhere (holes grow); possibly several pieces, largest first."""
    if d <= 0:
        return [shape]
    poly = shape.to_shapely()
    g = poly.buffer(-conservative_radius(d), quad_segs=QUAD_SEGS, join_style="round")
    return sorted(_pieces(g), key=lambda s: -s.area)
