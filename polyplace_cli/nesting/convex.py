"""Convex pieces of a polygon, and the penetration of two translated pieces.

The separator (separate.py) needs a measure of how much two parts overlap
that is zero exactly when they do not (touching allowed), grows with the
overlap, and costs little enough to be asked for hundreds of candidate
positions per move. The measure here: cut each part into convex pieces (a
constrained Delaunay triangulation, holes respected, merged greedily while
the union stays convex: Hertel and Mehlhorn), and sum over pairs of pieces
their penetration depth along the separating-axis candidates (SAT): for
convex ``A`` and ``B``, the least overlap of their projections over the edge
normals of both, positive exactly when their interiors meet.

For a pair of oriented shapes everything but the translation is fixed, so a
``PairTable`` keeps, per axis, the normal and the two projection gaps at zero
translation; the overlap at translation ``d`` (of the first shape relative to
the second) is then ``min(c1 + n.d, c2 - n.d)``, numpy over all candidates at
once.
"""

from __future__ import annotations

import numpy as np
import shapely

__all__ = ["convex_pieces", "PairTable"]


def _ccw(ring: np.ndarray) -> np.ndarray:
    x, y = ring[:, 0], ring[:, 1]
    a = float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y))
    return ring if a > 0 else ring[::-1]


def _is_convex(ring: np.ndarray, eps: float) -> bool:
    d1 = np.roll(ring, -1, axis=0) - ring
    d2 = np.roll(d1, -1, axis=0)
    cross = d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0]
    return bool((cross >= -eps).all())


def _clean(ring: np.ndarray, eps: float) -> np.ndarray:
    """The ring without repeated and collinear vertices."""
    keep = []
    n = len(ring)
    for k in range(n):
        p, q, r = ring[k - 1], ring[k], ring[(k + 1) % n]
        d1, d2 = q - p, r - q
        if np.hypot(*d1) <= eps:
            continue
        if abs(d1[0] * d2[1] - d1[1] * d2[0]) <= eps * (np.hypot(*d1) + np.hypot(*d2)) and np.dot(d1, d2) > 0:
            continue
        keep.append(q)
    return np.array(keep)


def convex_pieces(poly, eps: float = 1e-9) -> list[np.ndarray]:
    """Convex pieces (counter-clockwise rings, not closed) whose union is ``poly``."""
    b = poly.bounds
    scale = max(b[2] - b[0], b[3] - b[1], 1e-300)
    e = eps * scale
    if not poly.interiors:
        ring = _clean(_ccw(np.asarray(poly.exterior.coords)[:-1]), e)
        if _is_convex(ring, e * scale):
            return [ring]
    tris = [_ccw(np.asarray(t.exterior.coords)[:-1]) for t in shapely.constrained_delaunay_triangles(poly).geoms
            if t.area > 0]
    pieces = [shapely.Polygon(t) for t in tris]
    merged = True
    while merged:  # merge two pieces sharing an edge while their union is convex
        merged = False
        for a in range(len(pieces)):
            for c in range(a + 1, len(pieces)):
                pa, pc = pieces[a], pieces[c]
                shared = pa.boundary.intersection(pc.boundary)
                if shared.length <= e:
                    continue
                u = shapely.union(pa, pc)
                if u.geom_type == "Polygon" and abs(u.convex_hull.area - u.area) <= e * scale * 1e-3 + 1e-12 * u.area:
                    pieces[a] = u
                    pieces.pop(c)
                    merged = True
                    break
            if merged:
                break
    return [_clean(_ccw(np.asarray(shapely.normalize(p).exterior.coords)[:-1]), e) for p in pieces]


def _normals(ring: np.ndarray) -> np.ndarray:
    d = np.roll(ring, -1, axis=0) - ring
    n = np.column_stack([d[:, 1], -d[:, 0]])  # outward for a counter-clockwise ring
    return n / np.hypot(n[:, 0], n[:, 1])[:, None]


class PairTable:
    """The penetration of shape ``P`` translated by ``d`` into shape ``Q``, for many ``d`` at once."""

    def __init__(self, p_pieces: list[np.ndarray], q_pieces: list[np.ndarray]):
        normals, c1, c2, starts = [], [], [], []
        k = 0
        for a in p_pieces:
            for b in q_pieces:
                n = np.vstack([_normals(a), _normals(b)])
                pa, pb = a @ n.T, b @ n.T  # projections, (vertices, axes)
                normals.append(n)
                c1.append(pa.max(axis=0) - pb.min(axis=0))
                c2.append(pb.max(axis=0) - pa.min(axis=0))
                starts.append(k)
                k += len(n)
        self.normals = np.vstack(normals).T.copy()  # (2, axes)
        self.c1 = np.concatenate(c1)
        self.c2 = np.concatenate(c2)
        self.starts = np.array(starts)

    def depth(self, d: np.ndarray, zero: float = 0.0) -> np.ndarray:
        """(k,) summed penetration depths for translations ``d`` (k, 2) of ``P`` relative to ``Q``.

        A piece pair's depth up to ``zero`` counts as none: shapes that touch
        along an edge that is not axis-parallel meet at a rounding error's depth.
        """
        s = d @ self.normals
        ov = np.minimum(self.c1 + s, self.c2 - s)
        per = np.minimum.reduceat(ov, self.starts, axis=1)
        return np.where(per > zero, per, 0.0).sum(axis=1)
