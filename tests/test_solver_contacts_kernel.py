"""The compiled contact segments (solver/_contacts_kernel.py) against the numpy version, bit for bit.

Which of the two answers depends on when the kernels' thread is done, so any difference could
make the same run give two layouts: they must agree exactly, in the same order, on shapes in
general position and on integer ones turned by right angles, where the direction tests meet
collinear edges (cross products of zero, decided by the slack) everywhere.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from polyplace_cli.geometry import Shape, roll_rows, signed_area
from polyplace_cli.solver import compiled, contacts, obstacle_pairs
from polyplace_cli.solver.contacts import obstacle_edges, part_edges
from polyplace_cli.solver.types import ObstacleSet

from shapes import comb, edge_lists, frame, integer_polygons, rect, star_polygons


pytestmark = pytest.mark.usefixtures("compiled_kernels")


def _assert_same(part: Shape, angle: float, container: Shape, placed, tol: float = 1e-6):
    P, E = edge_lists(part, angle, container, placed, tol)
    want = contacts._contact_segments_numpy(P, E)
    got = contacts._contact_segments_compiled(P, E)
    assert contacts.same_contacts(want, got)
    return want


@settings(max_examples=60, deadline=None)
@given(star_polygons(), star_polygons(), star_polygons(), st.floats(0, 6.3), st.floats(-3, 3), st.floats(-3, 3))
def test_general_position(part, a, b, angle, dx, dy):
    a, b = a.translated(8 + dx, 8 + dy), b.translated(14, 9)
    assert _assert_same(part, angle, rect(0, 0, 24, 18), [a, b]).count > 0


@settings(max_examples=60, deadline=None)
@given(integer_polygons(), integer_polygons(), st.integers(-3, 3), st.integers(-3, 3),
       st.sampled_from([0.0, np.pi / 2, np.pi, 3 * np.pi / 2]))
def test_integer_shapes_turned_by_right_angles(part, ob, dx, dy, angle):
    placed = [ob.translated(8 + dx, 8 + dy), ob.translated(8, 8 + 12), rect(0, 0, 4, 4), rect(4, 0, 8, 3)]
    _assert_same(part, angle, rect(0, 0, 30, 30), placed)


def test_holes_frames_and_combs():
    # a part with a hole, a frame's hole as free space, interlocking combs (collinear teeth)
    holed = Shape(rect(0, 0, 3, 3).outer, (rect(1, 1, 2, 2).outer,))
    cases = [
        (holed, [rect(5, 0, 8, 2)], rect(0, 0, 10, 6)),
        (rect(0, 0, 1, 1), [frame(5, 3).translated(1, 1)], rect(0, 0, 8, 8)),
        (comb(4, 7.0, 2.0, 1.0), [comb(4, 7.0, 2.0, 1.0).translated(0.5, 1.0)], rect(0, 0, 10, 6)),
    ]
    for part, placed, container in cases:
        got = _assert_same(part, 0.0, container, placed)
        assert (got.kind == 0).any() and (got.kind == 1).any()


def test_blocks_give_the_same_contacts_as_one_call(monkeypatch):
    # contacts_in_blocks splits the part's vertices in blocks: the same contacts in the same order
    # whichever version answers each block
    part = comb(12, 7.0, 1.5, 0.5)
    E = obstacle_edges(ObstacleSet(rect(0, 0, 40, 20), (comb(12, 7.0, 1.5, 0.5).translated(9, 3),), True), 1e-6)
    P = part_edges(part, 0.2, 1e-6)
    whole = contacts._contact_segments_numpy(P, E)
    monkeypatch.setattr(obstacle_pairs, "BLOCK_PAIRS", 3 * E.count)
    assert contacts.same_contacts(whole, obstacle_pairs.contacts_in_blocks(P, E))


def test_the_self_test_catches_a_kernel_that_disagrees(monkeypatch):
    assert contacts.self_test()
    real = compiled.kernels().contact_segments

    def swapped(*args):  # the same contacts, edge-vertex ones first
        a, b, kind, pj, ek = real(*args)
        o = np.argsort(-kind, kind="stable")
        return a[o], b[o], kind[o], pj[o], ek[o]

    monkeypatch.setattr(compiled.kernels(), "contact_segments", swapped)
    assert not contacts.self_test()


@pytest.mark.parametrize("n", range(6))
@pytest.mark.parametrize("k", [-2, -1, 1, 2])
def test_roll_is_numpys_roll(n, k):
    # the edges' next and previous vertices (and signed_area's) are made by roll_rows, for np.roll's answer
    a = np.arange(2.0 * n).reshape(n, 2)
    if abs(k) <= n:
        got = roll_rows(a, k)
        assert got.tobytes() == np.roll(a, k, axis=0).tobytes() and got.shape == a.shape
    ints = np.arange(n)
    if abs(k) <= n:
        assert np.array_equal(roll_rows(ints, k), np.roll(ints, k))


@pytest.mark.parametrize("seed", range(4))
def test_signed_area_is_the_np_roll_shoelace_bit_for_bit(seed):
    ring = np.random.default_rng(seed).normal(size=(3 + 7 * seed, 2)) * 10.0 ** seed
    x, y = ring[:, 0], ring[:, 1]
    want = 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y))
    assert signed_area(ring) == want


@pytest.mark.parametrize("seed", range(5))
def test_edges_in_no_polygon_give_more_contacts_than_the_first_buffer(seed):
    # random edge lists (no polygon's): about m n / 8 contacts, past the kernel's first buffer of
    # 2 (m + n) rows, which it grows
    from polyplace_cli.solver.contacts import ObstacleEdges, PartEdges

    rng = np.random.default_rng(seed)
    m, n = 40, 60
    pts = rng.uniform(-5, 5, (3, m, 2))
    P = PartEdges(pts[0], pts[1], pts[2], np.zeros(m, dtype=int), np.arange(m))
    q = rng.uniform(-5, 5, (3, n, 2))
    ix = np.arange(n)
    E = ObstacleEdges(q[0], q[1], q[2], np.zeros(n, dtype=int), ix, ix, ix)
    want = contacts._contact_segments_numpy(P, E)
    assert want.count > 2 * (m + n)
    assert contacts.same_contacts(want, contacts._contact_segments_compiled(P, E))
