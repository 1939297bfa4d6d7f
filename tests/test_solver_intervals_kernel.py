"""The compiled free intervals (solver/_intervals_kernel.py) against the numpy version, bit for bit.

Which of the two answers depends on when the kernels' thread is done, so any difference could
make the same run give two layouts: they must agree exactly, ends and labels, on shapes in
general position and on integer ones full of ties (exact fits, collinear edges, equal λ).
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from polyplace_cli.geometry import Shape
from polyplace_cli.solver import compiled, intervals, obstacle_pairs
from polyplace_cli.solver.contacts import contact_segments

from shapes import comb, edge_lists, frame, integer_polygons, rect, star_polygons

FIELDS = ("contact", "x0", "x1", "end0", "end1", "pair_contact", "pair_parallelogram", "pair_alpha", "pair_beta")


pytestmark = pytest.mark.usefixtures("compiled_kernels")


def _both(part: Shape, angle: float, container: Shape, placed, tol: float = 1e-6):
    P, E = edge_lists(part, angle, container, placed, tol)
    # the parallelograms of every pair, and of a selection of pairs, by the kernel and by numpy
    j, k = np.repeat(np.arange(P.count), E.count), np.tile(np.arange(E.count), P.count)
    for sel in (slice(None), slice(1, None, 3)):
        assert intervals.same_parallelograms(intervals._parallelograms_compiled(P, E, tol, j[sel], k[sel]),
                                             intervals._parallelograms_numpy(P, E, tol, j[sel], k[sel]))
    C, Q = contact_segments(P, E), intervals.parallelograms(P, E, tol)
    ci, pi = intervals.candidate_pairs(C, Q)
    return (intervals._free_intervals_numpy(C, Q, tol, ci, pi),
            intervals._free_intervals_compiled(C, Q, tol, ci, pi))


def _assert_same(a, b):
    for f in FIELDS:
        x, y = getattr(a, f), getattr(b, f)
        assert x.dtype.kind == y.dtype.kind, f
        assert np.array_equal(x, y), f


@settings(max_examples=60, deadline=None)
@given(star_polygons(), star_polygons(), star_polygons(), st.floats(0, 6.3), st.floats(-3, 3), st.floats(-3, 3))
def test_general_position(part, a, b, angle, dx, dy):
    a, b = a.translated(8 + dx, 8 + dy), b.translated(14, 9)
    _assert_same(*_both(part, angle, rect(0, 0, 24, 18), [a, b]))


@settings(max_examples=60, deadline=None)
@given(integer_polygons(), integer_polygons(), st.integers(-3, 3), st.integers(-3, 3),
       st.sampled_from([0.0, np.pi / 2, np.pi]))
def test_integer_shapes_full_of_ties(part, ob, dx, dy, angle):
    placed = [ob.translated(8 + dx, 8 + dy), ob.translated(8, 8 + 12), rect(0, 0, 4, 4), rect(4, 0, 8, 3)]
    _assert_same(*_both(part, angle, rect(0, 0, 30, 30), placed))


def test_exact_fits_holes_and_combs():
    # a pocket exactly the part's width, a part inside a frame's hole, interlocking combs
    cases = [
        (rect(0, 0, 2, 1), [rect(0, 0, 3, 2), rect(5, 0, 8, 2)], rect(0, 0, 8, 4)),
        (rect(0, 0, 1, 1), [frame(5, 3).translated(1, 1)], rect(0, 0, 8, 8)),
        (comb(4, 7.0, 2.0, 1.0), [comb(4, 7.0, 2.0, 1.0).translated(0.5, 1.0)], rect(0, 0, 10, 6)),
    ]
    for part, placed, container in cases:
        a, b = _both(part, 0.0, container, placed)
        assert a.count > 0
        _assert_same(a, b)


def test_the_self_test_runs_the_kernel():
    assert intervals.self_test()


def _brute_pairs(clo, chi, qlo, qhi):
    meet = ((clo[:, None, 0] <= qhi[None, :, 0]) & (qlo[None, :, 0] <= chi[:, None, 0])
            & (clo[:, None, 1] <= qhi[None, :, 1]) & (qlo[None, :, 1] <= chi[:, None, 1]))
    return np.nonzero(meet)  # row-major: by contact, then parallelogram


@settings(max_examples=80, deadline=None)
@given(st.integers(0, 40), st.integers(0, 120), st.booleans(), st.integers(0, 2**32 - 1))
def test_box_pairs_are_every_meeting_pair_in_order(n, m, integer, seed):
    # the kernel, shapely's tree (whose answer is put in the kernel's order) and the obstacles' numpy
    # pairs (before the kernel is ready) against all pairs compared: integer boxes touch along sides
    # and corners, points and segments among them, and a tenth are as long as a container's edges
    # or as tall as its sides (the kernel compares those with every box, not through its grid)
    rng = np.random.default_rng(seed)

    def boxes(k):
        if integer:
            lo = rng.integers(0, 20, (k, 2)).astype(float)
            size = rng.integers(0, 4, (k, 2)).astype(float)
        else:
            lo = rng.uniform(-5, 15, (k, 2))
            size = rng.exponential(1.5, (k, 2)) * (rng.random((k, 2)) > 0.1)
        size[rng.random(k) < 0.1, 0] = 40.0
        size[rng.random(k) < 0.1, 1] = 30.0
        return lo, lo + size

    clo, chi = boxes(n)
    qlo, qhi = boxes(m)
    want = _brute_pairs(clo, chi, qlo, qhi)
    for got in (compiled.kernels().box_pairs(clo, chi, qlo, qhi), intervals._box_pairs_shapely(clo, chi, qlo, qhi),
                obstacle_pairs.brute_pairs(clo, chi, qlo, qhi)):
        assert np.array_equal(got[0], want[0]) and np.array_equal(got[1], want[1])


@settings(max_examples=80, deadline=None)
@given(st.integers(0, 400), st.integers(1, 12), st.integers(0, 2**32 - 1))
def test_the_kernels_order_by_contact_then_key_is_two_stable_sorts(n, n_c, seed):
    # the free intervals' sweep takes the blocking rows by (contact, λ), ties in row order: the
    # kernel's counting sort (and in-place sort of each contact's rows, numpy's beyond 64) must be
    # numpy's two stable sorts, NaN last, on few contacts (groups past 64) and on many ties
    from polyplace_cli.solver import _intervals_kernel

    rng = np.random.default_rng(seed)
    contact = rng.integers(0, n_c, n + 5)
    key = rng.integers(-3, 4, n + 5).astype(float)
    key[rng.random(n + 5) < 0.05] = np.nan
    key[rng.random(n + 5) < 0.3] = rng.uniform(-1, 1)
    sel = np.sort(rng.choice(n + 5, n, replace=False)).astype(np.int64)
    b1 = sel[np.argsort(key[sel], kind="mergesort")]
    want = b1[np.argsort(contact[b1], kind="mergesort")]
    got = _intervals_kernel._by_contact_then(sel, contact, key, n_c)
    assert np.array_equal(got, want)


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 300), st.integers(1, 80), st.integers(0, 2**32 - 1))
def test_the_roots_merge_order_is_lexsort(n, n_idx, seed):
    # trig's merge of roots sorts (form, angle) pairs: the kernel must give np.lexsort's order,
    # ties in their order, NaN last, runs of any length
    rng = np.random.default_rng(seed)
    idx = rng.integers(0, n_idx, n).astype(np.int64)
    key = rng.integers(0, 5, n).astype(float)
    key[rng.random(n) < 0.05] = np.nan
    key = np.where(rng.random(n) < 0.5, rng.uniform(0, 6.3, n), key)  # ties, and distinct angles
    got = compiled.kernels().order_by_index_then(idx, key)
    assert np.array_equal(got, np.lexsort((key, idx)))


@settings(max_examples=40, deadline=None)
@given(st.integers(1, 400), st.integers(0, 2**32 - 1))
def test_the_roots_are_the_same_with_the_kernels_and_without(n, seed):
    # cs and trig2 roots, double ones included, merged through the kernel or through lexsort
    from polyplace_cli.solver import trig

    rng = np.random.default_rng(seed)
    f = rng.normal(size=(n, 3))
    f[: n // 4, 2] = np.hypot(f[: n // 4, 0], f[: n // 4, 1])  # tangent: double roots
    k = rng.normal(size=(n, 5))
    k[: n // 5] = trig.cs_product(f[: n // 5], f[: n // 5])  # squares: double roots
    with_kernels = trig.cs_roots(f), trig.trig2_roots(k)
    ready = compiled.ready
    try:
        compiled.ready = lambda seconds=0.0: False
        without = trig.cs_roots(f), trig.trig2_roots(k)
    finally:
        compiled.ready = ready
    for (a, b), (c, d) in zip(with_kernels, without):
        assert compiled.same_bits((a, c), (b, d))
