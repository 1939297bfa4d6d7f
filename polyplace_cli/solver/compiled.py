"""The solver's compiled kernels (numba): used once ready, imported and compiled in a thread.

Ten loops of the solver are compiled: the first stage of the feasibility test
and the distances of points to its forbidden pieces (meets.py; the rotating
solver's disc cuts, fits.py, measure them by the hundred thousand), the
contacts of a part with obstacle edges (contacts.py), the forbidden
parallelograms of edge pairs, the free intervals of contacts and the pairs of
boxes they are made of (intervals.py), and under rotation a contact's
constraints evaluated at many angles and the gaps they leave
(rotation_eval.py), the order in which trig.py merges roots, and the clusters
of cells of fits.py's 'fits nowhere'. Each has its
numpy or shapely version beside it, which answers until the kernels are
ready and stays the reference the tests hold them to.

numba's import alone is 0.2 s, and loading the kernels from its cache another
0.2 s; compiling them on a fresh install takes seconds, most of them holding
the interpreter's lock, which slows the run beside it (the README's sample
nest took 6.5 s instead of 2.6 s when it started them). A nest of a few parts
would pay more than it saves, and a batch of small jobs would pay it in every
worker. So the kernels are started only once the slow way has cost
``WARM_AFTER`` seconds (as its callers estimate them from what they were
asked: the sample nest costs 0.27 s of it, a 30 s search passes it in its
first seconds), and in a thread (warming.py), so that a fresh install's
compilation never runs inside a timed call. Before they are marked ready
they are run on small cases and compared with the reference; a kernel that
disagrees is never used.
"""

from __future__ import annotations

import threading

import numpy as np

from .. import warming

__all__ = ["ready", "warm", "kernels", "floats", "ints", "same_bits", "WARM_AFTER"]

#: seconds of work done the slow way before the kernels are started
WARM_AFTER = 1.0

_READY = threading.Event()
_STARTED = threading.Lock()
_done = 0.0  # estimated seconds of work done the slow way so far


class _Kernels:
    def __init__(self):
        from . import _contacts_kernel, _fits_kernel, _intervals_kernel, _meets_kernel, _sweep_kernel

        self.meets_any = _meets_kernel.meets_any
        self.distances = _meets_kernel.distances
        self.cluster_labels = _fits_kernel.cluster_labels
        self.contact_segments = _contacts_kernel.contact_segments
        self.free_intervals = _intervals_kernel.free_intervals
        self.box_pairs = _intervals_kernel.box_pairs
        self.order_by_index_then = _intervals_kernel.order_by_index_then
        self.parallelograms = _intervals_kernel.parallelograms
        self.sweep_evaluate = _sweep_kernel.evaluate
        self.sweep_gaps = _sweep_kernel.gaps


_KERNELS: _Kernels | None = None


def ready(seconds: float = 0.0) -> bool:
    """Are the kernels ready? When not, the caller is about to spend about ``seconds`` the slow
    way; once those reach ``WARM_AFTER`` the kernels are started in a thread."""
    global _done
    if _READY.is_set():
        return True
    _done += seconds
    if _done >= WARM_AFTER and _STARTED.acquire(blocking=False):  # held for good: one thread ever
        warming.start(warm)
    return False


def floats(a) -> np.ndarray:
    """``a`` as a kernel takes it: contiguous doubles (no copy when it already is)."""
    return np.ascontiguousarray(a, dtype=float)


def ints(a) -> np.ndarray:
    """``a`` as a kernel takes it: contiguous 64-bit integers (no copy when it already is)."""
    return np.ascontiguousarray(a, dtype=np.int64)


def same_bits(*pairs) -> bool:
    """Are the arrays of each ``(x, y)`` pair the same bit for bit (dtype, shape, every byte: signed
    zeros and NaN included)? How a kernel is held to its reference."""
    for x, y in pairs:
        x, y = np.asarray(x), np.asarray(y)
        if x.dtype != y.dtype or x.shape != y.shape or x.tobytes() != y.tobytes():
            return False
    return True


def kernels() -> _Kernels:
    """The kernels, imported (and compiled) in this thread if they are not yet."""
    global _KERNELS
    if _KERNELS is None:
        _KERNELS = _Kernels()
    return _KERNELS


def warm() -> None:
    """Import and compile (or load) the kernels now, in this thread, check them against their
    references on small cases, and mark them ready if they agree."""
    from .contacts import self_test as contacts_ok
    from .fits import self_test as fits_ok
    from .intervals import self_test as intervals_ok
    from .meets import self_test as meets_ok
    from .rotation_eval import self_test as sweep_ok

    kernels()
    if meets_ok() and intervals_ok() and contacts_ok() and sweep_ok() and fits_ok():
        _READY.set()
