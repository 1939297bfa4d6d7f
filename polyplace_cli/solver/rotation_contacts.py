"""Contacts under rotation and their constraints as cs forms (ALGORITHM.md §2, §3, §5, §6).

For a contact C the placements are parametrized by ``(θ, ξ)``:

    u(θ, ξ) = U0 + R_θ U1 + ξ (e + R_θ f)

- vertex–edge ``(I_J, [A, B])``: ``U0 = A, U1 = −I_J, e = B − A, f = 0``;
- edge–vertex ``(E_S, [A, B])`` with A, B on I: ``U0 = E_S, U1 = −A, e = 0, f = −(B − A)``.

For another edge pair ``(j, k)`` write ``v = u − E_k + R_θ I_j = s d − t w`` with
``d = E_{k+1} − E_k`` and ``w = R_θ (I_{j+1} − I_j)``; the pair collides where
``0 < s, t < 1``, i.e. with ``D = d × w`` and ``σ = sign D``:

    σ (P_q(θ) + ξ Q_q(θ)) > τ_q,   q = 0..3

``(P_0, Q_0) = v × w``, ``(P_1, Q_1) = D − v × w``, ``(P_2, Q_2) = v × d``,
``(P_3, Q_3) = D − v × d``, every P, Q a cs form. ``τ`` is the position
tolerance times the length of the edge the distance is measured against, so
the forbidden parallelogram is shrunk by exactly ``tol.position`` on each side
(crossings shallower than that are touching). The side where constraint q is
tight is the double contact of C with: q = 0 ``(E_k, i_j)``, q = 1
``(E_{k+1}, i_j)``, q = 2 ``(I_j, e_k)``, q = 3 ``(I_{j+1}, e_k)``.

Which contacts are worth computing (the "direction between" test of §2): a
vertex–edge contact needs the part's material cone at I_J convex and on the
free side of e_k; an edge–vertex contact needs the obstacle's material cone at
E_S convex and outside the part's edge. Under rotation each holds on an arc of
θ, the intersection of two half-circles ``cs(θ) >= 0``.

Locality (§6): only obstacle edges within reach of the part while the contact
holds (the box of the contact's obstacle feature grown by the part's radius
about the contact point, any rotation) can forbid anything; an STRtree finds
them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
import shapely

from ..geometry import Shape, Tolerance
from .trig import TWO_PI
from .types import Contact, ContactKind, ObstacleSet

__all__ = ["RingTable", "ContactData", "ContactBuilder"]


def _segment_box(A, B, r: float) -> tuple[float, float, float, float]:
    """The box of segment AB grown by ``r``: where a part of that reach about a point of AB can be."""
    return (min(A[0], B[0]) - r, min(A[1], B[1]) - r, max(A[0], B[0]) + r, max(A[1], B[1]) + r)


def _frozen(a: np.ndarray) -> np.ndarray:
    """``a``, read-only: contacts share views of it."""
    a.flags.writeable = False
    return a


def _valid_forms(u0, v0, u1, v1) -> np.ndarray:
    """The direction test's two cs forms, ``[[u0·v0, u0×v0, 0], [u1·v1, u1×v1, 0]]``, for arrays of
    vectors broadcast against each other: ``(..., 2, 3)``."""
    first, second = (_dot(u0, v0), _cross(u0, v0)), (_dot(u1, v1), _cross(u1, v1))
    out = np.zeros(np.broadcast_shapes(first[0].shape, second[0].shape) + (2, 3))
    out[..., 0, 0], out[..., 0, 1] = first
    out[..., 1, 0], out[..., 1, 1] = second
    return out


#: how far past a range a direction-test arc computed in numpy may end and still be kept: far past
#: the rounding between numpy's and the math module's angles (ContactData.arcs), and the tolerances
ARC_MARGIN = 1e-6


def _arcs_may_meet(valid: np.ndarray, angle_range, margin: float) -> np.ndarray | None:
    """For direction-test forms ``valid`` (``(..., 2, 3)``, as ContactData.valid): may the arc where
    the test holds (ContactData.arcs) meet ``angle_range``? None for no range or a full turn (every
    arc meets it). The arcs as ContactData.arcs makes them, in numpy, kept ``margin`` wider: a
    contact dropped here has no arc in the range."""
    if angle_range is None:
        return None
    lo, hi = float(angle_range[0]), float(angle_range[1])
    if hi - lo >= TWO_PI - margin:
        return None
    phi0 = np.arctan2(valid[..., 0, 1], valid[..., 0, 0])
    phi1 = np.arctan2(valid[..., 1, 1], valid[..., 1, 0])
    d = phi1 - phi0
    delta = d - TWO_PI * np.round(d / TWO_PI)  # math.remainder's, to rounding
    start = np.where(delta >= 0, phi1, phi0) - math.pi / 2
    length = np.where(delta >= 0, math.pi - delta, math.pi + delta)
    first = lo + np.mod(start - lo, TWO_PI)  # the arc's first start at or past lo
    return (length >= -margin) & ((first <= hi + margin)
                                  | (first - TWO_PI + np.maximum(length, 0.0) >= lo - margin))


def _cross(u, v):
    return u[..., 0] * v[..., 1] - u[..., 1] * v[..., 0]


def _dot(u, v):
    return u[..., 0] * v[..., 0] + u[..., 1] * v[..., 1]


class RingTable:
    """Vertices of several rings numbered globally, with each one's ring, local index, neighbours."""

    def __init__(self, rings, signs=None, eps: float = 0.0):
        signs = [1.0] * len(rings) if signs is None else list(signs)
        pts, ring, local, nxt, prv, sign = [], [], [], [], [], []
        base = 0
        for ri, r in enumerate(rings):
            r = np.asarray(r, dtype=float)
            orig = np.arange(len(r))
            # repeated consecutive vertices make zero-length edges: drop them, keep the original numbering
            keep = np.hypot(*(np.roll(r, -1, axis=0) - r).T) > eps
            r, orig = r[keep], orig[keep]
            k = len(r)
            if k < 3:
                continue
            pts.append(r)
            ring.extend([ri] * k)
            local.extend(orig)
            nxt.extend(base + (np.arange(k) + 1) % k)
            prv.extend(base + (np.arange(k) - 1) % k)
            sign.extend([signs[ri]] * k)
            base += k
        self.points = np.concatenate(pts) if pts else np.zeros((0, 2))
        self.ring = np.asarray(ring, dtype=int)
        self.local = np.asarray(local, dtype=int)
        self.next = np.asarray(nxt, dtype=int)
        self.prev = np.asarray(prv, dtype=int)
        # +1: the ring's forbidden material on the left of its edges, -1: on the right
        self.sign = np.asarray(sign, dtype=float)

    def __len__(self):
        return len(self.points)


@dataclass(eq=False)
class ContactData:
    """One contact with its parametrization, validity arc and reach."""

    contact: Contact
    U0: np.ndarray
    U1: np.ndarray
    e: np.ndarray
    f: np.ndarray
    valid: np.ndarray  # (2, 3): both cs forms >= 0 where the contact is worth computing
    convex: bool
    box: tuple[float, float, float, float]
    x_lower: float  # a lower bound of the placed part's max x over every placement of the contact
    part_vertex: int  # global index: the part vertex (vertex-edge) or the part edge's first vertex
    obstacle_vertex: int  # global index: the obstacle edge's first vertex (vertex-edge) or the obstacle vertex

    def position(self, theta, xi):
        """``u(θ, ξ)`` for arrays ``theta``, ``xi`` of one shape: ``(..., 2)``."""
        theta = np.asarray(theta, dtype=float)
        xi = np.asarray(xi, dtype=float)
        c, s = np.cos(theta), np.sin(theta)
        rx = lambda v: c * v[0] - s * v[1]  # noqa: E731
        ry = lambda v: s * v[0] + c * v[1]  # noqa: E731
        x = self.U0[0] + rx(self.U1) + xi * (self.e[0] + rx(self.f))
        y = self.U0[1] + ry(self.U1) + xi * (self.e[1] + ry(self.f))
        return np.stack([x, y], axis=-1)

    def arcs(self, lo: float, hi: float, atol: float) -> list[tuple[float, float]]:
        """The angle intervals within ``[lo, hi]`` where the contact passes the direction test.

        Over a full turn the arc is returned whole, starting in ``[lo, lo + 2π)``
        and possibly ending past ``hi``: angles are periodic, and cutting an arc
        at an arbitrary origin would only split its faces.
        """
        if not self.convex:
            return []
        phi = [math.atan2(self.valid[i, 1], self.valid[i, 0]) for i in range(2)]
        delta = math.remainder(phi[1] - phi[0], TWO_PI)
        if delta >= 0:
            start, length = phi[1] - math.pi / 2, math.pi - delta
        else:
            start, length = phi[0] - math.pi / 2, math.pi + delta
        if length < -atol:
            return []
        length = max(length, 0.0)
        if hi - lo >= TWO_PI - atol:
            start = lo + (start - lo) % TWO_PI
            return [(start, start + length)]
        out = []
        k0 = math.floor((lo - start) / TWO_PI) - 1
        for k in range(k0, k0 + 4):
            a = start + k * TWO_PI
            b = a + length
            a2, b2 = max(a, lo), min(b, hi)
            if b2 >= a2 - atol and b >= lo - atol and a <= hi + atol:
                out.append((a2, max(a2, b2)))
        return out


class ContactBuilder:
    """Every contact of a part against an obstacle set, and the constraints of each."""

    def __init__(self, part: Shape, obstacles: ObstacleSet, tol: Tolerance):
        self.part = part
        self.obstacles = obstacles
        self.tol = tol
        self.P = RingTable(part.rings, eps=tol.position)
        n_container = len(obstacles.container.rings) if obstacles.container is not None else 0
        rings = obstacles.rings
        # container: material (allowed) on the left, forbidden on the right; placed parts: forbidden on the left
        signs = [-1.0] * n_container + [1.0] * (len(rings) - n_container)
        self.E = RingTable(rings, signs, eps=tol.position)
        P, E = self.P, self.E
        self.pw = P.points[P.next] - P.points  # part edge vectors
        self.ed = E.points[E.next] - E.points  # obstacle edge vectors
        # reach of the part about each of its vertices and edges
        diff = P.points[:, None, :] - P.points[None, :, :]
        rv = np.sqrt((diff**2).sum(-1)).max(axis=1) if len(P) else np.zeros(0)
        self.reach_vertex = rv
        self.reach_edge = np.maximum(rv, rv[P.next])
        self._lines = shapely.linestrings(np.stack([E.points, E.points[E.next]], axis=1)) if len(E) else None
        self._tree = shapely.STRtree(self._lines) if len(E) else None
        # how far each part edge reaches from each part vertex: max over the edge's two ends
        dd = np.sqrt((diff**2).sum(-1)) if len(P) else np.zeros((0, 0))
        self._edge_reach = np.maximum(dd, dd[:, P.next]) if len(P) else dd  # [vertex, edge]
        # how close each part edge comes to each part vertex and to each part edge (the inner radius of
        # the annulus the placed edge sweeps about the contact point)
        if len(P):
            plines = shapely.linestrings(np.stack([P.points, P.points[P.next]], axis=1))
            self._vertex_edge_min = shapely.distance(shapely.points(P.points)[:, None], plines[None, :])
            self._edge_edge_min = shapely.distance(plines[:, None], plines[None, :])
        else:
            self._vertex_edge_min = self._edge_edge_min = np.zeros((0, 0))
        self._outer = part.outer

    # -- contacts ----------------------------------------------------------------
    def contacts(self, angle_range: tuple[float, float] | None = None, atol: float = 0.0) -> list[ContactData]:
        """Every contact that passes the convexity test, vertex–edge ones first (part vertex, then
        obstacle edge), then edge–vertex ones (obstacle vertex, then part edge).

        Their arrays are made for all at once and each contact holds read-only views of them (a
        question on a sheet of 130,000 contacts spent a second making them one at a time).

        ``angle_range`` ``(lo, hi)``: only the contacts whose direction-test arc may meet it (wider
        by a margin past rounding and the angle tolerance ``atol``), in the same order: the others
        have no arcs there (:meth:`ContactData.arcs` is empty) and would only be made to be dropped
        (a 360-gon beside three placed copies, asked over its period of one degree: 6,860 of 781,920)."""
        P, E = self.P, self.E
        out: list[ContactData] = []
        if len(E) == 0:
            return out
        pp, ep = P.points, E.points
        # vertex-edge: part material cone convex at I_J
        turn_p = _cross(pp - pp[P.prev], pp[P.next] - pp)
        Js = np.flatnonzero(turn_p > 0)
        ed = self.ed
        n = -E.sign[:, None] * np.stack([-ed[:, 1], ed[:, 0]], axis=1)  # the free side of each e_k
        A = _frozen(ep.copy())
        d = _frozen(ed.copy())
        B = A + d
        neg_p = _frozen(-pp)
        zero = _frozen(np.zeros(2))
        if len(Js):
            gp, gn = pp[P.prev[Js]] - pp[Js], pp[P.next[Js]] - pp[Js]
            valid = _frozen(_valid_forms(gp[:, None], n[None], gn[:, None], n[None]))
            r = self.reach_vertex[Js][:, None]
            lo_x, lo_y = np.minimum(A[:, 0], B[:, 0]), np.minimum(A[:, 1], B[:, 1])
            hi_x, hi_y = np.maximum(A[:, 0], B[:, 0]), np.maximum(A[:, 1], B[:, 1])
            boxes = np.stack([lo_x - r, lo_y - r, hi_x + r, hi_y + r], axis=-1).tolist()
            x_lower = lo_x.tolist()
            e_ring, e_local = E.ring.tolist(), E.local.tolist()
            meets = _arcs_may_meet(valid, angle_range, ARC_MARGIN + 4 * atol)
            for a, J in enumerate(Js.tolist()):
                ring, local, row, box = int(P.ring[J]), int(P.local[J]), valid[a], boxes[a]
                for k in (range(len(E)) if meets is None else np.flatnonzero(meets[a]).tolist()):
                    c = Contact(ContactKind.VERTEX_EDGE, ring, local, e_ring[k], e_local[k])
                    out.append(ContactData(c, A[k], neg_p[J], d[k], zero, row[k], True, tuple(box[k]), x_lower[k],
                                           J, k))
        # edge-vertex: obstacle forbidden cone convex at E_S
        turn_e = E.sign * _cross(ep - ep[E.prev], ep[E.next] - ep)
        Ss = np.flatnonzero(turn_e > 0)
        if len(Ss):
            pw = self.pw
            m = np.stack([pw[:, 1], -pw[:, 0]], axis=1)  # the part's exterior side of each edge
            gp, gn = ep[E.prev[Ss]] - ep[Ss], ep[E.next[Ss]] - ep[Ss]
            valid = _frozen(_valid_forms(m[None], gp[:, None], m[None], gn[:, None]))
            neg_w = _frozen(-pw)
            r = self.reach_edge
            p_ring, p_local = P.ring.tolist(), P.local.tolist()
            meets = _arcs_may_meet(valid, angle_range, ARC_MARGIN + 4 * atol)
            for a, S in enumerate(Ss.tolist()):
                ex, ey = float(ep[S, 0]), float(ep[S, 1])
                boxes = np.stack([ex - r, ey - r, ex + r, ey + r], axis=-1).tolist()
                ring, local, row = int(E.ring[S]), int(E.local[S]), valid[a]
                for t in (range(len(P)) if meets is None else np.flatnonzero(meets[a]).tolist()):
                    c = Contact(ContactKind.EDGE_VERTEX, p_ring[t], p_local[t], ring, local)
                    out.append(ContactData(c, A[S], neg_p[t], zero, neg_w[t], row[t], True, tuple(boxes[t]), ex,
                                           t, S))
        return out

    def restricted(self, cd: ContactData, a: float, b: float) -> ContactData:
        """Vertex–edge contact ``cd`` on the part ``ξ ∈ [a, b]`` of its obstacle edge only (its ξ
        renumbered from 0 to 1 there; its reach box shrunk with it)."""
        A = cd.U0 + a * cd.e
        e = (b - a) * cd.e
        B = A + e
        return replace(cd, U0=A, e=e, box=_segment_box(A, B, float(self.reach_vertex[cd.part_vertex])),
                       x_lower=float(min(A[0], B[0])))

    # -- labels ----------------------------------------------------------------
    def label(self, j: int, k: int, q: int) -> Contact:
        """The contact that holds where constraint q of pair (part edge j, obstacle edge k) is tight."""
        P, E = self.P, self.E
        if q == 0 or q == 1:
            s = k if q == 0 else int(E.next[k])
            return Contact(ContactKind.EDGE_VERTEX, int(P.ring[j]), int(P.local[j]), int(E.ring[s]), int(E.local[s]))
        v = j if q == 2 else int(P.next[j])
        return Contact(ContactKind.VERTEX_EDGE, int(P.ring[v]), int(P.local[v]), int(E.ring[k]), int(E.local[k]))

    def label_valid(self, j: int, k: int, q: int, theta: float) -> bool:
        """The direction test of the labelled contact at θ (is it a boundary of the free space there?)."""
        P, E = self.P, self.E
        pp, ep = P.points, E.points
        c, s = math.cos(theta), math.sin(theta)
        if q == 0 or q == 1:
            S = k if q == 0 else int(E.next[k])
            if E.sign[S] * _cross(ep[S] - ep[E.prev[S]], ep[E.next[S]] - ep[S]) <= 0:
                return False
            w = self.pw[j]
            m = np.array([w[1], -w[0]])
            nr = np.array([c * m[0] - s * m[1], s * m[0] + c * m[1]])
            g1, g2 = ep[E.prev[S]] - ep[S], ep[E.next[S]] - ep[S]
            scale = np.linalg.norm(m) * max(np.linalg.norm(g1), np.linalg.norm(g2))
            return bool(_dot(nr, g1) >= -1e-9 * scale and _dot(nr, g2) >= -1e-9 * scale)
        J = j if q == 2 else int(P.next[j])
        if _cross(pp[J] - pp[P.prev[J]], pp[P.next[J]] - pp[J]) <= 0:
            return False
        d = self.ed[k]
        n = -E.sign[k] * np.array([-d[1], d[0]])
        g1, g2 = pp[P.prev[J]] - pp[J], pp[P.next[J]] - pp[J]
        r1 = np.array([c * g1[0] - s * g1[1], s * g1[0] + c * g1[1]])
        r2 = np.array([c * g2[0] - s * g2[1], s * g2[0] + c * g2[1]])
        scale = np.linalg.norm(n) * max(np.linalg.norm(g1), np.linalg.norm(g2))
        return bool(_dot(r1, n) >= -1e-9 * scale and _dot(r2, n) >= -1e-9 * scale)

    def neighbours_at_end(self, cd: ContactData, end: int) -> tuple[Contact, ...]:
        """Contacts that also hold at the end ξ = ``end`` of the contact segment (a vertex on a vertex)."""
        P, E = self.P, self.E
        if cd.contact.kind is ContactKind.VERTEX_EDGE:
            J, k = cd.part_vertex, cd.obstacle_vertex
            kv = k if end == 0 else int(E.next[k])
            ke = int(E.prev[k]) if end == 0 else int(E.next[k])
            return (
                Contact(ContactKind.VERTEX_EDGE, int(P.ring[J]), int(P.local[J]), int(E.ring[ke]), int(E.local[ke])),
                Contact(ContactKind.EDGE_VERTEX, int(P.ring[P.prev[J]]), int(P.local[P.prev[J]]), int(E.ring[kv]), int(E.local[kv])),
                Contact(ContactKind.EDGE_VERTEX, int(P.ring[J]), int(P.local[J]), int(E.ring[kv]), int(E.local[kv])),
            )
        t, S = cd.part_vertex, cd.obstacle_vertex
        tv = t if end == 0 else int(P.next[t])
        te = int(P.prev[t]) if end == 0 else int(P.next[t])
        return (
            Contact(ContactKind.EDGE_VERTEX, int(P.ring[te]), int(P.local[te]), int(E.ring[S]), int(E.local[S])),
            Contact(ContactKind.VERTEX_EDGE, int(P.ring[tv]), int(P.local[tv]), int(E.ring[E.prev[S]]), int(E.local[E.prev[S]])),
            Contact(ContactKind.VERTEX_EDGE, int(P.ring[tv]), int(P.local[tv]), int(E.ring[S]), int(E.local[S])),
        )

    # -- constraints -------------------------------------------------------------
    def local_edges(self, cd: ContactData) -> np.ndarray:
        """Obstacle edges within reach of the part while contact ``cd`` holds (§6)."""
        if self._tree is None:
            return np.zeros(0, dtype=int)
        return np.sort(self._tree.query(shapely.box(*cd.box)))

    def constraints(self, cd: ContactData, edges: np.ndarray | None = None):
        """The cs-form constraints of every other local edge pair on contact ``cd``.

        Returns ``(pairs, P, Q, tau, D)``: ``pairs`` (K, 2) of (part edge j,
        obstacle edge k); ``P``, ``Q`` (K, 4, 3); ``tau`` (K, 4); ``D`` (K, 3).
        """
        P, E = self.P, self.E
        if edges is None:
            edges = self.local_edges(cd)
        j = np.repeat(np.arange(len(P)), len(edges))
        k = np.tile(edges, len(P))
        # the pairs whose parallelogram has the contact segment on its boundary never forbid it
        if cd.contact.kind is ContactKind.VERTEX_EDGE:
            J, kk = cd.part_vertex, cd.obstacle_vertex
            drop = (k == kk) & ((j == J) | (j == P.prev[J]))
        else:
            t, S = cd.part_vertex, cd.obstacle_vertex
            drop = (j == t) & ((k == S) | (k == E.prev[S]))
        j, k = j[~drop], k[~drop]
        # locality per pair: the placed edge j stays within its reach of the contact point
        if len(k):
            if cd.contact.kind is ContactKind.VERTEX_EDGE:
                feature = shapely.linestrings([cd.U0, cd.U0 + cd.e])
                ends = np.array([cd.U0, cd.U0 + cd.e])
                reach = self._edge_reach[cd.part_vertex, j]
                inner = self._vertex_edge_min[cd.part_vertex, j]
            else:
                feature = shapely.points(cd.U0)
                ends = cd.U0[None, :]
                t = cd.part_vertex
                reach = np.maximum(self._edge_reach[t, j], self._edge_reach[int(P.next[t]), j])
                inner = self._edge_edge_min[t, j]
            dist = shapely.distance(self._lines[edges], feature)
            dk = np.zeros(len(E))
            dk[edges] = dist
            # the farthest the obstacle edge gets from the contact feature (end point to end point)
            far = np.zeros(len(E))
            for q in (E.points[edges], E.points[E.next[edges]]):
                far[edges] = np.maximum(far[edges], np.hypot(*(q[:, None, :] - ends[None, :, :]).transpose(2, 0, 1)).max(axis=1))
            slack = 2 * self.tol.position
            near = (dk[k] <= reach + slack) & (far[k] >= inner - slack)
            j, k = j[near], k[near]
        w0 = self.pw[j]
        d = self.ed[k]
        K = cd.U0[None, :] - E.points[k]
        g = cd.U1[None, :] + P.points[j]
        e = np.broadcast_to(cd.e, K.shape)
        f = np.broadcast_to(cd.f, K.shape)
        zero = np.zeros(len(j))
        Ps = np.stack([_cross(K, w0), _dot(K, w0), _cross(g, w0)], axis=-1)
        Qs = np.stack([_cross(e, w0), _dot(e, w0), _cross(f, w0)], axis=-1)
        Pt = np.stack([-_cross(d, g), -_dot(d, g), _cross(K, d)], axis=-1)
        Qt = np.stack([-_cross(d, f), -_dot(d, f), _cross(e, d)], axis=-1)
        D = np.stack([_cross(d, w0), _dot(d, w0), zero], axis=-1)
        Pq = np.stack([Ps, D - Ps, Pt, D - Pt], axis=1)
        Qq = np.stack([Qs, -Qs, Qt, -Qt], axis=1)
        lw = np.hypot(w0[:, 0], w0[:, 1])
        ld = np.hypot(d[:, 0], d[:, 1])
        tau = self.tol.position * np.stack([lw, lw, ld, ld], axis=1)
        return np.stack([j, k], axis=1), Pq, Qq, tau, D
