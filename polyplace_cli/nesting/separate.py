"""Overlap minimization: move parts inside a box until none overlaps another.

The compaction the bottom-left repair cannot do. A layout of a strip at
length ``L`` is squeezed to a shorter length (the parts past it pushed in),
which makes parts overlap; the separator then moves one overlapping part at
a time to the position and orientation where it overlaps least, weighing
each pair's overlap by a penalty that grows while the pair stays in
collision (guided local search, as in sparrow's separator and Egeblad et
al.'s 2DNest). When no part overlaps any more, the squeezed layout is a
shorter one.

The overlap of two parts is the summed penetration depth of their convex
pieces (convex.py): zero exactly when they do not overlap, touching allowed,
and cheap enough in numpy for hundreds of candidate positions per move.
Nothing here is trusted: the caller verifies every part of a separated
layout with the nesting's own overlap rule before it takes it. The
separator knows nothing of the search; it sees shapes, a box, a random
generator and a ``tick`` it calls before every move (the budget's count).
"""

from __future__ import annotations

import random
from dataclasses import dataclass
from typing import Callable

import numpy as np

from .convex import PairTable, convex_pieces

__all__ = ["Piece", "Separator"]

#: candidates drawn per move: uniform over the box at each orientation, and near the current position
GLOBAL_SAMPLES = 12
LOCAL_SAMPLES = 16
#: iterations of a strike without a better total overlap before it ends; strikes before giving up
PATIENCE = 12
STRIKES = 3
#: guided local search: a colliding pair's weight grows by this factor (more for deeper overlaps)
WEIGHT_GROWTH = 1.3
WEIGHT_DECAY = 0.95
#: rounds of the pattern search that ends a move
DESCENT_ROUNDS = 3
_DIRS = np.array([(1, 0), (-1, 0), (0, 1), (0, -1), (1, 1), (1, -1), (-1, 1), (-1, -1)], dtype=float)
_PATTERN = np.vstack([_DIRS * h for h in (0.05, 0.02, 0.008, 0.003, 0.001)])  # times the part's size


@dataclass(frozen=True, eq=False)
class Piece:
    """One part at each allowed orientation (reference point at the origin): its box and convex pieces."""

    bounds: np.ndarray  # (orientations, 4) of the shape
    gbounds: np.ndarray  # (orientations, 4) of the grown shape
    convex: tuple  # per orientation, the shape's convex pieces
    gconvex: tuple  # per orientation, the grown shape's (what the other parts keep clear of)

    @classmethod
    def of(cls, shapes, grown) -> "Piece":
        """From shapely polygons, one per orientation, and the same grown by the spacing."""
        conv = tuple(convex_pieces(s) for s in shapes)
        gconv = conv if grown is shapes else tuple(convex_pieces(g) for g in grown)
        return cls(np.array([s.bounds for s in shapes], dtype=float),
                   np.array([g.bounds for g in grown], dtype=float), conv, gconv)


class Separator:
    """Parts ``pieces`` at orientation indices ``orient`` and translations ``pos`` in ``box``.

    ``zero``: a penetration up to this depth is touching (rounding), not overlap.
    """

    def __init__(self, pieces: list[Piece], box: tuple[float, float, float, float],
                 rng: random.Random, tick: Callable[[], None], zero: float, tables: dict | None = None):
        self.pieces = pieces
        self.box = box
        self.rng = rng
        self.nrng = np.random.default_rng(rng.getrandbits(64))
        self.tick = tick
        self.zero = zero  # a penetration this deep counts as touching (a fraction of the tolerance)
        self.tables = {} if tables is None else tables  # (piece, o, piece, o) -> PairTable, kept by the caller
        n = len(pieces)
        self.size = np.array([max(b[0, 2] - b[0, 0], b[0, 3] - b[0, 1]) for b in (p.bounds for p in pieces)])
        self.weights = np.ones((n, n))
        self.orient = np.zeros(n, dtype=int)
        self.pos = np.zeros((n, 2))
        self.overlap = np.zeros((n, n))
        self._boxes = np.zeros((n, 4))  # each part's grown box where it is

    # -- state ----------------------------------------------------------------
    def load(self, orient, pos) -> None:
        """Put the parts at orientation indices ``orient`` and translations ``pos``."""
        self.orient = np.array(orient, dtype=int)
        self.pos = np.array(pos, dtype=float)
        for i in range(len(self.pieces)):
            self._put(i)
        n = len(self.pieces)
        self.overlap = np.zeros((n, n))
        for i in range(n):
            self.overlap[i] = self._against(i, self.orient[i], self.pos[i:i + 1], raw=True)[0]
        self.overlap = np.maximum(self.overlap, self.overlap.T)

    def _put(self, i: int) -> None:
        o, (x, y) = self.orient[i], self.pos[i]
        self._boxes[i] = self.pieces[i].gbounds[o] + (x, y, x, y)

    def _table(self, i: int, o: int, j: int) -> PairTable:
        key = (self.pieces[i], o, self.pieces[j], int(self.orient[j]))
        t = self.tables.get(key)
        if t is None:
            t = self.tables[key] = PairTable(self.pieces[i].convex[o], self.pieces[j].gconvex[key[3]])
        return t

    def limits(self, i: int, o: int, x_limit: float) -> tuple[float, float, float, float]:
        """The translations keeping part ``i`` at orientation ``o`` inside the box cut at ``x_limit``."""
        b = self.pieces[i].bounds[o]
        x0, y0, _x1, y1 = self.box
        return (x0 - b[0], y0 - b[1], x_limit - b[2], y1 - b[3])

    def colliding(self) -> list[int]:
        """The parts that overlap another."""
        return [int(i) for i in np.flatnonzero(self.overlap.sum(axis=1) > 0)]

    def total(self) -> float:
        """The summed penetration of every overlapping pair (unweighted)."""
        return float(self.overlap.sum()) / 2

    # -- evaluation -----------------------------------------------------------
    def _against(self, i: int, o: int, cand: np.ndarray, raw: bool = False) -> np.ndarray:
        """Part ``i`` at ``o`` translated by each row of ``cand``: its overlap with every other part.

        Returns (k, n) penetrations (``raw``) or, by default, the (k,) weighted sums.
        """
        k, n = len(cand), len(self.pieces)
        b = self.pieces[i].bounds[o]
        cb = np.column_stack([cand[:, 0] + b[0], cand[:, 1] + b[1], cand[:, 0] + b[2], cand[:, 1] + b[3]])
        B = self._boxes
        meet = ((cb[:, None, 0] < B[None, :, 2]) & (B[None, :, 0] < cb[:, None, 2])
                & (cb[:, None, 1] < B[None, :, 3]) & (B[None, :, 1] < cb[:, None, 3]))
        meet[:, i] = False
        pen = np.zeros((k, n))
        js = np.flatnonzero(meet.any(axis=0))
        if len(js):
            # every neighbour's table at once: its axes' gaps moved by where it is
            tabs = [self._table(i, o, int(j)) for j in js]
            N = np.hstack([t.normals for t in tabs])
            shift = np.concatenate([self.pos[j] @ t.normals for j, t in zip(js, tabs)])
            c1 = np.concatenate([t.c1 for t in tabs]) - shift
            c2 = np.concatenate([t.c2 for t in tabs]) + shift
            axes = np.cumsum([0] + [len(t.c1) for t in tabs[:-1]])
            starts = np.concatenate([t.starts + a for t, a in zip(tabs, axes)])
            owner = np.cumsum([0] + [len(t.starts) for t in tabs[:-1]])
            sv = cand @ N
            per = np.minimum.reduceat(np.minimum(c1 + sv, c2 - sv), starts, axis=1)
            per = np.where(per > self.zero, per, 0.0)
            pen[:, js] = np.add.reduceat(per, owner, axis=1) * meet[:, js]
        if raw:
            return pen
        return pen @ self.weights[i]

    # -- one move ---------------------------------------------------------------
    def _set(self, i: int, o: int, p) -> None:
        self.orient[i], self.pos[i] = o, p
        self._put(i)
        row = self._against(i, o, np.asarray(p, dtype=float)[None], raw=True)[0]
        self.overlap[i, :] = row
        self.overlap[:, i] = row

    def move(self, i: int, x_limit: float) -> None:
        """Put part ``i`` where (and at the orientation) it overlaps the others least."""
        self.tick()
        piece, size = self.pieces[i], float(self.size[i])
        o0 = int(self.orient[i])
        best_o, best_p, best_v = o0, self.pos[i].copy(), np.inf
        for o in range(len(piece.convex)):
            lo_x, lo_y, hi_x, hi_y = self.limits(i, o, x_limit)
            if hi_x < lo_x or hi_y < lo_y:
                continue
            g = self.nrng.uniform((lo_x, lo_y), (hi_x, hi_y), size=(GLOBAL_SAMPLES, 2))
            m = LOCAL_SAMPLES if o == o0 else LOCAL_SAMPLES // 4
            scale = size * self.nrng.choice((0.02, 0.1, 0.3), size=(m, 1))
            loc = self.pos[i] + self.nrng.normal(size=(m, 2)) * scale
            cand = np.clip(np.vstack([self.pos[i][None], g, loc]), (lo_x, lo_y), (hi_x, hi_y))
            if o == o0:
                cand[0] = self.pos[i]  # staying put is a candidate
            v = self._against(i, o, cand)
            k = int(np.argmin(v))
            if v[k] < best_v:
                best_o, best_p, best_v = o, cand[k].copy(), float(v[k])
        # a pattern search from the best sample: eight directions at five step lengths at once
        lo_x, lo_y, hi_x, hi_y = self.limits(i, best_o, x_limit)
        for _ in range(DESCENT_ROUNDS):
            if best_v <= 0:
                break
            cand = np.clip(best_p + _PATTERN * size, (lo_x, lo_y), (hi_x, hi_y))
            v = self._against(i, best_o, cand)
            k = int(np.argmin(v))
            if not v[k] < best_v:
                break
            best_p, best_v = cand[k].copy(), float(v[k])
        self._set(i, best_o, best_p)

    # -- the separation ----------------------------------------------------------
    def _grow_weights(self) -> None:
        """Pairs still in collision weigh more (the deeper, the more); the others relax towards 1."""
        ov = self.overlap
        hit = ov > 0
        if hit.any():
            rel = ov / max(float(ov.max()), 1e-300)
            self.weights = np.where(hit, self.weights * (WEIGHT_GROWTH + rel),
                                    np.maximum(1.0, self.weights * WEIGHT_DECAY))

    def separate(self, x_limit: float) -> bool:
        """Move parts until none overlaps (True) or the strikes run out (False, best state kept)."""
        self.weights[:] = 1.0
        best_total = self.total()
        best = (self.orient.copy(), self.pos.copy())
        for _strike in range(STRIKES):
            idle = 0
            while idle < PATIENCE:
                coll = self.colliding()
                if not coll:
                    return True
                self.rng.shuffle(coll)
                for i in coll:
                    if self.overlap[i].sum() > 0:
                        self.move(i, x_limit)
                t = self.total()
                if t == 0:
                    return True
                if t < 0.98 * best_total:
                    best_total, best, idle = t, (self.orient.copy(), self.pos.copy()), 0
                else:
                    idle += 1
                self._grow_weights()
            self.load(*best)
        return False
