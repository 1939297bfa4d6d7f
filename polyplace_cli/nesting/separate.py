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
and cheap enough, in a compiled kernel (penetration.py), for dozens of
candidate positions per move and thousands of moves a second. A round
moves every overlapping part once, in one kernel call, by two workers side
by side (threads: the kernels release the GIL) from the same layout; the
better one is kept, as sparrow's workers are.
Nothing here is trusted: the caller verifies every part of a separated
layout with the nesting's own overlap rule before it takes it. The
separator knows nothing of the search; it sees shapes, a box, a random
generator and a budget it asks before each round how many moves it may
make (the budget's count).
"""

from __future__ import annotations

import os
import random
import threading
from dataclasses import dataclass

import numpy as np
import shapely

from .budget import Budget
from .convex import convex_pieces
from .penetration import PairStore, grow_weights, move_round, raw, shuffled

__all__ = ["Piece", "Separator", "warm"]

#: trajectories of a round, the best kept (sparrow's workers)
WORKERS = 2
#: candidates drawn per move: uniform over the box at each orientation, and near the current position
GLOBAL_SAMPLES = 12
LOCAL_SAMPLES = 16
#: iterations of a strike without a better total overlap before it ends; strikes before giving up
PATIENCE = 50
STRIKES = 3
#: guided local search: a colliding pair's weight grows by this factor (more for deeper overlaps)
WEIGHT_GROWTH = 1.3
WEIGHT_DECAY = 0.95
#: rounds of the pattern search that ends a move
DESCENT_ROUNDS = 3
_DIRS = np.array([(1, 0), (-1, 0), (0, 1), (0, -1), (1, 1), (1, -1), (-1, 1), (-1, -1)], dtype=float)
_SCALES = np.array([0.02, 0.1, 0.3])  # spreads of the samples near where a part is, times its size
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


class _Helper:
    """A thread that runs one call at a time for the thread that made it, handed over with two locks.

    A round's workers run side by side, one on the calling thread and the
    others on helpers (the kernels release the GIL). With a
    ThreadPoolExecutor (its queue, futures and their conditions) a round took
    60-90 µs to start and 60 µs to end, a quarter of a round on dagli; with
    two locks the same moves take 8-19 % less time (bench_separator.py, the
    median of three runs alternated with the executor's).
    """

    def __init__(self) -> None:
        self._go, self._done = threading.Lock(), threading.Lock()
        self._go.acquire()
        self._done.acquire()
        self._task = None
        self._error: BaseException | None = None
        self.broken = False  # a wait was interrupted: its task may still run, so it gets no other
        self._owner = threading.current_thread()
        self.thread = threading.Thread(target=self._loop, name="polyplace-separator", daemon=True)
        self.thread.start()

    def _loop(self) -> None:
        while True:
            if not self._go.acquire(timeout=_HELPER_POLL):
                if not self._owner.is_alive():
                    return  # its thread has ended: nothing can hand it a task any more
                continue
            try:
                self._task()
            except BaseException as e:  # handed to the caller by wait()
                self._error = e
            self._task = None
            self._done.release()

    def start(self, task) -> None:
        self._task = task
        self._go.release()

    def wait(self) -> BaseException | None:
        """Wait for the task; what it raised, if anything."""
        self._done.acquire()
        error, self._error = self._error, None
        return error


def _helpers(k: int) -> list[_Helper]:
    """``k`` helpers of the calling thread, made once per thread: a thread's helpers serve it alone,
    and a thread's rounds never overlap."""
    got = _HELPERS.__dict__.setdefault("helpers", [])
    got[:] = [h for h in got if not h.broken]
    while len(got) < k:
        got.append(_Helper())
    return got[:k]


def _wait_all(helpers: list[_Helper]) -> list[BaseException]:
    """Wait for every helper's task; what they raised. Interrupted (a signal handler raising,
    KeyboardInterrupt), the helpers not yet waited for are broken: their tasks may still run, and
    their ends would otherwise be taken for the next round's."""
    errors = []
    for k, h in enumerate(helpers):
        try:
            e = h.wait()
        except BaseException:
            for rest in helpers[k:]:
                rest.broken = True
            raise
        if e is not None:
            errors.append(e)
    return errors


def _fresh() -> None:
    global _HELPERS
    _HELPERS = threading.local()


_HELPERS = threading.local()
#: seconds between an idle helper's looks at whether the thread it serves is still alive
_HELPER_POLL = 1.0
if hasattr(os, "register_at_fork"):
    # a forked process has none of the helpers' threads: a round there waited for them forever
    # (run_batch's workers, forked after a squeeze in the same process)
    os.register_at_fork(after_in_child=_fresh)


def _cores() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


class _Worker:
    """One trajectory of a round: a copy of the layout's state and its own random stream."""

    def __init__(self, n: int, seed: int):
        self.orient = np.zeros(n, dtype=np.int64)
        self.kinds = np.zeros(n, dtype=np.int64)
        self.pos = np.zeros((n, 2))
        self.boxes = np.zeros((n, 4))
        self.overlap = np.zeros((n, n))
        self.state = np.array([seed], dtype=np.uint64)
        self.missing = np.zeros((64, 2), dtype=np.int64)
        self.order = np.zeros(0, dtype=np.int64)
        self.at = self.moves = self.miss = 0

    def load(self, sep: "Separator", order: np.ndarray) -> None:
        _copy(self, sep)
        self.order = order
        self.at = self.moves = self.miss = 0


#: the arrays a layout's state is made of, in a Separator and in each of its workers
_STATE = ("orient", "kinds", "pos", "boxes", "overlap")


def _copy(dst, src) -> None:
    for name in _STATE:
        getattr(dst, name)[...] = getattr(src, name)


class Separator:
    """Parts ``pieces`` at orientation indices ``orient`` and translations ``pos`` in ``box``.

    ``budget``: what the moves are counted on, with ``allowance()`` (how
    many may be made now; it raises when none may) and ``spend(n)``.
    ``zero``: a penetration up to this depth is touching (rounding), not overlap.
    ``store``: the part kinds and pair tables (penetration.py), kept by the caller between runs.
    ``workers``: trajectories per round (see ``round``); ``threads``: how many run at once,
    which changes only the time a round takes, never its result.
    """

    def __init__(self, pieces: list[Piece], box: tuple[float, float, float, float],
                 rng: random.Random, budget, zero: float, store: PairStore | None = None,
                 workers: int | None = None, threads: int | None = None):
        self.pieces = pieces
        self.box = box
        self.rng = rng
        self._state = np.array([rng.getrandbits(64)], dtype=np.uint64)  # the single moves' random stream
        self.budget = budget
        self.zero = zero  # a penetration this deep counts as touching (a fraction of the tolerance)
        self.store = PairStore() if store is None else store
        n = len(pieces)
        self.size = np.array([max(b[0, 2] - b[0, 0], b[0, 3] - b[0, 1]) for b in (p.bounds for p in pieces)])
        self.kind_of = [np.array([self.store.kind(p, o) for o in range(len(p.convex))], dtype=np.int64)
                        for p in pieces]
        # every part's orientations in flat rows (the round kernel's view)
        self._koff = np.cumsum([0] + [len(k) for k in self.kind_of]).astype(np.int64)
        self._kflat = np.concatenate(self.kind_of)
        self._pbounds = np.concatenate([p.bounds for p in pieces])
        self._gbounds = np.concatenate([p.gbounds for p in pieces])
        self.weights = np.ones((n, n))
        self.orient = np.zeros(n, dtype=np.int64)
        self.kinds = np.zeros(n, dtype=np.int64)  # each part's kind at its orientation
        self.pos = np.zeros((n, 2))
        self.overlap = np.zeros((n, n))
        self.boxes = np.zeros((n, 4))  # each part's grown box where it is
        self._missing = np.zeros((64, 2), dtype=np.int64)
        workers = WORKERS if workers is None else workers
        self._workers = [_Worker(n, rng.getrandbits(64)) for _ in range(workers)]
        self.threads = min(workers, _cores()) if threads is None else threads
        self._lim = None  # (x_limit, _limits(x_limit)) of the last round

    # -- state ----------------------------------------------------------------
    def load(self, orient, pos) -> None:
        """Put the parts at orientation indices ``orient`` and translations ``pos``."""
        self.orient = np.array(orient, dtype=np.int64)
        self.pos = np.array(pos, dtype=float)
        for i in range(len(self.pieces)):
            self._put(i)
        n = len(self.pieces)
        self.overlap = np.zeros((n, n))
        for i in range(n):
            self.overlap[i] = self._row(i, int(self.orient[i]), self.pos[i])
        self.overlap = np.maximum(self.overlap, self.overlap.T)

    def _put(self, i: int) -> None:
        o, (x, y) = self.orient[i], self.pos[i]
        self.kinds[i] = self.kind_of[i][o]
        self.boxes[i] = self.pieces[i].gbounds[o] + (x, y, x, y)

    def _limits(self, x_limit: float) -> np.ndarray:
        """(orientation rows, 4): the translations (x0, y0, x1, y1) keeping each part at each orientation
        inside the box cut at ``x_limit`` (the rows of ``_koff``)."""
        b = self._pbounds
        x0, y0, _x1, y1 = self.box
        return np.column_stack([x0 - b[:, 0], y0 - b[:, 1], x_limit - b[:, 2], y1 - b[:, 3]])

    def limits(self, i: int, x_limit: float) -> np.ndarray:
        """(orientations, 4): the translations keeping part ``i`` inside the box cut at ``x_limit``."""
        return self._limits(x_limit)[self._koff[i]:self._koff[i + 1]]

    def colliding(self) -> np.ndarray:
        """The indices of the parts that overlap another."""
        return np.flatnonzero(self.overlap.sum(axis=1) > 0).astype(np.int64)

    def total(self) -> float:
        """The summed penetration of every overlapping pair (unweighted)."""
        return float(self.overlap.sum()) / 2

    # -- evaluation (penetration.py's kernels) ----------------------------------
    def _build(self, missing: np.ndarray, miss: int) -> None:
        """Build the missing pair tables, reading the budget before each (``allowance`` raises when
        none is left). The first load and rounds of a squeeze build hundreds, a few ms to 0.15 s
        each: read only between rounds, the time limit of an 8 s run was passed by 0.4 s on an
        idle machine (a load of 0.9 s, rounds of 0.6 s of builds) and by 1.2 s in CI. Counts
        do not change while tables are built, so an evaluation budget stops where it did."""
        for a, b in {(int(a), int(b)) for a, b in missing[:miss]}:
            if self.store.table[a, b] < 0:
                self.budget.allowance()
                self.store.build(a, b)

    def _row(self, i: int, o: int, p) -> np.ndarray:
        """(n,) penetrations of part ``i`` at orientation ``o`` and translation ``p`` with every other part."""
        st = self.store
        while True:
            row, miss = raw(float(p[0]), float(p[1]), int(self.kind_of[i][o]), i, self.kinds, self.pos, self.boxes,
                            st.bounds.view, *st.arrays(), self.zero, self._missing)
            if not miss:
                return row
            self._build(self._missing, miss)

    # -- moves ------------------------------------------------------------------
    def _set(self, i: int, o: int, p) -> None:
        self.orient[i], self.pos[i] = o, p
        self._put(i)
        row = self._row(i, o, self.pos[i])
        self.overlap[i, :] = row
        self.overlap[:, i] = row

    def _run(self, w: _Worker, limits: np.ndarray, allowed: int, every: bool) -> None:
        """Worker ``w``'s moves from where it stopped, until its order ends, a table is missing or ``allowed`` runs out."""
        st = self.store
        w.at, moves, w.miss = move_round(w.order, w.at, every, allowed - w.moves, limits, self._koff,
                                         self._kflat, self._gbounds, self.size, GLOBAL_SAMPLES,
                                         LOCAL_SAMPLES, _SCALES, _PATTERN, DESCENT_ROUNDS, w.orient, w.kinds, w.pos,
                                         w.boxes, w.overlap, st.bounds.view, *st.arrays(), self.zero, self.weights,
                                         w.state, w.missing)
        w.moves += moves

    def _rounds(self, workers: list[_Worker], x_limit: float, every: bool = False) -> None:
        """Run ``workers`` to the end of their orders (every part of them, or only those that overlap),
        building the pair tables they lack between runs."""
        allowed = self.budget.allowance()
        if self._lim is None or self._lim[0] != x_limit:
            self._lim = (x_limit, self._limits(x_limit))
        limits = self._lim[1]
        pending = workers
        while pending:
            t = max(1, min(self.threads, len(pending)))
            groups = [pending[k::t] for k in range(t)]  # the first on this thread, the others on helpers
            helpers = _helpers(t - 1)
            for h, group in zip(helpers, groups[1:]):
                h.start(lambda group=group: [self._run(w, limits, allowed, every) for w in group])
            try:
                for w in groups[0]:
                    self._run(w, limits, allowed, every)
            finally:
                errors = _wait_all(helpers)
            if errors:
                raise errors[0]
            for w in pending:
                if w.miss:
                    self._build(w.missing, w.miss)
            pending = [w for w in pending if w.miss]
        self.budget.spend(max(w.moves for w in workers))
        if any(w.at < len(w.order) for w in workers):
            self.budget.allowance()  # it ran out inside the round: this raises

    def move(self, i: int, x_limit: float) -> None:
        """Put part ``i`` where (and at the orientation) it overlaps the others least (penetration.best_move)."""
        w = _Worker(0, 0)
        for name in _STATE:  # the worker moves this layout itself, not a copy
            setattr(w, name, getattr(self, name))
        w.state, w.missing, w.order = self._state, self._missing, np.array([i], dtype=np.int64)
        self._rounds([w], x_limit, every=True)

    def round(self, x_limit: float, coll: np.ndarray | None = None) -> None:
        """Every overlapping part (``coll``, ``colliding()``, when the caller has it)
        moved once, in random order, by each worker from the same layout; the layout of least weighted
        overlap is kept (sparrow's ``move_items_multi``; ties go to the first)."""
        if coll is None:
            coll = self.colliding()
        for w in self._workers:
            w.load(self, shuffled(coll, w.state))
        self._rounds(self._workers, x_limit)
        loss = [float((w.overlap * self.weights).sum()) for w in self._workers]
        _copy(self, self._workers[int(np.argmin(loss))])

    # -- the separation ----------------------------------------------------------
    def separate(self, x_limit: float) -> bool:
        """Move parts until none overlaps (True) or the strikes run out (False, least overlap kept).

        A strike is ``PATIENCE`` rounds in a row without a new least total
        overlap 2 % below the last; a strike that ends no 2 % better than it
        began counts against ``STRIKES`` (one that does resets the count),
        and each ends back at the least overlap found, the weights kept.
        """
        best_total = self.total()
        best = (self.orient.copy(), self.pos.copy())
        strikes = 0
        while strikes < STRIKES:
            start, idle = best_total, 0
            while idle < PATIENCE:
                coll = self.colliding()
                if not len(coll):
                    return True
                self.round(x_limit, coll)
                t = self.total()
                if t == 0:
                    return True
                if t < best_total:
                    idle = 0 if t < 0.98 * best_total else idle + 1
                    best_total, best = t, (self.orient.copy(), self.pos.copy())
                else:
                    idle += 1
                # pairs still in collision weigh more (the deeper, the more); the others relax towards 1
                grow_weights(self.weights, self.overlap, WEIGHT_GROWTH, WEIGHT_DECAY)
            strikes = strikes + 1 if best_total >= 0.98 * start else 0
            self.load(*best)
        return False

    def disrupt(self, x_limit: float) -> None:
        """Swap two large parts (their boxes' centres), the way sparrow leaves a layout it could not separate.

        Large: the parts whose box is among the largest that together make
        three quarters of the total box area. The second part is one of
        another size where there is one.
        """
        n = len(self.pieces)
        if n < 2:
            return
        area = np.array([(b[0, 2] - b[0, 0]) * (b[0, 3] - b[0, 1]) for b in (p.bounds for p in self.pieces)])
        order = np.argsort(-area, kind="stable")
        cut = area[order[min(int(np.searchsorted(np.cumsum(area[order]), 0.75 * area.sum())), n - 1)]]
        large = [int(i) for i in np.flatnonzero(area >= cut)]
        a = self.rng.choice(large)
        others = [i for i in large if abs(area[i] - area[a]) > 0.01 * area[a]] or [i for i in range(n) if i != a]
        b = self.rng.choice(others)
        centre = {}
        for i in (a, b):
            bb = self.pieces[i].bounds[self.orient[i]]
            centre[i] = self.pos[i] + ((bb[0] + bb[2]) / 2, (bb[1] + bb[3]) / 2)
        for i, j in ((a, b), (b, a)):
            o = int(self.orient[i])
            bb = self.pieces[i].bounds[o]
            lo_x, lo_y, hi_x, hi_y = self.limits(i, x_limit)[o]
            p = centre[j] - ((bb[0] + bb[2]) / 2, (bb[1] + bb[3]) / 2)
            self._set(i, o, (min(max(p[0], lo_x), max(lo_x, hi_x)), min(max(p[1], lo_y), max(lo_y, hi_y))))


def warm() -> None:
    """Compile the kernels, or load them from numba's cache: two overlapping squares separated.

    A fresh install compiles them on first use, several seconds in one call
    that no time limit can interrupt; the search runs this in a thread
    while its constructive pass goes on (Search._warm_kernels).
    """
    square = (shapely.box(0.0, 0.0, 1.0, 1.0),)
    pieces = [Piece.of(square, square), Piece.of(square, square)]
    sep = Separator(pieces, (0.0, 0.0, 3.0, 1.0), random.Random(0), Budget(), 1e-9, PairStore())
    sep.load([0, 0], [(0.0, 0.0), (0.5, 0.0)])
    sep.move(0, 3.0)
    sep.separate(3.0)
