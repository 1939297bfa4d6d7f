"""The compiled first stage of the feasibility test (solver/meets.py) against shapely's ``intersects``,
and the switch to the solver's kernels (solver/compiled.py).

On integer grids every orientation test is exact in doubles, so the two must agree everywhere,
touching and collinear overlaps included (the cases a plain-double kernel gets wrong first);
off the grid they must agree wherever the configuration is not within rounding of touching.
"""

from __future__ import annotations

import numpy as np
import pytest
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st

from polyplace_cli.geometry import Shape, Tolerance
from polyplace_cli.solver.feasibility import AllowedRegion, _part_arrays
from polyplace_cli.solver import compiled
from polyplace_cli.solver.meets import FlatPieces, meets_any
from polyplace_cli.solver.types import ObstacleSet

from shapes import frame, integer_polygons, rect, star_polygons


pytestmark = pytest.mark.usefixtures("compiled_kernels")


@st.composite
def grid_regions(draw, cells: int = 6):
    """Unions of grid rectangles: polygons with holes, several components, collinear edges."""
    boxes = draw(st.lists(st.tuples(st.integers(0, cells - 1), st.integers(0, cells - 1),
                                    st.integers(1, 3), st.integers(1, 3)), min_size=1, max_size=6))
    g = shapely.union_all([shapely.box(x, y, x + w, y + h) for x, y, w, h in boxes])
    return shapely.normalize(g)


def _kernel(part: Shape, angle: float, us: np.ndarray, pieces) -> np.ndarray:
    pv, pnext, pbox = _part_arrays(part, angle)
    ok = np.ones(len(us), dtype=bool)
    meets_any(pv, pnext, pbox, us, FlatPieces(pieces), ok, lambda rows: AllowedRegion.placed(part, angle, us[rows]))
    return ~ok


def _oracle(part: Shape, angle: float, us: np.ndarray, pieces) -> np.ndarray:
    polys = AllowedRegion.placed(part, angle, us)
    tree = shapely.STRtree(pieces)
    hit, _ = tree.query(polys, predicate="intersects")
    out = np.zeros(len(us), dtype=bool)
    out[hit] = True
    return out


def _grid_shifts(lo: int, hi: int, step: float = 0.5) -> np.ndarray:
    v = np.arange(lo, hi + step, step)
    return np.array([(x, y) for x in v for y in v], dtype=float)


@settings(max_examples=60, deadline=None)
@given(grid_regions(), grid_regions(cells=4), integer_polygons())
def test_grid_pieces_agree_with_shapely_everywhere(region, other, polygon):
    pieces = [region, other]
    us = _grid_shifts(-6, 9)
    for part in (polygon, Shape.from_shapely(shapely.box(0, 0, 2, 1)), frame(6, 2)):
        assert np.array_equal(_kernel(part, 0.0, us, pieces), _oracle(part, 0.0, us, pieces))


@settings(max_examples=40, deadline=None)
@given(grid_regions())
def test_a_part_with_a_hole_around_a_piece_does_not_meet_it(region):
    # the piece lies inside the frame's hole at some shifts: no edge meets, no vertex of the part
    # is in the piece, and the piece's vertex is inside the part's outer ring but in its hole
    part = frame(40, 30)
    us = _grid_shifts(-40, 5, 1.0)
    assert np.array_equal(_kernel(part, 0.0, us, [region]), _oracle(part, 0.0, us, [region]))


@settings(max_examples=60, deadline=None)
@given(star_polygons(), star_polygons(), st.floats(0, 360), st.integers(0, 2**31 - 1))
def test_general_position_agrees_with_shapely(a, b, angle, seed):
    rng = np.random.default_rng(seed)
    pieces = [shapely.buffer(b.to_shapely(), -0.05), a.translated(4, 1).to_shapely()]
    pieces = [p for p in pieces if not p.is_empty]
    us = rng.uniform(-8, 8, (300, 2))
    assert np.array_equal(_kernel(a, angle, us, pieces), _oracle(a, angle, us, pieces))


def _near_touching(rng):
    """A piece with edges off any grid, a part, and translations putting one of the part's vertices
    within rounding of a point of the piece's boundary (on it in exact arithmetic, before rounding)."""
    ang, r = np.sort(rng.uniform(0, 2 * np.pi, 5)), rng.uniform(3, 6, 5)
    piece = shapely.Polygon(np.c_[10 + r * np.cos(ang), 7 + r * np.sin(ang)])
    ang2, r2 = np.sort(rng.uniform(0, 2 * np.pi, 4)), rng.uniform(0.5, 2, 4)
    part = Shape(np.c_[r2 * np.cos(ang2), r2 * np.sin(ang2)])
    pv, _, _ = _part_arrays(part, 0.0)
    ring = np.asarray(piece.exterior.coords)[:-1]
    e = rng.integers(len(ring), size=200)
    t = rng.uniform(0, 1, (200, 1))
    q = ring[e] + t * (ring[(e + 1) % len(ring)] - ring[e])
    return piece, part, q - pv[rng.integers(len(pv), size=200)]


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 2**31 - 1))
def test_near_touching_agrees_with_shapely(seed):
    # unfiltered double orientations gave the other answer at 3 % of these translations: a layout
    # then depended on whether the kernels were ready (a replay by evaluation count differed)
    piece, part, us = _near_touching(np.random.default_rng(seed))
    assert np.array_equal(_kernel(part, 0.0, us, [piece]), _oracle(part, 0.0, us, [piece]))


def test_near_touching_is_left_to_shapely():
    # the filter is what makes the answers agree: the kernel itself declines to decide these
    piece, part, us = _near_touching(np.random.default_rng(5))
    pv, pnext, pbox = _part_arrays(part, 0.0)
    fp = FlatPieces([piece])
    ok, unsure = np.ones(len(us), dtype=bool), np.zeros(len(us), dtype=bool)
    compiled.kernels().meets_any(pv, pnext, pbox, us, fp.box, fp.maxw, fp.seg, fp.estart, fp.eend,
                                 fp.comp, fp.cstart, fp.cend, ok, unsure)
    assert 0 < unsure.sum() < len(us)
    assert not (unsure & ~ok).any()  # a row is rejected or left open, never both


def test_the_frame_around_a_sheet_is_met_only_outside_it():
    # the container's forbidden piece is a frame with the sheet as its hole
    tol = Tolerance(1e-6)
    region = AllowedRegion(ObstacleSet(rect(0, 0, 10, 5), (), True), tol)
    part = rect(0, 0, 2, 5)
    us = np.array([(0, 0), (8, 0), (8.1, 0), (-0.1, 0), (4, 0.1), (3, 0)], dtype=float)
    # exact fits (height 5 in a height-5 sheet, flush with either end) are inside
    assert region.contains(part, 0.0, us).tolist() == [True, True, False, False, False, True]


def test_many_edges_are_left_to_shapely_with_the_same_answers():
    # a 2,000-vertex disc against a 2,000-vertex piece: over the kernel's work bound
    disc = Shape(np.array([(np.cos(t), np.sin(t)) for t in np.linspace(0, 2 * np.pi, 2000, endpoint=False)]))
    tol = Tolerance(1e-6)
    placed = disc.translated(5, 5)
    region = AllowedRegion(ObstacleSet(rect(0, 0, 20, 20), (placed,), True), tol)
    us = np.array([(5, 5), (7.5, 5), (3.01, 5), (2.99, 5), (5, 8)], dtype=float)
    assert region.contains(disc, 0.0, us).tolist() == [False, True, False, True, True]


def _layout(parts):
    from polyplace_cli.model import NestOptions, Sheet
    from polyplace_cli.nesting import nest

    lay = nest([Sheet.parse_spec("strip:12")], parts, NestOptions(evaluations=0))
    return [(p.part.name, p.angle, p.x, p.y) for s in lay.sheets for p in s.placements]


def test_the_kernels_and_their_references_make_the_same_layout(monkeypatch):
    # the kernels change how fast the solver answers, not what: the constructive pass of
    # stars, combs and frames (holes, part in part) places every part at the same spot either way
    from polyplace_cli.model import Part

    from shapes import comb, star

    shapes = [star(5, 1.0, 2.5), comb(4, 5.0, 2.0, 1.2), frame(4.0, 2.5), rect(0, 0, 1.5, 0.7)]
    parts = [Part(f"p{i}", f"p{i}.dxf", s, s.area, quantity=6) for i, s in enumerate(shapes)]
    with_kernel = _layout(parts)
    monkeypatch.setattr(compiled, "ready", lambda seconds=0.0: False)
    assert _layout(parts) == with_kernel


def test_a_long_constructive_pass_switches_to_the_kernels():
    # a few parts never import numba (test_nesting_separate); a pass whose slow way costs WARM_AFTER
    # starts the kernels' thread, and they are ready when it ends
    import subprocess
    import sys

    code = """
import sys, threading
from polyplace_cli.geometry import Shape
from polyplace_cli.model import NestOptions, Part, Sheet
from polyplace_cli.nesting import nest
from polyplace_cli.solver import compiled
from polyplace_cli import warming
tri = Shape([(0, 0), (2, 0), (0.7, 1.3)])
parts = [Part("t", "t.dxf", tri, tri.area, quantity=150)]
for _ in range(20):  # constructive passes until their slow paths have cost WARM_AFTER
    nest([Sheet.parse_spec("strip:10")], parts, NestOptions(evaluations=0))
    if compiled._done >= compiled.WARM_AFTER:
        break
for t in threading.enumerate():
    if t.name == warming.THREAD_NAME:
        t.join()
print(compiled._done >= compiled.WARM_AFTER, compiled.ready(), "numba" in sys.modules)
"""
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.split() == ["True", "True", "True"]


@settings(max_examples=60, deadline=None)
@given(star_polygons(), star_polygons(), st.floats(0, 360), st.floats(1e-3, 0.3), st.sampled_from("xy"))
def test_an_overlap_inside_a_thin_box_overlap_is_no_thicker_than_it(a, b, angle, w, axis):
    # feasibility._boxes_thicker and Placer.problem skip a pair whose boxes overlap by w or less in
    # x or y: the overlap lies in a strip w wide, so its depth (2 area / perimeter) is at most w
    import shapely.affinity

    from polyplace_cli.solver.feasibility import _boxes_thicker, depths

    pa = shapely.affinity.rotate(a.to_shapely(), angle, origin=(0, 0))
    pb = b.to_shapely()
    ba, bb = pa.bounds, pb.bounds
    # move b so that its box overlaps a's by exactly w along the axis (and is centred on the other)
    if axis == "x":
        dx, dy = ba[2] - w - bb[0], (ba[1] + ba[3] - bb[1] - bb[3]) / 2
    else:
        dx, dy = (ba[0] + ba[2] - bb[0] - bb[2]) / 2, ba[3] - w - bb[1]
    pb = shapely.affinity.translate(pb, dx, dy)
    d = depths([pa.intersection(pb)])[0]
    assert d <= w * (1 + 1e-9)
    ai, bi = _boxes_thicker(np.array([pa]), np.array([0]), np.array([pb]), np.array([0]), 1.0001 * w)
    assert len(ai) == 0  # skipped, as its depth allows


def _distances(pieces, x, y):
    """The kernel's distances to ``pieces`` (the rows it leaves undecided marked), and shapely's."""
    fp = FlatPieces(pieces)
    d = np.full(len(x), np.inf)
    unsure = np.zeros(len(x), dtype=bool)
    compiled.kernels().distances(compiled.floats(x), compiled.floats(y), fp.box, fp.seg, fp.estart, fp.eend, d,
                                 unsure, np.zeros(len(x)))
    want = np.min([shapely.distance(shapely.points(x, y), g) for g in pieces], axis=0)
    return d, unsure, want


@settings(max_examples=60, deadline=None)
@given(grid_regions(), star_polygons(), st.integers(0, 2**31 - 1))
def test_the_distance_kernel_is_shapelys_to_the_bit(region, star, seed):
    # the disc cuts of the rotating solver branch on these distances: the same doubles as GEOS's
    # make the same cuts whether the kernels were ready or not. Points anywhere, on the pieces'
    # vertices and edges, inside holes and in the material
    rng = np.random.default_rng(seed)
    pieces = [region, shapely.buffer(star.translated(3, 2).to_shapely(), -0.05)]
    pieces = [p for p in pieces if not p.is_empty]
    V = np.concatenate([shapely.get_coordinates(p) for p in pieces])
    mid = (V[:-1] + V[1:]) / 2
    x = np.concatenate([rng.uniform(-3, 10, 400), V[:, 0], mid[:, 0], V[:, 0] + 1e-12])
    y = np.concatenate([rng.uniform(-3, 10, 400), V[:, 1], mid[:, 1], V[:, 1]])
    d, unsure, want = _distances(pieces, x, y)
    sure = ~unsure
    assert np.array_equal(d[sure], want[sure])
    assert (d[unsure] <= 1e-9).all()  # undecided only within rounding of an edge


def test_a_point_within_rounding_of_an_edge_is_left_to_shapely():
    # on a slanted edge (off any grid) inside or outside is a rounding's difference: the kernel
    # declines, AllowedRegion.distances asks shapely, and the answers are GEOS's
    region = AllowedRegion(ObstacleSet(None, (Shape([(0.1, 0.3), (7.3, 1.7), (2.9, 6.1)]),), True), Tolerance(1e-9))
    ring = shapely.get_coordinates(region.pieces[0].exterior)
    k = int(np.argmax(np.hypot(*(ring[1:] - ring[:-1]).T)))  # the longest edge, slanted
    t = np.linspace(0.01, 0.99, 500)[:, None]
    pts = ring[k] + t * (ring[k + 1] - ring[k])
    x, y = pts[:, 0], pts[:, 1]
    d, unsure, want = _distances(region.pieces, x, y)
    assert unsure.any()
    assert np.array_equal(d[~unsure], want[~unsure])
    assert np.array_equal(region.distances(x, y), want)
    assert np.array_equal(region.distances(x, y), region._distances_shapely(x, y))


def test_pieces_of_thousands_of_edges_have_their_distances_from_shapely(monkeypatch):
    # the kernel walks every edge of the frame for every point: a sheet of 3,000 edges is left to
    # shapely's tree, and the answers are the same either way
    from polyplace_cli.solver import feasibility

    t = np.linspace(0, 2 * np.pi, 3000, endpoint=False)
    sheet = Shape(np.c_[50 + 40 * np.cos(t), 50 + 40 * np.sin(t)])
    region = AllowedRegion(ObstacleSet(sheet, (rect(40, 40, 60, 60),), True), Tolerance(1e-6))
    x, y = np.random.default_rng(3).uniform(0, 100, (2, 500))
    calls = []
    real = compiled.kernels().distances
    monkeypatch.setattr(compiled.kernels(), "distances", lambda *a: calls.append(1) or real(*a))
    got = region.distances(x, y)
    assert not calls
    assert np.array_equal(got, region._distances_shapely(x, y))
    monkeypatch.setattr(feasibility, "_DISTANCE_EDGES", 10_000)
    assert np.array_equal(region.distances(x, y), got) and calls


@settings(max_examples=40, deadline=None)
@given(star_polygons(), st.integers(0, 2**31 - 1), st.booleans())
def test_capped_and_stopped_distances_keep_every_comparison_with_their_bounds(star, seed, kernels):
    # the disc cuts ask distances with a cap (pieces past it not walked) and a stop (a point done
    # once one under it is found): the answer is min(distance, cap) wherever the distance is at
    # least the stop, and under the stop (at least the distance) wherever it is below; by the
    # kernel and by shapely alike
    rng = np.random.default_rng(seed)
    sheet = Shape.rectangle(0, 0, 12, 9)
    placed = (star.translated(4, 4), rect(8, 1, 10, 7), frame(3, 1).translated(1, 5))
    region = AllowedRegion(ObstacleSet(sheet, placed, True), Tolerance(1e-9))
    x, y = rng.uniform(-1, 13, (2, 600))
    exact = region._distances_shapely(x, y)
    cap = rng.uniform(0, 3, len(x))
    stop = cap - rng.uniform(0, 2, len(x))
    if kernels:
        got = region.distances(x, y, cap=cap, stop=stop)
    else:
        with pytest.MonkeyPatch.context() as m:
            m.setattr(compiled, "ready", lambda seconds=0.0: False)
            got = region.distances(x, y, cap=cap, stop=stop)
    below = exact < stop
    assert np.array_equal(got[~below], np.minimum(exact, cap)[~below])
    assert (got[below] < stop[below]).all() and (got[below] >= exact[below]).all()
    assert np.array_equal(region.distances(x, y), exact)  # no bounds: the distances
