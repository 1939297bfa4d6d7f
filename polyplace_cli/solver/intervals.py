"""Contact regions: contact segments minus the forbidden parallelograms (ALGORITHM.md §3-4).

For an edge pair (part edge ``j``, obstacle edge ``k``) the translations for
which the placed edge *properly crosses* the obstacle edge form an open
parallelogram. We write it as four strict linear inequalities ``a_q · u < b_q``
in distance units (unit normals), which is how the tolerance enters (§7): a
crossing counts only where both segments reach more than ``tol`` beyond the
other's line. Exact fits therefore survive as free points instead of turning
into collisions.

Restricted to a contact segment ``u(ξ) = A + ξ (B - A)`` each inequality is
``α ξ < β``; the blocked ξ-set of a pair is the open interval ``(λ, μ)``.
The contact region is ``[0, 1]`` minus the union of those intervals: a sorted
sweep, vectorized over every contact at once.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import shapely

from . import compiled
from .contacts import ContactSegments, ObstacleEdges, PartEdges

__all__ = ["Parallelograms", "FreeIntervals", "parallelograms", "free_intervals", "next_in_ring"]


def next_in_ring(ring: np.ndarray) -> np.ndarray:
    """Index of the next element of each element's ring (rings stored contiguously)."""
    n = len(ring)
    nxt = np.arange(1, n + 1)
    if n == 0:
        return nxt
    last = np.ones(n, dtype=bool)
    last[:-1] = ring[1:] != ring[:-1]
    first = np.ones(n, dtype=bool)
    first[1:] = ring[1:] != ring[:-1]
    nxt[last] = np.nonzero(first)[0]
    return nxt


@dataclass(frozen=True, eq=False)
class Parallelograms:
    """The forbidding edge pairs, as four half-planes each (strict ``a·u < b``)."""

    j: np.ndarray  # (p,) part edge
    k: np.ndarray  # (p,) obstacle edge
    a: np.ndarray  # (p, 4, 2)
    b: np.ndarray  # (p, 4)
    lo: np.ndarray  # (p, 2) bounding box
    hi: np.ndarray  # (p, 2)

    @property
    def count(self) -> int:
        return len(self.j)


def _edge_columns(start: np.ndarray, end: np.ndarray):
    """Per edge: direction (x, y) and unit left normal (x, y), as contiguous columns."""
    dx = end[:, 0] - start[:, 0]
    dy = end[:, 1] - start[:, 1]
    ln = np.hypot(dx, dy)
    return dx, dy, -dy / ln, dx / ln


def parallelograms(P: PartEdges, E: ObstacleEdges, tol: float, j_sel=None, k_sel=None) -> Parallelograms:
    """Forbidden parallelograms of every non-parallel pair (or of the pairs given).

    Invariant used by ``free_intervals``: ``a[:, 1] == -a[:, 0]`` and
    ``a[:, 3] == -a[:, 2]`` (each pair of sides is one strip).
    """
    if j_sel is None:
        j_sel = np.repeat(np.arange(P.count), E.count)
        k_sel = np.tile(np.arange(E.count), P.count)
    if compiled.ready(1e-4 + 1.5e-7 * len(j_sel)):  # numpy's cost, measured (mao, fu; 9,000 pairs 2.4 ms)
        return _parallelograms_compiled(P, E, tol, j_sel, k_sel)
    return _parallelograms_numpy(P, E, tol, j_sel, k_sel)


def _parallelograms_compiled(P: PartEdges, E: ObstacleEdges, tol: float, j_sel, k_sel) -> Parallelograms:
    f, i = compiled.floats, compiled.ints
    return Parallelograms(*compiled.kernels().parallelograms(f(P.start), f(P.end), f(E.start), f(E.end), float(tol),
                                                             i(j_sel), i(k_sel)))


def _parallelograms_numpy(P: PartEdges, E: ObstacleEdges, tol: float, j_sel, k_sel) -> Parallelograms:
    pdx, pdy, pnx, pny = _edge_columns(P.start, P.end)
    edx, edy, enx, eny = _edge_columns(E.start, E.end)
    # per pair, column by column (every value depends on its pair only)
    dx, dy = pdx[j_sel], pdy[j_sel]
    nex, ney = enx[k_sel], eny[k_sel]
    s_e = nex * dx + ney * dy  # how far edge j reaches across edge k's line
    ex, ey = edx[k_sel], edy[k_sel]
    ndx, ndy = pnx[j_sel], pny[j_sel]
    t_d = ndx * ex + ndy * ey
    # a crossing deeper than tol needs both edges to reach more than 2 tol across
    keep = (np.abs(s_e) > 2 * tol) & (np.abs(t_d) > 2 * tol)
    if not keep.all():
        sel = np.flatnonzero(keep)
        j_sel, k_sel = j_sel[sel], k_sel[sel]
        dx, dy, nex, ney, s_e, ex, ey, ndx, ndy, t_d = (
            v[sel] for v in (dx, dy, nex, ney, s_e, ex, ey, ndx, ndy, t_d))
    Ijx, Ijy = P.start[:, 0][j_sel], P.start[:, 1][j_sel]
    Ekx, Eky = E.start[:, 0][k_sel], E.start[:, 1][k_sel]
    sig = np.sign(s_e)
    tau = np.sign(t_d)
    ox, oy = Ekx - Ijx, Eky - Ijy
    c0 = nex * -ox + ney * -oy
    c1 = ndx * ox + ndy * oy
    p = len(j_sel)
    a = np.empty((p, 4, 2))
    b = np.empty((p, 4))
    # q = 0: part vertex j beyond edge k's line; q = 1: part vertex j+1 on the other side
    a0x, a0y = sig * nex, sig * ney
    a[:, 0, 0], a[:, 0, 1] = a0x, a0y
    a[:, 1, 0], a[:, 1, 1] = -a0x, -a0y
    b[:, 0] = -tol - sig * c0
    b[:, 1] = -tol + sig * (c0 + s_e)
    # q = 2: obstacle vertex k beyond part edge j's line; q = 3: vertex k+1 on the other side
    a2x, a2y = -tau * ndx, -tau * ndy
    a[:, 2, 0], a[:, 2, 1] = a2x, a2y
    a[:, 3, 0], a[:, 3, 1] = -a2x, -a2y
    b[:, 2] = -tol - tau * c1
    b[:, 3] = -tol + tau * (c1 + t_d)
    # bounding box of the (unshrunk) parallelogram E_k + s e - I_j - t d
    lo = np.empty((p, 2))
    hi = np.empty((p, 2))
    for axis, o, e_, d_ in ((0, ox, ex, dx), (1, oy, ey, dy)):
        lo[:, axis] = o + np.minimum(e_, 0.0) - np.maximum(d_, 0.0)
        hi[:, axis] = o + np.maximum(e_, 0.0) - np.minimum(d_, 0.0)
    return Parallelograms(j_sel, k_sel, a, b, lo, hi)


class FreeIntervals:
    """Free sub-intervals ``[x0, x1]`` of contact segments, with what ends them.

    ``end0``/``end1`` name the blocking side at each end: ``-1`` for the
    contact segment's own end point, else ``4 * row + q`` (row into the
    examined pairs, q as in ``parallelograms``).

    Every (contact, parallelogram) pair examined is kept, with its exact
    sides ``alpha ξ < beta`` (``pair_alpha``, ``pair_beta``: (rows, 4), made
    on first use from the two strips' columns: ``alpha[:, 1] == -alpha[:, 0]``,
    ``alpha[:, 3] == -alpha[:, 2]``).
    """

    __slots__ = ("contact", "x0", "x1", "end0", "end1", "pair_contact", "pair_parallelogram",
                 "_al0", "_al2", "_beta", "_alpha4", "_beta4")

    def __init__(self, contact, x0, x1, end0, end1, pair_contact, pair_parallelogram, al0, al2, exact_beta):
        self.contact = contact  # (f,) index into the ContactSegments
        self.x0 = x0
        self.x1 = x1
        self.end0 = end0
        self.end1 = end1
        self.pair_contact = pair_contact
        self.pair_parallelogram = pair_parallelogram
        self._al0 = al0  # (rows,) alpha of side 0 (side 1: its negative)
        self._al2 = al2  # (rows,) alpha of side 2 (side 3: its negative)
        self._beta = exact_beta  # four (rows,) columns: exact beta of each side
        self._alpha4 = self._beta4 = None

    @property
    def count(self) -> int:
        return len(self.contact)

    @property
    def pair_alpha(self) -> np.ndarray:
        if self._alpha4 is None:
            a = np.empty((len(self._al0), 4))
            a[:, 0] = self._al0
            a[:, 1] = -self._al0
            a[:, 2] = self._al2
            a[:, 3] = -self._al2
            self._alpha4 = a
        return self._alpha4

    @property
    def pair_beta(self) -> np.ndarray:
        if self._beta4 is None:
            self._beta4 = np.column_stack(self._beta) if len(self._al0) else np.zeros((0, 4))
        return self._beta4

    def side_ratio(self, code: np.ndarray) -> np.ndarray:
        """``beta / alpha`` of the sides named by end codes (all ``>= 0``): where each is met."""
        row, q = np.divmod(code, 4)
        out = np.empty(len(code))
        for side in range(4):
            m = q == side
            if m.any():
                r = row[m]
                al = self._al0[r] if side < 2 else self._al2[r]
                out[m] = self._beta[side][r] / (al if side % 2 == 0 else -al)
        return out


def _envelopes(lo: np.ndarray, hi: np.ndarray):
    """Geometries whose envelopes are the boxes [lo, hi] (a diagonal is cheaper to make than a box)."""
    return shapely.linestrings(np.stack([lo, hi], axis=1))


def candidate_pairs(C: ContactSegments, Q: Parallelograms) -> tuple[np.ndarray, np.ndarray]:
    """(contact, parallelogram) pairs whose bounding boxes meet (locality, §6), by contact."""
    return box_pairs(np.minimum(C.a, C.b), np.maximum(C.a, C.b), Q)


def box_pairs(lo: np.ndarray, hi: np.ndarray, Q: Parallelograms) -> tuple[np.ndarray, np.ndarray]:
    """``candidate_pairs`` of the contacts whose boxes are ``[lo, hi]`` (rows), for callers that have them."""
    if len(lo) == 0 or Q.count == 0:
        z = np.zeros(0, dtype=int)
        return z, z
    if compiled.ready(5e-5 + 2e-6 * (len(lo) + Q.count)):  # shapely's cost, measured (2.2 us a box)
        return compiled.kernels().box_pairs(lo, hi, compiled.floats(Q.lo), compiled.floats(Q.hi))
    return _box_pairs_shapely(lo, hi, Q.lo, Q.hi)


def _box_pairs_shapely(lo, hi, qlo, qhi) -> tuple[np.ndarray, np.ndarray]:
    """candidate_pairs by shapely's tree, in the kernel's order: by contact, then parallelogram
    (the order decides which of two parallelograms ending a free interval at the same point
    names its end, so the two must agree)."""
    tree = shapely.STRtree(_envelopes(qlo, qhi))
    ci, pi = tree.query(_envelopes(lo, hi))
    o = np.lexsort((pi, ci))
    return ci[o], pi[o]


def _sides(Q: Parallelograms):
    """Columns (views) of the two strips' normals and the four offsets. Not cached on ``Q``:
    callers that keep parallelograms count their bytes."""
    a, b = Q.a, Q.b
    return a[:, 0, 0], a[:, 0, 1], a[:, 2, 0], a[:, 2, 1], b[:, 0], b[:, 1], b[:, 2], b[:, 3]


def _restricted(nx_, ny_, b_lo, b_hi, ci, pi, Dx, Dy, cax, cay):
    """One strip (sides ``n·u < b_lo`` and ``-n·u < b_hi``) restricted to each pair's contact segment
    ``u = A + ξ D``: ``(α, β_lo, β_hi)`` with the sides ``α ξ < β_lo`` and ``-α ξ < β_hi``."""
    nx, ny = nx_[pi], ny_[pi]
    al = nx * Dx + ny * Dy
    aA = nx * cax[ci] + ny * cay[ci]
    return al, b_lo[pi] - aA, b_hi[pi] + aA


def _strip(al: np.ndarray, be_lo: np.ndarray, be_hi: np.ndarray):
    """One strip ``al ξ < be_lo`` and ``-al ξ < be_hi`` as a ξ-interval (λ, μ).

    ``neg`` (``al < 0``) says which side is the lower bound: λ is
    ``be_lo / al`` then, else ``-be_hi / al``. The strip has positive width,
    so that is the smaller of the two ratios unless rounding made its sides
    cross: such rows, and rows with ``al == 0`` and some ``be <= 0`` (the
    line misses the strip), are ``never`` blocked.
    """
    with np.errstate(divide="ignore", invalid="ignore"):
        r_lo = be_lo / al
        r_hi = -(be_hi / al)  # = be_hi / -al exactly
        neg = al < 0
        lam = np.minimum(r_lo, r_hi)
        mu = np.maximum(r_lo, r_hi)
        never = (r_lo > r_hi) == neg  # crossed sides (equal ratios: an empty interval anyway)
    zero = al == 0
    if zero.any():
        lam[zero] = -np.inf
        mu[zero] = np.inf
        never[zero] = (be_lo[zero] <= 0) | (be_hi[zero] <= 0)
    return lam, mu, neg, never


def free_intervals(C: ContactSegments, Q: Parallelograms, tol: float, ci=None, pi=None) -> FreeIntervals:
    """Each contact segment minus the union of the open parallelograms meeting it.

    End codes are ``4 * row + q`` with ``row`` into the examined pairs
    (``pair_contact``/``pair_parallelogram``) and ``q`` the active side, or
    ``-1`` at the contact segment's own end. Answered by the compiled kernel
    once it is ready (compiled.py), bit for bit the same as by numpy.
    """
    if ci is None:
        ci, pi = candidate_pairs(C, Q)
    if compiled.ready(4e-4 + 1e-6 * len(ci)):  # numpy's cost, measured
        return _free_intervals_compiled(C, Q, tol, ci, pi)
    return _free_intervals_numpy(C, Q, tol, ci, pi)


def _free_intervals_compiled(C: ContactSegments, Q: Parallelograms, tol: float, ci, pi) -> FreeIntervals:
    contact, x0, x1, e0, e1, pc, pp, al0, al2, *beta = compiled.kernels().free_intervals(
        compiled.floats(C.a), compiled.floats(C.b), compiled.floats(Q.a), compiled.floats(Q.b),
        compiled.ints(ci), compiled.ints(pi), float(tol))
    return FreeIntervals(contact, x0, x1, e0, e1, pc, pp, al0, al2, tuple(beta))


def self_test() -> bool:
    """Do the compiled kernels answer the small case of contacts.self_test_case as numpy and shapely
    do, bit for bit, and order roots as lexsort does?"""
    from .contacts import contact_segments, self_test_case

    tol = 1e-6
    P, E = self_test_case(tol)
    C, Q = contact_segments(P, E), parallelograms(P, E, tol)
    lo, hi = np.minimum(C.a, C.b), np.maximum(C.a, C.b)
    ci, pi = _box_pairs_shapely(lo, hi, Q.lo, Q.hi)
    kci, kpi = compiled.kernels().box_pairs(lo, hi, compiled.floats(Q.lo), compiled.floats(Q.hi))
    j_all, k_all = np.repeat(np.arange(P.count), E.count), np.tile(np.arange(E.count), P.count)
    if not same_parallelograms(_parallelograms_compiled(P, E, tol, j_all, k_all),
                               _parallelograms_numpy(P, E, tol, j_all, k_all)):
        return False
    a, b = _free_intervals_numpy(C, Q, tol, ci, pi), _free_intervals_compiled(C, Q, tol, ci, pi)
    same = [np.array_equal(getattr(a, f), getattr(b, f)) for f in
            ("contact", "x0", "x1", "end0", "end1", "pair_contact", "pair_parallelogram", "pair_alpha", "pair_beta")]
    # trig's merge of roots: by form, then angle, ties in their order, NaN last
    idx = np.array([3, 1, 3, 0, 1, 3, 0], dtype=np.int64)
    th = np.array([0.5, np.nan, 0.5, 2.0, 0.1, 0.2, 1.0])
    merged = np.array_equal(compiled.kernels().order_by_index_then(idx, th), np.lexsort((th, idx)))
    return (merged and a.count > 0 and all(same) and len(ci) > 0 and np.array_equal(ci, kci)
            and np.array_equal(pi, kpi))


def same_parallelograms(p: Parallelograms, q: Parallelograms) -> bool:
    """Bit for bit the same rows, signed zeros included (the kernel's and numpy's, for the self-test
    and the tests)."""
    return compiled.same_bits(*((getattr(p, f), getattr(q, f)) for f in ("j", "k", "a", "b", "lo", "hi")))


def _free_intervals_numpy(C: ContactSegments, Q: Parallelograms, tol: float, ci, pi) -> FreeIntervals:
    n0x, n0y, n2x, n2y, b0, b1, b2, b3 = _sides(Q)
    cax, cay = C.a[:, 0], C.a[:, 1]
    cdx, cdy = C.b[:, 0] - cax, C.b[:, 1] - cay
    # first the strip of the two sides parallel to the obstacle edge (q = 0, 1): most pairs
    # whose boxes meet miss it, and the other strip (q = 2, 3) is computed only for the rest
    Dx, Dy = cdx[ci], cdy[ci]
    al0, be0, be1 = _restricted(n0x, n0y, b0, b1, ci, pi, Dx, Dy, cax, cay)
    lam01, mu01, neg01, never01 = _strip(al0, be0, be1)
    hit = np.maximum(lam01, 0.0) < np.minimum(mu01, 1.0)
    hit &= ~never01
    sel = np.flatnonzero(hit)
    ci, pi = ci[sel], pi[sel]
    Dx, Dy, al0, be0, be1, lam01, mu01, neg01 = (v[sel] for v in (Dx, Dy, al0, be0, be1, lam01, mu01, neg01))
    al2, be2, be3 = _restricted(n2x, n2y, b2, b3, ci, pi, Dx, Dy, cax, cay)
    lam23, mu23, neg23, never = _strip(al2, be2, be3)
    lam = np.maximum(lam01, lam23)
    mu = np.minimum(mu01, mu23)
    # open intervals: ξ = 0 is blocked only where λ < 0, ξ = 1 only where μ > 1
    blocked = np.maximum(lam, 0.0) < np.minimum(mu, 1.0)
    blocked &= ~never
    # a contact one interval covers whole (ends included) has no free interval: drop its rows
    covered = np.zeros(C.count, dtype=bool)
    covered[ci[blocked & (lam < 0) & (mu > 1)]] = True
    bsel = np.flatnonzero(blocked & ~covered[ci])
    c_b, lam, mu = ci[bsel], lam[bsel], mu[bsel]
    # the active side of each bound; ties go to the lower q (as an argmax over q would):
    # λ is side 0 of the first strip where al0 < 0, else side 1; side 2 of the second where al2 < 0, else 3
    n01, n23 = neg01[bsel], neg23[bsel]
    up = lam23[bsel] > lam01[bsel]
    q_lam = np.where(up, 3 - n23, 1 - n01)
    dn = mu23[bsel] < mu01[bsel]
    q_mu = np.where(dn, 2 + n23, n01.astype(np.int64))
    end_lam = np.where(lam > 0, 4 * bsel + q_lam, -1)
    end_mu = np.where(mu < 1, 4 * bsel + q_mu, -1)

    # sweep: sort by (contact, λ); a running maximum of μ per contact
    order = _order_by_contact_then(c_b, lam)
    c_b, lam, mu, end_lam, end_mu = c_b[order], lam[order], mu[order], end_lam[order], end_mu[order]
    np.minimum(mu, 1.5, out=mu)  # keep the keys of contact c inside (4c, 4c + 1.5]
    key = 4.0 * c_b + mu
    n_b = len(key)
    run = np.maximum.accumulate(key) if n_b else key
    setter = np.where(key >= run, np.arange(n_b), 0)
    holder = np.maximum.accumulate(setter) if n_b else setter  # interval holding the running max
    first = np.ones(n_b, dtype=bool)
    first[1:] = c_b[1:] != c_b[:-1]
    last = np.ones(n_b, dtype=bool)
    last[:-1] = first[1:]

    prev_run = np.empty(n_b)
    prev_hold = np.empty(n_b, dtype=int)
    prev_run[1:] = run[:-1] - 4.0 * c_b[1:]
    prev_hold[1:] = holder[:-1]
    prev_run[first] = 0.0
    prev_hold[first] = -1
    # gap before each interval: [prev_run, λ]
    g_before = np.flatnonzero(lam >= prev_run)
    ph = prev_hold[g_before]
    gb_e0 = np.where(ph >= 0, end_mu[np.maximum(ph, 0)], -1)
    # gap after the last interval: [run, 1]
    li = np.flatnonzero(last)
    last_run = run[li] - 4.0 * c_b[li]
    g_after = last_run <= 1.0
    li = li[g_after]
    # contacts blocked by nothing are free along their whole segment
    touched = covered
    touched[c_b] = True
    untouched = np.flatnonzero(~touched)
    n_u = len(untouched)
    contact = np.concatenate([c_b[g_before], c_b[li], untouched])
    x0 = np.concatenate([prev_run[g_before], last_run[g_after], np.zeros(n_u)])
    x1 = np.concatenate([lam[g_before], np.ones(len(li) + n_u)])
    e0 = np.concatenate([gb_e0, end_mu[holder[li]], np.full(n_u, -1)]).astype(int)
    e1 = np.concatenate([end_lam[g_before], np.full(len(li) + n_u, -1)]).astype(int)
    # the unshrunk sides: b_q carried -tol
    F = FreeIntervals(contact, x0, x1, e0, e1, ci, pi, al0, al2, tuple(be + tol for be in (be0, be1, be2, be3)))
    F.x0 = x0 = _snap(x0, e0, F)
    F.x1 = x1 = _snap(x1, e1, F)
    # an overlap shallower than tol is touching: snapped ends may cross; meet in the middle
    crossed = x0 > x1
    if crossed.any():
        mid = 0.5 * (x0 + x1)
        F.x0 = np.where(crossed, mid, x0)
        F.x1 = np.where(crossed, mid, x1)
    return F


def _order_by_contact_then(c: np.ndarray, lam: np.ndarray) -> np.ndarray:
    """Exactly ``np.lexsort((lam, c))``, faster: numpy sorts complex numbers by real part,
    then imaginary part, so one stable sort of ``c + i λ`` does it."""
    z = np.empty(len(c), dtype=np.complex128)
    z.real = c
    z.imag = lam
    return np.argsort(z, kind="stable")


def _snap(x: np.ndarray, code: np.ndarray, F: FreeIntervals) -> np.ndarray:
    """Move interval ends from the shrunk parallelogram side to the exact one.

    The shrunk sides decide *whether* a crossing blocks (§7); the double
    contact itself is where the unshrunk side - the other contact's line - is
    met, so exact fits come out exact.
    """
    has = np.flatnonzero(code >= 0)
    if not len(has):
        return x
    x = x.copy()
    x[has] = np.clip(F.side_ratio(code[has]), 0.0, 1.0)
    return x
