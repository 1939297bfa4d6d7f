"""Roots of cs and trig2 forms against mpmath at high precision and dense sampling."""

from __future__ import annotations

import math

import mpmath
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from polyplace_cli.solver.trig import (
    TWO_PI,
    cs_cross,
    cs_eval,
    cs_product,
    cs_roots,
    merge_angles,
    trig2_eval,
    trig2_from_cs,
    trig2_roots,
)

RNG_SEED = 0
mpmath.mp.dps = 50


def _ang_dist(a, b):
    d = abs(a - b) % TWO_PI
    return min(d, TWO_PI - d)


def _match(found, expected, tol):
    """Every expected root found once, nothing else."""
    found = sorted(found)
    assert len(found) == len(expected), (found, expected)
    for e in expected:
        assert min(_ang_dist(e, f) for f in found) <= tol, (found, expected)


def _roots_of(idx, th, i):
    return list(th[idx == i])


# -- cs forms -----------------------------------------------------------------------
def _mp_cs_roots(a, b, c):
    a, b, c = mpmath.mpf(a), mpmath.mpf(b), mpmath.mpf(c)
    r = mpmath.sqrt(a * a + b * b)
    if r == 0 or abs(c) > r:
        return []
    phi = mpmath.atan2(b, a)
    w = mpmath.acos(-c / r)  # fine at 50 digits: the test's reference, not the method
    out = [float((phi + w) % (2 * mpmath.pi)), float((phi - w) % (2 * mpmath.pi))]
    return [out[0]] if w == 0 else out


def test_cs_roots_match_mpmath_on_random_forms():
    rng = np.random.default_rng(RNG_SEED)
    forms = rng.normal(size=(300, 3)) * rng.choice([1e-3, 1.0, 1e3], size=(300, 1))
    idx, th = cs_roots(forms)
    for i, (a, b, c) in enumerate(forms):
        expected = _mp_cs_roots(a, b, c)
        r = math.hypot(a, b)
        if expected and abs(abs(c) - r) < 1e-6 * r:
            continue  # nearly tangent: covered by the double-root test
        _match(_roots_of(idx, th, i), expected, 1e-11)


@pytest.mark.parametrize("a,b,c", [
    pytest.param(3, 4, 5, id="3-4-5 tangent from above"),
    pytest.param(-5, 12, -13, id="5-12-13 tangent from below"),
    pytest.param(8, -15, 17, id="8-15-17"),
    pytest.param(0, 2, -2, id="sin = 1 at pi/2"),
    pytest.param(1, 0, 1, id="double root at pi"),
    pytest.param(-1, 0, 1, id="double root at 0"),
])
def test_cs_double_root_is_one_root(a, b, c):
    idx, th = cs_roots(np.array([[a, b, c]], dtype=float))
    expected = float(mpmath.atan2(-b * mpmath.sign(c), -a * mpmath.sign(c)) % (2 * mpmath.pi))
    assert len(th) == 1
    assert _ang_dist(th[0], expected) <= 1e-7  # a double root is determined to sqrt(eps)
    assert abs(cs_eval([a, b, c], th[0])) <= 1e-12 * (abs(a) + abs(b) + abs(c))


def test_cs_root_at_pi_comes_out_without_division():
    # c - a = 0: the half-angle quadratic loses its leading term, the root is theta = pi
    idx, th = cs_roots(np.array([[2.0, 1.0, 2.0]]))
    assert any(_ang_dist(t, math.pi) <= 1e-14 for t in th)
    assert len(th) == 2


def test_cs_without_roots_and_zero_form():
    idx, th = cs_roots(np.array([[1.0, 1.0, 3.0], [0.0, 0.0, 0.0], [0.0, 0.0, 1.0]]))
    assert len(th) == 0


# -- trig2 forms --------------------------------------------------------------------
def _mp_trig2_real_roots(k):
    k0, k1, k2, k3, k4 = (mpmath.mpf(float(v)) for v in k)
    coeffs = [k0 - k1 + k3, 2 * k2 - 4 * k4, 2 * k0 - 6 * k3, 2 * k2 + 4 * k4, k0 + k1 + k3]
    out = []
    while coeffs and coeffs[0] == 0:
        coeffs = coeffs[1:]
    if len(coeffs) < 5:
        out.append(math.pi)
    if len(coeffs) >= 2:
        try:
            roots = mpmath.polyroots(coeffs[::-1], maxsteps=400, extraprec=400, asc=True)
        except TypeError:  # mpmath before 1.4 takes descending powers only
            roots = mpmath.polyroots(coeffs, maxsteps=400, extraprec=400)
        for t in roots:
            if abs(mpmath.im(t)) < mpmath.mpf(10) ** -30:
                out.append(float((2 * mpmath.atan(mpmath.re(t))) % (2 * mpmath.pi)))
    return out


def test_trig2_roots_match_mpmath_on_random_forms():
    rng = np.random.default_rng(RNG_SEED + 1)
    ks = rng.normal(size=(300, 5))
    idx, th = trig2_roots(ks)
    checked = 0
    for i, k in enumerate(ks):
        expected = _mp_trig2_real_roots(k)
        dk = np.array([0, k[2], -k[1], 2 * k[4], -2 * k[3]])
        if any(abs(trig2_eval(dk, e)) < 1e-4 for e in expected):
            continue  # nearly double: see the double-root tests
        _match(_roots_of(idx, th, i), expected, 1e-10)
        checked += 1
    assert checked > 250


def test_trig2_roots_bracket_every_sign_change_of_dense_sampling():
    rng = np.random.default_rng(RNG_SEED + 2)
    ks = rng.normal(size=(200, 5))
    grid = np.linspace(0.0, TWO_PI, 8193)
    vals = trig2_eval(ks[:, None, :], grid[None, :])
    idx, th = trig2_roots(ks)
    for i in range(len(ks)):
        mine = _roots_of(idx, th, i)
        assert all(abs(trig2_eval(ks[i], t)) <= 1e-10 * np.abs(ks[i]).sum() for t in mine)
        change = np.flatnonzero(np.sign(vals[i, :-1]) != np.sign(vals[i, 1:]))
        for c in change:
            lo, hi = grid[c], grid[c + 1]
            assert any(lo - 1e-9 <= t <= hi + 1e-9 or _ang_dist(t, lo) < 1e-9 for t in mine), (i, lo, hi, mine)


def test_trig2_double_roots_of_products_reported_once():
    rng = np.random.default_rng(RNG_SEED + 3)
    for trial in range(60):
        f = rng.normal(size=3)
        if math.hypot(f[0], f[1]) < abs(f[2]) + 0.1:
            f[2] = 0.3 * math.hypot(f[0], f[1])
        # f squared: both roots of f are double roots of f²
        idx, th = trig2_roots(cs_product(f, f)[None, :])
        expected = _mp_cs_roots(*f)
        _match(list(th), expected, 1e-7)
        # tangent form times a generic one: one double root, two simple ones
        r = math.hypot(f[0], f[1])
        g = np.array([f[0], f[1], r])  # touches zero once
        idx, th = trig2_roots(cs_product(g, f)[None, :])
        touch = math.atan2(f[1], f[0]) + math.pi  # r cos(θ − φ) + r = 0 at θ = φ + π
        _match(list(th), [touch % TWO_PI] + expected, 1e-7)


def test_trig2_root_at_pi_and_cross_of_ratios():
    # (1 + cos) sin: simple root at 0, triple-ish root at pi
    idx, th = trig2_roots(cs_product([1.0, 0.0, 1.0], [0.0, 1.0, 0.0])[None, :])
    _match(list(th), [0.0, math.pi], 1e-7)
    # n1/d1 = n2/d2 where n1 d2 - n2 d1 = 0
    n1, d1, n2, d2 = [1.0, 0.5, 0.2], [0.1, 0.3, 2.0], [0.4, -0.2, 0.6], [0.0, 0.2, 1.5]
    idx, th = trig2_roots(cs_cross(n1, d1, n2, d2)[None, :])
    assert len(th) >= 1
    for t in th:
        assert abs(cs_eval(n1, t) / cs_eval(d1, t) - cs_eval(n2, t) / cs_eval(d2, t)) < 1e-12


def test_trig2_of_a_cs_form_has_its_roots():
    f = np.array([1.0, -2.0, 0.7])
    idx, th = trig2_roots(trig2_from_cs(f)[None, :])
    _match(list(th), _mp_cs_roots(*f), 1e-11)


def test_merge_angles_joins_runs_and_wraps():
    t = merge_angles([0.1, 0.1 + 1e-14, 3.0, TWO_PI - 1e-14, 1e-15], tol=1e-12)
    assert len(t) == 3
    assert t[0] == pytest.approx(1e-15, abs=1e-13)


@settings(max_examples=200, deadline=None)
@given(st.lists(st.tuples(st.floats(-3, 3), st.floats(-3, 3), st.floats(-4, 4)), min_size=1, max_size=30),
       st.lists(st.tuples(st.floats(0, 2 * math.pi), st.floats(0, 0.5)), min_size=1, max_size=3))
def test_the_forms_left_unsolved_have_no_root_in_the_arcs(forms, arcs):
    """rotation_sweep._cs_near drops only cs forms none of whose roots cs_roots reports lies within
    the tolerance of an arc (so a sweep over those arcs sees every event it saw before)."""
    from polyplace_cli.solver.rotation_sweep import _cs_near

    f = np.array(forms, dtype=float)
    arcs = [(a, a + w) for a, w in arcs]
    atol = 1e-9
    kept = set(_cs_near(f, arcs, atol).tolist())
    idx, th = cs_roots(f, atol)
    for i, t in zip(idx.tolist(), th.tolist()):
        if any((t - a) % (2 * math.pi) <= (b - a) + atol or (a - t) % (2 * math.pi) <= atol for a, b in arcs):
            assert i in kept, (f[i], t, arcs)
