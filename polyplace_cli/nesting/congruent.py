"""Shapes that are one shape moved: they share the solver's caches.

Drawings repeat parts: a DXF with twenty washers drawn side by side reads
as twenty part types of quantity one, each in its own place in the file's
frame. The incremental solver keeps its states per shape, so each of them
would start from nothing on every sheet. A shape equal to an earlier one up
to a translation ``d`` (vertex for vertex, rings in the same order, within a
thousandth of the position tolerance) is asked as that earlier shape: at
angle ``a`` its reference point is the earlier one's less ``R(a) d``.
"""

from __future__ import annotations

import numpy as np

from ..geometry import Shape, rotation_matrix

__all__ = ["Congruence"]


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
