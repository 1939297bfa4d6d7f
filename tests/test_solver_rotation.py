"""The rotation solver: slices equal the fixed-angle solver, triple contacts hold, named degenerate cases."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
import shapely
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from polyplace_cli.geometry import Shape, Tolerance, rotation_matrix
from polyplace_cli.solver import ContactKind, ObstacleSet, bottom_left, free_space
from polyplace_cli.solver.rotation import bottom_left_rotating, rotational_free_space

from shapes import contact_distance, frame, rect, star, star_polygons

RNG_SEED = 0


# -- oracles ------------------------------------------------------------------------
def tol_for(obs: ObstacleSet) -> Tolerance:
    return Tolerance.for_bounds(obs.container.bounds)


def region_union(fs):
    return shapely.union_all([shapely.Polygon(r.shell, list(r.holes)) for r in fs.regions]) if fs.regions \
        else shapely.Polygon()


def allowed_region(obs: ObstacleSet):
    region = obs.container.to_shapely()
    for p in obs.placed:
        region = region.difference(p.to_shapely() if obs.part_in_part else shapely.Polygon(p.outer))
    return region


def assert_slice_equals_fixed(rfs, part, obs, theta, tol):
    """The cross-section at θ is the fixed-angle free space at θ: regions, segments, points."""
    mine = rfs.slice(theta)
    ref = free_space(part, obs, theta, tol)
    a, b = region_union(mine), region_union(ref)
    scale = obs.container.to_shapely().area
    assert a.symmetric_difference(b).area <= 1e-9 * scale, (theta, a.area, b.area)
    assert len(mine.regions) == len(ref.regions), theta
    seg = lambda fs: shapely.union_all([shapely.LineString([s.start, s.end]) for s in fs.segments])  # noqa: E731
    if ref.segments or mine.segments:
        sa, sb = seg(mine), seg(ref)
        assert sa.hausdorff_distance(sb) <= 1e-6, theta
        assert abs(sa.length - sb.length) <= 1e-6, theta
    pts = lambda fs: sorted((round(p.x, 6), round(p.y, 6)) for p in fs.points)  # noqa: E731
    assert len(mine.points) == len(ref.points), (theta, pts(mine), pts(ref))
    for p in ref.points:
        assert min(math.hypot(p.x - q.x, p.y - q.y) for q in mine.points) <= 1e-6
    # the double contacts at θ: every vertex of the fixed answer is a vertex of the slice
    for v in ref.vertices:
        assert min((math.hypot(v.x - w.x, v.y - w.y) for w in mine.vertices), default=1.0) <= 1e-6, (theta, v)
    return mine, ref


def assert_contact_holds(part, obs, c, theta, x, y, tol, slack=1e3):
    d = contact_distance(part, obs.rings, c, theta, x, y)
    assert d <= slack * tol.position, (c, d)


def assert_triple_contacts_hold(rfs, part, obs, tol):
    region = allowed_region(obs)
    for v in rfs.vertices:
        poly = part.placed(v.angle, v.x, v.y).to_shapely()
        assert poly.difference(region).area <= 1e-6 * poly.length, v
        assert len(v.contacts) >= 3, v
        for c in v.contacts:
            assert_contact_holds(part, obs, c, v.angle, v.x, v.y, tol)


# -- random cases -------------------------------------------------------------------
@st.composite
def scenes(draw):
    part = draw(star_polygons(max_points=5, scale=1.0))
    w = draw(st.floats(3.0, 5.0))
    h = draw(st.floats(2.5, 4.0))
    n = draw(st.integers(0, 3))
    placed = []
    for i in range(n):
        cx = draw(st.floats(0.8, w - 0.8))
        cy = draw(st.floats(0.8, h - 0.8))
        k = draw(st.integers(3, 4))
        r = draw(st.floats(0.25, 0.6))
        ph = draw(st.floats(0, 2 * math.pi))
        pts = np.array([(cx + r * math.cos(ph + 2 * math.pi * j / k), cy + r * math.sin(ph + 2 * math.pi * j / k))
                        for j in range(k)])
        poly = Shape(np.round(pts, 3))
        if all(not poly.to_shapely().intersects(q.to_shapely()) for q in placed):
            placed.append(poly)
    return part, ObstacleSet(rect(0, 0, round(w, 3), round(h, 3)), tuple(placed))


@settings(max_examples=6, deadline=None, suppress_health_check=[HealthCheck.too_slow], derandomize=True)
@given(scenes(), st.lists(st.floats(0, 2 * math.pi), min_size=3, max_size=3))
def test_slices_at_random_angles_equal_the_fixed_angle_solver(scene, angles):
    part, obs = scene
    tol = tol_for(obs)
    rfs = rotational_free_space(part, obs, tol)
    for theta in angles:
        assert_slice_equals_fixed(rfs, part, obs, theta, tol)
    assert_triple_contacts_hold(rfs, part, obs, tol)


def test_slices_agree_with_shapely_sampling():
    """An oracle that knows nothing of contacts: shapely containment of the placed part."""
    part = star(3, 0.35, 0.8)
    obs = ObstacleSet(rect(0, 0, 4, 3), (star(4, 0.2, 0.5, 0.3, 2.2, 1.4),))
    tol = tol_for(obs)
    rfs = rotational_free_space(part, obs, tol)
    region = allowed_region(obs)
    rng = np.random.default_rng(RNG_SEED)
    decided = 0
    for theta in rng.uniform(0, 2 * math.pi, 4):
        free = region_union(rfs.slice(theta))
        for _ in range(120):
            u = rng.uniform([-0.5, -0.5], [4.5, 3.5])
            if free.boundary.distance(shapely.Point(u)) < 3e-3:
                continue
            poly = part.placed(theta, u[0], u[1]).to_shapely()
            if region.buffer(-1e-3).contains(poly):
                truth = True
            elif poly.difference(region).area > 1e-3 * poly.length:
                truth = False
            else:
                continue
            decided += 1
            assert free.contains(shapely.Point(u)) == truth, (theta, u)
    assert decided > 200


def test_structure_is_constant_within_a_face():
    """At a face's middle and near both ends of its angle range its two ends are double contacts of
    the fixed-angle answer (the slab structure holds across the whole slab)."""
    part = star(3, 0.4, 0.9, 0.2)
    obs = ObstacleSet(rect(0, 0, 4, 3), (rect(1.6, 1.2, 2.2, 1.9),))
    tol = tol_for(obs)
    rfs = rotational_free_space(part, obs, tol)
    rng = np.random.default_rng(RNG_SEED + 1)
    faces = [f for f in rfs.feasible_faces if f.theta_hi - f.theta_lo > 1e-3]
    assert len(faces) > 20
    for f in rng.choice(faces, size=8, replace=False):
        w = f.theta_hi - f.theta_lo
        for theta in (f.theta_lo + 1e-6 * w, 0.5 * (f.theta_lo + f.theta_hi), f.theta_hi - 1e-6 * w):
            ref = free_space(part, obs, theta, tol)
            p0, p1 = f.segment(theta)
            for p in (p0, p1):
                d = min(math.hypot(p[0] - v.x, p[1] - v.y) for v in ref.vertices)
                assert d <= 1e-6, (f.contact, theta, p, d)


def test_the_sweep_in_small_batches_gives_the_same_free_space(monkeypatch):
    """Regression: a contact with thousands of pairs evaluated thousands of slabs at once and ran out
    of 3 GiB (`nest --rotations any --mirror --spacing 1` on the samples). The sweep now evaluates at
    most ``_CELLS`` (angle, pair) cells at a time; batches of two angles give the same answer, bit for
    bit, as one batch."""
    from polyplace_cli.solver import rotation_sweep

    part = star(3, 0.4, 0.9, 0.2)
    obs = ObstacleSet(rect(0, 0, 4, 3), (rect(1.6, 1.2, 2.2, 1.9), star(3, 0.3, 0.6, 0.5, 3.0, 0.9)))
    tol = tol_for(obs)
    whole = rotational_free_space(part, obs, tol)
    seen = []
    evaluate = rotation_sweep.ContactSweep.evaluate

    def recording(self, thetas):
        seen.append((np.size(thetas), len(self._cols)))
        return evaluate(self, thetas)

    monkeypatch.setattr(rotation_sweep, "_CELLS", 8)
    monkeypatch.setattr(rotation_sweep.ContactSweep, "evaluate", recording)
    batched = rotational_free_space(part, obs, tol)
    assert seen and all(t <= max(2, 8 // max(k, 1)) for t, k in seen)
    assert json.dumps(batched.to_json(), sort_keys=True) == json.dumps(whole.to_json(), sort_keys=True)
    assert batched.stats["faces"] == whole.stats["faces"] > 50


# -- named degenerate cases -----------------------------------------------------------
def test_square_repeats_every_quarter_turn():
    part = rect(-0.5, -0.5, 0.5, 0.5)
    obs = ObstacleSet(rect(0, 0, 3, 2), (star(3, 0.2, 0.45, 0.1, 1.9, 1.1),))
    tol = tol_for(obs)
    rfs = rotational_free_space(part, obs, tol)
    for theta in (0.3, 1.1):
        a, b = region_union(rfs.slice(theta)), region_union(rfs.slice(theta + math.pi / 2))
        assert a.area > 0.2
        assert a.symmetric_difference(b).area <= 1e-9
    # quarter turns starting away from the aligned angles (where the tolerance moves vertices by ~1e-9)
    q = [set((round((v.angle - 0.3) % (math.pi / 2), 6), round(v.x, 6), round(v.y, 6)) for v in rfs.vertices
                if 0.3 + k * math.pi / 2 <= v.angle % (2 * math.pi) < 0.3 + (k + 1) * math.pi / 2
                or (k == 3 and v.angle % (2 * math.pi) < 0.3)) for k in range(4)]
    assert q[0] == q[1] == q[2] == q[3] and q[0]


def test_parallel_edges_at_the_critical_angle():
    """At θ = 0 and θ = π/2 the square's edges are parallel to the sheet's: slices there and next to them."""
    part = rect(-0.5, -0.5, 0.5, 0.5)
    obs = ObstacleSet(rect(0, 0, 3, 2))
    tol = tol_for(obs)
    rfs = rotational_free_space(part, obs, tol)
    for theta in (0.0, 1e-7, math.pi / 2, math.pi / 2 - 1e-7):
        assert_slice_equals_fixed(rfs, part, obs, theta, tol)
    assert region_union(rfs.slice(0.0)).area == pytest.approx(2.0, rel=1e-9)


def test_part_rotating_about_a_vertex_in_contact():
    """A thin triangle with its reference vertex in the sheet's corner stays there over a range of angles."""
    part = Shape(np.array([(0.0, 0.0), (1.0, 0.2), (0.2, 1.0)]))
    obs = ObstacleSet(rect(0, 0, 3, 2))
    tol = tol_for(obs)
    rfs = rotational_free_space(part, obs, tol)
    for theta in np.linspace(-0.19, 0.19, 5) % (2 * math.pi):
        sl, _ = assert_slice_equals_fixed(rfs, part, obs, theta, tol)
        assert min(math.hypot(v.x, v.y) for v in sl.vertices) <= 1e-9
    bl = bottom_left_rotating(part, obs, tol)
    assert bl is not None


def test_exact_fit_exists_at_one_angle_only():
    """A 2 x 1 rectangle in a 2 x 1 pocket: one placement at θ = 0 (and its turn at θ = π), none between."""
    part = rect(0, 0, 2, 1)
    obs = ObstacleSet(rect(0, 0, 2, 1))
    tol = tol_for(obs)
    rfs = rotational_free_space(part, obs, tol)
    at0 = rfs.slice(0.0)
    assert not at0.regions and not at0.segments
    assert len(at0.points) == 1 and math.hypot(at0.points[0].x, at0.points[0].y) <= 1e-9
    at_pi = rfs.slice(math.pi)
    assert len(at_pi.points) == 1 and math.hypot(at_pi.points[0].x - 2, at_pi.points[0].y - 1) <= 1e-9
    assert rfs.slice(0.01).is_empty and rfs.slice(1.0).is_empty
    bl = bottom_left_rotating(part, obs, tol)
    assert bl is not None and math.hypot(bl.x, bl.y) <= 1e-9 and min(bl.angle, 2 * math.pi - bl.angle) <= 1e-6


def test_slot_that_fits_only_aligned():
    """A 2 x 0.5 bar in a 2.3 x 0.5 slot of a sheet: free only while aligned (a segment at θ = 0)."""
    part = rect(0, 0, 2, 0.5)
    sheet = Shape(np.array([(0, 0), (4, 0), (4, 3), (0, 3)], dtype=float))
    slot_walls = (rect(0.5, 1.0, 3.5, 1.5), rect(0.5, 2.0, 3.5, 2.5), rect(3.2, 1.5, 3.5, 2.0))
    obs = ObstacleSet(sheet, slot_walls)
    tol = tol_for(obs)
    rfs = rotational_free_space(part, obs, tol, angle_range=(-0.3, 0.3))
    sl, ref = assert_slice_equals_fixed(rfs, part, obs, 0.0, tol)
    inside = [s for s in sl.segments if 1.5 - 1e-9 <= s.start[1] <= 1.5 + 1e-9]
    assert inside, sl.segments
    assert_slice_equals_fixed(rfs, part, obs, 0.05, tol)


@pytest.mark.parametrize("part_in_part,pieces", [pytest.param(True, 2, id="part-in-part: the hole is a piece"),
                                                 pytest.param(False, 1, id="no part-in-part: the hole is filled")])
def test_hole_of_a_placed_part(part_in_part, pieces):
    part = star(3, 0.3, 0.7, 0.2)
    obs = ObstacleSet(rect(0, 0, 5, 4), (frame(3.0, 2.0).translated(0.5, 0.5),), part_in_part=part_in_part)
    tol = tol_for(obs)
    rfs = rotational_free_space(part, obs, tol)
    for theta in (0.3, 2.0):
        sl, _ = assert_slice_equals_fixed(rfs, part, obs, theta, tol)
        assert len(sl.regions) == pieces
    assert_triple_contacts_hold(rfs, part, obs, tol)


# -- bottom-left ----------------------------------------------------------------------
def _objective(part, theta, x, y):
    pts = part.outer @ rotation_matrix(theta).T
    return pts[:, 0].max() + x, pts[:, 1].max() + y


def test_bottom_left_rotating_beats_every_sampled_angle_and_is_feasible():
    part = star(3, 0.35, 0.9, 0.4)
    obs = ObstacleSet(rect(0, 0, 3.5, 2.5), (rect(0, 0, 1.2, 1.0),))
    tol = tol_for(obs)
    bl = bottom_left_rotating(part, obs, tol)
    assert bl is not None
    region = allowed_region(obs)
    poly = part.placed(bl.angle, bl.x, bl.y).to_shapely()
    assert poly.difference(region).area <= 1e-6 * poly.length
    best = _objective(part, bl.angle, bl.x, bl.y)
    step = 2 * math.pi / 60
    sampled = []
    for theta in np.arange(0, 2 * math.pi, step):
        v = bottom_left(part, obs, theta, tol)
        if v is not None:
            sampled.append(_objective(part, theta, v.x, v.y)[0])
    # the sampled fixed-angle optimum bounds ours from above; Lipschitz in θ from below
    assert best[0] <= min(sampled) + 1e-9
    assert best[0] >= min(sampled) - part.radius * step
    full = rotational_free_space(part, obs, tol).bottom_left()
    assert _objective(part, full.angle, full.x, full.y)[0] == pytest.approx(best[0], abs=1e-7)


@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow], derandomize=True)
@given(scenes(), st.booleans())
def test_bottom_left_rotating_is_the_whole_free_spaces_bottom_left(scene, nearly_round):
    """Every cut bottom_left_rotating makes (the contacts' bounds and the width and height ones, the
    angles they allow, the discs' verdicts on many contacts at once, a contact's stretch along its
    edge) keeps its answer the best of the whole free space's faces and vertices: the same
    objective, x then y, within the ties the objective accepts; on random scenes, and with a
    nearly round 24-gon as the part."""
    part, obs = scene
    if nearly_round:
        part = regular(24, 0.7, 0.05)
    tol = tol_for(obs)
    bl = bottom_left_rotating(part, obs, tol)
    full = rotational_free_space(part, obs, tol).bottom_left()
    assert (bl is None) == (full is None)
    if bl is None:
        return
    ours, theirs = _objective(part, bl.angle, bl.x, bl.y), _objective(part, full.angle, full.x, full.y)
    ties = 64 * tol.position
    assert ours[0] <= theirs[0] + ties
    assert ours[0] < theirs[0] - ties or ours[1] <= theirs[1] + ties
    poly = part.placed(bl.angle, bl.x, bl.y).to_shapely()
    assert poly.difference(allowed_region(obs)).area <= 1e-6 * poly.length


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow], derandomize=True)
@given(scenes(), st.floats(-7.0, 7.0), st.floats(0.0, 7.0))
def test_the_contacts_of_a_range_are_every_contact_with_an_arc_there(scene, lo, span):
    # ContactBuilder.contacts(range) drops, before making them, the contacts whose direction-test
    # arc misses the range: every contact with an arc there is kept, in the same order, and every
    # one dropped has none (ContactData.arcs, the math module's angles)
    from polyplace_cli.solver.rotation_contacts import ContactBuilder

    part, obs = scene
    tol = tol_for(obs)
    b = ContactBuilder(part, obs, tol)
    every = b.contacts()
    kept = b.contacts((lo, lo + span), tol.angle)
    key = [(c.contact, c.part_vertex, c.obstacle_vertex) for c in every]
    got = [(c.contact, c.part_vertex, c.obstacle_vertex) for c in kept]
    assert set(got) <= set(key) and got == [k for k in key if k in set(got)]
    with_arcs = [k for k, c in zip(key, every) if c.arcs(lo, lo + span, tol.angle)]
    assert set(with_arcs) <= set(got)
    if span >= 2 * math.pi:
        assert got == key


def test_a_question_over_part_of_the_turn_is_answered_as_with_every_contact(monkeypatch):
    # the contacts dropped for a range have infinite bounds and are never swept: the same answer,
    # bit for bit, as with every contact made
    from polyplace_cli.solver import rotation_contacts

    part = star(5, 0.35, 0.9, 0.1)
    obs = ObstacleSet(rect(0, 0, 4.5, 3.0), (rect(0, 0, 1.2, 1.0), star(4, 0.2, 0.5, 0.3).translated(3.0, 1.0)))
    tol = tol_for(obs)
    fewer = bottom_left_rotating(part, obs, tol, (0.3, 0.3 + 2 * math.pi / 5))
    monkeypatch.setattr(rotation_contacts, "_arcs_may_meet", lambda valid, angle_range, margin: None)
    every = bottom_left_rotating(part, obs, tol, (0.3, 0.3 + 2 * math.pi / 5))
    assert fewer is not None and (fewer.angle, fewer.x, fewer.y) == (every.angle, every.x, every.y)
    assert fewer.contacts == every.contacts


def test_contact_lower_bounds_hold_and_are_tight():
    """The lower bound of each contact's objective, computed exactly at the hull's breakpoints, is
    never above the least value a dense sampling of (θ, ξ) finds, and is that value where the
    sampling hits it (it was sampled with a Lipschitz slack of up to 5 mm on the samples' flange)."""
    from polyplace_cli.solver.rotation import _lower_bounds
    from polyplace_cli.solver.rotation_contacts import ContactBuilder

    for part in (star(3, 0.35, 0.9, 0.4), star(4, 0.3, 0.8, 0.1)):
        obs = ObstacleSet(rect(0, 0, 3.5, 2.5), (rect(0, 0, 1.2, 1.0), star(3, 0.3, 0.6, 0.5, 2.5, 1.5)))
        tol = tol_for(obs)
        b = ContactBuilder(part, obs, tol)
        contacts = b.contacts()
        bounds = _lower_bounds(b, contacts, 0.0, 2 * math.pi, tol.angle)
        gaps = []
        for cd, lb in zip(contacts, bounds):
            arcs = [(a, c) for a, c in cd.arcs(0.0, 2 * math.pi, tol.angle) if c > a + tol.angle]
            if not arcs:
                assert lb == np.inf
                continue
            th = np.concatenate([np.linspace(a, c, 2001) for a, c in arcs])
            far = (np.cos(th)[:, None] * part.outer[:, 0] - np.sin(th)[:, None] * part.outer[:, 1]).max(axis=1)
            least = min(float((cd.position(th, np.full_like(th, xi))[:, 0] + far).min()) for xi in (0.0, 0.5, 1.0))
            assert lb <= least + 1e-12
            gaps.append(least - lb)
        assert np.median(gaps) < 1e-9


def regular(n: int, r: float, phase: float = 0.0) -> Shape:
    t = phase + 2 * math.pi * np.arange(n) / n
    return Shape(np.column_stack([r * np.cos(t), r * np.sin(t)]))


@pytest.mark.parametrize("part", [star(3, 0.35, 0.9, 0.4), regular(9, 0.6, 0.1)], ids=["star", "9-gon"])
@pytest.mark.parametrize("floor", [-np.inf, 0.0], ids=["no floor", "the sheet's left edge"])
def test_the_angles_a_contact_keeps_are_those_its_bounds_allow(part, floor):
    """_arcs_within keeps of a contact's arcs exactly the angles where both lower bounds of its
    objective are at most the limit, solved rather than sampled: every angle where a dense sampling
    of the contact (its segment's ends and middle) and of the width bound (``floor`` + the turned
    hull's width) finds at most the limit is kept, and every sampled angle kept is one of them
    (before: a sampled bound with a Lipschitz slack, which kept every angle of a nearly round part)."""
    from polyplace_cli.solver.rotation import _arcs_within, _hull_breaks, _lower_bounds
    from polyplace_cli.solver.rotation_contacts import ContactBuilder

    obs = ObstacleSet(rect(0, 0, 3.5, 2.5), (rect(0, 0, 1.2, 1.0), star(3, 0.3, 0.6, 0.5, 2.5, 1.5)))
    tol = tol_for(obs)
    b = ContactBuilder(part, obs, tol)
    contacts = b.contacts()
    hull, breaks = _hull_breaks(part)
    bounds = _lower_bounds(b, contacts, 0.0, 2 * math.pi, tol.angle)
    kept_total = full_total = 0.0
    for cd, lb in zip(contacts, bounds):
        arcs = [(a, c) for a, c in cd.arcs(0.0, 2 * math.pi, tol.angle) if c > a + tol.angle]
        if not arcs:
            continue
        for limit in (lb + 0.002, lb + 0.05, lb + 0.3, lb + 1.5):
            kept = _arcs_within(b, cd, arcs, limit, hull, breaks, floor)
            th = np.concatenate([np.linspace(a, c, 4001) for a, c in arcs])
            X = np.cos(th)[:, None] * part.outer[:, 0] - np.sin(th)[:, None] * part.outer[:, 1]
            least = np.min([cd.position(th, np.full_like(th, xi))[:, 0] + X.max(axis=1) for xi in (0.0, 0.5, 1.0)],
                           axis=0)
            if np.isfinite(floor):
                least = np.maximum(least, floor + X.max(axis=1) - X.min(axis=1))
            inside = np.zeros(len(th), dtype=bool)
            for a, c in kept:
                assert any(a0 <= a <= c <= c0 for a0, c0 in arcs)
                inside |= (th >= a - 1e-12) & (th <= c + 1e-12)
            assert inside[least <= limit].all(), (cd.contact, limit)
            assert (least[inside] <= limit + 1e-7).all(), (cd.contact, limit)
            kept_total += sum(c - a for a, c in kept)
            full_total += sum(c - a for a, c in arcs)
    assert kept_total < 0.6 * full_total


def ties_in(arcs, part: Shape) -> np.ndarray:
    """Every angle within ``arcs`` where two of the part's vertices turned by it have the same x, or
    the same y: where the extremes of its width and height may change hands (their least values lie
    at such angles or at the arcs' ends)."""
    d = (part.outer[:, None, :] - part.outer[None, :, :]).reshape(-1, 2)
    d = d[np.hypot(d[:, 0], d[:, 1]) > 0]
    base = np.concatenate([np.arctan2(d[:, 0], d[:, 1]), np.arctan2(-d[:, 1], d[:, 0])])
    out = []
    for a, c in arcs:
        t = a + np.mod(base - a, math.pi)  # each tie repeats every half turn
        out.extend([t[t <= c], t[t + math.pi <= c] + math.pi, [a, c]])
    return np.concatenate(out)


def test_the_width_cut_holds_the_arcs_past_a_full_turn():
    """Regression: a contact's arc over a full turn may end past 2π; the width cut made once per query
    must cut it as one made for that arc alone does (cut at 2π, a hide's question lost the end of
    an arc that held its best placement: 6,069.8 instead of 6,053.6)."""
    from polyplace_cli.solver.rotation import _arcs_within, _Best, _width_cut
    from polyplace_cli.solver.rotation_contacts import ContactBuilder

    part = star(3, 0.35, 0.9, 0.4)
    obs = ObstacleSet(rect(0, 0, 3.5, 2.5), (rect(0, 0, 1.2, 1.0), star(3, 0.3, 0.6, 0.5, 2.5, 1.5)))
    tol = tol_for(obs)
    b = ContactBuilder(part, obs, tol)
    best = _Best(part, tol)
    widths = _width_cut(best, 0.0, 0.0, 2 * math.pi)
    past = 0
    for cd in b.contacts():
        arcs = cd.arcs(0.0, 2 * math.pi, tol.angle)
        past += any(hi > 2 * math.pi + 0.01 for _, hi in arcs)
        for limit in (2.0, 3.0):
            alone = _arcs_within(b, cd, arcs, limit, best.hull, best.breaks, 0.0)
            shared = _arcs_within(b, cd, arcs, limit, best.hull, best.breaks, 0.0, widths)
            assert len(shared) == len(alone), cd.contact
            assert np.allclose(np.array(shared).reshape(-1, 2), np.array(alone).reshape(-1, 2), rtol=0, atol=1e-12)
    assert past > 0


@pytest.mark.parametrize("floor", [-np.inf, 0.0])
def test_the_bounds_of_every_contact_at_once_are_those_of_each_alone(floor):
    """_bounds takes each arc's least value at the break angles by a range minimum over values made
    once: the same bounds as the contact by contact evaluation at its arc's ends and breaks."""
    from polyplace_cli.solver.rotation import _bound_ends, _bounds, _hull_breaks
    from polyplace_cli.solver.rotation_contacts import ContactBuilder

    part = regular(9, 0.6, 0.1)
    obs = ObstacleSet(rect(0, 0, 3.5, 2.5), (rect(0, 0, 1.2, 1.0), star(3, 0.3, 0.6, 0.5, 2.5, 1.5)))
    tol = tol_for(obs)
    b = ContactBuilder(part, obs, tol)
    contacts = b.contacts()
    hull, breaks = _hull_breaks(part)
    own, width = _bounds(b, contacts, 0.0, 2 * math.pi, tol.angle, (hull, breaks), floor)
    both = np.concatenate([breaks, breaks + math.pi])
    pts = b.P.points
    for cd, o, w in zip(contacts, own, width):
        arcs = [(a, c) for a, c in cd.arcs(0.0, 2 * math.pi, tol.angle) if c > a + tol.angle]
        if not arcs:
            assert o == np.inf and w == -np.inf
            continue
        th = np.concatenate([np.concatenate([[a, c], (a + np.mod(both - a, 2 * math.pi))[a + np.mod(both - a, 2 * math.pi)
                                                                                         < c]]) for a, c in arcs])
        X = np.cos(th)[:, None] * hull[:, 0] - np.sin(th)[:, None] * hull[:, 1]
        H = X.max(axis=1)
        least = min((H - (np.cos(th) * pts[v, 0] - np.sin(th) * pts[v, 1])).min() for v in _bound_ends(b, cd))
        assert o == pytest.approx(cd.x_lower + least, abs=1e-9)
        if np.isfinite(floor):
            assert w == pytest.approx(floor + (H - X.min(axis=1)).min(), abs=1e-9)
        else:
            assert w == -np.inf


def test_the_width_and_height_bounds_are_exact():
    """_bounds' second bound (the container's least x + the turned hull's width) and _least_height
    are the least values over each contact's arcs: never above a dense sampling of them, and equal to
    it up to the sampling's step (their least values lie at the arcs' ends and the hull's breaks)."""
    from polyplace_cli.solver.rotation import _bounds, _hull_breaks, _least_height
    from polyplace_cli.solver.rotation_contacts import ContactBuilder

    for part in (star(3, 0.35, 0.9, 0.4), regular(9, 0.6, 0.1), regular(40, 0.6, 0.05)):
        obs = ObstacleSet(rect(0, 0, 3.5, 2.5), (rect(0, 0, 1.2, 1.0),))
        tol = tol_for(obs)
        b = ContactBuilder(part, obs, tol)
        contacts = b.contacts()
        hull, breaks = _hull_breaks(part)
        own, width = _bounds(b, contacts, 0.0, 2 * math.pi, tol.angle, (hull, breaks), 0.25)
        assert np.array_equal(own, _bounds(b, contacts, 0.0, 2 * math.pi, tol.angle, (hull, breaks))[0])
        gaps = []
        for cd, w in zip(contacts[::7], width[::7]):
            arcs = [(a, c) for a, c in cd.arcs(0.0, 2 * math.pi, tol.angle) if c > a + tol.angle]
            if not arcs:
                assert w == -np.inf
                continue
            th = np.concatenate([np.linspace(a, c, 3001) for a, c in arcs] + [ties_in(arcs, part)])
            X = np.cos(th)[:, None] * part.outer[:, 0] - np.sin(th)[:, None] * part.outer[:, 1]
            Y = np.sin(th)[:, None] * part.outer[:, 0] + np.cos(th)[:, None] * part.outer[:, 1]
            sampled = 0.25 + float((X.max(axis=1) - X.min(axis=1)).min())
            assert w <= sampled + 1e-12
            gaps.append(sampled - w)
            h = _least_height(arcs, hull, breaks)
            sampled_h = float((Y.max(axis=1) - Y.min(axis=1)).min())
            assert h <= sampled_h + 1e-12
            gaps.append(sampled_h - h)
        assert max(gaps) < 1e-5 and np.median(gaps) < 1e-9


def test_a_round_parts_tied_contacts_are_not_swept(monkeypatch):
    """Regression: every vertex of a nearly round part is a contact with the sheet's left and bottom
    edges whose bound of the objective ties the best placement's (the 85-gon of the samples' flange:
    231 contacts swept, 41 s, for the first part on an empty sheet). The part's width above the
    sheet's least x, and its height above the least y, bound every placement of every contact: the
    answer equals the least width and its height, and next to nothing is swept."""
    from polyplace_cli.solver import rotation

    swept = []
    sweep = rotation._sweep_contact

    def counting(*args, **kwargs):
        swept.append(None)
        return sweep(*args, **kwargs)

    monkeypatch.setattr(rotation, "_sweep_contact", counting)
    part = regular(48, 1.0, 0.013)
    obs = ObstacleSet(rect(0, 0, 10.0, 6.0), ())
    tol = tol_for(obs)
    bl = bottom_left_rotating(part, obs, tol)
    assert len(swept) <= 4
    th = ties_in([(0.0, 2 * math.pi)], part)
    X = np.cos(th)[:, None] * part.outer[:, 0] - np.sin(th)[:, None] * part.outer[:, 1]
    width = X.max(axis=1) - X.min(axis=1)
    ours = _objective(part, bl.angle, bl.x, bl.y)
    assert ours[0] == pytest.approx(width.min(), abs=1e-7)
    Y = part.outer @ rotation_matrix(bl.angle).T
    assert ours[1] == pytest.approx(Y[:, 1].max() - Y[:, 1].min(), abs=1e-7)  # on the sheet's floor
    poly = part.placed(bl.angle, bl.x, bl.y).to_shapely()
    assert poly.difference(allowed_region(obs)).area <= 1e-6 * poly.length


def test_the_objectives_kinks_are_candidates():
    """Regression: along a face's bounding curve the objective (the part's max x) has a kink where the
    part's furthest vertex changes, and its least value was there, between two of the nine samples:
    the face was passed over. The kinks are samples now; bottom-left and the whole free space agree,
    and both find the lower y at the same x (before: y = 2.5 and, once the far wall left the
    contact's reach, x = 1.3557)."""
    part = star(3, 0.35, 0.9, 0.4)
    obs = ObstacleSet(rect(0, 0, 3.5, 2.5), (rect(0, 0, 1.2, 1.0),))
    tol = tol_for(obs)
    bl = bottom_left_rotating(part, obs, tol)
    full = rotational_free_space(part, obs, tol).bottom_left()
    ours, theirs = _objective(part, bl.angle, bl.x, bl.y), _objective(part, full.angle, full.x, full.y)
    assert ours == pytest.approx(theirs, abs=1e-7)
    assert ours[0] == pytest.approx(1.35, abs=1e-7) and ours[1] < 2.45


def test_bottom_left_rotating_on_a_long_strip_looks_only_near_the_best(monkeypatch):
    """A contact on a long edge (a strip's bottom) is cut to where it could beat the incumbent, and
    every contact's angles to where its bound allows it to: the answer is the one the whole free
    space gives, and the contacts along the long edges are cut."""
    from polyplace_cli.solver import rotation

    part = star(3, 0.35, 0.9, 0.4)
    placed = tuple(star(3, 0.3, 0.7, 0.3 * i, 1.2 + 1.9 * i, 1.0 + 0.6 * (i % 2)) for i in range(6))
    obs = ObstacleSet(rect(0, 0, 14.0, 2.5), placed)
    tol = tol_for(obs)
    cut = []
    within = rotation._within

    def recording(builder, cd, least, limit):
        out = within(builder, cd, least, limit)
        if out is not cd:
            cut.append(None if out is None else float(np.hypot(*out.e) / np.hypot(*cd.e)))
        return out

    arcs_within = rotation._arcs_within
    angles = []  # per contact swept with an incumbent: the share of its arcs' angles kept

    def recording_arcs(*args):
        out = arcs_within(*args)
        arcs = args[2]
        if arcs:
            angles.append(sum(b - a for a, b in out) / sum(b - a for a, b in arcs))
        return out

    monkeypatch.setattr(rotation, "_within", recording)
    monkeypatch.setattr(rotation, "_arcs_within", recording_arcs)
    bl = bottom_left_rotating(part, obs, tol)
    full = rotational_free_space(part, obs, tol).bottom_left()
    assert _objective(part, bl.angle, bl.x, bl.y) == pytest.approx(_objective(part, full.angle, full.x, full.y),
                                                                   abs=1e-7)
    assert any(c is not None and c < 0.25 for c in cut)
    assert min(angles) < 0.2  # the angles where a contact cannot win are not swept
    poly = part.placed(bl.angle, bl.x, bl.y).to_shapely()
    assert poly.difference(allowed_region(obs)).area <= 1e-6 * poly.length


@pytest.mark.parametrize("part", [rect(0, 0, 1.6, 1.0), star(4, 0.35, 0.8, 0.2), star(3, 0.3, 0.9, 0.1)],
                         ids=["rectangle", "4-star", "3-star"])
def test_a_contact_swept_only_where_the_discs_may_be_clear_along_it(monkeypatch, part):
    """A vertex–edge contact is swept only over the stretch of its edge where the part's discs may
    all be clear (the samples' star met 1,910 pairs along a sheet's edge where they are clear over
    a third of it: 86 s, now 16 s, the same answer): on a crowded sheet the answer is the whole
    free space's, and stretches are cut."""
    from polyplace_cli.solver import rotation

    narrow = []
    disc_arcs = rotation.disc_arcs

    def recording(*args, **kwargs):
        out = disc_arcs(*args, **kwargs)
        (x0, x1) = out[1]
        if out[0] and x1 - x0 < 0.8:
            narrow.append(x1 - x0)
        return out

    monkeypatch.setattr(rotation, "disc_arcs", recording)
    placed = (rect(1.2, 1.0, 2.4, 2.6), star(3, 0.4, 0.9, 0.3, 4.5, 1.2), rect(3.4, 2.8, 6, 4), rect(0, 0, 1.0, 0.9))
    obs = ObstacleSet(rect(0, 0, 6, 4), placed)
    tol = tol_for(obs)
    bl = bottom_left_rotating(part, obs, tol)
    full = rotational_free_space(part, obs, tol).bottom_left()
    assert _objective(part, bl.angle, bl.x, bl.y) == pytest.approx(_objective(part, full.angle, full.x, full.y),
                                                                   abs=1e-7)
    assert narrow
    poly = part.placed(bl.angle, bl.x, bl.y).to_shapely()
    assert poly.difference(allowed_region(obs)).area <= 1e-6 * poly.length


def test_a_stop_reaches_inside_one_contacts_sweep(monkeypatch):
    """Regression: one contact's sweep on the samples ran for minutes, and SIGTERM waited for it.
    ``stop`` is asked between the sweep's batches of slabs too; stopped, the query has no answer."""
    from polyplace_cli.solver import rotation
    from polyplace_cli.solver.types import Interrupted

    part = star(3, 0.35, 0.9, 0.4)
    obs = ObstacleSet(rect(0, 0, 3.5, 2.5), (rect(0, 0, 1.2, 1.0),))
    tol = tol_for(obs)
    seed_angles = 4
    calls, finished = [], []
    faces_of_contact = rotation.faces_of_contact
    monkeypatch.setattr(rotation, "faces_of_contact", lambda *a: finished.append(1) or faces_of_contact(*a))

    def stop():
        calls.append(1)
        # the seed angles' checks and the first contact's pass; then stop, inside that contact's sweep
        return len(calls) > seed_angles + 1

    with pytest.raises(Interrupted):
        bottom_left_rotating(part, obs, tol, seed_angles=seed_angles, stop=stop)
    assert not finished and len(calls) == seed_angles + 2


# -- outputs -------------------------------------------------------------------------
def test_to_json_has_faces_and_vertices():
    part = star(3, 0.4, 0.8)
    obs = ObstacleSet(rect(0, 0, 3, 2))
    rfs = rotational_free_space(part, obs, tol_for(obs))
    doc = json.loads(json.dumps(rfs.to_json()))
    assert doc["faces"] and doc["vertices"]
    f = doc["faces"][0]
    assert {"contact", "angle_range_deg", "low", "up", "placement", "feasible"} <= set(f)
    v = doc["vertices"][0]
    assert len(v["contacts"]) >= 3 and {"angle_deg", "x", "y"} <= set(v)
    # a face's curves reproduce its cross-section
    face = rfs.feasible_faces[0]
    th = 0.5 * (face.theta_lo + face.theta_hi)
    lo = np.clip(np.polyval([0], 0) + (f["low"]["num"][0] * math.cos(th) + f["low"]["num"][1] * math.sin(th) + f["low"]["num"][2])
                 / (f["low"]["den"][0] * math.cos(th) + f["low"]["den"][1] * math.sin(th) + f["low"]["den"][2]), 0, 1)
    assert lo == pytest.approx(float(np.clip(face.low.value(th), 0, 1)))


def test_angle_range_restricts_the_sweep():
    part = star(3, 0.4, 0.8)
    obs = ObstacleSet(rect(0, 0, 3, 2))
    tol = tol_for(obs)
    rfs = rotational_free_space(part, obs, tol, angle_range=(0.2, 0.9))
    assert all(0.2 - 1e-12 <= f.theta_lo <= f.theta_hi <= 0.9 + 1e-12 for f in rfs.faces)
    assert_slice_equals_fixed(rfs, part, obs, 0.5, tol)
    assert rfs.slice(1.5).is_empty


# -- mesh and picture -----------------------------------------------------------------
def _small_rfs():
    part = star(3, 0.4, 0.8)
    obs = ObstacleSet(rect(0, 0, 3, 2))
    return rotational_free_space(part, obs, tol_for(obs))


def test_obj_and_ply_meshes_lie_on_the_faces(tmp_path):
    from polyplace_cli.io.mesh import triangulate, write_obj, write_ply

    rfs = _small_rfs()
    V, T, scale = triangulate(rfs, theta_scale=2.0)
    assert scale == 2.0 and len(T) > 0 and T.max() < len(V)
    # every mesh vertex is a point of a face's cross-section at θ = z / scale
    faces = rfs.feasible_faces
    rng = np.random.default_rng(RNG_SEED)
    for i in rng.choice(len(V), size=50, replace=False):
        x, y, z = V[i]
        th = z / scale
        d = min(shapely.LineString(f.segment(th)).distance(shapely.Point(x, y)) if
                np.hypot(*np.subtract(*f.segment(th))) > 0 else math.hypot(x - f.segment(th)[0][0], y - f.segment(th)[0][1])
                for f in faces if f.contains_angle(th, 1e-9))
        assert d <= 1e-9
    obj = write_obj(tmp_path / "fs.obj", rfs)
    text = obj.read_text().splitlines()
    assert text[1].startswith("# z = theta_rad * ")
    assert sum(line.startswith("v ") for line in text) == len(triangulate(rfs)[0])
    assert sum(line.startswith("f ") for line in text) == len(triangulate(rfs)[1])
    ply = write_ply(tmp_path / "fs.ply", rfs, theta_scale=1.0).read_text().splitlines()
    n_v = int(next(line for line in ply if line.startswith("element vertex")).split()[-1])
    n_f = int(next(line for line in ply if line.startswith("element face")).split()[-1])
    body = ply[ply.index("end_header") + 1:]
    assert len(body) == n_v + n_f and body[-1].startswith("3 ")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["fs.obj", "fs.ply"]  # no temporary files left


def test_png_picture(tmp_path):
    from polyplace_cli.render.rotation import write_png

    path = write_png(tmp_path / "fs.png", _small_rfs(), size=(4, 3), dpi=60)
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 5000
    assert [p.name for p in tmp_path.iterdir()] == ["fs.png"]
