"""The checker's overlap and distance predicates against the exact rational oracle.

Issue 6: on 20,000 random pairs (non-convex stars, polyominoes with holes,
vertex on edge, collinear shared edges, nesting in holes, containment, and
pairs a fraction of the tolerance apart) no overlap is missed and no false
alarm is raised beyond the tolerance cases, which are counted
(``POLYPLACE_CHECK_PAIRS`` changes the number; ``benchmarks/bench_check.py``
runs the same and records the counts in BENCHMARKS.md).
"""

from __future__ import annotations

import math
import os

import numpy as np
import pytest
import shapely
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from oracles import (PAIR_KINDS, cells_polygon, compare_with_oracle, distance_sq, make_pairs, overlap_depth,
                     overlaps, random_pair)
from polyplace_cli.checking import PartRef, PlacedPart, SheetRegion, check_sheet, overlap_depths
from polyplace_cli.geometry import Tolerance

#: a 100 x 100 sheet: the scale every pair lives at
TOL = Tolerance.for_bounds((0.0, 0.0, 100.0, 100.0)).position
RNG_SEED = 6  # fix seed for reproducibility
N_PAIRS = int(os.environ.get("POLYPLACE_CHECK_PAIRS", "20000"))


def classify(pairs, tol: float = TOL, depth_every: int = 1) -> dict:
    """The checker's depth predicate against the oracle on ``pairs``."""
    a = np.array([p[0] for p in pairs], dtype=object)
    b = np.array([p[1] for p in pairs], dtype=object)
    depth, _area, _where = overlap_depths(a, b)
    return compare_with_oracle(pairs, depth, tol, depth_every)


@pytest.mark.slow
def test_random_pairs_against_the_exact_oracle():
    pairs, kinds = make_pairs(N_PAIRS, RNG_SEED, TOL)
    res = classify(pairs, depth_every=10)  # depths of every caught pair: benchmarks/bench_check.py
    print({k: (v if isinstance(v, int) else len(v)) for k, v in res.items()})
    assert res["missed"] == [], [(kinds[k], d) for k, d in res["missed"][:5]]
    assert res["false_alarms"] == [], [(kinds[k], d) for k, d in res["false_alarms"][:5]]
    assert res["shallow_depth"] == []
    # the generators really produce both sides and the tolerance cases
    assert 0.2 * N_PAIRS < res["overlapping"] < 0.8 * N_PAIRS
    assert res["tolerance_cases"] > 0
    assert res["caught"] + res["tolerance_cases"] == res["overlapping"]


@pytest.mark.parametrize("kind", PAIR_KINDS)
def test_each_kind_of_pair(kind):
    rng = np.random.default_rng(RNG_SEED + 1)
    pairs = [random_pair(rng, kind, TOL) for _ in range(150)]
    res = classify(pairs)
    assert res["missed"] == [] and res["false_alarms"] == [] and res["shallow_depth"] == []
    if kind in ("mirror_touch",):
        assert res["overlapping"] == 0  # touching only, and the checker agrees
    if kind in ("contained",):
        assert res["overlapping"] == len(pairs)  # b lies in a's largest inscribed disk


def test_pairs_through_the_whole_sheet_check():
    """The layout path (STRtree candidates, then depth) flags exactly what the kernel does."""
    pairs, _kinds = make_pairs(350, RNG_SEED + 2, TOL)
    box = shapely.box(-100, -100, 200, 200)
    sheet = SheetRegion(1, box, box, shapely.MultiPolygon(), box.boundary, Tolerance(position=TOL))
    flagged = []
    for a, b in pairs:
        res = check_sheet(sheet, [PlacedPart(PartRef("a", 1, "a"), a), PlacedPart(PartRef("b", 1, "b"), b)])
        kinds = [p.kind.value for p in res.problems]
        assert set(kinds) <= {"overlap"}
        flagged.append(res.problems[0].measure if kinds else 0.0)
        if not kinds:
            assert res.least_gap == pytest.approx(shapely.distance(a, b), abs=1e-12)
    res = compare_with_oracle(pairs, np.array(flagged), TOL)
    assert res["missed"] == [] and res["false_alarms"] == []
    assert res["caught"] > 50


# -- named regression-style cases ---------------------------------------------

def _sq(x, y, s=1.0):
    return shapely.box(x, y, x + s, y + s)


CASES = [
    pytest.param(_sq(0, 0), _sq(1, 0), False, id="shared edge"),
    pytest.param(_sq(0, 0), _sq(1, 1), False, id="shared corner"),
    pytest.param(_sq(0, 0), _sq(1, 0.5), False, id="collinear offset edge"),
    pytest.param(_sq(0, 0), _sq(0, 0), True, id="identical"),
    pytest.param(_sq(0, 0, 3), _sq(1, 1), True, id="contained"),
    pytest.param(_sq(0, 0, 3), _sq(0, 0), True, id="contained in a corner"),
    pytest.param(shapely.Polygon(_sq(0, 0, 4).exterior, [_sq(1, 1, 2).exterior]), _sq(1, 1, 2), False,
                 id="exactly fills the hole"),
    pytest.param(shapely.Polygon(_sq(0, 0, 4).exterior, [_sq(1, 1, 2).exterior]), _sq(1.5, 1.5), False,
                 id="inside the hole"),
    pytest.param(shapely.Polygon(_sq(0, 0, 4).exterior, [_sq(1, 1, 2).exterior]), _sq(0.5, 0.5, 3), True,
                 id="covers the hole"),
    pytest.param(shapely.Polygon([(0, 0), (2, 0), (1, 1)]), shapely.Polygon([(1, 1), (2, 2), (0, 2)]), False,
                 id="vertex on vertex"),
    pytest.param(shapely.Polygon([(0, 0), (2, 0), (2, 2), (0, 2)]), shapely.Polygon([(1, 2), (2, 3), (0, 3)]),
                 False, id="vertex on edge"),
    pytest.param(_sq(0, 0), _sq(1 - 0.25 * TOL, 0), False, id="a quarter tolerance deep: touching"),
    pytest.param(_sq(0, 0), _sq(1 - 4 * TOL, 0), True, id="four tolerances deep"),
    pytest.param(shapely.Polygon([(0, 0), (4, 0), (4, 1), (1, 1), (1, 3), (4, 3), (4, 4), (0, 4)]),
                 _sq(2, 1, 2), False, id="comb: square in the notch"),
]


@pytest.mark.parametrize("a, b, expected", CASES)
def test_named_cases(a, b, expected):
    depth, _area, where = overlap_depths([a], [b])
    assert bool(depth[0] > TOL) is expected
    if expected:
        assert where[0] is not None and a.buffer(TOL).contains(where[0]) and b.buffer(TOL).contains(where[0])
    if expected and overlaps(a, b) and overlap_depth(a, b) > 2 * TOL:
        assert depth[0] >= overlap_depth(a, b) * (1 - 1e-6)


# -- hypothesis: polyomino pairs on a grid, where touching is the rule ---------

cell = st.tuples(st.integers(0, 5), st.integers(0, 5))


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.lists(cell, min_size=1, max_size=14, unique=True), st.lists(cell, min_size=1, max_size=14, unique=True),
       st.integers(-3, 3), st.integers(-3, 3))
def test_polyomino_pairs_match_the_oracle(ca, cb, dx, dy):
    a = cells_polygon(ca, unit=10)
    b = shapely.affinity.translate(cells_polygon(cb, unit=10), 5 * dx, 5 * dy)
    depth, _area, _where = overlap_depths([a], [b])
    exact = overlaps(a, b)
    # integer coordinates: every exact overlap is at least half a cell wide
    assert bool(depth[0] > TOL) is exact
    if exact:
        assert math.isclose(depth[0], overlap_depth(a, b), rel_tol=1e-9) or depth[0] > overlap_depth(a, b)


@settings(max_examples=100, deadline=None)
@given(st.integers(0, 2**32 - 1), st.sampled_from(["random", "nested", "mirror_touch", "polyomino"]))
def test_distances_match_the_oracle(seed, kind):
    """The gap the checker measures (shapely distance) is the exact distance, to rounding."""
    a, b = random_pair(np.random.default_rng(seed), kind, TOL)
    exact = math.sqrt(distance_sq(a, b))
    assert math.isclose(shapely.distance(a, b), exact, rel_tol=1e-12, abs_tol=1e-12)
