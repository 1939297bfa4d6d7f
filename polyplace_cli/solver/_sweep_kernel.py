"""The compiled loops of rotation_sweep.py (imported by its thread: numba's import alone is 0.2 s).

Each computes what its numpy version in rotation_sweep.py computes, operation
for operation in the same order, so that the results are the same to the bit
(no fused multiply-adds: numba compiles without fast-math).
"""

from __future__ import annotations

import numba
import numpy as np

from .rotation_eval import ONE, ZERO


@numba.njit(cache=True, nogil=True, inline="always")
def _sign(d):
    """np.sign: 0 for ±0, NaN for NaN."""
    if d > 0:
        return 1.0
    if d < 0:
        return -1.0
    if d == 0:
        return 0.0
    return d


@numba.njit(cache=True, nogil=True, error_model="numpy")
def evaluate(P2, Q2, Dc, tauc, cols, c, s, thr):
    """ContactSweep.evaluate at the angles whose cosines and sines are ``c``, ``s``: per (angle, pair)
    ``blocking, lam, mu, lkey, ukey``. ``P2``, ``Q2``: (3, 4 K) rows of cos, sin and constant
    coefficients, pair after pair; ``Dc`` (3, K); ``tauc`` (K, 4); ``thr`` the smallness threshold."""
    T = c.shape[0]
    K = cols.shape[0]
    blocking = np.empty((T, K), dtype=np.bool_)
    lam = np.empty((T, K))
    mu = np.empty((T, K))
    lkey = np.empty((T, K), dtype=np.int64)
    ukey = np.empty((T, K), dtype=np.int64)
    low = np.empty(4)
    upp = np.empty(4)
    for t in range(T):
        ct = c[t]
        st = s[t]
        for k in range(K):
            sg = _sign(Dc[0, k] * ct + Dc[1, k] * st + Dc[2, k])
            impossible = sg == 0
            for q in range(4):
                i = 4 * k + q
                pv = P2[0, i] * ct + P2[1, i] * st + P2[2, i]
                qv = Q2[0, i] * ct + Q2[1, i] * st + Q2[2, i]
                a = sg * qv
                b = tauc[k, q] - sg * pv
                small = abs(a) <= thr
                if small and b >= 0:
                    impossible = True
                ratio = b / (1.0 if small else a)
                low[q] = ratio if (not small and a > 0) else -np.inf
                upp[q] = ratio if (not small and a < 0) else np.inf
            # argmax / argmin as numpy's: the first extreme, or the first NaN
            qi = 0
            qu = 0
            lmax = low[0]
            umin = upp[0]
            for q in range(1, 4):
                if lmax != lmax:
                    break
                v = low[q]
                if v > lmax or v != v:
                    lmax = v
                    qi = q
            for q in range(1, 4):
                if umin != umin:
                    break
                v = upp[q]
                if v < umin or v != v:
                    umin = v
                    qu = q
            sbit = 1 if sg > 0 else 0
            lkey[t, k] = cols[k] * 8 + qi * 2 + sbit if lmax > 0 else ZERO
            ukey[t, k] = cols[k] * 8 + qu * 2 + sbit if umin < 1 else ONE
            # np.maximum / np.minimum: NaN first, else the second operand when equal
            la = lmax if (lmax != lmax or lmax > 0.0) else 0.0
            m = umin if (umin != umin or umin < 1.0) else 1.0
            lam[t, k] = la
            mu[t, k] = m
            blocking[t, k] = (not impossible) and la < m
    return blocking, lam, mu, lkey, ukey


@numba.njit(cache=True, nogil=True)
def gaps(blocking, lam, mu, lkey, ukey):
    """The free ξ-intervals of ContactSweep.free_intervals before the sliver filter, as flat arrays
    ``(row, low_key, up_key, low, up)``, row after row, each row's in ξ order: between the blocking
    intervals sorted by their low end (stably), after the running maximum of their up ends."""
    T, K = lam.shape
    # at most one gap before each blocking interval and one after the last of a row
    cap = T + np.count_nonzero(blocking)
    row = np.empty(cap, dtype=np.int64)
    k1 = np.empty(cap, dtype=np.int64)
    k2 = np.empty(cap, dtype=np.int64)
    lo = np.empty(cap)
    hi = np.empty(cap)
    idx = np.empty(K, dtype=np.int64)
    keys = np.empty(K)
    n = 0
    for t in range(T):
        m = 0
        for k in range(K):
            if blocking[t, k]:
                idx[m] = k
                keys[m] = lam[t, k]
                m += 1
        order = np.argsort(keys[:m], kind="mergesort")  # stable: ties keep the pairs' order
        cm = 0.0  # the virtual interval (-1, 0) in front: the segment's start
        hold = ZERO
        for r in range(m):
            k = idx[order[r]]
            if lam[t, k] > cm:
                row[n], k1[n], k2[n], lo[n], hi[n] = t, hold, lkey[t, k], cm, lam[t, k]
                n += 1
            if mu[t, k] >= cm:
                cm = mu[t, k]
                hold = ukey[t, k]
        if cm < 1.0:
            row[n], k1[n], k2[n], lo[n], hi[n] = t, hold, ONE, cm, 1.0
            n += 1
    return row[:n], k1[:n], k2[:n], lo[:n], hi[:n]
