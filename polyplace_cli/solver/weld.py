"""Welding: points equal up to rounding become one point (ends of adjacent contact regions)."""

from __future__ import annotations

import numpy as np

__all__ = ["weld"]


def weld(points: np.ndarray, cell: float) -> tuple[np.ndarray, np.ndarray]:
    """Snap points closer than about ``cell / 2`` to one representative.

    Points are grouped on four grids offset by half a cell in x and y: two
    points closer than half a cell share a cell of at least one of them. The
    groups are joined (minimum label, to a fixed point) and each point is
    replaced by its group's first point. Returns the points and their labels.
    """
    n = len(points)
    if n == 0:
        return points, np.zeros(0, dtype=np.int64)
    label = np.arange(n)
    q = points / cell
    cells = []  # per grid: the cell of each point (the grids never change: found once)
    for off in ((0, 0), (0.5, 0), (0, 0.5), (0.5, 0.5)):
        g = np.floor(q + off).astype(np.int64)
        g -= g.min(axis=0)
        span = g.max(axis=0) + 1
        if float(span[0]) * float(span[1]) < 2.0 ** 62:  # one integer key per cell, in the same order
            _, inv = np.unique(g[:, 0] * span[1] + g[:, 1], return_inverse=True)
        else:
            _, inv = np.unique(g, axis=0, return_inverse=True)
        inv = inv.ravel()
        cells.append((inv, int(inv.max()) + 1))
    for _ in range(8):
        changed = False
        for inv, n_cells in cells:
            low = np.full(n_cells, n)
            np.minimum.at(low, inv, label)
            new = low[inv]
            if np.any(new != label):
                label = np.minimum(label, new)
                changed = True
        label = label[label]
        if not changed:
            break
    _, compact = np.unique(label, return_inverse=True)
    return points[label], compact.ravel()
