"""Bottom-left queries over a growing layout, at a cost that follows the nearby edges.

The nesting asks the same question again and again: where does this part go,
now that one more part was placed? Two monotonicity facts make the answer
incremental:

- adding an obstacle never enlarges the free space (ALGORITHM.md §4): the
  contact regions against the new layout are the old ones clipped by the new
  obstacle's forbidden parallelograms, plus the contact regions of the new
  obstacle's own contacts clipped by every parallelogram near them;
- adding an obstacle never makes an infeasible placement feasible, so a
  candidate vertex once found infeasible is never tested again.

A state holds the contact regions of one part at one angle against one
container and a sequence of placed parts. States are immutable in what they
answer and are kept per *prefix* of the placed sequence, so a search that
replays a prefix of an order (the nesting does) extends the longest cached
prefix instead of starting over. The work per placement is the new
obstacle's contacts against the parallelograms near it and the old regions
near it against the new parallelograms: the placement step's cost follows the
nearby edges, not the whole layout.
"""

from __future__ import annotations

import bisect
import weakref
from collections import OrderedDict
from dataclasses import dataclass

import numpy as np

from ..geometry import Shape, Tolerance
from .contacts import ContactSegments, ObstacleEdges, PartEdges, _ring_edges, part_edges
from .feasibility import AllowedRegion
from .fixed import WINDOW_SLACK
from .intervals import Parallelograms, box_pairs, free_intervals, next_in_ring, parallelograms
from .obstacle_pairs import (LARGE_PAIRS, TREE_FROM, DenseObstacle, concat_parallelograms, contacts_in_blocks,
                             make_obstacle, make_obstacles)
from .types import Contact, ContactKind, FreeVertex, ObstacleSet

__all__ = ["IncrementalSolver"]


#: what numpy and Python add to a state's or an obstacle's arrays (headers, the dataclass, its
#: finalizer), measured with tracemalloc: about 5.5 kB for a state and its obstacle together
OBJECT_BYTES = 2800

#: states used by the last this many queries are never evicted for their bytes
RECENT = 256

#: a state this many placed parts behind is rebuilt in one pass rather than extended step by step
REBUILD_LAG = 24

#: the share of ``max_bytes`` the pairs' geometry kept for moving may take (_pair), least
#: recently used first out
PAIR_SHARE = 0.25


#: per shape (by identity, while it lives): its obstacle edges, rings numbered from 0
_EDGES: "weakref.WeakKeyDictionary[Shape, dict]" = weakref.WeakKeyDictionary()


def _edges_of(shape: Shape, eps: float, reverse: bool, rings: int, ring0: int) -> ObstacleEdges:
    """The obstacle edges of ``shape``'s first ``rings`` rings, numbered from ``ring0``.

    Made once per shape and reused with the ring numbers moved: a part type asked on a sheet
    for the first time builds its state against every part there, and the same placed parts
    are met by every type (100 types on 70 sheets: a seventh of a 1,000-part run went here)."""
    per = _EDGES.get(shape)
    if per is None:
        per = _EDGES[shape] = {}
    key = (eps, reverse, rings)
    E = per.get(key)
    if E is None:
        E = per[key] = _local_edges(shape, eps, reverse, rings)
    return ObstacleEdges(E.start, E.end, E.prev, E.ring + ring0, E.index, E.start_index, E.end_index)


def _local_edges(shape: Shape, eps: float, reverse: bool, rings: int) -> ObstacleEdges:
    parts = [(_ring_edges(r, eps, reverse), i) for i, r in enumerate(shape.rings[:rings])]
    parts = [(g, r) for g, r in parts if g is not None]
    if not parts:
        z = np.zeros((0, 2))
        zi = np.zeros(0, dtype=int)
        return ObstacleEdges(z, z, z, zi, zi, zi, zi)
    cols = list(zip(*[g for g, _ in parts]))
    ring = np.concatenate([np.full(len(g[0]), r) for g, r in parts])
    s, e, p, ix, si, ei = (np.concatenate(c) for c in cols)
    return ObstacleEdges(s, e, p, ring, ix, si, ei)


@dataclass(eq=False)
class _State:
    """Contact regions of one part at one angle against a container and placed parts."""

    placed: tuple[Shape, ...]
    rings: int  # obstacle rings so far (global numbering)
    obstacles: list  # DenseObstacle or ChunkedObstacle, in order
    boxes: np.ndarray  # (len(obstacles), 4): each one's lo and hi, as rows
    p0: np.ndarray  # (N, 2) piece ends
    p1: np.ndarray
    # contacts as (q, j, g): q = 0 part vertex j on edge g, 1 part vertex next(j) on edge g,
    # 2 the start vertex of edge g on part edge j, 3 its end vertex on part edge j (as the
    # sides of a parallelogram); g a global edge number (state.obstacles in order)
    lab: np.ndarray  # (N, 3) the piece's own contact
    lab0: np.ndarray  # (N, 3) the other contact at p0
    lab1: np.ndarray  # (N, 3) the other contact at p1
    bad0: np.ndarray  # (N,) p0 known infeasible (forever: feasibility only shrinks)
    bad1: np.ndarray
    asked: np.ndarray  # (N,) looked at by bottom_left's sweep of new pieces (_sweep_new)

    @property
    def nbytes(self) -> int:
        """Bytes of this state's own arrays and lists (the obstacles are shared with its neighbours)."""
        own = sum(a.nbytes for a in (self.p0, self.p1, self.lab, self.lab0, self.lab1, self.bad0, self.bad1,
                                     self.asked,
                                     self.boxes))
        # the obstacle list and placed tuple (8 bytes a reference each), the objects' headers
        return own + 16 * len(self.obstacles) + OBJECT_BYTES


class IncrementalSolver:
    """Bottom-left queries of many parts over layouts that grow one placed part at a time.

    ``bottom_left(key, part, angle, container, placed)``: ``key`` names the
    part (and orientation) for the caches, ``part`` its shape, ``placed`` the
    placed (already grown) shapes in placement order. Shapes are recognized
    by identity: pass the same objects again for the prefix to be reused.

    The cache of states is bounded by ``max_bytes`` (their pieces, and the
    obstacles they hold, each counted once however many states share it) and
    by ``max_states``, least recently used first out: a run of thousands of
    parts keeps the states of the sheets it is filling, not of every sheet
    and part type it is done with.
    """

    def __init__(self, tol: Tolerance, part_in_part: bool = True, max_states: int = 4096,
                 max_bytes: int = 256 << 20):
        self.tol = tol
        self.part_in_part = part_in_part
        self.max_states = max_states
        self.max_bytes = max_bytes
        self._states: OrderedDict = OrderedDict()
        self._piece_bytes = 0  # the cached states' own arrays
        self._used: dict = {}  # state key -> the query that last used it
        # the bytes of the obstacles alive, each counted once (a finalizer takes them off when the
        # last state holding it goes): no walk over a state's obstacles, which grow with the layout
        self._obstacle_bytes = [0]
        # the latest state per (part, angle, container), while the cache holds it
        self._latest = weakref.WeakValueDictionary()
        self._parts: dict = {}
        # (part at an angle, base shape) -> the pair's edges, parallelograms, contacts (_pair)
        self._pairs: OrderedDict = OrderedDict()
        self._pair_bytes = 0
        self._allowed: dict = {}  # container -> the last feasibility test made on it
        self._eroded_owner = weakref.WeakValueDictionary()
        self.stats = {"queries": 0, "extended": 0, "started": 0, "feasibility_tests": 0, "swept": 0, "evicted": 0}

    # -- states ------------------------------------------------------------------
    def _part(self, key, part: Shape, angle: float) -> PartEdges:
        got = self._parts.get((key, angle))
        if got is None:
            got = part_edges(part, angle, self.tol.position)
            self._parts[(key, angle)] = got
        return got

    def _window(self, P: PartEdges, container: Shape):
        plo, phi = P.start.min(axis=0), P.start.max(axis=0)
        slack = WINDOW_SLACK * self.tol.position
        return container.outer.min(axis=0) - plo - slack, container.outer.max(axis=0) - phi + slack

    def _obstacle(self, P: PartEdges, shape: Shape, reverse: bool, ring0: int, goff: int):
        rings = len(shape.rings) if (not reverse or self.part_in_part) else 1
        E = _edges_of(shape, self.tol.position, reverse, rings, ring0)
        b = np.asarray(shape.bounds)
        plo, phi = P.start.min(axis=0), P.start.max(axis=0)
        return self._counted(make_obstacle(P, E, self.tol.position, b[:2] - phi, b[2:] - plo, goff))

    def _placed_obstacle(self, P: PartEdges, shape: Shape, ring0: int, goff: int):
        """A placed part as an obstacle, and its contacts with the part (edges numbered globally).

        A placed part made as a base shape moved (``Shape.moved_from``) is its base's obstacle
        moved: the edges, parallelograms and contact segments of a pair of shapes are the same
        up to the translation, so they are made once per pair (the part at its angle, the base)
        and moved for every copy placed, as nfp_blf's no-fit polygons are cached per pair.
        """
        moved = shape.moved_from()
        local = None if moved is None else self._pair(P, moved[0])
        if local is None:
            ob = self._obstacle(P, shape, True, ring0, goff)
            C = contacts_in_blocks(P, ob.edges)
            return ob, ContactSegments(C.a, C.b, C.kind, C.pj, C.ek + goff)
        E0, Q0, C0 = local
        d = moved[1]
        b = np.asarray(shape.bounds)
        plo, phi = P.start.min(axis=0), P.start.max(axis=0)
        E = ObstacleEdges(E0.start + d, E0.end + d, E0.prev + d, E0.ring + ring0, E0.index, E0.start_index,
                          E0.end_index)
        # a·u < β against the base is a·(u - d) < β moved: β + a·d
        Q = Parallelograms(Q0.j, Q0.k + goff, Q0.a, Q0.b + Q0.a @ d, Q0.lo + d, Q0.hi + d)
        ob = self._counted(DenseObstacle(E, Q, b[:2] - phi, b[2:] - plo, goff))
        return ob, ContactSegments(C0.a + d, C0.b + d, C0.kind, C0.pj, C0.ek + goff)

    def _pair(self, P: PartEdges, base: Shape):
        """The base's obstacle edges, parallelograms and contacts with ``P``, numbered from 0 (None
        for pairs large enough to be made in chunks when asked, which are not kept)."""
        key = (id(P), base)
        got = self._pairs.get(key)
        if got is not None:
            self._pairs.move_to_end(key)
            return got
        rings = len(base.rings) if self.part_in_part else 1
        E = _edges_of(base, self.tol.position, True, rings, 0)
        if P.count * E.count > LARGE_PAIRS:
            return None
        Q = parallelograms(P, E, self.tol.position)
        got = (E, Q, contacts_in_blocks(P, E))
        self._pairs[key] = got
        self._pair_bytes += _pair_nbytes(got)
        while self._pair_bytes > PAIR_SHARE * self.max_bytes and len(self._pairs) > 1:
            _, gone = self._pairs.popitem(last=False)
            self._pair_bytes -= _pair_nbytes(gone)
        return got

    @staticmethod
    def _key(base: tuple, placed: tuple, n: int) -> tuple:
        """The cache key of ``placed[:n]``: its length and its last shape's identity, not every
        shape's (a tuple of n ids per query made each query cost the layout's size). Two prefixes
        that share both are told apart by comparing ``placed``, and one replaces the other."""
        return base + (n, id(placed[n - 1]) if n else 0)

    def _state(self, key, part: Shape, angle: float, container: Shape, placed: tuple[Shape, ...]) -> _State:
        base = (key, angle, container)  # objects, not ids: the cache keeps them alive
        k = self._key(base, placed, len(placed))
        got = self._states.get(k)
        # tuples of shapes compare by identity (Shape has no __eq__), at C speed
        if got is not None and got.placed == placed:
            self._states.move_to_end(k)
            self._used[k] = self.stats["queries"]
            return got
        # the latest state of this part on this container, if it is a prefix; else the longest cached one
        state = self._latest.get(base)
        if state is not None and not (len(state.placed) <= len(placed)
                                      and state.placed == placed[:len(state.placed)]):
            state = None
        if state is None:
            for n in range(len(placed) - 1, -1, -1):
                s = self._states.get(self._key(base, placed, n))
                if s is not None and s.placed == placed[:n]:
                    state = s
                    break
        P = self._part(key, part, angle)
        if state is None or len(placed) - len(state.placed) > REBUILD_LAG:
            # far behind: one vectorized pass over everything beats many small steps
            state = self._build(P, container, tuple(placed))
            self.stats["started"] += 1
        while len(state.placed) < len(placed):
            state = self._extend(P, container, state, placed[len(state.placed)])
            self._remember(base, state)
            self.stats["extended"] += 1
        self._remember(base, state)
        self._latest[base] = state
        return state

    def _remember(self, base, state: _State) -> None:
        k = self._key(base, state.placed, len(state.placed))
        old = self._states.pop(k, None)
        if old is not None:
            self._piece_bytes -= old.nbytes
            del old
        self._states[k] = state
        self._used[k] = self.stats["queries"]
        self._piece_bytes += state.nbytes
        while len(self._states) > 1 and (len(self._states) > self.max_states
                                         or self.cached_bytes() > self.max_bytes):
            oldest = next(iter(self._states))
            if self.stats["queries"] - self._used[oldest] < RECENT and len(self._states) <= self.max_states:
                # the working set (the states the last queries used) stays, over the bound if it
                # must: evicting it would rebuild it from nothing at the next query, over and over
                break
            _, gone = self._states.popitem(last=False)
            del self._used[oldest]
            self._piece_bytes -= gone.nbytes
            del gone  # its obstacles held by no other state go now, and their finalizers count them off
            self.stats["evicted"] += 1

    def cached_bytes(self) -> int:
        """What the cache holds: the cached states' pieces, the obstacles alive, the pairs kept."""
        return self._piece_bytes + self._obstacle_bytes[0] + self._pair_bytes

    def _counted(self, ob):
        n = ob.nbytes
        self._obstacle_bytes[0] += n
        weakref.finalize(ob, _count_off, self._obstacle_bytes, n)
        return ob

    def _build(self, P: PartEdges, container: Shape, placed: tuple[Shape, ...]) -> _State:
        """The state for ``placed`` from nothing, in one vectorized pass."""
        obs = [self._obstacle(P, container, False, 0, 0)]
        rings = len(container.rings)
        eps = self.tol.position
        plo, phi = P.start.min(axis=0), P.start.max(axis=0)
        Es, los, his = [], [], []
        for shp in placed:
            n = len(shp.rings) if self.part_in_part else 1
            Es.append(_edges_of(shp, eps, True, n, rings))
            b = np.asarray(shp.bounds)
            los.append(b[:2] - phi)
            his.append(b[2:] - plo)
            rings += n
        obs += [self._counted(o) for o in make_obstacles(P, Es, eps, los, his, obs[0].goff + obs[0].edges.count)]
        state = _State(tuple(placed), rings, obs, _boxes_of(obs), *self._empty())
        edges = ObstacleEdges(*(np.concatenate([getattr(o.edges, f) for o in obs]) for f in
                                ("start", "end", "prev", "ring", "index", "start_index", "end_index")))
        return self._add_pieces(P, container, state, contacts_in_blocks(P, edges), obs, per_obstacle=False)

    @staticmethod
    def _empty():
        z2 = np.zeros((0, 2))
        z5 = np.zeros((0, 3), dtype=np.int64)
        zb = np.zeros(0, dtype=bool)
        return z2, z2, z5, z5, z5, zb, zb, zb

    def _extend(self, P: PartEdges, container: Shape, state: _State, shape: Shape) -> _State:
        last = state.obstacles[-1]
        ob, own = self._placed_obstacle(P, shape, state.rings, last.goff + last.edges.count)
        rings = state.rings + (len(shape.rings) if self.part_in_part else 1)
        # 1. the old contact regions near the new obstacle, clipped by its parallelograms
        lo = np.minimum(state.p0, state.p1)
        hi = np.maximum(state.p0, state.p1)
        near = np.all(hi >= ob.lo, axis=1) & np.all(lo <= ob.hi, axis=1)
        # a piece has no crossing inside, so the part's containment relations, hence its feasibility,
        # are the same all along it, ends included: both ends found infeasible, it never holds a
        # placement, nor will its clipped remains. Dropped, the pieces follow the free space's
        # boundary instead of every contact the layout ever had (40 per placed part, 70 % dead).
        live = ~(state.bad0 & state.bad1)
        near &= live
        keep = ~near & live
        parts = [tuple(a[keep] for a in (state.p0, state.p1, state.lab, state.lab0, state.lab1, state.bad0,
                                         state.bad1, state.asked))]
        idx = np.nonzero(near)[0]
        ci, pi, Q = ob.candidates(lo[idx], hi[idx])
        if len(ci):
            C = ContactSegments(state.p0[idx], state.p1[idx], np.zeros(len(idx), dtype=int), idx, idx)
            F = free_intervals(C, Q, self.tol.position, ci, pi)
            src = idx[F.contact]
            d = state.p1[src] - state.p0[src]
            n0 = state.p0[src] + F.x0[:, None] * d
            n1 = state.p0[src] + F.x1[:, None] * d
            l0 = np.where((F.end0 < 0)[:, None], state.lab0[src], _clip_labels(Q, F, F.end0))
            l1 = np.where((F.end1 < 0)[:, None], state.lab1[src], _clip_labels(Q, F, F.end1))
            b0 = np.where(F.end0 < 0, state.bad0[src], False)
            b1 = np.where(F.end1 < 0, state.bad1[src], False)
            parts.append((n0, n1, state.lab[src], l0, l1, b0, b1, np.zeros(len(src), dtype=bool)))
        elif len(idx):
            parts.append(tuple(a[idx] for a in (state.p0, state.p1, state.lab, state.lab0, state.lab1,
                                                state.bad0, state.bad1, state.asked)))
        boxes = np.vstack([state.boxes, np.concatenate([ob.lo, ob.hi])[None, :]])
        merged = _State(state.placed + (shape,), rings, state.obstacles + [ob], boxes,
                        *(np.concatenate([p[i] for p in parts]) for i in range(8)))
        # 2. the new obstacle's own contacts, clipped by every parallelogram near them
        los, his = merged.boxes[:, :2], merged.boxes[:, 2:]
        meet = np.all(his >= ob.lo, axis=1) & np.all(los <= ob.hi, axis=1)
        nearby = [merged.obstacles[i] for i in np.nonzero(meet)[0]]
        return self._add_pieces(P, container, merged, own, nearby, per_obstacle=True)

    def _add_pieces(self, P, container, state: _State, C: ContactSegments, nearby, per_obstacle: bool) -> _State:
        """Contact regions of the contacts ``C`` (obstacle edges numbered globally), clipped by
        the parallelograms of ``nearby`` (through each obstacle's own tree, or one tree for all)."""
        wlo, whi = self._window(P, container)
        ok = np.all(np.maximum(C.a, C.b) >= wlo, axis=1) & np.all(np.minimum(C.a, C.b) <= whi, axis=1)
        C = C.take(ok)
        if C.count == 0:
            return state
        lo, hi = np.minimum(C.a, C.b), np.maximum(C.a, C.b)
        dense = [o for o in nearby if isinstance(o, DenseObstacle)]
        Qs, cis, pis, off = [], [], [], 0
        if dense and not per_obstacle:
            # one pass over everything: one sweep over all their parallelograms
            Q = concat_parallelograms([o.para for o in dense])
            ci, pi = box_pairs(lo, hi, Q)
            Qs, cis, pis, off = [Q], [ci], [pi], Q.count
        elif per_obstacle and len(dense) == len(nearby) > 1 and all(o.para.count <= TREE_FROM for o in dense):
            # the few parallelograms of each neighbour, asked in one call for all of them (a call
            # each was 7 calls a placement on shapes0). The pairs come by contact, not by obstacle,
            # but each contact's pairs in the same order (by parallelogram): free_intervals sorts
            # them by contact stably, so the pieces and the labels of their ends are the same
            Q = concat_parallelograms([o.para for o in dense])
            ci, pi = box_pairs(lo, hi, Q)
            Qs, cis, pis, off = [Q], [ci], [pi], Q.count
            nearby = []
        for o in nearby:
            if per_obstacle or not isinstance(o, DenseObstacle):
                ci, pi, Q = o.candidates(lo, hi)
                Qs.append(Q)
                cis.append(ci)
                pis.append(pi + off)
                off += Q.count
        Qall = concat_parallelograms(Qs)
        z = np.zeros(0, dtype=int)
        F = free_intervals(C, Qall, self.tol.position, np.concatenate(cis) if cis else z,
                           np.concatenate(pis) if pis else z)
        c = F.contact
        a = C.a[c]
        d = C.b[c] - a
        g = C.ek[c]
        j = C.pj[c]
        ve = C.kind[c] == 0
        lab = np.column_stack([np.where(ve, 0, 2), j, g])
        # a free interval ending at its contact segment's end: vertex on vertex
        seg0 = np.column_stack([np.where(ve, 2, 0), j, g])
        seg1 = np.column_stack([np.where(ve, 3, 1), j, g])
        l0 = np.where((F.end0 < 0)[:, None], seg0, _clip_labels(Qall, F, F.end0))
        l1 = np.where((F.end1 < 0)[:, None], seg1, _clip_labels(Qall, F, F.end1))
        n = F.count
        return _State(state.placed, state.rings, state.obstacles, state.boxes,
                      np.concatenate([state.p0, a + F.x0[:, None] * d]),
                      np.concatenate([state.p1, a + F.x1[:, None] * d]),
                      np.concatenate([state.lab, lab]), np.concatenate([state.lab0, l0]),
                      np.concatenate([state.lab1, l1]),
                      np.concatenate([state.bad0, np.zeros(n, dtype=bool)]),
                      np.concatenate([state.bad1, np.zeros(n, dtype=bool)]),
                      np.concatenate([state.asked, np.zeros(n, dtype=bool)]))

    @staticmethod
    def _owner(state: _State, g: int):
        """The obstacle holding global edge ``g``, and the edge's number in it (a binary search)."""
        i = bisect.bisect_right(state.obstacles, g, key=lambda o: o.goff) - 1
        ob = state.obstacles[i]
        return ob, g - ob.goff

    def _decode(self, P: PartEdges, state: _State, row) -> Contact:
        """A (q, j, g) label as a Contact in ObstacleSet.rings numbering."""
        q, j, g = (int(v) for v in row)
        ob, k = self._owner(state, g)
        E = ob.edges
        if q == 1:
            j = int(next_in_ring(P.ring)[j])
        if q in (0, 1):
            return Contact(ContactKind.VERTEX_EDGE, int(P.ring[j]), int(P.index[j]), int(E.ring[k]), int(E.index[k]))
        vertex = E.start_index[k] if q == 2 else E.end_index[k]
        return Contact(ContactKind.EDGE_VERTEX, int(P.ring[j]), int(P.index[j]), int(E.ring[k]), int(vertex))

    def _line(self, P: PartEdges, state: _State, row) -> tuple[np.ndarray, np.ndarray]:
        """The line of translations realizing contact (q, j, g): a base point and a direction."""
        q, j, g = (int(v) for v in row)
        ob, k = self._owner(state, g)
        E = ob.edges
        if q in (0, 1):  # part vertex j (q = 0) or j + 1 (q = 1) on obstacle edge k
            p = P.start[j] if q == 0 else P.end[j]
            return E.start[k] - p, E.end[k] - E.start[k]
        v = E.start[k] if q == 2 else E.end[k]  # obstacle vertex on part edge j
        return v - P.start[j], P.start[j] - P.end[j]

    # -- the query ---------------------------------------------------------------
    def allowed(self, container: Shape, placed: tuple[Shape, ...]) -> AllowedRegion:
        """The feasibility test against ``placed``: the last one of this container, extended if
        ``placed`` continues it (the constructive pass adds one part at a time), else anew."""
        placed = tuple(placed)
        last = self._allowed.get(container)
        n = 0 if last is None else len(last.obstacles.placed)
        if last is not None and n <= len(placed) and last.obstacles.placed == placed[:n]:
            got = last if n == len(placed) else last.extended(placed[n:])
        else:
            got = AllowedRegion(ObstacleSet(container, placed, self.part_in_part), self.tol)
        self._allowed[container] = got
        return got

    def _sweep_new(self, part: Shape, angle: float, state: _State, ends: np.ndarray,
                   allowed: AllowedRegion) -> None:
        """Test the zero-length pieces made since the last query, once, and mark the infeasible.

        The bottom-left search tests ends in x order up to the answer; an end right
        of it is tested only when the layout reaches it. Most of those ends are
        infeasible where nothing crosses to clip them: where the part would sit
        exactly on a placed copy of itself, the copy's own parallelograms only
        touch that translation (no boundary crosses another when two shapes
        coincide), and each contact through it keeps a zero-length piece there,
        ten per placed disc. Kept, they made the pieces, and each query's sort,
        grow with the layout's width (8,000 of 13,000 pieces after 800 discs,
        6 of them feasible); tested once, the dead are dropped at the next
        extension. The marks are the same the search would make later
        (feasibility only shrinks), so answers do not change. Asking every new
        end instead kept a third fewer pieces on discs, but made a 2,000-vertex
        pair 4x slower and bigger.
        """
        new = np.flatnonzero(~state.asked & ~(state.bad0 & state.bad1))
        state.asked[new] = True  # looked at once, whatever their length
        # points only: the pathology is theirs, and asking every end of a 2,000-vertex part's
        # pieces cost 4x the time and memory that part pair had needed
        d = state.p1[new] - state.p0[new]
        new = new[np.abs(d).max(axis=1) <= self.tol.position]
        if len(new) == 0:
            return
        n = len(state.p0)
        ask = np.concatenate([new[~state.bad0[new]], n + new[~state.bad1[new]]])
        if len(ask):
            ok = allowed.contains(part, angle, ends[ask], exact=False)  # only its rejections are used
            self.stats["swept"] += len(ask)
            no = ask[~ok]
            state.bad0[no[no < n]] = True
            state.bad1[no[no >= n] - n] = True

    def bottom_left(self, key, part: Shape, angle: float, container: Shape,
                    placed: tuple[Shape, ...], allowed: AllowedRegion | None = None) -> FreeVertex | None:
        """The feasible free double contact of least x, then least y, of ``part``'s reference point."""
        self.stats["queries"] += 1
        state = self._state(key, part, angle, container, tuple(placed))
        P = self._part(key, part, angle)
        wlo, whi = self._window(P, container)
        if np.any(wlo > whi):
            return None
        ends = np.concatenate([state.p0, state.p1])
        n = len(state.p0)
        # an end outside the window puts the part's box past the container's by more than the slack,
        # past the overlap allowance: infeasible, forever. Marked so, the pieces it ends are dropped
        # once their other end fails too (a contact across the window's edge, left live because its
        # outer end was never asked, kept 20 pieces per placed part at the orientation that lost)
        win = ((ends[:, 0] >= wlo[0]) & (ends[:, 0] <= whi[0])) & ((ends[:, 1] >= wlo[1]) & (ends[:, 1] <= whi[1]))
        state.bad0 |= ~win[:n]
        state.bad1 |= ~win[n:]
        if allowed is None:
            allowed = self.allowed(container, tuple(placed))
        self._sweep_new(part, angle, state, ends, allowed)
        bad = np.concatenate([state.bad0, state.bad1])
        inside = ~bad
        cand = np.nonzero(inside)[0]
        if len(cand) == 0:
            return None
        order = cand[np.lexsort((ends[cand, 1], ends[cand, 0]))]
        tol = self.tol.position
        while True:
            best = self._first_feasible(part, angle, state, ends, order, allowed)
            if best is None:
                return None
            f = best % n
            r1, r2 = state.lab[f], (state.lab0[f] if best < n else state.lab1[f])
            x, y = _exact_double_contact(self._line(P, state, r1), self._line(P, state, r2), ends[best], 16 * tol)
            # the first stage of the test passed; the checker's rule decides (feasibility.settle)
            u = allowed.settle(part, angle, (x, y))
            if u is not None:
                c1, c2 = self._decode(P, state, r1), self._decode(P, state, r2)
                return FreeVertex(u[0], u[1], (c1, c2), angle)
            # not marked infeasible for good: the piece's other points may still pass; the ends
            # the search rejected on the way are not asked again
            bad = np.concatenate([state.bad0, state.bad1])
            order = order[(order != best) & ~bad[order]]

    def _first_feasible(self, part, angle, state: _State, ends, order, allowed):
        """The least (x, then y within tol) end of ``order`` that passes the first stage of the
        feasibility test, marking the ends it rejects; None if none does."""
        n = len(state.p0)
        tol = self.tol.position
        best = None
        i = 0
        chunk = 8
        while i < len(order) and best is None:
            sel = order[i:i + chunk]
            ok = allowed.contains(part, angle, ends[sel], exact=False)
            self.stats["feasibility_tests"] += len(sel)
            for e, good in zip(sel, ok):
                if not good:
                    (state.bad0 if e < n else state.bad1)[e % n] = True
                elif best is None:
                    best = e
                elif ends[e, 0] <= ends[best, 0] + tol and ends[e, 1] < ends[best, 1]:
                    best = e  # the same x within tol, lower
            i += len(sel)
            chunk = min(64, chunk * 2)
        if best is None:
            return None
        # the same x within tol, lower: only the untested candidates below the best can be that,
        # lowest first (a column of parts has hundreds at one x; testing them all, feasible ones
        # again at every query, made each placement cost the column's height)
        rest = order[i:]
        rest = rest[(ends[rest, 0] <= ends[best, 0] + tol) & (ends[rest, 1] < ends[best, 1])]
        rest = rest[np.argsort(ends[rest, 1], kind="stable")]
        j, chunk = 0, 8
        while j < len(rest):
            sel = rest[j:j + chunk]
            ok = allowed.contains(part, angle, ends[sel], exact=False)
            self.stats["feasibility_tests"] += len(sel)
            good = np.flatnonzero(ok)
            for e in sel[:good[0] if len(good) else len(sel)]:
                (state.bad0 if e < n else state.bad1)[e % n] = True
            if len(good):
                best = sel[good[0]]
                break
            j += len(sel)
            chunk = min(64, chunk * 2)
        return best


def _pair_nbytes(pair) -> int:
    E, Q, C = pair
    arrays = (E.start, E.end, E.prev, E.ring, E.index, E.start_index, E.end_index, Q.j, Q.k, Q.a, Q.b, Q.lo, Q.hi,
              C.a, C.b, C.kind, C.pj, C.ek)
    return sum(a.nbytes for a in arrays) + OBJECT_BYTES


def _boxes_of(obstacles: list) -> np.ndarray:
    return np.array([np.concatenate([o.lo, o.hi]) for o in obstacles]).reshape(-1, 4)


def _count_off(counter: list, n: int) -> None:
    counter[0] -= n


def _clip_labels(Q: Parallelograms, F, code: np.ndarray) -> np.ndarray:
    """(q, j, g) of the parallelogram sides that end free intervals (rows with code >= 0)."""
    out = np.zeros((len(code), 3), dtype=np.int64)
    m = code >= 0
    if m.any():
        row, q = np.divmod(code[m], 4)
        pair = F.pair_parallelogram[row]
        out[m] = np.column_stack([q, Q.j[pair], Q.k[pair]])
    return out


def _exact_double_contact(line1, line2, approx, reach):
    """The double contact recomputed from its two contacts' lines (clipping rounds twice).

    Falls back to ``approx`` where the lines are parallel or the intersection
    is farther than ``reach`` from it (a degenerate label).
    """
    (b1, d1), (b2, d2) = line1, line2
    den = d1[0] * d2[1] - d1[1] * d2[0]
    if abs(den) <= 1e-12 * np.hypot(*d1) * np.hypot(*d2):
        return float(approx[0]), float(approx[1])
    t = ((b2[0] - b1[0]) * d2[1] - (b2[1] - b1[1]) * d2[0]) / den
    u = b1 + t * d1
    if np.hypot(*(u - approx)) > reach:
        return float(approx[0]), float(approx[1])
    return float(u[0]), float(u[1])
