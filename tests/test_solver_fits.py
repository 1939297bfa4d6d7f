"""The disc test that answers 'fits nowhere' before a rotating query (solver/fits.py).

It may only say so when no placement at any angle passes the feasibility test's first stage: held
to a dense sampling of the distance to the eroded pieces, to the rotating solver's own answer
(None) on the scenes it cuts short, and to exact fits, which it must leave to the solver.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st

from polyplace_cli.geometry import Shape, Tolerance
from polyplace_cli.solver import fits
from polyplace_cli.solver.feasibility import AllowedRegion
from polyplace_cli.solver.rotation import bottom_left_rotating
from polyplace_cli.solver.types import ObstacleSet

from shapes import rect, star


def _allowed(container, placed=()):
    obs = ObstacleSet(container, tuple(placed))
    return obs, AllowedRegion(obs, Tolerance.for_bounds(container.bounds))


def test_inscribed_radius_is_a_disc_inside_the_part():
    for shape, largest in ((rect(0, 0, 4, 2), 1.0), (star(5, 1.0, 2.0), None), (rect(1, 1, 2, 9), 0.5)):
        r = fits.inscribed_radius(shape)
        assert r > 0
        if largest is not None:
            assert largest * (1 - 2e-3) <= r <= largest + 1e-12
    # a frame 1 wide: its largest disc sits in a corner, 2 - sqrt 2 from both outer edges and the hole's corner
    holed = Shape(rect(0, 0, 6, 6).outer, (rect(1, 1, 5, 5).outer,))
    assert 0.58 <= fits.inscribed_radius(holed) <= 2 - 2 ** 0.5 + 1e-12


@settings(max_examples=25, deadline=None)
@given(st.lists(st.tuples(st.floats(0, 9), st.floats(0, 5), st.floats(0.5, 4), st.floats(0.5, 3)), max_size=6),
       st.floats(0.2, 2.0))
def test_no_disc_means_no_sampled_point_is_that_far_from_the_pieces(boxes, radius):
    container = rect(0, 0, 10, 6)
    placed = [rect(x, y, min(x + w, 10), min(y + h, 6)) for x, y, w, h in boxes]
    _, allowed = _allowed(container, placed)
    held = fits.holds(allowed, container.bounds, radius)
    xs, ys = np.meshgrid(np.linspace(0, 10, 201), np.linspace(0, 6, 121))
    far = allowed.distances(xs.ravel(), ys.ravel()).max()
    if not held:
        assert far < radius
    if far >= radius + 0.1:
        assert held


def test_distances_are_shapelys_to_the_eroded_pieces():
    container = rect(0, 0, 10, 6)
    _, allowed = _allowed(container, [rect(2, 2, 4, 4), star(5, 0.5, 1.0, 0.0, 7, 3)])
    rng = np.random.default_rng(1)
    x, y = rng.uniform(-1, 11, 300), rng.uniform(-1, 7, 300)
    want = np.min([shapely.distance(shapely.points(x, y), g) for g in allowed.pieces], axis=0)
    assert np.array_equal(allowed.distances(x, y), want)


def test_an_exact_fit_is_left_to_the_solver_and_a_narrower_gap_is_not():
    """A 2 x 2 square in a gap exactly 2 wide (its inscribed disc exactly as wide): may fit, and the
    rotating solver finds it; in a gap 1e-3 narrower it fits nowhere, and the solver agrees."""
    container = rect(0, 0, 10, 2)
    part = rect(0, 0, 2, 2)
    for gap, fits_there in ((2.0, True), (2.0 - 1e-3, False)):
        placed = (rect(0, 0, 4, 2), rect(4 + gap, 0, 10, 2))
        obs, allowed = _allowed(container, placed)
        assert fits.fits_nowhere(part, allowed) is not fits_there
        tol = Tolerance.for_bounds(container.bounds)
        bl = bottom_left_rotating(part, obs, tol, seed_angles=4)
        assert (bl is not None) is fits_there
        if fits_there:
            x0, y0, x1, y1 = part.placed(bl.angle, bl.x, bl.y).bounds
            assert (x0, x1) == pytest.approx((4.0, 6.0), abs=1e-6)


@pytest.mark.parametrize("k", range(4))
def test_the_short_answer_is_the_solvers_answer(monkeypatch, k):
    """Scenes where the disc test answers: the rotating solver, made to sweep anyway, finds nothing."""
    from polyplace_cli.solver import rotation

    rng = np.random.default_rng(k)
    container = rect(0, 0, 6, 4)
    placed = tuple(star(3, 0.4, 0.9, float(rng.uniform(0, 1)), float(cx), float(cy))
                   for cx, cy in ((1.2, 1.0), (3.0, 2.8), (4.8, 1.1), (1.4, 3.0), (3.1, 0.9), (4.9, 3.0)))
    part = rect(0, 0, 2.2, 1.6).translated(-1.1, -0.8)
    obs, allowed = _allowed(container, placed)
    assert fits.fits_nowhere(part, allowed)
    monkeypatch.setattr(rotation, "fits_nowhere", lambda *a: False)
    assert bottom_left_rotating(part, obs, Tolerance.for_bounds(container.bounds), seed_angles=8) is None


def test_a_part_too_big_for_the_free_space_is_answered_at_once(monkeypatch):
    from polyplace_cli.solver import rotation

    asked = []
    monkeypatch.setattr(rotation.ContactBuilder, "contacts", lambda self: asked.append(1) or [])
    obs, _ = _allowed(rect(0, 0, 10, 6), (rect(0, 0, 10, 3.5),))  # a band 2.5 high left
    assert bottom_left_rotating(rect(0, 0, 3, 2.6), obs, Tolerance.for_bounds((0, 0, 10, 6))) is None
    assert not asked


def _shape(poly) -> Shape:
    return Shape.from_shapely(shapely.geometry.polygon.orient(poly, 1.0))


@pytest.mark.parametrize("poly", [shapely.box(0, 0, 6, 1), shapely.Polygon([(0, 0), (6, 0), (6, 1), (1, 1), (1, 5), (0, 5)]),
                                  shapely.Point(0, 0).buffer(2.0, quad_segs=16), star(5, 1.0, 2.5).to_shapely()])
def test_probe_segments_lie_that_far_inside_the_part(poly):
    from polyplace_cli.solver.fits import _long_segment

    shape = _shape(poly)
    r = fits.inscribed_radius(shape)
    found = 0
    for f in (0.9, 0.7, 0.5):
        rho = f * r
        seg = _long_segment(poly, shapely.buffer(poly, -1.01 * rho, quad_segs=8), rho)
        if seg is None:
            continue
        found += 1
        t = np.linspace(0, 1, 2001)[:, None]
        pts = shapely.points(seg[0] + t * (seg[1] - seg[0]))
        assert shapely.contains(poly, pts).all()
        assert shapely.distance(pts, poly.boundary).min() >= rho * (1 - 1e-9)
    assert found
    assert [p for p in fits.probes(shape) if p[1] > 0]


def test_a_bar_too_long_for_every_pocket_fits_nowhere_and_one_that_fits_across_a_pocket_does_not():
    """The disc of a 5 x 0.5 bar fits the 4 x 4 pockets; its segment probe tells the two cases apart:
    5 long it fits a pocket only diagonally ((5 + 0.5) / sqrt 2 < 4), 5.8 long not at all."""
    from polyplace_cli.solver import rotation

    container = rect(0, 0, 13, 4)
    placed = (rect(4, 0, 4.5, 4), rect(8.5, 0, 9, 4))  # pockets 4 x 4 wide
    tol = Tolerance.for_bounds(container.bounds)
    for length, fits_there in ((5.0, True), (5.8, False)):
        bar = rect(0, 0, length, 0.5)
        obs, allowed = _allowed(container, placed)
        assert fits.probes(bar)[0][0] == pytest.approx(0.25, rel=2e-3)
        assert fits.holds(allowed, container.bounds, fits.probes(bar)[0][0])  # the disc is no help
        assert fits.fits_nowhere(bar, allowed) is not fits_there
        if fits_there:
            bl = bottom_left_rotating(bar, obs, tol, seed_angles=8)
            assert bl is not None and 0.5 < bl.angle % (math.pi / 2) < 1.1  # across the pocket
        else:
            with pytest.MonkeyPatch.context() as mp:
                mp.setattr(rotation, "fits_nowhere", lambda *a: False)
                assert bottom_left_rotating(bar, obs, tol, seed_angles=8) is None


@settings(max_examples=60, deadline=None)
@given(st.sets(st.tuples(st.integers(0, 12), st.integers(0, 12)), min_size=1, max_size=60))
def test_clusters_are_the_8_connected_components(cells):
    from polyplace_cli.solver.fits import _clusters

    cells = sorted(cells)
    i = np.array([c[0] for c in cells])
    j = np.array([c[1] for c in cells])
    labels = _clusters(i, j)
    # breadth first search, cell by cell
    index = {c: k for k, c in enumerate(cells)}
    want = [-1] * len(cells)
    for k, c in enumerate(cells):
        if want[k] >= 0:
            continue
        want[k], todo = k, [c]
        while todo:
            a, b = todo.pop()
            for da in (-1, 0, 1):
                for db in (-1, 0, 1):
                    n = index.get((a + da, b + db))
                    if n is not None and want[n] < 0:
                        want[n] = k
                        todo.append((a + da, b + db))
    same = labels[:, None] == labels[None, :]
    assert np.array_equal(same, np.array(want)[:, None] == np.array(want)[None, :])


def test_an_outline_crossing_itself_gets_no_probes():
    bow = Shape(np.array([[0.0, 0.0], [4.0, 4.0], [4.0, 0.0], [0.0, 4.0]]))
    assert fits.probes(bow) == []
    obs, allowed = _allowed(rect(0, 0, 10, 6), (rect(0, 0, 10, 5),))
    assert not fits.fits_nowhere(bow, allowed)


def _crowded_contacts(part):
    """(allowed region, contact, its arcs) of ``part`` on a crowded 6 x 4 sheet, every contact whose
    direction-test arcs are not empty."""
    from polyplace_cli.solver.rotation_contacts import ContactBuilder

    container = rect(0, 0, 6, 4)
    placed = (rect(1.2, 1.0, 2.4, 2.6), star(3, 0.4, 0.9, 0.3, 4.5, 1.2), rect(3.4, 2.8, 6, 4))
    obs, allowed = _allowed(container, placed)
    tol = Tolerance.for_bounds(container.bounds)
    for cd in ContactBuilder(part, obs, tol).contacts():
        arcs = [(a, b) for a, b in cd.arcs(0.0, 2 * math.pi, tol.angle) if b > a + tol.angle]
        if arcs:
            yield allowed, cd, arcs


def _disc_samples(allowed, cd, arcs, centre, r, n_theta):
    """A grid of (θ, ξ) over the contact's arcs (n_theta angles an arc, 41 ξ): the angles, the grid,
    the part's reference point there, and where the disc (centre, r) is clear of the pieces."""
    th = np.concatenate([np.linspace(a, b, n_theta) for a, b in arcs])
    T, X = np.meshgrid(th, np.linspace(0, 1, 41), indexing="ij")
    u = cd.position(T, X)
    c, s = np.cos(T), np.sin(T)
    wx = u[..., 0] + c * centre[0] - s * centre[1]
    wy = u[..., 1] + s * centre[0] + c * centre[1]
    return th, T, X, u, allowed.distances(wx.ravel(), wy.ravel()).reshape(T.shape) >= r


def test_disc_arcs_keep_every_angle_where_the_disc_is_clear_somewhere_on_the_contact():
    """disc_arcs leaves out of a contact's sweep the angles where the part's disc, wherever it is along
    the contact, comes nearer an eroded piece than its radius: at every angle where a dense sampling
    of ξ finds the disc's centre that far, the angle is kept, and every such ξ lies within the extent
    it gives along the contact; on a crowded sheet it does cut, both."""
    part = rect(0, 0, 1.6, 1.0)
    centre, r = fits.inscribed_disc(part)
    assert r == pytest.approx(0.5, rel=2e-3)
    kept_total = full_total = 0.0
    narrow = 0
    for allowed, cd, arcs in _crowded_contacts(part):
        kept = fits.disc_arcs(allowed, cd, arcs, [(centre, r)])
        th, T, X, u, clear_at = _disc_samples(allowed, cd, arcs, centre, r, 721)
        clear = clear_at.any(axis=1)
        need = th[clear]
        inside = np.zeros(len(need), dtype=bool)
        for a, b in kept:
            inside |= (need >= a - 1e-12) & (need <= b + 1e-12)
        assert inside.all(), cd.contact
        # the extent along the contact holds every ξ where the disc is clear, at any angle
        again, (x0, x1) = fits.disc_arcs(allowed, cd, arcs, [(centre, r)], extent=True)
        assert again == kept
        assert ((X[clear_at] >= x0 - 1e-12) & (X[clear_at] <= x1 + 1e-12)).all(), cd.contact
        narrow += x1 - x0 < 0.8
        kept_total += sum(b - a for a, b in kept)
        full_total += sum(b - a for a, b in arcs)
    assert kept_total < 0.7 * full_total
    assert narrow >= 3


@settings(max_examples=30, deadline=None)
@given(st.sampled_from([rect(0, 0, 4, 0.6), rect(0, 0, 2, 2)]) | st.builds(star, st.integers(3, 7), st.floats(0.3, 1.0),
                                                                         st.floats(1.2, 3.0)))
def test_the_probe_discs_lie_inside_the_part_far_apart(shape):
    c0, r0 = fits.inscribed_disc(shape)
    discs = fits.probe_discs(shape)
    assert discs[0][1] == r0 and np.array_equal(discs[0][0], c0)
    poly = shape.to_shapely()
    for i, (c, r) in enumerate(discs):
        assert r >= fits.PROBE_FLOOR * r0 - 1e-12
        # the disc (a polygon inscribed in it, a hair smaller) inside the part
        assert poly.buffer(1e-9).contains(shapely.Point(c).buffer(r * (1 - 1e-6), quad_segs=64))
        for c2, _ in discs[:i]:
            assert np.hypot(*(c - c2)) >= r0 - 1e-12
    assert len(discs) <= 1 + fits.PROBES


def test_the_discs_together_keep_every_angle_where_the_part_is_feasible():
    """With all the probe discs, disc_arcs still keeps every angle where the part itself has a
    feasible placement along the contact (sampled), and every ξ of them within its extent along
    the contact; and it cuts more than the one disc did."""
    part = rect(0, 0, 2.4, 0.7)  # long: its middle disc is clear where its ends are not
    discs = fits.probe_discs(part)
    assert len(discs) > 1
    one = many = 0.0
    for allowed, cd, arcs in _crowded_contacts(part):
        kept = fits.disc_arcs(allowed, cd, arcs, discs)
        one += sum(b - a for a, b in fits.disc_arcs(allowed, cd, arcs, discs[:1]))
        many += sum(b - a for a, b in kept)
        x0, x1 = fits.disc_arcs(allowed, cd, arcs, discs, extent=True)[1]
        xi = np.linspace(0, 1, 21)
        for a, b in arcs:
            for t in np.linspace(a, b, 61):
                u = cd.position(np.full(len(xi), t), xi)
                ok = allowed.contains(part, float(t), u, exact=False)
                if ok.any():
                    assert any(lo - 1e-12 <= t <= hi + 1e-12 for lo, hi in kept), (cd.contact, t)
                    assert x0 - 1e-12 <= xi[ok].min() and xi[ok].max() <= x1 + 1e-12, (cd.contact, t)
    assert many < one


def test_disc_arcs_with_an_objective_keep_every_clear_placement_under_the_limit():
    """With ``objective=(hull, limit)`` disc_arcs also drops the cells where the turned part's max x
    stays above the limit: every sampled (θ, ξ) where the disc is clear and the part's max x is at
    most the limit still has its angle kept and its ξ within the extent; and it cuts more than the
    discs alone."""
    from polyplace_cli.solver.rotation import _hull_breaks

    part = rect(0, 0, 1.6, 1.0)
    centre, r = fits.inscribed_disc(part)
    hull = _hull_breaks(part)[0]
    alone = with_limit = 0.0
    for allowed, cd, arcs in _crowded_contacts(part):
        _, T, X, u, clear = _disc_samples(allowed, cd, arcs, centre, r, 361)
        c, s = np.cos(T), np.sin(T)
        far = u[..., 0] + (c[..., None] * part.outer[:, 0] - s[..., None] * part.outer[:, 1]).max(axis=-1)
        limit = float(np.median(far))
        kept, (x0, x1) = fits.disc_arcs(allowed, cd, arcs, [(centre, r)], extent=True, objective=(hull, limit))
        need = clear & (far <= limit)
        for t, x in zip(T[need], X[need]):
            assert any(lo - 1e-12 <= t <= hi + 1e-12 for lo, hi in kept), (cd.contact, t)
            assert x0 - 1e-12 <= x <= x1 + 1e-12, (cd.contact, x)
        alone += sum(b - a for a, b in fits.disc_arcs(allowed, cd, arcs, [(centre, r)]))
        with_limit += sum(b - a for a, b in kept)
    assert with_limit < 0.9 * alone


def test_contacts_the_discs_rule_out_at_once(monkeypatch):
    """clear_nowhere asks the first level of disc_arcs' cells of many contacts at once: a contact it
    rules out is one disc_arcs keeps no angle of, and has no sampled feasible placement; on a crowded
    sheet it rules out a good share; in batches small enough to be split, the same answers."""
    part = rect(0, 0, 2.4, 0.7)
    discs = fits.probe_discs(part)
    got = list(_crowded_contacts(part))
    allowed = got[0][0]
    cds, arcs_list = [cd for _, cd, _ in got], [arcs for _, _, arcs in got]
    dead = fits.clear_nowhere(allowed, cds, arcs_list, discs)
    assert dead.sum() >= 0.2 * len(dead)
    xi = np.linspace(0, 1, 21)
    for cd, arcs, gone in zip(cds, arcs_list, dead):
        if not gone:
            continue
        assert fits.disc_arcs(allowed, cd, arcs, discs) == []
        for a, b in arcs:
            for t in np.linspace(a, b, 31):
                u = cd.position(np.full(len(xi), t), xi)
                assert not allowed.contains(part, float(t), u, exact=False).any(), (cd.contact, t)
    monkeypatch.setattr(fits, "_CELLS_AT_ONCE", 50)
    assert np.array_equal(fits.clear_nowhere(allowed, cds, arcs_list, discs), dead)


def test_the_disc_cut_is_asked_no_more_where_it_cuts_nothing():
    from polyplace_cli.solver.rotation import _CutRate

    idle, busy = _CutRate(first=4), _CutRate(first=4)
    for _ in range(4):
        assert idle.useful() and busy.useful()
        idle.count([(0.0, 1.0)], [(0.0, 0.95)])
        busy.count([(0.0, 1.0)], [(0.0, 0.3), (0.6, 0.8)])
    assert not idle.useful() and busy.useful()


@pytest.mark.usefixtures("compiled_kernels")
@settings(max_examples=60, deadline=None)
@given(st.integers(1, 400), st.integers(1, 30), st.integers(0, 2**32 - 1))
def test_the_cluster_kernel_labels_as_the_propagation_does(n, side, seed):
    # 'fits nowhere' measures the clusters of cells that may hold a far point: the union-find
    # kernel must give each cell its cluster's least cell, as the numpy propagation does
    from polyplace_cli.solver import compiled

    rng = np.random.default_rng(seed)
    cells = np.unique(rng.integers(0, side, (n, 2)), axis=0)
    i, j = cells[:, 0], cells[:, 1]
    got = fits._clusters(i, j)
    ready = compiled.ready
    try:
        compiled.ready = lambda seconds=0.0: False
        want = fits._clusters(i, j)
    finally:
        compiled.ready = ready
    assert np.array_equal(got, want)
