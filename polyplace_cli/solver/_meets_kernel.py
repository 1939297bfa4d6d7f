"""The compiled loops of meets.py (imported by its thread: numba's import alone is 0.2 s)."""

from __future__ import annotations

import numba
import numpy as np


#: a bound on the rounding of the orientation determinant, relative to its two products: Shewchuk's
#: ccwerrboundA is (3 + 16 eps) eps = 3.3e-16; GEOS's filter (CGAlgorithmsDD) takes 1e-15, as here
ERR = 1e-15

NO, YES, UNSURE = 0, 1, 2


@numba.njit(cache=True, nogil=True, inline="always")
def _orient(ax, ay, bx, by, cx, cy):
    """The sign of the turn a -> b -> c (+1 left, -1 right, 0 collinear) where the doubles certainly
    give it, else UNSURE. Collinear is certain when each product has a factor exactly zero (a
    difference of doubles is zero exactly when they are equal): the axis-parallel contacts."""
    left = (bx - ax) * (cy - ay)
    right = (by - ay) * (cx - ax)
    det = left - right
    bound = ERR * (abs(left) + abs(right))
    if det > bound:
        return 1
    if det < -bound:
        return -1
    if (bx == ax or cy == ay) and (by == ay or cx == ax):
        return 0
    return UNSURE


@numba.njit(cache=True, nogil=True)
def _segments_meet(ax, ay, bx, by, cx, cy, dx, dy):
    """Do the closed segments ab and cd meet? YES, NO, or UNSURE when an orientation is too near to tell."""
    o1 = _orient(ax, ay, bx, by, cx, cy)
    o2 = _orient(ax, ay, bx, by, dx, dy)
    if o1 != 0 and o1 != UNSURE and o1 == o2:
        return NO  # c and d strictly on one side of ab
    o3 = _orient(cx, cy, dx, dy, ax, ay)
    o4 = _orient(cx, cy, dx, dy, bx, by)
    if o3 != 0 and o3 != UNSURE and o3 == o4:
        return NO
    if o1 == UNSURE or o2 == UNSURE or o3 == UNSURE or o4 == UNSURE:
        return UNSURE  # within rounding of touching: shapely decides
    if o1 != 0 and o2 != 0 and o3 != 0 and o4 != 0:
        return YES  # each pair strictly on both sides: a proper crossing
    # exactly collinear somewhere: meeting when an end lies on the other segment (its box)
    if o1 == 0 and min(ax, bx) <= cx <= max(ax, bx) and min(ay, by) <= cy <= max(ay, by):
        return YES
    if o2 == 0 and min(ax, bx) <= dx <= max(ax, bx) and min(ay, by) <= dy <= max(ay, by):
        return YES
    if o3 == 0 and min(cx, dx) <= ax <= max(cx, dx) and min(cy, dy) <= ay <= max(cy, dy):
        return YES
    if o4 == 0 and min(cx, dx) <= bx <= max(cx, dx) and min(cy, dy) <= by <= max(cy, dy):
        return YES
    return NO


@numba.njit(cache=True, nogil=True, inline="always")
def _crosses(px, py, x0, y0, x1, y1):
    """Does the edge (x0, y0)-(x1, y1) cross the ray from (px, py) to +x (the even-odd rule's step)?
    YES, NO, or UNSURE when the point is within rounding of the edge's line."""
    if (y0 > py) == (y1 > py):
        return NO
    o = _orient(x0, y0, x1, y1, px, py)  # left of an upward edge, right of a downward one: crossed
    if o == 0 or o == UNSURE:
        return UNSURE  # on the edge or near it (unreached on the edge: the edges met first)
    return YES if (o > 0) == (y1 > y0) else NO


@numba.njit(cache=True, nogil=True)
def _inside_segments(px, py, seg, s, e):
    """Even-odd: is (px, py) inside the rings whose edges are seg[s:e]? YES, NO or UNSURE."""
    inside = False
    for i in range(s, e):
        c = _crosses(px, py, seg[i, 0], seg[i, 1], seg[i, 2], seg[i, 3])
        if c == UNSURE:
            return UNSURE
        if c == YES:
            inside = not inside
    return YES if inside else NO


@numba.njit(cache=True, nogil=True)
def _inside_part(px, py, pv, pnext, ux, uy):
    """Even-odd: is (px, py) inside the part translated by (ux, uy)? YES, NO or UNSURE."""
    inside = False
    for i in range(len(pv)):
        j = pnext[i]
        c = _crosses(px, py, pv[i, 0] + ux, pv[i, 1] + uy, pv[j, 0] + ux, pv[j, 1] + uy)
        if c == UNSURE:
            return UNSURE
        if c == YES:
            inside = not inside
    return YES if inside else NO


@numba.njit(cache=True, nogil=True)
def _meets(pv, pnext, ux, uy, bx0, by0, bx1, by1, seg, s, e, comp, cs, ce):
    """Does the part translated by (ux, uy) (its box bx0..by1) meet the piece seg[s:e]? YES, NO or UNSURE."""
    unsure = False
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
            m = _segments_meet(ax, ay, bx, by, cx, cy, dx, dy)
            if m == YES:
                return YES
            if m == UNSURE:
                unsure = True
    if unsure:
        return UNSURE  # no edges certainly meet, some may: containment says nothing then
    # no edges meet: one inside the other, or apart
    m = _inside_segments(pv[0, 0] + ux, pv[0, 1] + uy, seg, s, e)
    if m != NO:
        return m
    for c in range(cs, ce):
        px, py = comp[c, 0], comp[c, 1]
        if bx0 <= px <= bx1 and by0 <= py <= by1:
            m = _inside_part(px, py, pv, pnext, ux, uy)
            if m != NO:
                return m
    return NO


@numba.njit(cache=True, nogil=True)
def meets_any(pv, pnext, pbox, us, box, maxw, seg, estart, eend, comp, cstart, cend, ok, unsure):
    """``ok[k]`` False where the part translated by ``us[k]`` certainly meets a piece; ``unsure[k]``
    True where it certainly meets none it was tested against but may meet one (the caller asks shapely).
    Returns how many are unsure."""
    n = len(box)
    count = 0
    for k in range(len(us)):
        if not ok[k]:
            continue
        ux, uy = us[k, 0], us[k, 1]
        bx0, by0, bx1, by1 = pbox[0] + ux, pbox[1] + uy, pbox[2] + ux, pbox[3] + uy
        # pieces sorted by least x: those that can reach the part start at least x >= bx0 - maxw
        # (less a few units in the last place, which the subtraction may have rounded away)
        lo = np.searchsorted(box[:, 0], (bx0 - maxw) - 1e-15 * (abs(bx0) + maxw))
        maybe = False
        for p in range(lo, n):
            if box[p, 0] > bx1:
                break
            if box[p, 2] < bx0 or box[p, 1] > by1 or box[p, 3] < by0:
                continue
            m = _meets(pv, pnext, ux, uy, bx0, by0, bx1, by1, seg, estart[p], eend[p], comp, cstart[p], cend[p])
            if m == YES:
                ok[k] = False
                maybe = False
                break
            if m == UNSURE:
                maybe = True
        if maybe:
            unsure[k] = True
            count += 1
    return count


@numba.njit(cache=True, nogil=True, inline="always")
def _to_point(px, py, ax, ay):
    dx = px - ax
    dy = py - ay
    return np.sqrt(dx * dx + dy * dy)


@numba.njit(cache=True, nogil=True, inline="always")
def _to_segment(px, py, ax, ay, bx, by):
    """The distance from (px, py) to the segment a-b by GEOS's formula (Distance::pointToSegment:
    the projection's ratio r, then |s| L), operation for operation, so the same double."""
    if ax == bx and ay == by:
        return _to_point(px, py, ax, ay)
    len2 = (bx - ax) * (bx - ax) + (by - ay) * (by - ay)
    r = ((px - ax) * (bx - ax) + (py - ay) * (by - ay)) / len2
    if r <= 0.0:
        return _to_point(px, py, ax, ay)
    if r >= 1.0:
        return _to_point(px, py, bx, by)
    s = ((ay - py) * (bx - ax) - (ax - px) * (by - ay)) / len2
    return abs(s) * np.sqrt(len2)


@numba.njit(cache=True, nogil=True)
def distances(px, py, box, seg, estart, eend, out, unsure, stop):
    """``out[k]`` lowered to the distance from point k to the nearest piece (0 inside one), as
    GEOS measures it: 0 in a piece's material (even-odd over its rings), else the least distance
    to its edges. ``unsure[k]`` True where the even-odd rule is too near a piece's edge to tell (the
    point within rounding of it; the caller asks shapely). Returns how many are unsure.

    Pieces are walked until the distance found is below ``stop[k]`` (0: to the end): then it is
    some value under ``stop[k]``, not the least. ``out[k]`` on entry caps the answer (inf: none):
    pieces farther than it are not walked."""
    n = len(box)
    count = 0
    for k in range(len(px)):
        x, y = px[k], py[k]
        best = out[k]
        enough = stop[k]
        undecided = False
        for p in range(n):
            if best == 0.0 or best < enough:
                break
            gx = max(box[p, 0] - x, x - box[p, 2], 0.0)
            gy = max(box[p, 1] - y, y - box[p, 3], 0.0)
            inbox = gx == 0.0 and gy == 0.0
            # the box's distance is a lower bound of the piece's: a piece clearly farther is skipped
            # (by a margin past rounding, so that the least computed distance is never skipped)
            if not inbox and np.sqrt(gx * gx + gy * gy) > best * (1.0 + 1e-9):
                continue
            inside = False
            near = False
            for i in range(estart[p], eend[p]):
                ax, ay, bx, by = seg[i, 0], seg[i, 1], seg[i, 2], seg[i, 3]
                d = _to_segment(x, y, ax, ay, bx, by)
                if d < best:
                    best = d
                    if best < enough:
                        break  # below the stop: inside or not, the answer is under it
                if inbox:
                    c = _crosses(x, y, ax, ay, bx, by)
                    if c == UNSURE:
                        near = True
                    elif c == YES:
                        inside = not inside
            if best < enough:
                break
            if inbox and not near and inside:
                best = 0.0
            elif near:
                undecided = True
        out[k] = best
        if undecided and best > 0.0 and not best < enough:
            unsure[k] = True
            count += 1
    return count
