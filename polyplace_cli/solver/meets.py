"""The first stage of the feasibility test, compiled: does a translated part meet a forbidden piece?

``AllowedRegion.contains`` rejects a translation when the placed part meets
(shares a point with) an eroded forbidden piece. Asked through shapely, each
translation is a new polygon, prepared and queried against a tree: about
10 µs a translation, a quarter to a third of the constructive pass. The same
predicate here is a loop over the pieces whose boxes meet the part's, with
early exits, on flat arrays made once per tree level.

Two closed polygons (holes included) meet exactly when an edge of one meets
an edge of the other, or, with no edges meeting, one lies inside the other:
then a vertex of the part lies in the piece's material, or a vertex of one of
the piece's components lies in the part's (even-odd over all rings, so a
piece inside a hole of the part is outside it). The orientation tests are in
doubles, filtered: a sign is taken only where the determinant exceeds its
rounding bound (GEOS's own filter), and a translation where one is too near
to tell, and decides the answer, is asked of shapely, whose predicates are
exact. So the answers are GEOS's, and a run gives the same layout whether
the kernels were ready or not (they become ready in a thread, at a moment
that depends on the machine: a replay by evaluation count relies on it).
Unfiltered, a vertex within rounding of an edge got the other answer at 3 %
of such translations (test_near_touching_agrees_with_shapely). A rejection
here is final; an acceptance still goes through the second stage (the
checker's rule, through shapely) where it is used, and every placement
through the checker.

The same flat arrays give the distances of points to the pieces
(``AllowedRegion.distances``, which the rotating solver's disc cuts branch
on): GEOS's point-to-segment formula, the same operations in the same order,
so the same doubles, and 0 in a piece's material by the same filtered even-odd
rule, a point too near an edge to tell left to shapely.
"""

from __future__ import annotations

import numpy as np
import shapely

from . import compiled

__all__ = ["FlatPieces", "meets_any", "MAX_PAIR_WORK"]

#: part edges x piece edges above which a level is left to shapely (whose trees index edges)
MAX_PAIR_WORK = 1 << 16


def self_test() -> bool:
    """Does the compiled kernel tell a square meeting a square from one apart, and measure a point's
    distance to a piece as GEOS does?"""
    square = np.array([(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)])
    ok = np.ones(3, dtype=bool)
    us = np.array([(0.5, 0.5), (3.0, 3.0), (1.0, 0.0)])
    meets_any(square, np.array([1, 2, 3, 0], dtype=np.int64), np.array([0.0, 0.0, 1.0, 1.0]), us,
              FlatPieces([shapely.box(0.0, 0.0, 1.0, 1.0)]), ok,
              lambda rows: shapely.polygons(square[None, :, :] + us[rows][:, None, :]))
    if ok.tolist() != [False, True, False]:
        return False
    # and the distances: in the material, in a hole, outside, on an edge; GEOS's doubles exactly
    holed = shapely.Polygon([(0, 0), (4, 0), (4, 3), (0, 3)], [[(1, 1), (2.5, 1), (1, 2.2)]])
    x, y = np.array([0.5, 1.3, 5.0, 4.0, -0.3]), np.array([0.5, 1.2, 4.0, 1.0, 1.7])
    fp = FlatPieces([holed])
    d, unsure = np.full(len(x), np.inf), np.zeros(len(x), dtype=bool)
    compiled.kernels().distances(x, y, fp.box, fp.seg, fp.estart, fp.eend, d, unsure, np.zeros(len(x)))
    return not unsure.any() and compiled.same_bits((d, shapely.distance(shapely.points(x, y), holed)))


class FlatPieces:
    """Polygons (or multipolygons) as flat arrays for the kernel, sorted by their least x."""

    def __init__(self, geoms):
        geoms = np.asarray(geoms, dtype=object)
        n = len(geoms)
        box = shapely.bounds(geoms).reshape(n, 4) if n else np.zeros((0, 4))
        order = np.argsort(box[:, 0], kind="stable")
        geoms, box = geoms[order], box[order]
        self.geoms = geoms
        self.box = np.ascontiguousarray(box)
        self.maxw = float((box[:, 2] - box[:, 0]).max()) if n else 0.0
        polys, owner = shapely.get_parts(geoms, return_index=True)
        rings, ring_poly = shapely.get_rings(polys, return_index=True)
        xy, ring_of = shapely.get_coordinates(rings, return_index=True)
        # an edge joins two consecutive coordinates of one ring (rings are closed in shapely)
        same = ring_of[1:] == ring_of[:-1]
        s = np.flatnonzero(same)
        self.seg = np.ascontiguousarray(np.column_stack([xy[s], xy[s + 1]]))
        seg_piece = owner[ring_poly[ring_of[s]]]
        self.estart, self.eend = _ranges(seg_piece, n)
        # one vertex of each component's shell: the first coordinate of its first ring
        first_ring = np.searchsorted(ring_poly, np.arange(len(polys)))
        first_xy = np.searchsorted(ring_of, first_ring)
        self.comp = np.ascontiguousarray(xy[first_xy].reshape(-1, 2))
        self.cstart, self.cend = _ranges(owner, n)
        per_piece = self.eend - self.estart
        self.max_edges = int(per_piece.max()) if n else 0


def _ranges(owner: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray]:
    """[start, end) of each of ``n`` owners in ``owner`` (sorted, as shapely returns it)."""
    k = np.arange(n)
    return (np.searchsorted(owner, k, side="left").astype(np.int64),
            np.searchsorted(owner, k, side="right").astype(np.int64))


def meets_any(pv: np.ndarray, pnext: np.ndarray, pbox: np.ndarray, us: np.ndarray, fp: FlatPieces,
              ok: np.ndarray, placed, tree=None) -> None:
    """Set ``ok[k]`` False where the part (vertices ``pv``, edge i from i to ``pnext[i]``, local
    box ``pbox``) translated by ``us[k]`` meets a piece of ``fp``; rows already False are skipped.

    Where an orientation is too near to tell in doubles, shapely decides: ``placed(rows)``, the
    part's polygons at those rows of ``us`` (AllowedRegion.placed), against ``tree``, an STRtree of
    the pieces ``fp`` was made of (built here when None)."""
    if not len(fp.box):
        return
    unsure = np.zeros(len(us), dtype=bool)
    if compiled.kernels().meets_any(pv, pnext, pbox, us, fp.box, fp.maxw, fp.seg, fp.estart, fp.eend,
                                    fp.comp, fp.cstart, fp.cend, ok, unsure):
        rows = np.flatnonzero(unsure)
        if tree is None:
            tree = shapely.STRtree(fp.geoms)
        hit, _ = tree.query(placed(rows), predicate="intersects")
        ok[rows[hit]] = False
