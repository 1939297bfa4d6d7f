"""The nesting library on small cases with known answers (POLYPLACE_STRICT=1: every placement checked)."""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st

from polyplace_cli.geometry import Shape
from polyplace_cli.model import NestOptions, Part, Rotations, Sheet, SheetKind
from polyplace_cli.nesting import conservative_radius, grow, nest, oversized_parts, shrink


def square(s: float, x: float = 0.0, y: float = 0.0) -> Shape:
    return Shape.rectangle(x, y, x + s, y + s)


def part(shape: Shape, name: str = "p", quantity: int = 1, **kw) -> Part:
    return Part(name, f"{name}.dxf", shape, abs(shape.area), quantity=quantity, **kw)


def file_sheet(shape: Shape, count: int | None = 1) -> Sheet:
    return Sheet(source="sheet.dxf", kind=SheetKind.FILE, shape=shape, count=count, name="sheet")


def placed_polys(layout, sheet_index=None):
    return [p.placed_shape().to_shapely() for s in layout.sheets for p in s.placements
            if sheet_index is None or s.index == sheet_index]


def assert_no_overlap(layout, tol=1e-6):
    for s in layout.sheets:
        polys = [p.placed_shape().to_shapely() for p in s.placements]
        for i in range(len(polys)):
            for j in range(i + 1, len(polys)):
                assert polys[i].intersection(polys[j]).area <= tol, (s.index, i, j)
        if s.sheet.shape is not None:
            region = s.sheet.shape.to_shapely()
            for q in polys:
                assert q.difference(region).area <= tol


def signature(layout):
    return [(s.index, [(p.part.name, p.copy, p.x, p.y, p.angle, p.mirrored) for p in s.placements])
            for s in layout.sheets], [(u.part.name, u.copy, u.reason) for u in layout.unplaced]


# -- offsets ------------------------------------------------------------------

NOTCHED = Shape(np.array([[0, 0], [30, 0], [30, 20], [15, 8], [0, 20]], float))
# a join GEOS draws with one chord of 1.49 steps: gaps came out 0.4 % short
APEX = Shape(np.array([[0, 0], [20, 0], [10, 15]], float)).placed(math.pi / 2, 19.078364632833274, 4.078364632833271)


@pytest.mark.parametrize("shape", [pytest.param(NOTCHED, id="notched"), pytest.param(APEX, id="triangle apex")])
@pytest.mark.parametrize("d", [0.5, 1.5, 7.0])
def test_grow_contains_the_true_offset(d, shape):
    notched = shape
    grown = grow(notched, d).to_shapely()
    true = notched.to_shapely().buffer(d, quad_segs=256)
    # every point of the true offset is inside the polygonal one: the gap is never below d
    assert true.difference(grown).area < 1e-9 * true.area
    # and the overshoot is bounded by the conservative radius
    far = max(notched.to_shapely().distance(shapely.Point(v)) for v in grown.exterior.coords)
    assert far <= conservative_radius(d) * (1 + 1e-9)


def test_shrink_stays_inside_the_true_inward_offset_and_grows_holes():
    sheet = Shape(np.array([[0, 0], [100, 0], [100, 60], [0, 60]], float),
                  (np.array([[40, 20], [40, 40], [60, 40], [60, 20]], float),))
    pieces = shrink(sheet, 3.0)
    assert len(pieces) == 1
    inner = pieces[0].to_shapely()
    true = sheet.to_shapely().buffer(-3.0, quad_segs=256)
    assert inner.difference(true).area < 1e-9
    assert inner.boundary.distance(sheet.to_shapely().boundary) >= 3.0 - 1e-9


def test_shrink_keeps_every_piece_of_a_sheet_that_falls_apart():
    # two 40 x 40 squares joined by a 4-wide neck: a margin of 3 cuts the neck
    dumbbell = Shape(np.array([[0, 0], [40, 0], [40, 18], [60, 18], [60, 0], [100, 0], [100, 40],
                               [60, 40], [60, 22], [40, 22], [40, 40], [0, 40]], float))
    assert len(shrink(dumbbell, 3.0)) == 2


# -- known answers --------------------------------------------------------------

def test_four_squares_exactly_fill_a_sheet():
    lay = nest([Sheet.parse_spec("100x100")], [part(square(50), quantity=4)], NestOptions(sheets=1))
    assert not lay.unplaced
    assert len(lay.sheets) == 1
    assert lay.utilization() == pytest.approx(1.0)
    assert shapely.union_all(placed_polys(lay)).area == pytest.approx(10000.0)
    assert_no_overlap(lay)


def test_a_part_that_fits_only_mirrored():
    pocket = Shape(np.array([[0, 0], [10, 0], [0, 10]], float))  # right angle at the origin
    tri = Shape(np.array([[0, 0], [10, 0], [10, 10]], float))  # right angle at (10, 0)
    p = part(tri, "tri")
    plain = nest([file_sheet(pocket)], [p], NestOptions(rotations=Rotations.none()))
    assert [u.reason for u in plain.unplaced] == ["no feasible placement at its allowed angles on any sheet"]
    mirrored = nest([file_sheet(pocket)], [p], NestOptions(rotations=Rotations.none(), mirror=True))
    assert not mirrored.unplaced
    (pl,) = mirrored.placements
    assert pl.mirrored
    assert pl.placed_shape().to_shapely().symmetric_difference(pocket.to_shapely()).area < 1e-9


def test_a_part_that_fits_only_inside_another_ones_hole():
    frame = part(Shape(square(100).outer, (square(40, 30, 30).outer,)), "frame")
    plug = part(square(40), "plug")
    lay = nest([Sheet.parse_spec("100x100")], [frame, plug], NestOptions(sheets=1))
    assert not lay.unplaced
    pl = next(p for p in lay.placements if p.part.name == "plug")
    assert pl.placed_shape().to_shapely().symmetric_difference(square(40, 30, 30).to_shapely()).area < 1e-9
    off = nest([Sheet.parse_spec("100x100")], [frame, plug], NestOptions(sheets=1, part_in_part=False))
    assert [(u.part.name, u.reason) for u in off.unplaced] == [("plug", "sheet limit reached (--sheets 1)")]


def test_a_defect_forces_a_second_sheet():
    # 100 x 50 with a defect across the middle: two 30 x 50 parts per sheet instead of three
    defect = np.array([[30, 20], [30, 30], [70, 30], [70, 20]], float)
    sheet = file_sheet(Shape(Shape.rectangle(0, 0, 100, 50).outer, (defect,)), count=2)
    lay = nest([sheet], [part(Shape.rectangle(0, 0, 30, 50), quantity=3)], NestOptions(rotations=Rotations.none()))
    assert not lay.unplaced
    assert [len(s.placements) for s in lay.sheets] == [2, 1]
    assert_no_overlap(lay)
    d = shapely.Polygon(defect)
    assert all(q.intersection(d).area < 1e-9 for q in placed_polys(lay))
    short = nest([sheet.with_changes(count=1)], [part(Shape.rectangle(0, 0, 30, 50), quantity=3)],
                 NestOptions(rotations=Rotations.none()))
    assert [u.reason for u in short.unplaced] == ["no sheet left: every copy of the sheets given is in use"]


@pytest.mark.parametrize("spacing,margin", [(2.0, 0.0), (1.5, 4.0)], ids=["spacing", "spacing+margin"])
def test_spacing_and_margin_are_measured(spacing, margin):
    parts = [part(Shape(np.array([[0, 0], [20, 0], [10, 15]], float)), "tri", quantity=5),
             part(square(12), "sq", quantity=3)]
    lay = nest([Sheet.parse_spec("200x60")], parts, NestOptions(spacing=spacing, margin=margin))
    assert not lay.unplaced
    polys = placed_polys(lay)
    gaps = [polys[i].distance(polys[j]) for i in range(len(polys)) for j in range(i + 1, len(polys))]
    assert min(gaps) >= spacing - 1e-7
    assert min(gaps) <= spacing * 1.05 + 1e-6  # the conservative radius stays close to the request
    edge = shapely.box(0, 0, 200, 60).exterior
    assert min(q.distance(edge) for q in polys) >= margin - 1e-7


def test_strip_length_and_rotations():
    lay = nest([Sheet.parse_spec("strip:100")], [part(Shape.rectangle(0, 0, 100, 50), quantity=3)],
               NestOptions(rotations=Rotations.every(4)))
    assert not lay.unplaced
    assert lay.sheets[0].length() == pytest.approx(150.0)  # every rectangle turned upright
    assert lay.utilization() == pytest.approx(1.0)


def test_per_part_rotations_override_the_options():
    long = part(Shape.rectangle(0, 0, 100, 10), "grain", rotations=Rotations.none())
    lay = nest([Sheet.parse_spec("50x120")], [long], NestOptions(rotations=Rotations.every(4)))
    assert [u.reason for u in lay.unplaced] == ["larger than every sheet"]
    assert oversized_parts([Sheet.parse_spec("50x120")], [long], NestOptions()) == [long]
    turned = nest([Sheet.parse_spec("50x120")], [long.with_changes(rotations=None)], NestOptions())
    assert not turned.unplaced and turned.placements[0].angle_deg in (90.0, 270.0)


def test_any_rotation_places_a_part_that_fits_only_on_a_slant():
    stick = part(Shape.rectangle(0, 0, 40, 1), "stick")
    square_sheet = [Sheet.parse_spec("30x30")]
    assert [u.reason for u in nest(square_sheet, [stick], NestOptions()).unplaced] == ["larger than every sheet"]
    lay = nest(square_sheet, [stick], NestOptions(rotations=Rotations.any()))
    assert not lay.unplaced
    (pl,) = lay.placements
    assert min(abs(pl.angle_deg - a) for a in (0, 90, 180, 270, 360)) > 10
    assert_no_overlap(lay)


def _pinwheel() -> Shape:
    """Four blades turned by 90 degrees each: a symmetry of order 4, no axis of symmetry."""
    blade = np.array([[0.0, 0.0], [3.0, 0.0], [3.0, 1.0], [1.0, 1.0]])
    pts = []
    for k in range(4):
        c, s = math.cos(k * math.pi / 2), math.sin(k * math.pi / 2)
        pts.extend((blade[1:] @ np.array([[c, s], [-s, c]])).tolist())
    return Shape(np.array(pts) + (5.0, 5.0))


def test_a_part_with_an_axis_of_symmetry_is_its_mirror_image_turned():
    from polyplace_cli.nesting.congruent import mirror_is_turned, rotational_symmetry

    eps = 1e-9
    assert mirror_is_turned(Shape.rectangle(1, 1, 7, 3), eps)
    assert mirror_is_turned(_star_shape(5, 0.4, 1.0, cx=3.0), eps)
    equal_arms = Shape(np.array([(0, 0), (4, 0), (4, 2), (2, 2), (2, 4), (0, 4)], dtype=float))
    assert mirror_is_turned(equal_arms, eps)  # its axis is the diagonal
    assert not mirror_is_turned(_l_part(0, 0, "L").shape, eps)  # arms of 10 and 9
    assert mirror_is_turned(Shape(np.array([[0.0, 0.0], [4.0, 0.0], [2.0, 3.0]])), eps)  # isosceles
    assert not mirror_is_turned(Shape(np.array([[0.0, 0.0], [4.0, 0.0], [0.0, 3.0]])), eps)  # 3-4-5
    wheel = _pinwheel()
    assert rotational_symmetry(wheel, eps) == 4 and not mirror_is_turned(wheel, eps)
    # holes count: a plate with an axis, and one whose only hole breaks it
    plate = Shape.rectangle(0, 0, 6, 2)
    holed = Shape(plate.outer, (Shape.rectangle(0.5, 0.5, 1.5, 1.5).outer[::-1],))
    assert mirror_is_turned(holed, eps)  # its axis y = 1 runs through the hole
    skew = Shape(plate.outer, (np.array([[0.5, 0.5], [1.5, 1.2], [1.5, 0.5]]),))
    assert not mirror_is_turned(skew, eps)


def test_a_symmetric_part_is_asked_over_its_period_and_placed_as_over_the_whole_turn(monkeypatch):
    # at any angle a part with a symmetry of order k is asked over a k-th of the turn; its
    # placements occupy what the whole turn's answers occupy (the star here, a rectangle by pi)
    from polyplace_cli.solver import rotation

    star5 = part(_star_shape(5, 1.6, 4.0, cx=11.0, cy=2.0), "star", 3)
    plate = part(Shape.rectangle(0, 0, 9, 4), "plate", 2)
    sheet = [Sheet(source=None, kind=SheetKind.RECTANGLE, shape=square(30), name="30x30")]
    asked = []
    real = rotation.bottom_left_rotating

    def recorded(shape, obstacles, tol, angle_range=rotation.FULL_TURN, **kw):
        asked.append(round(angle_range[1] - angle_range[0], 12))
        return real(shape, obstacles, tol, angle_range, **kw)

    monkeypatch.setattr(rotation, "bottom_left_rotating", recorded)
    opts = NestOptions(rotations=Rotations.any(), evaluations=0)
    period = nest(sheet, [plate, star5], opts)
    assert set(asked) == {round(2 * math.pi / 5, 12), round(math.pi, 12)}
    assert all(0 <= p.angle_deg <= 72 + 1e-9 for p in period.placements if p.part.name == "star")
    from polyplace_cli.nesting import placer

    monkeypatch.setattr(placer, "rotational_symmetry", lambda shape, eps: 1)
    asked.clear()
    whole = nest(sheet, [plate, star5], opts)
    assert set(asked) == {round(2 * math.pi, 12)}
    assert [p.part.name for p in period.placements] == [p.part.name for p in whole.placements]
    for a, b in zip(period.placements, whole.placements):
        assert a.placed_shape().bounds == pytest.approx(b.placed_shape().bounds, abs=1e-6)
    assert_no_overlap(period)


def test_a_part_with_an_axis_is_not_asked_mirrored_and_placed_as_if_it_were(monkeypatch):
    # --mirror at any angle: the isosceles triangle is its own mirror image turned, so only its
    # unmirrored question is asked; the 3-4-5 triangle is asked both ways. The layout occupies what
    # asking both ways for both gives
    from polyplace_cli.nesting import placer
    from polyplace_cli.solver import rotation

    iso = part(Shape(np.array([[0.0, 0.0], [8.0, 0.0], [4.0, 6.0]])), "iso", 3)
    rt = part(Shape(np.array([[0.0, 0.0], [8.0, 0.0], [0.0, 6.0]])), "rt", 3)
    sheet = [Sheet(source=None, kind=SheetKind.RECTANGLE, shape=square(30), name="30x30")]
    asked = []
    real = rotation.bottom_left_rotating

    def recorded(shape, obstacles, tol, angle_range=rotation.FULL_TURN, **kw):
        asked.append(shape)
        return real(shape, obstacles, tol, angle_range, **kw)

    monkeypatch.setattr(rotation, "bottom_left_rotating", recorded)
    opts = NestOptions(rotations=Rotations.any(), mirror=True, evaluations=0)
    fewer = nest(sheet, [iso, rt], opts)
    n_fewer = len(asked)
    monkeypatch.setattr(placer, "mirror_is_turned", lambda shape, eps: False)
    asked.clear()
    every = nest(sheet, [iso, rt], opts)
    assert len(every.placements) == len(fewer.placements) == 6
    assert n_fewer == len(asked) - 3  # one question fewer for each isosceles triangle placed
    assert [p.part.name for p in fewer.placements] == [p.part.name for p in every.placements]
    for a, b in zip(fewer.placements, every.placements):
        assert a.placed_shape().bounds == pytest.approx(b.placed_shape().bounds, abs=1e-6)
    assert not any(p.mirrored for p in fewer.placements if p.part.name == "iso")
    assert_no_overlap(fewer)


def test_parts_placed_as_drawn_far_from_the_origin():
    far = part(Shape.rectangle(1000, 2000, 1040, 2030), "far", quantity=2)
    lay = nest([Sheet.parse_spec("80x30")], [far], NestOptions(sheets=1))
    assert not lay.unplaced
    assert_no_overlap(lay)
    assert shapely.union_all(placed_polys(lay)).area == pytest.approx(2400.0)


# -- the search and the budget ----------------------------------------------------

MIXED = [part(Shape(np.array([[0, 0], [20, 0], [20, 5], [5, 5], [5, 20], [0, 20]], float)), "ell", quantity=4),
         part(Shape(np.array([[0, 0], [14, 0], [7, 11]], float)), "tri", quantity=5),
         part(square(9), "sq", quantity=3)]


def test_the_search_never_makes_the_layout_worse():
    base = nest([Sheet.parse_spec("strip:30")], MIXED, NestOptions())
    searched = nest([Sheet.parse_spec("strip:30")], MIXED, NestOptions(evaluations=600, seed=1))
    assert not searched.unplaced
    assert searched.sheets[0].length() <= base.sheets[0].length() + 1e-9
    assert searched.evaluations >= 600
    assert_no_overlap(searched)


def test_same_seed_and_evaluations_give_the_same_layout():
    a = nest([Sheet.parse_spec("strip:30")], MIXED, NestOptions(evaluations=400, seed=7))
    b = nest([Sheet.parse_spec("strip:30")], MIXED, NestOptions(evaluations=400, seed=7))
    assert signature(a) == signature(b)
    assert a.evaluations == b.evaluations


def test_a_time_limited_run_is_reproduced_by_its_evaluation_count():
    timed = nest([Sheet.parse_spec("strip:30")], MIXED, NestOptions(time_limit=1.0, seed=3))
    assert timed.seconds <= 2.0
    again = nest([Sheet.parse_spec("strip:30")], MIXED, NestOptions(evaluations=timed.evaluations, seed=3))
    assert signature(again) == signature(timed)


def test_a_time_limit_shorter_than_the_constructive_pass_is_honoured_and_replayable():
    # 480 items, 4 angles each: a pass of several seconds (72 items fit in 0.5 s once the solver
    # got faster, and the test then saw the search start)
    many = [part(p.shape, p.name, quantity=p.quantity * 40) for p in MIXED]
    timed = nest([Sheet.parse_spec("strip:30")], many, NestOptions(time_limit=0.5))
    assert timed.seconds <= 1.5
    assert 0 < timed.evaluations < 480 * 4
    assert timed.unplaced and all(u.reason == "not placed: the run's budget ran out before its turn"
                                  for u in timed.unplaced)
    again = nest([Sheet.parse_spec("strip:30")], many, NestOptions(evaluations=timed.evaluations))
    assert signature(again) == signature(timed)


def test_a_stop_during_the_search_returns_the_best_complete_layout():
    calls = {"n": 0}

    def stop():
        calls["n"] += 1
        return calls["n"] > 150

    lay = nest([Sheet.parse_spec("strip:30")], MIXED, NestOptions(evaluations=10**9), stop=stop)
    assert not lay.unplaced and len(lay.placements) == 12
    assert lay.evaluations < 10**9


def test_a_stop_during_the_constructive_pass_lists_the_rest_as_unplaced():
    lay = nest([Sheet.parse_spec("strip:30")], MIXED, NestOptions(), stop=lambda: True)
    assert not lay.placements
    assert len(lay.unplaced) == 12
    assert all("stopped" in u.reason for u in lay.unplaced)


def test_sheets_search_empties_the_last_sheet_when_it_can():
    # decreasing-area first fit needs 3 sheets of 100 x 40 here; the repair of the search packs 2
    sizes = [(50, 10, 3), (40, 20, 1), (20, 30, 1), (20, 30, 2), (70, 20, 2)]
    parts = [part(Shape.rectangle(0, 0, w, h), f"r{k}", quantity=q) for k, (w, h, q) in enumerate(sizes)]
    options = NestOptions(rotations=Rotations.none())
    base = nest([Sheet.parse_spec("100x40")], parts, options)
    searched = nest([Sheet.parse_spec("100x40")], parts, options.with_changes(evaluations=600))  # seeds 0-4 all do
    assert (len(base.sheets), len(searched.sheets)) == (3, 2)
    assert not searched.unplaced
    assert_no_overlap(searched)


def test_a_search_with_nothing_to_try_ends_within_its_budget():
    # one item at one orientation: no order move changes anything; the search must still end
    lay = nest([Sheet.parse_spec("20x20")], [part(square(10))], NestOptions(rotations=Rotations.none(),
                                                                            evaluations=10**6))
    assert len(lay.placements) == 1 and lay.evaluations < 10**6


def test_options_are_validated():
    from polyplace_cli.errors import InputError

    with pytest.raises(InputError, match="--spacing"):
        nest([Sheet.parse_spec("10x10")], [part(square(1))], NestOptions(spacing=-1))
    with pytest.raises(InputError, match="--sheets"):
        nest([Sheet.parse_spec("10x10")], [part(square(1))], NestOptions(sheets=0))


def _l_part(x: float, y: float, name: str, bump: float = 0.0) -> Part:
    pts = np.array([(0, 0), (10, 0), (10, 4), (4, 4), (4, 9 + bump), (0, 9)], float) + (x, y)
    return part(Shape(pts), name)


def test_parts_drawn_in_different_places_share_the_solver_and_nest_alike(monkeypatch):
    # a drawing repeats a part: 24 L-shapes drawn side by side, rotated at 4 angles; each is asked
    # as the first (nesting/congruent.py), and the layout is the one of 24 separate questions
    from polyplace_cli.nesting import congruent

    parts = [_l_part(30.0 * i + 0.1 * i, 7.0 * (i % 3) - 1e3, f"L{i}") for i in range(24)]
    sheet = [Sheet(source=None, kind=SheetKind.RECTANGLE, shape=square(60), name="60x60")]
    opts = NestOptions(rotations=Rotations.every(4), evaluations=0)
    shared = nest(sheet, parts, opts)
    monkeypatch.setattr(congruent.Congruence, "representative", lambda self, s: (s, np.zeros(2)))
    alone = nest(sheet, parts, opts)
    assert [p.part.name for p in shared.placements] == [p.part.name for p in alone.placements]
    for a, b in zip(shared.placements, alone.placements):
        assert (a.angle_deg, a.x, a.y) == pytest.approx((b.angle_deg, b.x, b.y), abs=1e-9)
    assert len(shared.placements) == 24
    assert_no_overlap(shared)


def test_a_shape_only_nearly_congruent_is_its_own():
    from polyplace_cli.geometry import Tolerance
    from polyplace_cli.nesting.congruent import Congruence

    tol = Tolerance.for_bounds((0, 0, 100, 100))
    c = Congruence(tol.position)
    a, b = _l_part(0, 0, "a").shape, _l_part(50, 20, "b").shape
    near = _l_part(50, 20, "n", bump=10 * tol.position).shape
    assert c.representative(a) == (a, pytest.approx(np.zeros(2)))
    rep, d = c.representative(b)
    assert rep is a and d == pytest.approx((50, 20))
    assert c.representative(near)[0] is near
    # holes count: the same outline with a hole is another shape
    holed = Shape(a.outer + (70, 0), (np.array([(71, 1), (71, 2), (72, 2), (72, 1)], float),))
    assert c.representative(holed)[0] is holed


def test_a_part_of_too_many_vertices_is_refused_naming_its_file():
    # the corpus's 1,000,000-vertex outlines ran out of 3 GiB in nest (exit 3); now exit 2, said why
    from polyplace_cli.errors import InputError
    from polyplace_cli.nesting import core

    n = core.MAX_VERTICES + 1
    t = 2 * np.pi * np.arange(n) / n
    dust = part(Shape(np.column_stack([50 + 40 * np.cos(t), 50 + 40 * np.sin(t)])), "dust")
    with pytest.raises(InputError, match=r"dust\.dxf: part 'dust' has 250,001 vertices"):
        nest([Sheet.parse_spec("100x100")], [dust], NestOptions())


def _turned(shape: Shape, deg: float) -> Shape:
    from polyplace_cli.geometry import placement_matrix

    return shape.transformed(placement_matrix(math.radians(deg), 3.0, -7.0, False))


def test_a_shape_turned_by_its_symmetry_is_its_own_translate():
    from polyplace_cli.nesting.congruent import translate_of

    eps = 1e-9
    rect = Shape.rectangle(0, 0, 6, 2)
    assert translate_of(rect, _turned(rect, 180), eps)
    assert not translate_of(rect, _turned(rect, 90), eps)
    sq = Shape.rectangle(0, 0, 3, 3)
    assert all(translate_of(sq, _turned(sq, a), eps) for a in (90, 180, 270))
    L = _l_part(0, 0, "L").shape
    assert not any(translate_of(L, _turned(L, a), eps) for a in (90, 180, 270))
    # a disc's polygon drawn from two arcs: one more vertex, on a straight edge, where they join
    t = 2 * np.pi * np.arange(10) / 10
    ring = np.column_stack([np.cos(t), np.sin(t)])
    joined = Shape(np.insert(ring, 1, (ring[0] + ring[1]) / 2, axis=0))
    assert translate_of(joined, _turned(joined, 180), eps)
    assert not translate_of(joined, _turned(joined, 90), eps)
    # ... but a vertex a hair off that edge is a corner: the region differs
    bent = Shape(np.insert(ring, 1, (ring[0] + ring[1]) / 2 * (1 + 1e-6), axis=0))
    assert not translate_of(bent, _turned(bent, 180), eps)
    # holes match in any order; a plate whose holes break the symmetry is not its own translate
    plate = Shape(rect.outer, (Shape.rectangle(0.5, 0.5, 1.5, 1.5).outer[::-1],
                               Shape.rectangle(4.5, 0.5, 5.5, 1.5).outer[::-1]))
    assert translate_of(plate, _turned(plate, 180), eps)
    lopsided = Shape(rect.outer, (Shape.rectangle(0.5, 0.5, 1.5, 1.5).outer[::-1],))
    assert not translate_of(lopsided, _turned(lopsided, 180), eps)


def _regular(n: int, r: float = 1.0, phase: float = 0.0, cx: float = 0.0, cy: float = 0.0) -> np.ndarray:
    t = phase + 2 * np.pi * np.arange(n) / n
    return np.column_stack([cx + r * np.cos(t), cy + r * np.sin(t)])


def _star_shape(points: int, inner: float, outer: float, cx: float = 0.0, cy: float = 0.0) -> Shape:
    t = np.pi * np.arange(2 * points) / points
    r = np.where(np.arange(2 * points) % 2 == 0, outer, inner)
    return Shape(np.column_stack([cx + r * np.cos(t), cy + r * np.sin(t)]))


def test_the_order_of_a_parts_rotational_symmetry():
    # the largest k with the part turned by 2 pi / k a translate of itself, about any centre (the
    # part's origin is not its centre here), holes moved onto each other; 1 where nothing holds
    from polyplace_cli.nesting.congruent import rotational_symmetry

    eps = 1e-9
    assert rotational_symmetry(_star_shape(5, 0.4, 1.0, cx=7.0, cy=-3.0), eps) == 5
    assert rotational_symmetry(Shape(_regular(12, 2.0, 0.3, 5.0, 5.0)), eps) == 12
    assert rotational_symmetry(Shape.rectangle(1, 1, 7, 3), eps) == 2
    assert rotational_symmetry(Shape.rectangle(1, 1, 4, 4), eps) == 4
    assert rotational_symmetry(_l_part(0, 0, "L").shape, eps) == 1
    # a flange: a 12-gon with six 12-gon bolt holes on a circle (order 6), one hole moved (order 1), a
    # hole at the centre that is a triangle (order gcd(12, 6, 3) = 3)
    bolts = [_regular(12, 0.1, 0.0, 1.5 * math.cos(a), 1.5 * math.sin(a))[::-1] for a in np.arange(6) * np.pi / 3]
    flange = Shape(_regular(12, 2.0), tuple(bolts))
    assert rotational_symmetry(flange, eps) == 6
    moved = Shape(_regular(12, 2.0), tuple(bolts[:5]) + (bolts[5] + 1e-3,))
    assert rotational_symmetry(moved, eps) == 1
    tri = Shape(_regular(12, 2.0), tuple(bolts) + (_regular(3, 0.3)[::-1],))
    assert rotational_symmetry(tri, eps) == 3
    # a regular polygon drawn a hair out of shape: within eps it is symmetric, past it not
    ring = _regular(10, 1.0)
    assert rotational_symmetry(Shape(ring + np.r_[[[0.3 * eps, 0.0]], np.zeros((9, 2))]), eps) == 10
    assert rotational_symmetry(Shape(ring + np.r_[[[1e-6, 0.0]], np.zeros((9, 2))]), eps) == 1
    # mirrored, the same order
    assert rotational_symmetry(_star_shape(5, 0.4, 1.0).transformed(((-1, 0, 0), (0, 1, 0))), eps) == 5


def test_mapped_shapes_are_the_transformed_ones():
    # Shape.mapped takes each ring's orientation from the matrix (kept, or reversed by a mirror)
    # where transformed measures it again: the same rings, bit for bit, holes included
    from polyplace_cli.geometry import placement_matrix

    plate = Shape(_l_part(0, 0, "L").shape.outer, (Shape.rectangle(0.2, 0.2, 0.6, 0.5).outer[::-1],))
    for deg in (0, 30, 90, 180, 271.5):
        for mirrored in (False, True):
            m = placement_matrix(math.radians(deg), 1.5, -2.0, mirrored)
            a, b = plate.mapped(m), plate.transformed(m)
            assert len(a.rings) == len(b.rings) == 2
            assert all(np.array_equal(x, y) and x.flags.c_contiguous for x, y in zip(a.rings, b.rings))
            assert a.area > 0 and math.isclose(a.area, plate.area)


def test_distinct_orientations_keeps_what_the_pairwise_definition_keeps():
    # the box pre-check and the outlines made once per shape change only the time: the orientations
    # kept are those no earlier kept one is a translate of, by translate_of itself
    from polyplace_cli.nesting.congruent import distinct_orientations, translate_of

    eps = 1e-9
    t = 2 * np.pi * np.arange(12) / 12
    shapes = [Shape.rectangle(0, 0, 6, 2), Shape.rectangle(0, 0, 3, 3), _l_part(0, 0, "L").shape,
              Shape.rectangle(0, 0, 3 + 5e-9, 3),  # boxes within the pre-check's 8 eps, not a translate
              Shape(np.column_stack([np.cos(t), np.sin(t)]))]
    angles = [0, 30, 90, 180, 270]
    for s in shapes:
        got = distinct_orientations(lambda a: _turned(s, a), angles, eps)
        want: list = []
        for a in angles:
            if not any(translate_of(_turned(s, k), _turned(s, a), eps) for k in want):
                want.append(a)
        assert got == want
    # the near-square: 90 degrees kept (its sides differ by 5 eps), 180 and 270 repeat 0 and 90
    assert distinct_orientations(lambda a: _turned(shapes[3], a), angles, eps) == [0, 30, 90]


def test_symmetric_orientations_are_asked_once_and_the_layout_is_the_same(monkeypatch):
    # rectangles at 4 angles: 180 and 270 repeat 0 and 90, so half the questions; the placements
    # are those of asking all four (the earlier of two equal candidates was kept anyway)
    from polyplace_cli.nesting import placer

    parts = [part(Shape.rectangle(0, 0, 7, 3), "a", 9), part(Shape.rectangle(0, 0, 4, 4), "b", 5),
             part(_l_part(0, 0, "L").shape, "L", 4)]
    sheet = [Sheet(source=None, kind=SheetKind.RECTANGLE, shape=square(40), name="40x40")]
    opts = NestOptions(rotations=Rotations.every(4), evaluations=0)
    fewer = nest(sheet, parts, opts)
    monkeypatch.setattr(placer, "distinct_orientations", lambda oriented, orientations, eps: list(orientations))
    every = nest(sheet, parts, opts)
    assert fewer.evaluations == 9 * 2 + 5 * 1 + 4 * 4  # rectangle 2 angles, square 1, L 4: one question each
    assert every.evaluations == 18 * 4
    # the same parts in the same places: what each occupies (a rectangle's reference point moves
    # when it is turned by 180 degrees, the region it covers does not)
    assert [p.part.name for p in fewer.placements] == [p.part.name for p in every.placements]
    for a, b in zip(fewer.placements, every.placements):
        assert a.placed_shape().bounds == pytest.approx(b.placed_shape().bounds, abs=1e-9)
    assert_no_overlap(fewer)


def _problem_by_the_rule(shape, container, placed, tol):
    """The placer's overlap rule computed in full, without its box shortcuts (the oracle)."""
    from polyplace_cli.solver.feasibility import depths

    p = shape.to_shapely()
    if depths([p.difference(container.to_shapely())])[0] > tol:
        return "leaves"
    if any(depths([p.intersection(q.to_shapely())])[0] > tol for q in placed):
        return "overlaps"
    return None


@pytest.mark.parametrize("seed", range(6))
def test_the_overlap_checks_box_shortcuts_give_the_rules_answer(seed):
    # a box container lets a part inside its box pass without a difference; boxes overlapping by
    # less than half the tolerance in x or y let a pair pass without an intersection (an overlap
    # inside a strip w wide is at most w thick); parts here sit within tolerances of each other
    # and of the sheet's edges, and of an L-shaped sheet (no shortcut) inside its box
    from polyplace_cli.geometry import Tolerance
    from polyplace_cli.nesting.budget import Budget
    from polyplace_cli.nesting.placer import Placer

    tol = 1e-6
    placer = Placer(Tolerance(tol), Budget())
    rng = np.random.default_rng(seed)
    box = Shape.rectangle(0, 0, 10, 10)
    ell = Shape(np.array([[0, 0], [10, 0], [10, 4], [4, 4], [4, 10], [0, 10]], float))
    base = Shape.rectangle(0, 0, 3, 2)
    tri = Shape(np.array([[0, 0], [3, 0], [0, 2]], float))
    outcomes = set()
    for _ in range(150):
        shape = base if rng.random() < 0.5 else tri
        k = rng.integers(4)
        steps = rng.choice([-3, -1, -0.4, 0, 0.4, 1, 3], 2) * tol
        if k == 0:  # against the sheet's left and bottom edges
            x, y = steps
        elif k == 1:  # against the right edge
            x, y = 7 + steps[0], 4 + steps[1]
        else:  # against a placed copy at (3, 0): flush right of it, or on top of it
            x, y = (6 + steps[0], steps[1]) if k == 2 else (3 + steps[1], 2 + steps[0])
        moved = shape.translated(float(x), float(y))
        placed = (base.translated(3.0, 0.0),)
        for container in (box, ell):
            got = placer.problem(moved, container, placed)
            want = _problem_by_the_rule(moved, container, placed, tol)
            assert (got is None) == (want is None), (k, steps, container.bounds, got, want)
            if got is not None:
                assert ("leaves" in got) == (want == "leaves")
            outcomes.add(want)
    assert outcomes == {None, "leaves", "overlaps"}


@settings(max_examples=40, deadline=None)
@given(st.lists(st.tuples(st.floats(-1e4, 1e4), st.floats(-1e4, 1e4)), min_size=3, max_size=9, unique=True),
       st.floats(-1e5, 1e5), st.floats(-1e5, 1e5))
def test_a_translate_knows_its_bounds_and_area_as_its_vertices_give_them(pts, dx, dy):
    # Shape.translated passes its original's bounds on moved (bit for bit what the moved vertices
    # give) and its area unmoved (the moved vertices' shoelace differs from it by rounding only)
    s = Shape(np.array(pts))
    s.bounds, s.area  # known before the move: passed on
    t = s.translated(dx, dy)
    fresh = Shape._oriented_already(t.outer.copy(), ())
    assert t.bounds == fresh.bounds
    assert t.area == s.area
    assert abs(t.area - fresh.area) <= 1e-9 * (abs(s.area) + 1.0) * (1 + abs(dx) + abs(dy)) ** 2
