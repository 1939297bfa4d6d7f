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
    """The forbidden pieces of an obstacle set, eroded and indexed for fast tests."""

    def __init__(self, obstacles: ObstacleSet, tol: Tolerance):
        self.obstacles = obstacles
        self.tol = tol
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
        for p in obstacles.placed:
            key = (d, obstacles.part_in_part)
            per = _ERODED.setdefault(p, {})
            if key not in per:
                per[key] = _erode(p.to_shapely() if obstacles.part_in_part else shapely.Polygon(p.outer), d)
            if not per[key].is_empty:
                eroded.append(per[key])
        self.pieces = eroded
        self.tree = shapely.STRtree(eroded) if eroded else None

    def contains(self, part: Shape, angle: float, us: np.ndarray) -> np.ndarray:
        """For each translation ``u`` (rows of ``us``): does the placed part avoid every forbidden piece?"""
        us = np.atleast_2d(np.asarray(us, dtype=float))
        if len(us) == 0:
            return np.zeros(0, dtype=bool)
        polys = self.placed(part, angle, us)
        ok = np.ones(len(us), dtype=bool)
        if self.tree is not None:
            hit, _ = self.tree.query(polys, predicate="intersects")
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
