"""The free placement space at a fixed angle (ALGORITHM.md §4.1, paper §3.1 and §4.1).

``R_θ(C) = S \\ ⋃ p_jk(θ)``: for every contact C its contact segment S minus
the open forbidden parallelograms. The union of these contact regions is the
boundary of the free space P_θ; their end points are the free double contacts.
The free space is then assembled from them:

- 2-D pieces: faces of the arrangement of the contact regions whose inside is
  feasible (shapely nodes and polygonizes the regions we computed — it is an
  assembler here, never the source of truth);
- 1-D pieces: contact regions with no free room on either side (a part as
  wide as a channel slides along them);
- 0-D pieces: isolated free points (a part the size of a pocket).

Locality (§6): only translations that keep the part's bounding box inside
the container's can be feasible, so contact segments are clipped to that
window first, and only parallelograms whose bounding box meets a contact
segment's are ever paired with it (an STRtree query).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import shapely

from ..geometry import Shape, Tolerance
from .contacts import ContactSegments, ObstacleEdges, PartEdges, contact_segments, obstacle_edges, part_edges
from .feasibility import AllowedRegion
from .weld import weld
from .intervals import FreeIntervals, Parallelograms, free_intervals, next_in_ring, parallelograms
from .types import Contact, ContactKind, FreeSegment, FreeSpaceSlice, FreeVertex, ObstacleSet, Region

__all__ = ["FixedAngleSolver", "free_space", "bottom_left", "is_feasible"]

#: how far past the bounding-box window (in position tolerances) contacts, parallelograms
#: and candidates are kept: a crossing shallower than the tolerance does not block, so a
#: nearly tangent contact region ends a few tolerances past the exact tangent point (a
#: 100,000-vertex disc exactly 100 from the sheet's edges found no placement with 2)
WINDOW_SLACK = 64.0

#: the bottom-left query's first slab holds at least this many contacts (all of them if fewer)
_FIRST_SLAB = 128

#: free intervals shorter than this many tolerances are exact-fit points
_POINT_TOLERANCES = 16.0


@dataclass(eq=False)
class _Pieces:
    """The contact regions of one part at one angle."""

    P: PartEdges
    E: ObstacleEdges
    C: ContactSegments
    Q: Parallelograms
    F: FreeIntervals
    p0: np.ndarray  # (f, 2)
    p1: np.ndarray  # (f, 2)


def _para_in_window(Q: Parallelograms, win) -> Parallelograms:
    """The parallelograms whose bounding box meets the window (all of them without one)."""
    if win is None:
        return Q
    keep = (Q.hi[:, 0] >= win[0][0]) & (Q.hi[:, 1] >= win[0][1]) & (Q.lo[:, 0] <= win[1][0]) & (Q.lo[:, 1] <= win[1][1])
    if keep.all():
        return Q
    keep = np.flatnonzero(keep)
    return Parallelograms(Q.j[keep], Q.k[keep], Q.a[keep], Q.b[keep], Q.lo[keep], Q.hi[keep])


class _Near:
    """Which points lie within ``dist`` of the boundary of any of the geometries.

    The boundaries are cut into their straight segments first, so each query
    meets a few short segments instead of whole many-vertex polygons.
    """

    def __init__(self, geoms, dist: float):
        self.dist = dist
        segs = []
        for g in geoms:
            for ring in shapely.get_parts(shapely.boundary(g)) if g.geom_type != "LineString" else [g]:
                c = np.asarray(ring.coords)
                if len(c) >= 2:
                    segs.append(np.stack([c[:-1], c[1:]], axis=1))
        self.tree = shapely.STRtree(shapely.linestrings(np.concatenate(segs))) if segs else None

    def __call__(self, pts: np.ndarray) -> np.ndarray:
        hit = np.zeros(len(pts), dtype=bool)
        if self.tree is None or len(pts) == 0:
            return hit
        idx, _ = self.tree.query(shapely.points(pts), predicate="dwithin", distance=self.dist)
        hit[idx] = True
        return hit


def _make(cls, **fields):
    """An instance of a frozen dataclass (no ``__post_init__``) from all its fields, without the
    per-field ``object.__setattr__`` of its ``__init__``: the free space makes thousands."""
    obj = object.__new__(cls)
    obj.__dict__.update(fields)
    return obj


def _union_faces(faces):
    """The union of polygonized faces: they tile it edge to edge (faces of one noded
    arrangement), so a coverage union does, ~10x faster than an overlay union."""
    g = shapely.coverage_union_all(faces)
    return g if g.is_valid else shapely.union_all(faces)


def _contact_key(c: Contact):
    return (c.kind.value, c.part_ring, c.part_index, c.obstacle_ring, c.obstacle_index)


def _in_window(C: ContactSegments, lo: np.ndarray, hi: np.ndarray) -> ContactSegments:
    """The contact segments whose bounding box meets the window [lo, hi] (not clipped:
    their ends stay exact double contacts)."""
    ok = np.all(np.maximum(C.a, C.b) >= lo, axis=1) & np.all(np.minimum(C.a, C.b) <= hi, axis=1)
    return C.take(ok)


class FixedAngleSolver:
    """Free space queries of parts against one obstacle set (prepared once)."""

    def __init__(self, obstacles: ObstacleSet, tol: Tolerance):
        self.obstacles = obstacles
        self.tol = tol
        self.E = obstacle_edges(obstacles, tol.position)
        self.allowed = AllowedRegion(obstacles, tol)
        self._P_next_cache: dict[int, np.ndarray] = {}

    # -- contact regions ------------------------------------------------------
    def _window(self, P: PartEdges) -> tuple[np.ndarray, np.ndarray] | None:
        c = self.obstacles.container
        if c is None:
            return None
        pts = np.concatenate([P.start])
        plo, phi = pts.min(axis=0), pts.max(axis=0)
        clo = c.outer.min(axis=0)
        chi = c.outer.max(axis=0)
        slack = WINDOW_SLACK * self.tol.position
        return clo - plo - slack, chi - phi + slack

    def _prepared(self, part: Shape, angle: float):
        """The part's edges, its contacts in the feasible window, and the parallelograms there.

        ``None`` when the part cannot fit the container's bounding box at all.
        """
        got = self._contacts(part, angle)
        if got is None:
            return None
        P, C, win = got
        Q = _para_in_window(parallelograms(P, self.E, self.tol.position), win)
        return P, C, Q, win

    def _contacts(self, part: Shape, angle: float):
        """The rotated part and its contacts that can be feasible (window), or None if it cannot fit."""
        P = part_edges(part, angle, self.tol.position)
        C = contact_segments(P, self.E)
        win = self._window(P)
        if win is not None:
            if np.any(win[0] > win[1]):
                return None
            C = _in_window(C, *win)
        return P, C, win

    def pieces(self, part: Shape, angle: float) -> _Pieces | None:
        prepared = self._prepared(part, angle)
        if prepared is None:
            return None
        P, C, Q, _ = prepared
        F = free_intervals(C, Q, self.tol.position)
        a = C.a[F.contact]
        d = C.b[F.contact] - a
        return _Pieces(P, self.E, C, Q, F, a + F.x0[:, None] * d, a + F.x1[:, None] * d)

    def _next(self, P: PartEdges) -> np.ndarray:
        if getattr(self, "_next_of", (None,))[0] is not P:
            self._next_of = (P, next_in_ring(P.ring))
        return self._next_of[1]

    # -- naming contacts -----------------------------------------------------
    def _contact(self, pc: _Pieces, c: int) -> Contact:
        P, E, C = pc.P, pc.E, pc.C
        j, k = int(C.pj[c]), int(C.ek[c])
        if C.kind[c] == 0:
            return Contact(ContactKind.VERTEX_EDGE, int(P.ring[j]), int(P.index[j]), int(E.ring[k]), int(E.index[k]))
        return Contact(ContactKind.EDGE_VERTEX, int(P.ring[j]), int(P.index[j]), int(E.ring[k]), int(E.start_index[k]))

    def _blocking_contact(self, pc: _Pieces, code: int, c: int, at_start: bool) -> Contact:
        """The contact whose parallelogram side ends a free interval (code from FreeIntervals)."""
        P, E, C = pc.P, pc.E, pc.C
        if code < 0:  # the contact segment's own end: a vertex-vertex placement
            j, k = int(C.pj[c]), int(C.ek[c])
            if C.kind[c] == 0:
                vertex = E.start_index[k] if at_start else E.end_index[k]
                return Contact(ContactKind.EDGE_VERTEX, int(P.ring[j]), int(P.index[j]), int(E.ring[k]), int(vertex))
            jj = j if at_start else int(self._next(P)[j])
            return Contact(ContactKind.VERTEX_EDGE, int(P.ring[jj]), int(P.index[jj]), int(E.ring[k]), int(E.index[k]))
        row, q = divmod(int(code), 4)
        pair = int(pc.F.pair_parallelogram[row])
        j, k = int(pc.Q.j[pair]), int(pc.Q.k[pair])
        if q == 0:
            return Contact(ContactKind.VERTEX_EDGE, int(P.ring[j]), int(P.index[j]), int(E.ring[k]), int(E.index[k]))
        if q == 1:
            jj = int(self._next(P)[j])
            return Contact(ContactKind.VERTEX_EDGE, int(P.ring[jj]), int(P.index[jj]), int(E.ring[k]), int(E.index[k]))
        vertex = E.start_index[k] if q == 2 else E.end_index[k]
        return Contact(ContactKind.EDGE_VERTEX, int(P.ring[j]), int(P.index[j]), int(E.ring[k]), int(vertex))

    def _vertex(self, pc: _Pieces, f: int, at_start: bool, angle: float) -> FreeVertex:
        c = int(pc.F.contact[f])
        code = int(pc.F.end0[f] if at_start else pc.F.end1[f])
        p = pc.p0[f] if at_start else pc.p1[f]
        return FreeVertex(float(p[0]), float(p[1]), (self._contact(pc, c), self._blocking_contact(pc, code, c, at_start)),
                          angle)

    def _one_dimensional(self, pc: _Pieces, part: Shape, angle: float, idx: np.ndarray) -> list[FreeSegment]:
        """The feasible parts of candidate 1-D pieces, merged where contacts overlap.

        Where edges are collinear a placement can cross no edge properly and
        still leave the sheet (a part as wide as a channel slid past its end),
        so feasibility is decided between consecutive breakpoints of the
        piece's contact: every ξ where some side of a nearby parallelogram is
        met. Between two breakpoints nothing changes, so one test each.
        """
        if len(idx) == 0:
            return []
        F = pc.F
        # a piece is feasible somewhere only if its middle is, or if it slides along a
        # collinear edge (the only way to leave the sheet without a proper crossing)
        mids = 0.5 * (pc.p0[idx] + pc.p1[idx])
        mid_ok = self.allowed.contains(part, angle, mids)
        idx = idx[mid_ok | self._slides_collinear(pc, F.contact[idx])]
        if len(idx) == 0:
            return []
        order = np.argsort(F.pair_contact, kind="stable")
        sorted_c = F.pair_contact[order]
        pieces = []
        for f in idx:
            c = int(F.contact[f])
            x0, x1 = float(F.x0[f]), float(F.x1[f])
            lo_i, hi_i = np.searchsorted(sorted_c, [c, c + 1])
            rows = order[lo_i:hi_i]
            al = F.pair_alpha[rows].ravel()
            be = F.pair_beta[rows].ravel()
            nz = al != 0
            br = be[nz] / al[nz]
            br = br[(br > x0) & (br < x1)]
            xs = np.unique(np.concatenate([[x0], br, [x1]]))
            a = pc.C.a[c]
            d = pc.C.b[c] - a
            mids = a + (0.5 * (xs[:-1] + xs[1:]))[:, None] * d
            ok = self.allowed.contains(part, angle, mids)
            run_start = None
            for i, good in enumerate(ok):
                if good and run_start is None:
                    run_start = xs[i]
                if not good and run_start is not None:
                    pieces.append((a + run_start * d, a + xs[i] * d))
                    run_start = None
            if run_start is not None:
                pieces.append((a + run_start * d, a + xs[-1] * d))
        if not pieces:
            return []
        merged = shapely.line_merge(shapely.union_all(shapely.linestrings(np.array(pieces))))
        out = []
        tol = self.tol.position
        for line in shapely.get_parts(merged):
            coords = np.asarray(shapely.simplify(line, tol).coords)
            for p0, p1 in zip(coords[:-1], coords[1:]):
                if np.hypot(*(p1 - p0)) > _POINT_TOLERANCES * tol:
                    out.append(FreeSegment((float(p0[0]), float(p0[1])), (float(p1[0]), float(p1[1]))))
        return out

    def _slides_collinear(self, pc: _Pieces, contacts: np.ndarray) -> np.ndarray:
        """Contacts whose segment runs parallel to an edge next to the touching vertex."""
        P, E, C = pc.P, pc.E, pc.C
        j, k, kind = C.pj[contacts], C.ek[contacts], C.kind[contacts]
        seg = C.b[contacts] - C.a[contacts]
        p_in = P.start[j] - P.prev[j]
        p_out = P.end[j] - P.start[j]
        e_in = E.start[k] - E.prev[k]
        e_out = E.end[k] - E.start[k]
        ve = kind == 0
        n1 = np.where(ve[:, None], p_in, e_in)
        n2 = np.where(ve[:, None], p_out, e_out)

        def parallel(a, b):
            cr = np.abs(a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0])
            return cr <= 1e-9 * np.hypot(*a.T) * np.hypot(*b.T)

        return parallel(seg, n1) | parallel(seg, n2)

    # -- queries -----------------------------------------------------------------
    def is_feasible(self, part: Shape, angle: float, x: float, y: float) -> bool:
        return bool(self.allowed.contains(part, angle, np.array([[x, y]]))[0])

    def bottom_left(self, part: Shape, angle: float, batch: int | None = None) -> FreeVertex | None:
        """The feasible free double contact of least x, then least y, of the reference point.

        The plane is swept in vertical slabs, left to right: the first from
        the least feasible x, as wide as the part and holding at least
        ``_FIRST_SLAB`` contacts (all of them in a small case), the next as
        wide as the part, then each twice as wide as the one before. A slab
        computes the contact regions of the contacts meeting it against the parallelograms
        meeting it, and keeps the free-interval ends inside it: an end is made
        by the intervals around it only (an interval wholly left or right of
        the slab can neither cover it nor move it), so those ends are exactly
        the ones of the full computation, while a contact along the sheet's
        bottom edge no longer drags in every parallelogram of the sheet. The
        sweep stops at the first slab holding a feasible end that no later
        slab can beat. ``batch`` is accepted for compatibility and unused.
        """
        tol = self.tol.position
        got = self._contacts(part, angle)
        if got is None or got[1].count == 0:
            return None
        P, C, win = got
        E = self.E
        slack = WINDOW_SLACK * tol
        cminx = np.minimum(C.a[:, 0], C.b[:, 0])
        cmaxx = np.maximum(C.a[:, 0], C.b[:, 0])
        # x-range of each pair's parallelogram box E_k + s e - I_j - t d
        pxmin = np.minimum(P.start[:, 0], P.end[:, 0])
        pxmax = np.maximum(P.start[:, 0], P.end[:, 0])
        exmin = np.minimum(E.start[:, 0], E.end[:, 0])
        exmax = np.maximum(E.start[:, 0], E.end[:, 0])
        pair_lo = exmin[None, :] - pxmax[:, None]
        pair_hi = exmax[None, :] - pxmin[:, None]
        x_end = float(cmaxx.max())
        width = max(float(P.start[:, 0].max() - P.start[:, 0].min()), 1e3 * slack)
        x0 = -math.inf
        # the first slab: as wide as the part from the least feasible x, and holding at least
        # _FIRST_SLAB contacts (a slab costs a few numpy and shapely calls of its own)
        x1 = max(float(cminx.min()), -math.inf if win is None else float(win[0][0])) + width
        if C.count <= _FIRST_SLAB:
            x1 = x_end
        else:
            x1 = max(x1, float(np.partition(cminx, _FIRST_SLAB)[_FIRST_SLAB]))
        best: tuple[float, float] | None = None
        best_vertex = None
        while True:
            lo_x, hi_x = x0 - slack, x1 + slack
            Cs = C.take(np.flatnonzero((cminx <= hi_x) & (cmaxx >= lo_x)))
            if Cs.count:
                j_sel, k_sel = np.nonzero((pair_lo <= hi_x) & (pair_hi >= lo_x))
                Q = _para_in_window(parallelograms(P, E, tol, j_sel, k_sel), win)
                F = free_intervals(Cs, Q, tol)
                found = self._best_end(part, angle, P, Cs, Q, F, win, x0, x1, best)
                if found is not None:
                    best, best_vertex = found
            if x1 >= x_end or (best is not None and best[0] + tol <= x1):
                return best_vertex
            x0, x1 = x1, x1 + width
            width *= 2

    def _best_end(self, part, angle, P, C, Q, F, win, x0, x1, best):
        """The best feasible free-interval end with x in [x0, x1] that beats ``best`` (or None)."""
        tol = self.tol.position
        a = C.a[F.contact]
        d = C.b[F.contact] - a
        p0 = a + F.x0[:, None] * d
        p1 = a + F.x1[:, None] * d
        # candidates: both ends of every free interval
        cand = np.concatenate([p0, p1])
        which = np.concatenate([np.arange(F.count), np.arange(F.count)])
        first = np.concatenate([np.ones(F.count, dtype=bool), np.zeros(F.count, dtype=bool)])
        sel = (cand[:, 0] >= x0) & (cand[:, 0] <= x1)
        if win is not None:
            sel &= np.all(cand >= win[0], axis=1) & np.all(cand <= win[1], axis=1)
        if best is not None:
            sel &= cand[:, 0] <= best[0] + tol
        cand, which, first = cand[sel], which[sel], first[sel]
        # lexicographic (x, y) with x ties within tol broken by y
        corder = np.lexsort((cand[:, 1], cand[:, 0]))
        cand, which, first = cand[corder], which[corder], first[corder]
        found = None
        i = 0
        while i < len(cand):
            if best is not None and cand[i, 0] > best[0] + tol:
                break
            chunk = slice(i, min(len(cand), i + 16))
            ok = self.allowed.contains(part, angle, cand[chunk])
            for off in np.nonzero(ok)[0]:
                x, y = cand[i + off]
                if best is None or x < best[0] - tol or (x <= best[0] + tol and y < best[1]):
                    best = (float(x), float(y))
                    pc = _Pieces(P, self.E, C, Q, F, p0, p1)
                    found = (best, self._vertex(pc, int(which[i + off]), bool(first[i + off]), angle))
            i = chunk.stop
        return found

    def free_space(self, part: Shape, angle: float) -> FreeSpaceSlice:
        """Every feasible placement at ``angle``: regions, exact-fit segments and points."""
        out = FreeSpaceSlice(angle=angle)
        pc = self.pieces(part, angle)
        if pc is None or pc.F.count == 0:
            return out
        tol = self.tol.position
        # ends of adjacent contact regions are the same double contact up to rounding: weld them
        welded, weld_labels = weld(np.concatenate([pc.p0, pc.p1]), 8 * tol)
        pc.p0, pc.p1 = welded[: pc.F.count], welded[pc.F.count:]
        seglen = np.hypot(*(pc.p1 - pc.p0).T)
        is_pt = seglen <= _POINT_TOLERANCES * tol
        # 2-D: faces of the arrangement of the contact regions
        lines = shapely.linestrings(np.stack([pc.p0[~is_pt], pc.p1[~is_pt]], axis=1))
        faces = []
        if len(lines):
            noded = shapely.node(shapely.multilinestrings(lines))
            polys = shapely.get_parts(shapely.polygonize(shapely.get_parts(noded)))
            if len(polys):
                reps = shapely.point_on_surface(polys)
                ok = self.allowed.contains(part, angle, shapely.get_coordinates(reps))
                faces = [p for p, good in zip(polys, ok) if good and p.area > tol * tol]
        regions_geom = _union_faces(faces) if faces else shapely.Polygon()
        for poly in shapely.get_parts(regions_geom):
            if poly.is_empty or poly.geom_type != "Polygon":
                continue
            poly = shapely.orient_polygons(poly)
            shell = np.asarray(poly.exterior.coords)[:-1]
            holes = tuple(np.asarray(r.coords)[:-1] for r in poly.interiors)
            out.regions.append(Region(shell, holes))
        near_regions = _Near(faces, 4 * tol)
        # 1-D: contact regions not on the boundary of a feasible face
        seg_idx = np.nonzero(~is_pt)[0]
        if len(seg_idx):
            mids = 0.5 * (pc.p0[seg_idx] + pc.p1[seg_idx])
            on_region = near_regions(mids)
            out.segments.extend(self._one_dimensional(pc, part, angle, seg_idx[~on_region]))
        near_segments = _Near([shapely.LineString([sg.start, sg.end]) for sg in out.segments], 4 * tol)
        # vertices: every end of a free interval lying on a feasible piece (welded above)
        ends = np.concatenate([pc.p0, pc.p1])
        labels = weld_labels
        n_v = int(labels.max()) + 1
        which = np.concatenate([np.arange(pc.F.count), np.arange(pc.F.count)])
        first = np.concatenate([np.ones(pc.F.count, dtype=bool), np.zeros(pc.F.count, dtype=bool)])
        on_end = near_regions(ends) | near_segments(ends)
        on = np.zeros(n_v, dtype=bool)
        np.logical_or.at(on, labels, on_end)
        rep = np.full(n_v, -1)
        rep[labels[::-1]] = np.arange(len(ends))[::-1]  # first end of each vertex
        pending = np.nonzero(~on)[0]
        isolated = np.zeros(n_v, dtype=bool)
        if len(pending):
            ok = self.allowed.contains(part, angle, ends[rep[pending]])
            isolated[pending[ok]] = True
        keep = np.nonzero(on | isolated)[0]
        # the two contacts of each vertex, from its first end (more may hold at degenerate vertices)
        e = rep[keep]
        own, other = self._end_contacts(pc, which[e], first[e])
        xy = ends[e].tolist()
        made: dict[tuple, Contact] = {}
        kinds = (ContactKind.EDGE_VERTEX, ContactKind.VERTEX_EDGE)

        def contact(t):
            c = made.get(t)
            if c is None:
                c = made[t] = _make(Contact, kind=kinds[t[0]], part_ring=t[1], part_index=t[2],
                                    obstacle_ring=t[3], obstacle_index=t[4])
            return c

        for (x, y), t0, t1, iso in zip(xy, own, other, isolated[keep].tolist()):
            # sorted as _contact_key sorts: edge-vertex before vertex-edge, then the numbers
            pair = (contact(t0),) if t0 == t1 else (contact(t0), contact(t1)) if t0 < t1 else (contact(t1), contact(t0))
            fv = _make(FreeVertex, x=x, y=y, contacts=pair, angle=angle)
            out.vertices.append(fv)
            if iso:
                out.points.append(fv)
        return out

    def _end_contacts(self, pc: _Pieces, f: np.ndarray, at_start: np.ndarray):
        """``_contact`` and ``_blocking_contact`` of many interval ends at once, as int tuples
        ``(kind, part ring, part index, obstacle ring, obstacle index)`` with kind 0 for
        edge-vertex and 1 for vertex-edge (the order of ``_contact_key``)."""
        P, E, C, F = pc.P, pc.E, pc.C, pc.F
        nxt = self._next(P)
        c = F.contact[f]
        j, k, ve = C.pj[c], C.ek[c], C.kind[c] == 0
        own = np.column_stack([np.where(ve, 1, 0), P.ring[j], P.index[j], E.ring[k],
                               np.where(ve, E.index[k], E.start_index[k])])
        code = np.where(at_start, F.end0[f], F.end1[f])
        # the contact segment's own end: a vertex-vertex placement
        jj = np.where(ve | at_start, j, nxt[j])
        seg = np.column_stack([np.where(ve, 0, 1), P.ring[jj], P.index[jj], E.ring[k],
                               np.where(ve, np.where(at_start, E.start_index[k], E.end_index[k]), E.index[k])])
        # a parallelogram side: q = 0 (1) part vertex j (j+1) on edge k; q = 2 (3) vertex k (k+1) on edge j
        row, q = np.divmod(np.maximum(code, 0), 4)
        pair = F.pair_parallelogram[row] if len(F.pair_parallelogram) else np.zeros(len(code), dtype=int)
        qj, qk = pc.Q.j[pair] if pc.Q.count else pair, pc.Q.k[pair] if pc.Q.count else pair
        qjj = np.where(q == 1, nxt[qj], qj)
        side_ve = q <= 1
        side = np.column_stack([np.where(side_ve, 1, 0), P.ring[qjj], P.index[qjj], E.ring[qk],
                                np.where(side_ve, E.index[qk], np.where(q == 2, E.start_index[qk], E.end_index[qk]))])
        other = np.where((code < 0)[:, None], seg, side)
        return list(map(tuple, own.tolist())), list(map(tuple, other.tolist()))


def free_space(part: Shape, obstacles: ObstacleSet, angle: float, tol: Tolerance) -> FreeSpaceSlice:
    """The feasible free space of ``part``'s reference point at ``angle`` (radians)."""
    return FixedAngleSolver(obstacles, tol).free_space(part, angle)


def bottom_left(part: Shape, obstacles: ObstacleSet, angle: float, tol: Tolerance) -> FreeVertex | None:
    """The feasible free double contact of least x, then least y (``None``: no room)."""
    return FixedAngleSolver(obstacles, tol).bottom_left(part, angle)


def is_feasible(part: Shape, obstacles: ObstacleSet, angle: float, x: float, y: float, tol: Tolerance) -> bool:
    return FixedAngleSolver(obstacles, tol).is_feasible(part, angle, x, y)
