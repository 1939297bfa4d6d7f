"""Curve pieces and their flattening with a proven chord error.

Every piece flattens to a polyline whose vertices lie on the curve and whose
chords stay within ``tol`` of it. The bounds are analytic, not sampled:

- circular arc of radius r: the sagitta r(1 - cos(Δ/2)) ≤ tol;
- any C² curve c(s) sampled uniformly with step h: the chord deviates from
  the curve by at most h²/8 · max|c''| (the interpolation error of a line),
  with max|c''| ≤ major axis for an ellipse in its parameter, and
  ≤ d(d-1) · max|ΔΔP| for a Bézier of degree d with control points P;
- a non-rational B-spline is split into its Bézier pieces first; a rational
  one falls back to ezdxf's adaptive flattening at tol/4 (no proof there).

The conservative nesting polygon of ``contours`` relies on these bounds.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

from .native import EntitySpec, Unsupported

__all__ = ["Piece", "Line", "Arc", "EllipseArc", "Bezier", "SplinePiece", "pieces_of", "MAX_SEGMENTS"]

#: a ceiling on the segments of one piece, against absurd tolerances (a 20 km circle at 0.05 mm);
#: where it binds, arcs stay conservative through their tangent triangles and Béziers widen their band
MAX_SEGMENTS = 4096
_TAU = 2.0 * math.pi


def _count(n: float) -> int:
    if not math.isfinite(n):
        return MAX_SEGMENTS
    return int(min(MAX_SEGMENTS, max(1, math.ceil(n - 1e-12))))


class Piece:
    """A curve from ``start`` to ``end``; ``curved`` is False only for straight lines."""

    curved = True
    start: np.ndarray
    end: np.ndarray

    def flatten(self, tol: float) -> np.ndarray:  # pragma: no cover - abstract
        raise NotImplementedError

    def integral(self) -> float:
        """∫ x dy - y dx along the piece, exactly (twice the signed area it sweeps about the origin)."""
        raise NotImplementedError

    def band(self, pts: np.ndarray, tol: float):
        """A region that holds the curve between the vertices ``pts`` of its flattening.

        Default: the chords widened by ``tol`` (flat ends: a stretch of curve
        between two vertices projects onto its chord).
        """
        from shapely.geometry import LineString

        return LineString(pts).buffer(tol, cap_style="flat", join_style="mitre", mitre_limit=4.0)


def _tangent_band(pts: np.ndarray, tangents: np.ndarray):
    """The triangles (p_i, t_i, p_i+1), t_i where the tangents at p_i and p_i+1 meet.

    A convex stretch of curve turning less than a half turn lies in its
    triangle, so the band is exact at the vertices: a straight edge that
    meets an arc tangentially stays exact.
    """
    import shapely

    p, q = pts[:-1], pts[1:]
    u, v = tangents[:-1], tangents[1:]
    det = -u[:, 0] * v[:, 1] + u[:, 1] * v[:, 0]
    ok = np.abs(det) > 1e-15 * np.hypot(u[:, 0], u[:, 1]) * np.hypot(v[:, 0], v[:, 1])
    d = q - p
    s = np.where(ok, (-d[:, 0] * v[:, 1] + d[:, 1] * v[:, 0]) / np.where(ok, det, 1.0), 0.0)
    t = p + s[:, None] * u
    tri = np.stack([p, t, q, p], axis=1)[ok]
    if not len(tri):
        return shapely.Polygon()
    polys = shapely.polygons(tri)
    polys = polys[shapely.area(polys) > 0]
    return shapely.MultiPolygon(list(polys)) if len(polys) else shapely.Polygon()


@dataclass
class Line(Piece):
    start: np.ndarray
    end: np.ndarray
    curved = False

    def flatten(self, tol: float) -> np.ndarray:
        return np.array([self.start, self.end], dtype=float)

    def integral(self) -> float:
        return float(self.start[0] * self.end[1] - self.end[0] * self.start[1])


@dataclass
class Arc(Piece):
    """A circular arc from angle ``a0`` over the signed ``sweep`` (CCW positive), radians."""

    center: np.ndarray
    radius: float
    a0: float
    sweep: float

    def __post_init__(self) -> None:
        c = np.asarray(self.center, dtype=float)[:2]
        self.center = c
        self.start = c + self.radius * np.array([math.cos(self.a0), math.sin(self.a0)])
        a1 = self.a0 + self.sweep
        self.end = c + self.radius * np.array([math.cos(a1), math.sin(a1)])
        if abs(abs(self.sweep) - _TAU) < 1e-12:
            self.end = self.start.copy()

    def flatten(self, tol: float) -> np.ndarray:
        r = self.radius
        if tol >= r:
            step = math.pi / 2
        else:
            step = 2.0 * math.acos(1.0 - tol / r)
        # at least two chords, so that every curved piece has an inner vertex (contours finds it by that)
        n = max(_count(abs(self.sweep) / step), 3 if abs(self.sweep) > math.pi else 2)
        a = self.a0 + self.sweep * np.linspace(0.0, 1.0, n + 1)
        pts = self.center + r * np.column_stack((np.cos(a), np.sin(a)))
        pts[0], pts[-1] = self.start, self.end
        return pts

    def band(self, pts: np.ndarray, tol: float):
        d = pts - self.center
        return _tangent_band(pts, np.column_stack((-d[:, 1], d[:, 0])))

    def integral(self) -> float:
        r, (cx, cy) = self.radius, self.center
        a0, a1 = self.a0, self.a0 + self.sweep
        return float(r * cx * (math.sin(a1) - math.sin(a0)) - r * cy * (math.cos(a1) - math.cos(a0))
                     + r * r * self.sweep)


@dataclass
class EllipseArc(Piece):
    """A DXF ellipse arc: centre, major axis vector, ratio ≤ 1, params t0 → t0 + sweep (CCW)."""

    center: np.ndarray
    major: np.ndarray
    ratio: float
    t0: float
    sweep: float

    def __post_init__(self) -> None:
        self.center = np.asarray(self.center, dtype=float)[:2]
        self.major = np.asarray(self.major, dtype=float)[:2]
        self.minor = self.ratio * np.array([-self.major[1], self.major[0]])
        self.start = self._at(np.array([self.t0]))[0]
        self.end = self._at(np.array([self.t0 + self.sweep]))[0]
        if abs(abs(self.sweep) - _TAU) < 1e-12:
            self.end = self.start.copy()

    def _at(self, t: np.ndarray) -> np.ndarray:
        return self.center + np.outer(np.cos(t), self.major) + np.outer(np.sin(t), self.minor)

    def flatten(self, tol: float) -> np.ndarray:
        big = max(float(np.hypot(*self.major)), float(np.hypot(*self.minor)))
        step = math.sqrt(8.0 * tol / big) if big > 0 else math.pi
        step = min(step, math.pi / 2)
        n = max(_count(abs(self.sweep) / step), 3 if abs(self.sweep) > math.pi else 2)
        pts = self._at(self.t0 + self.sweep * np.linspace(0.0, 1.0, n + 1))
        pts[0], pts[-1] = self.start, self.end
        return pts

    def band(self, pts: np.ndarray, tol: float):
        # the parameter of each vertex, from the ellipse's own axes
        d = pts - self.center
        M = np.column_stack((self.major, self.minor))
        cs = np.linalg.solve(M, d.T)
        t = np.arctan2(cs[1], cs[0])
        tang = np.outer(-np.sin(t), self.major) + np.outer(np.cos(t), self.minor)
        return _tangent_band(pts, tang)

    def integral(self) -> float:
        c, M, N = self.center, self.major, self.minor
        p0, p1 = self._at(np.array([self.t0, self.t0 + self.sweep]))
        d = p1 - p0
        return float(c[0] * d[1] - c[1] * d[0] + (M[0] * N[1] - M[1] * N[0]) * self.sweep)


@functools.lru_cache(maxsize=32)
def _gauss(n: int):
    return np.polynomial.legendre.leggauss(n)


def _bernstein(points: np.ndarray, t: np.ndarray) -> np.ndarray:
    d = len(points) - 1
    out = np.zeros((len(t), 2))
    for i, p in enumerate(points):
        out += np.outer(math.comb(d, i) * (1 - t) ** (d - i) * t**i, p)
    return out


@dataclass
class Bezier(Piece):
    """A Bézier curve of any degree ≥ 1 by its control points."""

    points: np.ndarray

    def __post_init__(self) -> None:
        self.points = np.asarray(self.points, dtype=float)[:, :2]
        self.start = self.points[0].copy()
        self.end = self.points[-1].copy()
        d = len(self.points) - 1
        self.curved = d >= 2 and not _collinear(self.points)

    def flatten(self, tol: float) -> np.ndarray:
        p = self.points
        d = len(p) - 1
        if not self.curved:
            return np.array([self.start, self.end])
        dd = p[:-2] - 2 * p[1:-1] + p[2:]
        m = d * (d - 1) * float(np.hypot(dd[:, 0], dd[:, 1]).max())
        n = max(2, _count(math.sqrt(m / (8.0 * tol)))) if m > 0 else 2
        pts = _bernstein(p, np.linspace(0.0, 1.0, n + 1))
        pts[0], pts[-1] = self.start, self.end
        return pts

    def band(self, pts: np.ndarray, tol: float):
        """The chords widened by the proven deviation of this flattening (more than tol if capped)."""
        from shapely.geometry import LineString

        p = self.points
        d = len(p) - 1
        n = max(1, len(pts) - 1)
        dd = p[:-2] - 2 * p[1:-1] + p[2:] if d >= 2 else np.zeros((1, 2))
        dev = d * (d - 1) * float(np.hypot(dd[:, 0], dd[:, 1]).max()) / (8.0 * n * n)
        return LineString(pts).buffer(max(tol, dev), cap_style="flat", join_style="mitre", mitre_limit=4.0)

    def integral(self) -> float:
        # x y' - y x' is a polynomial of degree 2d - 1: Gauss-Legendre with d + 1 nodes is exact
        p = self.points
        d = len(p) - 1
        if d < 2:
            return float(p[0][0] * p[-1][1] - p[-1][0] * p[0][1])
        x, w = _gauss(d + 1)
        t = (x + 1) / 2
        b = _bernstein(p, t)
        db = d * _bernstein(p[1:] - p[:-1], t)
        return float(np.sum(w * (b[:, 0] * db[:, 1] - b[:, 1] * db[:, 0])) / 2)


def _collinear(p: np.ndarray) -> bool:
    """True when every control point lies on the segment start-end (a straight Bézier)."""
    a, b = p[0], p[-1]
    ab = b - a
    L = float(np.hypot(*ab))
    if L == 0:
        return False
    rel = p - a
    cross = np.abs(ab[0] * rel[:, 1] - ab[1] * rel[:, 0]) / L
    along = (rel @ ab) / (L * L)
    return bool(cross.max() <= 1e-12 * L and along.min() >= -1e-12 and along.max() <= 1 + 1e-12)


class SplinePiece(Piece):
    """A DXF SPLINE by its ezdxf construction tool."""

    def __init__(self, tool) -> None:
        self.tool = tool
        cps = np.asarray([(p[0], p[1]) for p in tool.control_points], dtype=float)
        self.start = np.asarray(tool.point(tool.max_t * 0.0), dtype=float)[:2]
        self.end = np.asarray(tool.point(tool.max_t), dtype=float)[:2]
        self._beziers = None
        if not tool.is_rational:
            try:
                self._beziers = [Bezier(np.asarray([(q[0], q[1]) for q in b]))
                                 for b in tool.bezier_decomposition()]
            except Exception:  # noqa: BLE001 - ezdxf raises on unclamped knots and the like
                self._beziers = None
        self.curved = not (len(cps) == 2 or (len(cps) > 2 and _collinear(cps)))

    def band(self, pts: np.ndarray, tol: float):
        if not self._beziers:
            return super().band(pts, tol)
        import shapely

        # the flattening is the Béziers' flattenings end to end: band each on its own stretch
        if np.hypot(*(pts[0] - self.end)) < np.hypot(*(pts[0] - self.start)):
            pts = pts[::-1]  # the ring runs this piece backwards
        out, k = [], 0
        for b in self._beziers:
            q = b.flatten(tol)
            out.append(b.band(pts[k:k + len(q)], tol))
            k += len(q) - 1
        return shapely.union_all(out)

    def integral(self) -> float:
        if self._beziers:
            return float(sum(b.integral() for b in self._beziers))
        pts = self.flatten(1e-7 * max(1e-9, float(np.ptp(np.asarray(
            [(p[0], p[1]) for p in self.tool.control_points]), axis=0).max())))
        return float(np.sum(pts[:-1, 0] * pts[1:, 1] - pts[1:, 0] * pts[:-1, 1]))

    def flatten(self, tol: float) -> np.ndarray:
        if self._beziers:
            parts = [b.flatten(tol) for b in self._beziers]
            pts = np.vstack([parts[0]] + [q[1:] for q in parts[1:]])
        else:
            pts = np.asarray([(v[0], v[1]) for v in self.tool.flattening(tol / 4.0, segments=8)], dtype=float)
        pts[0], pts[-1] = self.start, self.end
        return pts


# -- spec -> pieces ---------------------------------------------------------------

def _xy(v) -> np.ndarray:
    return np.array([float(v[0]), float(v[1])])


def _line(s: EntitySpec):
    p0, p1 = _xy(s.get("start")), _xy(s.get("end"))
    return [Line(p0, p1)], False


def _circle(s: EntitySpec):
    r = float(s.get("radius"))
    if not r > 0:
        raise Unsupported("zero radius")
    return [Arc(_xy(s.get("center")), r, 0.0, _TAU)], True


def _arc(s: EntitySpec):
    r = float(s.get("radius"))
    if not r > 0:
        raise Unsupported("zero radius")
    a0 = float(s.get("start_angle", 0.0))
    a1 = float(s.get("end_angle", 360.0))
    sweep = (a1 - a0) % 360.0
    if sweep < 1e-12:
        sweep = 360.0
    closed = abs(sweep - 360.0) < 1e-12
    return [Arc(_xy(s.get("center")), r, math.radians(a0), math.radians(sweep))], closed


def _ellipse(s: EntitySpec):
    major = _xy(s.get("major_axis"))
    ratio = float(s.get("ratio", 1.0))
    if not (np.hypot(*major) > 0 and ratio > 0):
        raise Unsupported("zero radius")
    t0 = float(s.get("start_param", 0.0))
    t1 = float(s.get("end_param", _TAU))
    sweep = (t1 - t0) % _TAU
    if sweep < 1e-12:
        sweep = _TAU
    closed = abs(sweep - _TAU) < 1e-12
    return [EllipseArc(_xy(s.get("center")), major, ratio, t0, sweep)], closed


def bulge_piece(p0: np.ndarray, p1: np.ndarray, bulge: float) -> Piece:
    """The piece from p0 to p1 of an LWPOLYLINE segment with this bulge."""
    if abs(bulge) < 1e-12:
        return Line(p0, p1)
    theta = 4.0 * math.atan(bulge)
    d = p1 - p0
    c = float(np.hypot(*d))
    if c == 0:
        return Line(p0, p1)
    mid = (p0 + p1) / 2
    left = np.array([-d[1], d[0]]) / c
    center = mid + left * (c / 2.0) / math.tan(theta / 2.0)
    r = c / (2.0 * abs(math.sin(theta / 2.0)))
    a0 = math.atan2(p0[1] - center[1], p0[0] - center[0])
    arc = Arc(center, r, a0, theta)
    arc.start, arc.end = p0.copy(), p1.copy()
    return arc


def _lwpolyline(s: EntitySpec):
    pts = [np.array(p[:2], dtype=float) for p in s.points]
    bulges = [float(p[4]) if len(p) > 4 else 0.0 for p in s.points]
    closed = bool(int(s.get("flags", 0)) & 1)
    if len(pts) >= 2 and np.allclose(pts[0], pts[-1], rtol=0, atol=0):
        closed = True
        pts, bulges = pts[:-1], bulges[:-1]
    pieces = []
    n = len(pts)
    for i in range(n - 1 + (1 if closed else 0)):
        a, b = pts[i], pts[(i + 1) % n]
        if np.array_equal(a, b):
            continue
        pieces.append(bulge_piece(a, b, bulges[i]))
    if not pieces:
        raise Unsupported("zero length")
    return pieces, closed


def _spline(s: EntitySpec):
    from .native import build_entity

    e = build_entity(s)
    try:
        tool = e.construction_tool()
    except Exception as err:  # noqa: BLE001
        raise Unsupported(f"invalid spline ({err})") from None
    p = SplinePiece(tool)
    size = max(1e-300, float(np.ptp(np.asarray([(q[0], q[1]) for q in tool.control_points]), axis=0).max()))
    closed = bool(int(s.get("flags", 0)) & 1) or bool(np.hypot(*(p.start - p.end)) <= 1e-9 * size)
    if closed:
        p.end = p.start.copy()
    return [p], closed


_PIECES = {
    "LINE": _line,
    "CIRCLE": _circle,
    "ARC": _arc,
    "ELLIPSE": _ellipse,
    "LWPOLYLINE": _lwpolyline,
    "SPLINE": _spline,
}


def pieces_of(s: EntitySpec) -> tuple[list[Piece], bool]:
    """The pieces of a spec in drawing order, and whether they close on themselves."""
    fn = _PIECES.get(s.dxftype)
    if fn is None:
        raise Unsupported(f"unsupported type {s.dxftype}")
    return fn(s)
