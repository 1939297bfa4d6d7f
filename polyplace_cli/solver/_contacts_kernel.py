"""The compiled loop of contacts.contact_segments: the same operations on the same doubles, in order.

The numpy version makes a dozen (part edges x obstacle edges) temporaries per call
(cross products, lengths, masks) for the few contacts the direction test keeps:
about 6 % of the constructive pass on mao, where a part type's state is built
against every part on the sheet. This is one pass over the pairs. Every value is
computed by the same IEEE operations in the same order (no fast-math: no fused
multiply-add either), and the contacts come out in the same order (the
vertex-edge ones by part vertex, then obstacle edge; then the edge-vertex ones
likewise), so the two agree bit for bit (tests/test_solver_contacts_kernel.py
holds them to it): which of them answers never changes a layout.
"""

from __future__ import annotations

import numba
import numpy as np


@numba.njit(cache=True, nogil=True, inline="always")
def _geq0(c, scale, slack):
    """contacts._geq0 for one value, its two lengths' product given."""
    return c >= -slack * scale


@numba.njit(cache=True, nogil=True, error_model="numpy")
def contact_segments(ps, pe, pp, es, ee, ep, slack):
    """contacts.contact_segments of part edges (start ps, end pe, previous vertex pp) and obstacle
    edges (es, ee, ep): (a, b, kind, pj, ek), vertex-edge contacts first."""
    m, n = len(ps), len(es)
    # per edge, as the numpy version's broadcast columns: incoming and outgoing directions, lengths
    pin = np.empty((m, 2))
    pout = np.empty((m, 2))
    lin = np.empty(m)
    lout = np.empty(m)
    conv_p = np.empty(m, np.bool_)
    for j in range(m):
        pin[j, 0] = ps[j, 0] - pp[j, 0]
        pin[j, 1] = ps[j, 1] - pp[j, 1]
        pout[j, 0] = pe[j, 0] - ps[j, 0]
        pout[j, 1] = pe[j, 1] - ps[j, 1]
        lin[j] = np.hypot(pin[j, 0], pin[j, 1])
        lout[j] = np.hypot(pout[j, 0], pout[j, 1])
        c = pin[j, 0] * pout[j, 1] - pin[j, 1] * pout[j, 0]
        conv_p[j] = _geq0(c, lin[j] * lout[j], slack)
    edir = np.empty((n, 2))
    ein = np.empty((n, 2))
    ldir = np.empty(n)
    lein = np.empty(n)
    conv_e = np.empty(n, np.bool_)
    for k in range(n):
        edir[k, 0] = ee[k, 0] - es[k, 0]
        edir[k, 1] = ee[k, 1] - es[k, 1]
        ein[k, 0] = es[k, 0] - ep[k, 0]
        ein[k, 1] = es[k, 1] - ep[k, 1]
        ldir[k] = np.hypot(edir[k, 0], edir[k, 1])
        lein[k] = np.hypot(ein[k, 0], ein[k, 1])
        c = -(ein[k, 0] * edir[k, 1] - ein[k, 1] * edir[k, 0])
        conv_e[k] = _geq0(c, lein[k] * ldir[k], slack)

    cap = max(16, 2 * (m + n))
    vj = np.empty(cap, np.int64)
    vk = np.empty(cap, np.int64)
    nv = 0
    for j in range(m):
        if not conv_p[j]:
            continue
        for k in range(n):
            # edge k's direction between the part's edges at vertex j
            c1 = edir[k, 0] * pout[j, 1] - edir[k, 1] * pout[j, 0]
            if not _geq0(c1, ldir[k] * lout[j], slack):
                continue
            c2 = pin[j, 0] * edir[k, 1] - pin[j, 1] * edir[k, 0]
            if not _geq0(c2, lin[j] * ldir[k], slack):
                continue
            if nv == len(vj):
                vj = _grown(vj, nv)
                vk = _grown(vk, nv)
            vj[nv] = j
            vk[nv] = k
            nv += 1
    wj = np.empty(cap, np.int64)
    wk = np.empty(cap, np.int64)
    nw = 0
    for j in range(m):
        dx, dy = pout[j, 0], pout[j, 1]
        for k in range(n):
            if not conv_e[k]:
                continue
            # the obstacle's material cone inside the closed right half-plane of part edge j
            c3 = -(dx * -ein[k, 1] - dy * -ein[k, 0])
            if not _geq0(c3, lout[j] * lein[k], slack):
                continue
            c4 = -(dx * edir[k, 1] - dy * edir[k, 0])
            if not _geq0(c4, lout[j] * ldir[k], slack):
                continue
            if nw == len(wj):
                wj = _grown(wj, nw)
                wk = _grown(wk, nw)
            wj[nw] = j
            wk[nw] = k
            nw += 1

    t = nv + nw
    a = np.empty((t, 2))
    b = np.empty((t, 2))
    kind = np.empty(t, np.int64)
    pj = np.empty(t, np.int64)
    ek = np.empty(t, np.int64)
    for i in range(nv):
        j, k = vj[i], vk[i]
        a[i, 0] = es[k, 0] - ps[j, 0]
        a[i, 1] = es[k, 1] - ps[j, 1]
        b[i, 0] = ee[k, 0] - ps[j, 0]
        b[i, 1] = ee[k, 1] - ps[j, 1]
        kind[i] = 0
        pj[i] = j
        ek[i] = k
    for i in range(nw):
        j, k = wj[i], wk[i]
        r = nv + i
        a[r, 0] = es[k, 0] - ps[j, 0]
        a[r, 1] = es[k, 1] - ps[j, 1]
        b[r, 0] = es[k, 0] - pe[j, 0]
        b[r, 1] = es[k, 1] - pe[j, 1]
        kind[r] = 1
        pj[r] = j
        ek[r] = k
    return a, b, kind, pj, ek


@numba.njit(cache=True, nogil=True)
def _grown(v, n):
    out = np.empty(2 * len(v), v.dtype)
    out[:n] = v[:n]
    return out
