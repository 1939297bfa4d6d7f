"""The incremental bottom-left solver answers exactly what the fixed-angle solver answers."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from polyplace_cli.geometry import Shape, Tolerance
from polyplace_cli.solver import FixedAngleSolver, ObstacleSet
from polyplace_cli.solver.contacts import part_edges
from polyplace_cli.solver.incremental import IncrementalSolver

from shapes import comb, frame, l_shape, rect, star, star_polygons


def greedy(parts, angles, container, tol, incremental: bool, part_in_part=True):
    inc = IncrementalSolver(tol, part_in_part)
    placed: list[Shape] = []
    answers = []
    for s in parts:
        best = None
        for a in angles:
            if incremental:
                v = inc.bottom_left(s, s, a, container, tuple(placed))
                if v is not None:
                    _assert_contacts_hold(s, a, container, placed, part_in_part, v, tol)
            else:
                v = FixedAngleSolver(ObstacleSet(container, tuple(placed), part_in_part), tol).bottom_left(s, a)
            answers.append(None if v is None else (round(v.x, 9), round(v.y, 9)))
            if v is not None and (best is None or (v.x, v.y) < (best[1].x, best[1].y)):
                best = (a, v)
        if best is not None:
            placed.append(s.placed(best[0], best[1].x, best[1].y))
    return answers, placed, inc


def _assert_contacts_hold(part, angle, container, placed, part_in_part, v, tol):
    """Both contacts of the vertex really touch: the vertex or edge lies on the other's edge."""
    import shapely

    from polyplace_cli.solver import ContactKind

    rings = list(container.rings)
    for p in placed:
        rings.extend(p.rings if part_in_part else (p.outer,))
    moved = part.placed(angle, v.x, v.y)
    assert len(v.contacts) == 2
    for c in v.contacts:
        pr, orr = moved.rings[c.part_ring] if c.part_ring < len(moved.rings) else None, rings[c.obstacle_ring]
        # Shape re-orients rings; compare against the rotated input ring order instead
        pr = (part.rings[c.part_ring] @ np.array([[math.cos(angle), math.sin(angle)],
                                                  [-math.sin(angle), math.cos(angle)]])) + (v.x, v.y)
        if c.kind is ContactKind.VERTEX_EDGE:
            pt, seg = pr[c.part_index], (orr[c.obstacle_index], orr[(c.obstacle_index + 1) % len(orr)])
        else:
            pt, seg = orr[c.obstacle_index], (pr[c.part_index], pr[(c.part_index + 1) % len(pr)])
        assert shapely.LineString(seg).distance(shapely.Point(pt)) < 1e3 * tol.position, c


@pytest.mark.parametrize("runs_of_edges", [False, True], ids=["dense", "runs-of-edges"])
@pytest.mark.parametrize("part_in_part", [True, False])
def test_same_answers_as_the_full_solver(part_in_part, runs_of_edges, request):
    if runs_of_edges:  # every obstacle paired by runs of edges, as large part pairs are
        request.getfixturevalue("chunked")
    parts = [frame(4, 2), rect(0, 0, 2, 2), star(5, 0.6, 1.4), comb(3, 3, 2, 1), l_shape(3, 1), rect(0, 0, 1, 3)] * 3
    container = Shape(rect(0, 0, 16, 9).outer, (rect(7, 3, 9, 5).outer,))
    tol = Tolerance.for_bounds(container.bounds)
    angles = [0.0, math.pi / 2]
    a, pa, _ = greedy(parts, angles, container, tol, False, part_in_part)
    b, pb, inc = greedy(parts, angles, container, tol, True, part_in_part)
    assert a == b
    assert inc.stats["extended"] > 0


def test_exact_fits_survive_the_increments():
    # four 5x5 squares fill a 10x10 sheet exactly; the last one has a single point
    sq = rect(0, 0, 5, 5)
    container = rect(0, 0, 10, 10)
    tol = Tolerance.for_bounds(container.bounds)
    answers, placed, _ = greedy([sq] * 4, [0.0], container, tol, True)
    assert answers == [(0.0, 0.0), (0.0, 5.0), (5.0, 0.0), (5.0, 5.0)]


def test_prefixes_are_reused():
    from polyplace_cli.solver.incremental import REBUILD_LAG

    container = rect(0, 0, 200, 10)
    tol = Tolerance.for_bounds(container.bounds)
    inc = IncrementalSolver(tol)
    s = rect(0, 0, 2, 1)
    placed = (rect(0, 0, 3, 3), rect(3, 0, 6, 2), rect(6, 0, 7, 5))
    v = inc.bottom_left(s, s, 0.0, container, placed)
    assert (v.x, v.y) == (0.0, 3.0)  # on top of the first box, exactly
    assert inc.stats["started"] == 1 and inc.stats["extended"] == 0  # built in one pass
    # one more placed part: the cached state is extended by one step
    inc.bottom_left(s, s, 0.0, container, placed + (rect(10, 0, 11, 1),))
    assert inc.stats["extended"] == 1 and inc.stats["started"] == 1
    # far behind: rebuilt in one pass, and the answer is the one of a full query
    many = placed + (rect(10, 0, 11, 1),) + tuple(rect(12 + 2 * i, 0, 13 + 2 * i, 4) for i in range(REBUILD_LAG + 1))
    w = inc.bottom_left(s, s, 0.0, container, many)
    assert inc.stats["started"] == 2
    full = FixedAngleSolver(ObstacleSet(container, many), tol).bottom_left(s, 0.0)
    assert (w.x, w.y) == pytest.approx((full.x, full.y), abs=1e-9)


@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(shapes=st.lists(star_polygons(max_points=6, scale=1.5), min_size=3, max_size=7),
       angle=st.floats(0, 2 * math.pi))
def test_hypothesis_sequences(shapes, angle):
    container = rect(0, 0, 12, 7)
    tol = Tolerance.for_bounds(container.bounds)
    a, _, _ = greedy(shapes, [angle], container, tol, False)
    b, _, _ = greedy(shapes, [angle], container, tol, True)
    assert a == b


def test_a_small_state_cache_gives_the_same_answers_and_stays_in_its_bound(monkeypatch):
    # a run of thousands of parts must not keep every state it ever built (it did: 2 GB for
    # 1,000 parts); evicted states are rebuilt or extended from a shorter prefix, same answers
    parts = [frame(4, 2), rect(0, 0, 2, 2), star(5, 0.6, 1.4), comb(3, 3, 2, 1), l_shape(3, 1)] * 3
    container = rect(0, 0, 16, 9)
    tol = Tolerance.for_bounds(container.bounds)
    angles = [0.0, math.pi / 2]
    ref, _, _ = greedy(parts, angles, container, tol, True)
    from polyplace_cli.solver import incremental

    monkeypatch.setattr(incremental, "RECENT", 0)  # no working set kept past the bound
    inc = IncrementalSolver(tol, max_bytes=150_000)
    placed: list[Shape] = []
    answers = []
    for s in parts:
        best = None
        for a in angles:
            v = inc.bottom_left(s, s, a, container, tuple(placed))
            answers.append(None if v is None else (round(v.x, 9), round(v.y, 9)))
            if v is not None and (best is None or (v.x, v.y) < (best[1].x, best[1].y)):
                best = (a, v)
            assert inc.cached_bytes() <= inc.max_bytes or len(inc._states) == 1
            import gc

            gc.collect()
            held = {id(o): o for st in inc._states.values() for o in st.obstacles}
            assert inc.cached_bytes() == (sum(st.nbytes for st in inc._states.values())
                                          + sum(o.nbytes for o in held.values()) + inc._pair_bytes)
        placed.append(s.placed(best[0], best[1].x, best[1].y))
    assert answers == ref
    assert inc.stats["evicted"] > 0
    assert len(inc._latest) <= len(inc._states)


@pytest.fixture
def chunked(monkeypatch):
    """Every obstacle paired by runs of edges, as large part pairs are."""
    from polyplace_cli.solver import obstacle_pairs

    monkeypatch.setattr(obstacle_pairs, "LARGE_PAIRS", 0)
    monkeypatch.setattr(obstacle_pairs, "BLOCK_PAIRS", 7)  # contacts found in many small blocks too


def test_runs_of_edges_keep_exact_fits(chunked):
    sq = rect(0, 0, 5, 5)
    container = rect(0, 0, 10, 10)
    tol = Tolerance.for_bounds(container.bounds)
    answers, _, _ = greedy([sq] * 4, [0.0], container, tol, True)
    assert answers == [(0.0, 0.0), (0.0, 5.0), (5.0, 0.0), (5.0, 5.0)]


@settings(max_examples=10, deadline=None, suppress_health_check=[HealthCheck.too_slow,
                                                                  HealthCheck.function_scoped_fixture])
@given(shapes=st.lists(star_polygons(max_points=9, scale=1.5), min_size=3, max_size=6),
       angle=st.floats(0, 2 * math.pi))
def test_hypothesis_runs_of_edges(chunked, shapes, angle):
    container = rect(0, 0, 12, 7)
    tol = Tolerance.for_bounds(container.bounds)
    a, _, _ = greedy(shapes, [angle], container, tol, False)
    b, _, _ = greedy(shapes, [angle], container, tol, True)
    assert a == b


def wavy(v: int, cx: float = 40.0, cy: float = 40.0) -> Shape:
    t = 2 * np.pi * np.arange(v) / v
    r = 30 + 3 * np.sin(7 * t) + 1.5 * np.sin(19 * t)
    return Shape(np.column_stack([cx + r * np.cos(t), cy + r * np.sin(t)]))


def test_a_finely_flattened_part_meets_its_copy_in_little_memory():
    # 2,000-vertex copies meeting ran out of 6 GiB (every one of the 4 million parallelograms was made
    # and boxed in a tree); now only the ~70,000 the contacts reach are. 600 vertices keep the test quick.
    import tracemalloc

    from polyplace_cli.solver import obstacle_pairs

    part = wavy(600)
    container = rect(0, 0, 400, 400)
    tol = Tolerance.for_bounds(container.bounds)
    inc = IncrementalSolver(tol)
    v = inc.bottom_left(part, part, 0.0, container, ())
    first = part.placed(0.0, v.x, v.y)
    tracemalloc.start()
    w = inc.bottom_left(part, part, 0.0, container, (first,))
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    full = FixedAngleSolver(ObstacleSet(container, (first,)), tol).bottom_left(part, 0.0)
    assert (w.x, w.y) == pytest.approx((full.x, full.y), abs=1e-9)
    assert part.outer.shape[0] ** 2 > obstacle_pairs.LARGE_PAIRS  # this is the large-pair path
    assert peak < 60e6, peak  # 16 MB; the dense path peaked at 181 MB here (360,000 parallelograms, boxed)


def test_contacts_in_blocks_are_the_contacts_in_the_same_order():
    from polyplace_cli.solver import obstacle_pairs
    from polyplace_cli.solver.contacts import contact_segments
    from polyplace_cli.solver.incremental import _edges_of

    tol = Tolerance.for_bounds((0, 0, 100, 100))
    P = part_edges(wavy(97), 0.3, tol.position)
    E = _edges_of(wavy(131, 45, 38), tol.position, True, 1, 1)
    whole = contact_segments(P, E)
    old = obstacle_pairs.BLOCK_PAIRS
    obstacle_pairs.BLOCK_PAIRS = 500
    try:
        blocks = obstacle_pairs.contacts_in_blocks(P, E)
    finally:
        obstacle_pairs.BLOCK_PAIRS = old
    for f in ("a", "b", "kind", "pj", "ek"):
        assert np.array_equal(getattr(whole, f), getattr(blocks, f)), f


def test_the_working_set_stays_when_it_outgrows_the_cache():
    # the four angles' latest states share nothing: with a byte bound below them, evicting the
    # least recently used one rebuilt it from nothing at its next query, every query (O(n^2))
    parts = [star(5, 0.6, 1.4)] * 14
    container = rect(0, 0, 30, 9)
    tol = Tolerance.for_bounds(container.bounds)
    angles = [0.0, math.pi / 2, math.pi, 3 * math.pi / 2]
    inc = IncrementalSolver(tol, max_bytes=10_000)
    placed: list[Shape] = []
    for s in parts:
        found = [(v.x, v.y, a) for a in angles if (v := inc.bottom_left(s, s, a, container, tuple(placed)))]
        x, y, a = min(found)
        placed.append(s.placed(a, x, y))
    assert inc.stats["started"] == len(angles)  # each angle's state built once, then extended
    assert inc.cached_bytes() > inc.max_bytes  # over the bound: the working set needs it


def _discs_on(w: float, h: float):
    """A unit disc's 10-gon, a w x h sheet, its tolerance and a fresh solver."""
    t = 2 * np.pi * np.arange(10) / 10
    container = rect(0, 0, w, h)
    tol = Tolerance.for_bounds(container.bounds)
    return Shape(np.column_stack([np.cos(t), np.sin(t)])), container, tol, IncrementalSolver(tol)


def test_candidates_at_the_best_x_are_not_all_tested_again_at_every_query():
    # after the least-x feasible candidate, the old loop tested every other candidate at that x
    # (within tol) to find a lower one, feasible ones again at every query: a column of circles on a
    # 1000 mm sheet cost ~1,500 feasibility tests per placement. Now only those below the best are.
    circle, container, tol, inc = _discs_on(30, 130)
    placed: list[Shape] = []
    per_query = []
    for _ in range(60):
        before = inc.stats["feasibility_tests"]
        v = inc.bottom_left(circle, circle, 0.0, container, tuple(placed))
        full = FixedAngleSolver(ObstacleSet(container, tuple(placed)), tol).bottom_left(circle, 0.0)
        assert (v.x, v.y) == pytest.approx((full.x, full.y), abs=1e-9)
        per_query.append(inc.stats["feasibility_tests"] - before)
        placed.append(circle.placed(0.0, v.x, v.y))
    assert max(per_query[-20:]) <= 32, per_query  # 24 now; 56 with the old loop


def test_the_losing_orientation_keeps_only_the_free_boundary():
    # discs placed at 0 degrees, the 90-degree query asked too and never chosen: the translations
    # where a part sits exactly on a placed copy are touched, not covered, by the copy's
    # parallelograms, so every contact through them kept a zero-length piece right of the answer,
    # never tested: the 90-degree state's pieces grew with the layout (320 -> 628 from 25 to 75
    # discs). Its new ends are tested once now, and the count stays flat.
    circle, container, tol, inc = _discs_on(20, 40)
    placed: list[Shape] = []
    angles = (0.0, math.pi / 2)
    sizes = []
    for i in range(76):
        found = [(v.x, v.y, a) for a in angles if (v := inc.bottom_left(circle, circle, a, container, tuple(placed)))]
        x, y, a = min(found)
        placed.append(circle.placed(a, x, y))
        if i % 25 == 0:
            sizes.append(len(inc._latest[(circle, math.pi / 2, container)].p0))
        if i % 15 == 0:  # the same answers as the full solver, both orientations
            for b in angles:
                full = FixedAngleSolver(ObstacleSet(container, tuple(placed)), tol).bottom_left(circle, b)
                v = inc.bottom_left(circle, circle, b, container, tuple(placed))
                assert (v.x, v.y) == pytest.approx((full.x, full.y), abs=1e-9)
    assert inc.stats["swept"] > 0
    assert max(sizes[1:]) <= 1.2 * sizes[1], sizes


@pytest.mark.parametrize("block", [250_000, 200], ids=["one call", "calls of 200 pairs"])
def test_obstacles_made_together_are_the_ones_made_one_by_one(monkeypatch, block):
    # _build makes a full sheet's obstacles in a few calls (obstacle_pairs.make_obstacles); they
    # must be bit for bit those of one make_obstacle call each, large pairs (runs of edges) included
    from polyplace_cli.solver import incremental, obstacle_pairs

    monkeypatch.setattr(obstacle_pairs, "BLOCK_PAIRS", block)
    tol = 1e-9 * 100
    part = star(5, 0.6, 1.4)
    P = part_edges(part, 0.7, tol)
    t = np.linspace(0, 2 * np.pi, 6000, endpoint=False)
    big = Shape(np.column_stack([30 + 9 * np.cos(t), 30 + 9 * np.sin(t)]))  # 10 x 6,000 pairs: chunked
    shapes = [star(4 + i % 4, 0.5, 1.0 + 0.1 * i, cx=3.0 * i, cy=i % 3) for i in range(12)]
    shapes[5:5] = [big, frame(6, 4).translated(50, 0)]
    Es, los, his, goff, rings = [], [], [], 7, 1
    for s in shapes:
        Es.append(incremental._edges_of(s, tol, True, len(s.rings), rings))
        rings += len(s.rings)
        b = np.asarray(s.bounds)
        los.append(b[:2] - P.start.max(axis=0))
        his.append(b[2:] - P.start.min(axis=0))
    together = obstacle_pairs.make_obstacles(P, Es, tol, los, his, goff)
    alone, g = [], goff
    for E, lo, hi in zip(Es, los, his):
        alone.append(obstacle_pairs.make_obstacle(P, E, tol, lo, hi, g))
        g += E.count
    assert [type(o) for o in together] == [type(o) for o in alone]
    assert isinstance(together[5], obstacle_pairs.ChunkedObstacle)
    for a, b in zip(together, alone):
        assert a.goff == b.goff and np.array_equal(a.lo, b.lo) and np.array_equal(a.hi, b.hi)
        if isinstance(a, obstacle_pairs.DenseObstacle):
            for f in ("j", "k", "a", "b", "lo", "hi"):
                assert np.array_equal(getattr(a.para, f), getattr(b.para, f)), f


def test_a_nearly_flat_bottom_does_not_put_the_part_through_the_sheets_corner():
    # corpus mut-hook-3: a part whose bottom edge rises 5e-6 over 60 mm; at the sheet's corner no
    # boundary crosses another, the eroded test let the part 5e-6 below the sheet, 2.5e-6 thick
    # outside it, and `polyplace check` refused the layout. Both solvers answer by the checker's rule.
    import shapely

    part = Shape(np.array([(0, 0), (60, 5e-6), (60, 40), (0, 40)], float))
    container = rect(0, 0, 1000, 1000)
    tol = Tolerance.for_bounds(container.bounds)
    inc = IncrementalSolver(tol)
    for v in (inc.bottom_left(part, part, 0.0, container, ()),
              FixedAngleSolver(ObstacleSet(container, ()), tol).bottom_left(part, 0.0)):
        placed = part.placed(0.0, v.x, v.y).to_shapely()
        outside = placed.difference(container.to_shapely())
        depth = 0.0 if outside.is_empty else 2 * outside.area / outside.length
        assert depth <= tol.position, (v.x, v.y, depth)
        assert v.y == pytest.approx(0.0, abs=2 * tol.position) and v.x == pytest.approx(0.0, abs=2 * tol.position)


def _unmoved(shape: Shape) -> Shape:
    """The same vertices, made without a base (so the solver builds its obstacle from nothing)."""
    base, d = shape.moved_from()
    return Shape(base.outer + d, tuple(h + d for h in base.holes))


@pytest.mark.parametrize("angle", [0.0, 0.7, math.pi])
def test_a_moved_copy_is_its_bases_obstacle_moved(angle):
    # the pair geometry (edges, parallelograms, contacts) made once per (part, base) and moved for
    # each copy is the geometry made from the copy's own vertices, up to rounding
    tol = Tolerance.for_bounds((0, 0, 40, 40))
    part = star(5, 0.6, 1.4)
    for base in (frame(4, 2), comb(3, 3, 2, 1), star(6, 0.8, 2.0)):
        for d in ((7.25, 3.5), (31.1, 17.9)):
            inc = IncrementalSolver(tol)
            P = inc._part(part, part, angle)
            moved = base.translated(*d)
            ob, C = inc._placed_obstacle(P, moved, 3, 100)
            ob2, C2 = inc._placed_obstacle(P, _unmoved(moved), 3, 100)
            assert len(inc._pairs) == 1  # the second was made from nothing
            for f in ("start", "end", "prev", "ring", "index", "start_index", "end_index"):
                assert np.array_equal(getattr(ob.edges, f), getattr(ob2.edges, f)), f
            q, q2 = ob.para, ob2.para
            assert np.array_equal(q.j, q2.j) and np.array_equal(q.k, q2.k) and q.count > 0
            assert np.allclose(q.a, q2.a, rtol=0, atol=1e-12)
            for f in ("b", "lo", "hi"):
                assert np.allclose(getattr(q, f), getattr(q2, f), rtol=0, atol=1e-12), f
            for f in ("kind", "pj", "ek"):
                assert np.array_equal(getattr(C, f), getattr(C2, f)), f
            assert np.allclose(C.a, C2.a, rtol=0, atol=1e-12) and np.allclose(C.b, C2.b, rtol=0, atol=1e-12)
            assert np.array_equal(ob.lo, ob2.lo) and np.array_equal(ob.hi, ob2.hi)


def test_copies_placed_moved_get_the_same_answers_as_copies_made_anew():
    # a constructive run whose placed parts are their bases moved (as the nesting places them)
    # answers as one whose placed parts are new shapes with the same vertices
    parts = [frame(4, 2), rect(0, 0, 2, 2), star(5, 0.6, 1.4), comb(3, 3, 2, 1), l_shape(3, 1)] * 3
    container = rect(0, 0, 16, 9)
    tol = Tolerance.for_bounds(container.bounds)
    runs = []
    for fresh in (False, True):
        inc = IncrementalSolver(tol)
        placed: list[Shape] = []
        answers = []
        for s in parts:
            v = inc.bottom_left(s, s, 0.0, container, tuple(placed))
            answers.append(None if v is None else (v.x, v.y))
            if v is not None:
                moved = s.translated(v.x, v.y)
                placed.append(_unmoved(moved) if fresh else moved)
        runs.append((answers, len(inc._pairs)))
    (moved_answers, pairs), (fresh_answers, none) = runs
    assert pairs > 0 and none == 0
    assert len(moved_answers) == len(fresh_answers)
    for a, b in zip(moved_answers, fresh_answers):
        assert (a is None) == (b is None)
        if a is not None:
            assert abs(a[0] - b[0]) <= 1e-9 and abs(a[1] - b[1]) <= 1e-9


def _state_arrays(inc):
    return [tuple(getattr(s, f).tobytes() for f in ("p0", "p1", "lab", "lab0", "lab1", "bad0", "bad1"))
            for s in inc._states.values()]


def test_neighbours_asked_in_one_call_give_the_pieces_of_a_call_each(monkeypatch):
    # _add_pieces asks the few parallelograms of all the new obstacle's neighbours in one call and
    # puts the pairs in the order of a call per neighbour: every state's pieces and labels bit
    # for bit those of the calls one by one (TREE_FROM = -1 turns the one call off)
    from polyplace_cli.solver import incremental

    tol = Tolerance(1e-9 * 60)
    container = Shape.rectangle(0, 0, 30, 9)
    # exact fits (rectangles, an L) end free intervals at parallelograms of several neighbours at once
    types = [star(5, 0.6, 1.3), rect(0, 0, 2, 1), rect(0, 0, 1, 1), l_shape(2.0, 1.0)]
    parts = [types[i % 4] for i in range(16)]  # each type's state extended by the parts placed since
    together = greedy(parts, [0.0, 0.5 * math.pi], container, tol, True)
    monkeypatch.setattr(incremental, "TREE_FROM", -1)
    alone = greedy(parts, [0.0, 0.5 * math.pi], container, tol, True)
    assert together[0] == alone[0]
    assert together[2].stats["extended"] > 10
    assert _state_arrays(together[2]) == _state_arrays(alone[2])
