"""The exact oracles themselves (tests/oracles.py): known answers, and agreement with
shapely wherever floats are exact (integer coordinates, answers far from zero)."""

from __future__ import annotations

from fractions import Fraction

import numpy as np
import pytest
import shapely

from oracles import (PAIR_KINDS, covers, distance_sq, overlap_area, overlap_depth, overlaps, point_in_shape,
                     random_pair, segments_cross_properly)

SQ = [(0, 0), (2, 0), (2, 2), (0, 2)]
FRAME = ([(0, 0), (4, 0), (4, 4), (0, 4)], [[(1, 1), (3, 1), (3, 3), (1, 3)]])


def _sq(x, y, s=2):
    return [(x, y), (x + s, y), (x + s, y + s), (x, y + s)]


@pytest.mark.parametrize("a, b, area", [
    pytest.param(SQ, _sq(2, 0), 0, id="shared edge"),
    pytest.param(SQ, _sq(2, 2), 0, id="shared corner"),
    pytest.param(SQ, _sq(2, 1), 0, id="collinear, offset"),
    pytest.param(SQ, SQ, 4, id="identical"),
    pytest.param(SQ, SQ[::-1], 4, id="identical, other orientation"),
    pytest.param(SQ, _sq(1, 1), 1, id="corner overlap"),
    pytest.param(SQ, _sq(0.5, 0.5, 1), 1, id="contained"),
    pytest.param(SQ, _sq(0, 0, 1), 1, id="contained in a corner"),
    pytest.param(FRAME, _sq(1, 1), 0, id="fills the hole exactly"),
    pytest.param(FRAME, _sq(1.5, 1.5, 1), 0, id="inside the hole"),
    pytest.param(FRAME, _sq(0.5, 0.5, 3), 5, id="covers the hole"),
    pytest.param(FRAME, FRAME, 12, id="frame on frame"),
    pytest.param([(0, 0), (4, 0), (2, 2)], [(2, 2), (4, 4), (0, 4)], 0, id="vertex on vertex"),
    pytest.param([(0, 0), (4, 0), (4, 4), (0, 4)], [(2, 4), (3, 6), (1, 6)], 0, id="vertex on edge"),
    pytest.param([(0, 0), (4, 0), (4, 4), (0, 4)], [(2, 3), (3, 6), (1, 6)], Fraction(1, 3), id="vertex just in"),
    pytest.param(SQ, _sq(Fraction(1, 3), Fraction(1, 7)), Fraction(5, 3) * Fraction(13, 7), id="rational"),
    pytest.param(SQ, _sq(2 - 2.0**-40, 0), Fraction(2, 2**40), id="2^-40 deep"),
])
def test_known_areas(a, b, area):
    assert overlap_area(a, b) == area
    assert overlap_area(b, a) == area
    assert overlaps(a, b) is (area > 0)


def test_depth_of_a_sliver_is_its_width():
    w = Fraction(1, 1000)
    d = overlap_depth(_sq(0, 0, 10), _sq(10 - w, 0, 10))
    assert d == pytest.approx(float(w) * 10 / (10 + float(w)), rel=1e-12)


def test_point_in_shape_and_crossings():
    assert point_in_shape((2, 2), FRAME) == -1  # in the hole
    assert point_in_shape((1, 2), FRAME) == 0  # on the hole's edge
    assert point_in_shape((0.5, 0.5), FRAME) == 1
    assert point_in_shape((0, 4), FRAME) == 0  # a vertex
    assert point_in_shape((5, 0), FRAME) == -1  # level with the bottom edge, outside
    assert segments_cross_properly((0, 0), (2, 2), (0, 2), (2, 0))
    assert not segments_cross_properly((0, 0), (2, 2), (1, 1), (2, 0))  # touching at an end
    assert not segments_cross_properly((0, 0), (2, 2), (1, 1), (3, 3))  # collinear


def test_distance_and_covers():
    assert distance_sq(SQ, _sq(5, 6)) == 3 * 3 + 4 * 4
    assert distance_sq(FRAME, _sq(1.5, 1.5, 1)) == Fraction(1, 4)
    assert distance_sq(SQ, _sq(1, 1)) == 0 and distance_sq(SQ, _sq(2, 0)) == 0
    assert covers(SQ, _sq(0, 0, 1)) and covers(SQ, SQ) and not covers(SQ, _sq(1.5, 0, 1))
    assert not covers(FRAME, _sq(0.5, 0.5, 1)) and covers(FRAME, _sq(0, 0, 1))


@pytest.mark.parametrize("kind", [k for k in PAIR_KINDS if k != "near_touch"])
def test_agrees_with_shapely_on_integer_pairs(kind):
    """On integer (or half-integer) coordinates shapely's answers are exact enough to compare."""
    rng = np.random.default_rng(17)
    for _ in range(60):
        a, b = random_pair(rng, kind)
        inter = a.intersection(b).area
        assert float(overlap_area(a, b)) == pytest.approx(inter, rel=1e-9, abs=1e-9)
        assert overlaps(a, b) is (inter > 1e-9)
        assert covers(a, b) is (b.difference(a).area < 1e-9)
        p = b.exterior.coords[0]
        want = 0 if a.boundary.distance(shapely.Point(p)) == 0 else (1 if a.contains(shapely.Point(p)) else -1)
        assert point_in_shape(p, a) == want


@pytest.mark.parametrize("kind", PAIR_KINDS)
def test_oracle_is_self_consistent(kind):
    """Symmetry, bounds and cover: the oracle's answers agree with each other, exactly."""
    from oracles import exact_shape

    def area(shape):
        rings = exact_shape(shape)
        tw = 0
        for ring in rings:
            for (x0, y0), (x1, y1) in zip(ring, ring[1:] + ring[:1]):
                tw += x0 * y1 - x1 * y0
        return tw / 2

    rng = np.random.default_rng(23)
    for _ in range(40):
        a, b = random_pair(rng, kind, 1e-7)
        ab, ba = overlap_area(a, b), overlap_area(b, a)
        assert ab == ba and 0 <= ab <= min(area(a), area(b))
        assert overlaps(a, b) is overlaps(b, a) is (ab > 0)
        if covers(a, b):
            assert ab == area(b) and distance_sq(a, b) == 0
        if distance_sq(a, b) > 0:
            assert ab == 0
