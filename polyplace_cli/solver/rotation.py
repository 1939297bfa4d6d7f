"""The free placement space under translation and rotation (ALGORITHM.md §5, paper §3.2, §4.2).

For every contact C (pruned by the direction test, restricted to the arc of
θ where it passes it) the θ-sweep of ``rotation_sweep`` gives the faces of
``Φ(C)`` and the free triple contacts involving C. This module puts the
contacts together:

- **adjacency** (§4.2): type 1 between consecutive faces of one contact that
  share an interval at a slab boundary; type 2 between faces of two contacts
  C, C' bounded by the double-contact curve (C, C') over a common angle
  range (the sorted lists L(C), L(C') merged);
- **feasibility**: constant on each connected piece, so one test per
  connected component of the adjacency graph (every face is tested and
  compared when ``POLYPLACE_STRICT`` is set, as in the tests);
- **vertices**: the free triple contacts, each with its three contacts,
  de-duplicated across the three contacts' sweeps and kept where feasible;
- ``RotationalFreeSpace.slice(θ)``: the cross-section, which must equal the
  fixed-angle free space at θ;
- ``bottom_left_rotating``: the nesting heuristic's extreme point over all
  angles, sweeping contacts in order of a lower bound of the objective and
  stopping early.
"""

from __future__ import annotations

import math
import os
import time
from dataclasses import dataclass, field

import numpy as np
import shapely

from ..errors import InternalError
from ..geometry import Shape, Tolerance
from .feasibility import OVERLAP_ALLOWANCE, AllowedRegion
from .fits import clear_nowhere, disc_arcs, fits_nowhere, probe_discs
from .fixed import FixedAngleSolver
from .rotation_contacts import ContactBuilder, ContactData
from .rotation_slice import assemble_slice
from .rotation_sweep import ContactSweep, faces_of_contact
from .rotation_types import Curve, CurveKind, Face
from .types import Interrupted, Contact, ContactKind, FreeSpaceSlice, FreeVertex, ObstacleSet

__all__ = ["RotationalFreeSpace", "rotational_free_space", "bottom_left_rotating", "Face", "Curve", "CurveKind"]

FULL_TURN = (0.0, 2.0 * math.pi)


def _strict() -> bool:
    return os.environ.get("POLYPLACE_STRICT", "") not in ("", "0")


def _contact_key(c: Contact):
    return (c.kind.value, c.part_ring, c.part_index, c.obstacle_ring, c.obstacle_index)


@dataclass(eq=False)
class RotationalFreeSpace:
    """The boundary of the free space in ``(θ, x, y)``: faces, free triple contacts, adjacency."""

    part: Shape
    obstacles: ObstacleSet
    tol: Tolerance
    angle_range: tuple[float, float]
    faces: list[Face] = field(default_factory=list)
    vertices: list[FreeVertex] = field(default_factory=list)
    adjacency: list[tuple[int, int, int]] = field(default_factory=list)  # (face, face, type 1 or 2)
    stats: dict = field(default_factory=dict)
    _allowed: AllowedRegion | None = None

    @property
    def allowed(self) -> AllowedRegion:
        if self._allowed is None:
            self._allowed = AllowedRegion(self.obstacles, self.tol)
        return self._allowed

    @property
    def feasible_faces(self) -> list[Face]:
        return [f for f in self.faces if f.feasible]

    @property
    def is_empty(self) -> bool:
        return not self.feasible_faces

    def critical_angles(self) -> np.ndarray:
        """Every angle where some face starts or ends (sorted)."""
        t = [f.theta_lo for f in self.faces] + [f.theta_hi for f in self.faces]
        return np.unique(np.asarray(t, dtype=float))

    def slice(self, theta: float) -> FreeSpaceSlice:
        """The cross-section at ``theta``: regions, exact-fit segments and points, double contacts."""
        return assemble_slice(float(theta), self.faces, self.part, self.allowed, self.tol)

    def to_json(self) -> dict:
        """The ``faces`` and ``vertices`` parts of the free-space JSON (INTERFACE.md), feasible ones only."""
        return {
            "faces": [f.to_json() for f in self.feasible_faces],
            "vertices": [
                {"angle_deg": math.degrees(v.angle), "x": v.x, "y": v.y, "contacts": [c.to_json() for c in v.contacts]}
                for v in self.vertices
            ],
        }

    def bottom_left(self) -> FreeVertex | None:
        """The extreme feasible point of this (already built) free space; see ``bottom_left_rotating``."""
        best = _Best(self.part, self.tol, self.allowed)
        best.consider_faces(self.feasible_faces, self.allowed)
        for v in self.vertices:
            best.offer_vertex(v)
        return best.result()


# -- building -----------------------------------------------------------------------
def _sweep_contact(builder: ContactBuilder, cd: ContactData, lo: float, hi: float, tol: Tolerance, stats: dict,
                   stop=None, arcs=None):
    if arcs is None:
        arcs = cd.arcs(lo, hi, tol.angle)
    arcs = [(a, b) for a, b in arcs if b > a + tol.angle]
    if not arcs:
        return [], []
    sw = ContactSweep(builder, cd, tol, stop)
    events = sw.pair_events(arcs)
    faces, verts = [], []
    for a, b in arcs:
        leaves = sw.sweep(a, b, events)
        fs, vs = faces_of_contact(sw, leaves, tol)
        faces.extend(fs)
        verts.extend(vs)
    stats["contacts_swept"] += 1
    stats["pairs"] += sw.K
    stats["slabs"] += sw.slab_count
    stats["quartics"] += sw.quartics
    return faces, verts


def _dedupe_vertices(raw, tol: Tolerance) -> list[tuple[float, float, float, set]]:
    """One vertex per triple contact (each is found by the sweeps of up to three contacts)."""
    out: list[list] = []
    cell_t, cell_p = 1e-6, 1e3 * tol.position
    grid: dict[tuple[int, int, int], list[int]] = {}
    for theta, x, y, contacts in sorted(raw, key=lambda v: v[0]):
        kt, kx, ky = int(theta // cell_t), int(x // cell_p), int(y // cell_p)
        hit = None
        for dt in (-1, 0, 1):
            for dx in (-1, 0, 1):
                for dy in (-1, 0, 1):
                    for i in grid.get((kt + dt, kx + dx, ky + dy), ()):
                        t2, x2, y2, _ = out[i]
                        if abs(t2 - theta) <= cell_t and math.hypot(x2 - x, y2 - y) <= cell_p:
                            hit = i
                            break
                    if hit is not None:
                        break
                if hit is not None:
                    break
        if hit is None:
            grid.setdefault((kt, kx, ky), []).append(len(out))
            out.append([theta, x, y, set(contacts)])
        else:
            out[hit][3].update(contacts)
    return [tuple(v) for v in out]


class _UnionFind:
    def __init__(self, n):
        self.p = list(range(n))

    def find(self, a):
        while self.p[a] != a:
            self.p[a] = self.p[self.p[a]]
            a = self.p[a]
        return a

    def union(self, a, b):
        ra, rb = self.find(a), self.find(b)
        if ra != rb:
            self.p[max(ra, rb)] = min(ra, rb)


def _face_mid(face: Face) -> tuple[float, np.ndarray]:
    theta = 0.5 * (face.theta_lo + face.theta_hi)
    p0, p1 = face.segment(theta)
    return theta, 0.5 * (p0 + p1)


def _adjacency(faces: list[Face], builder: ContactBuilder, cds: dict, tol: Tolerance) -> list[tuple[int, int, int]]:
    """Type 1 (within a contact, across a slab boundary) and type 2 (along a double-contact curve)."""
    out = []
    # type 1
    starts: dict[tuple, list[int]] = {}
    for i, f in enumerate(faces):
        starts.setdefault((f.contact, f.theta_lo), []).append(i)
    for i, f in enumerate(faces):
        for j in starts.get((f.contact, f.theta_hi), ()):
            if j == i:
                continue
            g = faces[j]
            th = f.theta_hi
            a0, a1 = sorted(float(np.clip(v, 0, 1)) for v in (f.low.value(th), f.up.value(th)))
            b0, b1 = sorted(float(np.clip(v, 0, 1)) for v in (g.low.value(th), g.up.value(th)))
            slack = 1e-9
            if a0 <= b1 + slack and b0 <= a1 + slack:
                out.append((i, j, 1))
    # type 1 across contacts: where a contact's direction-test arc ends its faces hand over, in the
    # plane θ = const, to the faces of the contact that takes over (a part edge lying along an obstacle
    # edge, or an obstacle vertex reaching a part vertex): segments that overlap at that θ
    ptol = 1e3 * tol.position
    cell = 1e-9
    by_start: dict[int, list[int]] = {}
    for i, f in enumerate(faces):
        by_start.setdefault(int(math.floor((f.theta_lo % (2 * math.pi)) / cell)), []).append(i)
    for i, f in enumerate(faces):
        th = f.theta_hi
        key = int(math.floor((th % (2 * math.pi)) / cell))
        a0, a1 = f.segment(th)
        seg_a = shapely.LineString([a0, a1]) if math.hypot(*(a1 - a0)) > 0 else shapely.Point(a0)
        for k in (key - 1, key, key + 1):
            for j in by_start.get(k, ()):
                g = faces[j]
                if g.contact == f.contact or abs(math.remainder(g.theta_lo - th, 2 * math.pi)) > 2 * cell:
                    continue
                b0, b1 = g.segment(g.theta_lo)
                seg_b = shapely.LineString([b0, b1]) if math.hypot(*(b1 - b0)) > 0 else shapely.Point(b0)
                if seg_a.distance(seg_b) <= ptol and seg_a.hausdorff_distance(seg_b) <= max(seg_a.length, seg_b.length) + ptol:
                    out.append((i, j, 1))
    # type 2: the lists L(C), L(C') of faces bounded by the double contact (C, C')
    lists: dict[frozenset, list[tuple[int, int]]] = {}
    for i, f in enumerate(faces):
        for side, curve in ((0, f.low), (1, f.up)):
            if curve.kind == CurveKind.RATIO:
                partners = (curve.contact,)
            else:
                partners = builder.neighbours_at_end(cds[f.contact], 0 if curve.kind == CurveKind.ZERO else 1)
            for c in partners:
                if c is not None and c != f.contact:
                    lists.setdefault(frozenset((f.contact, c)), []).append((i, side))
    for key, entries in lists.items():
        if len(entries) < 2:
            continue
        entries.sort(key=lambda e: faces[e[0]].theta_lo)
        for ai in range(len(entries)):
            i, si = entries[ai]
            fi = faces[i]
            for bi in range(ai + 1, len(entries)):
                j, sj = entries[bi]
                fj = faces[j]
                if fj.theta_lo > fi.theta_hi + tol.angle:
                    break
                if fj.contact == fi.contact:
                    continue
                lo, hi = max(fi.theta_lo, fj.theta_lo), min(fi.theta_hi, fj.theta_hi)
                if hi < lo - tol.angle:
                    continue
                th = 0.5 * (lo + hi)
                pi = fi.segment(th)[si]
                pj = fj.segment(th)[sj]
                if math.hypot(*(pi - pj)) <= ptol:
                    out.append((i, j, 2))
    return out


def _is_small(face: Face, tol: Tolerance) -> bool:
    """A face at the scale of the tolerance (an exact fit fattened by it): its own feasibility test."""
    if face.theta_hi - face.theta_lo < 1e-6:
        return True
    th = 0.5 * (face.theta_lo + face.theta_hi)
    p0, p1 = face.segment(th)
    return math.hypot(*(p1 - p0)) < 1e3 * tol.position


def _decide_feasibility(faces: list[Face], adjacency, allowed: AllowedRegion, part: Shape, tol: Tolerance,
                        strict: bool) -> int:
    """One feasibility test per connected piece; returns the number of tests made.

    Faces at the tolerance's scale are tested one by one and join no piece:
    whether a placement a tolerance away from an exact fit is feasible is a
    matter of the tolerance, not of the piece it touches.
    """
    small = [_is_small(f, tol) for f in faces]
    uf = _UnionFind(len(faces))
    for i, j, _ in adjacency:
        if not small[i] and not small[j]:
            uf.union(i, j)
    verdict: dict[int, bool] = {}
    tests = 0
    for i, f in enumerate(faces):
        r = uf.find(i)
        if r not in verdict:
            th, u = _face_mid(faces[r])
            verdict[r] = bool(allowed.contains(part, th, u[None, :])[0])
            tests += 1
        f.feasible = verdict[r]
    if strict:
        for i, f in enumerate(faces):
            th, u = _face_mid(f)
            own = bool(allowed.contains(part, th, u[None, :])[0])
            if own != f.feasible:
                raise InternalError(
                    f"feasibility is not constant on a connected piece: face {i} ({f.contact}, "
                    f"θ in [{f.theta_lo:.9f}, {f.theta_hi:.9f}]) tests {own}, its piece {f.feasible}")
    return tests


def rotational_free_space(part: Shape, obstacles: ObstacleSet, tol: Tolerance,
                          angle_range: tuple[float, float] = FULL_TURN) -> RotationalFreeSpace:
    """Every face and free triple contact of the free space of ``part`` over ``angle_range`` (radians)."""
    lo, hi = float(angle_range[0]), float(angle_range[1])
    if not hi >= lo:
        raise ValueError(f"angle_range must be increasing, got {angle_range!r}")
    hi = min(hi, lo + 2 * math.pi)
    t0 = time.perf_counter()
    builder = ContactBuilder(part, obstacles, tol)
    contacts = builder.contacts()
    stats = {"contacts": len(contacts), "contacts_swept": 0, "pairs": 0, "slabs": 0, "quartics": 0}
    faces: list[Face] = []
    raw_vertices = []
    for cd in contacts:
        fs, vs = _sweep_contact(builder, cd, lo, hi, tol, stats)
        faces.extend(fs)
        raw_vertices.extend(vs)
    t1 = time.perf_counter()
    if hi - lo >= 2 * math.pi - tol.angle:
        # faces of arcs across the origin run past hi; their vertices are reported in [lo, lo + 2π)
        raw_vertices = [(lo + (t - lo) % (2 * math.pi), x, y, cs) for t, x, y, cs in raw_vertices]
    for i, f in enumerate(faces):
        f.index = i
    cds = {cd.contact: cd for cd in contacts}
    adjacency = _adjacency(faces, builder, cds, tol)
    for i, j, _ in adjacency:
        faces[i].neighbours.append(j)
        faces[j].neighbours.append(i)
    rfs = RotationalFreeSpace(part, obstacles, tol, (lo, hi), faces, [], adjacency, stats)
    t2 = time.perf_counter()
    stats["feasibility_tests"] = _decide_feasibility(faces, adjacency, rfs.allowed, part, tol, _strict())
    vertices = []
    for theta, x, y, cs in _dedupe_vertices(raw_vertices, tol):
        if rfs.allowed.contains(part, theta, np.array([[x, y]]))[0]:
            vertices.append(FreeVertex(x, y, tuple(sorted(cs, key=_contact_key)), theta))
    rfs.vertices = vertices
    t3 = time.perf_counter()
    stats.update(faces=len(faces), feasible_faces=len(rfs.feasible_faces), vertices=len(vertices),
                 seconds_sweep=t1 - t0, seconds_adjacency=t2 - t1, seconds_feasibility=t3 - t2)
    return rfs


# -- bottom-left under rotation ---------------------------------------------------------
class _Best:
    """The running best placement for bottom-left: least max x of the placed part, then least max y."""

    def __init__(self, part: Shape, tol: Tolerance, allowed: AllowedRegion | None = None):
        self.part = part
        self.tol = tol
        self.allowed = allowed
        self.outer = part.outer
        self.hull, self.breaks = _hull_breaks(part)
        self.xtol = 16 * tol.position
        self.best: tuple[float, float] | None = None
        self.vertex: FreeVertex | None = None

    def objective(self, theta, ux, uy):
        theta = np.atleast_1d(np.asarray(theta, dtype=float))
        c, s = np.cos(theta)[:, None], np.sin(theta)[:, None]
        X = c * self.outer[None, :, 0] - s * self.outer[None, :, 1]
        Y = s * self.outer[None, :, 0] + c * self.outer[None, :, 1]
        return X.max(axis=1) + ux, Y.max(axis=1) + uy

    def better(self, x, y) -> bool:
        if self.best is None:
            return True
        bx, by = self.best
        return x < bx - self.xtol or (x <= bx + self.xtol and y < by)

    def offer(self, theta, px, py, contacts, check: bool) -> bool:
        ox, oy = self.objective(theta, px, py)
        ox, oy = float(ox[0]), float(oy[0])
        if not self.better(ox, oy):
            return False
        if check and not self.allowed.contains(self.part, theta, np.array([[px, py]]))[0]:
            return False
        self.best = (ox, oy)
        self.vertex = FreeVertex(float(px), float(py), tuple(contacts), float(theta))
        return True

    def offer_vertex(self, v: FreeVertex, check: bool = False) -> None:
        self.offer(v.angle, v.x, v.y, v.contacts, check)

    def consider_faces(self, faces: list[Face], check: AllowedRegion | None) -> None:
        """Candidates on each face: its corners at both ends of its angle range and the least
        objective along each bounding curve (sampled, then refined by golden section)."""
        cands = []
        for f in faces:
            if f.is_degenerate:
                thetas = np.array([f.theta_lo])
            else:
                # the objective has a kink where the part's furthest vertex changes: its least value
                # along a curve may be there, between two samples, so those angles are samples too
                inner = f.theta_lo + np.mod(self.breaks - f.theta_lo, 2 * math.pi)
                thetas = np.union1d(np.linspace(f.theta_lo, f.theta_hi, 9), inner[inner < f.theta_hi])
            ends = [f.segment(t) for t in thetas]
            for side, curve in ((0, f.low), (1, f.up)):
                pts = np.array([e[side] for e in ends])
                ox, oy = self.objective(thetas, pts[:, 0], pts[:, 1])
                i = int(np.argmin(ox))
                cands.append((float(ox[i]), float(oy[i]), f, side, thetas, i))
        cands.sort(key=lambda c: (c[0], c[1]))
        for ox, oy, f, side, thetas, i in cands:
            if self.best is not None and ox > self.best[0] + self.xtol + 1e-6 * max(1.0, abs(self.best[0])):
                break
            theta = thetas[i]
            if len(thetas) > 1:
                theta = self._refine(f, side, thetas[max(i - 1, 0)], thetas[min(i + 1, len(thetas) - 1)])
            for t in {float(thetas[i]), float(theta)}:
                p = f.end(t, side)
                curve = f.low if side == 0 else f.up
                contacts = (f.contact,) + ((curve.contact,) if curve.contact is not None else ())
                self.offer(t, p[0], p[1], contacts, check is not None)

    def _refine(self, f: Face, side: int, a: float, b: float, iterations: int = 40) -> float:
        g = (math.sqrt(5) - 1) / 2

        def obj(t):
            p = f.end(t, side)
            return float(self.objective(t, p[0], p[1])[0][0])

        c, d = b - g * (b - a), a + g * (b - a)
        fc, fd = obj(c), obj(d)
        for _ in range(iterations):
            if b - a <= self.tol.angle:
                break
            if fc < fd:
                b, d, fd = d, c, fc
                c = b - g * (b - a)
                fc = obj(c)
            else:
                a, c, fc = c, d, fd
                d = a + g * (b - a)
                fd = obj(d)
        return 0.5 * (a + b)

    def result(self) -> FreeVertex | None:
        return self.vertex


def _hull_breaks(part: Shape) -> tuple[np.ndarray, np.ndarray]:
    """The part's convex hull (counter-clockwise) and the angles in [0, 2π) where the vertex of the
    turned part that reaches furthest in x changes: where (cos θ, −sin θ), the direction
    ``(R_θ v)_x`` measures, is the outward normal of a hull edge."""
    hull = shapely.geometry.polygon.orient(shapely.Polygon(part.outer).convex_hull, 1.0)
    hull = np.asarray(hull.exterior.coords)[:-1] if isinstance(hull, shapely.Polygon) else np.zeros((0, 2))
    if len(hull) < 3:
        return part.outer, np.zeros(0)
    edge = np.roll(hull, -1, axis=0) - hull
    # outward normal (e_y, −e_x) = (cos θ, −sin θ): θ = atan2(e_x, e_y)
    return hull, np.mod(np.arctan2(edge[:, 0], edge[:, 1]), 2 * math.pi)


def _lower_bounds(builder: ContactBuilder, contacts: list[ContactData], lo: float, hi: float,
                  atol: float, hull_breaks: tuple[np.ndarray, np.ndarray] | None = None) -> np.ndarray:
    """A lower bound of the placed part's max x over every placement of each contact (inf: none).

    With ``h_P(θ) = max_j (R_θ (I_j − P))_x``: a vertex–edge contact places
    the part's max x at ``(A + ξ(B − A))_x + h_{I_J}(θ)``, an edge–vertex
    contact at ``E_S,x + h_P(θ)`` for P on the part edge (linear in P, so
    least at an end). ``h_P`` is the support function of the part's hull
    (about P, which lies in it) in the direction ``(cos θ, −sin θ)``: between
    the angles where that direction is normal to a hull edge it is one
    sinusoid, non-negative and so concave there. Its least value over an arc
    is therefore at the arc's ends or at one of those angles: exact, not
    sampled. ``hull_breaks``: :func:`_hull_breaks` of the part, when at hand.
    """
    return _bounds(builder, contacts, lo, hi, atol, hull_breaks)[0]


def _bounds(builder: ContactBuilder, contacts: list[ContactData], lo: float, hi: float, atol: float,
            hull_breaks: tuple[np.ndarray, np.ndarray] | None = None,
            floor: float = -np.inf) -> tuple[np.ndarray, np.ndarray]:
    """:func:`_lower_bounds` of each contact, and a second lower bound of the same objective: the
    part inside a container whose least x is ``floor`` has its max x at least ``floor + w(θ)``, ``w``
    the width of its hull turned by θ, over the contact's arcs (−inf without a floor).

    The contact's own bound puts the part where the contact is, whatever else is in the way: a
    vertex on a sheet's bottom edge at the sheet's left corner, half the part past the left edge
    (57.6 against the 120 of every placement of the samples' flange there). The width bound knows
    the sheet's walls. ``w`` is one sinusoid between the angles where the hull vertex furthest in
    x changes, or the one least (the ``breaks`` and the same + π), and positive, so concave there:
    least at an arc's ends or at those angles, exact as the first.

    Every contact at once: the values at the break angles are made once for every part vertex, and
    each arc takes the least of those inside it (a range minimum), and of its two ends.
    """
    pts = builder.P.points
    hull, breaks = _hull_breaks(builder.part) if hull_breaks is None else hull_breaks
    n = len(contacts)
    own = np.full(n, np.inf)
    width = np.full(n, -np.inf)
    scale = float(np.abs(hull).max()) + float(np.abs(pts).max()) if len(pts) else 1.0
    both = _extreme_breaks(breaks) if np.isfinite(floor) else breaks
    owner, A, B = [], [], []
    for i, cd in enumerate(contacts):
        for a, b in cd.arcs(lo, hi, atol):
            if b > a + atol:
                owner.append(i)
                A.append(a)
                B.append(b)
    if not owner:
        return own, width
    owner, A, B = np.array(owner), np.array(A), np.array(B)
    v0 = np.array([contacts[i].part_vertex for i in owner.tolist()])
    ve = np.array([contacts[i].contact.kind is ContactKind.VERTEX_EDGE for i in owner.tolist()])
    v1 = np.where(ve, v0, builder.P.next[v0])
    # the arcs' ends
    best = np.full(len(A), np.inf)
    wbest = np.full(len(A), np.inf)
    for t in (A, B):
        for s0 in range(0, len(t), 4096):
            sl = slice(s0, s0 + 4096)
            c, s = np.cos(t[sl])[:, None], np.sin(t[sl])[:, None]
            X = c * hull[None, :, 0] - s * hull[None, :, 1]
            H = X.max(axis=1)
            for v in (v0[sl], v1[sl]):
                best[sl] = np.minimum(best[sl], H - (c[:, 0] * pts[v, 0] - s[:, 0] * pts[v, 1]))
            wbest[sl] = np.minimum(wbest[sl], H - X.min(axis=1))
    # the break angles inside each arc: a window of the sorted breaks, twice round
    S = np.sort(np.mod(both, 2 * math.pi))
    S2 = np.concatenate([S, S + 2 * math.pi])
    a0 = np.mod(A, 2 * math.pi)
    k0 = np.searchsorted(S2, a0, side="left")
    k1 = np.searchsorted(S2, a0 + (B - A), side="left")
    has = k1 > k0
    if has.any():
        c, s = np.cos(S2)[:, None], np.sin(S2)[:, None]
        X = c * hull[None, :, 0] - s * hull[None, :, 1]
        H = X.max(axis=1)
        G = H[None, :] - (c[:, 0][None, :] * pts[:, :1] - s[:, 0][None, :] * pts[:, 1:])  # (vertex, break)
        L = len(S2)
        idx = np.flatnonzero(has)
        for v in (v0, v1):
            best[idx] = np.minimum(best[idx], _range_min(G.ravel(), v[idx] * L + k0[idx], v[idx] * L + k1[idx]))
        if np.isfinite(floor):
            wbest[idx] = np.minimum(wbest[idx], _range_min(H - X.min(axis=1), k0[idx], k1[idx]))
    xl = np.array([contacts[i].x_lower for i in owner.tolist()])
    np.minimum.at(own, owner, xl + best - 1e-12 * scale)
    if np.isfinite(floor):
        width[:] = np.inf
        np.minimum.at(width, owner, floor + wbest - 1e-12 * (scale + abs(floor)))
        width[np.isinf(width)] = -np.inf
    return own, width


def _range_min(values: np.ndarray, starts: np.ndarray, ends: np.ndarray) -> np.ndarray:
    """``values[starts[i]:ends[i]].min()`` for every i (each range non-empty), in one reduceat: the
    ranges in order of their starts, so that the gaps reduceat also reduces add up to one pass."""
    o = np.argsort(starts, kind="stable")
    mins = np.minimum.reduceat(np.concatenate([values, [np.inf]]), np.stack([starts[o], ends[o]], axis=1).ravel())
    out = np.empty(len(starts))
    out[o] = mins[::2]
    return out


def _extreme_breaks(breaks: np.ndarray) -> np.ndarray:
    """The angles where the hull vertex furthest in x changes (``breaks``), and where the least one
    does (the same + π): the breaks of the turned part's width."""
    return np.concatenate([breaks, np.mod(breaks + math.pi, 2 * math.pi)])


def _bound_ends(builder: ContactBuilder, cd: ContactData) -> list[int]:
    """The part vertices P whose ``h_P`` bound the contact's objective: its vertex (vertex–edge), or
    its edge's two ends (edge–vertex: the bound is linear along the edge)."""
    if cd.contact.kind is ContactKind.VERTEX_EDGE:
        return [cd.part_vertex]
    return [cd.part_vertex, int(builder.P.next[cd.part_vertex])]


def _arcs_within(builder: ContactBuilder, cd: ContactData, arcs, limit: float, hull: np.ndarray,
                 breaks: np.ndarray, floor: float = -np.inf, widths: "_WidthCut | None" = None):
    """The parts of ``arcs`` where some placement of the contact may have its max x at most ``limit``.

    The bounds of :func:`_bounds` as functions of the angle: the contact's own, ``x_lower + min_P
    h_P(θ)``, is between two of the angles ``breaks`` where the part's furthest hull vertex ``V``
    changes ``x_lower + min_P (R_θ (V − P))_x``, for each P a sinusoid ``A cos θ − B sin θ`` of
    known amplitude and phase; the width bound ``floor + (R_θ (V − W))_x``, ``W`` the hull vertex
    least in x, one too (``widths``: its :class:`_WidthCut`, made here if not given). Where they
    pass ``limit`` is solved, not sampled (a sampled bound with a Lipschitz slack kept every angle
    of the samples' flange, whose objective varies by less than the slack). Angles where either
    bound passes ``limit`` hold nothing at most ``limit`` and are left out of the sweep; a face cut
    where they begin has its corner there, worse than ``limit``.
    """
    arcs = [(a, b) for a, b in arcs if b >= a]
    if not arcs:
        return []
    pts = builder.P.points
    P = pts[_bound_ends(builder, cd)]
    scale = float(np.abs(hull).max()) + float(np.abs(pts).max()) + abs(limit)
    t0, t1, mid, V = _pieces(arcs, breaks, hull, np.argmax)
    # the contact's own bound: kept where any P's is at most the limit
    got = [_sinusoid_at_most(t0, t1, mid, V[:, 0] - p[0], V[:, 1] - p[1], cd.x_lower - limit - 1e-9 * scale)
           for p in P]
    lo, hi = _merge(np.concatenate([g[0] for g in got]), np.concatenate([g[1] for g in got]))
    if not np.isfinite(floor) or len(lo) == 0:
        return list(zip(lo.tolist(), hi.tolist()))
    if widths is None:
        widths = _WidthCut(hull, breaks, floor, min(a for a, _ in arcs), max(b for _, b in arcs))
    wlo, whi = widths.at_most(limit)
    return _intersect(lo, hi, wlo, whi)


class _WidthCut:
    """Where the width bound ``floor + w(θ)`` is at most a limit, over ``[lo, hi]`` (which must hold
    the arcs it cuts): one set of arcs for every contact, remade when the limit changes (the
    incumbent improves)."""

    def __init__(self, hull: np.ndarray, breaks: np.ndarray, floor: float, lo: float, hi: float):
        self.floor, self.lo, self.hi = floor, lo, hi
        self.t0, self.t1, self.mid, V = _pieces([(lo, hi)], _extreme_breaks(breaks), hull, np.argmax)
        W = hull[np.argmin(np.cos(self.mid)[:, None] * hull[None, :, 0] - np.sin(self.mid)[:, None] * hull[None, :, 1],
                           axis=1)]
        self.A, self.B = V[:, 0] - W[:, 0], V[:, 1] - W[:, 1]
        self.scale = float(np.abs(hull).max()) + abs(floor)
        self.limit, self.kept = None, None

    def at_most(self, limit: float) -> tuple[np.ndarray, np.ndarray]:
        if limit != self.limit:
            slack = 1e-9 * (self.scale + abs(limit))
            self.limit = limit
            self.kept = _merge(*_sinusoid_at_most(self.t0, self.t1, self.mid, self.A, self.B,
                                                  self.floor - limit - slack))
        return self.kept


def _width_cut(best: _Best, floor: float, lo: float, hi: float) -> "_WidthCut | None":
    """The :class:`_WidthCut` of a query over ``[lo, hi]`` (None without a floor). Regression: it
    covers a turn past ``hi``, where a contact's arc over a full turn may end (ContactData.arcs);
    cut at ``hi``, a hide lost the part of an arc past 2π that held its best placement."""
    return _WidthCut(best.hull, best.breaks, floor, lo, hi + 2 * math.pi) if np.isfinite(floor) else None


def _least_height(arcs, hull: np.ndarray, breaks: np.ndarray) -> float:
    """The least height of the part's hull turned by θ over ``arcs`` (inf if none): exact, as the width
    in :func:`_bounds` (the height at θ is the width at θ − π/2)."""
    both = np.concatenate([breaks, breaks + math.pi]) + 0.5 * math.pi
    th = []
    for a, b in arcs:
        inner = a + np.mod(both - a, 2 * math.pi)
        th.append(np.concatenate([[a, b], inner[inner < b]]))
    if not th:
        return math.inf
    th = np.concatenate(th)
    Y = np.sin(th)[:, None] * hull[None, :, 0] + np.cos(th)[:, None] * hull[None, :, 1]
    return float((Y.max(axis=1) - Y.min(axis=1)).min())


def _pieces(arcs, breaks: np.ndarray, hull: np.ndarray, pick):
    """The arcs cut at the ``breaks`` inside them: each piece's ends and middle, and the hull vertex
    ``pick`` (np.argmax or np.argmin) chooses by x at the middle, the same all along the piece."""
    t0s, t1s = [], []
    for a, b in arcs:
        inner = a + np.mod(breaks - a, 2 * math.pi)
        t = np.concatenate([[a], np.sort(inner[inner < b]), [b]])
        t0s.append(t[:-1])
        t1s.append(t[1:])
    t0, t1 = np.concatenate(t0s), np.concatenate(t1s)
    mid = 0.5 * (t0 + t1)
    X = np.cos(mid)[:, None] * hull[None, :, 0] - np.sin(mid)[:, None] * hull[None, :, 1]
    return t0, t1, mid, hull[pick(X, axis=1)]


def _sinusoid_at_most(t0, t1, mid, A, B, C) -> tuple[np.ndarray, np.ndarray]:
    """Where ``C + A cos θ − B sin θ <= 0`` on each piece [t0, t1] (arrays, one sinusoid a piece), as
    arrays of interval ends."""
    R = np.hypot(A, B)
    # C + R cos(θ + ψ), ψ = atan2(B, A), is least at θ = π − ψ and at most 0 within acos(C / R) of it
    with np.errstate(divide="ignore", invalid="ignore"):
        width = np.arccos(np.clip(C / R, -1.0, 1.0))
    width = np.where(R > 0, width, math.pi if C <= 0 else 0.0)
    centre = math.pi - np.arctan2(B, A)
    centre = centre + 2 * math.pi * np.round((mid - centre) / (2 * math.pi))  # the copy nearest the piece
    k = np.array([-2 * math.pi, 0.0, 2 * math.pi])[:, None]
    lo = np.maximum(t0, centre + k - width).ravel()
    hi = np.minimum(t1, centre + k + width).ravel()
    ok = (hi >= lo) & np.tile(width > 0, 3)
    return lo[ok], hi[ok]


def _merge(lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The union of closed intervals, as sorted disjoint ones (touching ones joined)."""
    if len(lo) == 0:
        return lo, hi
    o = np.argsort(lo, kind="stable")
    lo, hi = lo[o], hi[o]
    reach = np.maximum.accumulate(hi)
    start = np.concatenate([[True], lo[1:] > reach[:-1]])
    first = np.flatnonzero(start)
    return lo[first], np.maximum.reduceat(hi, first)


def _intersect(lo, hi, wlo, whi) -> list[tuple[float, float]]:
    """The intersection of two sorted lists of disjoint closed intervals (as arrays of ends)."""
    out = []
    j0s = np.searchsorted(whi, lo, side="left")  # the first of the second whose end is at least lo
    j1s = np.searchsorted(wlo, hi, side="right")  # past the last whose start is at most hi
    for a, b, j0, j1 in zip(lo.tolist(), hi.tolist(), j0s.tolist(), j1s.tolist()):
        for j in range(j0, j1):
            out.append((max(a, float(wlo[j])), min(b, float(whi[j]))))
    return out


def _within(builder: ContactBuilder, cd: ContactData, least: float, limit: float) -> ContactData | None:
    """The part of a vertex–edge contact's obstacle edge where the objective may be at most ``limit``.

    At ``ξ`` the placed part's max x is at least ``U0_x + ξ e_x + least``
    (``least`` the contact's lower bound of ``h_{I_J}(θ)``, see
    :func:`_lower_bounds`), so beyond the ξ where that passes ``limit`` nothing
    can beat the incumbent: the segment is cut there and only the edges within
    reach of what is left are looked at. A long edge (a sheet's bottom, a
    strip's) would otherwise bring every pair along it into one contact's
    sweep. The cut end is no contact of the free space, but every point there
    is worse than ``limit``; edge–vertex contacts (a part edge on an obstacle
    vertex) are short already. None: nothing on the contact can be at most
    ``limit``.
    """
    if cd.contact.kind is not ContactKind.VERTEX_EDGE:
        return cd
    dx = float(cd.e[0])
    if abs(dx) <= 1e-12 * float(np.hypot(*cd.e)):
        return cd
    t = (limit - least - float(cd.U0[0])) / dx
    a, b = (0.0, min(t, 1.0)) if dx > 0 else (max(t, 0.0), 1.0)
    if b < a:
        return None
    if b - a > 0.75:
        return cd  # not worth a new contact
    return builder.restricted(cd, a, b)


class _CutRate:
    """How much :func:`fits.disc_arcs` has cut of the contacts' arcs so far: after ``first``
    contacts, it is asked no more if it kept more than ``keep`` of their angles."""

    def __init__(self, first: int = 32, keep: float = 0.9):
        self.first, self.keep = first, keep
        self.n, self.kept, self.total = 0, 0.0, 0.0

    def useful(self) -> bool:
        return self.n < self.first or self.kept <= self.keep * self.total

    def count(self, before, after) -> None:
        self.n += 1
        self.total += sum(b - a for a, b in before)
        self.kept += sum(b - a for a, b in after)


#: contacts asked at once whether the discs already rule them out (:func:`_dead`)
_DEAD_BATCH = 256


def _margins(best: _Best, size: float) -> tuple[float, float]:
    """Past the incumbent's x: the ties the objective accepts (xtol, and the face candidates' 1e-6),
    with room to spare, and a margin well past them for cutting a contact's segment."""
    x = best.best[0]
    ties = 4 * (best.xtol + 1e-6 * max(1.0, abs(x)))
    return ties, ties + 0.01 * size


def _dead(builder, contacts, which, own, allowed, discs, best: _Best, widths: _WidthCut, size, lo, hi,
          cut_rate: _CutRate):
    """For the contacts ``which``: no placement of theirs can beat the incumbent, by the discs.

    Each is cut, as the sweep's loop cuts it, to the stretch of its segment (:func:`_within`) and
    the angles of the width bound (:class:`_WidthCut`) where it may beat the incumbent, and
    :func:`fits.clear_nowhere` asks the first level of ``disc_arcs``' cells over them all at once.
    Points outside those are worse than the incumbent; inside, a disc overlaps. (The contact's own
    bound cuts its angles a little more, but is made one contact at a time.) What the discs cut is
    counted in ``cut_rate`` as disc_arcs' cuts are.
    """
    x = best.best[0]
    ties, margin = _margins(best, size)
    wlo, whi = widths.at_most(x + ties)
    out = np.zeros(len(which), dtype=bool)
    cds, arcs_list, pos = [], [], []
    for k, i in enumerate(which):
        cd = _within(builder, contacts[i], float(own[i]) - contacts[i].x_lower, x + margin)
        if cd is None:
            out[k] = True
            continue
        arcs = cd.arcs(lo, hi, builder.tol.angle)
        if arcs:
            arcs = _intersect(np.array([a for a, _ in arcs]), np.array([b for _, b in arcs]), wlo, whi)
        if not arcs:
            out[k] = True
            continue
        cds.append(cd)
        arcs_list.append(arcs)
        pos.append(k)
    if cds:
        gone = clear_nowhere(allowed, cds, arcs_list, discs)
        out[np.array(pos)] = gone
        for arcs, g in zip(arcs_list, gone):
            if g:
                cut_rate.count(arcs, [])
    return out


def bottom_left_rotating(part: Shape, obstacles: ObstacleSet, tol: Tolerance,
                         angle_range: tuple[float, float] = FULL_TURN, seed_angles: int = 16,
                         stop=None) -> FreeVertex | None:
    """The feasible placement minimizing the placed part's max x, then max y, over all angles.

    Candidates are the free triple contacts, the corners of every face at the
    ends of its angle range, and the least objective along each bounding curve.
    The fixed-angle bottom-left at ``seed_angles`` angles gives a first
    feasible incumbent; contacts are then swept in order of a lower bound of
    the objective (the contact's own, and the part's width above the
    container's least x: :func:`_bounds`) and the search stops once no later
    contact can beat it. Each contact is swept only where it could: its
    segment cut to the ξ (:func:`_within`) and its arcs to the angles
    (:func:`_arcs_within`) where the bounds allow the incumbent to be beaten,
    and to those, and the stretch of its edge, where the part's inscribed
    disc and a few more inside it may all be clear of every forbidden piece
    (:func:`fits.disc_arcs`; asked for many contacts at once first,
    :func:`_dead`). A contact that can only tie the incumbent's x is not
    swept when the part's height above the container's least y cannot beat
    its y either (the ties of a nearly round part). A part whose disc or long
    segments fit no free point is answered at once (:func:`fits.fits_nowhere`).

    ``stop``: a callable asked before each contact's sweep and between its
    batches of slabs; when it says so the query raises :class:`Interrupted`
    rather than return a partial answer, so that a caller's result never
    depends on when it was stopped.
    """
    lo, hi = float(angle_range[0]), float(angle_range[1])
    hi = min(hi, lo + 2 * math.pi)
    allowed = AllowedRegion(obstacles, tol)
    if fits_nowhere(part, allowed):  # the part holds a disc or a segment no free point does
        return None
    discs = probe_discs(part)
    cut_rate = _CutRate()
    builder = ContactBuilder(part, obstacles, tol)
    # only those with a direction-test arc in the range: the others would have an infinite bound
    # and never be swept (a part asked over its symmetry's period keeps a k-th of them or so)
    contacts = builder.contacts((lo, hi), tol.angle)
    if not contacts:
        return None
    best = _Best(part, tol, allowed)
    # inside the container the part's least x and y are at least the container's, less the overlap
    # the feasibility test allows (twice it, half the objective's ties)
    slack = 2 * OVERLAP_ALLOWANCE * tol.position
    floor = -np.inf if obstacles.container is None else obstacles.container.bounds[0] - slack
    floor_y = -np.inf if obstacles.container is None else obstacles.container.bounds[1] - slack
    own, width = _bounds(builder, contacts, lo, hi, tol.angle, (best.hull, best.breaks), floor)
    widths = _width_cut(best, floor, lo, hi)
    bounds = np.maximum(own, width)
    order = np.argsort(bounds, kind="stable")
    if seed_angles:
        solver = FixedAngleSolver(obstacles, tol)
        for theta in np.linspace(lo, hi, seed_angles, endpoint=hi - lo < 2 * math.pi - tol.angle):
            if stop is not None and stop():
                raise Interrupted("bottom_left_rotating: stopped")
            v = solver.bottom_left(part, float(theta))
            if v is not None:
                best.offer(float(theta), v.x, v.y, v.contacts, False)
    stats = {"contacts_swept": 0, "pairs": 0, "slabs": 0, "quartics": 0}
    size = float(builder.reach_vertex.max()) if len(builder.reach_vertex) else 0.0
    dead = np.zeros(len(contacts), dtype=bool)
    tested = 0  # contacts of ``order`` before this one were asked whether they are dead
    for n, i in enumerate(order):
        if not np.isfinite(bounds[i]) or (best.best is not None and bounds[i] > best.best[0] + best.xtol):
            break
        if stop is not None and stop():
            raise Interrupted("bottom_left_rotating: stopped")
        if best.best is not None and widths is not None and n >= tested and cut_rate.useful():
            # the next contacts at once: those whose discs are already proven overlapping by the
            # first level of disc_arcs' cells over the angles and stretch the incumbent leaves them
            tested = n + _DEAD_BATCH
            dead[order[n:tested]] = _dead(builder, contacts, order[n:tested], own, allowed, discs, best, widths,
                                          size, lo, hi, cut_rate)
        if dead[i]:
            continue
        cd = contacts[i]
        if best.best is not None:
            x = best.best[0]
            ties, margin = _margins(best, size)
            cd = _within(builder, cd, float(own[i]) - cd.x_lower, x + margin)
            if cd is None:
                continue
            arcs = _arcs_within(builder, cd, cd.arcs(lo, hi, tol.angle), x + ties, best.hull, best.breaks, floor,
                                widths)
            if bounds[i] >= x - best.xtol and np.isfinite(floor_y):
                # it cannot beat the incumbent's x by more than the ties: only its y can, and above the
                # container's floor the part's max y is at least its height at those angles (a
                # round part's contacts tie in x by the dozen and would all be swept for y)
                if floor_y + _least_height(arcs, best.hull, best.breaks) >= best.best[1] - best.xtol:
                    continue
        else:
            arcs = cd.arcs(lo, hi, tol.angle)  # the direction test's: restricting ξ keeps them
        # and to the angles where the part's discs may all be clear of everything at one place along
        # it, as long as that cuts: where they are clear nearly everywhere it is only a cost
        if cut_rate.useful():
            before = arcs
            arcs, (xa, xb) = disc_arcs(allowed, cd, arcs, discs, extent=True,
                                       objective=None if best.best is None else (best.hull, x + ties))
            cut_rate.count(before, arcs)
            if arcs and cd.contact.kind is ContactKind.VERTEX_EDGE and xb - xa < 0.8:
                cd = builder.restricted(cd, xa, xb)
        faces, verts = _sweep_contact(builder, cd, lo, hi, tol, stats, stop, arcs)
        best.consider_faces(faces, allowed)
        for theta, vx, vy, cs in verts:
            best.offer(theta, vx, vy, cs, True)
    return best.result()
