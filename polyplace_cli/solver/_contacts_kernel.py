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
def _corners(start, end, prev, sign, slack):
    """Per vertex ``start``: the incoming and outgoing directions, their lengths, and whether the
    turn between them (its cross product times ``sign``) is convex, by contacts._geq0."""
    m = len(start)
    din = np.empty((m, 2))
    dout = np.empty((m, 2))
    lin = np.empty(m)
    lout = np.empty(m)
    conv = np.empty(m, np.bool_)
    for j in range(m):
        din[j, 0] = start[j, 0] - prev[j, 0]
        din[j, 1] = start[j, 1] - prev[j, 1]
        dout[j, 0] = end[j, 0] - start[j, 0]
        dout[j, 1] = end[j, 1] - start[j, 1]
        lin[j] = np.hypot(din[j, 0], din[j, 1])
        lout[j] = np.hypot(dout[j, 0], dout[j, 1])
        c = din[j, 0] * dout[j, 1] - din[j, 1] * dout[j, 0]
        conv[j] = _geq0(sign * c, lin[j] * lout[j], slack)
    return din, dout, lin, lout, conv


@numba.njit(cache=True, nogil=True, error_model="numpy")
def contact_segments(ps, pe, pp, es, ee, ep, slack):
    """contacts.contact_segments of part edges (start ps, end pe, previous vertex pp) and obstacle
    edges (es, ee, ep): (a, b, kind, pj, ek), vertex-edge contacts first."""
    m, n = len(ps), len(es)
    # per vertex, as the numpy version's broadcast columns: incoming and outgoing directions, lengths
    pin, pout, lin, lout, conv_p = _corners(ps, pe, pp, 1.0, slack)
    # the obstacle's material is on the right of its edges: a convex corner of it turns right
    ein, edir, lein, ldir, conv_e = _corners(es, ee, ep, -1.0, slack)

    # the kept pairs (j, k): the vertex-edge ones first, then the edge-vertex ones
    js = np.empty(max(16, 2 * (m + n)), np.int64)
    ks = np.empty(len(js), np.int64)
    t = 0
    for j in range(m):
        if not conv_p[j]:
            continue
        for k in range(n):
            # edge k's direction between the part's edges at vertex j
            c1 = edir[k, 0] * pout[j, 1] - edir[k, 1] * pout[j, 0]
            if not _geq0(c1, ldir[k] * lout[j], slack):
                continue
            c2 = pin[j, 0] * edir[k, 1] - pin[j, 1] * edir[k, 0]
            if _geq0(c2, lin[j] * ldir[k], slack):
                js, ks, t = _append(js, ks, t, j, k)
    nv = t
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
            if _geq0(c4, lout[j] * ldir[k], slack):
                js, ks, t = _append(js, ks, t, j, k)

    a = np.empty((t, 2))
    b = np.empty((t, 2))
    kind = np.empty(t, np.int64)
    for i in range(t):
        j, k = js[i], ks[i]
        a[i, 0] = es[k, 0] - ps[j, 0]
        a[i, 1] = es[k, 1] - ps[j, 1]
        if i < nv:  # part vertex j along obstacle edge k
            b[i, 0] = ee[k, 0] - ps[j, 0]
            b[i, 1] = ee[k, 1] - ps[j, 1]
            kind[i] = 0
        else:  # obstacle vertex k along part edge j
            b[i, 0] = es[k, 0] - pe[j, 0]
            b[i, 1] = es[k, 1] - pe[j, 1]
            kind[i] = 1
    return a, b, kind, js[:t].copy(), ks[:t].copy()


@numba.njit(cache=True, nogil=True, inline="always")
def _append(js, ks, t, j, k):
    """(js, ks) with (j, k) at row t, grown if full, and the new count."""
    if t == len(js):
        js = _grown(js, t)
        ks = _grown(ks, t)
    js[t] = j
    ks[t] = k
    return js, ks, t + 1


@numba.njit(cache=True, nogil=True)
def _grown(v, n):
    out = np.empty(2 * len(v), v.dtype)
    out[:n] = v[:n]
    return out
