"""The squeeze of a strip: convex pieces, their penetration, and the separator, against shapely."""

from __future__ import annotations

import math
import random
import threading

import numpy as np
import pytest
import shapely
import shapely.affinity
from hypothesis import given, settings
from hypothesis import strategies as st

from polyplace_cli.geometry import Shape
from polyplace_cli.model import NestOptions, Part, Rotations, Sheet
from polyplace_cli.nesting.budget import Budget
from polyplace_cli.nesting.budget import Exhausted
from polyplace_cli.nesting.construct import LayoutState, SheetState
from polyplace_cli.nesting.convex import PairTable, convex_pieces
from polyplace_cli.nesting.core import _setup
from polyplace_cli.nesting.placer import Candidate
from polyplace_cli.nesting.search import Search, score
from polyplace_cli.nesting import penetration
from polyplace_cli.nesting.separate import Piece, Separator

from shapes import frame, l_shape, star_polygons


def _union(pieces):
    return shapely.union_all([shapely.Polygon(p) for p in pieces])


@settings(max_examples=60, deadline=None)
@given(star_polygons())
def test_convex_pieces_tile_the_polygon(shape):
    poly = shape.to_shapely()
    pieces = convex_pieces(poly)
    polys = [shapely.Polygon(p) for p in pieces]
    for p in polys:
        assert p.convex_hull.area - p.area <= 1e-9 * poly.area
    # they cover it, and do not overlap each other (their areas add up to its area)
    assert abs(_union(pieces).symmetric_difference(poly).area) <= 1e-9 * poly.area
    assert abs(sum(p.area for p in polys) - poly.area) <= 1e-9 * poly.area


def test_convex_pieces_leave_a_hole_empty():
    poly = frame(10, 4).to_shapely()
    pieces = convex_pieces(poly)
    assert abs(_union(pieces).area - poly.area) < 1e-9
    assert not _union(pieces).contains(shapely.Point(5, 5))


@settings(max_examples=60, deadline=None)
@given(star_polygons(), star_polygons(), st.lists(st.tuples(st.floats(-6, 6), st.floats(-6, 6)),
                                                  min_size=1, max_size=8))
def test_penetration_is_positive_exactly_where_shapely_sees_an_overlap(a, b, shifts):
    A, B = a.to_shapely(), b.to_shapely()
    table = PairTable(convex_pieces(A), convex_pieces(B))
    # GEOS 3.14 gives an empty intersection of two overlapping triangles when one is shifted by
    # 1.4e-135 (the oracle's fault, found by hypothesis): shifts on a 1e-6 grid
    shifts = [(round(dx, 6), round(dy, 6)) for dx, dy in shifts]
    d = np.array(shifts, dtype=float)
    depth = table.depth(d)
    for (dx, dy), dep in zip(shifts, depth):
        area = shapely.intersection(shapely.affinity.translate(A, dx, dy), B).area
        if area > 1e-6:
            assert dep > 0
        if area < 1e-12:
            assert dep <= 1e-5


def test_penetration_of_two_squares_is_their_overlap_along_the_shallow_axis():
    sq = Shape.rectangle(0, 0, 2, 2).to_shapely()
    t = PairTable(convex_pieces(sq), convex_pieces(sq))
    got = t.depth(np.array([[1.5, 0.0], [2.0, 0.5], [1.9, 1.0], [3.0, 0.0]]))
    assert np.allclose(got, [0.5, 0.0, 0.1, 0.0])  # exact touching (2.0) is no overlap


def test_parts_touching_along_a_slanted_edge_do_not_overlap():
    """Regression: the squeeze of shapes1 never succeeded. Parts that touch along an edge that
    is not axis-parallel meet at a rounding error's depth, and every such pair counted as an
    overlap that no move could remove."""
    c, s = math.cos(0.5), math.sin(0.5)
    rot = np.array([[c, -s], [s, c]])
    tri = Shape(np.array([(0, 0), (3, 0), (0, 3)], float) @ rot.T)
    other = Shape(np.array([(3, 0), (3, 3), (0, 3)], float) @ rot.T)
    t = PairTable(convex_pieces(tri.to_shapely()), convex_pieces(other.to_shapely()))
    assert t.depth(np.zeros((1, 2)), zero=1e-9)[0] == 0.0


@settings(max_examples=25, deadline=None)
@given(st.lists(star_polygons(), min_size=2, max_size=5), st.integers(0, 2**32 - 1))
def test_the_kernel_gives_the_dense_penetration_of_every_pair(shapes, seed):
    """penetration.py skips pairs whose boxes miss and stops at the first separating axis; the
    dense PairTable (every axis of every piece pair) is the reference, and shapely says where
    the parts overlap. A weighted sum stops at the bound (the best so far), never below it."""
    rng = np.random.default_rng(seed)
    polys = [s.to_shapely() for s in shapes]
    grown = [p.buffer(0.3, join_style="mitre") for p in polys]
    pieces = [Piece.of((p,), (g,)) for p, g in zip(polys, grown)]
    n = len(pieces)
    sep = Separator(pieces, (-50.0, -50.0, 50.0, 50.0), random.Random(seed), Budget(), 1e-9)
    pos = rng.uniform(-4, 4, size=(n, 2))
    sep.load([0] * n, pos)
    tables = {(i, j): PairTable(pieces[i].convex[0], pieces[j].gconvex[0]) for i in range(n) for j in range(n)}
    ref = np.array([[tables[i, j].depth((pos[i] - pos[j])[None], zero=1e-9)[0] if i != j else 0.0
                     for j in range(n)] for i in range(n)])
    assert np.allclose(sep.overlap, np.maximum(ref, ref.T), rtol=1e-12, atol=1e-12)  # either part's spacing
    for i in range(n):  # the mover at many places against the others where they are
        for c in rng.uniform(-7, 7, size=(20, 2)):
            row = sep._row(i, 0, c)
            for j in range(n):
                if i == j:
                    continue
                d = tables[i, j].depth((c - pos[j])[None], zero=1e-9)[0]
                assert row[j] == pytest.approx(d, rel=1e-12, abs=1e-12)
                inter = shapely.intersection(shapely.affinity.translate(polys[i], *c),
                                             shapely.affinity.translate(grown[j], *pos[j])).area
                if inter > 1e-6:
                    assert d > 0
    sep.weights = rng.uniform(1, 3, size=(n, n))
    st_ = sep.store
    best = np.inf
    for c in rng.uniform(-3, 3, size=(30, 2)):  # mostly overlapping several parts
        dense = sum(sep.weights[0, j] * tables[0, j].depth((c - pos[j])[None], zero=1e-9)[0] for j in range(1, n))
        miss = 1
        while miss:  # a pair table not built yet is reported, built, and asked again
            got, miss = penetration._value(c[0], c[1], sep.kind_of[0][0], 0, sep.kinds, sep.pos, sep.boxes,
                                           st_.bounds.view, *st_.arrays(), 1e-9, sep.weights[0], best,
                                           sep._missing, 0)
            sep._build(sep._missing, min(miss, len(sep._missing)))
        if dense < best:  # complete: exact
            assert got == pytest.approx(dense, rel=1e-12, abs=1e-12)
            best = got
        else:  # may have stopped early, at no less than the bound
            assert best - 1e-12 <= got <= dense + 1e-12


@settings(max_examples=20, deadline=None)
@given(st.lists(star_polygons(), min_size=2, max_size=6), st.integers(0, 2**32 - 1))
def test_a_move_stays_in_its_limits_and_never_overlaps_more_than_staying_put(shapes, seed):
    rng = np.random.default_rng(seed)
    polys = [s.to_shapely() for s in shapes]
    rot = [shapely.affinity.rotate(p, 90, origin=(0, 0)) for p in polys]
    pieces = [Piece.of((p, r), (p, r)) for p, r in zip(polys, rot)]
    n = len(pieces)
    box = (-10.0, -10.0, 10.0, 10.0)
    sep = Separator(pieces, box, random.Random(seed), Budget(), 1e-9)
    sep.load([0] * n, rng.uniform(-3, 3, size=(n, 2)))
    sep.weights = rng.uniform(1, 3, size=(n, n))
    for i in range(n):
        before = float(sep.overlap[i] @ sep.weights[i])
        state = sep._state.copy()
        sep.move(i, 6.0)
        o, (x, y) = int(sep.orient[i]), sep.pos[i]
        b = pieces[i].bounds[o]
        assert box[0] - 1e-12 <= x + b[0] and x + b[2] <= 6.0 + 1e-12
        assert box[1] - 1e-12 <= y + b[1] and y + b[3] <= box[3] + 1e-12
        after = float(sep._row(i, o, sep.pos[i]) @ sep.weights[i])
        assert after <= before + 1e-9
        assert state.tolist() != sep._state.tolist()  # the move drew from the stream
    # the same random stream from the same state makes the same moves
    runs = []
    for _ in range(2):
        again = Separator(pieces, box, random.Random(seed), Budget(), 1e-9, sep.store)
        again.load([0] * n, sep.pos)
        for i in range(n):
            again.move(i, 6.0)
        runs.append((again.orient.copy(), again.pos.copy()))
    assert (runs[0][0] == runs[1][0]).all() and (runs[0][1] == runs[1][1]).all()


@pytest.mark.parametrize("blocker, turned_to", [
    ((0.0, 0.0, 1.0), (2.0, 2.0)),  # a square where the turn about the corner goes: turned in place
    ((1.6, 1.6, 0.3), (1.0, 1.0)),  # a small square where the turn in place goes: about the corner
])
def test_a_move_turns_a_part_in_place_or_about_its_reference_point(monkeypatch, blocker, turned_to):
    """Regression: at another orientation a move looked only around the reference point where it
    is, but orientations turn about the reference point (a corner in instance files), so a part
    turned half round was looked for a box away and never turned in place. Both are candidates
    now. Two triangles lie on each other, the lower left half of [1, 2]^2; the second's half turn
    in place is the upper right half, its half turn about its corner the upper right half of
    [0, 1]^2, and a square blocks one of them: the other is the one placement free of overlap,
    and a move without samples (only the part where it is, at each orientation) must find it."""
    tri = shapely.Polygon([(0, 0), (1, 0), (0, 1)])
    turned = shapely.affinity.rotate(tri, 180, origin=(0, 0))
    x, y, side = blocker
    sq = Shape.rectangle(0, 0, side, side).to_shapely()
    pieces = [Piece.of((tri,), (tri,)), Piece.of((tri, turned), (tri, turned)), Piece.of((sq,), (sq,))]
    for name, value in (("GLOBAL_SAMPLES", 0), ("LOCAL_SAMPLES", 0), ("DESCENT_ROUNDS", 0)):
        monkeypatch.setattr("polyplace_cli.nesting.separate." + name, value)
    sep = Separator(pieces, (0.0, 0.0, 4.0, 4.0), random.Random(0), Budget(), 1e-9)
    sep.load([0, 0, 0], [(1.0, 1.0), (1.0, 1.0), (x, y)])
    assert sep.total() > 0
    sep.move(1, 4.0)
    assert int(sep.orient[1]) == 1
    assert sep.pos[1].tolist() == list(turned_to)
    assert sep.total() == 0


def test_the_separator_resolves_a_squeezed_row_of_squares():
    sq = Shape.rectangle(0, 0, 1, 1).to_shapely()
    piece = Piece.of((sq,), (sq,))
    budget = Budget()
    sep = Separator([piece] * 4, (0.0, 0.0, 100.0, 1.0), random.Random(0), budget, 1e-9)
    sep.load([0, 0, 0, 0], [(0.0, 0.0), (0.6, 0.0), (1.2, 0.0), (1.8, 0.0)])
    assert sep.total() > 0
    assert sep.separate(4.3)
    boxes = [shapely.box(x, y, x + 1, y + 1) for x, y in sep.pos]
    for i in range(4):
        assert 0 <= sep.pos[i][0] and sep.pos[i][0] + 1 <= 4.3 + 1e-12
        for j in range(i):
            assert shapely.intersection(boxes[i], boxes[j]).area <= 1e-9
    assert budget.count > 0  # every move is counted on the budget


def _crowd(seed: int, workers: int, threads: int, budget=None) -> Separator:
    """Six star polygons crowded in the middle of a box, at one of two orientations."""
    rng = np.random.default_rng(seed)
    polys = [shapely.Polygon([(math.cos(t) * r, math.sin(t) * r)
                              for t, r in zip(np.linspace(0, 2 * math.pi, 9)[:-1], rng.uniform(0.6, 1.6, 8))])
             for _ in range(6)]
    both = [(p, shapely.affinity.rotate(p, 90, origin=(0, 0))) for p in polys]
    pieces = [Piece.of(b, b) for b in both]
    sep = Separator(pieces, (-4.0, -4.0, 4.0, 4.0), random.Random(seed), budget or Budget(), 1e-9,
                    workers=workers, threads=threads)
    sep.load([0] * 6, rng.uniform(-1, 1, size=(6, 2)))
    return sep


@pytest.mark.parametrize("seed", range(4))
def test_a_round_keeps_the_worker_of_least_weighted_overlap_whatever_the_threads(seed):
    """Each worker moves the overlapping parts of the same layout in its own order from its own
    random stream; the round keeps the one of least weighted overlap. Threads change the time a
    round takes, never what it gives."""
    runs = []
    for threads in (1, 2, 3):
        sep = _crowd(seed, 3, threads)
        sep.weights = np.random.default_rng(seed).uniform(1, 3, size=(6, 6))
        sep.weights = (sep.weights + sep.weights.T) / 2
        trail = []
        for _ in range(5):
            sep.round(4.0)
            losses = [float((w.overlap * sep.weights).sum()) for w in sep._workers]
            assert float((sep.overlap * sep.weights).sum()) == min(losses)
            for i in range(6):  # what the round kept is what the parts' places give
                assert np.allclose(sep.overlap[i], sep._row(i, int(sep.orient[i]), sep.pos[i]), rtol=0, atol=1e-12)
            trail.append((sep.orient.tolist(), sep.pos.tolist()))
        assert len({str(w.order.tolist()) for w in sep._workers}) > 1 or len(sep._workers[0].order) < 2
        runs.append(trail)
    assert runs[0] == runs[1] == runs[2]


@settings(max_examples=40, deadline=None)
@given(st.integers(1, 12), st.integers(0, 2**32 - 1), st.floats(0.0, 1.0))
def test_the_weights_grow_as_the_numpy_formula_to_the_bit(n, seed, share_hit):
    """guided local search's update, compiled (penetration.grow_weights), against the numpy it
    replaced: pairs in collision times growth plus their share of the deepest overlap, the others
    decayed but never below 1; no overlap at all leaves the weights as they are."""
    rng = np.random.default_rng(seed)
    overlap = np.where(rng.random((n, n)) < share_hit, rng.exponential(1.0, (n, n)) * 10.0 ** rng.integers(-12, 3), 0.0)
    weights = rng.uniform(0.5, 1e3, (n, n))
    hit = overlap > 0
    want = weights.copy()
    if hit.any():
        rel = overlap / max(float(overlap.max()), 1e-300)
        want = np.where(hit, weights * (1.3 + rel), np.maximum(1.0, weights * 0.95))
    got = weights.copy()
    penetration.grow_weights(got, overlap, 1.3, 0.95)
    assert got.tobytes() == want.tobytes()


def test_an_error_in_a_helper_thread_reaches_the_round_and_the_helper_goes_on(monkeypatch):
    """A round's second worker runs on a helper thread: what it raises is raised by the round,
    after every worker has stopped, and the next rounds run as if nothing had happened."""
    from polyplace_cli.nesting import separate

    reference = _crowd(1, 2, 1)
    for _ in range(3):
        reference.round(4.0)
    sep = _crowd(1, 2, 2)
    run = separate.Separator._run
    calls = []

    def failing(self, w, *args):
        calls.append(threading.current_thread().name)
        if w is self._workers[1] and len(calls) <= 2:
            raise RuntimeError("helper failed")
        return run(self, w, *args)

    monkeypatch.setattr(separate.Separator, "_run", failing)
    with pytest.raises(RuntimeError, match="helper failed"):
        sep.round(4.0)
    assert "polyplace-separator" in calls  # it did run on a helper
    monkeypatch.setattr(separate.Separator, "_run", run)
    helper = separate._helpers(1)[0]
    assert not helper.broken
    fresh = _crowd(1, 2, 2)
    for _ in range(3):
        fresh.round(4.0)
    assert fresh.pos.tolist() == reference.pos.tolist()
    assert separate._helpers(1)[0] is helper  # the same thread went on serving


def test_helpers_whose_wait_was_interrupted_are_not_given_another_round():
    """Ctrl+C inside a round's wait leaves the helpers' tasks running: the next round of that thread
    must not take their ends for its own, so every helper not waited for is broken and replaced."""
    from polyplace_cli.nesting import separate

    class Interrupted:  # the first helper's lock, as a signal handler raising in its acquire leaves it
        def acquire(self):
            raise KeyboardInterrupt

        def release(self):
            pass

    first, second = separate._helpers(2)
    gate = threading.Event()
    first.start(gate.wait)
    second.start(gate.wait)
    first._done = Interrupted()
    with pytest.raises(KeyboardInterrupt):
        separate._wait_all([first, second])
    assert first.broken and second.broken
    gate.set()
    fresh = separate._helpers(2)
    assert not {id(h) for h in fresh} & {id(first), id(second)} and not any(h.broken for h in fresh)
    reference, sep = _crowd(2, 3, 1), _crowd(2, 3, 3)
    for _ in range(3):
        reference.round(4.0)
        sep.round(4.0)
    assert sep.pos.tolist() == reference.pos.tolist()


def test_a_threads_helpers_end_with_it(monkeypatch):
    """Each thread that separates gets its own helpers; when it ends, they end too (a server calling
    nest from a thread per request would otherwise keep one idle thread per request for ever)."""
    from polyplace_cli.nesting import separate

    monkeypatch.setattr(separate, "_HELPER_POLL", 0.01)
    made = []

    def job():
        sep = _crowd(3, 2, 2)
        sep.round(4.0)
        made.extend(separate._helpers(1))

    worker = threading.Thread(target=job)
    worker.start()
    worker.join()
    assert made  # the round ran its second worker on a helper of that thread
    made[0].thread.join(timeout=5)
    assert not made[0].thread.is_alive()


def test_a_round_stops_at_the_budgets_count():
    """The moves of a round are counted on the budget; one that would go past an evaluation budget
    ends inside the round, at exactly the count (the rerun of a time-limited run stops where it did)."""
    free = _crowd(0, 2, 1)
    free.round(4.0)
    made = free.budget.count
    assert made >= 2
    budget = Budget(made - 1)
    sep = _crowd(0, 2, 1, budget)
    with pytest.raises(Exhausted):
        sep.round(4.0)
    assert budget.count == made - 1
    budget = Budget(made)
    sep = _crowd(0, 2, 1, budget)
    sep.round(4.0)  # exactly enough
    assert budget.count == made and (sep.pos == free.pos).all()


class _TimeUp(Budget):
    """A time limit that passes after ``asks`` allowances."""

    def __init__(self, asks: int):
        super().__init__()
        self.asks = asks

    def allowance(self) -> int:
        self.asks -= 1
        if self.asks < 0:
            raise Exhausted()
        return super().allowance()


def test_building_pair_tables_reads_the_time_limit():
    """Regression (CI): the first load and rounds of a squeeze build hundreds of pair tables, a few
    ms to 0.15 s each, and the limit was read only between rounds: an 8 s limit ended 1.2 s late
    under load. The budget is read before each table is built, in a round (whose moves are then
    not kept) and in a load."""
    sep = _crowd(0, 2, 1)  # loaded at orientation 0: the tables at orientation 1 are not built
    sep.budget = _TimeUp(1)
    before = (sep.orient.copy(), sep.pos.copy())
    with pytest.raises(Exhausted):
        sep.round(4.0)  # the round's own allowance, then the first table it lacks
    assert (sep.orient == before[0]).all() and (sep.pos == before[1]).all()
    assert sep.budget.count == 0
    with pytest.raises(Exhausted):
        _crowd(0, 2, 1, _TimeUp(0))  # a load that needs tables, with no time left


def _strip_row(engine, types, items, gap: float) -> LayoutState:
    """The items one after another along the strip at their first orientation, ``gap`` apart."""
    kind = engine.stock.kinds[0]
    sheet = SheetState(kind, 1, kind.strip_length)
    x = 0.0
    for it in items:
        pt = types[it.type]
        o = pt.orientations[0]
        b = pt.oriented(o).bounds
        sheet = engine._place(sheet, pt, it, Candidate(o, x - b[0], -b[1], x - b[0] + b[2], 0.0, 0))
        x += b[2] - b[0] + gap
    return LayoutState((sheet,))


def test_the_squeeze_shortens_a_loose_strip_layout():
    """Parts spread along a strip with gaps between them: squeezing must close the gaps, and
    every layout it offers passes the placer's overlap rule."""
    ell, sq = l_shape(4, 2), Shape.rectangle(0, 0, 2, 2)
    parts = [Part("ell", "ell.dxf", ell, ell.area, quantity=3), Part("sq", "sq.dxf", sq, sq.area, quantity=3)]
    sheets = [Sheet.parse_spec("strip:4")]
    options = NestOptions(evaluations=400, seed=0)
    budget = Budget(400)
    types, items, engine = _setup(sheets, parts, options, budget)
    search = Search(engine, items, budget, 0)
    state = _strip_row(engine, types, items, gap=0.15)  # a loose row: a gap of 0.15 between parts
    search.best, search.best_score = state, score(state, True)
    loose = search.best_score[1]
    improved = 0
    for _ in range(20):
        try:
            improved += bool(search._squeeze_strip())
        except Exhausted:
            break
    assert improved
    assert search.best_score[1] < loose - 0.5
    placed = list(search.best.sheets[0].placed)
    assert len(placed) == len(items)
    for i, p in enumerate(placed):
        for q in placed[:i]:
            assert shapely.intersection(p.shape.to_shapely(), q.shape.to_shapely()).area <= 1e-9
        b = p.shape.bounds
        assert b[1] >= -1e-9 and b[3] <= 4 + 1e-9 and b[0] >= -1e-9



def test_the_squeezes_go_on_from_their_own_line_until_it_stalls(monkeypatch):
    """Regression (jakobs1, seed 0): the order search found a bottom-left layout of length 12
    exactly, shorter than the squeezes had reached; every squeeze then started from it, and none
    left it in 30 s (its parts locked against each other), where the squeezes' own layouts went on
    to 11.0 at seed 1. The squeezes go on from the last layout they separated, and move to the
    best only when every attempt has failed at the least amount."""
    from polyplace_cli.nesting import search as search_mod

    ell, sq = l_shape(4, 2), Shape.rectangle(0, 0, 2, 2)
    parts = [Part("ell", "ell.dxf", ell, ell.area, quantity=3), Part("sq", "sq.dxf", sq, sq.area, quantity=3)]
    budget = Budget(100_000)
    types, items, engine = _setup([Sheet.parse_spec("strip:4")], parts, NestOptions(evaluations=100_000), budget)
    search = Search(engine, items, budget, 0)
    loose = _strip_row(engine, types, items, gap=0.15)  # as in test_the_squeeze_shortens_a_loose_strip_layout
    search.best, search.best_score = loose, score(loose, True)
    while search._line is None:
        search._squeeze_strip()
    line = search._line
    assert search.best is line  # it was the best when made
    other = search.construct(tuple((it, -1) for it in items)).final  # as the order search would build one
    search.best, search.best_score = other, score(other, True)
    search._squeeze_strip()
    assert search._sq is None or search._sq["placed"] == list(search._line.sheets[0].placed)
    assert search._line is line or score(search._line, True)[1] < score(line, True)[1]
    # a stall: every attempt failed at the least amount
    monkeypatch.setattr(Separator, "separate", lambda self, limit: False)
    search._sq = None
    search._squeeze = search_mod.SQUEEZE_LEAST
    for _ in range(search_mod.SQUEEZE_TRIES - 1):
        search._squeeze_strip()
        assert search._line is not None
    search._squeeze_strip()
    assert search._line is None and search._sq is None
    search._squeeze_strip()
    assert search._sq["placed"] == list(other.sheets[0].placed)  # it goes on from the best


def test_a_squeeze_never_pushes_a_part_past_the_start_of_the_strip():
    """Regression: the squeeze moves the parts right of a random cut left by what it takes off the
    length. A part wider than the room left of the cut (jakobs1 has parts half the strip long)
    went past x = 0; the separator never moved it (it overlapped nothing), the overlap rule then
    refused the separated layout, and the refused layout went into the pool as overlap-free."""
    wide, sq = Shape.rectangle(0, 0, 9, 2), Shape.rectangle(0, 0, 1, 1)
    parts = [Part("wide", "w.dxf", wide, wide.area), Part("sq", "sq.dxf", sq, sq.area)]
    budget = Budget(100)
    types, items, engine = _setup([Sheet.parse_spec("strip:2")], parts, NestOptions(evaluations=100), budget)
    search = Search(engine, items, budget, 0)
    state = _strip_row(engine, types, items, gap=0.0)  # the wide part first (centre at 4.5 of 10), then the square
    search.best, search.best_score = state, score(state, True)
    cuts_past_the_wide_part = 0
    for _ in range(40):
        sq_ = search._squeeze_start(state, search.best_score[1])
        sep = sq_["sep"]
        for i, piece in enumerate(sep.pieces):
            assert sep.pos[i][0] + piece.bounds[sep.orient[i]][0] >= -1e-12
        cuts_past_the_wide_part += bool(sep.pos[0][0] + sep.pieces[0].bounds[sep.orient[0]][0] < 1e-12)
    assert cuts_past_the_wide_part  # the case arose


def test_a_strip_of_more_parts_than_the_separator_takes_is_not_squeezed(monkeypatch):
    """The separator's overlap and weight matrices are n x n: past SQUEEZE_MAX_PARTS the search
    leaves squeezes out (10,000 parts would be 1.6 GB) and runs its other moves."""
    from polyplace_cli.nesting import search as search_mod

    calls = []
    monkeypatch.setattr(Search, "_squeeze_strip", lambda self: calls.append(len(self.best.sheets[0].placed)))
    sq = Shape.rectangle(0, 0, 2, 2)
    parts = [Part("sq", "sq.dxf", sq, sq.area, quantity=5)]
    for limit, squeezed in ((4, False), (5, True)):
        calls.clear()
        monkeypatch.setattr(search_mod, "SQUEEZE_MAX_PARTS", limit)
        budget = Budget(60)
        types, items, engine = _setup([Sheet.parse_spec("strip:3")], parts, NestOptions(evaluations=60), budget)
        Search(engine, items, budget, 0).run(tuple((it, -1) for it in items))
        assert bool(calls) is squeezed
        assert all(n == 5 for n in calls)


def test_a_nest_that_squeezes_nothing_never_imports_numba():
    """Regression (CI): a batch worker of a fresh install spent its first seconds importing numba
    (compiling its own bytecode) for a job on sheets, which never squeezes; a Ctrl-C landing in that
    import printed a traceback. numba is imported where a strip is first squeezed, or where the
    solver's numpy and shapely paths have cost as much as loading its kernels would (compiled.py)."""
    import subprocess
    import sys

    code = """
import sys
from polyplace_cli.geometry import Shape
from polyplace_cli.model import NestOptions, Part, Rotations, Sheet
from polyplace_cli.nesting import nest
sq = Shape.rectangle(0, 0, 2, 2)
lay = nest([Sheet.parse_spec("10x10")], [Part("sq", "sq.dxf", sq, sq.area, quantity=4)], NestOptions(evaluations=50))
assert len(lay.sheets[0].placements) == 4
print("numba" in sys.modules)
"""
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "False"


def test_the_contact_greedy_passes_keep_to_their_share_of_the_work():
    """Regression (shapes0): the randomized contact-greedy passes may take GRASP_SHARE of the search's
    work, a separator move counting MOVE_COST of a placement. Their share was of the evaluations, a
    move counting as much as a placement, so where squeezes made most of the evaluations the passes
    took 20 of 30 s."""
    from polyplace_cli.nesting import search as search_mod

    sq = Shape.rectangle(0, 0, 2, 2)
    budget = Budget(100)
    types, items, engine = _setup([Sheet.parse_spec("strip:4")], [Part("sq", "sq.dxf", sq, sq.area, quantity=2)],
                                  NestOptions(evaluations=100), budget)
    search = Search(engine, items, budget, 0)
    moves, placements = 10_000, 1_000  # spent by the search: squeeze moves, and placements of every kind
    work = placements + search_mod.MOVE_COST * moves
    share = search_mod.GRASP_SHARE * work
    search.stats = {"squeeze": [10, 1, moves], "grasp": [3, 0, int(share) - 1]}
    assert search._grasp_turn(moves + placements)
    search.stats["grasp"][2] = int(share) + 1
    assert not search._grasp_turn(moves + placements)  # a share of the evaluations would allow 3,300
    squeezes, total = search._work(moves + placements)
    assert math.isclose(squeezes, search_mod.MOVE_COST * moves) and math.isclose(total, work)
