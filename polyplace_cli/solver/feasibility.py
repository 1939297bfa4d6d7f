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

A test has two stages. The eroded pieces reject fast what reaches deeper
than the allowance (in a compiled kernel, meets.py, once it is ready; in
shapely's trees before, and for parts and pieces of thousands of edges).
What passes and comes within the allowance of a piece is then measured
against the piece itself by the checker's rule (ALGORITHM.md
§7, checking/kernel.py): the overlap, or the part beyond the sheet, is
touching only when no piece of it is thicker (2 area / perimeter) than the
tolerance. Without it, a part whose bottom edge rises 5e-6 over 60 mm was
placed through the sheet's corner, 2.5e-6 thick outside it, and a
100,000-vertex disc 1.75e-6 past the sheet's edge: layouts that `polyplace
check` refused (corpus: mut-hook-3, dxf-100k-vertices). ``exact=False``
skips the second stage where only a rejection is used (a rejection by the
first stage is one by both).
"""

from __future__ import annotations

import functools
import weakref

import numpy as np
import shapely

from ..geometry import Shape, Tolerance, rotation_matrix
from . import compiled
from .meets import MAX_PAIR_WORK, FlatPieces, meets_any
from .types import ObstacleSet

__all__ = ["AllowedRegion", "OVERLAP_ALLOWANCE", "depths"]

#: how many position tolerances an overlap may reach and still be touching
OVERLAP_ALLOWANCE = 4.0

#: placed copies of the part made at once by a test, counted in vertices
_VERTICES_AT_ONCE = 200_000

#: pieces with more edges than this have their distances measured by shapely (AllowedRegion.distances)
_DISTANCE_EDGES = 2000

#: where ``settle`` looks, in tolerances: up, right, both, 1 to 8 of them, nearest first
_SETTLE_STEPS = np.array([(dx, dy) for k in (1, 2, 4, 8) for dx, dy in ((0, k), (k, 0), (k, k))], float)


#: per placed shape (by identity, while it lives): its eroded material
_ERODED: "weakref.WeakKeyDictionary[Shape, dict]" = weakref.WeakKeyDictionary()

#: per part (by identity, while it lives) and angle: its arrays for the compiled first stage
_PART_ARRAYS: "weakref.WeakKeyDictionary[Shape, dict]" = weakref.WeakKeyDictionary()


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
        pairs = [(e, g) for e, g in ((_erode(g, d), g) for g in pieces) if not e.is_empty]
        pairs.extend(self._eroded_placed(obstacles.placed))
        self._levels = _push((), pairs)

    def _eroded_placed(self, placed) -> list:
        d = OVERLAP_ALLOWANCE * self.tol.position
        key = (d, self.obstacles.part_in_part)
        out = []
        for p in placed:
            per = _ERODED.setdefault(p, {})
            if key not in per:
                raw = p.to_shapely() if self.obstacles.part_in_part else shapely.Polygon(p.outer)
                per[key] = (_erode(raw, d), raw)
            if not per[key][0].is_empty:
                out.append(per[key])
        return out

    def extended(self, more: tuple[Shape, ...]) -> "AllowedRegion":
        """This region with the parts ``more`` placed as well (this one is unchanged)."""
        obstacles = ObstacleSet(self.obstacles.container, self.obstacles.placed + tuple(more),
                                self.obstacles.part_in_part)
        return AllowedRegion(obstacles, self.tol, _push(self._levels, self._eroded_placed(more)))

    @property
    def pieces(self) -> list:
        return [e for level, *_ in self._levels for e, _ in level]

    def distances(self, x: np.ndarray, y: np.ndarray, cap=None, stop=None) -> np.ndarray:
        """Per point ``(x[i], y[i])``: its distance to the nearest eroded piece (0 inside one).

        GEOS's distances (shapely's nearest-neighbour query) or, once the kernels are ready, the
        same doubles from a loop over the pieces' edges (meets.py): GEOS's formula operation for
        operation, a point too near an edge for the even-odd rule to tell left to shapely. 5 µs a
        point through the tree, a tenth of it compiled: on a hide of baldacci1 the disc cuts of a
        rotating question asked 650,000 points (3.5 s of its 15 s).

        For callers that only compare the distances with bounds (the disc cuts): ``cap`` (per
        point, or one value) gives ``min(distance, cap)``, the pieces farther than it not walked;
        ``stop`` lets a point's answer be any value under ``stop`` once one is found."""
        x = compiled.floats(np.ravel(x))
        y = compiled.floats(np.ravel(y))
        cap = np.full(len(x), np.inf) if cap is None else np.broadcast_to(np.asarray(cap, dtype=float), x.shape)
        # the kernel walks every edge of each piece near a point (the sheet's frame is near them
        # all), shapely's tree only a few: pieces of thousands of edges are left to shapely
        if compiled.ready(2e-5 + 5e-6 * len(x)) and all(f().max_edges <= _DISTANCE_EDGES for *_, f in self._levels):
            d = compiled.floats(np.array(cap, dtype=float))
            low = np.zeros(len(x)) if stop is None else compiled.floats(
                np.broadcast_to(np.asarray(stop, dtype=float), x.shape))
            unsure = np.zeros(len(x), dtype=bool)
            asked = 0
            for _, _, _, flat_of in self._levels:
                fp = flat_of()
                asked += compiled.kernels().distances(x, y, fp.box, fp.seg, fp.estart, fp.eend, d, unsure, low)
            if asked:  # within rounding of an edge, inside or not is shapely's to say
                rows = np.flatnonzero(unsure & (d > 0) & ~(d < low))
                d[rows] = np.minimum(self._distances_shapely(x[rows], y[rows]), cap[rows])
            return d
        return np.minimum(self._distances_shapely(x, y), cap)

    def _distances_shapely(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        pts = shapely.points(x, y)
        d = np.full(len(pts), np.inf)
        for _, tree, _, _ in self._levels:
            (qi, _), dist = tree.query_nearest(pts, return_distance=True, all_matches=False)
            np.minimum.at(d, qi, dist)
        return d

    def contains(self, part: Shape, angle: float, us: np.ndarray, exact: bool = True) -> np.ndarray:
        """For each translation ``u`` (rows of ``us``): does the placed part avoid every forbidden
        piece (touching it at most, by the checker's rule)?"""
        us = np.atleast_2d(np.asarray(us, dtype=float))
        if len(us) == 0:
            return np.zeros(0, dtype=bool)
        step = max(1, _VERTICES_AT_ONCE // max(1, sum(len(r) for r in part.rings)))
        if len(us) > step:  # the placed copies' vertices bound the memory of one call
            return np.concatenate([self.contains(part, angle, us[i:i + step], exact)
                                   for i in range(0, len(us), step)])
        ok = np.ones(len(us), dtype=bool)
        pv, pnext, pbox = _part_arrays(part, angle)
        fast = compiled.ready(3e-4 + 1e-5 * len(us))  # shapely's cost, measured
        polys = None

        def placed_at(rows):  # for the rows the kernel leaves to shapely
            return self.placed(part, angle, us[rows]) if polys is None else polys[rows]

        for _, tree, _, flat_of in self._levels:
            flat = flat_of() if fast else None
            if flat is not None and len(pv) * flat.max_edges <= MAX_PAIR_WORK:
                meets_any(pv, pnext, pbox, us, flat, ok, placed_at, tree)
            else:  # many edges a pair: shapely's prepared polygons index them
                if polys is None:
                    polys = self.placed(part, angle, us)
                hit, _ = tree.query(polys, predicate="intersects")
                ok[hit] = False
        if exact and ok.any():
            idx = np.flatnonzero(ok)
            near = self.placed(part, angle, us[idx]) if polys is None else polys[idx]
            reach = 1.01 * OVERLAP_ALLOWANCE * self.tol.position
            for level, tree, raw, _ in self._levels:
                qi, ti = tree.query(near, predicate="dwithin", distance=reach)
                if len(qi):
                    qi, ti = _boxes_thicker(near, qi, raw, ti, 0.5 * self.tol.position)
                if len(qi):
                    thick = depths(shapely.intersection(near[qi], raw[ti])) > self.tol.position
                    ok[idx[qi[thick]]] = False
        return ok

    def settle(self, part: Shape, angle: float, u) -> tuple[float, float] | None:
        """``u`` if the part is feasible there by the checker's rule, else the nearest of a few
        translations up and right of it by 1 to 8 tolerances that is, else None.

        A vertex where a finely flattened curve meets an edge nearly tangent lies a tolerance or
        two inside the edge (crossings shallower than the tolerance do not block, so that exact
        fits are found): the free space is there a hair farther. Settling moves the part out by
        as little, as the README says of exact fits (they come out fattened by the tolerance).
        """
        u = np.asarray(u, dtype=float)
        if self.contains(part, angle, u[None, :])[0]:
            return float(u[0]), float(u[1])
        steps = _SETTLE_STEPS * self.tol.position
        ok = self.contains(part, angle, u + steps)
        hit = np.flatnonzero(ok)
        if len(hit) == 0:
            return None
        v = u + steps[hit[0]]
        return float(v[0]), float(v[1])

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
    """``levels`` (each (pieces, tree of the eroded, the uneroded as an array), sizes decreasing)
    with ``pieces`` ((eroded, uneroded) pairs) added, merging the smaller levels into one while
    the new one is at least as large (a binary counter)."""
    if not pieces:
        return levels
    levels = list(levels)
    new = tuple(pieces)
    while levels and len(levels[-1][0]) <= len(new):
        new = levels.pop()[0] + new
    raw = np.empty(len(new), dtype=object)
    raw[:] = [g for _, g in new]
    eroded = [e for e, _ in new]
    # the kernel's arrays made on first use: a run that never starts the kernels never makes them
    flat_of = functools.lru_cache(maxsize=1)(lambda: FlatPieces(eroded))
    levels.append((new, shapely.STRtree(eroded), raw, flat_of))
    return tuple(levels)


def _part_arrays(part: Shape, angle: float):
    """The part's vertices at ``angle`` (as ``placed`` makes them), each one's next in its ring, and
    their box, for the compiled test (memoized per part and angle while the part lives)."""
    per = _PART_ARRAYS.setdefault(part, {})
    got = per.get(angle)
    if got is None:
        R = rotation_matrix(angle)
        rings = [r @ R.T for r in part.rings]
        pv = np.ascontiguousarray(np.concatenate(rings))
        starts = np.cumsum([0] + [len(r) for r in rings])
        nxt = np.arange(1, len(pv) + 1)
        nxt[starts[1:] - 1] = starts[:-1]
        got = per[angle] = (pv, nxt.astype(np.int64), np.concatenate([pv.min(axis=0), pv.max(axis=0)]))
    return got


def _boxes_thicker(a, ai: np.ndarray, b, bi: np.ndarray, w: float) -> tuple[np.ndarray, np.ndarray]:
    """The pairs ``(a[ai[k]], b[bi[k]])`` whose boxes overlap by more than ``w`` in x and in y: the
    others' overlap lies in a strip at most ``w`` wide, and a piece of it h long has area at most
    ``w h`` and perimeter at least ``2 h``, so its depth (2 area / perimeter) is at most ``w``."""
    ba, bb = shapely.bounds(a[ai]), shapely.bounds(b[bi])
    keep = ((np.minimum(ba[:, 2], bb[:, 2]) - np.maximum(ba[:, 0], bb[:, 0]) > w)
            & (np.minimum(ba[:, 3], bb[:, 3]) - np.maximum(ba[:, 1], bb[:, 1]) > w))
    return ai[keep], bi[keep]


def depths(geoms) -> np.ndarray:
    """Per geometry: the largest ``2 area / perimeter`` of its polygon pieces (0 for none), the
    checker's measure of an overlap's thickness."""
    geoms = np.asarray(geoms, dtype=object)
    out = np.zeros(len(geoms))
    parts, idx = shapely.get_parts(geoms, return_index=True)
    keep = shapely.get_type_id(parts) == 3
    parts, idx = parts[keep], idx[keep]
    if len(parts):
        per = shapely.length(parts)
        d = np.where(per > 0, 2.0 * shapely.area(parts) / np.where(per > 0, per, 1.0), 0.0)
        np.maximum.at(out, idx, d)
    return out
