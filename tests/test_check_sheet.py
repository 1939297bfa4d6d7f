"""One sheet's check (``check_sheet``): defects injected into correct layouts are caught.

The layouts here are built in memory (no files); tests/test_check_layout.py
does the same from layout.json and part files, through ``check_layout``.
"""

from __future__ import annotations

import math

import pytest
import shapely
import shapely.affinity as aff

from oracles import overlaps
from polyplace_cli.checking import PartRef, PlacedPart, SheetRegion, check_sheet
from polyplace_cli.geometry import Tolerance

W, H, S = 100.0, 60.0, 10.0  # sheet and square size


def rect_sheet(w=W, h=H, holes=()):
    poly = shapely.Polygon(shapely.box(0, 0, w, h).exterior, [shapely.box(*b).exterior for b in holes])
    hole_polys = shapely.MultiPolygon([shapely.box(*b) for b in holes]) if holes else shapely.MultiPolygon()
    return SheetRegion(1, poly, shapely.box(0, 0, w, h), hole_polys,
                       shapely.MultiLineString([poly.exterior, *poly.interiors]),
                       Tolerance.for_bounds((0, 0, w, h)))


def tight_squares(rotate_every_other: bool = True):
    """60 squares filling the sheet exactly, every other one rotated a quarter turn about its origin."""
    out = []
    sq = shapely.box(0, 0, S, S)
    for k in range(int(W / S) * int(H / S)):
        x, y = (k % 10) * S, (k // 10) * S
        if rotate_every_other and k % 2:
            g = aff.translate(aff.rotate(sq, 90, origin=(0, 0)), x + S, y)  # float cos/sin: 6e-17 off
        else:
            g = aff.translate(sq, x, y)
        out.append(PlacedPart(PartRef("square", k + 1, "square.dxf"), g))
    return out


def moved(parts, k, dx, dy):
    p = parts[k]
    return parts[:k] + [PlacedPart(p.ref, aff.translate(p.shape, dx, dy))] + parts[k + 1:]


def kinds(res):
    return sorted(p.kind.value for p in res.problems)


def test_tight_touching_squares_pass():
    parts = tight_squares()
    res = check_sheet(rect_sheet(), parts)
    assert res.problems == []
    assert res.least_gap == pytest.approx(0.0, abs=1e-12)
    assert res.least_margin == pytest.approx(0.0, abs=1e-12)
    # the oracle agrees the rotated squares do not overlap their neighbours (exactly, on these floats)
    assert not overlaps(parts[0].shape, parts[1].shape)


def test_a_part_moved_a_thousandth_of_its_size_into_its_neighbour():
    parts = moved(tight_squares(), 23, 1e-3 * S, 0.0)
    res = check_sheet(rect_sheet(), parts)
    assert kinds(res) == ["overlap"]
    (p,) = res.problems
    assert {r.copy for r in p.parts} == {24, 25} and p.sheet == 1
    assert p.measure == pytest.approx(1e-3 * S, rel=1e-3)  # a sliver: depth = its width
    assert p.area == pytest.approx(1e-3 * S * S, rel=1e-6)
    assert 40 < p.where[0] < 41 and 20 < p.where[1] < 30


def test_moves_within_the_tolerance_are_touching():
    tol = rect_sheet().tol.position
    parts = moved(tight_squares(), 23, 0.25 * tol, 0.0)
    assert check_sheet(rect_sheet(), parts).problems == []
    parts = moved(tight_squares(), 23, 4 * tol, 0.0)
    assert kinds(check_sheet(rect_sheet(), parts)) == ["overlap"]


def spaced_squares(gap):
    pitch = S + gap
    out = []
    for k in range(12):
        x, y = gap + (k % 4) * pitch, gap + (k // 4) * pitch
        out.append(PlacedPart(PartRef("square", k + 1, "square.dxf"), shapely.box(x, y, x + S, y + S)))
    return out


def test_spacing_kept_passes_and_narrowed_spacing_is_caught():
    sheet = rect_sheet()
    res = check_sheet(sheet, spaced_squares(2.0), spacing=2.0, margin=2.0)
    assert res.problems == []
    assert res.least_gap == pytest.approx(2.0) and res.least_margin == pytest.approx(2.0)
    parts = moved(spaced_squares(2.0), 5, 0.01, 0.0)  # 1.99 from copy 7
    res = check_sheet(sheet, parts, spacing=2.0, margin=2.0)
    assert kinds(res) == ["gap"]
    (p,) = res.problems
    assert {r.copy for r in p.parts} == {6, 7}
    assert p.measure == pytest.approx(1.99)
    assert res.least_gap == pytest.approx(1.99)


def test_spacing_counts_inside_holes_of_parts():
    frame = shapely.Polygon(shapely.box(0, 0, 30, 30).exterior, [shapely.box(5, 5, 25, 25).exterior])
    inner = shapely.box(6, 6, 24, 24)  # 1 from the hole's edge
    parts = [PlacedPart(PartRef("frame", 1, "f"), frame), PlacedPart(PartRef("inner", 1, "i"), inner)]
    sheet = rect_sheet()
    assert check_sheet(sheet, parts).problems == []  # part in part, no spacing asked
    res = check_sheet(sheet, parts, spacing=1.5)
    assert kinds(res) == ["gap"] and res.problems[0].measure == pytest.approx(1.0)
    assert check_sheet(sheet, parts, spacing=1.0).problems == []


def test_part_in_part_off():
    frame = shapely.Polygon(shapely.box(0, 0, 30, 30).exterior, [shapely.box(5, 5, 25, 25).exterior])
    inner = shapely.box(10, 10, 20, 20)
    parts = [PlacedPart(PartRef("frame", 1, "f"), frame), PlacedPart(PartRef("inner", 1, "i"), inner)]
    res = check_sheet(rect_sheet(), parts, part_in_part=False)
    assert kinds(res) == ["part_in_part"]
    assert check_sheet(rect_sheet(), parts, part_in_part=True).problems == []


def test_a_part_pushed_over_the_sheet_edge():
    parts = moved(tight_squares(), 9, 1e-3 * S, 0.0)  # the last square of the first row
    res = check_sheet(rect_sheet(), parts)
    assert kinds(res) == ["outside"]
    (p,) = res.problems
    assert p.parts[0].copy == 10 and p.measure == pytest.approx(1e-3 * S, rel=1e-3)


def test_a_part_into_a_defect_hole_and_the_margin_to_it():
    sheet = rect_sheet(holes=[(40, 20, 50, 30)])
    parts = [PlacedPart(PartRef("square", 1, "s"), shapely.box(28, 20, 38, 30))]
    assert check_sheet(sheet, parts).problems == []
    res = check_sheet(sheet, parts, margin=2.5)
    assert kinds(res) == ["margin"] and res.problems[0].measure == pytest.approx(2.0)
    parts = [PlacedPart(PartRef("square", 1, "s"), shapely.box(30.01, 20, 40.01, 30))]
    res = check_sheet(sheet, parts)
    assert kinds(res) == ["in_hole"]
    assert res.problems[0].measure == pytest.approx(0.01, rel=1e-3)


def test_margin_to_the_edge():
    parts = [PlacedPart(PartRef("square", 1, "s"), shapely.box(1, 3, 11, 13))]
    res = check_sheet(rect_sheet(), parts, margin=1.5)
    assert kinds(res) == ["margin"] and res.problems[0].measure == pytest.approx(1.0)
    assert res.least_margin == pytest.approx(1.0)
    assert check_sheet(rect_sheet(), parts, margin=1.0).problems == []


def test_ten_thousand_parts_are_fast():
    """A 100 x 100 grid of touching squares with two defects: found in about a second."""
    import time

    n = 100
    sheet = rect_sheet(n * S, n * S)
    parts = [PlacedPart(PartRef("square", k + 1, "s"),
                        shapely.box((k % n) * S, (k // n) * S, (k % n) * S + S, (k // n) * S + S))
             for k in range(n * n)]
    parts = moved(parts, 5050, 0.01, 0.0)
    parts = moved(parts, 99, 0.01, 0.0)
    t = time.perf_counter()
    res = check_sheet(sheet, parts)
    took = time.perf_counter() - t
    assert kinds(res) == ["outside", "overlap"]
    assert took < 10.0, f"{took:.2f} s for 10,000 parts"


@pytest.mark.parametrize("angle", [0.0, 30.0, 45.0, 90.0, 137.5])
def test_rotated_tight_pair_passes_and_a_push_is_caught(angle):
    """Two triangles of a rotated square's diagonal touch along it exactly (up to rounding)."""
    t1 = shapely.Polygon([(0, 0), (S, 0), (S, S)])
    t2 = shapely.Polygon([(0, 0), (S, S), (0, S)])
    place = lambda g, dx=0.0: aff.translate(aff.rotate(g, angle, origin=(0, 0)), 50 + dx, 20)
    a, b = place(t1), place(t2)
    parts = [PlacedPart(PartRef("t", 1, "t"), a), PlacedPart(PartRef("t", 2, "t"), b)]
    assert check_sheet(rect_sheet(), parts).problems == []
    # push the second one across the diagonal by 1e-3 of the size
    nx, ny = math.cos(math.radians(angle - 45)), math.sin(math.radians(angle - 45))
    b2 = aff.translate(b, 1e-2 * nx, 1e-2 * ny)
    parts[1] = PlacedPart(parts[1].ref, b2)
    assert kinds(check_sheet(rect_sheet(), parts)) == ["overlap"]


# -- random tight layouts: a grid cut into polyominoes ----------------------------

from hypothesis import given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

from oracles import covers, overlap_depth  # noqa: E402


def _partition(labels, n):
    """Grid cells by label -> one polygon per connected label (touching exactly, maybe nested)."""
    from collections import defaultdict

    groups = defaultdict(list)
    for (x, y), lab in labels.items():
        groups[lab].append((x, y))
    polys = []
    for cells in groups.values():
        u = shapely.union_all([shapely.box(x, y, x + 1, y + 1) for x, y in cells])
        for g in getattr(u, "geoms", [u]):
            polys.append(shapely.Polygon(g.exterior, list(g.interiors)))
    return polys


@settings(max_examples=60, deadline=None)
@given(st.integers(3, 7), st.data())
def test_random_polyomino_tilings_pass_and_a_nudge_is_judged_like_the_oracle(n, data):
    labels = {(x, y): data.draw(st.integers(0, 4)) for x in range(n) for y in range(n)}
    polys = _partition(labels, n)
    sheet = SheetRegion(1, shapely.box(0, 0, n, n), shapely.box(0, 0, n, n), shapely.MultiPolygon(),
                        shapely.box(0, 0, n, n).boundary, Tolerance.for_bounds((0, 0, n, n)))
    parts = [PlacedPart(PartRef("p", k + 1, "p"), g) for k, g in enumerate(polys)]
    assert check_sheet(sheet, parts).problems == []  # an exact tiling: touching everywhere, parts in parts
    k = data.draw(st.integers(0, len(parts) - 1))
    dx, dy = data.draw(st.sampled_from([(1e-3, 0), (0, -1e-3), (0.5, 0.5), (1e-10, 0), (0, 0.25)]))
    parts = moved(parts, k, dx, dy)
    res = check_sheet(sheet, parts)
    tol = sheet.tol.position
    want = set()
    for j, q in enumerate(parts):
        if j != k and overlap_depth(parts[k].shape, q.shape) > 2 * tol:
            want.add(("overlap", frozenset({k + 1, j + 1})))
    got = {(p.kind.value, frozenset(r.copy for r in p.parts)) for p in res.problems if p.kind.value == "overlap"}
    assert got == want
    outside = not covers(shapely.box(0, 0, n, n), parts[k].shape)
    assert any(p.kind.value == "outside" for p in res.problems) == (outside and max(abs(dx), abs(dy)) > tol)


def test_an_invalid_polygon_is_reported_not_trusted():
    bow = shapely.Polygon([(0, 0), (10, 10), (10, 0), (0, 10)])  # a bow tie: self-crossing
    parts = [PlacedPart(PartRef("bow", 1, "b"), bow), PlacedPart(PartRef("square", 1, "s"), shapely.box(20, 0, 30, 10))]
    res = check_sheet(rect_sheet(), parts)
    assert "invalid" in kinds(res)
    (p,) = [p for p in res.problems if p.kind.value == "invalid"]
    assert p.parts[0].name == "bow" and "Self-intersection" in p.detail
