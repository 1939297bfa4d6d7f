"""A necessary condition for a part to fit anywhere, at any angle, cheap to ask first.

Proving that a part fits nowhere costs the rotating solver a sweep of every
contact, with no incumbent to cut them short: 39 s for a 12-vertex part on a
hide of baldacci1 already holding two parts, and such questions were most of a
nest of hides at any angle (5 parts placed in 300 s). Most of them have a
short answer: the part holds a disc, or a long segment with room about it,
that the free space does not.

A placement passes the feasibility test's first stage only if the placed part
meets none of the forbidden pieces eroded by the overlap allowance
(feasibility.py). So if every point of a segment (a point, for a disc) is at
least ρ inside the part, every point of the placed segment is at least ρ from
every eroded piece. The distance to the pieces is 1-Lipschitz: over a square
cell of half-side h it is at most its value at the centre plus h√2, and at
least that value less h√2. A branch and bound over cells covering the sheet
keeps the cells that may hold a point that far; a connected set of such points
lies in one 8-connected cluster of them, so when every cluster's box is
shorter across than the segment (or no cell is left, for a disc), the part fits
nowhere, at no angle, mirrored or not (a disc and a segment turn into
themselves). The search stops as soon as it cannot prove that: a point that
far, for a disc; a cluster of cells wholly that far as long as the segment.

The probes are the disc shapely finds (its centre's distance to the part's
boundary: a lower bound of the largest) and segments between vertices of the
part eroded by 0.9, 0.7 and 0.5 of its radius, each checked by sampling its
distance to the part's boundary. The erosion by the allowance gives an exact fit
its room: a gap exactly as wide as the part is 4 tolerances wider between the
eroded pieces.

The same disc cuts each contact's sweep (:func:`disc_arcs`): along a contact
the disc's centre moves Lipschitz in (θ, ξ), so the angles where it comes
nearer a piece than its radius for every ξ hold no feasible placement and
are not swept. On the hide above, a part that fits nowhere (the disc and
segments fit, the part does not) took 33.6 s, now 4.4 s; one that fits, 34.1 s,
now 8.4 s, with the same answer. The part holds more discs than its largest
(:func:`probe_discs`: four more, far apart and large, each at least 0.3 of
its radius), all at once wherever it is placed: a cell of (θ, ξ) where any
one of them is not clear holds no feasible placement. Together they cut where
the one disc cannot (a long part's middle is clear of a piece its ends
reach): on 21 rotating questions of a baldacci1 nest, the same 21 answers bit
for bit in 26 s instead of 164 s, questions proving no place up to 25 times
faster.
"""

from __future__ import annotations

import math
import weakref

import numpy as np
import shapely

from ..geometry import Shape
from . import compiled
from .feasibility import OVERLAP_ALLOWANCE, AllowedRegion

__all__ = ["inscribed_radius", "probes", "holds", "fits_nowhere", "probe_discs", "disc_arcs", "clear_nowhere"]

#: cells examined at most; past it the question is left to the solver (the part may fit)
MAX_CELLS = 200_000

#: subdivisions at most, from cells of half the disc's radius
MAX_DEPTH = 12

#: levels of (angle, ξ) cells per contact arc in :func:`disc_arcs` (at most ``max_cells`` cells a level):
#: on a hide of baldacci1, 5 levels and 1,024 cells cut as much as 12 and 4,096 at a fifth of the cost
DISC_DEPTH = 5


#: per part shape (by identity, while it lives): its inscribed disc, and its probes
_DISCS: "weakref.WeakKeyDictionary[Shape, tuple]" = weakref.WeakKeyDictionary()
_PROBES: "weakref.WeakKeyDictionary[Shape, list]" = weakref.WeakKeyDictionary()
_PROBE_DISCS: "weakref.WeakKeyDictionary[Shape, list]" = weakref.WeakKeyDictionary()

#: discs :func:`disc_arcs` is given besides the inscribed one, and the least radius of one (of its).
#: Chosen on recorded hide questions: 0.6 found no second disc in a part with one wide end (6.9 s
#: to prove no place, 0.9 s with 0.3); the farthest alone (not weighed by radius) cut less
PROBES = 4
PROBE_FLOOR = 0.3


def inscribed_disc(shape: Shape) -> tuple[np.ndarray, float]:
    """A disc inside ``shape``, ``(centre, radius)``: shapely's largest, its radius measured again
    as the centre's distance to the boundary (a lower bound). Radius 0 if none is found, and for an
    outline crossing itself, whose inside is not to be trusted. Memoized per shape."""
    got = _DISCS.get(shape)
    if got is not None:
        return got
    got = np.zeros(2), 0.0
    poly = shape.to_shapely()
    if poly.is_valid and not poly.is_empty and poly.area > 0:
        size = max(poly.bounds[2] - poly.bounds[0], poly.bounds[3] - poly.bounds[1])
        centre = shapely.get_point(shapely.maximum_inscribed_circle(poly, 1e-3 * size), 0)
        if shapely.contains(poly, centre):
            got = np.asarray(centre.coords[0], dtype=float), float(shapely.distance(centre, poly.boundary))
    got[0].setflags(write=False)  # shared by every query of this shape
    _DISCS[shape] = got
    return got


def inscribed_radius(shape: Shape) -> float:
    """The radius of :func:`inscribed_disc`: a lower bound of the largest disc's."""
    return inscribed_disc(shape)[1]


def _long_segment(poly, core, rho: float, tries: int = 64):
    """A long segment ``(a, b)`` of ``core`` (about the part eroded by ρ) whose every point is at
    least ``rho`` inside ``poly``, checked, not assumed; None when none is found. Tried: the pairs of
    the core's vertices, longest first, that the core covers; the distance of the first one's points
    to the part's boundary is sampled every ρ / 100 and, being 1-Lipschitz along it, is at least the
    least sample less half a step."""
    parts = shapely.get_parts(core)
    V = np.concatenate([np.asarray(g.exterior.coords)[:-1] for g in parts if isinstance(g, shapely.Polygon)])
    if len(V) < 2:
        return None
    if len(V) > 400:  # any of them will do: a pair's segment is checked, not assumed
        V = V[np.linspace(0, len(V) - 1, 400).astype(int)]
    d2 = ((V[:, None, :] - V[None, :, :]) ** 2).sum(-1)
    iu = np.triu_indices(len(V), 1)
    order = np.argsort(-d2[iu], kind="stable")[:tries]
    shapely.prepare(core)
    for k in order:
        a, b = V[iu[0][k]], V[iu[1][k]]
        if not shapely.covers(core, shapely.LineString([a, b])):
            continue
        length = float(np.sqrt(d2[iu[0][k], iu[1][k]]))
        n = max(2, math.ceil(length / (0.01 * rho)) + 1)
        pts = shapely.points(a + np.linspace(0.0, 1.0, n)[:, None] * (b - a))
        if shapely.contains(poly, pts).all() and \
                shapely.distance(pts, poly.boundary).min() - 0.5 * length / (n - 1) >= rho:
            return a, b
        return None
    return None


def probes(shape: Shape) -> list[tuple[float, float]]:
    """``(ρ, ℓ)`` pairs: the part holds a segment of length ℓ (a point for 0) whose every point is at
    least ρ inside it. The disc of :func:`inscribed_radius`, then segments at 0.9, 0.7 and 0.5 of
    its radius: an elongated part holds a long one."""
    got = _PROBES.get(shape)
    if got is not None:
        return got
    r = inscribed_radius(shape)  # 0 for an outline crossing itself: no probes, the solver decides
    got = []
    if r > 0:
        got.append((r, 0.0))
        poly = shape.to_shapely()
        for f in (0.9, 0.7, 0.5):
            rho = f * r
            # past ρ by more than the chords of its arcs cut in (8 a quarter: 0.5 %)
            core = shapely.buffer(poly, -1.01 * rho, quad_segs=8)
            if core.is_empty:
                continue
            seg = _long_segment(poly, core, rho)
            if seg is not None:
                got.append((rho, float(np.hypot(*(seg[1] - seg[0])))))
    _PROBES[shape] = got
    return got


def holds(allowed: AllowedRegion, bounds, rho: float, length: float = 0.0) -> bool:
    """Does the box ``bounds`` hold a connected set of points at least ``rho`` from every eroded
    forbidden piece of ``allowed``, at least ``length`` across (a point, for 0)? False only when it
    certainly does not (see the module's docstring); True also when the search gives up (past
    MAX_CELLS cells or MAX_DEPTH subdivisions)."""
    if rho <= 0 or not allowed.pieces:
        return True
    x0, y0, x1, y1 = (float(v) for v in bounds)
    slack = 1e-9 * (abs(rho) + length + max(abs(x0), abs(y0), abs(x1), abs(y1)))
    h = 0.5 * rho  # the cells' half-side
    nx = max(1, math.ceil((x1 - x0) / (2 * h)))
    ny = max(1, math.ceil((y1 - y0) / (2 * h)))
    if nx * ny > MAX_CELLS:
        return True
    gi, gj = np.meshgrid(np.arange(nx), np.arange(ny))
    i, j = gi.ravel(), gj.ravel()
    for _ in range(MAX_DEPTH):
        d = allowed.distances(x0 + (2 * i + 1) * h, y0 + (2 * j + 1) * h)
        if length == 0 and (d >= rho).any():
            return True
        reach = h * math.sqrt(2.0) + slack
        live = d + reach >= rho
        if not live.any():
            return False
        i, j, d = i[live], j[live], d[live]
        if length > 0:
            # the cells cover the far points; a connected set of them lies in one cluster of cells
            if (_extents(*_span(i, j, _clusters(i, j))) * 2 * h < length - slack).all():
                return False
            sure = d - reach >= rho  # cells wholly that far: a cluster of them is one connected set
            if sure.any():
                lo_i, hi_i, lo_j, hi_j = _span(i[sure], j[sure], _clusters(i[sure], j[sure]))
                if (np.maximum(hi_i - lo_i, hi_j - lo_j) * 2 * h >= length + slack).any():
                    return True  # never provably too short
        if 4 * len(i) > MAX_CELLS:
            return True
        h *= 0.5
        i = np.concatenate([2 * i, 2 * i + 1, 2 * i, 2 * i + 1])
        j = np.concatenate([2 * j, 2 * j, 2 * j + 1, 2 * j + 1])
    return True


def _clusters(i: np.ndarray, j: np.ndarray) -> np.ndarray:
    """Labels of the cells (i, j) by 8-connected cluster (cells touching at a corner are one)."""
    n = len(i)
    m = int(j.max()) + 3
    key = i * m + (j + 1)
    order = np.argsort(key, kind="stable")
    skey = key[order]
    A, B = [], []
    for di, dj in ((1, 0), (0, 1), (1, 1), (1, -1)):
        k2 = (i + di) * m + (j + dj + 1)
        pos = np.minimum(np.searchsorted(skey, k2), n - 1)
        hit = skey[pos] == k2
        A.append(np.flatnonzero(hit))
        B.append(order[pos[hit]])
    A, B = np.concatenate(A), np.concatenate(B)
    if compiled.ready(2e-6 * n):  # the propagation's cost, measured (it repeats with the clusters' length)
        return compiled.kernels().cluster_labels(compiled.ints(A), compiled.ints(B), n)
    return _labels_numpy(A, B, n)


def _labels_numpy(A: np.ndarray, B: np.ndarray, n: int) -> np.ndarray:
    """Per cell of ``n``, the least cell of its cluster (cells ``A[k]`` and ``B[k]`` joined): the least
    label propagated to a fixed point. The compiled kernel's reference."""
    labels = np.arange(n)
    while True:
        new = labels.copy()
        np.minimum.at(new, A, labels[B])
        np.minimum.at(new, B, labels[A])
        new = new[new]
        if np.array_equal(new, labels):
            return labels
        labels = new


def self_test() -> bool:
    """Does the compiled kernel label the clusters of a few cells as the propagation does?"""
    A, B = np.array([0, 2, 5, 4], dtype=np.int64), np.array([3, 5, 6, 1], dtype=np.int64)
    return np.array_equal(compiled.kernels().cluster_labels(A, B, 8), _labels_numpy(A, B, 8))


def _span(i, j, labels):
    """Per cluster: the least and greatest i and j of its cells."""
    k = labels.max() + 1
    lo_i, hi_i = np.full(k, np.iinfo(np.int64).max), np.full(k, -1)
    lo_j, hi_j = lo_i.copy(), hi_i.copy()
    np.minimum.at(lo_i, labels, i)
    np.maximum.at(hi_i, labels, i)
    np.minimum.at(lo_j, labels, j)
    np.maximum.at(hi_j, labels, j)
    used = hi_i >= 0
    return lo_i[used], hi_i[used], lo_j[used], hi_j[used]


def _extents(lo_i, hi_i, lo_j, hi_j) -> np.ndarray:
    """Per cluster: the diagonal of its cells' box, in cells (times 2 h: the box's)."""
    return np.hypot(hi_i - lo_i + 1, hi_j - lo_j + 1)


def probe_discs(shape: Shape, extra: int = PROBES, floor: float = PROBE_FLOOR,
                grid: int = 48) -> list[tuple[np.ndarray, float]]:
    """Discs inside ``shape``, ``(centre, radius)``: :func:`inscribed_disc` first, then up to
    ``extra`` more far apart, each of radius at least ``floor`` times its. Placed anywhere, the part
    holds them all at once, so a placement is feasible only where every one is clear of the eroded
    pieces by its radius: together they tell where the part cannot be far better than the one
    disc, which a long part's middle leaves free where its ends are not.

    The centres are points of a ``grid`` over the part's box, inside it, chosen one by one for the
    most of (distance to the nearest chosen) x (radius), at least the first disc's radius from
    every chosen one; each radius is the centre's distance to the part's boundary (GEOS's). None
    for an outline crossing itself (radius 0: its inside is not to be trusted). Memoized per shape."""
    got = _PROBE_DISCS.get(shape)
    if got is not None:
        return got
    c0, r0 = inscribed_disc(shape)
    got = [(c0, r0)] if r0 > 0 else []
    if r0 > 0 and extra > 0:
        poly = shape.to_shapely()
        x0, y0, x1, y1 = poly.bounds
        gx, gy = np.meshgrid(np.linspace(x0, x1, grid), np.linspace(y0, y1, grid))
        P = np.column_stack([gx.ravel(), gy.ravel()])
        pts = shapely.points(P)
        inside = shapely.contains(poly, pts)
        P, pts = P[inside], pts[inside]
        clear = shapely.distance(pts, poly.boundary)
        keep = clear >= floor * r0
        P, clear = P[keep], clear[keep]
        apart = np.hypot(*(P - c0).T)
        for _ in range(extra):
            # far from the discs chosen and large: both make a disc cut where the others do not
            value = np.where(apart >= r0, apart * clear, -1.0)
            if len(P) == 0 or value.max() < 0:
                break
            i = int(np.argmax(value))
            centre = P[i].copy()
            centre.setflags(write=False)
            got.append((centre, float(clear[i])))
            apart = np.minimum(apart, np.hypot(*(P - centre).T))
    _PROBE_DISCS[shape] = got
    return got


def disc_arcs(allowed: AllowedRegion, cd, arcs, discs: list[tuple[np.ndarray, float]], max_cells: int = 1024,
              extent: bool = False, objective: tuple[np.ndarray, float] | None = None):
    """The parts of a contact's ``arcs`` where each of the part's ``discs`` ``(centre, radius)`` may
    be as far from every eroded piece as its radius, at one place along the contact.

    At angle θ and ξ on the contact a disc's centre is at
    ``w = U0 + R(U1 + c) + ξ (e + R f)``, Lipschitz in θ with ``|U1 + c + ξ f|`` (at most
    the larger at ξ = 0 and 1) and in ξ with ``|e| + |f|``; its distance to the pieces is
    then Lipschitz too, and a branch and bound over (θ, ξ) cells drops the cells where some
    disc's distance stays below its radius. The angles of the cells left are kept, merged into
    arcs. On a hide of baldacci1 the inscribed disc alone left 331 of 2,739 radians of arcs to
    sweep (2,046 of 2,962 contacts none) in a question proving no place; with four more discs
    (probe_discs) none, and the question took 1.3 s instead of 10.

    ``extent``: also return the stretch ``(ξ0, ξ1)`` of the contact the cells left span.
    ``objective`` ``(hull, limit)``: cells where the turned part's max x (over its ``hull``, Lipschitz
    as a disc centre is) stays above ``limit`` are dropped too: nothing there beats an incumbent
    of that x (a star's contacts along a crowded sheet edge had discs clear a third of the way,
    every such cell past the incumbent).
    """
    discs = [(c, r) for c, r in discs if r > 0]
    if not discs or not arcs:
        return (arcs, (0.0, 1.0)) if extent else arcs
    C = np.array([c for c, _ in discs])
    R = np.array([r for _, r in discs])[:, None]
    A1 = cd.U1[None, :] + C  # (k, 2)
    L_t = np.maximum(np.hypot(A1[:, 0], A1[:, 1]), np.hypot(A1[:, 0] + cd.f[0], A1[:, 1] + cd.f[1]))[:, None]
    L_x = float(np.hypot(*cd.e) + np.hypot(*cd.f))
    scale = float(np.abs(cd.U0).max() + np.abs(A1).max() + np.abs(cd.e).max() + np.abs(cd.f).max() + R.max())
    slack = 1e-9 * scale

    def where(t, x):
        return _disc_centres(cd.U0[0], cd.U0[1], A1[:, :1], A1[:, 1:], cd.e[0], cd.e[1], cd.f[0], cd.f[1],
                             np.cos(t)[None, :], np.sin(t)[None, :], x[None, :])

    if objective is not None:
        AH = cd.U1[None, :] + objective[0]  # the hull's vertices about the contact's point
        LH_t = float(np.maximum(np.hypot(AH[:, 0], AH[:, 1]), np.hypot(AH[:, 0] + cd.f[0], AH[:, 1] + cd.f[1])).max())
        limit = objective[1] + 1e-9 * (scale + abs(objective[1]) + float(np.abs(AH).max()))

        def far(t, x):
            c, s = np.cos(t)[None, :], np.sin(t)[None, :]
            ex = cd.e[0] + c * cd.f[0] - s * cd.f[1]
            return (cd.U0[0] + c * AH[:, :1] - s * AH[:, 1:] + x[None, :] * ex).max(axis=0)

    out = []
    xlo, xhi = math.inf, -math.inf
    for a, b in arcs:
        nt, nx = (int(v) for v in _first_grid(np.float64(b - a), L_t[:, 0], np.float64(L_x), R[:, 0]))
        ht, hx = 0.5 * (b - a) / nt, 0.5 / nx
        gt, gx = np.meshgrid(a + (2 * np.arange(nt) + 1) * ht, (2 * np.arange(nx) + 1) * hx)
        t, x = gt.ravel(), gx.ravel()
        sure_t, sure_h = [], []
        for _ in range(DISC_DEPTH):
            reach = L_t * ht + L_x * hx + slack
            g = _disc_gaps(allowed, *where(t, x), R, reach)
            live = (g + reach >= R).all(axis=0)
            sure = live & (g - reach >= R).all(axis=0)
            if objective is not None:
                F, reach_f = far(t, x), LH_t * ht + L_x * hx
                live &= F - reach_f <= limit
                sure &= F + reach_f <= limit
            sure_t.append(t[sure])
            sure_h.append(np.full(int(sure.sum()), ht))
            if sure.any():
                xlo, xhi = min(xlo, float(x[sure].min()) - hx), max(xhi, float(x[sure].max()) + hx)
            t, x = t[live & ~sure], x[live & ~sure]
            if len(t) == 0 or 4 * len(t) > max_cells:
                break
            ht, hx = 0.5 * ht, 0.5 * hx
            t = np.concatenate([t - ht, t + ht, t - ht, t + ht])
            x = np.concatenate([x - hx, x - hx, x + hx, x + hx])
        if len(t):
            xlo, xhi = min(xlo, float(x.min()) - hx), max(xhi, float(x.max()) + hx)
        mid, half = np.concatenate(sure_t + [t]), np.concatenate(sure_h + [np.full(len(t), ht)])
        if len(mid) == 0:
            continue
        lo, hi = mid - half, mid + half
        o = np.argsort(lo, kind="stable")
        lo, hi = np.maximum(lo[o], a), np.minimum(hi[o], b)
        run_lo, run_hi = float(lo[0]), float(hi[0])
        # gaps shorter than an eighth of the arc are swept through: each arc costs a sweep's setup
        bridge = (b - a) / 8
        for l, h in zip(lo[1:].tolist(), hi[1:].tolist()):
            if l <= run_hi + bridge:
                run_hi = max(run_hi, h)
            else:
                out.append((run_lo, run_hi))
                run_lo, run_hi = l, h
        out.append((run_lo, run_hi))
    if extent:
        return out, (max(xlo, 0.0), min(xhi, 1.0))
    return out


def _disc_centres(u0x, u0y, a1x, a1y, ex, ey, fx, fy, c, s, x):
    """Where a disc's centre is at angle θ (``c, s`` its cosine and sine) and ξ = ``x`` along a
    contact: ``U0 + R_θ (U1 + centre) + ξ (e + R_θ f)``, ``a1`` = U1 + centre, every argument
    broadcast against the others (disc_arcs' cells of one contact, clear_nowhere's of many)."""
    dx, dy = ex + c * fx - s * fy, ey + s * fx + c * fy
    return u0x + c * a1x - s * a1y + x * dx, u0y + s * a1x + c * a1y + x * dy


def _disc_gaps(allowed: AllowedRegion, wx: np.ndarray, wy: np.ndarray, R, reach) -> np.ndarray:
    """The distances ``g`` of the disc centres ``(wx, wy)`` (discs by rows) to the eroded pieces, as
    far as the cells' tests ``g + reach >= R`` and ``g - reach >= R`` need them: each test gives
    what the exact distances give. A distance at least ``R + reach`` (a margin past rounding) is
    capped there, and once one below ``R - reach`` (less the margin) is found the others are not
    measured: the pieces past the cap, and the rest of a point's once it is under the stop, are
    not walked (most of the cells of a crowded sheet die, a disc deep in a placed part)."""
    R = np.broadcast_to(np.asarray(R, dtype=float), wx.shape)
    reach = np.broadcast_to(np.asarray(reach, dtype=float), wx.shape)
    margin = 1e-9 * (np.abs(R) + np.abs(reach))
    got = allowed.distances(wx.ravel(), wy.ravel(), cap=(R + reach + margin).ravel(),
                            stop=(R - reach - margin).ravel())
    return got.reshape(wx.shape)


def _first_grid(span, L_t, L_x, R):
    """disc_arcs' first grid over an arc of ``span`` radians and the whole segment: ``nt`` x ``nx``
    cells, each no wider than the discs' radii ``R`` (``(k,)``) allow by the Lipschitz constants
    ``L_t`` (``(..., k)``, per disc) and ``L_x`` (``(...)``)."""
    nt = np.maximum(1, np.ceil((span[..., None] * L_t / R).max(axis=-1))).astype(np.int64)
    nx = np.maximum(1, np.ceil((L_x[..., None] / R).max(axis=-1))).astype(np.int64)
    return nt, nx


#: cells clear_nowhere evaluates at once (times the discs, points for the distances)
_CELLS_AT_ONCE = 1 << 17


def clear_nowhere(allowed: AllowedRegion, cds, arcs_list, discs: list[tuple[np.ndarray, float]]) -> np.ndarray:
    """For each contact of ``cds`` (over its ``arcs`` and the whole of its segment): does the first
    level of :func:`disc_arcs`' cells already prove that some disc comes nearer an eroded piece than
    its radius everywhere, so that ``disc_arcs`` would keep none of its angles?

    The same cells and bounds as ``disc_arcs``' first level, for many contacts in one call of the
    distances: on the samples' cam 83,000 contacts of 83,500 with a bound under the incumbent died
    there, and asking ``disc_arcs`` one contact at a time cost more than the sweeps.
    """
    n = len(cds)
    discs = [(c, r) for c, r in discs if r > 0]
    if not discs or n == 0:
        return np.zeros(n, dtype=bool)
    C = np.array([c for c, _ in discs])
    R = np.array([r for _, r in discs])
    U0 = np.array([cd.U0 for cd in cds])
    A1 = np.array([cd.U1 for cd in cds])[:, None, :] + C[None, :, :]  # (n, k, 2)
    e = np.array([cd.e for cd in cds])
    f = np.array([cd.f for cd in cds])
    L_t = np.maximum(np.hypot(A1[..., 0], A1[..., 1]), np.hypot(A1[..., 0] + f[:, None, 0], A1[..., 1] + f[:, None, 1]))
    L_x = np.hypot(e[:, 0], e[:, 1]) + np.hypot(f[:, 0], f[:, 1])
    scale = (np.abs(U0).max(axis=1) + np.abs(A1).max(axis=(1, 2)) + np.abs(e).max(axis=1) + np.abs(f).max(axis=1)
             + R.max())
    owner = np.array([i for i, arcs in enumerate(arcs_list) for _ in arcs], dtype=np.int64)
    if owner.size == 0:
        return np.ones(n, dtype=bool)
    a = np.array([lo for arcs in arcs_list for lo, _ in arcs])
    b = np.array([hi for arcs in arcs_list for _, hi in arcs])
    nt, nx = _first_grid(b - a, L_t[owner], L_x[owner], R)
    counts = nt * nx
    if counts.sum() > _CELLS_AT_ONCE and n > 1:  # memory stays bounded: half the contacts at a time
        h = n // 2
        return np.concatenate([clear_nowhere(allowed, cds[:h], arcs_list[:h], discs),
                               clear_nowhere(allowed, cds[h:], arcs_list[h:], discs)])
    ht, hx = 0.5 * (b - a) / nt, 0.5 / nx
    arc = np.repeat(np.arange(len(a)), counts)
    local = np.arange(int(counts.sum())) - np.repeat(np.cumsum(counts) - counts, counts)
    it, ix = np.divmod(local, nx[arc])
    t = a[arc] + (2 * it + 1) * ht[arc]
    x = (2 * ix + 1) * hx[arc]
    o = owner[arc]
    wx, wy = _disc_centres(U0[o, 0], U0[o, 1], A1[o, :, 0].T, A1[o, :, 1].T, e[o, 0], e[o, 1], f[o, 0], f[o, 1],
                           np.cos(t), np.sin(t), x)  # (k, cells)
    reach = L_t[o].T * ht[arc] + L_x[o] * hx[arc] + 1e-9 * scale[o]
    g = _disc_gaps(allowed, wx, wy, R[:, None], reach)
    live = (g + reach >= R[:, None]).all(axis=0)
    return np.bincount(o, weights=live, minlength=n) == 0


def fits_nowhere(part: Shape, allowed: AllowedRegion) -> bool:
    """Certainly no placement of ``part``, at any angle, passes the first stage of ``allowed``'s test."""
    c = allowed.obstacles.container
    if c is None:
        return False
    # a centre just outside the sheet (the frame is eroded too) is still in this box
    x0, y0, x1, y1 = c.bounds
    pad = 2 * OVERLAP_ALLOWANCE * allowed.tol.position
    box = (x0 - pad, y0 - pad, x1 + pad, y1 + pad)
    return any(not holds(allowed, box, rho, length) for rho, length in probes(part))
