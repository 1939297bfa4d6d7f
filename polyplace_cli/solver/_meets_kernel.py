"""The compiled loops of meets.py (imported by its thread: numba's import alone is 0.2 s)."""

from __future__ import annotations

import numba
import numpy as np


@numba.njit(cache=True, nogil=True)
def _segments_meet(ax, ay, bx, by, cx, cy, dx, dy):
    o1 = (bx - ax) * (cy - ay) - (by - ay) * (cx - ax)
    o2 = (bx - ax) * (dy - ay) - (by - ay) * (dx - ax)
    o3 = (dx - cx) * (ay - cy) - (dy - cy) * (ax - cx)
    o4 = (dx - cx) * (by - cy) - (dy - cy) * (bx - cx)
    if ((o1 > 0 and o2 < 0) or (o1 < 0 and o2 > 0)) and ((o3 > 0 and o4 < 0) or (o3 < 0 and o4 > 0)):
        return True
    # touching or collinear: an end on the other segment
    if o1 == 0 and min(ax, bx) <= cx <= max(ax, bx) and min(ay, by) <= cy <= max(ay, by):
        return True
    if o2 == 0 and min(ax, bx) <= dx <= max(ax, bx) and min(ay, by) <= dy <= max(ay, by):
        return True
    if o3 == 0 and min(cx, dx) <= ax <= max(cx, dx) and min(cy, dy) <= ay <= max(cy, dy):
        return True
    if o4 == 0 and min(cx, dx) <= bx <= max(cx, dx) and min(cy, dy) <= by <= max(cy, dy):
        return True
    return False


@numba.njit(cache=True, nogil=True, inline="always")
def _crosses(px, py, x0, y0, x1, y1):
    """Does the edge (x0, y0)-(x1, y1) cross the ray from (px, py) to +x (the even-odd rule's step)?"""
    return (y0 > py) != (y1 > py) and px < x0 + (py - y0) * (x1 - x0) / (y1 - y0)


@numba.njit(cache=True, nogil=True)
def _inside_segments(px, py, seg, s, e):
    """Even-odd: is (px, py) inside the rings whose edges are seg[s:e]?"""
    inside = False
    for i in range(s, e):
        if _crosses(px, py, seg[i, 0], seg[i, 1], seg[i, 2], seg[i, 3]):
            inside = not inside
    return inside


@numba.njit(cache=True, nogil=True)
def _inside_part(px, py, pv, pnext, ux, uy):
    """Even-odd: is (px, py) inside the part translated by (ux, uy)?"""
    inside = False
    for i in range(len(pv)):
        j = pnext[i]
        if _crosses(px, py, pv[i, 0] + ux, pv[i, 1] + uy, pv[j, 0] + ux, pv[j, 1] + uy):
            inside = not inside
    return inside


@numba.njit(cache=True, nogil=True)
def _meets(pv, pnext, ux, uy, bx0, by0, bx1, by1, seg, s, e, comp, cs, ce):
    """Does the part translated by (ux, uy) (its box bx0..by1) meet the piece seg[s:e]?"""
    for i in range(len(pv)):
        j = pnext[i]
        ax, ay = pv[i, 0] + ux, pv[i, 1] + uy
        bx, by = pv[j, 0] + ux, pv[j, 1] + uy
        lx, hx = min(ax, bx), max(ax, bx)
        ly, hy = min(ay, by), max(ay, by)
        for k in range(s, e):
            cx, cy, dx, dy = seg[k, 0], seg[k, 1], seg[k, 2], seg[k, 3]
            if max(cx, dx) < lx or min(cx, dx) > hx or max(cy, dy) < ly or min(cy, dy) > hy:
                continue
            if _segments_meet(ax, ay, bx, by, cx, cy, dx, dy):
                return True
    # no edges meet: one inside the other, or apart
    if _inside_segments(pv[0, 0] + ux, pv[0, 1] + uy, seg, s, e):
        return True
    for c in range(cs, ce):
        px, py = comp[c, 0], comp[c, 1]
        if bx0 <= px <= bx1 and by0 <= py <= by1 and _inside_part(px, py, pv, pnext, ux, uy):
            return True
    return False


@numba.njit(cache=True, nogil=True)
def meets_any(pv, pnext, pbox, us, box, maxw, seg, estart, eend, comp, cstart, cend, ok):
    n = len(box)
    for k in range(len(us)):
        if not ok[k]:
            continue
        ux, uy = us[k, 0], us[k, 1]
        bx0, by0, bx1, by1 = pbox[0] + ux, pbox[1] + uy, pbox[2] + ux, pbox[3] + uy
        # pieces sorted by least x: those that can reach the part start at least x >= bx0 - maxw
        # (less a few units in the last place, which the subtraction may have rounded away)
        lo = np.searchsorted(box[:, 0], (bx0 - maxw) - 1e-15 * (abs(bx0) + maxw))
        for p in range(lo, n):
            if box[p, 0] > bx1:
                break
            if box[p, 2] < bx0 or box[p, 1] > by1 or box[p, 3] < by0:
                continue
            if _meets(pv, pnext, ux, uy, bx0, by0, bx1, by1, seg, estart[p], eend[p], comp, cstart[p],
                      cend[p]):
                ok[k] = False
                break
