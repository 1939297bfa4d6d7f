"""Which forbidden parallelograms of one obstacle may block given contact segments (§6).

Every (part edge, obstacle edge) pair that is not parallel has a forbidden
parallelogram, so a part and an obstacle of ``m`` and ``n`` edges have about
``m n`` of them; the contact segments, pruned by the direction test, number
about ``m + n`` per neighbour and meet only a few parallelograms each. Two
ways to find those few:

- ``DenseObstacle``: every parallelogram made up front, in an STRtree of
  their boxes. Best for the parts people nest (tens of edges): nothing is
  recomputed. About 620 bytes per pair, the tree's boxes most of it.
- ``ChunkedObstacle``: for large pairs (a finely flattened spline against
  its own copy: 2,000 x 2,000 edges would be 2.5 GB). The edges are grouped
  in runs of ``CHUNK`` consecutive edges on each side; a run pair's box (the
  obstacle run's box minus the part run's) contains the boxes of its
  ``CHUNK**2`` parallelograms, and only run-pair boxes go into the tree. A
  query expands the run pairs it meets into edge pairs, keeps those whose own
  boxes meet (closed, a tolerance wider), and makes just their
  parallelograms. Same pairs as the dense tree would give, plus a few a
  tolerance away, which block nothing: the free intervals are the same.

Both answer ``candidates(lo, hi)``: (contact, row) pairs and the
parallelograms the rows index, obstacle edges numbered globally.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import shapely

from . import compiled
from .contacts import ContactSegments, ObstacleEdges, PartEdges, contact_segments
from .intervals import Parallelograms, parallelograms

__all__ = ["DenseObstacle", "ChunkedObstacle", "make_obstacle", "make_obstacles", "contacts_in_blocks",
           "concat_parallelograms", "LARGE_PAIRS", "CHUNK"]

#: a part and an obstacle with more edge pairs than this are paired by runs of edges
LARGE_PAIRS = 50_000
#: edges per run of a ChunkedObstacle
CHUNK = 8
#: what a shapely STRtree over boxes holds per box (the box, about 410 B, and its node), measured by RSS
TREE_BYTES_PER_BOX = 480
#: what numpy and Python add to an obstacle's arrays (headers, the dataclass, its finalizer)
OBJECT_BYTES = 2800
#: edge pairs examined at once where all of them are (contacts, parallelograms): bounds the temporaries
BLOCK_PAIRS = 250_000
#: obstacles with more parallelograms than this find them through a tree; the others by brute force,
#: this many (segment, parallelogram) box tests at a time
TREE_FROM = 400
BRUTE_PAIRS = 40_000

_Z = np.zeros(0, dtype=np.int64)


def _boxes(lo: np.ndarray, hi: np.ndarray):
    return shapely.box(lo[:, 0], lo[:, 1], hi[:, 0], hi[:, 1])


def concat_parallelograms(qs: list[Parallelograms]) -> Parallelograms:
    if not qs:
        z2 = np.zeros((0, 2))
        return Parallelograms(_Z, _Z, np.zeros((0, 4, 2)), np.zeros((0, 4)), z2, z2)
    if len(qs) == 1:
        return qs[0]
    return Parallelograms(*(np.concatenate([getattr(q, f) for q in qs]) for f in ("j", "k", "a", "b", "lo", "hi")))


def _edge_arrays(e: ObstacleEdges) -> tuple:
    return (e.start, e.end, e.prev, e.ring, e.index, e.start_index, e.end_index)


def brute_pairs(lo, hi, qlo, qhi) -> tuple[np.ndarray, np.ndarray]:
    """Every (i, q) whose closed boxes [lo_i, hi_i] and [qlo_q, qhi_q] meet, by i then q, every pair
    compared (``BRUTE_PAIRS`` at a time): what the kernel's ``box_pairs`` answers, until it is ready."""
    step = max(1, BRUTE_PAIRS // max(1, len(qlo)))
    cis, pis = [np.zeros(0, dtype=np.int64)], [np.zeros(0, dtype=np.int64)]
    for s in range(0, len(lo), step):
        l, h = lo[s:s + step], hi[s:s + step]
        meet = ((qlo[None, :, 0] <= h[:, None, 0]) & (qhi[None, :, 0] >= l[:, None, 0])
                & (qlo[None, :, 1] <= h[:, None, 1]) & (qhi[None, :, 1] >= l[:, None, 1]))
        ci, pi = np.nonzero(meet)
        cis.append(ci + s)
        pis.append(pi)
    return np.concatenate(cis), np.concatenate(pis)


@dataclass(eq=False)
class DenseObstacle:
    """One obstacle as seen by one part at one angle, every parallelogram made up front."""

    edges: ObstacleEdges  # rings numbered globally
    para: Parallelograms  # k: global edge numbers
    lo: np.ndarray  # bounding box of the translations where the part meets it
    hi: np.ndarray
    goff: int = 0  # global number of this obstacle's first edge
    _tree: object = None

    @property
    def nbytes(self) -> int:
        """Bytes of its arrays, and of the tree it would build (one box per parallelogram)."""
        q = self.para
        arrays = _edge_arrays(self.edges) + (q.j, q.k, q.a, q.b, q.lo, q.hi)
        tree = TREE_BYTES_PER_BOX * q.count if q.count > TREE_FROM else 0
        return sum(a.nbytes for a in arrays) + tree + OBJECT_BYTES

    def candidates(self, lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, np.ndarray, Parallelograms]:
        """(segment, row) pairs whose boxes meet, rows into the returned parallelograms."""
        q = self.para
        if q.count == 0 or len(lo) == 0:
            return _Z, _Z, q
        if q.count <= TREE_FROM:
            # few parallelograms: compare them with the segments all at once, no tree to build
            # nor to keep (most obstacles are asked a few times, by the parts placed next to them);
            # compiled, 3-7 % of the constructive pass less than numpy's (shapes0/1, fu, mao,
            # shirts, albano, alternating processes), the same pairs in the same order
            if compiled.ready(4e-5 + 1e-8 * len(lo) * q.count):  # numpy's cost, measured
                ci, pi = compiled.kernels().box_pairs(lo, hi, compiled.floats(q.lo), compiled.floats(q.hi))
                return ci, pi, q
            ci, pi = brute_pairs(lo, hi, q.lo, q.hi)
            return ci, pi, q
        if self._tree is None:
            self._tree = shapely.STRtree(_boxes(self.para.lo, self.para.hi))
        ci, pi = self._tree.query(_boxes(lo, hi))
        return ci, pi, self.para


@dataclass(eq=False)
class ChunkedObstacle:
    """One obstacle as seen by one part at one angle, parallelograms made when asked for."""

    edges: ObstacleEdges  # rings numbered globally
    part: PartEdges
    tol: float
    lo: np.ndarray
    hi: np.ndarray
    goff: int = 0
    _runs: tuple | None = None  # (part run, obstacle run) of each run pair in the tree
    _tree: object = None
    _cols: tuple | None = None
    _ecols: tuple | None = None

    @property
    def nbytes(self) -> int:
        m, n = self.part.count, self.edges.count
        runs = -(-m // CHUNK) * -(-n // CHUNK)
        return sum(a.nbytes for a in _edge_arrays(self.edges)) + runs * (TREE_BYTES_PER_BOX + 48) + OBJECT_BYTES

    def _run_boxes(self):
        if self._runs is None:
            P, E = self.part, self.edges
            plo, phi = _run_bounds(np.minimum(P.start, P.end), np.maximum(P.start, P.end))
            elo, ehi = _run_bounds(np.minimum(E.start, E.end), np.maximum(E.start, E.end))
            a, b = np.meshgrid(np.arange(len(plo)), np.arange(len(elo)), indexing="ij")
            a, b = a.ravel(), b.ravel()
            self._tree = shapely.STRtree(_boxes(elo[b] - phi[a], ehi[b] - plo[a]))
            self._runs = (a, b)
            # the obstacle runs' boxes as columns, for the first filter of a query
            self._ecols = (elo[:, 0].copy(), ehi[:, 0].copy(), elo[:, 1].copy(), ehi[:, 1].copy())
        return self._runs

    def _columns(self):
        """Edge boxes as contiguous columns: part (xmin, xmax, ymin, ymax), then obstacle."""
        if self._cols is None:
            P, E = self.part, self.edges
            pmin, pmax = np.minimum(P.start, P.end), np.maximum(P.start, P.end)
            emin, emax = np.minimum(E.start, E.end), np.maximum(E.start, E.end)
            self._cols = tuple(np.ascontiguousarray(v) for v in (pmin[:, 0], pmax[:, 0], pmin[:, 1], pmax[:, 1],
                                                                 emin[:, 0], emax[:, 0], emin[:, 1], emax[:, 1]))
        return self._cols

    def candidates(self, lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, np.ndarray, Parallelograms]:
        P, E = self.part, self.edges
        if len(lo) == 0 or P.count == 0 or E.count == 0:
            return _Z, _Z, concat_parallelograms([])
        ra, rb = self._run_boxes()
        ci, ri = self._tree.query(_boxes(lo, hi))
        pxa, pxb, pya, pyb, exa, exb, eya, eyb = self._columns()
        t = self.tol
        lox, loy = lo[:, 0] - t, lo[:, 1] - t  # a tolerance wider: harmless extra pairs
        hix, hiy = hi[:, 0] + t, hi[:, 1] + t
        # 1. each run pair met -> its part edges, kept where the obstacle run can still reach
        steps = np.arange(CHUNK)
        c = np.repeat(ci, CHUNK)
        b = np.repeat(rb[ri], CHUNK)
        j = (np.repeat(ra[ri], CHUNK) * CHUNK) + np.tile(steps, len(ci))
        ok = j < P.count
        c, b, j = c[ok], b[ok], j[ok]
        ebx_lo, ebx_hi, eby_lo, eby_hi = self._ecols
        ok = ((ebx_lo[b] - pxb[j] <= hix[c]) & (ebx_hi[b] - pxa[j] >= lox[c])
              & (eby_lo[b] - pyb[j] <= hiy[c]) & (eby_hi[b] - pya[j] >= loy[c]))
        c, b, j = c[ok], b[ok], j[ok]
        # 2. -> their obstacle edges, kept where the pair's own box meets the segment's
        c = np.repeat(c, CHUNK)
        j = np.repeat(j, CHUNK)
        k = np.repeat(b * CHUNK, CHUNK) + np.tile(steps, len(b))
        ok = k < E.count
        c, j, k = c[ok], j[ok], k[ok]
        ok = ((exa[k] - pxb[j] <= hix[c]) & (exb[k] - pxa[j] >= lox[c])
              & (eya[k] - pyb[j] <= hiy[c]) & (eyb[k] - pya[j] >= loy[c]))
        c, j, k = c[ok], j[ok], k[ok]
        code = j.astype(np.int64) * E.count + k
        ucode, inverse = np.unique(code, return_inverse=True)
        uj, uk = np.divmod(ucode, E.count)
        Q = parallelograms(P, E, self.tol, uj, uk)
        # parallel and too shallow pairs have no parallelogram: drop their rows
        qcode = Q.j.astype(np.int64) * E.count + Q.k
        row = np.searchsorted(qcode, ucode)
        found = row < len(qcode)
        found[found] = qcode[row[found]] == ucode[found]
        keep = found[inverse]
        Q = Parallelograms(Q.j, Q.k + self.goff, Q.a, Q.b, Q.lo, Q.hi)
        return c[keep], row[inverse[keep]], Q


def _run_bounds(lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Boxes of runs of CHUNK consecutive rows."""
    n = len(lo)
    starts = np.arange(0, n, CHUNK)
    return np.minimum.reduceat(lo, starts, axis=0), np.maximum.reduceat(hi, starts, axis=0)


def make_obstacle(P: PartEdges, E: ObstacleEdges, tol: float, lo: np.ndarray, hi: np.ndarray, goff: int):
    """The obstacle with edges ``E`` (its edges numbered from ``goff``) as seen by part ``P``."""
    if P.count * E.count > LARGE_PAIRS:
        return ChunkedObstacle(E, P, tol, lo, hi, goff)
    Q = parallelograms(P, E, tol)
    return DenseObstacle(E, Parallelograms(Q.j, Q.k + goff, Q.a, Q.b, Q.lo, Q.hi), lo, hi, goff)


def make_obstacles(P: PartEdges, Es: list[ObstacleEdges], tol: float, los: list, his: list,
                   goff: int) -> list:
    """``make_obstacle`` for consecutive obstacles (edges numbered from ``goff`` on, in order).

    The same obstacles, bit for bit: the small ones' parallelograms are made in
    a few calls over their edges together (every value depends on its pair
    only, and a stable sort by obstacle keeps each one's pairs in their order),
    not in a call each: a part type's state built against a full sheet made
    hundreds of calls on a few dozen pairs each.
    """
    out: list = []
    offs = np.concatenate([[0], np.cumsum([e.count for e in Es])]).astype(np.int64) + goff
    i = 0
    while i < len(Es):
        if P.count * Es[i].count > LARGE_PAIRS:
            out.append(make_obstacle(P, Es[i], tol, los[i], his[i], int(offs[i])))
            i += 1
            continue
        j, pairs = i, 0
        while j < len(Es) and P.count * Es[j].count <= LARGE_PAIRS and (
                j == i or pairs + P.count * Es[j].count <= BLOCK_PAIRS):
            pairs += P.count * Es[j].count
            j += 1
        if j - i == 1:
            out.append(make_obstacle(P, Es[i], tol, los[i], his[i], int(offs[i])))
            i = j
            continue
        E = ObstacleEdges(*(np.concatenate([getattr(e, f) for e in Es[i:j]]) for f in
                            ("start", "end", "prev", "ring", "index", "start_index", "end_index")))
        Q = parallelograms(P, E, tol)
        k = Q.k + offs[i]  # global edge numbers
        which = np.searchsorted(offs[i:j + 1], k, side="right") - 1
        order = np.argsort(which, kind="stable")
        j_, k_, a_, b_, lo_, hi_ = Q.j[order], k[order], Q.a[order], Q.b[order], Q.lo[order], Q.hi[order]
        cut = np.searchsorted(which[order], np.arange(j - i + 1))
        for t in range(j - i):
            r = slice(cut[t], cut[t + 1])
            out.append(DenseObstacle(Es[i + t], Parallelograms(j_[r], k_[r], a_[r], b_[r], lo_[r], hi_[r]),
                                     los[i + t], his[i + t], int(offs[i + t])))
        i = j
    return out


def contacts_in_blocks(P: PartEdges, E: ObstacleEdges) -> ContactSegments:
    """``contact_segments(P, E)``, in blocks of part vertices so the m x n temporaries stay small.

    Same segments in the same order (all vertex-edge contacts, then all edge-vertex ones).
    """
    if P.count * E.count <= BLOCK_PAIRS:
        return contact_segments(P, E)
    step = max(1, BLOCK_PAIRS // max(E.count, 1))
    ve, ev = [], []
    for s in range(0, P.count, step):
        sl = slice(s, s + step)
        sub = PartEdges(P.start[sl], P.end[sl], P.prev[sl], P.ring[sl], P.index[sl])
        C = contact_segments(sub, E)
        C = ContactSegments(C.a, C.b, C.kind, C.pj + s, C.ek)
        ve.append(C.take(C.kind == 0))
        ev.append(C.take(C.kind == 1))
    parts = ve + ev
    return ContactSegments(*(np.concatenate([getattr(c, f) for c in parts]) for f in ("a", "b", "kind", "pj", "ek")))
