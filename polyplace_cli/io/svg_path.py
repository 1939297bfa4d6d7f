"""SVG segments -> entity specs in the y-up millimetre frame (see ``svg_read``).

``Frame`` maps an element's raw coordinates through its full transform and
the px -> mm, y-flip of the page. ``Subpath`` gathers one subpath's
segments into specs: runs of lines and circular arcs become an LWPOLYLINE
with bulges (a closed run a closed one, a full circle a CIRCLE), Béziers a
SPLINE with their own control points, elliptic arcs an ELLIPSE (conjugate
diameters -> principal axes, so an arc under a skew stays exact).
"""

from __future__ import annotations

import math

import numpy as np

from .native import spec

__all__ = ["Frame", "Subpath", "arc_param", "principal"]

_TAU = 2 * math.pi


class Frame:
    """The affine map from an element's raw coordinates to the y-up mm frame."""

    def __init__(self, matrix, k: float, H: float) -> None:
        a, b, c, d, e, f = (float(matrix.a), float(matrix.b), float(matrix.c), float(matrix.d),
                            float(matrix.e), float(matrix.f))
        # raw -> px: x' = a x + c y + e, y' = b x + d y + f; px -> mm y-up: (k x', H - k y')
        self.L = np.array([[k * a, k * c], [-k * b, -k * d]])
        self.t = np.array([k * e, H - k * f])

    def p(self, q) -> np.ndarray:
        with np.errstate(all="ignore"):  # a non-finite coordinate is refused by name later (non_finite)
            return self.L @ np.array([float(q[0]), float(q[1])]) + self.t

    def v(self, q) -> np.ndarray:
        with np.errstate(all="ignore"):
            return self.L @ np.array([float(q[0]), float(q[1])])


def arc_param(seg, F: Frame):
    """An svgelements Arc (raw coordinates) as centre, conjugate half-axes A, B and params in the frame."""
    c = np.array([float(seg.center[0]), float(seg.center[1])])
    A = np.array([float(seg.prx[0]), float(seg.prx[1])]) - c
    B = np.array([float(seg.pry[0]), float(seg.pry[1])]) - c
    M = np.column_stack([A, B])

    def theta(q):
        cs = np.linalg.solve(M, np.array([float(q[0]), float(q[1])]) - c)
        return math.atan2(cs[1], cs[0])

    t0, tm, t1 = theta(seg.start), theta(seg.point(0.5)), theta(seg.end)
    sweep = (t1 - t0) % _TAU
    if not ((tm - t0) % _TAU) < sweep:
        sweep -= _TAU  # the arc runs the other way round
    if abs(sweep) < 1e-15:
        sweep = _TAU if abs(float(seg.sweep)) > math.pi else 0.0
    return F.p(c), F.v(A), F.v(B), t0, sweep


def principal(A: np.ndarray, B: np.ndarray, t0: float, sweep: float):
    """Conjugate half-axes -> (major, ratio, start_param, end_param) of a CCW DXF ellipse."""
    U, S, Vt = np.linalg.svd(np.column_stack([A, B]))
    if np.linalg.det(Vt) < 0:
        Vt[1] *= -1
        U[:, 1] *= -1
    phi = math.atan2(Vt[0, 1], Vt[0, 0])
    t0 -= phi
    major, minor = U[:, 0] * S[0], U[:, 1] * S[1]
    if major[0] * minor[1] - major[1] * minor[0] < 0:
        t0, sweep = -t0, -sweep
    if sweep < 0:
        t0, sweep = t0 + sweep, -sweep
    ratio = S[1] / S[0] if S[0] > 0 else 1.0
    return major, float(ratio), t0 % _TAU, (t0 + sweep) % _TAU


class Subpath:
    """Collects the segments of one subpath into specs: polyline runs (with bulges), splines, ellipses."""

    def __init__(self, attribs: dict, label: str) -> None:
        self.attribs = attribs
        self.label = label
        self.run: list[list[float]] = []  # (x, y, 0, 0, bulge) of the current LWPOLYLINE run
        self.specs = []
        self.arcs = []  # (centre, radius) of circular arcs, to spot full circles
        self.only_arcs = True
        self.start = None
        self.pos = None

    def move(self, p) -> None:
        self.start = self.pos = p

    def _vertex(self, p, bulge: float = 0.0) -> None:
        if not self.run:
            self.run.append([self.pos[0], self.pos[1], 0.0, 0.0, 0.0])
        self.run[-1][4] = bulge
        self.run.append([p[0], p[1], 0.0, 0.0, 0.0])
        self.pos = p

    def line(self, p) -> None:
        self.only_arcs = False
        if np.array_equal(p, self.pos):
            return
        self._vertex(p)

    def _flush(self) -> None:
        if len(self.run) >= 2:
            self.specs.append(spec("LWPOLYLINE", self.label, points=[tuple(v) for v in self.run], flags=0,
                                   **self.attribs))
        self.run = []

    def bezier(self, pts) -> None:
        self.only_arcs = False
        self._flush()
        d = len(pts) - 1
        self.specs.append(spec("SPLINE", self.label, degree=d, flags=8, control_points=[tuple(q) for q in pts],
                               knots=[0.0] * (d + 1) + [1.0] * (d + 1), **self.attribs))
        self.pos = pts[-1]

    def arc(self, c, A, B, t0, sweep, end) -> None:
        la, lb = float(np.hypot(*A)), float(np.hypot(*B))
        circular = abs(la - lb) <= 1e-9 * max(la, lb) and abs(float(A @ B)) <= 1e-9 * la * lb
        if circular and abs(sweep) < _TAU - 1e-12:
            orient = 1.0 if A[0] * B[1] - A[1] * B[0] > 0 else -1.0
            self.arcs.append((c, la))
            self._vertex(end, math.tan(orient * sweep / 4.0))
            return
        self.only_arcs = False
        self._flush()
        major, ratio, s0, s1 = principal(A, B, t0, sweep)
        self.specs.append(spec("ELLIPSE", self.label, center=(c[0], c[1], 0.0), major_axis=(major[0], major[1], 0.0),
                               ratio=ratio, start_param=s0, end_param=s1, **self.attribs))
        self.pos = end

    def snap_end(self) -> None:
        """The subpath ends a rounding error away from its start: make it end there exactly."""
        self.pos = self.start
        if self.run:
            self.run[-1][0], self.run[-1][1] = self.start[0], self.start[1]
        elif self.specs and self.specs[-1].dxftype == "SPLINE":
            last = self.specs[-1]
            cps = list(last.control_points)
            cps[-1] = (self.start[0], self.start[1], 0.0)
            self.specs[-1] = type(last)(last.dxftype, last.attribs, last.points, tuple(cps), last.knots,
                                        last.weights, last.fit_points, last.label)

    def _merge_ellipses(self) -> None:
        """Consecutive arcs of one ellipse (a transformed <circle> gives four) become one ELLIPSE."""
        out = []
        for s in self.specs:
            if out and s.dxftype == "ELLIPSE" and out[-1].dxftype == "ELLIPSE":
                a = out[-1]
                same = (np.allclose(a.get("center"), s.get("center"), rtol=0, atol=1e-9 * (1 + abs(a.get("ratio"))))
                        and np.allclose(a.get("major_axis"), s.get("major_axis"), rtol=1e-9, atol=1e-12)
                        and abs(a.get("ratio") - s.get("ratio")) <= 1e-9)
                if same and abs((a.get("end_param") - s.get("start_param") + math.pi) % _TAU - math.pi) < 1e-9:
                    sweep = (a.get("end_param") - a.get("start_param")) % _TAU + (
                        s.get("end_param") - s.get("start_param")) % _TAU
                    start = a.get("start_param")
                    end = start + sweep
                    if abs(sweep - _TAU) < 1e-9:
                        start, end = 0.0, _TAU
                    out[-1] = a.with_attribs(start_param=start, end_param=end % _TAU if end < _TAU - 1e-12
                                             or end > _TAU + 1e-12 else _TAU)
                    continue
            out.append(s)
        self.specs = out

    def close(self) -> bool:
        """Finish; True when the subpath is closed."""
        self._merge_ellipses()
        closed = self.start is not None and self.pos is not None and np.allclose(self.pos, self.start, rtol=0,
                                                                               atol=0)
        if self.only_arcs and self.arcs and not self.specs and closed:
            c0, r0 = self.arcs[0]
            if all(np.allclose(c, c0, rtol=0, atol=1e-9 * r0) and abs(r - r0) <= 1e-9 * r0 for c, r in self.arcs):
                self.run = []
                self.specs = [spec("CIRCLE", self.label, center=(c0[0], c0[1], 0.0), radius=r0, **self.attribs)]
                return True
        if closed and not self.specs and len(self.run) >= 3:
            # one closed polyline run: a closed LWPOLYLINE
            self.run.pop()
            self.specs.append(spec("LWPOLYLINE", self.label, points=[tuple(v) for v in self.run], flags=1,
                                   **self.attribs))
            self.run = []
            return True
        self._flush()
        return closed
