"""cs forms and their roots: the arithmetic of critical angles (ALGORITHM.md §5).

Glossary:

- a **cs form** is ``a cos θ + b sin θ + c``, stored as the last axis ``(a, b, c)``
  of a float array. Rotation preserves dot and cross products, so every
  constraint of the rotation solver is a cs form in θ (Proposition 3 of
  Avnaim & Boissonnat 1989).
- a **trig2 form** is a trigonometric polynomial of degree <= 2,
  ``k0 + k1 cos θ + k2 sin θ + k3 cos 2θ + k4 sin 2θ``, stored as the last axis
  ``(k0, k1, k2, k3, k4)``. Products and cross differences ``β_q α_r − β_r α_q``
  of cs forms are trig2 forms; with ``t = tan(θ/2)`` a trig2 form is a quartic.

Root finding (every root is returned in ``[0, 2π)``):

- cs forms: the half-angle quadratic ``(c − a) t² + 2 b t + (a + c) = 0``
  solved with the cancellation-free formula and mapped back with ``atan2`` (no
  ``acos``, which loses half its digits at a double root); ``θ = π`` is the root
  at ``t = ∞`` and comes out of ``atan2`` without a division;
- trig2 forms: the quartic's companion matrix eigenvalues (``numpy.roots`` in
  batch), then Newton polishing on the trigonometric form itself; a root at
  ``θ = π`` (vanishing leading coefficient) is detected apart and the quartic
  deflated; a near-double root, where Newton on the form stalls, is polished
  as an extremum (Newton on the derivative) and kept when the form vanishes
  there;
- roots of one form closer than the angle tolerance are merged into one
  degenerate event.

All functions are vectorized over leading axes; the batch root finders return
flat ``(index, theta)`` arrays.
"""

from __future__ import annotations

import math

import numpy as np

from ..geometry import ANGLE_TOLERANCE
from . import compiled

__all__ = [
    "TWO_PI",
    "cs_eval",
    "cs_deriv",
    "cs_product",
    "cs_cross",
    "trig2_eval",
    "trig2_deriv",
    "trig2_from_cs",
    "cs_roots",
    "trig2_roots",
    "merge_angles",
    "normalize_angle",
]

TWO_PI = 2.0 * math.pi
_EPS = np.finfo(float).eps
#: a root is accepted where |form| <= ROOT_RESIDUAL * (sum of |coefficients|)
ROOT_RESIDUAL = 1e-11
#: a quartic whose leading coefficient is below this (relative) has a root at θ = π
_LEADING_ZERO = 1e-13


def normalize_angle(theta):
    """Angles mapped into ``[0, 2π)``."""
    t = np.mod(np.asarray(theta, dtype=float), TWO_PI)
    return np.where(t >= TWO_PI, 0.0, t)


# -- evaluation ---------------------------------------------------------------
def cs_eval(f, theta):
    """``a cos θ + b sin θ + c``; ``f`` is ``(..., 3)``, broadcast against ``theta``."""
    f = np.asarray(f, dtype=float)
    theta = np.asarray(theta, dtype=float)
    return f[..., 0] * np.cos(theta) + f[..., 1] * np.sin(theta) + f[..., 2]


def cs_deriv(f):
    """The derivative of a cs form, itself a cs form: ``-a sin θ + b cos θ``."""
    f = np.asarray(f, dtype=float)
    return np.stack([f[..., 1], -f[..., 0], np.zeros_like(f[..., 2])], axis=-1)


def trig2_eval(k, theta):
    k = np.asarray(k, dtype=float)
    theta = np.asarray(theta, dtype=float)
    c, s = np.cos(theta), np.sin(theta)
    return k[..., 0] + k[..., 1] * c + k[..., 2] * s + k[..., 3] * (c * c - s * s) + k[..., 4] * (2 * s * c)


def _trig2_at(k, c, s):
    """:func:`trig2_eval` with ``cos θ``, ``sin θ`` given (the same arithmetic)."""
    return k[..., 0] + k[..., 1] * c + k[..., 2] * s + k[..., 3] * (c * c - s * s) + k[..., 4] * (2 * s * c)


def trig2_deriv(k):
    k = np.asarray(k, dtype=float)
    z = np.zeros_like(k[..., 0])
    return np.stack([z, k[..., 2], -k[..., 1], 2 * k[..., 4], -2 * k[..., 3]], axis=-1)


def _trig2_d2(k, theta):
    return (-k[..., 1] * np.cos(theta) - k[..., 2] * np.sin(theta)
            - 4 * k[..., 3] * np.cos(2 * theta) - 4 * k[..., 4] * np.sin(2 * theta))


def trig2_from_cs(f):
    """A cs form as a trig2 form (no degree-2 terms)."""
    f = np.asarray(f, dtype=float)
    z = np.zeros_like(f[..., 0])
    return np.stack([f[..., 2], f[..., 0], f[..., 1], z, z], axis=-1)


def cs_product(f, g):
    """The product of two cs forms as a trig2 form (exact identities, no rounding beyond products)."""
    f = np.asarray(f, dtype=float)
    g = np.asarray(g, dtype=float)
    a1, b1, c1 = f[..., 0], f[..., 1], f[..., 2]
    a2, b2, c2 = g[..., 0], g[..., 1], g[..., 2]
    k0 = c1 * c2 + 0.5 * (a1 * a2 + b1 * b2)
    k1 = a1 * c2 + a2 * c1
    k2 = b1 * c2 + b2 * c1
    k3 = 0.5 * (a1 * a2 - b1 * b2)
    k4 = 0.5 * (a1 * b2 + a2 * b1)
    return np.stack([k0, k1, k2, k3, k4], axis=-1)


def cs_cross(n1, d1, n2, d2):
    """``n1 d2 − n2 d1``: zero where the cs ratios ``n1/d1`` and ``n2/d2`` are equal."""
    return cs_product(n1, d2) - cs_product(n2, d1)


# -- merging ------------------------------------------------------------------
def merge_angles(theta, tol: float = ANGLE_TOLERANCE, periodic: bool = True) -> np.ndarray:
    """Sorted unique angles, those closer than ``tol`` merged (kept: the first of a run).

    With ``periodic`` the angles are taken modulo 2π and a run wrapping past 2π
    is merged into the angle near 0.
    """
    t = np.sort(normalize_angle(theta) if periodic else np.asarray(theta, dtype=float).ravel())
    if t.size == 0:
        return t
    keep = np.empty(t.size, dtype=bool)
    keep[0] = True
    keep[1:] = np.diff(t) > tol
    out = t[keep]
    if periodic and out.size > 1 and out[-1] > TWO_PI - tol + out[0]:
        out = out[:-1]
    return out


def _merge_indexed(idx: np.ndarray, th: np.ndarray, tol: float) -> tuple[np.ndarray, np.ndarray]:
    if idx.size == 0:
        return idx, th
    th = normalize_angle(th)
    if compiled.ready(5e-6 + 7e-8 * idx.size):  # lexsort's cost, measured
        order = compiled.kernels().order_by_index_then(compiled.ints(idx), compiled.floats(th))
    else:
        order = np.lexsort((th, idx))
    idx, th = idx[order], th[order]
    keep = np.ones(idx.size, dtype=bool)
    keep[1:] = (idx[1:] != idx[:-1]) | (np.diff(th) > tol)
    idx, th = idx[keep], th[keep]
    # a root just below 2π and one at 0 of the same form are one root
    if idx.size > 1:
        last = np.ones(idx.size, dtype=bool)
        last[:-1] = idx[1:] != idx[:-1]
        first = np.ones(idx.size, dtype=bool)
        first[1:] = idx[1:] != idx[:-1]
        fi = np.flatnonzero(first)
        li = np.flatnonzero(last)
        wrap = (li != fi) & (th[li] > TWO_PI - tol + th[fi])
        if wrap.any():
            drop = np.zeros(idx.size, dtype=bool)
            drop[li[wrap]] = True
            idx, th = idx[~drop], th[~drop]
    return idx, th


# -- roots of cs forms --------------------------------------------------------
def cs_roots(f, tol: float = ANGLE_TOLERANCE) -> tuple[np.ndarray, np.ndarray]:
    """Roots of many cs forms: ``(index, theta)`` with ``theta`` in ``[0, 2π)``.

    A form with ``a² + b² = c²`` (within rounding) has one double root, reported
    once. An identically zero form has no isolated roots and reports none.
    """
    f = np.asarray(f, dtype=float).reshape(-1, 3)
    a, b, c = f[:, 0], f[:, 1], f[:, 2]
    scale = np.abs(f).sum(axis=1)
    r2 = a * a + b * b
    disc = r2 - c * c
    # near-tangent forms (|c| ≈ hypot(a, b)) have a double root; rounding may make disc slightly negative
    ok = (scale > 0) & (r2 > 0) & (disc >= -8 * _EPS * (r2 + c * c))
    sq = np.sqrt(np.maximum(disc, 0.0))
    q = -(b + np.where(b >= 0, sq, -sq))
    cand = [2.0 * np.arctan2(q, c - a), 2.0 * np.arctan2(a + c, q)]
    # q == 0 happens only with b == 0 and a² == c²: the root is θ = 0 (c = −a) or θ = π (c = a)
    qz = q == 0
    cand[0] = np.where(qz, np.where(np.abs(c - a) <= np.abs(a + c), math.pi, 0.0), cand[0])
    cand[1] = np.where(qz, cand[0], cand[1])
    idx = np.concatenate([np.flatnonzero(ok)] * 2)
    th = np.concatenate([cand[0][ok], cand[1][ok]])
    fi = f[idx]
    th = _polish_cs(fi, th)
    res = np.abs(cs_eval(fi, th))
    good = res <= ROOT_RESIDUAL * scale[idx]
    return _merge_indexed(idx[good], th[good], tol)


def _polish_cs(f, th, iterations: int = 3):
    d = cs_deriv(f)
    scale = np.abs(f).sum(axis=-1)
    th = np.array(th, dtype=float)
    act = np.arange(th.size)
    t, fa, da, sa = th.copy(), f, d, scale
    for _ in range(iterations):
        c, s = np.cos(t), np.sin(t)
        v = fa[..., 0] * c + fa[..., 1] * s + fa[..., 2]
        dv = da[..., 0] * c + da[..., 1] * s + da[..., 2]
        # at a double root the derivative vanishes with the value: the closed form is already exact there
        safe = np.abs(dv) > 1e-6 * sa
        step = np.where(safe, v / np.where(safe, dv, 1.0), 0.0)
        new = t - np.clip(step, -1e-3, 1e-3)
        th[act] = new
        # an angle Newton leaves where it is stays there: only the others go on (the same result)
        moved = new != t
        if not moved.any():
            break
        if not moved.all():
            act, fa, da, sa = act[moved], fa[moved], da[moved], sa[moved]
            new = new[moved]
        t = new
    return th


# -- roots of trig2 forms -----------------------------------------------------
def _quartic(k):
    k0, k1, k2, k3, k4 = (k[:, i] for i in range(5))
    # T(θ)(1 + t²)² with t = tan(θ/2), highest power first
    return np.stack([k0 - k1 + k3, 2 * k2 - 4 * k4, 2 * k0 - 6 * k3, 2 * k2 + 4 * k4, k0 + k1 + k3], axis=1)


def _poly_roots_batch(coeffs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Complex roots of many polynomials (rows, highest power first), degree per row from its leading nonzero."""
    n, width = coeffs.shape
    out_idx, out_root = [], []
    absc = np.abs(coeffs)
    rel = absc / np.maximum(absc.max(axis=1, keepdims=True), 1e-300)
    nonzero = rel > _LEADING_ZERO
    lead = np.where(nonzero.any(axis=1), nonzero.argmax(axis=1), width)
    for start in range(width - 1):
        rows = np.flatnonzero(lead == start)
        if rows.size == 0:
            continue
        c = coeffs[rows, start:]
        deg = c.shape[1] - 1
        monic = c[:, 1:] / c[:, :1]
        comp = np.zeros((rows.size, deg, deg))
        comp[:, 0, :] = -monic
        if deg > 1:
            ii = np.arange(deg - 1)
            comp[:, ii + 1, ii] = 1.0
        ev = np.linalg.eigvals(comp)
        out_idx.append(np.repeat(rows, deg))
        out_root.append(ev.ravel())
    if not out_idx:
        return np.zeros(0, dtype=int), np.zeros(0, dtype=complex)
    return np.concatenate(out_idx), np.concatenate(out_root)


def trig2_roots(k, tol: float = ANGLE_TOLERANCE) -> tuple[np.ndarray, np.ndarray]:
    """Roots of many trig2 forms: ``(index, theta)``, ``theta`` in ``[0, 2π)``, sorted per index.

    Double roots (tangencies) are found and reported once. Identically zero
    forms report no roots.
    """
    k = np.asarray(k, dtype=float).reshape(-1, 5)
    scale = np.abs(k).sum(axis=1)
    live = scale > 0
    kk = np.where(live[:, None], k / np.where(live, scale, 1.0)[:, None], 0.0)
    coeffs = _quartic(kk)
    idx_pi = np.flatnonzero(live & (np.abs(coeffs[:, 0]) <= _LEADING_ZERO * np.abs(coeffs).max(axis=1)))
    coeffs[idx_pi, 0] = 0.0
    coeffs[~live] = 0.0
    ridx, roots = _poly_roots_batch(coeffs)
    near_real = np.abs(roots.imag) <= 1e-4 * (1.0 + np.abs(roots))
    ridx, roots = ridx[near_real], roots[near_real]
    th = 2.0 * np.arctan(roots.real)
    idx = np.concatenate([ridx, idx_pi])
    th = np.concatenate([th, np.full(idx_pi.size, math.pi)])
    kq = kk[idx]
    th = _polish_trig2(kq, th)
    res = np.abs(trig2_eval(kq, th))
    good = res <= ROOT_RESIDUAL
    idx, th = _merge_indexed(idx[good], th[good], tol)
    return _merge_double(kk, idx, th, tol)


#: two roots of one form closer than this are tested for being one double root
_DOUBLE_GAP = 1e-5


def _merge_double(kk, idx, th, tol):
    """A double root comes out of the quartic as two roots about sqrt(eps) apart: make it one.

    Two close roots are one double root when the form's extremum between them
    vanishes (to the root residual); otherwise they stay two distinct roots.
    """
    if idx.size < 2:
        return idx, th
    close = np.flatnonzero((idx[1:] == idx[:-1]) & (np.diff(th) < _DOUBLE_GAP))
    if close.size == 0:
        return idx, th
    k = kk[idx[close]]
    dk = trig2_deriv(k)
    t = 0.5 * (th[close] + th[close + 1])
    for _ in range(8):
        v = trig2_eval(dk, t)
        dv = _trig2_d2(k, t)
        safe = np.abs(dv) > 1e-12
        t = t - np.clip(np.where(safe, v / np.where(safe, dv, 1.0), 0.0), -_DOUBLE_GAP, _DOUBLE_GAP)
    double = np.abs(trig2_eval(k, t)) <= ROOT_RESIDUAL
    if not double.any():
        return idx, th
    th = th.copy()
    drop = np.zeros(idx.size, dtype=bool)
    th[close[double]] = t[double]
    drop[close[double] + 1] = True
    return _merge_indexed(idx[~drop], th[~drop], tol)


def _polish_trig2(k, th, iterations: int = 6):
    dk = trig2_deriv(k)
    th0 = th.copy()
    th = np.array(th, dtype=float)
    act = np.arange(th.size)
    t, ka, dka = th.copy(), k, dk
    for _ in range(iterations):
        c, s = np.cos(t), np.sin(t)
        v = _trig2_at(ka, c, s)
        dv = _trig2_at(dka, c, s)
        safe = np.abs(dv) > 1e-7
        step = np.where(safe, v / np.where(safe, dv, 1.0), 0.0)
        new = t - np.clip(step, -1e-2, 1e-2)
        th[act] = new
        # an angle Newton leaves where it is stays there: only the others go on (the same result)
        moved = new != t
        if not moved.any():
            break
        if not moved.all():
            act, ka, dka = act[moved], ka[moved], dka[moved]
            new = new[moved]
        t = new
    bad = np.abs(trig2_eval(k, th)) > ROOT_RESIDUAL
    if bad.any():
        # a near-double root: Newton converges slowly on T, so polish the extremum (T' = 0) instead
        t2 = th0[bad]
        kb, dkb = k[bad], dk[bad]
        for _ in range(iterations + 2):
            v = trig2_eval(dkb, t2)
            dv = _trig2_d2(kb, t2)
            safe = np.abs(dv) > 1e-12
            step = np.where(safe, v / np.where(safe, dv, 1.0), 0.0)
            t2 = t2 - np.clip(step, -1e-2, 1e-2)
        better = np.abs(trig2_eval(kb, t2)) < np.abs(trig2_eval(kb, th[bad]))
        th[bad] = np.where(better, t2, th[bad])
    return th
