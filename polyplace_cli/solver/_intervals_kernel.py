"""The compiled loops of intervals.py (free_intervals, box_pairs, parallelograms): the same
operations on the same doubles, in order.

The numpy free_intervals is a dozen passes over every (contact, parallelogram) pair
and costs its sixty array calls even for a hundred pairs (0.4-0.7 ms a call,
a fifth of the constructive pass). This is one pass per stage. Every value is
computed by the same IEEE operations in the same order (no fast-math), the
sort is the same stable one, and the output is in the same order, so the two
agree bit for bit (tests/test_solver_intervals_kernel.py holds them to it):
which of them answers never changes a layout. The parallelograms of a pair of
edge lists were some forty array calls over every edge pair too (9-11 % of
the constructive pass on mao and fu, 3-4 % compiled).
"""

from __future__ import annotations

import numba
import numpy as np


@numba.njit(cache=True, nogil=True, inline="always")
def _strip(al, be_lo, be_hi):
    """intervals._strip for one row: (λ, μ, neg, never)."""
    if al == 0:
        return -np.inf, np.inf, False, (be_lo <= 0) or (be_hi <= 0)
    r_lo = be_lo / al
    r_hi = -(be_hi / al)
    neg = al < 0
    lam = min(r_lo, r_hi)
    mu = max(r_lo, r_hi)
    return lam, mu, neg, (r_lo > r_hi) == neg


@numba.njit(cache=True, nogil=True, inline="always")
def _restricted(A, B, Qa, Qb, c, p, side):
    """intervals._restricted for one pair: the strip of sides ``side`` and ``side + 1`` of
    parallelogram ``p`` on contact ``c``, as (α, β_lo, β_hi)."""
    dx = B[c, 0] - A[c, 0]
    dy = B[c, 1] - A[c, 1]
    al = Qa[p, side, 0] * dx + Qa[p, side, 1] * dy
    aa = Qa[p, side, 0] * A[c, 0] + Qa[p, side, 1] * A[c, 1]
    return al, Qb[p, side] - aa, Qb[p, side + 1] + aa


@numba.njit(cache=True, nogil=True, inline="always")
def _after(a, b):
    """Does ``a`` sort after ``b`` in numpy's order (NaN last)?"""
    return a > b or (a != a and b == b)


@numba.njit(cache=True, nogil=True)
def _by_contact_then(sel, contact, key, n_c):
    """``sel`` ordered by (contact, key), ties in ``sel``'s order: what two stable sorts (by
    key, then by contact) give, as numpy's mergesort orders (NaN last). A counting sort by
    contact, then each contact's few rows by key in place (numpy's stable sort beyond 64)."""
    n = len(sel)
    start = np.zeros(n_c + 1, np.int64)
    for t in range(n):
        start[contact[sel[t]] + 1] += 1
    for c in range(n_c):
        start[c + 1] += start[c]
    fill = start[:-1].copy()
    out = np.empty(n, np.int64)
    for t in range(n):
        c = contact[sel[t]]
        out[fill[c]] = sel[t]
        fill[c] += 1
    for c in range(n_c):
        lo, hi = start[c], start[c + 1]
        if hi - lo <= 64:
            for i in range(lo + 1, hi):
                v = out[i]
                j = i - 1
                while j >= lo and _after(key[out[j]], key[v]):
                    out[j + 1] = out[j]
                    j -= 1
                out[j + 1] = v
        else:
            part = out[lo:hi].copy()
            out[lo:hi] = part[np.argsort(key[part], kind="mergesort")]
    return out


@numba.njit(cache=True, nogil=True)
def order_by_index_then(idx, key):
    """``np.lexsort((key, idx))`` for indices ``idx >= 0`` in short runs (the roots of one form):
    by index, then key, ties in their order, NaN last. trig's merge of roots sorted 15,000 at a
    time this way, a tenth of a rotating question."""
    n = len(idx)
    if n == 0:
        return np.zeros(0, np.int64)
    return _by_contact_then(np.arange(n), idx, key, idx.max() + 1)


@numba.njit(cache=True, nogil=True)
def free_intervals(A, B, Qa, Qb, ci, pi, tol):
    """intervals.free_intervals on contacts ``A + ξ (B - A)`` and parallelograms (Qa, Qb) = (Q.a, Q.b),
    the pairs given: (contact, x0, x1, end0, end1, then per examined row: contact, parallelogram,
    α of sides 0 and 2, the four exact β)."""
    n_c = len(A)
    m = len(ci)
    # stage 1: the strip of the sides parallel to the obstacle edge; rows that miss it are dropped
    rows = np.empty(m, np.int64)
    r_al0 = np.empty(m)
    r_be0 = np.empty(m)
    r_be1 = np.empty(m)
    r_lam01 = np.empty(m)
    r_mu01 = np.empty(m)
    r_neg01 = np.empty(m, np.bool_)
    r = 0
    for i in range(m):
        c, p = ci[i], pi[i]
        al, be_lo, be_hi = _restricted(A, B, Qa, Qb, c, p, 0)
        lam, mu, neg, never = _strip(al, be_lo, be_hi)
        if max(lam, 0.0) < min(mu, 1.0) and not never:
            rows[r] = i
            r_al0[r], r_be0[r], r_be1[r] = al, be_lo, be_hi
            r_lam01[r], r_mu01[r], r_neg01[r] = lam, mu, neg
            r += 1
    # stage 2: the other strip, the interval of the pair, whether it blocks
    p_ci = np.empty(r, np.int64)
    p_pi = np.empty(r, np.int64)
    al2s = np.empty(r)
    be2s = np.empty(r)
    be3s = np.empty(r)
    lam = np.empty(r)
    mu = np.empty(r)
    q_lam = np.empty(r, np.int64)
    q_mu = np.empty(r, np.int64)
    blocked = np.zeros(r, np.bool_)
    covered = np.zeros(n_c, np.bool_)
    for k in range(r):
        i = rows[k]
        c, p = ci[i], pi[i]
        p_ci[k], p_pi[k] = c, p
        al, be_lo, be_hi = _restricted(A, B, Qa, Qb, c, p, 2)
        al2s[k], be2s[k], be3s[k] = al, be_lo, be_hi
        lam23, mu23, neg23, never = _strip(al, be_lo, be_hi)
        lk = max(r_lam01[k], lam23)
        mk = min(r_mu01[k], mu23)
        lam[k], mu[k] = lk, mk
        q_lam[k] = (3 - neg23) if lam23 > r_lam01[k] else (1 - r_neg01[k])
        q_mu[k] = (2 + neg23) if mu23 < r_mu01[k] else np.int64(r_neg01[k])
        if max(lk, 0.0) < min(mk, 1.0) and not never:
            blocked[k] = True
            if lk < 0 and mk > 1:
                covered[c] = True
    # the blocking rows of contacts not covered whole, sorted by (contact, λ), stably
    nb = 0
    for k in range(r):
        if blocked[k] and not covered[p_ci[k]]:
            nb += 1
    bsel = np.empty(nb, np.int64)
    j = 0
    for k in range(r):
        if blocked[k] and not covered[p_ci[k]]:
            bsel[j] = k
            j += 1
    order = _by_contact_then(bsel, p_ci, lam, n_c)
    c_b = p_ci[order]
    lam_b = lam[order]
    mu_b = np.minimum(mu[order], 1.5)
    end_lam = np.empty(nb, np.int64)
    end_mu = np.empty(nb, np.int64)
    for t in range(nb):
        k = order[t]
        end_lam[t] = 4 * k + q_lam[k] if lam[k] > 0 else -1
        end_mu[t] = 4 * k + q_mu[k] if mu[k] < 1 else -1
    # the sweep: a running maximum of 4 c + μ, the interval holding it, the gaps
    n_out = 0
    out_c = np.empty(2 * nb + n_c, np.int64)
    out_x0 = np.empty(2 * nb + n_c)
    out_x1 = np.empty(2 * nb + n_c)
    out_e0 = np.empty(2 * nb + n_c, np.int64)
    out_e1 = np.empty(2 * nb + n_c, np.int64)
    run = np.empty(nb)
    holder = np.empty(nb, np.int64)
    best = -np.inf
    hold = 0
    for t in range(nb):
        key = 4.0 * c_b[t] + mu_b[t]
        if t == 0 or key >= best:
            best = key
            hold = t
        run[t] = best
        holder[t] = hold
    for t in range(nb):
        first = t == 0 or c_b[t] != c_b[t - 1]
        if first:
            prev_run = 0.0
            prev_hold = -1
        else:
            prev_run = run[t - 1] - 4.0 * c_b[t]
            prev_hold = holder[t - 1]
        if lam_b[t] >= prev_run:
            out_c[n_out] = c_b[t]
            out_x0[n_out] = prev_run
            out_x1[n_out] = lam_b[t]
            out_e0[n_out] = end_mu[prev_hold] if prev_hold >= 0 else -1
            out_e1[n_out] = end_lam[t]
            n_out += 1
    for t in range(nb):
        last = t == nb - 1 or c_b[t + 1] != c_b[t]
        if last:
            last_run = run[t] - 4.0 * c_b[t]
            if last_run <= 1.0:
                out_c[n_out] = c_b[t]
                out_x0[n_out] = last_run
                out_x1[n_out] = 1.0
                out_e0[n_out] = end_mu[holder[t]]
                out_e1[n_out] = -1
                n_out += 1
    touched = covered.copy()
    for t in range(nb):
        touched[c_b[t]] = True
    for c in range(n_c):
        if not touched[c]:
            out_c[n_out] = c
            out_x0[n_out] = 0.0
            out_x1[n_out] = 1.0
            out_e0[n_out] = -1
            out_e1[n_out] = -1
            n_out += 1
    # the exact sides (b carried -tol), the ends moved onto them, crossed ends met in the middle
    be0s = np.empty(r)
    be1s = np.empty(r)
    for k in range(r):
        be0s[k] = r_be0[k] + tol
        be1s[k] = r_be1[k] + tol
        be2s[k] = be2s[k] + tol
        be3s[k] = be3s[k] + tol
    x0 = out_x0[:n_out].copy()
    x1 = out_x1[:n_out].copy()
    e0 = out_e0[:n_out].copy()
    e1 = out_e1[:n_out].copy()
    for t in range(n_out):
        if e0[t] >= 0:
            x0[t] = min(max(_side_ratio(e0[t], r_al0, al2s, be0s, be1s, be2s, be3s), 0.0), 1.0)
        if e1[t] >= 0:
            x1[t] = min(max(_side_ratio(e1[t], r_al0, al2s, be0s, be1s, be2s, be3s), 0.0), 1.0)
        if x0[t] > x1[t]:
            mid = 0.5 * (x0[t] + x1[t])
            x0[t] = mid
            x1[t] = mid
    return (out_c[:n_out].copy(), x0, x1, e0, e1, p_ci, p_pi, r_al0[:r].copy(), al2s, be0s, be1s, be2s,
            be3s)


@numba.njit(cache=True, nogil=True, inline="always")
def _side_ratio(code, al0, al2, be0, be1, be2, be3):
    row = code // 4
    q = code % 4
    if q == 0:
        return be0[row] / al0[row]
    if q == 1:
        return be1[row] / -al0[row]
    if q == 2:
        return be2[row] / al2[row]
    return be3[row] / -al2[row]


@numba.njit(cache=True, nogil=True, inline="always")
def _cell(x, x0, inv, n):
    """The grid column (or row) of coordinate ``x``: monotone in ``x``, clamped to [0, n)."""
    t = (x - x0) * inv
    if not t >= 0.0:  # NaN too: such a box meets nothing, wherever it is filed
        return 0
    if t >= n - 1:
        return n - 1
    return int(t)


@numba.njit(cache=True, nogil=True)
def _grid_size(lo, hi, w, h, m):
    """Cells about the median box in size, at most ``4 m`` of them: (columns, rows, x0, y0, 1/width, 1/height)."""
    if len(lo) == 0:
        return 1, 1, 0.0, 0.0, 0.0, 0.0
    x0, y0, x1, y1 = np.inf, np.inf, -np.inf, -np.inf
    for q in range(len(lo)):
        x0 = min(x0, lo[q, 0])
        y0 = min(y0, lo[q, 1])
        x1 = max(x1, hi[q, 0])
        y1 = max(y1, hi[q, 1])
    sx, sy = np.median(w), np.median(h)
    nx = 1.0
    ny = 1.0
    if x1 - x0 > 0 and np.isfinite(x1 - x0):
        nx = (x1 - x0) / sx if sx > 0 else np.sqrt(m)
    if y1 - y0 > 0 and np.isfinite(y1 - y0):
        ny = (y1 - y0) / sy if sy > 0 else np.sqrt(m)
    nx, ny = max(1.0, min(nx, 4.0 * m)), max(1.0, min(ny, 4.0 * m))
    if nx * ny > 4.0 * m:
        f = np.sqrt(nx * ny / (4.0 * m))
        nx, ny = max(1.0, nx / f), max(1.0, ny / f)
    gx, gy = int(nx), int(ny)
    ix = gx / (x1 - x0) if gx > 1 else 0.0
    iy = gy / (y1 - y0) if gy > 1 else 0.0
    return gx, gy, x0, y0, ix, iy


@numba.njit(cache=True, nogil=True)
def box_pairs(clo, chi, qlo, qhi):
    """intervals.box_pairs: every (c, q) whose closed boxes [clo, chi] and
    [qlo, qhi] meet, ordered by c, then q (as the numpy version orders shapely's answer).

    The boxes of q are filed in a grid of cells about the median box's size, each in every cell
    it meets; a box c is compared with the boxes of the cells it meets (once each), and with
    every box wider or taller than four times the median (a container's long edges) directly.
    Cells are found by a monotone function of the coordinates, so two boxes that share a point
    share the cell of that point: the comparisons are the closed ones of every pair, and the
    answer is every pair's (tests/test_solver_intervals_kernel.py holds it to that). An x-window
    alone compared ten to fifteen boxes per pair found on a strip's full height."""
    n, m = len(clo), len(qlo)
    if n == 0 or m == 0:
        return np.zeros(0, np.int64), np.zeros(0, np.int64)
    w = qhi[:, 0] - qlo[:, 0]
    h = qhi[:, 1] - qlo[:, 1]
    cut_w = 4.0 * np.median(w)
    cut_h = 4.0 * np.median(h)
    is_wide = (w > cut_w) | (h > cut_h)
    wide = np.flatnonzero(is_wide)
    narrow = np.flatnonzero(~is_wide)
    gx, gy, x0, y0, ix, iy = _grid_size(qlo[narrow], qhi[narrow], w[narrow], h[narrow], max(1, len(narrow)))
    # the grid as lists of boxes per cell (counts, offsets, entries); each box's cells found once
    span = np.empty((len(narrow), 4), np.int64)
    count = np.zeros(gx * gy + 1, np.int64)
    for t in range(len(narrow)):
        q = narrow[t]
        span[t, 0], span[t, 1] = _cell(qlo[q, 0], x0, ix, gx), _cell(qhi[q, 0], x0, ix, gx)
        span[t, 2], span[t, 3] = _cell(qlo[q, 1], y0, iy, gy), _cell(qhi[q, 1], y0, iy, gy)
        for a in range(span[t, 0], span[t, 1] + 1):
            for b in range(span[t, 2], span[t, 3] + 1):
                count[a * gy + b + 1] += 1
    for i in range(gx * gy):
        count[i + 1] += count[i]
    fill = count[:-1].copy()
    entries = np.empty(count[-1], np.int64)
    for t in range(len(narrow)):
        for a in range(span[t, 0], span[t, 1] + 1):
            for b in range(span[t, 2], span[t, 3] + 1):
                entries[fill[a * gy + b]] = narrow[t]
                fill[a * gy + b] += 1

    cap = max(16, 4 * (n + m))
    out_c = np.empty(cap, np.int64)
    out_q = np.empty(cap, np.int64)
    buf = np.empty(m, np.int64)
    seen = np.full(m, -1, np.int64)
    r = 0
    for c in range(n):
        cx0, cy0, cx1, cy1 = clo[c, 0], clo[c, 1], chi[c, 0], chi[c, 1]
        k = 0
        a0, a1 = _cell(cx0, x0, ix, gx), _cell(cx1, x0, ix, gx)
        b0, b1 = _cell(cy0, y0, iy, gy), _cell(cy1, y0, iy, gy)
        for a in range(a0, a1 + 1):
            for b in range(b0, b1 + 1):
                for e in range(count[a * gy + b], count[a * gy + b + 1]):
                    q = entries[e]
                    if seen[q] == c:
                        continue
                    seen[q] = c
                    if qlo[q, 0] <= cx1 and qhi[q, 0] >= cx0 and qlo[q, 1] <= cy1 and qhi[q, 1] >= cy0:
                        buf[k] = q
                        k += 1
        for q in wide:
            if qlo[q, 0] <= cx1 and qhi[q, 0] >= cx0 and qlo[q, 1] <= cy1 and qhi[q, 1] >= cy0:
                buf[k] = q
                k += 1
        if k == 0:
            continue
        if r + k > cap:
            cap = max(2 * cap, r + k)
            grown_c = np.empty(cap, np.int64)
            grown_q = np.empty(cap, np.int64)
            grown_c[:r] = out_c[:r]
            grown_q[:r] = out_q[:r]
            out_c, out_q = grown_c, grown_q
        if k <= 64:  # a few dozen, in runs already sorted (each cell's): in place, no allocation
            for i in range(1, k):
                v = buf[i]
                j = i - 1
                while j >= 0 and buf[j] > v:
                    buf[j + 1] = buf[j]
                    j -= 1
                buf[j + 1] = v
        else:
            buf[:k] = np.sort(buf[:k])
        for i in range(k):
            out_c[r + i] = c
            out_q[r + i] = buf[i]
        r += k
    return out_c[:r].copy(), out_q[:r].copy()


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _edge_columns(start, end):
    """intervals._edge_columns: per edge, direction and unit left normal, (m, 4)."""
    m = len(start)
    out = np.empty((m, 4))
    for i in range(m):
        dx = end[i, 0] - start[i, 0]
        dy = end[i, 1] - start[i, 1]
        ln = np.hypot(dx, dy)
        out[i, 0] = dx
        out[i, 1] = dy
        out[i, 2] = -dy / ln
        out[i, 3] = dx / ln
    return out


@numba.njit(cache=True, nogil=True, inline="always")
def _lesser(v):
    """np.minimum(v, 0.0) (a NaN stays)."""
    return v if (v < 0.0 or v != v) else 0.0


@numba.njit(cache=True, nogil=True, inline="always")
def _greater(v):
    """np.maximum(v, 0.0) (a NaN stays)."""
    return v if (v > 0.0 or v != v) else 0.0


@numba.njit(cache=True, nogil=True, error_model="numpy")
def parallelograms(ps, pe, es, ee, tol, j_sel, k_sel):
    """intervals.parallelograms of the pairs (j_sel, k_sel) of part edges ps->pe and obstacle edges
    es->ee: (j, k, a, b, lo, hi) of the kept pairs, in their order. Two passes: which pairs are
    kept, then their rows (the arrays are made to size, as the cache counts their bytes)."""
    P = _edge_columns(ps, pe)
    E = _edge_columns(es, ee)
    n = len(j_sel)
    kept = np.empty(n, np.int64)
    p = 0
    for i in range(n):
        j, k = j_sel[i], k_sel[i]
        s_e = E[k, 2] * P[j, 0] + E[k, 3] * P[j, 1]
        t_d = P[j, 2] * E[k, 0] + P[j, 3] * E[k, 1]
        if abs(s_e) > 2 * tol and abs(t_d) > 2 * tol:
            kept[p] = i
            p += 1
    jj = np.empty(p, j_sel.dtype)
    kk = np.empty(p, k_sel.dtype)
    a = np.empty((p, 4, 2))
    b = np.empty((p, 4))
    lo = np.empty((p, 2))
    hi = np.empty((p, 2))
    for r in range(p):
        j, k = j_sel[kept[r]], k_sel[kept[r]]
        dx, dy, ndx, ndy = P[j, 0], P[j, 1], P[j, 2], P[j, 3]
        ex, ey, nex, ney = E[k, 0], E[k, 1], E[k, 2], E[k, 3]
        s_e = nex * dx + ney * dy
        t_d = ndx * ex + ndy * ey
        sig = 1.0 if s_e > 0 else -1.0
        tau = 1.0 if t_d > 0 else -1.0
        ox = es[k, 0] - ps[j, 0]
        oy = es[k, 1] - ps[j, 1]
        c0 = nex * -ox + ney * -oy
        c1 = ndx * ox + ndy * oy
        a0x, a0y = sig * nex, sig * ney
        a[r, 0, 0], a[r, 0, 1] = a0x, a0y
        a[r, 1, 0], a[r, 1, 1] = -a0x, -a0y
        b[r, 0] = -tol - sig * c0
        b[r, 1] = -tol + sig * (c0 + s_e)
        a2x, a2y = -tau * ndx, -tau * ndy
        a[r, 2, 0], a[r, 2, 1] = a2x, a2y
        a[r, 3, 0], a[r, 3, 1] = -a2x, -a2y
        b[r, 2] = -tol - tau * c1
        b[r, 3] = -tol + tau * (c1 + t_d)
        lo[r, 0] = ox + _lesser(ex) - _greater(dx)
        hi[r, 0] = ox + _greater(ex) - _lesser(dx)
        lo[r, 1] = oy + _lesser(ey) - _greater(dy)
        hi[r, 1] = oy + _greater(ey) - _lesser(dy)
        jj[r] = j
        kk[r] = k
    return jj, kk, a, b, lo, hi
