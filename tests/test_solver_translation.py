"""The fixed-angle solver against independent oracles (issue 3's list of tests)."""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np
import pytest
import shapely
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from polyplace_cli.geometry import Shape, Tolerance, rotation_matrix
from polyplace_cli.solver import ContactKind, FixedAngleSolver, ObstacleSet, bottom_left, free_space

from shapes import comb, contact_distance, frame, integer_polygons, l_shape, rect, star, star_polygons

# ---------------------------------------------------------------------------
# independent oracles


def allowed_region(obs: ObstacleSet):
    region = obs.container.to_shapely()
    for p in obs.placed:
        g = p.to_shapely() if obs.part_in_part else shapely.Polygon(p.outer)
        region = region.difference(g)
    return region


def placed(part: Shape, angle: float, u) -> shapely.Polygon:
    return part.placed(angle, u[0], u[1]).to_shapely()


def oracle_state(part, angle, obs, u, margin):
    """+1 clearly feasible, -1 clearly infeasible, 0 too close to call (shapely only)."""
    poly = placed(part, angle, u)
    region = allowed_region(obs)
    outside = poly.difference(region)
    if outside.area > margin * poly.length:
        return -1
    if region.buffer(-margin).contains(poly):
        return 1
    return 0


def region_union(fs):
    return shapely.union_all([shapely.Polygon(r.shell, list(r.holes)) for r in fs.regions]) if fs.regions \
        else shapely.Polygon()


def check_sampling(part, obs, angle, n=300, seed=0, margin=1e-3):
    fs = free_space(part, obs, angle, tol_for(obs))
    free = region_union(fs)
    rng = np.random.default_rng(seed)
    x0, y0, x1, y1 = obs.container.bounds
    wrong_free = wrong_blocked = decided = 0
    for _ in range(n):
        u = (rng.uniform(x0 - 2, x1 + 2), rng.uniform(y0 - 2, y1 + 2))
        if free.boundary.distance(shapely.Point(u)) < 3 * margin:
            continue
        state = oracle_state(part, angle, obs, u, margin)
        if state == 0:
            continue
        decided += 1
        ours = free.contains(shapely.Point(u))
        wrong_free += ours and state < 0
        wrong_blocked += (not ours) and state > 0
    assert wrong_free == 0 and wrong_blocked == 0, (wrong_free, wrong_blocked, decided)
    return fs, decided


def tol_for(obs: ObstacleSet) -> Tolerance:
    return Tolerance.for_bounds(obs.container.bounds)


def assert_vertices_are_double_contacts(part, obs, fs, tol):
    """Every vertex is feasible and realizes its two contacts within tolerance."""
    rings = obs.rings
    region = allowed_region(obs)
    R = rotation_matrix(fs.angle)
    for v in fs.vertices:
        poly = placed(part, fs.angle, (v.x, v.y))
        assert poly.difference(region).area <= 1e-6 * max(poly.length, 1), (v.x, v.y)
        assert len(v.contacts) >= 2
        for c in v.contacts[:2]:
            d = contact_distance(part, rings, c, fs.angle, v.x, v.y)
            assert d <= 1e3 * tol.position + 1e-9, (c, d)


# ---------------------------------------------------------------------------
# named degenerate cases with known answers (kept as data)

def test_exact_fit_pocket_is_one_point():
    obs = ObstacleSet(rect(0, 0, 10, 10))
    fs = free_space(rect(0, 0, 10, 10), obs, 0.0, tol_for(obs))
    assert not fs.regions and not fs.segments
    assert [(p.x, p.y) for p in fs.points] == [(0.0, 0.0)]
    v = bottom_left(rect(0, 0, 10, 10), obs, 0.0, tol_for(obs))
    assert (v.x, v.y) == (0.0, 0.0)


def test_exact_fit_channel_is_one_segment():
    obs = ObstacleSet(rect(0, 0, 10, 20))
    fs = free_space(rect(0, 0, 10, 5), obs, 0.0, tol_for(obs))
    assert not fs.regions and not fs.points
    assert len(fs.segments) == 1
    ends = sorted([fs.segments[0].start, fs.segments[0].end])
    assert ends == [(0.0, 0.0), (0.0, 15.0)]


def test_ring_of_channels_around_a_placed_part():
    obs = ObstacleSet(rect(0, 0, 20, 20), (rect(5, 5, 15, 15),))
    fs = free_space(rect(0, 0, 5, 5), obs, 0.0, tol_for(obs))
    assert not fs.regions
    total = sum(math.dist(s.start, s.end) for s in fs.segments)
    assert total == pytest.approx(60.0, abs=1e-9)
    v = bottom_left(rect(0, 0, 5, 5), obs, 0.0, tol_for(obs))
    assert (v.x, v.y) == (0.0, 0.0)


def test_part_in_a_hole_of_a_placed_part():
    # a 10x10 frame with a 6x6 hole placed at (2, 2); a 6x6 part fits its hole exactly
    obs = ObstacleSet(rect(0, 0, 14, 14), (frame(10, 6).translated(2, 2),))
    fs = free_space(rect(0, 0, 6, 6), obs, 0.0, tol_for(obs))
    pts = {(round(p.x, 9), round(p.y, 9)) for p in fs.points}
    assert (4.0, 4.0) in pts
    obs_no = ObstacleSet(rect(0, 0, 14, 14), (frame(10, 6).translated(2, 2),), part_in_part=False)
    fs_no = free_space(rect(0, 0, 6, 6), obs_no, 0.0, tol_for(obs_no))
    assert (4.0, 4.0) not in {(round(p.x, 9), round(p.y, 9)) for p in fs_no.points}


def test_jigsaw_interlock():
    # an L placed in the corner; the complementary L fills the rest of a 4x4 square exactly
    obs = ObstacleSet(rect(0, 0, 4, 4), (l_shape(4, 2),))
    other = Shape(np.array([(2, 2), (4, 2), (4, 4), (2, 4)], dtype=float))
    fs = free_space(other, obs, 0.0, tol_for(obs))
    assert [(p.x, p.y) for p in fs.points] == [(0.0, 0.0)]


def test_collinear_overlapping_edges_slide():
    # two placed bars leave a channel of exactly the part's height, collinear edges everywhere
    obs = ObstacleSet(rect(0, 0, 30, 10), (rect(0, 0, 30, 4), rect(0, 6, 30, 10)))
    fs = free_space(rect(0, 0, 5, 2), obs, 0.0, tol_for(obs))
    assert len(fs.segments) == 1 and not fs.regions
    assert sorted([fs.segments[0].start, fs.segments[0].end]) == [(0.0, 4.0), (25.0, 4.0)]


def test_vertex_on_vertex_touching_is_free():
    # a 5x5 part beside a 5x5 part in the corner of a 10x10 sheet: only the two
    # exact-width channels remain, meeting where corner touches corner
    obs = ObstacleSet(rect(0, 0, 10, 10), (rect(0, 0, 5, 5),))
    fs = free_space(rect(0, 0, 5, 5), obs, 0.0, tol_for(obs))
    assert not fs.regions
    assert sum(math.dist(s.start, s.end) for s in fs.segments) == pytest.approx(10.0, abs=1e-12)
    verts = {(v.x, v.y) for v in fs.vertices}
    assert {(5.0, 5.0), (5.0, 0.0), (0.0, 5.0)} <= verts
    # a smaller part has a 2-D L-shaped region whose inner corner is vertex on vertex
    fs = free_space(rect(0, 0, 3, 3), obs, 0.0, tol_for(obs))
    assert region_union(fs).area == pytest.approx(49 - 25, abs=1e-9)
    assert (5.0, 5.0) in {(v.x, v.y) for v in fs.vertices}


def test_repeated_and_collinear_input_vertices():
    messy = Shape(np.array([(0, 0), (1, 0), (1, 0), (2, 0), (2, 1), (2, 2), (0, 2), (0, 2)], dtype=float))
    clean = rect(0, 0, 2, 2)
    obs = ObstacleSet(rect(0, 0, 7, 5), (rect(3, 0, 4, 3),))
    a = region_union(free_space(messy, obs, 0.0, tol_for(obs)))
    b = region_union(free_space(clean, obs, 0.0, tol_for(obs)))
    assert a.symmetric_difference(b).area < 1e-9


def test_sheet_with_a_defect_hole():
    sheet = Shape(rect(0, 0, 10, 10).outer, (rect(4, 4, 6, 6).outer,))
    obs = ObstacleSet(sheet)
    fs, decided = check_sampling(rect(0, 0, 2, 2), obs, 0.0, n=400)
    assert decided > 100
    reg = region_union(fs)
    assert reg.area == pytest.approx(64 - 16, abs=1e-9)


def test_part_larger_than_sheet_has_no_placement():
    obs = ObstacleSet(rect(0, 0, 5, 5))
    assert free_space(rect(0, 0, 6, 1), obs, 0.0, tol_for(obs)).is_empty
    assert bottom_left(rect(0, 0, 6, 1), obs, 0.0, tol_for(obs)) is None


def test_exact_fit_only_at_its_angle():
    obs = ObstacleSet(rect(0, 0, 10, 2))
    part = rect(0, 0, 10, 2)
    assert bottom_left(part, obs, 0.0, tol_for(obs)) is not None
    assert bottom_left(part, obs, 1e-3, tol_for(obs)) is None


# ---------------------------------------------------------------------------
# sampling and vertex checks on varied shapes


@pytest.mark.parametrize("angle", [0.0, 0.4, math.pi / 2, 2.5])
@pytest.mark.parametrize("part", [
    pytest.param(star(5, 1, 2.5), id="star"),
    pytest.param(comb(3, 4, 3, 2), id="comb"),
    pytest.param(frame(4, 2), id="holed"),
    pytest.param(l_shape(3, 1), id="L"),
])
def test_sampling_against_shapely(part, angle):
    obs = ObstacleSet(
        Shape(rect(0, 0, 20, 14).outer, (star(4, 0.5, 1.5, cx=15, cy=10).outer,)),
        (comb(4, 6, 4, 2.5).translated(1, 1), star(6, 1.2, 3, 0.3, cx=10, cy=5), frame(5, 3).translated(13, 1)),
    )
    fs, decided = check_sampling(part, obs, angle, n=250, seed=int(angle * 10))
    assert decided > 50
    assert_vertices_are_double_contacts(part, obs, fs, tol_for(obs))
    # one interior point of every region is feasible (thin slivers included)
    region = allowed_region(obs)
    for r in fs.regions:
        p = shapely.Polygon(r.shell, list(r.holes)).point_on_surface()
        poly = placed(part, angle, (p.x, p.y))
        assert poly.difference(region).area < 1e-7


def test_bottom_left_is_the_least_vertex_of_the_free_space():
    obs = ObstacleSet(rect(0, 0, 20, 14), (star(6, 1.2, 3, 0.3, cx=4, cy=5), comb(4, 6, 4, 2.5).translated(1, 8)))
    part = star(5, 1, 2.5)
    for angle in (0.0, 1.0, 2.0):
        fs = free_space(part, obs, angle, tol_for(obs))
        best = min(((v.x, v.y) for v in fs.vertices), key=lambda t: (round(t[0], 7), t[1]))
        v = bottom_left(part, obs, angle, tol_for(obs))
        assert v.x == pytest.approx(best[0], abs=1e-7) and v.y == pytest.approx(best[1], abs=1e-6)


# ---------------------------------------------------------------------------
# agreement with a Minkowski-sum no-fit-polygon computation (convex pieces)


def nfp_free_region(part: Shape, angle: float, container_box, obstacles):
    """Inner-fit rectangle minus the union of interiors of convex Minkowski sums."""
    pts = part.outer @ rotation_matrix(angle).T
    x0, y0, x1, y1 = container_box
    ifr = shapely.box(x0 - pts[:, 0].min(), y0 - pts[:, 1].min(), x1 - pts[:, 0].max(), y1 - pts[:, 1].max())
    sums = []
    for ob in obstacles:
        s = (ob.outer[:, None, :] - pts[None, :, :]).reshape(-1, 2)
        sums.append(shapely.MultiPoint(s).convex_hull)
    return ifr.difference(shapely.union_all(sums))


@pytest.mark.parametrize("seed", range(6))
def test_agrees_with_convex_no_fit_polygons(seed):
    rng = np.random.default_rng(seed)
    def convex(n, r, cx, cy):
        a = np.sort(rng.uniform(0, 2 * math.pi, n))
        return Shape(shapely.MultiPoint(np.c_[cx + r * np.cos(a), cy + r * np.sin(a)]).convex_hull.exterior.coords)
    part = convex(7, 1.5, 0, 0)
    obstacles = [convex(int(rng.integers(3, 8)), rng.uniform(1, 3), rng.uniform(2, 28), rng.uniform(2, 18))
                 for _ in range(6)]
    obs = ObstacleSet(rect(0, 0, 30, 20), tuple(obstacles))
    angle = float(rng.uniform(0, 2 * math.pi))
    ours = region_union(free_space(part, obs, angle, tol_for(obs)))
    ref = nfp_free_region(part, angle, (0, 0, 30, 20), obstacles)
    assert ours.symmetric_difference(ref).area < 1e-7 * max(ref.area, 1)


# ---------------------------------------------------------------------------
# exact arithmetic on small integer instances


def _orient(a, b, c):
    return (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])


def _proper_cross(p, q, r, s):
    o1, o2, o3, o4 = _orient(p, q, r), _orient(p, q, s), _orient(r, s, p), _orient(r, s, q)
    return o1 * o2 < 0 and o3 * o4 < 0


def _exact_rings(shape):
    return [[(Fraction(x), Fraction(y)) for x, y in r.tolist()] for r in shape.rings]


def _exact_contact_point(part_r, obs_r, c1, c2):
    """The translation where both contacts hold, solved in rationals (None if parallel)."""
    lines = []
    for c in (c1, c2):
        pr, orr = part_r[c.part_ring], obs_r[c.obstacle_ring]
        if c.kind is ContactKind.VERTEX_EDGE:
            p = pr[c.part_index]
            a, b = orr[c.obstacle_index], orr[(c.obstacle_index + 1) % len(orr)]
            base, d = (a[0] - p[0], a[1] - p[1]), (b[0] - a[0], b[1] - a[1])
        else:
            p = orr[c.obstacle_index]
            a, b = pr[c.part_index], pr[(c.part_index + 1) % len(pr)]
            base, d = (p[0] - a[0], p[1] - a[1]), (a[0] - b[0], a[1] - b[1])
        lines.append((base, d))
    (b1, d1), (b2, d2) = lines
    den = d1[0] * d2[1] - d1[1] * d2[0]
    if den == 0:
        return None
    t = ((b2[0] - b1[0]) * d2[1] - (b2[1] - b1[1]) * d2[0]) / den
    return (b1[0] + t * d1[0], b1[1] + t * d1[1])


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(part=integer_polygons(), ob=integer_polygons(), dx=st.integers(4, 12), dy=st.integers(4, 10))
def test_exact_rational_double_contacts(part, ob, dx, dy):
    obs = ObstacleSet(rect(0, 0, 16, 14), (ob.translated(dx, dy),))
    tol = tol_for(obs)
    fs = free_space(part, obs, 0.0, tol)
    part_r = _exact_rings(part)
    obs_r = _exact_rings_list(obs.rings)
    for v in fs.vertices:
        u = _exact_contact_point(part_r, obs_r, v.contacts[0], v.contacts[1])
        if u is None:
            continue
        assert abs(float(u[0]) - v.x) < 1e-9 and abs(float(u[1]) - v.y) < 1e-9, (u, v)
        # exactly free: no placed edge properly crosses an obstacle edge
        moved = [[(x + u[0], y + u[1]) for x, y in r] for r in part_r]
        for pr in moved:
            for i in range(len(pr)):
                for orr in obs_r:
                    for k in range(len(orr)):
                        assert not _proper_cross(pr[i], pr[(i + 1) % len(pr)], orr[k], orr[(k + 1) % len(orr)])


def _exact_rings_list(rings):
    return [[(Fraction(x), Fraction(y)) for x, y in r.tolist()] for r in rings]


# ---------------------------------------------------------------------------
# metamorphic properties


@pytest.mark.parametrize("k", [-3, 4, 10])
def test_scaling_by_powers_of_two_maps_the_answer(k):
    s = 2.0 ** k
    obs = ObstacleSet(rect(0, 0, 20, 14), (star(6, 1.2, 3, 0.3, cx=10, cy=5), comb(4, 6, 4, 2.5).translated(1, 1)))
    part = star(5, 1, 2.5)
    a = free_space(part, obs, 0.7, tol_for(obs))
    scaled = ObstacleSet(Shape(obs.container.outer * s), tuple(Shape(p.outer * s) for p in obs.placed))
    b = free_space(Shape(part.outer * s), scaled, 0.7, tol_for(scaled))
    va = sorted((round(v.x * s, 6), round(v.y * s, 6)) for v in a.vertices)
    vb = sorted((round(v.x, 6), round(v.y, 6)) for v in b.vertices)
    assert va == vb
    assert region_union(b).area == pytest.approx(region_union(a).area * s * s, rel=1e-9)


def test_translating_everything_maps_the_answer():
    obs = ObstacleSet(rect(0, 0, 20, 14), (star(6, 1.2, 3, 0.3, cx=10, cy=5),))
    part = l_shape(3, 1)
    a = free_space(part, obs, 0.3, tol_for(obs))
    t = np.array([1024.0, -512.0])
    moved = ObstacleSet(obs.container.translated(*t), tuple(p.translated(*t) for p in obs.placed))
    b = free_space(part, moved, 0.3, tol_for(moved))
    assert region_union(b).symmetric_difference(shapely.affinity.translate(region_union(a), *t)).area < 1e-7


@settings(max_examples=15, deadline=None)
@given(part=star_polygons(), extra=star_polygons(), x=st.floats(3, 17), y=st.floats(3, 11))
def test_adding_an_obstacle_never_enlarges_the_free_space(part, extra, x, y):
    base = ObstacleSet(rect(0, 0, 20, 14), (star(6, 1.2, 3, 0.3, cx=10, cy=5),))
    more = ObstacleSet(base.container, base.placed + (extra.translated(x, y),))
    a = region_union(free_space(part, base, 0.0, tol_for(base)))
    b = region_union(free_space(part, more, 0.0, tol_for(more)))
    assert b.difference(a).area < 1e-7


@settings(max_examples=20, deadline=None)
@given(part=star_polygons(), ob1=star_polygons(), ob2=star_polygons(), angle=st.floats(0, 2 * math.pi))
def test_hypothesis_sampling(part, ob1, ob2, angle):
    obs = ObstacleSet(rect(0, 0, 20, 14), (ob1.translated(6, 5), ob2.translated(14, 8)))
    fs, _ = check_sampling(part, obs, angle, n=120, seed=1)
    assert_vertices_are_double_contacts(part, obs, fs, tol_for(obs))


# ---------------------------------------------------------------------------
# regressions found elsewhere, kept as data

REGRESSIONS = __import__("pathlib").Path(__file__).parent / "data" / "regressions"


def test_touching_placed_parts_keep_their_footprint():
    import json

    d = json.loads((REGRESSIONS / "albano_touching.json").read_text())
    part = Shape(np.array(d["part"]))
    obs = ObstacleSet(Shape(np.array(d["container"])), tuple(Shape(np.array(p)) for p in d["placed"]))
    tol = tol_for(obs)
    solver = FixedAngleSolver(obs, tol)
    assert not solver.is_feasible(part, d["angle"], *d["bad_vertex"])
    v = solver.bottom_left(part, d["angle"])
    poly = placed(part, d["angle"], (v.x, v.y))
    for p in obs.placed:
        assert poly.intersection(p.to_shapely()).area < 1e-6
