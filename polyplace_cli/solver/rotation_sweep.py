"""The θ-sweep of one contact: slabs, faces and free triple contacts (ALGORITHM.md §5, paper §3.2.2).

Between two consecutive critical angles the order of every bound λ_jk, μ_jk
along ξ is fixed, so one evaluation at the slab's middle gives the free
ξ-intervals and the curve below and above each. The critical angles come in
two kinds:

- *pair events*, found up front: zeros of α_q, β_q, β_q − α_q and of
  D = d × w (a parallelogram going flat), and the crossings β_q α_r − β_r α_q
  of two bounds of one pair (its active bound changes, or λ = μ);
- *crossings of bounds of different pairs* (the triple contacts): found by
  refinement. At a slab's middle the bound curves are sorted along ξ; if no two
  neighbours in that order meet inside the slab, the order is constant over it
  (the first change of order would make two neighbours meet). Otherwise the
  slab is split at those meeting angles and each part examined again. This
  costs one quartic per neighbouring pair per slab, instead of one per pair of
  bounds.

Consecutive slabs with the same two bounding curves merge into a face. Where
two different curves bounding faces meet at a slab boundary — a free interval
born or dying (low = up), or a face's bound handing over to another curve —
there is a free triple contact. A free interval that exists exactly at a
critical angle and in neither neighbouring slab (an exact fit at one angle
only) becomes a face of zero angular width.
"""

from __future__ import annotations

import math

import numpy as np

from ..geometry import Tolerance
from .rotation_contacts import ContactBuilder, ContactData
from .rotation_types import Curve, CurveKind, Face
from .trig import cs_cross, cs_roots, trig2_roots

__all__ = ["ContactSweep", "ZERO", "ONE"]

ZERO = -1
ONE = -2
_A_ZERO = 1e-14  # |α| below this (relative) is α = 0: the constraint does not depend on ξ


class ContactSweep:
    """The constraints of one contact and the sweep over θ that turns them into faces."""

    def __init__(self, builder: ContactBuilder, cd: ContactData, tol: Tolerance):
        self.builder = builder
        self.cd = cd
        self.tol = tol
        self.pairs, self.P, self.Q, self.tau, self.D = builder.constraints(cd)
        K = len(self.pairs)
        self.K = K
        sig = np.array([-1.0, 1.0])
        num = -self.P[:, :, None, :].repeat(2, axis=2)  # (K, 4, 2, 3)
        num[..., 2] += sig[None, None, :] * self.tau[:, :, None]
        self._num = np.concatenate([np.array([[0, 0, 1.0], [0, 0, 0.0]]), num.reshape(-1, 3)])
        # the unshrunk sides: where the double contact really is (the shrunk ones decide blocking)
        exact = -self.P[:, :, None, :].repeat(2, axis=2)
        self._num_exact = np.concatenate([np.array([[0, 0, 1.0], [0, 0, 0.0]]), exact.reshape(-1, 3)])
        den = self.Q[:, :, None, :].repeat(2, axis=2)
        self._den = np.concatenate([np.array([[0, 0, 1.0], [0, 0, 1.0]]), den.reshape(-1, 3)])
        self._scaleQ = np.abs(self.Q).sum(-1).max() if K else 1.0
        self.slab_count = 0
        self.quartics = 0

    # -- curves ----------------------------------------------------------------
    def curve_forms(self, keys: np.ndarray):
        rows = np.asarray(keys) + 2
        return self._num[rows], self._den[rows]

    def curve(self, key: int, end_contact=None) -> Curve:
        n, d = self._num_exact[[key + 2]], self._den[[key + 2]]
        if key == ZERO:
            return Curve(CurveKind.ZERO, (0.0, 0.0, 0.0), (0.0, 0.0, 1.0), end_contact, key)
        if key == ONE:
            return Curve(CurveKind.ONE, (0.0, 0.0, 1.0), (0.0, 0.0, 1.0), end_contact, key)
        p, q = divmod(key // 2, 4)
        j, k = self.pairs[p]
        return Curve(CurveKind.RATIO, tuple(float(v) for v in n[0]), tuple(float(v) for v in d[0]),
                     self.builder.label(int(j), int(k), int(q)), int(key))

    def curve_values(self, keys: np.ndarray, theta: float, exact: bool = False) -> np.ndarray:
        rows = np.asarray(keys) + 2
        n, d = (self._num_exact if exact else self._num)[rows], self._den[rows]
        c, s = math.cos(theta), math.sin(theta)
        dv = d[:, 0] * c + d[:, 1] * s + d[:, 2]
        nv = n[:, 0] * c + n[:, 1] * s + n[:, 2]
        with np.errstate(divide="ignore", invalid="ignore"):
            return nv / dv

    # -- critical angles ---------------------------------------------------------
    def pair_events(self) -> np.ndarray:
        if self.K == 0:
            return np.zeros(0)
        P, Q, tau = self.P, self.Q, self.tau
        lin = [self.D, Q.reshape(-1, 3)]
        for sg in (-1.0, 1.0):
            Ps = P.copy()
            Ps[..., 2] -= sg * tau
            lin.append(Ps.reshape(-1, 3))  # β = 0: a bound crosses ξ = 0
            PQ = P + Q
            PQ[..., 2] -= sg * tau
            lin.append(PQ.reshape(-1, 3))  # β − α = 0: a bound crosses ξ = 1
        _, t1 = cs_roots(np.concatenate(lin), self.tol.angle)
        quad = []
        for sidx in (0, 1):
            n = self._num[2:].reshape(self.K, 4, 2, 3)[:, :, sidx, :]
            for q in range(4):
                for r in range(q + 1, 4):
                    quad.append(cs_cross(n[:, q], Q[:, q], n[:, r], Q[:, r]))
        _, t2 = trig2_roots(np.concatenate(quad), self.tol.angle)
        self.quartics += sum(len(x) for x in quad)
        return np.concatenate([t1, t2])

    # -- evaluation at one angle -------------------------------------------------
    def evaluate(self, theta: float):
        """Blocked intervals at θ: ``(blocking, lam, mu, lkey, ukey)`` for every pair."""
        c, s = math.cos(theta), math.sin(theta)
        cs1 = np.array([c, s, 1.0])
        Pv = self.P @ cs1
        Qv = self.Q @ cs1
        Dv = self.D @ cs1
        sg = np.sign(Dv)
        a = sg[:, None] * Qv
        b = self.tau - sg[:, None] * Pv
        small = np.abs(a) <= _A_ZERO * self._scaleQ
        impossible = (small & (b >= 0)).any(axis=1) | (sg == 0)
        with np.errstate(divide="ignore", invalid="ignore"):
            ratio = b / np.where(small, 1.0, a)
        low = np.where(~small & (a > 0), ratio, -np.inf)
        upp = np.where(~small & (a < 0), ratio, np.inf)
        qi = low.argmax(axis=1)
        qu = upp.argmin(axis=1)
        ar = np.arange(self.K)
        lmax = low[ar, qi]
        umin = upp[ar, qu]
        sbit = (sg > 0).astype(int)
        lkey = np.where(lmax > 0, ar * 8 + qi * 2 + sbit, ZERO)
        ukey = np.where(umin < 1, ar * 8 + qu * 2 + sbit, ONE)
        lam = np.maximum(lmax, 0.0)
        mu = np.minimum(umin, 1.0)
        blocking = ~impossible & (lam < mu)
        return blocking, lam, mu, lkey, ukey

    def free_intervals(self, theta: float, check_labels: bool = True):
        """Free ξ-intervals at θ: list of ``(low_key, up_key, low, up)``."""
        blocking, lam, mu, lkey, ukey = self.evaluate(theta)
        idx = np.flatnonzero(blocking)
        out = []
        if idx.size == 0:
            out.append((ZERO, ONE, 0.0, 1.0))
        else:
            order = idx[np.argsort(lam[idx], kind="stable")]
            L, M, LK, UK = lam[order], mu[order], lkey[order], ukey[order]
            cm = np.maximum.accumulate(M)
            arg = np.maximum.accumulate(np.where(M >= cm, np.arange(len(M)), -1))
            prev_v = np.concatenate([[0.0], cm[:-1]])
            prev_k = np.concatenate([[ZERO], UK[arg[:-1]]])
            gap = np.flatnonzero(L > prev_v)
            for g in gap:
                out.append((int(prev_k[g]), int(LK[g]), float(prev_v[g]), float(L[g])))
            if cm[-1] < 1.0:
                out.append((int(UK[arg[-1]]), ONE, float(cm[-1]), 1.0))
        if check_labels:
            out = [iv for iv in out if self._labels_valid(iv[0], theta) and self._labels_valid(iv[1], theta)]
        return out

    def _labels_valid(self, key: int, theta: float) -> bool:
        """A free interval is bounded by double contacts with contacts that pass the direction test.

        A bound labelled by a contact failing it is a tolerance artefact: two
        parallelograms sharing a side (the part edge through an obstacle vertex,
        an obstacle edge through a part vertex) each shrunk by the tolerance
        leave a sliver between them that is not free space.
        """
        if key < 0:
            return True
        p, q = divmod(key // 2, 4)
        j, k = self.pairs[p]
        return self.builder.label_valid(int(j), int(k), int(q), theta)

    # -- the sweep ---------------------------------------------------------------
    def _neighbour_events(self, theta: float, a: float, b: float) -> np.ndarray:
        blocking, lam, mu, lkey, ukey = self.evaluate(theta)
        idx = np.flatnonzero(blocking)
        if idx.size == 0:
            return np.zeros(0)
        vals = np.concatenate([lam[idx], mu[idx]])
        keys = np.concatenate([lkey[idx], ukey[idx]])
        order = np.argsort(vals, kind="stable")
        k1, k2 = keys[order][:-1], keys[order][1:]
        keep = (k1 != k2) & ~((k1 < 0) & (k2 < 0))
        k1, k2 = k1[keep], k2[keep]
        if k1.size == 0:
            return np.zeros(0)
        n1, d1 = self.curve_forms(k1)
        n2, d2 = self.curve_forms(k2)
        forms = cs_cross(n1, d1, n2, d2)
        scale = (np.abs(n1).sum(1) * np.abs(d2).sum(1) + np.abs(n2).sum(1) * np.abs(d1).sum(1))
        real = np.abs(forms).max(axis=1) > 1e-13 * scale  # identical curves never cross
        self.quartics += int(real.sum())
        _, th = trig2_roots(forms[real], self.tol.angle)
        th = _unwrap_into(th, a, b)
        atol = self.tol.angle
        return th[(th > a + atol) & (th < b - atol)]

    def sweep(self, lo: float, hi: float, events: np.ndarray):
        """Leaf slabs over ``[lo, hi]``: list of ``(a, b, intervals)`` in θ order."""
        atol = self.tol.angle
        ev = _unwrap_into(events, lo, hi)
        cuts = np.unique(np.concatenate([[lo, hi], ev[(ev > lo + atol) & (ev < hi - atol)]]))
        cuts = _merge_sorted(cuts, atol)
        stack = [(float(cuts[i]), float(cuts[i + 1])) for i in range(len(cuts) - 1)][::-1]
        leaves = []
        while stack:
            a, b = stack.pop()
            m = 0.5 * (a + b)
            if b - a > 4 * atol:
                extra = self._neighbour_events(m, a, b)
                if extra.size:
                    sub = _merge_sorted(np.unique(np.concatenate([[a, b], extra])), atol)
                    stack.extend([(float(sub[i]), float(sub[i + 1])) for i in range(len(sub) - 1)][::-1])
                    continue
            self.slab_count += 1
            leaves.append((a, b, self.free_intervals(m)))
        return leaves


def _unwrap_into(th: np.ndarray, lo: float, hi: float) -> np.ndarray:
    """Angles given in [0, 2π) shifted by multiples of 2π into [lo, hi] where possible (all copies)."""
    th = np.asarray(th, dtype=float)
    if th.size == 0:
        return th
    out = []
    k0 = math.floor(lo / (2 * math.pi)) - 1
    k1 = math.floor(hi / (2 * math.pi)) + 1
    for k in range(k0, k1 + 1):
        t = th + 2 * math.pi * k
        out.append(t[(t >= lo) & (t <= hi)])
    return np.concatenate(out)


def _merge_sorted(t: np.ndarray, atol: float) -> np.ndarray:
    if t.size < 2:
        return t
    keep = np.ones(t.size, dtype=bool)
    keep[1:] = np.diff(t) > atol
    out = t[keep]
    if out[-1] != t[-1]:
        out[-1] = t[-1]  # keep the range's own end exactly
    return out


def faces_of_contact(sweep: ContactSweep, leaves, tol: Tolerance):
    """Merge leaf slabs into faces; find the free triple contacts and the one-angle exact fits.

    Returns ``(faces, vertices)``: faces as :class:`Face`; vertices as
    ``(theta, x, y, contacts)``.
    """
    cd = sweep.cd
    builder = sweep.builder
    ends = {ZERO: builder.neighbours_at_end(cd, 0)[0], ONE: builder.neighbours_at_end(cd, 1)[0]}
    curves: dict[int, Curve] = {}

    def curve(key):
        if key not in curves:
            curves[key] = sweep.curve(key, ends.get(key))
        return curves[key]

    records: list[list] = []
    open_: dict[tuple[int, int], list] = {}
    # (theta, faces ending, faces starting, keys of the slabs on either side)
    boundaries: list[tuple[float, list, list, set]] = []
    prev_b = None
    prev_keys: set = set()
    for a, b, intervals in leaves:
        keys = {(lk, uk) for lk, uk, _, _ in intervals}
        contiguous = prev_b is not None and abs(a - prev_b) <= tol.angle
        ending = [open_.pop(key) for key in list(open_) if key not in keys or not contiguous]
        starting = []
        for key in keys:
            if key in open_:
                open_[key][1] = b
            else:
                rec = [a, b, key]
                open_[key] = rec
                starting.append(rec)
                records.append(rec)
        if contiguous:
            boundaries.append((a, ending, starting, keys | prev_keys))
        else:
            if prev_b is not None:
                boundaries.append((prev_b, ending, [], prev_keys))
            boundaries.append((a, [], starting, keys))
        prev_b, prev_keys = b, keys
    if prev_b is not None:
        boundaries.append((prev_b, list(open_.values()), [], prev_keys))

    def seg_length(th):
        c, s = math.cos(th), math.sin(th)
        return math.hypot(cd.e[0] + c * cd.f[0] - s * cd.f[1], cd.e[1] + s * cd.f[0] + c * cd.f[1])

    out_faces = [Face(cd.contact, lo, hi, curve(lk), curve(uk), cd.U0, cd.U1, cd.e, cd.f)
                 for lo, hi, (lk, uk) in records]
    vertices = []
    for theta, ending, starting, around in boundaries:
        xtol = 16 * tol.position / max(seg_length(theta), 1e-300)
        entries = []
        for rec in ending + starting:
            lk, uk = rec[2]
            lv, uv = sweep.curve_values(np.array([lk, uk]), theta)
            entries.extend([(lv, lk), (uv, uk)])
        entries = sorted((float(np.clip(v, 0.0, 1.0)), k) for v, k in entries if np.isfinite(v))
        i = 0
        while i < len(entries):
            j = i
            while j + 1 < len(entries) and entries[j + 1][0] - entries[j][0] <= xtol:
                j += 1
            group = {k for _, k in entries[i:j + 1]}
            if len(group) >= 2:
                labels = []
                for k in sorted(group):
                    c = curve(k).contact
                    if c is not None and c != cd.contact and c not in labels:
                        labels.append(c)
                if len(labels) >= 2:
                    members = np.array(sorted(group))
                    xi = float(np.clip(np.mean(sweep.curve_values(members, theta, exact=True)), 0.0, 1.0))
                    x, y = cd.position(theta, xi)
                    vertices.append((theta, float(x), float(y), (cd.contact, *labels)))
            i = j + 1
        # exact fits that exist at this angle only: free here, in neither neighbouring slab
        cover = []
        for lk, uk in around:
            lv, uv = sweep.curve_values(np.array([lk, uk]), theta)
            cover.append((lv - xtol, uv + xtol))
        for lk, uk, lv, uv in sweep.free_intervals(theta):
            if not any(c0 <= lv and uv <= c1 for c0, c1 in cover):
                out_faces.append(Face(cd.contact, theta, theta, curve(lk), curve(uk), cd.U0, cd.U1, cd.e, cd.f))
                if uv - lv <= xtol:
                    xi = float(np.clip(np.mean(sweep.curve_values(np.array([lk, uk]), theta, exact=True)), 0.0, 1.0))
                    x, y = cd.position(theta, xi)
                    labels = [c for c in (curve(lk).contact, curve(uk).contact) if c is not None]
                    vertices.append((theta, float(x), float(y), (cd.contact, *labels)))
    return out_faces, vertices
