"""The separator's overlap measure, compiled: penetration of one part against all the others.

A move of the separator asks, for a few dozen candidate positions of one
part, its weighted overlap with every other part. In numpy that is a dense
product over every axis of every convex-piece pair of every neighbour, most
of which cannot meet. Here the same measure (convex.py: the summed
penetration depth of convex pieces along their edge normals, zero up to
``zero``) is a numba kernel that skips what cannot meet and stops early:

- a neighbour whose box does not meet the candidate's is skipped;
- a pair of pieces whose boxes do not meet is skipped (disjoint boxes mean
  an edge normal separates the pieces, so its depth is not positive);
- a piece pair's axes stop at the first one that separates;
- a candidate stops once its weighted sum reaches the best of the call
  (``bound``), since every term is non-negative; its value is then a lower
  bound no smaller than that best, and the argmin is unchanged.

``PairStore`` keeps the part kinds (a part at one orientation) and the pair
tables between them in flat arrays, built on demand: the kernel reports a
pair it needs that is not built yet, and the caller builds it and asks again.
"""

from __future__ import annotations

import numba
import numpy as np

from .convex import PairTable

__all__ = ["PairStore"]


class _Grow:
    """A flat float or int array that grows by doubling."""

    def __init__(self, width: int, dtype):
        self.a = np.zeros((64, width) if width > 1 else 64, dtype=dtype)
        self.n = 0

    def extend(self, rows: np.ndarray) -> int:
        start, m = self.n, len(rows)
        while self.n + m > len(self.a):
            self.a = np.concatenate([self.a, np.zeros_like(self.a)])
        self.a[start:start + m] = rows
        self.n += m
        return start

    @property
    def view(self) -> np.ndarray:
        return self.a[:self.n]


class PairStore:
    """Part kinds (a piece at an orientation) and the pair tables between kinds, for the kernels."""

    def __init__(self):
        self._kinds: dict = {}  # (piece, o) -> kind
        self._pieces: list = []  # kind -> (piece, o)
        self.bounds = _Grow(4, float)  # kind -> the shape's box
        self.table = np.full((0, 0), -1, dtype=np.int64)  # (kind of the mover, kind of the other) -> table
        self._pp = _Grow(2, np.int64)  # table -> its piece pairs [start, end)
        self._ppbox = _Grow(4, float)  # piece pair -> the translations whose piece boxes meet (open box)
        self._axes = _Grow(2, np.int64)  # piece pair -> its axes [start, end)
        self._ax = _Grow(4, float)  # axis -> nx, ny, c1, c2

    def kind(self, piece, o: int) -> int:
        key = (piece, o)
        k = self._kinds.get(key)
        if k is None:
            k = self._kinds[key] = len(self._pieces)
            self._pieces.append(key)
            self.bounds.extend(piece.bounds[o][None])
            n = len(self._pieces)
            if n > len(self.table):
                grown = np.full((2 * n, 2 * n), -1, dtype=np.int64)
                grown[:len(self.table), :len(self.table)] = self.table
                self.table = grown
        return k

    def build(self, a: int, b: int) -> None:
        """The table of kind ``a`` moving against kind ``b`` (its grown shape)."""
        (pa, oa), (pb, ob) = self._pieces[a], self._pieces[b]
        P, Q = pa.convex[oa], pb.gconvex[ob]
        t = PairTable(P, Q)
        ends = np.append(t.starts[1:], len(t.c1))
        ax0 = self._ax.extend(np.column_stack([t.normals[0], t.normals[1], t.c1, t.c2]))
        self._axes.extend(np.column_stack([t.starts, ends]) + ax0)
        boxes = []
        for p in P:
            px0, py0 = p.min(axis=0)
            px1, py1 = p.max(axis=0)
            for q in Q:
                qx0, qy0 = q.min(axis=0)
                qx1, qy1 = q.max(axis=0)
                boxes.append((qx0 - px1, qx1 - px0, qy0 - py1, qy1 - py0))
        pp0 = self._ppbox.extend(np.array(boxes, dtype=float))
        self.table[a, b] = len(self._pp.view)
        self._pp.extend(np.array([[pp0, pp0 + len(boxes)]], dtype=np.int64))

    def arrays(self) -> tuple:
        """What the kernels read, after the last build."""
        return (self.table, self._pp.view, self._ppbox.view, self._axes.view, self._ax.view)


@numba.njit(cache=True, nogil=True)
def _pair(dx, dy, t, pp, ppbox, axes, ax, zero):
    """Summed penetration of the pieces of table ``t`` at relative translation (dx, dy)."""
    pen = 0.0
    for q in range(pp[t, 0], pp[t, 1]):
        if dx <= ppbox[q, 0] or dx >= ppbox[q, 1] or dy <= ppbox[q, 2] or dy >= ppbox[q, 3]:
            continue
        m = np.inf
        for a in range(axes[q, 0], axes[q, 1]):
            s = dx * ax[a, 0] + dy * ax[a, 1]
            v = min(ax[a, 2] + s, ax[a, 3] - s)
            if v < m:
                m = v
                if m <= zero:
                    break
        if m > zero:
            pen += m
    return pen


@numba.njit(cache=True, nogil=True)
def _meets(j, x0, y0, x1, y1, boxes):
    """Whether part ``j``'s box meets the open box x0..y1.

    Scalar reads, and a bool back: in the loop over the parts, a row view (``boxes[j]``) or a
    helper returning a tuple each made the loop 15x slower (1.5 us against 0.1 us over 99 parts
    on shirts), and the separator 1.6-4.2x slower (benchmarks/bench_separator.py)."""
    return x0 < boxes[j, 2] and boxes[j, 0] < x1 and y0 < boxes[j, 3] and boxes[j, 1] < y1


@numba.njit(cache=True, nogil=True)
def _note(missing, nmiss, a, b):
    """Note the missing table (a, b) if there is room; the missing count after it."""
    if nmiss < len(missing):
        missing[nmiss, 0] = a
        missing[nmiss, 1] = b
    return nmiss + 1


@numba.njit(cache=True, nogil=True)
def raw(cx, cy, ck, mover, kinds, pos, boxes, bounds, table, pp, ppbox, axes, ax, zero, missing):
    """(n,) penetrations of part ``mover`` at (cx, cy), kind ``ck``, with each other part; and the missing count."""
    n = len(kinds)
    out = np.zeros(n)
    x0, y0, x1, y1 = cx + bounds[ck, 0], cy + bounds[ck, 1], cx + bounds[ck, 2], cy + bounds[ck, 3]
    nmiss = 0
    # the same loop head as _value's, written out: folded into one helper returning the table (an int,
    # -1 or -2), it made the separator 2.3x slower on shirts (benchmarks/bench_separator.py)
    for j in range(n):
        if j == mover or not _meets(j, x0, y0, x1, y1, boxes):
            continue
        t = table[ck, kinds[j]]
        if t < 0:
            nmiss = _note(missing, nmiss, ck, kinds[j])
            continue
        out[j] = _pair(cx - pos[j, 0], cy - pos[j, 1], t, pp, ppbox, axes, ax, zero)
    return out, min(nmiss, len(missing))


# -- a whole move ---------------------------------------------------------------
_GOLDEN = np.uint64(0x9E3779B97F4A7C15)
_MIX1 = np.uint64(0xBF58476D1CE4E5B9)
_MIX2 = np.uint64(0x94D049BB133111EB)


@numba.njit(cache=True, nogil=True)
def _uniform(state):
    """A float in [0, 1) from splitmix64 (the state, a one-element uint64 array, advances)."""
    state[0] += _GOLDEN
    z = state[0]
    z = (z ^ (z >> np.uint64(30))) * _MIX1
    z = (z ^ (z >> np.uint64(27))) * _MIX2
    z = z ^ (z >> np.uint64(31))
    return float(z >> np.uint64(11)) * (1.0 / 9007199254740992.0)


@numba.njit(cache=True, nogil=True)
def _normal(state):
    u = 1.0 - _uniform(state)  # (0, 1]
    return np.sqrt(-2.0 * np.log(u)) * np.cos(2.0 * np.pi * _uniform(state))


@numba.njit(cache=True, nogil=True)
def _value(cx, cy, ck, mover, kinds, pos, boxes, bounds, table, pp, ppbox, axes, ax, zero, w, bound, missing, nmiss):
    """Weighted overlap of the mover at (cx, cy), kind ``ck``, stopping once it reaches ``bound``."""
    x0, y0, x1, y1 = cx + bounds[ck, 0], cy + bounds[ck, 1], cx + bounds[ck, 2], cy + bounds[ck, 3]
    total = 0.0
    for j in range(len(kinds)):
        if j == mover or not _meets(j, x0, y0, x1, y1, boxes):
            continue
        t = table[ck, kinds[j]]
        if t < 0:
            nmiss = _note(missing, nmiss, ck, kinds[j])
            continue
        total += w[j] * _pair(cx - pos[j, 0], cy - pos[j, 1], t, pp, ppbox, axes, ax, zero)
        if total >= bound:
            break
    return total, nmiss


@numba.njit(cache=True, nogil=True)
def best_move(mover, o0, kind_of, limits, size, n_global, n_local, scales, pattern, rounds,
              kinds, pos, boxes, bounds, table, pp, ppbox, axes, ax, zero, w, state, missing):
    """Where part ``mover`` (now at orientation ``o0``) overlaps the others least, weighted by ``w``.

    Candidates: per orientation ``o`` whose ``limits[o]`` (the translations
    keeping it in the box: x0, y0, x1, y1) are not empty, the part where it
    is, ``n_global`` uniform ones and ``n_local`` normal ones around where it
    is (a quarter as many at another orientation), their spread ``size``
    times one of ``scales``; then ``rounds`` of a pattern search (``pattern``
    times ``size``) from the best. Returns (orientation, x, y, value, missing
    count).

    At another orientation, "where it is" is two places: the part turned in
    place (its box centred where it was) and turned about its reference
    point, half the normal ones around each. The orientations turn about the
    reference point, which instance files put at a corner, so until the
    turn in place was added a trousers panel turned half round was only
    looked for 59 long away; the turn about the corner stays, as a move to
    the next slot (without it jakobs1's squeezes stalled at 86-87 % at three
    seeds of six, where they reach 89 %). The box centre moves as the
    limits' centre does (both are the box less the part's bounds).
    """
    px, py = pos[mover, 0], pos[mover, 1]
    best_o, bx, by, bv = o0, px, py, np.inf
    nmiss = 0
    mx0 = 0.5 * (limits[o0, 0] + limits[o0, 2])
    my0 = 0.5 * (limits[o0, 1] + limits[o0, 3])
    for o in range(len(kind_of)):
        lx, ly, hx, hy = limits[o, 0], limits[o, 1], limits[o, 2], limits[o, 3]
        if hx < lx or hy < ly:
            continue
        ck = kind_of[o]
        m = n_local if o == o0 else n_local // 4
        # turned in place: its box centred where it was
        ox = px if o == o0 else px + 0.5 * (lx + hx) - mx0
        oy = py if o == o0 else py + 0.5 * (ly + hy) - my0
        extra = 0 if o == o0 else 1
        for c in range(1 + extra + n_global + m):
            if c == 0:
                cx, cy = ox, oy
            elif c <= extra:
                cx, cy = px, py
            elif c <= extra + n_global:
                cx = lx + (hx - lx) * _uniform(state)
                cy = ly + (hy - ly) * _uniform(state)
            else:
                sc = size * scales[min(int(_uniform(state) * len(scales)), len(scales) - 1)]
                if o != o0 and c % 2 == 0:
                    cx = px + _normal(state) * sc
                    cy = py + _normal(state) * sc
                else:
                    cx = ox + _normal(state) * sc
                    cy = oy + _normal(state) * sc
            cx = min(max(cx, lx), hx)
            cy = min(max(cy, ly), hy)
            v, nmiss = _value(cx, cy, ck, mover, kinds, pos, boxes, bounds, table, pp, ppbox, axes, ax, zero, w,
                              bv, missing, nmiss)
            if v < bv:
                best_o, bx, by, bv = o, cx, cy, v
    if bv == np.inf:
        return o0, px, py, bv, min(nmiss, len(missing))
    ck = kind_of[best_o]
    lx, ly, hx, hy = limits[best_o, 0], limits[best_o, 1], limits[best_o, 2], limits[best_o, 3]
    for _ in range(rounds):
        if bv <= 0.0:
            break
        rx, ry, rv = bx, by, bv
        for q in range(len(pattern)):
            cx = min(max(bx + pattern[q, 0] * size, lx), hx)
            cy = min(max(by + pattern[q, 1] * size, ly), hy)
            v, nmiss = _value(cx, cy, ck, mover, kinds, pos, boxes, bounds, table, pp, ppbox, axes, ax, zero, w,
                              rv, missing, nmiss)
            if v < rv:
                rx, ry, rv = cx, cy, v
        if not rv < bv:
            break
        bx, by, bv = rx, ry, rv
    return best_o, bx, by, bv, min(nmiss, len(missing))


# -- a whole round of moves -------------------------------------------------------
@numba.njit(cache=True, nogil=True)
def grow_weights(weights, overlap, growth, decay):
    """In place, guided local search's update: a pair in collision weighs ``growth`` plus its share of the
    deepest overlap times more, the others ``decay`` times as much but never less than 1.

    Two passes over the matrices where numpy made seven with their temporaries (the mask, its
    test, the maximum, the share, the growth, the decay, the choice): 39 µs against 7 µs for 99
    parts (shirts), 2.2 ms against 0.07 ms for 300, once a round. The same operations in the same
    order, so the weights are numpy's to the bit (bench_separator's hashes are unchanged)."""
    n, m = overlap.shape
    top = 0.0
    for i in range(n):
        for j in range(m):
            if overlap[i, j] > top:
                top = overlap[i, j]
    if top <= 0.0:
        return
    top = max(top, 1e-300)
    for i in range(n):
        for j in range(m):
            v = overlap[i, j]
            if v > 0.0:
                weights[i, j] = weights[i, j] * (growth + v / top)
            else:
                weights[i, j] = max(1.0, weights[i, j] * decay)


@numba.njit(cache=True, nogil=True)
def shuffled(items, state):
    """``items`` in a random order from the stream (Fisher-Yates)."""
    out = items.copy()
    for k in range(len(out) - 1, 0, -1):
        j = min(int(_uniform(state) * (k + 1)), k)
        out[k], out[j] = out[j], out[k]
    return out


@numba.njit(cache=True, nogil=True)
def move_round(order, start, every, allowed, limits, koff, kflat, gbounds, sizes,
               n_global, n_local, scales, pattern, rounds,
               orient, kinds, pos, boxes, overlap, bounds, table, pp, ppbox, axes, ax, zero, weights, state, missing):
    """Move the parts of ``order`` from index ``start`` in turn (best_move): each that still overlaps, or
    ``every`` one.

    Part ``i`` has the kinds ``kflat[koff[i]:koff[i + 1]]``, one per
    orientation, with the translations keeping it in the box (``limits``:
    x0, y0, x1, y1) and its grown boxes ``gbounds`` in the same rows. The state
    (``orient``, ``kinds``, ``pos``, ``boxes``, ``overlap``, the random
    ``state``) is updated in place, move by move. At most ``allowed`` moves
    are made. Returns (index in ``order`` where it stopped, moves made,
    missing count): a move that needs a pair table not built yet is not made,
    its random state is put back, and the caller builds the tables and goes
    on from that index.
    """
    moves = 0
    row = np.empty(0)
    for k in range(start, len(order)):
        i = order[k]
        if not every and overlap[i].sum() <= 0.0:
            continue
        if moves >= allowed:
            return k, moves, 0
        a, b = koff[i], koff[i + 1]
        saved = state[0]
        o, x, y, v, miss = best_move(i, orient[i], kflat[a:b], limits[a:b], sizes[i], n_global, n_local, scales, pattern,
                                     rounds, kinds, pos, boxes, bounds, table, pp, ppbox, axes, ax, zero, weights[i],
                                     state, missing)
        if miss == 0 and v < np.inf:
            row, miss = raw(x, y, kflat[a + o], i, kinds, pos, boxes, bounds, table, pp, ppbox, axes, ax, zero,
                            missing)
        if miss:
            state[0] = saved
            return k, moves, miss
        moves += 1
        if v < np.inf:
            orient[i] = o
            kinds[i] = kflat[a + o]
            pos[i, 0] = x
            pos[i, 1] = y
            gb = gbounds[a + o]
            boxes[i, 0] = x + gb[0]
            boxes[i, 1] = y + gb[1]
            boxes[i, 2] = x + gb[2]
            boxes[i, 3] = y + gb[3]
            overlap[i, :] = row
            overlap[:, i] = row
    return len(order), moves, 0
