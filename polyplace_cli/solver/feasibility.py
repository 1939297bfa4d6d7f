"""Feasibility of placements (ALGORITHM.md §1): inside the sheet, outside its holes
and defects and outside every placed part's material.

The forbidden set is kept as separate pieces — the outside of the sheet, each
defect, each placed part's material (its holes stay allowed under
part-in-part) — each eroded by the overlap allowance. A placement is feasible
when the placed part meets none of them: an overlap no deeper than the
allowance counts as touching, the same rule as the free space's
parallelograms.

The pieces are never unioned: GEOS can lose a hole when it buffers a union of
pieces that touch at points (found on albano: a region hole the size of a
placed part vanished and a copy was placed on top of it; kept as the
regression case ``test_touching_placed_parts_keep_their_footprint``). Eroding
one valid polygon at a time is robust, and an STRtree query tests many
placements at once.
"""

from __future__ import annotations

import weakref

import numpy as np
import shapely

from ..geometry import Shape, Tolerance, rotation_matrix
from .types import ObstacleSet

__all__ = ["AllowedRegion", "OVERLAP_ALLOWANCE"]

#: how many position tolerances an overlap may reach and still be touching
OVERLAP_ALLOWANCE = 4.0


#: per placed shape (by identity, while it lives): its eroded material
_ERODED: "weakref.WeakKeyDictionary[Shape, dict]" = weakref.WeakKeyDictionary()


def _erode(g, d: float):
    if not g.is_valid:
        g = shapely.make_valid(g)
    return shapely.buffer(g, -d, join_style="mitre", mitre_limit=10.0)


class AllowedRegion:
    """The forbidden pieces of an obstacle set, eroded and indexed for fast tests.

    The pieces are kept in a few STRtrees of doubling sizes (the logarithmic
    method): ``extended`` adds placed parts to a copy at an amortized cost of
    O(log n) tree entries per part, instead of a new tree over every piece at
    every placement, and a test asks each tree (O(log n) of them).
    """

    def __init__(self, obstacles: ObstacleSet, tol: Tolerance, _levels: tuple | None = None):
        self.obstacles = obstacles
        self.tol = tol
        if _levels is not None:
            self._levels = _levels
            return
        d = OVERLAP_ALLOWANCE * tol.position
        pieces = []
        c = obstacles.container
        if c is not None:
            x0, y0, x1, y1 = c.bounds
            pad = max(x1 - x0, y1 - y0) + 1.0
            frame = shapely.Polygon(
                [(x0 - pad, y0 - pad), (x1 + pad, y0 - pad), (x1 + pad, y1 + pad), (x0 - pad, y1 + pad)],
                [c.outer[::-1]])
            pieces.append(frame)
            pieces.extend(shapely.Polygon(h) for h in c.holes)
        eroded = [e for e in (_erode(g, d) for g in pieces) if not e.is_empty]
        eroded.extend(self._eroded_placed(obstacles.placed))
        self._levels = _push((), eroded)

    def _eroded_placed(self, placed) -> list:
        d = OVERLAP_ALLOWANCE * self.tol.position
        key = (d, self.obstacles.part_in_part)
        out = []
        for p in placed:
            per = _ERODED.setdefault(p, {})
            if key not in per:
                per[key] = _erode(p.to_shapely() if self.obstacles.part_in_part else shapely.Polygon(p.outer), d)
            if not per[key].is_empty:
                out.append(per[key])
        return out

    def extended(self, more: tuple[Shape, ...]) -> "AllowedRegion":
        """This region with the parts ``more`` placed as well (this one is unchanged)."""
        obstacles = ObstacleSet(self.obstacles.container, self.obstacles.placed + tuple(more),
                                self.obstacles.part_in_part)
        return AllowedRegion(obstacles, self.tol, _push(self._levels, self._eroded_placed(more)))

    @property
    def pieces(self) -> list:
        return [g for level, _ in self._levels for g in level]

    def contains(self, part: Shape, angle: float, us: np.ndarray) -> np.ndarray:
        """For each translation ``u`` (rows of ``us``): does the placed part avoid every forbidden piece?"""
        us = np.atleast_2d(np.asarray(us, dtype=float))
        if len(us) == 0:
            return np.zeros(0, dtype=bool)
        polys = self.placed(part, angle, us)
        ok = np.ones(len(us), dtype=bool)
        for _, tree in self._levels:
            hit, _ = tree.query(polys, predicate="intersects")
            ok[hit] = False
        return ok

    @staticmethod
    def placed(part: Shape, angle: float, us: np.ndarray):
        R = rotation_matrix(angle)
        rings = [r @ R.T for r in part.rings]
        shells = shapely.linearrings(rings[0][None, :, :] + us[:, None, :])
        if len(rings) > 1:
            holes = np.stack([shapely.linearrings(h[None, :, :] + us[:, None, :]) for h in rings[1:]], axis=1)
            return shapely.polygons(shells, holes)
        return shapely.polygons(shells)


def _push(levels: tuple, pieces: list) -> tuple:
    """``levels`` (each a (pieces, tree) pair, sizes decreasing) with ``pieces`` added, merging
    the smaller levels into one while the new one is at least as large (a binary counter)."""
    if not pieces:
        return levels
    levels = list(levels)
    new = tuple(pieces)
    while levels and len(levels[-1][0]) <= len(new):
        new = levels.pop()[0] + new
    levels.append((new, shapely.STRtree(new)))
    return tuple(levels)
