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

Most of a contact's segment is blocked at most angles, and the work goes
where something is free (the speed-ups keep every face and vertex, bit for
bit):

- a pair that provably blocks nowhere over the contact's arcs (in each
  interval between its linear events one constraint fails at both ends of the
  segment) gets no quartics and is left out of every evaluation; a crossing of
  two bounds of one pair is solved only when it may have a root where its pair
  may block;
- a slab blocked all through by a *chain* of strictly overlapping intervals,
  from ξ = 0 to 1, whose linked curves do not meet within it, has no free
  interval anywhere: it is an empty leaf at once. At the first level one chain
  covers a whole run of slabs, up to the next event of one of its pairs or
  meeting of its links, found without evaluating each slab;
- no quartic is solved for two curves whose trig2 crossing provably keeps its
  sign over the slab (its value at the middle beyond its slope bound times the
  half-width, with a margin past the root finder's residual).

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
from . import rotation_eval
from .rotation_eval import ONE, ZERO
from .rotation_contacts import ContactBuilder, ContactData
from .rotation_types import Curve, CurveKind, Face
from .types import Interrupted
from .trig import ROOT_RESIDUAL, cs_cross, cs_eval, cs_roots, trig2_roots

__all__ = ["ContactSweep", "ZERO", "ONE"]

_A_ZERO = 1e-14  # |α| below this (relative) is α = 0: the constraint does not depend on ξ
_END_MARGIN = 1e-12  # overlaps this small (in ξ) at a slab's end are not trusted to be covered
_CELLS = 1 << 19  # (angle, pair) cells evaluated at once: bounds the sweep's memory, not its answers
_SLIVER = 64.0  # a free interval shorter than this many position tolerances may be a tolerance artefact


class ContactSweep:
    """The constraints of one contact and the sweep over θ that turns them into faces."""

    def __init__(self, builder: ContactBuilder, cd: ContactData, tol: Tolerance, stop=None):
        self.builder = builder
        self.cd = cd
        self.tol = tol
        #: asked between batches of slabs; when it says so the sweep raises Interrupted (no partial answer)
        self.stop = stop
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
        self._set_columns(np.arange(K))
        self.slab_count = 0
        self.quartics = 0
        #: angles known to have no free interval (a chain of blocked intervals covers the segment there)
        self.empty_at: set[float] = set()
        # roots of the crossing of two bound curves, by the pair of their keys (sorted codes, NaN-padded rows)
        self._codes = np.zeros(0, dtype=np.int64)
        self._rt = np.zeros((0, 4))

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
    def pair_events(self, arcs=None) -> tuple[np.ndarray, np.ndarray]:
        """``(pair, theta)`` of every pair event (see the module's docstring).

        With ``arcs`` (the angle intervals that will be swept), the crossings of
        two bounds of a pair are computed only for the sign of its D that
        occurs there: a pair whose D keeps its sign over the arcs needs half.
        """
        K = self.K
        if K == 0:
            return np.zeros(0, dtype=int), np.zeros(0)
        P, Q, tau = self.P, self.Q, self.tau
        lin = [self.D, Q.reshape(-1, 3)]
        owner = [np.arange(K), np.repeat(np.arange(K), 4)]
        for sg in (-1.0, 1.0):
            Ps = P.copy()
            Ps[..., 2] -= sg * tau
            lin.append(Ps.reshape(-1, 3))  # β = 0: a bound crosses ξ = 0
            PQ = P + Q
            PQ[..., 2] -= sg * tau
            lin.append(PQ.reshape(-1, 3))  # β − α = 0: a bound crosses ξ = 1
            owner += [np.repeat(np.arange(K), 4)] * 2
        lin = np.concatenate(lin)
        if arcs:
            # only the roots within the arcs are ever used: a form that provably has none there is not
            # solved (the bound cuts leave a round part's contacts arcs of a thousandth of a radian)
            near = _cs_near(lin, arcs, self.tol.angle)
            i1, t1 = cs_roots(lin[near], self.tol.angle)
            i1 = near[i1]
        else:
            i1, t1 = cs_roots(lin, self.tol.angle)
        p1 = np.concatenate(owner)[i1]
        # which signs of D occur over the arcs, per pair
        need = np.ones((K, 2), dtype=bool)
        if arcs:
            # a pair that can block nowhere over the arcs has no event that matters, and leaves the
            # evaluations out
            may, spans = self._may_block(p1, t1, arcs)
            keep = may[p1]
            i1, p1, t1 = i1[keep], p1[keep], t1[keep]
            need &= may[:, None]
            self._set_columns(np.flatnonzero(may))
            d_pairs, d_t = i1[i1 < K], t1[i1 < K]
            sign_need = np.zeros((K, 2), dtype=bool)
            for a, b in arcs:
                mid = 0.5 * (a + b)
                sg = np.sign(cs_eval(self.D, mid))
                sign_need[:, 0] |= sg < 0
                sign_need[:, 1] |= sg > 0
                inside = np.zeros(K, dtype=bool)
                tt = a + np.mod(d_t - a, 2 * math.pi)
                inside[d_pairs[tt <= b]] = True
                sign_need[inside] = True
            need &= sign_need
        quad, owners = [], []
        for sidx in (0, 1):
            sel = np.flatnonzero(need[:, sidx])
            if sel.size == 0:
                continue
            n = self._num[2:].reshape(K, 4, 2, 3)[sel, :, sidx, :]
            Qs = Q[sel]
            for q in range(4):
                for r in range(q + 1, 4):
                    quad.append(cs_cross(n[:, q], Qs[:, q], n[:, r], Qs[:, r]))
                    owners.append(sel)
        if not quad:
            return p1, t1
        quad, owners = np.concatenate(quad), np.concatenate(owners)
        if arcs:
            # a crossing matters only where its pair may block (elsewhere its events are not relevant):
            # a form that provably has no root within any of those spans is not solved
            quad, owners = self._forms_near(quad, owners, spans)
        i2, t2 = trig2_roots(quad, self.tol.angle)
        self.quartics += len(quad)
        return np.concatenate([p1, owners[i2]]), np.concatenate([t1, t2])

    def _forms_near(self, forms: np.ndarray, owners: np.ndarray, spans):
        """The trig2 forms (of pairs ``owners``) that may have a root in one of their pair's ``spans``
        ``(pair, a, b)``, by the slope bound of :meth:`_clear_radius`."""
        sp, sa, sb = spans
        o = np.argsort(owners, kind="stable")
        forms, owners = forms[o], owners[o]
        first = np.searchsorted(owners, sp, side="left")
        count = np.searchsorted(owners, sp, side="right") - first
        item_f = np.repeat(first, count) + (np.arange(count.sum()) - np.repeat(np.cumsum(count) - count, count))
        item_s = np.repeat(np.arange(sp.size), count)
        f = forms[item_f]
        mid, half = 0.5 * (sa + sb)[item_s], 0.5 * (sb - sa)[item_s]
        c, s_ = np.cos(mid), np.sin(mid)
        v = np.abs(f[:, 0] + f[:, 1] * c + f[:, 2] * s_ + f[:, 3] * (c * c - s_ * s_) + f[:, 4] * (2 * s_ * c))
        slope = np.hypot(f[:, 1], f[:, 2]) + 2 * np.hypot(f[:, 3], f[:, 4])
        room = v - 10 * ROOT_RESIDUAL * np.abs(f).sum(axis=1)
        apart = room > slope * (half + 4 * self.tol.angle)
        need = np.zeros(len(forms), dtype=bool)
        need[item_f[~apart]] = True
        return forms[need], owners[need]

    def _may_block(self, p1: np.ndarray, t1: np.ndarray, arcs) -> np.ndarray:
        """Per pair: can it block anything over the arcs? (False only where it provably cannot.)

        Between two consecutive zeros of D, σP_q − τ_q and σ(P_q + Q_q) − τ_q
        (the pair's linear events ``p1``, ``t1``) the sign of each is fixed. A
        constraint false at both ends of the contact segment (ξ = 0 and 1) is
        false all along it (it is linear in ξ): then the pair blocks nothing
        there. A pair blocks nowhere if in every such angle interval some
        constraint is false at both ends. Returns ``(may, spans)``: ``spans``
        the ``(pair, a, b)`` angle intervals where a pair may block.
        """
        K = self.K
        may = np.zeros(K, dtype=bool)
        ar = np.arange(K)
        spans_p, spans_a, spans_b = [], [], []
        for lo, hi in arcs:
            pp, tt = _unwrap_into_indexed(p1, t1, lo, hi)
            pp = np.concatenate([pp, ar, ar])
            tt = np.concatenate([tt, np.full(K, float(lo)), np.full(K, float(hi))])
            o = np.lexsort((tt, pp))
            pp, tt = pp[o], tt[o]
            same = pp[1:] == pp[:-1]
            mp, mt = pp[:-1][same], 0.5 * (tt[:-1] + tt[1:])[same]
            cs1 = np.stack([np.cos(mt), np.sin(mt), np.ones_like(mt)], axis=-1)
            Pv = np.einsum("nqc,nc->nq", self.P[mp], cs1)
            Qv = np.einsum("nqc,nc->nq", self.Q[mp], cs1)
            Dv = np.einsum("nc,nc->n", self.D[mp], cs1)
            sg = np.sign(Dv)[:, None]
            tau = self.tau[mp]
            # a margin, so that rounding never makes a blocking pair look harmless
            m = 1e-9 * (np.abs(self.P[mp]).sum(-1) + np.abs(self.Q[mp]).sum(-1) + tau)
            off = ((sg * Pv - tau < -m) & (sg * (Pv + Qv) - tau < -m)).any(axis=1) & (sg[:, 0] != 0)
            may[mp[~off]] = True
            spans_p.append(mp[~off])
            spans_a.append(tt[:-1][same][~off])
            spans_b.append(tt[1:][same][~off])
        spans = tuple(np.concatenate(x) if x else np.zeros(0) for x in (spans_p, spans_a, spans_b))
        return may, (spans[0].astype(np.int64), spans[1], spans[2])

    def _set_columns(self, cols: np.ndarray) -> None:
        """Evaluate only these pairs (the others block nothing where the sweep goes)."""
        self._cols = np.asarray(cols, dtype=np.int64)
        # coefficient rows (3, ·): cos, sin and constant of every side, pair after pair
        self._P2 = np.ascontiguousarray(self.P[cols].reshape(-1, 3).T)
        self._Q2 = np.ascontiguousarray(self.Q[cols].reshape(-1, 3).T)
        self._Dc = np.ascontiguousarray(self.D[cols].T)
        self._tauc = np.ascontiguousarray(self.tau[cols])

    def relevant_events(self, pairs: np.ndarray, thetas: np.ndarray, lo: float, hi: float, with_pairs: bool = False):
        """The pair events in ``[lo, hi]`` that matter: those next to an angle range where their pair blocks.

        A pair's blocking status changes only at its own events, so one test
        between each two consecutive events of a pair says where it blocks;
        events of a pair amid angles where it blocks nothing change nothing.
        With ``with_pairs``, returns ``(pairs, thetas)``.
        """
        th = _unwrap_into_indexed(pairs, thetas, lo, hi)
        pairs, thetas = th
        if thetas.size == 0:
            return (pairs, thetas) if with_pairs else thetas
        order = np.lexsort((thetas, pairs))
        pairs, thetas = pairs[order], thetas[order]
        first = np.ones(len(pairs), dtype=bool)
        first[1:] = pairs[1:] != pairs[:-1]
        last = np.ones(len(pairs), dtype=bool)
        last[:-1] = pairs[1:] != pairs[:-1]
        prev_t = np.where(first, lo, np.roll(thetas, 1))
        next_t = np.where(last, hi, np.roll(thetas, -1))
        before = self._pair_blocks(pairs, 0.5 * (prev_t + thetas))
        after = self._pair_blocks(pairs, 0.5 * (thetas + next_t))
        keep = before | after
        return (pairs[keep], thetas[keep]) if with_pairs else thetas[keep]

    def _pair_blocks(self, pairs: np.ndarray, thetas: np.ndarray) -> np.ndarray:
        """Does pair ``pairs[i]`` block some ξ at ``thetas[i]``? (vectorized over i)"""
        _, _, _, impossible, low, upp = self._item_sides(pairs, thetas)
        lam = np.maximum(low.max(axis=1), 0.0)
        mu = np.minimum(upp.min(axis=1), 1.0)
        return ~impossible & (lam < mu)

    def _item_sides(self, pairs: np.ndarray, thetas: np.ndarray):
        """Per (pair, angle) item: ``(a, Dv, sg, impossible, low, upp)``, the sides' lower and
        upper bounds on ξ (``-inf``/``inf`` where a side does not bound that way)."""
        cs1 = np.stack([np.cos(thetas), np.sin(thetas), np.ones_like(thetas)], axis=-1)  # (n, 3)
        Pv = np.einsum("nqc,nc->nq", self.P[pairs], cs1)
        Qv = np.einsum("nqc,nc->nq", self.Q[pairs], cs1)
        Dv = np.einsum("nc,nc->n", self.D[pairs], cs1)
        sg = np.sign(Dv)
        a = sg[:, None] * Qv
        b = self.tau[pairs] - sg[:, None] * Pv
        small = np.abs(a) <= _A_ZERO * self._scaleQ
        impossible = (small & (b >= 0)).any(axis=1) | (sg == 0)
        with np.errstate(divide="ignore", invalid="ignore"):
            ratio = b / np.where(small, 1.0, a)
        low = np.where(~small & (a > 0), ratio, -np.inf)
        upp = np.where(~small & (a < 0), ratio, np.inf)
        return a, Dv, sg, impossible, low, upp

    # -- evaluation at one angle -------------------------------------------------
    def _batch_rows(self) -> int:
        """How many angles are evaluated together: (angle, pair) arrays stay near ``_CELLS`` cells."""
        return max(2, _CELLS // max(len(self._cols), 1))

    def evaluate(self, thetas):
        """Blocked intervals at many angles: ``(blocking, lam, mu, lkey, ukey)``, each ``(T, K)``."""
        thetas = np.atleast_1d(np.asarray(thetas, dtype=float))
        return rotation_eval.evaluate(self._P2, self._Q2, self._Dc, self._tauc, self._cols, np.cos(thetas),
                                      np.sin(thetas), _A_ZERO * self._scaleQ)

    def free_intervals(self, thetas, check_labels: bool = True, evaluated=None) -> list[list[tuple[int, int, float, float]]]:
        """Free ξ-intervals at each angle: per angle a list of ``(low_key, up_key, low, up)``.

        ``evaluated``: the result of :meth:`evaluate` at these angles, when already at hand.
        """
        thetas = np.atleast_1d(np.asarray(thetas, dtype=float))
        T = len(thetas)
        out: list[list] = [[] for _ in range(T)]
        if self.K == 0:
            for t in range(T):
                out[t].append((ZERO, ONE, 0.0, 1.0))
            return out
        if evaluated is None:
            step = self._batch_rows()
            if T > step:
                return [iv for i in range(0, T, step)
                        for iv in self.free_intervals(thetas[i:i + step], check_labels)]
            evaluated = self.evaluate(thetas)
        for r, k1, k2, a, b in zip(*(x.tolist() for x in rotation_eval.gaps(*evaluated))):
            out[r].append((k1, k2, a, b))
        if check_labels:
            e, f = self.cd.e, self.cd.f
            c, s_ = np.cos(thetas), np.sin(thetas)
            seg = np.hypot(e[0] + c * f[0] - s_ * f[1], e[1] + s_ * f[0] + c * f[1])
            for t in range(T):
                short = _SLIVER * self.tol.position / max(float(seg[t]), 1e-300)
                th = float(thetas[t])
                out[t] = [iv for iv in out[t] if iv[3] - iv[2] > short or not self._sliver(iv[0], iv[1], th)]
        return out

    def _sliver(self, k1: int, k2: int, theta: float) -> bool:
        """Is a short free interval a tolerance artefact rather than an exact fit?

        Two parallelograms sharing a side (a part edge through an obstacle
        vertex, an obstacle edge through a part vertex: the part crosses the
        obstacle there) are each shrunk by the tolerance, which leaves a sliver
        between them. It is bounded by one contact on both sides, or by a
        contact failing the direction test; a real exact fit is bounded by two
        different contacts that both pass it.
        """
        labels = []
        for key in (k1, k2):
            if key < 0:
                labels.append(None)
                continue
            p, q = divmod(key // 2, 4)
            j, k = self.pairs[p]
            if not self.builder.label_valid(int(j), int(k), int(q), theta):
                return True
            labels.append(self.builder.label(int(j), int(k), int(q)))
        return labels[0] is not None and labels[0] == labels[1]

    # -- the sweep ---------------------------------------------------------------
    def _crossing_roots(self, codes: np.ndarray) -> np.ndarray:
        """Roots (padded with NaN to 4) of the crossing of the two bound curves named by each code, cached."""
        base = 8 * self.K + 8
        pos = np.searchsorted(self._codes, codes)
        found = pos < len(self._codes)
        found[found] = self._codes[pos[found]] == codes[found]
        if not found.all():
            mk = np.unique(codes[~found])
            m1, m2 = np.divmod(mk, base)
            m1, m2 = m1 - 2, m2 - 2
            n1, d1 = self.curve_forms(m1)
            n2, d2 = self.curve_forms(m2)
            forms = cs_cross(n1, d1, n2, d2)
            scale = (np.abs(n1).sum(1) * np.abs(d2).sum(1) + np.abs(n2).sum(1) * np.abs(d1).sum(1))
            real = np.abs(forms).max(axis=1) > 1e-13 * scale  # identical curves never cross
            self.quartics += int(real.sum())
            ri, rt = trig2_roots(forms[real], self.tol.angle)
            owner = np.flatnonzero(real)[ri]
            table = np.full((len(mk), 4), np.nan)
            if owner.size:
                first = np.searchsorted(owner, owner)  # owner is sorted: rank within its group
                rank = np.arange(owner.size) - first
                ok = rank < 4
                table[owner[ok], rank[ok]] = rt[ok]
            codes_all = np.concatenate([self._codes, mk])
            rt_all = np.concatenate([self._rt, table])
            o = np.argsort(codes_all, kind="stable")
            self._codes, self._rt = codes_all[o], rt_all[o]
            pos = np.searchsorted(self._codes, codes)
        return self._rt[pos]

    def _codes_of(self, k1, k2) -> np.ndarray:
        """One code per unordered pair of curve keys (the crossing of a and b is that of b and a:
        its trig2 form is exactly negated, its roots the same)."""
        k1 = np.asarray(k1, dtype=np.int64)
        k2 = np.asarray(k2, dtype=np.int64)
        return (np.minimum(k1, k2) + 2) * (8 * self.K + 8) + (np.maximum(k1, k2) + 2)

    def _clear_radius(self, k1, k2, theta) -> np.ndarray:
        """For each (curve key, curve key, angle): a radius about the angle within which the crossing of
        the two curves has no root that :func:`trig2_roots` could report (negative: none known).

        The crossing ``f`` is a trig2 form with ``|f'| <= hypot(k1, k2) + 2 hypot(k3, k4)``;
        every root reported has ``|f| <= ROOT_RESIDUAL · Σ|k|``, so none lies
        within ``(|f(θ)| − 10 · ROOT_RESIDUAL · Σ|k|) / max|f'|`` of θ. Where it
        reaches past a slab, the quartic need not be solved.
        """
        n1, d1 = self.curve_forms(k1)
        n2, d2 = self.curve_forms(k2)
        f = cs_cross(n1, d1, n2, d2)
        scale = np.abs(f).sum(axis=1)
        c, s_ = np.cos(theta), np.sin(theta)
        v = np.abs(f[:, 0] + f[:, 1] * c + f[:, 2] * s_ + f[:, 3] * (c * c - s_ * s_) + f[:, 4] * (2 * s_ * c))
        slope = np.hypot(f[:, 1], f[:, 2]) + 2 * np.hypot(f[:, 3], f[:, 4])
        room = v - 10 * ROOT_RESIDUAL * scale
        with np.errstate(divide="ignore", invalid="ignore"):
            r = np.where(slope > 0, room / slope, np.where(room > 0, np.inf, -1.0))
        return np.where(np.isfinite(r) | (r > 0), r, -1.0)

    def _roots_inside(self, rows, k1, k2, A, B):
        """For each (slab row, curve key, curve key): does the crossing of the two curves fall strictly
        inside the slab? Returns ``(row, theta)`` of the crossings inside."""
        # where the two curves stay apart over the whole slab there is nothing to solve
        a_, b_ = A[rows], B[rows]
        far = self._clear_radius(k1, k2, 0.5 * (a_ + b_)) > 0.5 * (b_ - a_) + 2 * self.tol.angle
        if far.any():
            sel = np.flatnonzero(~far)
            r2, t = self._roots_inside_solved(rows[sel], k1[sel], k2[sel], A, B)
            return sel[r2], t
        return self._roots_inside_solved(rows, k1, k2, A, B)

    def _roots_inside_solved(self, rows, k1, k2, A, B):
        R = self._crossing_roots(self._codes_of(k1, k2))  # (n, 4)
        a, b = A[rows][:, None], B[rows][:, None]
        t = a + np.mod(R - a, 2 * math.pi)
        atol = self.tol.angle
        inside = np.isfinite(t) & (t > a + atol) & (t < b - atol)
        r2, c2 = np.nonzero(inside)
        return r2, t[r2, c2]

    def _evaluate_items(self, pairs: np.ndarray, thetas: np.ndarray):
        """:meth:`evaluate` for single (pair, angle) items: ``(blocking, lam, mu, lkey, ukey)``, each ``(n,)``."""
        a, Dv, sg, impossible, low, upp = self._item_sides(pairs, thetas)
        qi, qu = low.argmax(axis=1), upp.argmin(axis=1)
        n = np.arange(len(pairs))
        lmax, umin = low[n, qi], upp[n, qu]
        sbit = (sg > 0).astype(int)
        lkey = np.where(lmax > 0, pairs * 8 + qi * 2 + sbit, ZERO)
        ukey = np.where(umin < 1, pairs * 8 + qu * 2 + sbit, ONE)
        lam, mu = np.maximum(lmax, 0.0), np.minimum(umin, 1.0)
        # near the thresholds the batch evaluation may decide otherwise: such items count as unknown
        thr = _A_ZERO * self._scaleQ
        sure = ((np.abs(a) > 2 * thr) | (np.abs(a) < 0.5 * thr)).all(axis=1)
        sure &= np.abs(Dv) > 1e-13 * np.abs(self.D[pairs]).sum(axis=1)
        return ~impossible & (lam < mu), lam, mu, lkey, ukey, sure

    def _find_chains(self, ev):
        """At each evaluated angle, a chain of strictly overlapping blocked intervals from ξ = 0 to 1.

        Returns ``None`` or ``(ok, mem_r, mem_p, link_r, link_lo, link_hi, link_keys)``:
        ``ok`` per row (a chain exists); the members ``(row, column)``; the
        links ``(row, lower column, upper column)`` and the keys of their two
        curves.
        """
        blocking, lam, mu, lkey, ukey = ev
        T, K = blocking.shape
        if K == 0 or T == 0:
            return None
        L = np.where(blocking, lam, np.inf)
        order = np.argsort(L, axis=1, kind="stable")
        Ls = np.take_along_axis(L, order, axis=1)
        Us = np.take_along_axis(np.where(blocking, mu, -np.inf), order, axis=1)
        cm = np.maximum.accumulate(Us, axis=1)
        idx = np.broadcast_to(np.arange(K), (T, K))
        holder = np.maximum.accumulate(np.where(Us >= cm, idx, 0), axis=1)
        ok = (cm[:, -1] >= 1.0) & (Ls[:, 0] <= 0.0)
        rows = np.flatnonzero(ok)
        if rows.size == 0:
            return None
        # the top of the chain: the first interval (in λ order) reaching ξ = 1
        z = np.argmax(cm[rows] >= 1.0, axis=1)
        mem_r, mem_p = [rows], [order[rows, z]]
        link_r, link_lo, link_hi = [], [], []
        r, zz = rows, z
        live = Ls[r, zz] > 0.0
        while live.any():
            r, zz = r[live], zz[live]
            p = holder[r, zz - 1]
            strict = cm[r, zz - 1] > Ls[r, zz]
            ok[r[~strict]] = False
            r, zz, p = r[strict], zz[strict], p[strict]
            link_r.append(r)
            link_lo.append(order[r, p])
            link_hi.append(order[r, zz])
            mem_r.append(r)
            mem_p.append(order[r, p])
            zz = p
            live = Ls[r, zz] > 0.0
        mem_r, mem_p = np.concatenate(mem_r), np.concatenate(mem_p)
        if link_r:
            link_r, link_lo, link_hi = np.concatenate(link_r), np.concatenate(link_lo), np.concatenate(link_hi)
        else:
            link_r = link_lo = link_hi = np.zeros(0, dtype=int)
        # the two curves of each link: the lower interval's μ, the upper one's λ
        return ok, mem_r, mem_p, link_r, link_lo, link_hi, (ukey[link_r, link_lo], lkey[link_r, link_hi])

    def _cover_runs(self, A: np.ndarray, B: np.ndarray, no_skip: np.ndarray, own_cut: np.ndarray,
                    own_pair: np.ndarray, exclude: np.ndarray, stride: int = 8):
        """Runs of consecutive slabs (between consecutive cuts) blocked all through by one chain.

        A chain found at one slab's middle (see :meth:`_chain_cover`) keeps its
        pairs' bound curves until a cut that is an event of one of its pairs
        (``own_cut``, ``own_pair``: the cut index of each such event), and its
        links hold until two linked curves meet: it covers every slab in
        between, and every cut strictly inside that run, with no evaluation
        there. Chains are sought at every ``stride``-th slab not covered yet,
        then at closer ones, until each slab is covered or evaluated.

        ``no_skip`` slabs are never covered; ``exclude`` ones are not evaluated either.
        Returns ``(covered, inner_cut, rows, ev)``: ``inner_cut[i]`` — cut i
        (the start of slab i) lies inside a run; ``rows`` the slabs evaluated
        and not covered, ``ev`` their evaluations (as :meth:`evaluate`), or
        ``None`` where they were too many to hold.
        """
        N = A.size
        covered = np.zeros(N, dtype=bool)
        inner = np.zeros(N + 1, dtype=np.int64)
        seen = np.zeros(N, dtype=bool)
        okey = np.unique(own_pair.astype(np.int64) * (N + 1) + own_cut)
        ns = np.flatnonzero(no_skip)
        out_rows, out_ev = [], []
        step = self._batch_rows()
        kept = 0  # (angle, pair) cells of the evaluations kept for the caller
        todo = np.flatnonzero(~exclude)
        while todo.size:
            S_all = todo[::stride] if stride > 1 else todo
            stride = max(1, stride // 4)
            seen[S_all] = True
            for i0 in range(0, S_all.size, step):
                S = S_all[i0:i0 + step]
                ok, ev = self._cover_batch(S, A, B, no_skip, okey, ns, covered, inner)
                bad = ~ok
                if bad.any():
                    out_rows.append(S[bad])
                    kept += int(bad.sum()) * len(self._cols)
                    # past a few batches the caller evaluates again, batch by batch, rather than hold them all
                    if kept > 4 * _CELLS:
                        out_ev = None
                    elif out_ev is not None:
                        out_ev.append(tuple(x[bad] for x in ev))
            todo = todo[~covered[todo] & ~seen[todo]]
        inner_cut = np.cumsum(inner) > 0
        if out_rows:
            rows = np.concatenate(out_rows)
            # a slab evaluated without a chain of its own may lie in a run found later
            o = np.argsort(rows, kind="stable")
            o = o[~covered[rows[o]]]
            rows = rows[o]
            ev = None if out_ev is None else tuple(np.concatenate([e[k] for e in out_ev])[o] for k in range(5))
        else:
            rows, ev = np.zeros(0, dtype=np.int64), None
        return covered, inner_cut, rows, ev

    def _cover_batch(self, S: np.ndarray, A: np.ndarray, B: np.ndarray, no_skip: np.ndarray, okey: np.ndarray,
                     ns: np.ndarray, covered: np.ndarray, inner: np.ndarray):
        """One batch of :meth:`_cover_runs`: evaluate slabs ``S``, find their chains and the runs those
        cover (marked in ``covered`` and ``inner``, in place). Returns ``(ok, ev)``: per row, a run was
        found; the evaluations."""
        N = A.size
        atol = self.tol.angle
        lo, hi = float(A[0]), float(B[-1])
        ev = self.evaluate(0.5 * (A[S] + B[S]))
        found = self._find_chains(ev)
        ok = np.zeros(S.size, dtype=bool)
        if found is not None:
            ok, mem_r, mem_p, link_r, link_lo, link_hi, link_keys = found
            ok &= ~no_skip[S]
            j = S  # the slab of each row
            f_end = np.full(S.size, N, dtype=np.int64)
            b_start = np.zeros(S.size, dtype=np.int64)
            # the chain's pairs: their next event after the slab, their last one at or before it
            pair = self._cols[mem_p].astype(np.int64)
            jm = j[mem_r]
            if okey.size:
                i = np.searchsorted(okey, pair * (N + 1) + jm + 1)
                i_ok = i < okey.size
                hit = np.zeros(i.size, dtype=bool)
                hit[i_ok] = okey[i[i_ok]] // (N + 1) == pair[i_ok]
                np.minimum.at(f_end, mem_r[hit], okey[i[hit]] % (N + 1))
                i = np.searchsorted(okey, pair * (N + 1) + jm, side="right") - 1
                i_ok = i >= 0
                hit = np.zeros(i.size, dtype=bool)
                hit[i_ok] = okey[i[i_ok]] // (N + 1) == pair[i_ok]
                np.maximum.at(b_start, mem_r[hit], okey[i[hit]] % (N + 1))
            # slabs that are never covered end the runs
            if ns.size:
                i = np.searchsorted(ns, j, side="right")
                has = i < ns.size
                f_end[has] = np.minimum(f_end[has], ns[i[has]])
                i = np.searchsorted(ns, j, side="left") - 1
                has = i >= 0
                b_start[has] = np.maximum(b_start[has], ns[i[has]] + 1)
            # the links' curves meeting: a meeting within the tolerance of a slab breaks that slab
            all_link_r = link_r
            if link_r.size:
                # links whose curves stay apart over the whole run need no roots
                mid = 0.5 * (A[j] + B[j])
                reach = np.maximum(mid - A[b_start], B[f_end - 1] - mid)[link_r] + 4 * atol
                near = self._clear_radius(*link_keys, mid[link_r]) <= reach
                near &= ok[link_r]
                link_r = link_r[near]
                R = self._crossing_roots(self._codes_of(link_keys[0][near], link_keys[1][near]))
            if link_r.size:
                a0 = lo - 2 * atol
                t = a0 + np.mod(R - a0, 2 * math.pi)
                lr = np.broadcast_to(link_r[:, None], t.shape)
                real = np.isfinite(t) & (t <= hi + 2 * atol)
                t, lr = t[real], lr[real]
                k_from = np.searchsorted(B, t - atol, side="left")
                k_to = np.searchsorted(A, t + atol, side="right") - 1
                jr = j[lr]
                after = k_from > jr
                before = k_to < jr
                np.minimum.at(f_end, lr[after], k_from[after])
                np.maximum.at(b_start, lr[before], k_to[before] + 1)
                ok[lr[~after & ~before]] = False
            ok &= (b_start <= j) & (j < f_end)
            rows = np.flatnonzero(ok)
            if rows.size:
                cnt = np.zeros(N + 1, dtype=np.int64)
                np.add.at(cnt, b_start[rows], 1)
                np.add.at(cnt, f_end[rows], -1)
                covered |= np.cumsum(cnt)[:N] > 0
                np.add.at(inner, b_start[rows] + 1, 1)
                np.add.at(inner, f_end[rows], -1)
                # the run's two ends: covered there too when the chain still holds at them
                chain = (mem_r, mem_p, all_link_r, link_lo, link_hi, ev[3], ev[4])
                ends = [A[b_start], B[f_end - 1]]
                for e, holds in zip(ends, self._chain_holds(ok, chain, ends)):
                    self.empty_at.update(e[holds].tolist())
        return ok, ev

    def _chain_cover(self, ev, A: np.ndarray, B: np.ndarray):
        """Slabs whose segment is blocked all through: ``(covered, closed_a, closed_b)`` per slab.

        At the slab's middle the blocked intervals are followed from ξ = 1 down
        to ξ = 0 (each step the interval reaching farthest up from below the
        current one's λ): a chain of intervals overlapping strictly. The chain's
        pairs keep their bound curves over the slab (their events are cuts), so
        the chain covers the whole open slab when no two consecutive links'
        curves meet within it (nor within the angle tolerance of its ends):
        there is no free interval anywhere in the slab, whatever the other
        pairs do, and refining it would only make empty leaves. ``closed_a``,
        ``closed_b``: the chain still covers at the slab's end itself (nothing
        free there either).
        """
        T = ev[0].shape[0]
        none = np.zeros(T, dtype=bool)
        found = self._find_chains(ev)
        if found is None:
            return none, none, none
        ok, mem_r, mem_p, link_r, link_lo, link_hi, link_keys = found
        lkey, ukey = ev[3], ev[4]
        # the links' curves must not meet within the slab or the tolerance of its ends
        atol = self.tol.angle
        if link_r.size:
            a_, b_ = A[link_r], B[link_r]
            near = self._clear_radius(*link_keys, 0.5 * (a_ + b_)) <= 0.5 * (b_ - a_) + 4 * atol
            lr = link_r[near]
            R = self._crossing_roots(self._codes_of(link_keys[0][near], link_keys[1][near]))
            a0 = (A[lr] - atol)[:, None]
            t = a0 + np.mod(R - a0, 2 * math.pi)
            meet = (np.isfinite(t) & (t <= (B[lr] + atol)[:, None])).any(axis=1)
            ok[lr[meet]] = False
        covered = ok
        chain = (mem_r, mem_p, link_r, link_lo, link_hi, lkey, ukey)
        closed_a, closed_b = self._chain_holds(covered, chain, [A, B])
        return covered, closed_a, closed_b

    def _chain_holds(self, rows: np.ndarray, chain, angles: list[np.ndarray]) -> list[np.ndarray]:
        """Per row (where ``rows``) and per array of ``angles``: does the row's chain still cover at
        ``angles[i][row]``? Its pairs still block with the same curves, consecutive members still
        overlap (by a margin). One evaluation for all."""
        mem_r, mem_p, link_r, link_lo, link_hi, lkey, ukey = chain
        n = len(angles)
        good = [rows.copy() for _ in angles]
        m = rows[mem_r]
        br, bp = mem_r[m], mem_p[m]
        if br.size == 0:
            return good
        m = rows[link_r]
        lr, lo_p, hi_p = link_r[m], link_lo[m], link_hi[m]
        nm, nl = br.size, lr.size
        pairs = np.concatenate([bp, lo_p, hi_p])
        rws = np.concatenate([br, lr, lr])
        bl, la, mu_, lk, uk, sure = self._evaluate_items(np.tile(self._cols[pairs], n),
                                                         np.concatenate([ang[rws] for ang in angles]))
        w = pairs.size
        for i in range(n):
            o = i * w
            same = (bl & sure)[o:o + nm] & (lk[o:o + nm] == lkey[br, bp]) & (uk[o:o + nm] == ukey[br, bp])
            same &= mu_[o:o + nm] - la[o:o + nm] > _END_MARGIN
            good[i][br[~same]] = False
            if nl:
                apart = mu_[o + nm:o + nm + nl] - la[o + nm + nl:o + w] > _END_MARGIN
                good[i][lr[~apart]] = False
        return good

    def _split_angles(self, A: np.ndarray, B: np.ndarray, evaluated=None):
        """For slabs ``(A[i], B[i])``: ``(slab, theta)`` of every meeting of two bound curves that are
        neighbours along ξ at the slab's middle, strictly inside the slab.

        A blocked interval nested in another one over the whole slab cannot
        change the union of the blocked intervals, so its bounds are left out
        of the order: a pair is dropped when, at the middle, some other pair's
        interval contains it and neither of its bounds meets the container's
        bound of the same side inside the slab.
        """
        M = 0.5 * (A + B)
        blocking, lam, mu, lkey, ukey = self.evaluate(M) if evaluated is None else evaluated
        T, K = blocking.shape
        # nesting at the middle: sorted by λ, the interval holding the running maximum of μ before it
        L = np.where(blocking, lam, np.inf)
        U = np.where(blocking, mu, -np.inf)
        order = np.argsort(L, axis=1, kind="stable")
        Us = np.take_along_axis(U, order, axis=1)
        idx = np.broadcast_to(np.arange(K), (T, K))
        cm = np.maximum.accumulate(Us, axis=1)
        holder = np.maximum.accumulate(np.where(Us >= cm, idx, 0), axis=1)
        prev_max = np.concatenate([np.full((T, 1), -np.inf), cm[:, :-1]], axis=1)
        prev_hold = np.concatenate([np.zeros((T, 1), dtype=int), holder[:, :-1]], axis=1)
        nested_s = np.isfinite(Us) & (prev_max > Us)
        rows, cols = np.nonzero(nested_s)
        drop = np.zeros((T, K), dtype=bool)
        if rows.size:
            inner = order[rows, cols]
            outer = order[rows, prev_hold[rows, cols]]
            r_all = np.concatenate([rows, rows])
            k1 = np.concatenate([lkey[rows, outer], ukey[rows, outer]])
            k2 = np.concatenate([lkey[rows, inner], ukey[rows, inner]])
            same = k1 == k2
            bad = np.zeros(r_all.size, dtype=bool)
            sel = np.flatnonzero(~same)
            if sel.size:
                hit, _ = self._roots_inside(r_all[sel], k1[sel], k2[sel], A, B)
                bad[sel[hit]] = True
            bad = bad[: rows.size] | bad[rows.size:]
            drop[rows[~bad], inner[~bad]] = True
        live = blocking & ~drop
        vals = np.concatenate([np.where(live, lam, np.inf), np.where(live, mu, np.inf)], axis=1)
        keys = np.concatenate([lkey, ukey], axis=1)
        order = np.argsort(vals, axis=1, kind="stable")
        sv = np.take_along_axis(vals, order, axis=1)
        sk = np.take_along_axis(keys, order, axis=1)
        k1, k2 = sk[:, :-1], sk[:, 1:]
        ok = np.isfinite(sv[:, 1:]) & (k1 != k2) & ~((k1 < 0) & (k2 < 0))
        rows, cols = np.nonzero(ok)
        ev = (blocking, lam, mu, lkey, ukey)
        if rows.size == 0:
            return rows, np.zeros(0), ev
        r2, t = self._roots_inside(rows, k1[rows, cols], k2[rows, cols], A, B)
        return rows[r2], t, ev

    def _refine(self, A, B, no_skip, ev, leaves):
        """Split slabs at the meetings of neighbouring bound curves; slabs with none become leaves.

        Returns the sub-slabs ``(A, B, no_skip)`` to examine next.
        """
        atol = self.tol.angle
        slab, th, ev = self._split_angles(A, B, evaluated=ev)
        has = np.zeros(A.size, dtype=bool)
        has[slab] = True
        if (~has).any():
            # a slab without meetings is a leaf: its middle was just evaluated
            sub = tuple(x[~has] for x in ev)
            a0, b0 = A[~has], B[~has]
            leaves.extend(zip(a0.tolist(), b0.tolist(), self.free_intervals(0.5 * (a0 + b0), evaluated=sub)))
        if not has.any():
            return A[:0], B[:0], no_skip[:0]
        # split each slab with meetings at all of them
        pts_slab = np.concatenate([slab, np.flatnonzero(has), np.flatnonzero(has)])
        pts_t = np.concatenate([th, A[has], B[has]])
        o = np.lexsort((pts_t, pts_slab))
        pts_slab, pts_t = pts_slab[o], pts_t[o]
        same = pts_slab[1:] == pts_slab[:-1]
        gap = np.diff(pts_t)
        # consecutive cut points of one slab make a sub-slab (merged where closer than atol)
        keep = np.ones(pts_t.size, dtype=bool)
        keep[1:] = ~same | (gap > atol)
        # a slab's end must survive the merge
        is_end = np.zeros(pts_t.size, dtype=bool)
        is_end[:-1] = ~same
        is_end[-1] = True
        keep |= is_end
        pts_slab, pts_t = pts_slab[keep], pts_t[keep]
        same = pts_slab[1:] == pts_slab[:-1]
        return pts_t[:-1][same], pts_t[1:][same], no_skip[pts_slab[:-1][same]]

    def sweep(self, lo: float, hi: float, events: tuple[np.ndarray, np.ndarray]):
        """Leaf slabs over ``[lo, hi]``: list of ``(a, b, intervals)`` in θ order.

        Slabs are refined level by level, every slab of a level in one batch. A
        slab blocked all through by a chain of intervals (:meth:`_chain_cover`)
        is a leaf at once, with no free interval: refining it could only give
        empty leaves. The angles where such a slab's chain is known to cover
        (its ends) are added to ``self.empty_at``: nothing is free there.
        """
        atol = self.tol.angle
        ev_pairs, ev = self.relevant_events(events[0], events[1], lo, hi, with_pairs=True)
        raw = np.unique(np.concatenate([[lo, hi], ev]))
        cuts = np.unique(np.concatenate([[lo, hi], ev[(ev > lo + atol) & (ev < hi - atol)]]))
        cuts = _merge_sorted(cuts, atol)
        A, B = cuts[:-1].astype(float), cuts[1:].astype(float)
        # a slab holding an event merged into a cut (or left out near the range's ends) is refined as
        # before: its pairs may change within it
        dropped = raw[(raw > lo) & (raw < hi) & ~np.isin(raw, cuts)]
        pos = np.searchsorted(cuts, dropped, side="right") - 1
        no_skip = np.zeros(A.size, dtype=bool)
        no_skip[np.clip(pos, 0, max(A.size - 1, 0))[(pos >= 0) & (pos < A.size)]] = True
        leaves: list[tuple[float, float, list]] = []
        if A.size:
            # the first level: runs of slabs covered by one chain, found without evaluating each slab
            wide = B - A > 4 * atol
            at = np.searchsorted(cuts, ev)
            own = (at < cuts.size)
            own[own] = cuts[at[own]] == ev[own]
            covered, inner_cut, rows, ev0 = self._cover_runs(A, B, no_skip | ~wide, at[own], ev_pairs[own],
                                                             exclude=~wide)
            if (~wide).any():
                a0, b0 = A[~wide], B[~wide]
                leaves.extend(zip(a0.tolist(), b0.tolist(), self.free_intervals(0.5 * (a0 + b0))))
            if covered.any():
                leaves.extend((a, b, []) for a, b in zip(A[covered].tolist(), B[covered].tolist()))
                self.empty_at.update(cuts[:-1][inner_cut[:-1]].tolist())
            A, B, no_skip = A[rows], B[rows], no_skip[rows]
            if A.size and ev0 is not None:
                A, B, no_skip = self._refine(A, B, no_skip, ev0, leaves)
        # slabs left to examine, in batches of at most _batch_rows() angles (memory stays bounded)
        step = self._batch_rows()
        todo = [(A, B, no_skip)] if A.size else []
        while todo:
            if self.stop is not None and self.stop():
                raise Interrupted("rotation sweep: stopped")
            A, B, no_skip = todo.pop()
            if A.size > step:
                todo.extend((A[i:i + step], B[i:i + step], no_skip[i:i + step])
                            for i in range(0, A.size, step))
                continue
            wide = B - A > 4 * atol
            if (~wide).any():
                a0, b0 = A[~wide], B[~wide]
                leaves.extend(zip(a0.tolist(), b0.tolist(), self.free_intervals(0.5 * (a0 + b0))))
            A, B, no_skip = A[wide], B[wide], no_skip[wide]
            if A.size == 0:
                continue
            ev = self.evaluate(0.5 * (A + B))
            covered, closed_a, closed_b = self._chain_cover(ev, A, B)
            covered &= ~no_skip
            if covered.any():
                leaves.extend((a, b, []) for a, b in zip(A[covered].tolist(), B[covered].tolist()))
                self.empty_at.update(A[covered & closed_a].tolist())
                self.empty_at.update(B[covered & closed_b].tolist())
                keep = ~covered
                A, B, no_skip = A[keep], B[keep], no_skip[keep]
                ev = tuple(x[keep] for x in ev)
                if A.size == 0:
                    continue
            A, B, no_skip = self._refine(A, B, no_skip, ev, leaves)
            if A.size:
                todo.append((A, B, no_skip))
        leaves.sort(key=lambda leaf: leaf[0])
        # empty leaves meeting where nothing is free are one leaf: no face ends, starts or exists there
        merged: list[tuple[float, float, list]] = []
        empty_at = self.empty_at
        for leaf in leaves:
            if merged and not leaf[2] and not merged[-1][2] and merged[-1][1] == leaf[0] and leaf[0] in empty_at:
                merged[-1] = (merged[-1][0], leaf[1], [])
            else:
                merged.append(leaf)
        self.slab_count += len(merged)
        return merged


def _cs_near(forms: np.ndarray, arcs, atol: float) -> np.ndarray:
    """Indices of the cs forms ``a cos θ + b sin θ + c`` that may have a root :func:`cs_roots` reports
    within ``atol`` of one of ``arcs``: by the slope bound ``|f'| <= hypot(a, b)``, a form whose value
    at an arc's middle passes its residual by more than the slope times the half-width has none
    there (the test of :meth:`ContactSweep._clear_radius`)."""
    R = np.hypot(forms[:, 0], forms[:, 1])
    resid = 10 * ROOT_RESIDUAL * np.abs(forms).sum(axis=1)
    near = np.zeros(len(forms), dtype=bool)
    for a, b in arcs:
        m, h = 0.5 * (a + b), 0.5 * (b - a)
        v = np.abs(forms[:, 0] * math.cos(m) + forms[:, 1] * math.sin(m) + forms[:, 2])
        near |= v - resid <= R * (h + 4 * atol)
    return np.flatnonzero(near)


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


def _unwrap_into_indexed(idx: np.ndarray, th: np.ndarray, lo: float, hi: float):
    out_i, out_t = [], []
    k0 = math.floor(lo / (2 * math.pi)) - 1
    k1 = math.floor(hi / (2 * math.pi)) + 1
    for k in range(k0, k1 + 1):
        t = th + 2 * math.pi * k
        sel = (t >= lo) & (t <= hi)
        out_i.append(idx[sel])
        out_t.append(t[sel])
    return np.concatenate(out_i), np.concatenate(out_t)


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

    # one identity per double contact: two pairs sharing a parallelogram side (part edges j-1, j at
    # vertex I_j; obstacle edges k-1, k at vertex E_k) give the same exact curve under two keys
    canon_of_label: dict = {}
    canon_of_key: dict[int, int] = {}

    def canon(key):
        if key < 0:
            return key
        c = canon_of_key.get(key)
        if c is None:
            c = canon_of_label.setdefault(curve(key).contact, key)
            canon_of_key[key] = c
        return c

    def canonical(intervals):
        return [(canon(lk), canon(uk), lv, uv) for lk, uk, lv, uv in intervals]

    leaves = [(a, b, canonical(iv)) for a, b, iv in leaves]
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

    sides = (sweep.P, sweep.Q)
    out_faces = [Face(cd.contact, lo, hi, curve(lk), curve(uk), cd.U0, cd.U1, cd.e, cd.f, sides=sides)
                 for lo, hi, (lk, uk) in records]
    vertices = []
    # the free intervals at each boundary, but where a chain of blocked intervals is known to cover
    ask = [i for i, b in enumerate(boundaries) if b[0] not in sweep.empty_at]
    at_boundary = [[] for _ in boundaries]
    if ask:
        for i, iv in zip(ask, sweep.free_intervals(np.array([boundaries[i][0] for i in ask]))):
            at_boundary[i] = canonical(iv)
    for (theta, ending, starting, around), free_here in zip(boundaries, at_boundary):
        xtol = 16 * tol.position / max(seg_length(theta), 1e-300)
        entries = []
        recs = ending + starting
        if recs:
            keys = [k for rec in recs for k in rec[2]]
            vals = sweep.curve_values(np.array(keys), theta)
            entries = sorted((min(max(float(v), 0.0), 1.0), k) for v, k in zip(vals.tolist(), keys) if math.isfinite(v))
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
        if not free_here:
            continue
        cover = []
        if around:
            keys = [k for pair in around for k in pair]
            vals = sweep.curve_values(np.array(keys), theta).tolist()
            cover = [(vals[2 * i] - xtol, vals[2 * i + 1] + xtol) for i in range(len(around))]
        for lk, uk, lv, uv in free_here:
            if not any(c0 <= lv and uv <= c1 for c0, c1 in cover):
                out_faces.append(Face(cd.contact, theta, theta, curve(lk), curve(uk), cd.U0, cd.U1, cd.e, cd.f,
                                      sides=sides))
                if uv - lv <= xtol:
                    xi = float(np.clip(np.mean(sweep.curve_values(np.array([lk, uk]), theta, exact=True)), 0.0, 1.0))
                    x, y = cd.position(theta, xi)
                    labels = [c for c in (curve(lk).contact, curve(uk).contact) if c is not None]
                    vertices.append((theta, float(x), float(y), (cd.contact, *labels)))
    return out_faces, vertices
