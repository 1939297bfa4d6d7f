"""Triangle meshes of the rotational free space in (x, y, θ): OBJ and PLY (ASCII).

Each feasible face of the boundary of the free space is a ruled surface: for
every θ of its angle range, the segment between its two bounding curves. It is
sampled at angles no more than ``MAX_STEP`` apart and written as a strip of
triangles. The third coordinate is ``z = θ · theta_scale`` (θ in radians);
by default the scale makes a full turn as tall as the free space is wide, and
the scale used is written in the file's header comment. Faces of zero angular
width (exact fits at one angle only) have no area and are left out.

The writers see only the result type (``faces`` with ``segment(θ)``), never
the solver, and write files whole or not at all.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from .atomic import write_atomic

__all__ = ["triangulate", "write_obj", "write_ply", "default_theta_scale", "MAX_STEP"]

#: the largest angle step between two samples of a face, radians (1°)
MAX_STEP = math.radians(1.0)


def default_theta_scale(rfs) -> float:
    """A full turn as tall as the free space's extent in x and y (1 if it has none)."""
    pts = []
    for f in rfs.feasible_faces:
        th = 0.5 * (f.theta_lo + f.theta_hi)
        pts.extend(f.segment(th))
    if not pts:
        return 1.0
    pts = np.asarray(pts)
    extent = float(np.max(pts.max(axis=0) - pts.min(axis=0)))
    return extent / (2 * math.pi) if extent > 0 else 1.0


def triangulate(rfs, theta_scale: float | None = None) -> tuple[np.ndarray, np.ndarray, float]:
    """``(vertices (n, 3), triangles (t, 3) of 0-based indices, theta_scale)`` of the feasible faces."""
    scale = default_theta_scale(rfs) if theta_scale is None else float(theta_scale)
    verts, tris = [], []
    base = 0
    for f in rfs.feasible_faces:
        width = f.theta_hi - f.theta_lo
        if width <= 0:
            continue
        n = max(2, int(math.ceil(width / MAX_STEP)) + 1)
        thetas = np.linspace(f.theta_lo, f.theta_hi, n)
        seg = np.array([np.concatenate(f.segment(t)) for t in thetas])  # (n, 4): low end, up end
        z = thetas * scale
        lo = np.column_stack([seg[:, 0], seg[:, 1], z])
        up = np.column_stack([seg[:, 2], seg[:, 3], z])
        verts.append(np.concatenate([lo, up]))
        i = np.arange(n - 1)
        a, b = base + i, base + i + 1  # low curve
        c, d = base + n + i, base + n + i + 1  # up curve
        tris.append(np.column_stack([a, b, d]))
        tris.append(np.column_stack([a, d, c]))
        base += 2 * n
    if not verts:
        return np.zeros((0, 3)), np.zeros((0, 3), dtype=int), scale
    return np.concatenate(verts), np.concatenate(tris).astype(int), scale


def _header_lines(rfs, scale: float) -> list[str]:
    lo, hi = rfs.angle_range
    return [
        "polyplace rotational free space: feasible faces as triangles",
        f"z = theta_rad * {scale!r}  (theta scale; theta from {math.degrees(lo):g} to {math.degrees(hi):g} deg)",
        f"faces {len(rfs.feasible_faces)}, free triple contacts {len(rfs.vertices)}",
    ]


def write_obj(path: str | Path, rfs, theta_scale: float | None = None) -> Path:
    """The feasible faces as a Wavefront OBJ triangle mesh; returns the path written."""
    V, T, scale = triangulate(rfs, theta_scale)
    out = [f"# {line}" for line in _header_lines(rfs, scale)]
    out.extend(f"v {x:.12g} {y:.12g} {z:.12g}" for x, y, z in V)
    out.extend(f"f {a + 1} {b + 1} {c + 1}" for a, b, c in T)
    return write_atomic(path, "\n".join(out) + "\n")


def write_ply(path: str | Path, rfs, theta_scale: float | None = None) -> Path:
    """The feasible faces as an ASCII PLY triangle mesh; returns the path written."""
    V, T, scale = triangulate(rfs, theta_scale)
    out = ["ply", "format ascii 1.0"]
    out.extend(f"comment {line}" for line in _header_lines(rfs, scale))
    out += [f"element vertex {len(V)}", "property double x", "property double y", "property double z",
            f"element face {len(T)}", "property list uchar int vertex_indices", "end_header"]
    out.extend(f"{x:.12g} {y:.12g} {z:.12g}" for x, y, z in V)
    out.extend(f"3 {a} {b} {c}" for a, b, c in T)
    return write_atomic(path, "\n".join(out) + "\n")
