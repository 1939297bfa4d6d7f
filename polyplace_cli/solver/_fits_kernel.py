"""The compiled loop of fits.py (imported by the kernels' thread): the clusters of cells."""

from __future__ import annotations

import numba
import numpy as np


@numba.njit(cache=True, nogil=True)
def _root(parent, i):
    while parent[i] != i:
        parent[i] = parent[parent[i]]  # halving: the paths stay short
        i = parent[i]
    return i


@numba.njit(cache=True, nogil=True)
def cluster_labels(a, b, n):
    """Per cell of ``n``, the least cell of its cluster, the cells ``a[k]`` and ``b[k]`` joined:
    what fits._clusters' propagation of the least label comes to (a union-find whose root is
    always its set's least member)."""
    parent = np.arange(n)
    for k in range(len(a)):
        ra, rb = _root(parent, a[k]), _root(parent, b[k])
        if ra < rb:
            parent[rb] = ra
        elif rb < ra:
            parent[ra] = rb
    out = np.empty(n, np.int64)
    for i in range(n):
        out[i] = _root(parent, i)
    return out
