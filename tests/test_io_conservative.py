"""The nesting polygon of a part contains the true outline and lies inside the true holes.

The oracle samples the true curves densely with ezdxf's own evaluation
(construction tools, bulge_to_arc), independent of polyplace's flattening.
"""

from __future__ import annotations

import math

import ezdxf
import numpy as np
import pytest
import shapely
from ezdxf.math import bulge_to_arc
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from polyplace_cli.errors import GeometryError
from polyplace_cli.io import read_file, read_parts, read_sheets

#: hypothesis runs the same examples every time (a CI run never depends on luck)
FIXED = dict(deadline=None, derandomize=True, suppress_health_check=[HealthCheck.function_scoped_fixture])


def _save(doc, tmp_path, name="p.dxf"):
    doc.header["$INSUNITS"] = 4
    p = tmp_path / name
    doc.saveas(p)
    return p


def _true_points(e, n=4000) -> np.ndarray:
    """Dense points on the true curve of an entity (ezdxf's evaluation, not polyplace's)."""
    t = e.dxftype()
    if t == "CIRCLE":
        a = np.linspace(0, 2 * math.pi, n)
        c, r = e.dxf.center, e.dxf.radius
        return np.column_stack((c.x + r * np.cos(a), c.y + r * np.sin(a)))
    if t == "ELLIPSE":
        ct = e.construction_tool()
        return np.array([(v.x, v.y) for v in ct.vertices(np.linspace(0, 2 * math.pi, n))])
    if t == "SPLINE":
        bs = e.construction_tool()
        return np.array([(v.x, v.y) for v in bs.points(np.linspace(0, bs.max_t, n))])
    if t == "LWPOLYLINE":
        pts = list(e.get_points("xyb"))
        out = []
        m = len(pts)
        for i in range(m):
            x0, y0, b = pts[i]
            x1, y1, _ = pts[(i + 1) % m]
            if abs(b) < 1e-12:
                s = np.linspace(0, 1, 50)[:, None]
                out.append(np.array([x0, y0]) * (1 - s) + np.array([x1, y1]) * s)
                continue
            c, a0, a1, r = bulge_to_arc((x0, y0), (x1, y1), b)
            if a1 < a0:
                a1 += 2 * math.pi
            a = np.linspace(a0, a1, n // m + 2)
            out.append(np.column_stack((c.x + r * np.cos(a), c.y + r * np.sin(a))))
        return np.vstack(out)
    raise AssertionError(t)


def _assert_conservative(shape, outer_pts, hole_pts, tol, scale, slack=2.0):
    poly = shape.to_shapely()
    eps = 1e-9 * scale
    grown = poly.buffer(eps)
    inside = shapely.covers(grown, shapely.points(outer_pts))
    assert inside.all(), f"{(~inside).sum()} outline points outside, e.g. {outer_pts[~inside][0]}"
    if hole_pts is not None:
        # the true hole's edge is material of the true part: covered too
        ok = shapely.covers(grown, shapely.points(hole_pts))
        assert ok.all(), f"{(~ok).sum()} true hole points outside the polygon, e.g. {hole_pts[~ok][0]}"
        # and the polygon's hole lies inside the true hole
        true_hole = shapely.Polygon(hole_pts).buffer(1e-6 * scale)  # the dense samples cut chords too
        for h in shape.holes:
            assert shapely.covers(true_hole, shapely.points(h)).all()
    # and tight: every vertex within 2 chord tolerances of the true outline (spline bands have mitred
    # corners, up to 4 t); one-sided, as a notch narrower than 2 t is rightly bridged
    true = shapely.LineString(np.vstack([outer_pts, outer_pts[:1]]))
    d = shapely.distance(shapely.points(shape.outer), true).max()
    assert d <= slack * tol + 1e-6 * scale


@settings(max_examples=15, **FIXED)
@given(r=st.floats(0.5, 400), hole=st.floats(0.1, 0.8), chord=st.sampled_from([0.01, 0.05, 0.3]))
def test_circle_with_hole_is_conservative(tmp_path, r, hole, chord):
    doc = ezdxf.new("R2000")
    msp = doc.modelspace()
    outer = msp.add_circle((3, -2), r)
    inner = msp.add_circle((3 + r * 0.1, -2), r * hole * 0.85)
    [part] = read_parts(_save(doc, tmp_path), chord=chord)
    _assert_conservative(part.shape, _true_points(outer), _true_points(inner), chord, r)
    assert part.area == pytest.approx(math.pi * (r * r - (r * hole * 0.85) ** 2), rel=2e-5)


@settings(max_examples=15, **FIXED)
@given(a=st.floats(1, 300), ratio=st.floats(0.05, 1.0), rot=st.floats(0, math.pi), chord=st.sampled_from([0.005, 0.05]))
def test_ellipse_is_conservative(tmp_path, a, ratio, rot, chord):
    doc = ezdxf.new("R2000")
    e = doc.modelspace().add_ellipse((10, 20), major_axis=(a * math.cos(rot), a * math.sin(rot)), ratio=ratio)
    [part] = read_parts(_save(doc, tmp_path), chord=chord)
    _assert_conservative(part.shape, _true_points(e), None, chord, a)
    assert part.area == pytest.approx(math.pi * a * a * ratio, rel=2e-5)


@settings(max_examples=12, **FIXED)
@given(seed=st.integers(0, 10_000), chord=st.sampled_from([0.01, 0.1]))
def test_closed_spline_is_conservative(tmp_path, seed, chord):
    rng = np.random.default_rng(seed)
    k = 10
    ang = np.sort(rng.uniform(0, 2 * math.pi, k))
    rad = rng.uniform(40, 100, k)
    pts = [(float(r * math.cos(t)), float(r * math.sin(t))) for r, t in zip(rad, ang)]
    doc = ezdxf.new("R2000")
    s = doc.modelspace().add_spline(pts + [pts[0]])
    try:
        fc = read_file(_save(doc, tmp_path), chord=chord)
    except GeometryError:
        assume(False)  # a random spline that crosses itself
    assume(len(fc.parts) == 1 and not fc.report.repairs and not fc.parts[0].shape.holes)
    [part] = fc.parts
    _assert_conservative(part.shape, _true_points(s), None, chord, 100, slack=5.0)


@settings(max_examples=15, **FIXED)
@given(w=st.floats(5, 200), h=st.floats(5, 200), b=st.floats(-2.0, 2.0), chord=st.sampled_from([0.01, 0.05]))
def test_bulged_polyline_is_conservative(tmp_path, w, h, b, chord):
    """A rectangle whose right side is an arc of any bulge, convex or concave."""
    if abs(b) < 0.05 or b < -1 or (b < 0 and abs(b) * h / 2 > 0.9 * w):
        b = 0.5  # a concave side must not cross the others
    doc = ezdxf.new("R2000")
    e = doc.modelspace().add_lwpolyline([(0, 0, 0), (w, 0, b), (w, h, 0), (0, h, 0)], format="xyb", close=True)
    [part] = read_parts(_save(doc, tmp_path), chord=chord)
    _assert_conservative(part.shape, _true_points(e), None, chord, max(w, h))


def test_straight_edges_stay_exact(tmp_path):
    """Only curved pieces are grown: a rectangle with rounded corners keeps its exact box."""
    doc = ezdxf.new("R2000")
    bq = math.tan(math.pi / 8)
    doc.modelspace().add_lwpolyline(
        [(10, 0, bq), (20, 10, 0), (20, 40, bq), (10, 50, 0), (0, 50, 0), (0, 0, 0)], format="xyb", close=True)
    [part] = read_parts(_save(doc, tmp_path), chord=0.05)
    assert part.shape.bounds == pytest.approx((0, 0, 20, 50), abs=1e-9)
    plain = ezdxf.new("R2000")
    plain.modelspace().add_lwpolyline([(0, 0), (100, 0), (100, 50), (0, 50)], close=True)
    [rect] = read_parts(_save(plain, tmp_path, "r.dxf"))
    assert rect.shape.vertex_count == 4 and rect.area == pytest.approx(5000.0, abs=1e-9)


def test_sheet_is_conservative_the_other_way(tmp_path):
    """A round sheet lies inside the true circle; its defect hole contains the true defect."""
    doc = ezdxf.new("R2000")
    msp = doc.modelspace()
    outer = msp.add_circle((0, 0), 300)
    defect = msp.add_circle((100, 0), 30)
    [sheet] = read_sheets(_save(doc, tmp_path), chord=0.05)
    poly = sheet.shape.to_shapely()
    eps = 1e-7
    assert not shapely.contains(poly.buffer(-eps), shapely.points(_true_points(defect))).any()
    # every true outline point is on or outside the sheet polygon
    assert not shapely.contains(poly.buffer(-eps), shapely.points(_true_points(outer))).any()
    assert shapely.Polygon(sheet.shape.outer).area < math.pi * 300**2
