"""Edges, contacts and contact segments at a fixed angle (ALGORITHM.md §2, paper §2).

Orientation convention used by the whole solver: every edge of the part has
the part's material on its left (outer ring counter-clockwise, holes
clockwise); every edge of the obstacle set has the *free side* on its left
(the container's rings as they are, the placed parts' rings reversed). With
that, a contact is worth computing only where the part lies locally on the
obstacle edge's free side (the "direction between" test of reduced
convolutions); the rest cannot bound the free space and are pruned.
"""

from __future__ import annotations

import weakref
from dataclasses import dataclass

import numpy as np

from ..geometry import Shape, roll_rows, rotation_matrix
from . import compiled
from .types import ObstacleSet

__all__ = ["PartEdges", "ObstacleEdges", "ContactSegments", "part_edges", "obstacle_edges", "contact_segments"]

#: relative slack of the orientation tests: keeping a redundant contact is
#: harmless, pruning a needed one is not, so degenerate (collinear) cases stay
_CROSS_SLACK = 1e-9


#: edges shorter than this share of the position tolerance are repeated vertices. Not the
#: tolerance itself: on a 1e9 mm sheet the tolerance (1e-9 of the diameter) is longer than a
#: small part's edges, and they must stay (the corpus case dxf-sheet-1e9).
_REPEATED = 1e-6

#: what the numpy contact_segments costs, in seconds: a call, and per (part edge, obstacle edge) pair
#: (measured: 45 us for 6 x 20 edges, 140 us for 20 x 400, 3.3 ms for 40 x 2,000)
COST_FIXED = 4.5e-5
COST_PER_PAIR = 4e-8


def _dedupe(ring: np.ndarray, eps: float) -> tuple[np.ndarray, np.ndarray]:
    """Drop repeated consecutive vertices (zero-length edges); also the kept vertices' indices."""
    orig = np.arange(len(ring))
    keep = np.hypot(*(roll_rows(ring, -1) - ring).T) > _REPEATED * eps
    return ring[keep], orig[keep]


@dataclass(frozen=True, eq=False)
class PartEdges:
    """The rotated part: vertex i of ring r goes to edge i (from vertex i to i+1)."""

    start: np.ndarray  # (m, 2) vertex I_j, also the start of edge j
    end: np.ndarray  # (m, 2) vertex I_{j+1}
    prev: np.ndarray  # (m, 2) vertex I_{j-1}
    ring: np.ndarray  # (m,) ring number (0 = outer)
    index: np.ndarray  # (m,) index of the vertex in its ring (as given, before de-duplication)

    @property
    def count(self) -> int:
        return len(self.start)


@dataclass(frozen=True, eq=False)
class ObstacleEdges:
    """Obstacle edges oriented with the free side on the left."""

    start: np.ndarray  # (n, 2)
    end: np.ndarray  # (n, 2)
    prev: np.ndarray  # (n, 2) the vertex before ``start`` in traversal order
    ring: np.ndarray  # (n,) ring number in ObstacleSet.rings
    index: np.ndarray  # (n,) original index of the edge's first vertex in its ring
    start_index: np.ndarray  # (n,) original index of the vertex ``start``
    end_index: np.ndarray  # (n,) original index of the vertex ``end``

    @property
    def count(self) -> int:
        return len(self.start)


def part_edges(part: Shape, angle: float, eps: float) -> PartEdges:
    R = rotation_matrix(angle)
    starts, ends, prevs, rings, idx = [], [], [], [], []
    for r, ring in enumerate(part.rings):
        ring, keep_idx = _dedupe(ring, eps)
        if len(ring) < 3:
            continue
        pts = ring @ R.T
        starts.append(pts)
        ends.append(roll_rows(pts, -1))
        prevs.append(roll_rows(pts, 1))
        rings.append(np.full(len(pts), r))
        idx.append(keep_idx)
    if not starts:
        z = np.zeros((0, 2))
        zi = np.zeros(0, dtype=int)
        return PartEdges(z, z, z, zi, zi)
    return PartEdges(
        np.concatenate(starts), np.concatenate(ends), np.concatenate(prevs),
        np.concatenate(rings), np.concatenate(idx),
    )


def _ring_edges(ring: np.ndarray, eps: float, reverse: bool):
    """One ring's edges with the free side on the left (``reverse`` for placed parts)."""
    ring, orig = _dedupe(ring, eps)
    if len(ring) < 3:
        return None
    if not reverse:
        return ring, roll_rows(ring, -1), roll_rows(ring, 1), orig, orig, roll_rows(orig, -1)
    # reversed traversal: edge i (v_i -> v_{i+1}) is walked v_{i+1} -> v_i
    return roll_rows(ring, -1), ring, roll_rows(ring, -2), orig, roll_rows(orig, -1), orig


#: per placed shape (by identity, while it lives): its oriented ring edges
_EDGE_CACHE: "weakref.WeakKeyDictionary[Shape, dict]" = weakref.WeakKeyDictionary()


def _shape_edges(shape: Shape, eps: float, reverse: bool, rings_used: int):
    key = (eps, reverse, rings_used)
    per = _EDGE_CACHE.get(shape)
    if per is None:
        per = {}
        _EDGE_CACHE[shape] = per
    got = per.get(key)
    if got is None:
        got = [_ring_edges(r, eps, reverse) for r in shape.rings[:rings_used]]
        per[key] = got
    return got


def obstacle_edges(obstacles: ObstacleSet, eps: float) -> ObstacleEdges:
    """Every obstacle edge, free side on the left, rings numbered as ``ObstacleSet.rings``.

    A placed part's edges are computed once per shape object and reused by
    every later query that has it among its obstacles (the nesting asks one
    query per placement, each with all the parts placed so far).
    """
    groups = []
    if obstacles.container is not None:
        groups.append((obstacles.container, False, len(obstacles.container.rings)))
    for p in obstacles.placed:
        groups.append((p, True, len(p.rings) if obstacles.part_in_part else 1))
    starts, ends, prevs, rings, idx, sidx, eidx = [], [], [], [], [], [], []
    r = 0
    for shape, reverse, used in groups:
        for got in _shape_edges(shape, eps, reverse, used):
            if got is not None:
                s_, e_, p_, ix, si, ei = got
                starts.append(s_)
                ends.append(e_)
                prevs.append(p_)
                rings.append(np.full(len(s_), r))
                idx.append(ix)
                sidx.append(si)
                eidx.append(ei)
            r += 1
    if not starts:
        z = np.zeros((0, 2))
        zi = np.zeros(0, dtype=int)
        return ObstacleEdges(z, z, z, zi, zi, zi, zi)
    return ObstacleEdges(*(np.concatenate(a) for a in (starts, ends, prevs, rings, idx, sidx, eidx)))


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]


def _geq0(c: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``cross >= 0`` with a slack relative to the two vectors' lengths."""
    scale = np.hypot(a[..., 0], a[..., 1]) * np.hypot(b[..., 0], b[..., 1])
    return c >= -_CROSS_SLACK * scale


@dataclass(frozen=True, eq=False)
class ContactSegments:
    """Contact segments ``[a, b]`` of the translations realizing each contact.

    ``kind`` 0 = vertex-edge (part vertex ``pj`` on obstacle edge ``ek``),
    1 = edge-vertex (obstacle vertex ``ek`` - the start of obstacle edge
    ``ek`` - on part edge ``pj``).
    """

    a: np.ndarray  # (c, 2)
    b: np.ndarray  # (c, 2)
    kind: np.ndarray  # (c,) 0 or 1
    pj: np.ndarray  # (c,) part vertex / edge number in PartEdges
    ek: np.ndarray  # (c,) obstacle edge number in ObstacleEdges (EV: its start vertex)

    @property
    def count(self) -> int:
        return len(self.a)

    def take(self, sel) -> "ContactSegments":
        return ContactSegments(self.a[sel], self.b[sel], self.kind[sel], self.pj[sel], self.ek[sel])


def contact_segments(P: PartEdges, E: ObstacleEdges) -> ContactSegments:
    """Every contact that can bound the free space, with its contact segment.

    Answered by the compiled kernel once it is ready (compiled.py), bit for bit the same as by
    numpy."""
    if P.count == 0 or E.count == 0:
        z = np.zeros((0, 2))
        zi = np.zeros(0, dtype=int)
        return ContactSegments(z, z, zi, zi, zi)
    if compiled.ready(COST_FIXED + COST_PER_PAIR * P.count * E.count):
        return _contact_segments_compiled(P, E)
    return _contact_segments_numpy(P, E)


def _contact_segments_compiled(P: PartEdges, E: ObstacleEdges) -> ContactSegments:
    f = compiled.floats
    return ContactSegments(*compiled.kernels().contact_segments(f(P.start), f(P.end), f(P.prev), f(E.start), f(E.end),
                                                                f(E.prev), _CROSS_SLACK))


def _contact_segments_numpy(P: PartEdges, E: ObstacleEdges) -> ContactSegments:
    p_in = P.start - P.prev  # incoming direction at part vertex j
    p_out = P.end - P.start  # outgoing direction = part edge j
    e_dir = E.end - E.start  # obstacle edge k
    e_in = E.start - E.prev  # incoming direction at obstacle vertex (start of edge k)

    # vertex-edge: part vertex j convex, and edge k's direction between the part's edges at j
    conv_p = _geq0(_cross(p_in, p_out), p_in, p_out)
    d_e = e_dir[None, :, :]
    c1 = _cross(d_e, p_out[:, None, :])
    c2 = _cross(p_in[:, None, :], d_e)
    ve = (
        conv_p[:, None]
        & _geq0(c1, d_e, p_out[:, None, :])
        & _geq0(c2, p_in[:, None, :], d_e)
    )
    j_ve, k_ve = np.nonzero(ve)
    a_ve = E.start[k_ve] - P.start[j_ve]
    b_ve = E.end[k_ve] - P.start[j_ve]

    # edge-vertex: obstacle vertex (free region reflex there = obstacle material convex),
    # the obstacle material cone inside the closed right half-plane of part edge j
    conv_e = _geq0(-_cross(e_in, e_dir), e_in, e_dir)
    d_p = p_out[:, None, :]
    c3 = -_cross(d_p, -e_in[None, :, :])
    c4 = -_cross(d_p, e_dir[None, :, :])
    ev = conv_e[None, :] & _geq0(c3, d_p, e_in[None, :, :]) & _geq0(c4, d_p, e_dir[None, :, :])
    j_ev, k_ev = np.nonzero(ev)
    a_ev = E.start[k_ev] - P.start[j_ev]
    b_ev = E.start[k_ev] - P.end[j_ev]

    return ContactSegments(
        np.concatenate([a_ve, a_ev]),
        np.concatenate([b_ve, b_ev]),
        np.concatenate([np.zeros(len(j_ve), dtype=int), np.ones(len(j_ev), dtype=int)]),
        np.concatenate([j_ve, j_ev]),
        np.concatenate([k_ve, k_ev]),
    )


def same_contacts(c: ContactSegments, d: ContactSegments) -> bool:
    """Bit for bit the same contacts in the same order, signed zeros included (the kernel's and
    numpy's, for the self-test and the tests)."""
    return compiled.same_bits(*((getattr(c, f), getattr(d, f)) for f in ("a", "b", "kind", "pj", "ek")))


def self_test_case(tol: float) -> tuple[PartEdges, ObstacleEdges]:
    """The kernels' self-tests' small case: an L turned a little, among a square and a frame with a
    hole in a sheet (contacts of both kinds, parallelograms and free intervals of every sort)."""
    part = Shape(np.array([(0, 0), (2, 0), (2, 1), (1, 1), (1, 2), (0, 2)], dtype=float))
    framed = Shape(Shape.rectangle(3, 0.5, 5, 3.5).outer, (Shape.rectangle(3.75, 1.5, 4.25, 2.5).outer,))
    obstacles = ObstacleSet(Shape.rectangle(0, 0, 6, 4), (Shape.rectangle(2, 0, 3, 1.5), framed), True)
    return part_edges(part, 0.3, tol), obstacle_edges(obstacles, tol)


def self_test() -> bool:
    """Does the compiled kernel answer the small case as numpy does, bit for bit?"""
    P, E = self_test_case(1e-6)
    a = _contact_segments_numpy(P, E)
    return a.count > 0 and (a.kind == 1).any() and same_contacts(a, _contact_segments_compiled(P, E))
