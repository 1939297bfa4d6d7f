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


def parallelograms(P: PartEdges, E: ObstacleEdges, tol: float, j_sel=None, k_sel=None) -> Parallelograms:
    """Forbidden parallelograms of every non-parallel pair (or of the pairs given)."""
    if j_sel is None:
        jj, kk = np.meshgrid(np.arange(P.count), np.arange(E.count), indexing="ij")
        j_sel, k_sel = jj.ravel(), kk.ravel()
    d = P.end[j_sel] - P.start[j_sel]
    e = E.end[k_sel] - E.start[k_sel]
    ld = np.hypot(d[:, 0], d[:, 1])
    le = np.hypot(e[:, 0], e[:, 1])
    n_e = np.column_stack((-e[:, 1], e[:, 0])) / le[:, None]
    n_d = np.column_stack((-d[:, 1], d[:, 0])) / ld[:, None]
    s_e = np.einsum("ij,ij->i", n_e, d)  # how far edge j reaches across edge k's line
    t_d = np.einsum("ij,ij->i", n_d, e)
    # a crossing deeper than tol needs both edges to reach more than 2 tol across
    keep = (np.abs(s_e) > 2 * tol) & (np.abs(t_d) > 2 * tol)
    j_sel, k_sel = j_sel[keep], k_sel[keep]
    n_e, n_d, s_e, t_d = n_e[keep], n_d[keep], s_e[keep], t_d[keep]
    Ij = P.start[j_sel]
    Ek = E.start[k_sel]
    sig = np.sign(s_e)
    tau = np.sign(t_d)
    c0 = np.einsum("ij,ij->i", n_e, Ij - Ek)
    c1 = np.einsum("ij,ij->i", n_d, Ek - Ij)
    a = np.empty((len(j_sel), 4, 2))
    b = np.empty((len(j_sel), 4))
    # q = 0: part vertex j beyond edge k's line; q = 1: part vertex j+1 on the other side
    a[:, 0] = sig[:, None] * n_e
    b[:, 0] = -tol - sig * c0
    a[:, 1] = -sig[:, None] * n_e
    b[:, 1] = -tol + sig * (c0 + s_e)
    # q = 2: obstacle vertex k beyond part edge j's line; q = 3: vertex k+1 on the other side
    a[:, 2] = -tau[:, None] * n_d
    b[:, 2] = -tol - tau * c1
    a[:, 3] = tau[:, None] * n_d
    b[:, 3] = -tol + tau * (c1 + t_d)
    # bounding box of the (unshrunk) parallelogram E_k + s e - I_j - t d
    d_k = P.end[j_sel] - P.start[j_sel]
    e_k = E.end[k_sel] - E.start[k_sel]
    o = Ek - Ij
    corners = np.stack([o, o + e_k, o - d_k, o + e_k - d_k], axis=1)
    return Parallelograms(j_sel, k_sel, a, b, corners.min(axis=1), corners.max(axis=1))


@dataclass(frozen=True, eq=False)
class FreeIntervals:
    """Free sub-intervals ``[x0, x1]`` of contact segments, with what ends them.

    ``end0``/``end1`` name the blocking side at each end: ``-1`` for the
    contact segment's own end point, else ``4 * row + q`` (row into the
    examined pairs, q as in ``parallelograms``).
    """

    contact: np.ndarray  # (f,) index into the ContactSegments
    x0: np.ndarray
    x1: np.ndarray
    end0: np.ndarray
    end1: np.ndarray
    #: every (contact, parallelogram) pair examined, with its exact sides ``alpha ξ < beta``
    pair_contact: np.ndarray
    pair_parallelogram: np.ndarray
    pair_alpha: np.ndarray
    pair_beta: np.ndarray

    @property
    def count(self) -> int:
        return len(self.contact)


def candidate_pairs(C: ContactSegments, Q: Parallelograms) -> tuple[np.ndarray, np.ndarray]:
    """(contact, parallelogram) pairs whose bounding boxes meet (locality, §6)."""
    if C.count == 0 or Q.count == 0:
        z = np.zeros(0, dtype=int)
        return z, z
    tree = shapely.STRtree(shapely.box(Q.lo[:, 0], Q.lo[:, 1], Q.hi[:, 0], Q.hi[:, 1]))
    lo = np.minimum(C.a, C.b)
    hi = np.maximum(C.a, C.b)
    ci, pi = tree.query(shapely.box(lo[:, 0], lo[:, 1], hi[:, 0], hi[:, 1]))
    return ci, pi


def free_intervals(C: ContactSegments, Q: Parallelograms, tol: float, ci=None, pi=None) -> FreeIntervals:
    """Each contact segment minus the union of the open parallelograms meeting it.

    End codes are ``4 * row + q`` with ``row`` into the examined pairs
    (``pair_contact``/``pair_parallelogram``) and ``q`` the active side, or
    ``-1`` at the contact segment's own end.
    """
    if ci is None:
        ci, pi = candidate_pairs(C, Q)
    # first the two sides parallel to the obstacle edge: most pairs whose boxes meet
    # miss the strip between them, and the other two sides are computed only for the rest
    A = C.a[ci]
    D = C.b[ci] - A
    a01 = Q.a[pi, 0]  # the side normals of q = 0 and 1 are opposite
    al0 = a01[:, 0] * D[:, 0] + a01[:, 1] * D[:, 1]
    aA0 = a01[:, 0] * A[:, 0] + a01[:, 1] * A[:, 1]
    b01 = Q.b[pi, :2]
    be0 = b01[:, 0] - aA0
    be1 = b01[:, 1] + aA0
    with np.errstate(divide="ignore", invalid="ignore"):
        r0 = be0 / al0
        r1 = be1 / -al0
    lam2 = np.where(al0 < 0, r0, np.where(al0 > 0, r1, -np.inf))
    mu2 = np.where(al0 > 0, r0, np.where(al0 < 0, r1, np.inf))
    never2 = (al0 == 0) & ((be0 <= 0) | (be1 <= 0))
    hit = (np.maximum(lam2, 0.0) < np.minimum(mu2, 1.0)) & ~never2
    ci, pi, A, D = ci[hit], pi[hit], A[hit], D[hit]
    rows = np.arange(len(ci))
    ax = Q.a[pi, :, 0]  # (r, 4)
    ay = Q.a[pi, :, 1]
    alpha = ax * D[:, 0:1] + ay * D[:, 1:2]
    beta = Q.b[pi] - (ax * A[:, 0:1] + ay * A[:, 1:2])
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = beta / alpha
    neg = alpha < 0
    pos = alpha > 0
    lam_q = np.where(neg, ratio, -np.inf)
    mu_q = np.where(pos, ratio, np.inf)
    q_lam = np.argmax(lam_q, axis=1)
    q_mu = np.argmin(mu_q, axis=1)
    lam = lam_q[rows, q_lam]
    mu = mu_q[rows, q_mu]
    # alpha == 0: the constraint is beta > 0 for every ξ, or never
    never = ((~neg & ~pos) & (beta <= 0)).any(axis=1)
    end_lam = np.where(lam > 0, 4 * rows + q_lam, -1)
    end_mu = np.where(mu < 1, 4 * rows + q_mu, -1)
    # open intervals: ξ = 0 is blocked only where λ < 0, ξ = 1 only where μ > 1
    blocked = (np.maximum(lam, 0.0) < np.minimum(mu, 1.0)) & ~never
    c_b, lam, mu, end_lam, end_mu = ci[blocked], lam[blocked], mu[blocked], end_lam[blocked], end_mu[blocked]

    # sweep: sort by (contact, λ); a running maximum of μ per contact
    order = np.lexsort((lam, c_b))
    c_b, lam, mu, end_lam, end_mu = c_b[order], lam[order], mu[order], end_lam[order], end_mu[order]
    mu = np.minimum(mu, 1.5)  # keep the keys of contact c inside (4c, 4c + 1.5]
    key = 4.0 * c_b + mu
    run = np.maximum.accumulate(key) if len(key) else key
    setter = np.where(key >= run, np.arange(len(key)), 0)
    holder = np.maximum.accumulate(setter) if len(key) else setter  # interval holding the running max
    first = np.ones(len(c_b), dtype=bool)
    first[1:] = c_b[1:] != c_b[:-1]
    last = np.ones(len(c_b), dtype=bool)
    last[:-1] = c_b[1:] != c_b[:-1]

    prev_run = np.empty(len(c_b))
    prev_hold = np.empty(len(c_b), dtype=int)
    prev_run[1:] = run[:-1] - 4.0 * c_b[1:]
    prev_hold[1:] = holder[:-1]
    prev_run[first] = 0.0
    prev_hold[first] = -1
    # gap before each interval: [prev_run, λ]
    g_before = lam >= prev_run
    gb_c = c_b[g_before]
    gb_x0 = prev_run[g_before]
    gb_x1 = lam[g_before]
    gb_e0 = np.where(prev_hold[g_before] >= 0, end_mu[np.maximum(prev_hold[g_before], 0)], -1)
    gb_e1 = end_lam[g_before]
    # gap after the last interval: [run, 1]
    last_run = run[last] - 4.0 * c_b[last]
    g_after = last_run <= 1.0
    ga_c = c_b[last][g_after]
    ga_x0 = last_run[g_after]
    ga_x1 = np.ones(len(ga_c))
    ga_e0 = end_mu[holder[last][g_after]]
    ga_e1 = np.full(len(ga_c), -1)
    # contacts blocked by nothing are free along their whole segment
    untouched = np.setdiff1d(np.arange(C.count), c_b)
    contact = np.concatenate([gb_c, ga_c, untouched])
    x0 = np.concatenate([gb_x0, ga_x0, np.zeros(len(untouched))])
    x1 = np.concatenate([gb_x1, ga_x1, np.ones(len(untouched))])
    e0 = np.concatenate([gb_e0, ga_e0, np.full(len(untouched), -1)]).astype(int)
    e1 = np.concatenate([gb_e1, ga_e1, np.full(len(untouched), -1)]).astype(int)
    exact_beta = beta + tol  # the unshrunk sides: b_q carried -tol
    x0 = _snap(x0, e0, alpha, exact_beta)
    x1 = _snap(x1, e1, alpha, exact_beta)
    # an overlap shallower than tol is touching: snapped ends may cross; meet in the middle
    crossed = x0 > x1
    mid = 0.5 * (x0 + x1)
    x0 = np.where(crossed, mid, x0)
    x1 = np.where(crossed, mid, x1)
    return FreeIntervals(contact, x0, x1, e0, e1, ci, pi, alpha, exact_beta)


def _snap(x: np.ndarray, code: np.ndarray, alpha: np.ndarray, exact_beta: np.ndarray) -> np.ndarray:
    """Move interval ends from the shrunk parallelogram side to the exact one.

    The shrunk sides decide *whether* a crossing blocks (§7); the double
    contact itself is where the unshrunk side - the other contact's line - is
    met, so exact fits come out exact.
    """
    has = code >= 0
    if not has.any():
        return x
    row, q = np.divmod(code[has], 4)
    x = x.copy()
    x[has] = np.clip(exact_beta[row, q] / alpha[row, q], 0.0, 1.0)
    return x
