"""Chains: open curves joined where their ends meet, and the faces they enclose.

Ends closer than the gap tolerance are moved onto their mean; the noded
linework is cut into faces by ``shapely.polygonize`` (where pieces meet in
junctions every face is a ring: cutting along all lines gives those pieces);
what stays open is closed when one small gap explains it, else reported.
"""

from __future__ import annotations

import numpy as np
import shapely
from shapely.geometry import LineString, Point, Polygon

from .rings import Curve, Ring, flatten, fmt, shoelace2

__all__ = ["ChainReader", "face_area"]


def face_area(shell: Polygon, arcs: list) -> float | None:
    """The true area of a face of the chains: its polygon's plus what each curved piece adds to its chords.

    A piece is found on the face's ring by an inner vertex of its flattening
    (those are never moved by closing gaps; every curved piece has one, as
    it is flattened into at least two chords).
    """
    ring = np.asarray(shell.exterior.coords)[:-1]
    index = {(float(x), float(y)): k for k, (x, y) in enumerate(ring)}
    n = len(ring)
    area2 = shoelace2(np.vstack([ring, ring[:1]]))
    for q, integral in arcs:
        if len(q) < 3:
            continue
        k = index.get((float(q[1][0]), float(q[1][1])))
        if k is None:
            continue
        nxt = ring[(k + 1) % n]
        forward = np.hypot(*(nxt - q[2])) <= np.hypot(*(nxt - q[0]))
        extra = integral - shoelace2(q)
        area2 += extra if forward else -extra
    return abs(area2) / 2


class ChainReader:
    """The chain half of the assembler: needs ``self.tol``, ``self.gap``, ``self.where``, ``self.report``, ``self.bands``."""

    def _snap_ends(self, open_curves: list[tuple[Curve, np.ndarray]]) -> None:
        """Move chain ends that lie within the gap tolerance onto their common mean."""
        if not open_curves:
            return
        ends = np.array([q for _, pts in open_curves for q in (pts[0], pts[-1])])
        tree = shapely.STRtree(shapely.points(ends))
        pairs = tree.query(shapely.points(ends), predicate="dwithin", distance=self.gap)
        parent = list(range(len(ends)))

        def find(i: int) -> int:
            while parent[i] != i:
                parent[i] = parent[parent[i]]
                i = parent[i]
            return i

        for a, b in zip(*pairs):
            ra, rb = find(int(a)), find(int(b))
            if ra != rb:
                parent[max(ra, rb)] = min(ra, rb)
        groups: dict[int, list[int]] = {}
        for i in range(len(ends)):
            groups.setdefault(find(i), []).append(i)
        worst, where, closed = 0.0, None, 0
        for idx in groups.values():
            if len(idx) < 2:
                continue
            mean = ends[idx].mean(axis=0)
            spread = float(np.max(np.hypot(*(ends[idx] - mean).T))) * 2
            if spread > 0:
                closed += 1
                if spread > worst:
                    worst, where = spread, mean
            for i in idx:
                _, pts = open_curves[i // 2]
                pts[0 if i % 2 == 0 else -1] = mean
        if closed and worst > 1e-9 * max(1.0, float(np.abs(ends).max())):
            self.report.repair(f"{self.where}: closed {closed} gap(s) between pieces, the widest "
                               f"{worst:.3g} at {fmt(where)}")

    def _chain_rings(self, open_curves: list[Curve]) -> list[Ring]:
        if not open_curves:
            return []
        flat = []
        arcs = []  # (polyline, exact integral) of every curved piece of the chains
        for c in open_curves:
            f = flatten(c, self.tol, self.bands)
            flat.append((c, f.pts, f.bands))
            arcs += [(q, integral) for q, integral, _ in f.arcs]
        self._snap_ends([(c, pts) for c, pts, _ in flat])
        lines = [LineString(pts) for _, pts, _ in flat if len(pts) >= 2 and LineString(pts).length > 0]
        if not lines:
            return []
        noded = shapely.union_all(shapely.MultiLineString(lines) if len(lines) > 1 else lines[0])
        faces, cuts, dangles, invalid = shapely.polygonize_full([noded])
        rings = []
        mids = shapely.points([pts[len(pts) // 2] if len(pts) > 2 else (pts[0] + pts[-1]) / 2
                               for _, pts, _ in flat])
        face_list = [f for f in getattr(faces, "geoms", []) if f.area > 0]
        for f in face_list:
            shell = Polygon(f.exterior)
            if shell.area <= self.gap * shell.length * 0.5:
                self.report.skip("sliver", "face thinner than the gap tolerance between pieces")
                continue
            near = np.nonzero(shapely.dwithin(mids, shell.exterior, self.gap * 2 + 1e-12))[0]
            members = [flat[i] for i in near]
            rings.append(Ring(shell, [m[0].label for m in members][:6], set().union(*(m[0].specs for m in members)),
                               [q for m in members for q in m[2]], members[0][0].group if members else "",
                               all(m[0].fallback for m in members) if members else False,
                               exact=face_area(shell, arcs)))
        leftovers = [g for coll in (cuts, dangles, invalid) for g in getattr(coll, "geoms", []) if g.length > 0]
        if leftovers:
            rings.extend(self._close_or_report(leftovers, flat, mids))
        return rings

    def _close_or_report(self, leftovers, flat, mids) -> list[Ring]:
        """Open chains: closed when the gap is small against the chain (unambiguous), else reported."""
        merged = shapely.line_merge(shapely.union_all(leftovers))
        lines_all = np.array([LineString(pts) if len(pts) >= 2 else LineString([pts[0], pts[0]])
                              for _, pts, _ in flat])
        out = []
        for chain in getattr(merged, "geoms", [merged]):
            if chain.is_empty or chain.length <= 0:
                continue
            a, b = np.array(chain.coords[0]), np.array(chain.coords[-1])
            near = [i for i in np.nonzero(shapely.dwithin(lines_all, chain, self.gap * 2 + 1e-12))[0]
                    if chain.buffer(self.gap * 2 + 1e-12).covers(shapely.get_point(lines_all[i], 0))
                    or chain.buffer(self.gap * 2 + 1e-12).covers(shapely.get_point(lines_all[i], -1))]
            labels = [flat[i][0].label for i in near]
            gapw = float(np.hypot(*(a - b)))
            if chain.is_ring or (len(chain.coords) >= 4 and 0 < gapw <= 0.01 * chain.length
                                  and not self._other_ends_near(a, b, leftovers, chain)):
                poly = Polygon(chain.coords)
                if poly.is_valid and poly.area > self.gap * chain.length:
                    if gapw > 0:
                        self.report.repair(f"{self.where}: closed an open chain of {len(labels)} piece(s) "
                                           f"({', '.join(labels[:3])}) across a gap of {gapw:.3g} from "
                                           f"{fmt(a)} to {fmt(b)}")
                    else:
                        self.report.warn(f"{self.where}: read a closed chain of {len(labels)} piece(s) "
                                         f"({', '.join(labels[:3])}) that is not a face of the others, at {fmt(a)}")
                    out.append(Ring(poly, labels[:6], set().union(*(flat[i][0].specs for i in near)),
                                     [q for i in near for q in flat[i][2]],
                                     flat[near[0]][0].group if len(near) else ""))
                    continue
            self.report.skip("open chain", "not closed: left out")
            self.report.warn(f"{self.where}: left out an open chain of {len(labels)} piece(s) "
                             f"({', '.join(labels[:3])}{', …' if len(labels) > 3 else ''}) from {fmt(a)} "
                             f"to {fmt(b)}, gap {gapw:.3g}")
        return out

    @staticmethod
    def _other_ends_near(a, b, leftovers, chain) -> bool:
        r = float(np.hypot(*(a - b)))
        for g in leftovers:
            for p in (g.coords[0], g.coords[-1]):
                p = np.array(p)
                if g.equals(chain):
                    continue
                if min(np.hypot(*(p - a)), np.hypot(*(p - b))) < r * 0.999 and not chain.distance(Point(p)) < 1e-12:
                    return True
        return False

    # -- nesting -----------------------------------------------------------------
