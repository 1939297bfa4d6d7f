"""A cross-section of the rotational free space at one angle, as a FreeSpaceSlice (ALGORITHM.md §4).

Each face containing θ gives one segment of the boundary of P_θ (a contact
region piece). The slice is assembled from them the way the fixed-angle
solver assembles its contact regions: ends welded, the segments noded and
polygonized, each cell kept where a point inside it is feasible (2-D
pieces), the remaining feasible segments kept as exact-fit segments (1-D) and
isolated free points as exact-fit points (0-D). The same AllowedRegion
decides feasibility, so a slice and the fixed-angle answer can be compared
piece by piece.
"""

from __future__ import annotations

import numpy as np
import shapely

from ..geometry import Shape, Tolerance
from .feasibility import AllowedRegion
from .rotation_types import Face
from .types import FreeSegment, FreeSpaceSlice, FreeVertex, Region
from .weld import weld

__all__ = ["assemble_slice", "POINT_TOLERANCES"]

#: a cross-section shorter than this many position tolerances is an exact-fit point
POINT_TOLERANCES = 16.0


def assemble_slice(theta: float, faces: list[Face], part: Shape, allowed: AllowedRegion, tol: Tolerance) -> FreeSpaceSlice:
    """The feasible free space at ``theta`` from the feasible faces whose angle range holds it."""
    out = FreeSpaceSlice(angle=theta)
    ptol = tol.position
    live = [f for f in faces if f.feasible and f.contains_angle(theta, tol.angle)]
    if not any(f.contains_angle(theta, tol.angle) for f in faces):
        return out
    ends = np.array([np.concatenate(f.segment(theta)) for f in live]).reshape(-1, 4)
    p0, p1 = ends[:, :2], ends[:, 2:]
    welded, _ = weld(np.concatenate([p0, p1]), 8 * ptol)
    p0, p1 = welded[: len(live)], welded[len(live):]
    seglen = np.hypot(*(p1 - p0).T)
    is_pt = seglen <= POINT_TOLERANCES * ptol

    # 2-D: cells of the arrangement whose inside is feasible
    kept = []
    lines = shapely.linestrings(np.stack([p0[~is_pt], p1[~is_pt]], axis=1)) if (~is_pt).any() else []
    noded_parts = np.zeros(0, dtype=object)
    if len(lines):
        noded = shapely.node(shapely.multilinestrings(lines))
        noded_parts = shapely.get_parts(noded)
        polys = shapely.get_parts(shapely.polygonize(noded_parts))
        if len(polys):
            reps = shapely.get_coordinates(shapely.point_on_surface(polys))
            ok = allowed.contains(part, theta, reps)
            kept = [p for p, good in zip(polys, ok) if good and p.area > ptol * ptol]
    regions_geom = shapely.union_all(kept) if kept else shapely.Polygon()
    for poly in shapely.get_parts(regions_geom):
        if poly.is_empty or poly.geom_type != "Polygon":
            continue
        poly = shapely.orient_polygons(poly)
        out.regions.append(Region(np.asarray(poly.exterior.coords)[:-1],
                                  tuple(np.asarray(r.coords)[:-1] for r in poly.interiors)))
    covered = shapely.buffer(regions_geom, 4 * ptol) if kept else None
    if covered is not None:
        shapely.prepare(covered)

    # 1-D: face segments off every region, split where a parallelogram side is met, feasible runs kept
    pieces = []
    for f in faces:
        if not f.contains_angle(theta, tol.angle):
            continue
        a, b = f.segment(theta)
        if np.hypot(*(b - a)) <= POINT_TOLERANCES * ptol:
            continue
        m = 0.5 * (a + b)
        if covered is not None and shapely.contains_xy(covered, m[0], m[1]):
            continue
        lo = float(np.clip(f.low.value(theta), 0.0, 1.0))
        hi = float(np.clip(f.up.value(theta), 0.0, 1.0))
        xs = np.unique(np.concatenate([[lo], f.breakpoints(theta), [hi]]))
        mids = f.position(theta, 0.5 * (xs[:-1] + xs[1:]))
        ok = allowed.contains(part, theta, mids)
        start = None
        for i, good in enumerate(ok):
            if good and start is None:
                start = xs[i]
            if not good and start is not None:
                pieces.append((f.position(theta, start), f.position(theta, xs[i])))
                start = None
        if start is not None:
            pieces.append((f.position(theta, start), f.position(theta, xs[-1])))
    pieces = [(a, b) for a, b in pieces if np.hypot(*(b - a)) > POINT_TOLERANCES * ptol]
    if pieces:
        merged = shapely.line_merge(shapely.union_all(shapely.linestrings(np.array(pieces))))
        for line in shapely.get_parts(merged):
            c = np.asarray(shapely.simplify(line, ptol).coords)
            for a, b in zip(c[:-1], c[1:]):
                if np.hypot(*(b - a)) > POINT_TOLERANCES * ptol:
                    out.segments.append(FreeSegment((float(a[0]), float(a[1])), (float(b[0]), float(b[1]))))
    seg_geom = None
    if out.segments:
        seg_geom = shapely.buffer(shapely.multilinestrings([np.array([s.start, s.end]) for s in out.segments]), 4 * ptol)
        shapely.prepare(seg_geom)

    # vertices: segment ends (double contacts) on a feasible piece; 0-D: isolated feasible points
    seen: list[tuple[np.ndarray, set]] = []
    # every face end at θ is a double contact; those of infeasible faces may still be exact fits
    # (with collinear edges a free placement can be feasible at one end of a face only)
    near = [f for f in faces if f.contains_angle(theta, tol.angle)]
    ends_all = np.array([np.concatenate(f.segment(theta)) for f in near])
    q0, q1 = ends_all[:, :2], ends_all[:, 2:]
    snap = np.concatenate([p0, p1])
    cand = np.concatenate([q0, q1])
    # the welded ends of the feasible faces stand for their unwelded originals
    index_live = {id(f): i for i, f in enumerate(live)}
    for k, f in enumerate(near):
        i = index_live.get(id(f))
        if i is not None:
            cand[k] = snap[i]
            cand[len(near) + k] = snap[len(live) + i]
    owners = list(range(len(near))) * 2
    which_end = [0] * len(near) + [1] * len(near)
    live = near
    on = np.zeros(len(cand), dtype=bool)
    if covered is not None:
        on |= shapely.contains_xy(covered, cand[:, 0], cand[:, 1])
    if seg_geom is not None:
        on |= shapely.contains_xy(seg_geom, cand[:, 0], cand[:, 1])
    iso = np.zeros(len(cand), dtype=bool)
    if (~on).any():
        iso[~on] = allowed.contains(part, theta, cand[~on])
    points_idx = set()
    for i in np.flatnonzero(on | iso):
        f = live[owners[i]]
        curve = f.low if which_end[i] == 0 else f.up
        contacts = {f.contact} | ({curve.contact} if curve.contact is not None else set())
        for k, (q, cs) in enumerate(seen):
            if np.hypot(*(q - cand[i])) <= 8 * ptol:
                cs.update(contacts)
                if iso[i]:
                    points_idx.add(k)
                break
        else:
            seen.append((cand[i], contacts))
            if iso[i]:
                points_idx.add(len(seen) - 1)
    key = lambda c: (c.kind.value, c.part_ring, c.part_index, c.obstacle_ring, c.obstacle_index)  # noqa: E731
    for k, (q, cs) in enumerate(seen):
        fv = FreeVertex(float(q[0]), float(q[1]), tuple(sorted(cs, key=key)), theta)
        out.vertices.append(fv)
        if k in points_idx:
            out.points.append(fv)
    return out
