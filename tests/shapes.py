"""Fixture shapes shared by the solver and nesting tests, and hypothesis strategies."""

from __future__ import annotations

import math

import numpy as np
from hypothesis import strategies as st

from polyplace_cli.geometry import Shape



def edge_lists(part: Shape, angle: float, container: Shape, placed, tol: float = 1e-6):
    """The solver's part edges of ``part`` at ``angle`` and obstacle edges of ``container`` and
    ``placed`` (part-in-part), as the kernels' tests give them to a kernel and to its reference."""
    from polyplace_cli.solver.contacts import obstacle_edges, part_edges
    from polyplace_cli.solver.types import ObstacleSet

    return part_edges(part, angle, tol), obstacle_edges(ObstacleSet(container, tuple(placed), True), tol)

def rect(x0, y0, x1, y1) -> Shape:
    return Shape.rectangle(x0, y0, x1, y1)


def star(n: int, r_in: float, r_out: float, phase: float = 0.0, cx: float = 0.0, cy: float = 0.0) -> Shape:
    pts = []
    for i in range(2 * n):
        r = r_out if i % 2 == 0 else r_in
        a = phase + math.pi * i / n
        pts.append((cx + r * math.cos(a), cy + r * math.sin(a)))
    return Shape(np.array(pts))


def comb(teeth: int, width: float, height: float, depth: float) -> Shape:
    """A comb: a bar along the bottom with ``teeth`` teeth pointing up."""
    w = width / (2 * teeth - 1)
    pts = [(0.0, 0.0), (width, 0.0)]
    x = width
    for t in range(teeth):
        pts += [(x, height), (x - w, height)]
        x -= w
        if t < teeth - 1:
            pts += [(x, height - depth), (x - w, height - depth)]
            x -= w
    return Shape(np.array(pts))


def frame(outer: float, inner: float) -> Shape:
    """A square of side ``outer`` with a centred square hole of side ``inner``."""
    o, i = outer, inner
    d = (o - i) / 2
    return Shape(np.array([(0, 0), (o, 0), (o, o), (0, o)], dtype=float),
                 (np.array([(d, d), (d, d + i), (d + i, d + i), (d + i, d)], dtype=float),))


def l_shape(a: float = 4.0, b: float = 2.0) -> Shape:
    return Shape(np.array([(0, 0), (a, 0), (a, b), (b, b), (b, a), (0, a)], dtype=float))


@st.composite
def star_polygons(draw, max_points: int = 7, scale: float = 3.0) -> Shape:
    """Random star-shaped simple polygons around the origin (non-convex in general)."""
    n = draw(st.integers(3, max_points))
    angles = sorted(draw(st.lists(st.floats(0, 2 * math.pi - 1e-3), min_size=n, max_size=n, unique=True)))
    gaps = np.diff(np.r_[angles, angles[0] + 2 * math.pi])
    if gaps.min() < 0.05 or gaps.max() > math.pi * 0.9:
        angles = list(np.linspace(0, 2 * math.pi, n, endpoint=False))
    radii = draw(st.lists(st.floats(0.3 * scale, scale), min_size=n, max_size=n))
    pts = np.array([(r * math.cos(a), r * math.sin(a)) for r, a in zip(radii, angles)])
    return Shape(np.round(pts, 3))


@st.composite
def integer_polygons(draw, size: int = 6) -> Shape:
    """Small star-shaped polygons with integer vertices (for exact arithmetic)."""
    n = draw(st.integers(3, 6))
    base = np.linspace(0, 2 * math.pi, n, endpoint=False) + draw(st.floats(0, 1))
    radii = draw(st.lists(st.integers(2, size), min_size=n, max_size=n))
    pts = np.array([(round(r * math.cos(a)), round(r * math.sin(a))) for r, a in zip(radii, base)], dtype=float)
    shape = Shape(pts)
    if abs(shape.area) < 1 or len({tuple(p) for p in pts}) < 3:
        return Shape(np.array([(0, 0), (3, 0), (0, 3)], dtype=float))
    import shapely

    if not shape.to_shapely().is_valid:
        return Shape(np.array([(0, 0), (3, 0), (1, 3)], dtype=float))
    return shape


def contact_distance(part: Shape, obstacle_rings, c, theta: float, x: float, y: float) -> float:
    """How far contact ``c`` is from holding with the part at ``(theta, x, y)``: the distance of its
    vertex from its edge (0 when it touches). An oracle shared by the solver tests."""
    import shapely

    from polyplace_cli.geometry import rotation_matrix
    from polyplace_cli.solver import ContactKind

    pr = part.rings[c.part_ring] @ rotation_matrix(theta).T + np.array([x, y])
    orr = obstacle_rings[c.obstacle_ring]
    if c.kind is ContactKind.VERTEX_EDGE:
        p = pr[c.part_index]
        a, b = orr[c.obstacle_index], orr[(c.obstacle_index + 1) % len(orr)]
    else:
        p = orr[c.obstacle_index]
        a, b = pr[c.part_index], pr[(c.part_index + 1) % len(pr)]
    return shapely.LineString([a, b]).distance(shapely.Point(p))
