"""Feasibility of placements (ALGORITHM.md §1): inside the sheet, outside its holes
and defects and outside every placed part's material.

The allowed region is the container minus the placed parts' material (a
placed part's holes stay allowed under part-in-part). A placement is feasible
when the placed part lies in that region grown by the overlap allowance: an
overlap no deeper than the position tolerance counts as touching, the same
rule as the free space's parallelograms.
"""

from __future__ import annotations

import numpy as np
import shapely

from ..geometry import Shape, Tolerance, rotation_matrix
from .types import ObstacleSet

__all__ = ["AllowedRegion", "OVERLAP_ALLOWANCE"]

#: how many position tolerances an overlap may reach and still be touching
OVERLAP_ALLOWANCE = 4.0


class AllowedRegion:
    """The allowed region of an obstacle set, prepared for fast containment tests."""

    def __init__(self, obstacles: ObstacleSet, tol: Tolerance):
        self.obstacles = obstacles
        self.tol = tol
        if obstacles.container is not None:
            region = obstacles.container.to_shapely()
        else:
            region = None
        placed = [p.to_shapely() if obstacles.part_in_part else p.without_holes().to_shapely()
                  for p in obstacles.placed]
        if region is None:
            if placed:
                lo = np.min([p.bounds[:2] for p in placed], axis=0)
                hi = np.max([p.bounds[2:] for p in placed], axis=0)
                span = float(np.max(hi - lo)) + 1.0
            else:
                lo = hi = np.zeros(2)
                span = 1.0
            region = shapely.box(lo[0] - 1e6 * span, lo[1] - 1e6 * span, hi[0] + 1e6 * span, hi[1] + 1e6 * span)
        if placed:
            region = shapely.difference(region, shapely.union_all(shapely.make_valid(np.array(placed))))
        self.region = region
        self.grown = shapely.buffer(region, OVERLAP_ALLOWANCE * tol.position, join_style="mitre", mitre_limit=10.0)
        shapely.prepare(self.grown)

    def contains(self, part: Shape, angle: float, us: np.ndarray) -> np.ndarray:
        """For each translation ``u`` (rows of ``us``): does the placed part lie in the region?"""
        us = np.atleast_2d(np.asarray(us, dtype=float))
        if len(us) == 0:
            return np.zeros(0, dtype=bool)
        R = rotation_matrix(angle)
        rings = [r @ R.T for r in part.rings]
        shells = shapely.linearrings(rings[0][None, :, :] + us[:, None, :])
        if len(rings) > 1:
            holes = np.stack([shapely.linearrings(h[None, :, :] + us[:, None, :]) for h in rings[1:]], axis=1)
            polys = shapely.polygons(shells, holes)
        else:
            polys = shapely.polygons(shells)
        return shapely.contains(self.grown, polys)
