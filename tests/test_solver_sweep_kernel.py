"""The compiled evaluation of a contact's constraints and its gaps (solver/_sweep_kernel.py) against
the numpy versions (solver/rotation_eval.py), bit for bit.

Which of the two answers depends on when the kernels' thread is done, so any difference could make
the same rotating query give two answers: they must agree exactly on every contact of scenes in
general position and of integer ones at right angles (D = 0 and α = 0 at the critical angles),
at the pairs' own events, and on coefficients drawn from small grids (ties, zeros, signed zeros).
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from polyplace_cli.geometry import Tolerance
from polyplace_cli.solver import compiled, rotation_eval
from polyplace_cli.solver.rotation import bottom_left_rotating, rotational_free_space
from polyplace_cli.solver.rotation_contacts import ContactBuilder
from polyplace_cli.solver.rotation_sweep import _A_ZERO, ContactSweep
from polyplace_cli.solver.types import ObstacleSet

from shapes import rect, star

pytestmark = pytest.mark.usefixtures("compiled_kernels")


def _same(want, got) -> bool:
    return len(want) == len(got) and compiled.same_bits(*zip(want, got))


def _check(args):
    k = compiled.kernels()
    want = rotation_eval.evaluate_numpy(*args)
    assert _same(want, k.sweep_evaluate(*args))
    gaps = rotation_eval.gaps_numpy(*want)
    assert _same(gaps, k.sweep_gaps(*want))
    return want, gaps


SCENES = {
    # general position: a star among a box and a star
    "stars": (star(3, 0.4, 0.9, 0.2), ObstacleSet(rect(0, 0, 4, 3), (rect(1.6, 1.2, 2.2, 1.9),
                                                                   star(3, 0.3, 0.6, 0.5, 3.0, 0.9)))),
    # integer boxes: parallel edges and exact fits at every quarter turn
    "boxes": (rect(0, 0, 2, 1), ObstacleSet(rect(0, 0, 5, 3), (rect(0, 0, 2, 1), rect(3, 0, 5, 2)))),
}


@pytest.mark.parametrize("name", sorted(SCENES))
def test_every_contact_of_a_scene(name):
    part, obs = SCENES[name]
    tol = Tolerance.for_bounds(obs.container.bounds)
    builder = ContactBuilder(part, obs, tol)
    rng = np.random.default_rng(3)
    blocking = free = 0
    for cd in builder.contacts():
        sw = ContactSweep(builder, cd, tol)
        if sw.K == 0:
            continue
        _, events = sw.pair_events()
        thetas = np.concatenate([events, np.arange(8) * (math.pi / 4), rng.uniform(0, 2 * math.pi, 16)])
        args = (sw._P2, sw._Q2, sw._Dc, sw._tauc, sw._cols, np.cos(thetas), np.sin(thetas), _A_ZERO * sw._scaleQ)
        want, gaps = _check(args)
        blocking += int(want[0].sum())
        free += len(gaps[0])
    assert blocking > 100 and free > 100


def _coefficients(K):
    grid = st.sampled_from([0.0, -0.0, 1.0, -1.0, 0.5, 2.0, -3.0, 1e-15, -1e-16])
    return hnp.arrays(float, (3, 4 * K), elements=grid)


@settings(max_examples=80, deadline=None)
@given(st.integers(0, 6).flatmap(lambda K: st.tuples(
    _coefficients(K), _coefficients(K), hnp.arrays(float, (3, K), elements=st.sampled_from([0.0, 1.0, -1.0, 2.0])),
    hnp.arrays(float, (K, 4), elements=st.sampled_from([0.0, -0.0, 1e-9, 0.5])))),
    st.lists(st.sampled_from([0.0, math.pi / 2, math.pi, 1.0, -2.0, math.nan]), min_size=1, max_size=6))
def test_coefficients_from_small_grids(arrays, thetas):
    P2, Q2, Dc, tauc = arrays
    K = Dc.shape[1]
    th = np.array(thetas)
    _check((P2, Q2, Dc, tauc, np.arange(K, dtype=np.int64) * 5, np.cos(th), np.sin(th), 3e-14))


def test_the_self_test_catches_a_kernel_that_disagrees(monkeypatch):
    assert rotation_eval.self_test()
    real = compiled.kernels().sweep_gaps

    def last_gap_dropped(*args):
        out = real(*args)
        return tuple(x[:-1] for x in out)

    monkeypatch.setattr(compiled.kernels(), "sweep_gaps", last_gap_dropped)
    assert not rotation_eval.self_test()


def test_a_rotating_query_is_the_same_with_and_without_the_kernels(monkeypatch):
    part, obs = SCENES["stars"]
    tol = Tolerance.for_bounds(obs.container.bounds)
    with_kernels = rotational_free_space(part, obs, tol), bottom_left_rotating(part, obs, tol)
    monkeypatch.setattr(compiled, "ready", lambda seconds=0.0: False)
    without = rotational_free_space(part, obs, tol), bottom_left_rotating(part, obs, tol)
    assert json.dumps(with_kernels[0].to_json(), sort_keys=True) == json.dumps(without[0].to_json(), sort_keys=True)
    assert with_kernels[1] == without[1]
    assert with_kernels[0].stats["faces"] > 50
