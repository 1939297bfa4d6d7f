"""Shapes that are one shape moved: they share the solver's caches.

Drawings repeat parts: a DXF with twenty washers drawn side by side reads
as twenty part types of quantity one, each in its own place in the file's
frame. The incremental solver keeps its states per shape, so each of them
would start from nothing on every sheet. A shape equal to an earlier one up
to a translation ``d`` (vertex for vertex, rings in the same order, within a
thousandth of the position tolerance) is asked as that earlier shape: at
angle ``a`` its reference point is the earlier one's less ``R(a) d``.

A shape turned by a symmetry of its own is one of its translates too: a
part with a symmetry of order k (a star of 5 points, a square, a bolt
circle's flange) occupies the same regions turned by θ and by θ + 2π/k, so
its questions at any angle need only one k-th of the turn
(:func:`rotational_symmetry`); and a part whose mirror image is itself turned
(a part with an axis of symmetry) has no mirrored placements of its own
(:func:`mirror_is_turned`).
"""

from __future__ import annotations

import math

import numpy as np

from ..geometry import Shape, rotation_matrix
from .items import mirrored_shape

__all__ = ["Congruence", "translate_of", "distinct_orientations", "rotational_symmetry", "mirror_is_turned"]


class Congruence:
    """Maps each shape to (representative, d) with ``shape == representative + d``."""

    def __init__(self, position_tol: float):
        self.eps = 1e-3 * position_tol
        # the tolerance is 1e-9 of the layout's size D: cells of 1e-12 D², far wider than the
        # rounding between two copies' areas (about 1e-16 D x perimeter)
        self.area_cell = max(1e6 * position_tol * position_tol, 1e-300)
        self._of: dict = {}  # shape -> (representative, d)
        self._by_signature: dict = {}  # signature -> [(representative, its normalized vertices)]

    def representative(self, shape: Shape) -> tuple[Shape, np.ndarray]:
        got = self._of.get(shape)
        if got is not None:
            return got
        pts = np.vstack(shape.rings)
        lo = pts.min(axis=0)
        rel = pts - lo
        # a coarse key (ring sizes, the area in cells of ``area_cell``), looked up in its cell and
        # both neighbours so that rounding at a cell's edge cannot split two copies; then the
        # exact test, vertex for vertex
        sizes = tuple(len(r) for r in shape.rings)
        cell = int(np.floor(float(shape.area) / self.area_cell))
        got = None
        for c in (cell, cell - 1, cell + 1):
            for rep, rep_rel, rep_lo in self._by_signature.get((sizes, c), ()):
                if np.max(np.abs(rel - rep_rel)) <= self.eps:
                    got = (rep, lo - rep_lo)
                    break
            if got is not None:
                break
        sig = (sizes, cell)
        if got is None:
            got = (shape, np.zeros(2))
            self._by_signature.setdefault(sig, []).append((shape, rel, lo))
        self._of[shape] = got
        return got

    @staticmethod
    def shift(angle: float, d: np.ndarray) -> np.ndarray:
        """What to subtract from the representative's reference point at ``angle``: ``R(angle) d``."""
        return rotation_matrix(angle) @ d


def _ring_match(a: np.ndarray, b: np.ndarray, eps: float) -> bool:
    """Ring ``b`` is ring ``a``, vertex for vertex from some start, within ``eps`` (same frame)."""
    if len(a) != len(b):
        return False
    for k in np.flatnonzero(np.max(np.abs(b - a[0]), axis=1) <= eps):
        if np.max(np.abs(np.roll(b, -int(k), axis=0) - a)) <= eps:
            return True
    return False


#: rings longer than this are compared as drawn, without dropping their straight-through vertices
CORNERS_UP_TO = 5000


def _corners(ring: np.ndarray, eps: float) -> np.ndarray:
    """``ring`` without the vertices that lie on the segment between their kept neighbours.

    A disc's polygon drawn from two arcs has an extra vertex where they join, on
    a straight edge: the region is symmetric, its vertex list is not. A vertex
    is dropped only while every vertex dropped since the last kept one stays
    within ``eps`` of the chord that replaces them, so the region moves by at
    most ``eps``.
    """
    n = len(ring)
    if n > CORNERS_UP_TO or n < 4:
        return ring
    # start at a vertex that is certainly a corner: the lowest-leftmost is a vertex of the hull
    s = int(np.lexsort((ring[:, 1], ring[:, 0]))[0])
    r = np.roll(ring, -s, axis=0)
    # a run of dropped vertices starts with one within eps of the chord between its two
    # neighbours (the loop's first test after a kept vertex); where none is, none is dropped and
    # the loop (a Python step per vertex, most of distinct_orientations' time) is not needed
    prev, nxt = r[:-1], np.roll(r, -1, axis=0)[1:]
    d = nxt - prev
    ln = np.hypot(d[:, 0], d[:, 1])
    mid = r[1:]
    near = (ln > 0) & (np.abs((mid[:, 0] - prev[:, 0]) * d[:, 1] - (mid[:, 1] - prev[:, 1]) * d[:, 0]) <= eps * ln)
    if not near.any():
        return r
    kept = [0]
    run: list[int] = []  # dropped since the last kept vertex
    for i in range(1, n):
        a, c = r[kept[-1]], r[(i + 1) % n]
        d = c - a
        ln = float(np.hypot(*d))
        pts = r[run + [i]]
        if ln > 0 and np.all(np.abs((pts[:, 0] - a[0]) * d[1] - (pts[:, 1] - a[1]) * d[0]) <= eps * ln):
            # on the chord's line; and between its ends, so the vertex is not a spike's tip
            t = ((pts - a) @ d) / (ln * ln)
            if np.all((t > 0) & (t < 1)):
                run.append(i)
                continue
        kept.append(i)
        run = []
    return r[kept] if len(kept) >= 3 else ring


def translate_of(a: Shape, b: Shape, eps: float) -> bool:
    """``b`` is ``a`` moved: the same rings, each from any start vertex, holes in any order.

    A symmetric part turned by its symmetry (a rectangle by 180 degrees, a square
    or a disc's polygon by 90) is its own translate; the placements of one are
    those of the other, occupying the same region. Vertices on a straight edge
    are not compared (``_corners``): the region is what must match.
    """
    return _may_be_translate(a, b, eps) and _same_outline(a, _outline(a, eps), b, _outline(b, eps), eps)


def _outline(shape: Shape, eps: float) -> tuple[np.ndarray, ...]:
    """The shape's rings without their straight-through vertices (``_corners``), outer first."""
    return tuple(_corners(r, eps) for r in shape.rings)


def _may_be_translate(a: Shape, b: Shape, eps: float) -> bool:
    """As many rings, and boxes of the same size within the few ``eps`` that the outlines' dropped
    vertices and the match allow: a part turned by 90 degrees that is not square fails here,
    before its outline is made (a Python loop over its vertices: 9 % of mao's constructive pass)."""
    if len(a.rings) != len(b.rings):
        return False
    ba, bb = a.bounds, b.bounds
    return max(abs((ba[2] - ba[0]) - (bb[2] - bb[0])), abs((ba[3] - ba[1]) - (bb[3] - bb[1]))) <= 8 * eps


def _same_outline(a: Shape, ca, b: Shape, cb, eps: float) -> bool:
    """Do the outlines ``ca`` of ``a`` and ``cb`` of ``b`` match, each from its shape's least corner?"""
    lo_a, lo_b = a.outer.min(axis=0), b.outer.min(axis=0)
    if not _ring_match(ca[0] - lo_a, cb[0] - lo_b, eps):
        return False
    free = [g - lo_b for g in cb[1:]]
    for h in ca[1:]:
        hit = next((i for i, g in enumerate(free) if _ring_match(h - lo_a, g, eps)), None)
        if hit is None:
            return False
        free.pop(hit)
    return True


def distinct_orientations(oriented, orientations: list, eps: float) -> list:
    """``orientations`` without those whose shape (``oriented(o)``) is an earlier one's translate.

    The placer keeps the earlier of two equal candidates, so asking the later
    one only repeats a query whose answer cannot win. Each shape's outline is
    made once, and only when a box comparison leaves the question open.
    """
    shapes = [oriented(o) for o in orientations]
    outlines: dict = {}

    def outline(i: int):
        if i not in outlines:
            outlines[i] = _outline(shapes[i], eps)
        return outlines[i]

    kept: list[int] = []
    for n, s in enumerate(shapes):
        if not any(_may_be_translate(shapes[k], s, eps) and _same_outline(shapes[k], outline(k), s, outline(n), eps)
                   for k in kept):
            kept.append(n)
    return [orientations[k] for k in kept]


def rotational_symmetry(shape: Shape, eps: float) -> int:
    """The order of ``shape``'s rotational symmetry: the largest ``k`` for which the shape turned by
    ``2π/k`` is a translate of itself (:func:`translate_of`, within ``eps``), 1 if there is none.

    The turn is about the shape's own origin, which leaves its symmetry centre elsewhere: the turned
    shape is the same region moved, which is what the placements need (a part's placements turned by
    θ + 2π/k are its placements turned by θ, moved). The turn maps the outline's corners onto each
    other with none fixed (the centre is no corner of a simple outline), so ``k`` divides their
    number, and the orders that hold are the divisors of the largest: tried from the largest down.
    A symmetry holds within ``eps``: the best placement over a k-th of the turn is the best over the
    whole turn to that much (and, computed for the part as it is, feasible whatever).
    """
    outline = _outline(shape, eps)
    n = len(outline[0])
    for k in sorted((k for k in range(2, n + 1) if n % k == 0), reverse=True):
        if _turned_is_translate(shape, outline, shape, outline, 2 * math.pi / k, eps):
            return k
    return 1


def mirror_is_turned(shape: Shape, eps: float) -> bool:
    """Is ``shape``'s mirror image (x -> -x) the shape turned by some angle and moved, within ``eps``?

    True for a part with an axis of symmetry (a rectangle, a star, a flange): its mirrored
    placements at any angle are its placements, and a mirrored question at any angle only repeats
    the other. The turn, if there is one, takes the mirror image's longest outline edge onto an
    outline edge of the same length: each such edge gives one angle to try.
    """
    mirrored = mirrored_shape(shape)
    outline, moutline = _outline(shape, eps), _outline(mirrored, eps)
    cs, cm = outline[0], moutline[0]
    if len(cs) != len(cm) or len(cs) < 3:
        return False
    es, em = np.roll(cs, -1, axis=0) - cs, np.roll(cm, -1, axis=0) - cm
    ls, lm = np.hypot(es[:, 0], es[:, 1]), np.hypot(em[:, 0], em[:, 1])
    j = int(np.argmax(lm))
    b = math.atan2(float(em[j, 1]), float(em[j, 0]))
    for i in np.flatnonzero(np.abs(ls - lm[j]) <= 4 * eps):
        phi = b - math.atan2(float(es[i, 1]), float(es[i, 0]))
        if _turned_is_translate(shape, outline, mirrored, moutline, -phi, eps):
            return True
    return False


def _turned_is_translate(shape: Shape, outline, other: Shape, other_outline, angle: float, eps: float) -> bool:
    """Is ``other`` turned by ``angle`` a translate of ``shape`` (:func:`translate_of`), given both
    outlines? The turned outline is ``other_outline`` turned, not made again from the turned rings (a
    Python loop per vertex where vertices lie on straight edges, for every angle tried)."""
    turned = other.placed(angle)
    R = rotation_matrix(angle)
    return _may_be_translate(shape, turned, eps) and _same_outline(shape, outline, turned,
                                                                   tuple(r @ R.T for r in other_outline), eps)
