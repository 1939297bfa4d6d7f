"""A contact's constraints evaluated at many angles, and the free ξ-intervals they leave.

The θ-sweep (rotation_sweep.py) evaluates every pair of a contact at the middle
of each slab: for each (angle, pair) cell, whether the pair blocks some ξ and
between which bounds, and then, per angle, the gaps between the blocking
intervals. These two steps were a third of a rotating query (on a hide of 151
edges and a 12-vertex part: 3.1 s of 18 s in the evaluation alone, 39 million
cells), so they are compiled (_sweep_kernel.py) once the kernels are ready.
The numpy versions here answer until then and stay the reference the kernels
are held to, bit for bit (the self-test before they are used, and the tests).
"""

from __future__ import annotations

import numpy as np

from . import compiled

__all__ = ["evaluate", "gaps", "evaluate_numpy", "gaps_numpy", "self_test", "ZERO", "ONE"]

ZERO = -1  # the segment's start ξ = 0 as a bound
ONE = -2  # the segment's end ξ = 1

#: seconds per (angle, pair) cell of numpy's evaluation, and of its gaps (measured: 80 and 20 ns)
EVALUATE_COST = 8e-8
GAPS_COST = 2e-8


def evaluate(P2, Q2, Dc, tauc, cols, c, s, thr):
    """Per (angle, pair): ``(blocking, lam, mu, lkey, ukey)``, each ``(T, K)``, at the angles whose
    cosines and sines are ``c`` and ``s``. ``P2``, ``Q2``: (3, 4 K) cos, sin and constant
    coefficients of the four sides' α and β of each pair, pair after pair; ``Dc`` (3, K) those of
    D; ``tauc`` (K, 4) the sides' shrinking; ``cols`` the pairs' numbers (in the keys); ``thr``:
    below it |α| is zero."""
    if compiled.ready(EVALUATE_COST * len(c) * len(cols)):
        return compiled.kernels().sweep_evaluate(P2, Q2, Dc, tauc, cols, c, s, thr)
    return evaluate_numpy(P2, Q2, Dc, tauc, cols, c, s, thr)


def gaps(blocking, lam, mu, lkey, ukey):
    """The free ξ-intervals left by :func:`evaluate`'s blocking intervals, as flat arrays
    ``(row, low_key, up_key, low, up)``: row after row, each row's in ξ order."""
    if compiled.ready(GAPS_COST * blocking.size):
        return compiled.kernels().sweep_gaps(blocking, lam, mu, lkey, ukey)
    return gaps_numpy(blocking, lam, mu, lkey, ukey)


def evaluate_numpy(P2, Q2, Dc, tauc, cols, c, s, thr):
    T, K = len(c), len(cols)
    c, s = c[:, None], s[:, None]
    # c·x + s·y + z element by element, not as a matrix product: BLAS rounds a product differently
    # with the batch's size, and a value must never depend on what it was evaluated with
    Pv = (P2[0] * c + P2[1] * s + P2[2]).reshape(T, K, 4)  # (T, K, 4)
    Qv = (Q2[0] * c + Q2[1] * s + Q2[2]).reshape(T, K, 4)
    Dv = Dc[0] * c + Dc[1] * s + Dc[2]  # (T, K)
    sg = np.sign(Dv)
    a = sg[..., None] * Qv
    b = tauc[None] - sg[..., None] * Pv
    small = np.abs(a) <= thr
    impossible = (small & (b >= 0)).any(axis=2) | (sg == 0)
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = b / np.where(small, 1.0, a)
    low = np.where(~small & (a > 0), ratio, -np.inf)
    upp = np.where(~small & (a < 0), ratio, np.inf)
    qi = low.argmax(axis=2)
    qu = upp.argmin(axis=2)
    lmax = np.take_along_axis(low, qi[..., None], axis=2)[..., 0]
    umin = np.take_along_axis(upp, qu[..., None], axis=2)[..., 0]
    ar = cols[None, :]
    sbit = (sg > 0).astype(int)
    lkey = np.where(lmax > 0, ar * 8 + qi * 2 + sbit, ZERO)
    ukey = np.where(umin < 1, ar * 8 + qu * 2 + sbit, ONE)
    lam = np.maximum(lmax, 0.0)
    mu = np.minimum(umin, 1.0)
    blocking = ~impossible & (lam < mu)
    return blocking, lam, mu, lkey, ukey


def gaps_numpy(blocking, lam, mu, lkey, ukey):
    T = lam.shape[0]
    L = np.where(blocking, lam, np.inf)
    M = np.where(blocking, mu, -np.inf)
    order = np.argsort(L, axis=1, kind="stable")
    L = np.take_along_axis(L, order, axis=1)
    M = np.take_along_axis(M, order, axis=1)
    LK = np.take_along_axis(lkey, order, axis=1)
    UK = np.take_along_axis(ukey, order, axis=1)
    # a virtual interval (-1, 0) in front carries the segment's start ξ = 0
    L = np.concatenate([np.full((T, 1), -1.0), L], axis=1)
    M = np.concatenate([np.zeros((T, 1)), M], axis=1)
    UK = np.concatenate([np.full((T, 1), ZERO), UK], axis=1)
    LK = np.concatenate([np.full((T, 1), ZERO), LK], axis=1)
    cm = np.maximum.accumulate(M, axis=1)
    idx = np.broadcast_to(np.arange(M.shape[1]), M.shape)
    holder = np.maximum.accumulate(np.where(M >= cm, idx, 0), axis=1)
    hold_key = np.take_along_axis(UK, holder, axis=1)
    gap = np.isfinite(L[:, 1:]) & (L[:, 1:] > cm[:, :-1])
    rows, cols = np.nonzero(gap)
    last = np.flatnonzero(cm[:, -1] < 1.0)
    row = np.concatenate([rows, last])
    out = (row, np.concatenate([hold_key[rows, cols], hold_key[last, -1]]),
           np.concatenate([LK[rows, cols + 1], np.full(len(last), ONE)]),
           np.concatenate([cm[rows, cols], cm[last, -1]]), np.concatenate([L[rows, cols + 1], np.ones(len(last))]))
    o = np.argsort(row, kind="stable")  # row after row; in a row the gaps in ξ order, then the last
    return tuple(x[o] for x in out)


def self_test_cases(seed: int = 0, count: int = 40):
    """Random constraint sets for holding the kernels to numpy: coefficients on a coarse grid (ties,
    exact zeros and α within the smallness threshold), NaN and infinite angles among them."""
    rng = np.random.default_rng(seed)
    for i in range(count):
        K = int(rng.integers(0, 12))
        T = int(rng.integers(1, 9))
        grid = rng.integers(-3, 4, size=(3, 4 * K)).astype(float)
        P2 = grid * rng.choice([1.0, 0.5, 1e-15], size=grid.shape)
        Q2 = rng.integers(-3, 4, size=(3, 4 * K)) * rng.choice([1.0, 0.25, 1e-16], size=(3, 4 * K))
        Dc = rng.integers(-2, 3, size=(3, K)).astype(float)
        tauc = rng.choice([0.0, -0.0, 1e-9, 0.5], size=(K, 4))
        thetas = rng.choice([0.0, np.pi / 2, np.pi, 1.0, -2.5, 0.3], size=T)
        if i % 10 == 9:
            thetas[0] = np.nan
        c, s = np.cos(thetas), np.sin(thetas)
        yield (P2, Q2, Dc, tauc, np.arange(K, dtype=np.int64) * 3, c, s, 1e-14 * 3.0)


def self_test() -> bool:
    """Do the compiled evaluation and gaps give numpy's arrays, bit for bit, on the test cases?"""
    k = compiled.kernels()
    for case in self_test_cases():
        want = evaluate_numpy(*case)
        got = k.sweep_evaluate(*(compiled.floats(a) if a.dtype.kind == "f" else a for a in case[:7]), case[7])
        if not compiled.same_bits(*zip(got, want)):
            return False
        if not compiled.same_bits(*zip(k.sweep_gaps(*want), gaps_numpy(*want))):
            return False
    return True
