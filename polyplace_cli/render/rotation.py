"""A shaded picture of the rotational free space in (x, y, θ), like Figure 10 of the paper.

The feasible faces are triangulated (``io.mesh.triangulate``) and drawn as a
lit surface with θ vertical; the sheet's outline is drawn in the plane of the
lowest angle for orientation. matplotlib is an optional dependency (the
``plot`` extra): it is imported only here, when a picture is asked for.
"""

from __future__ import annotations

import io as _io
from pathlib import Path

import numpy as np

from ..errors import InputError
from ..io.atomic import write_atomic
from ..io.mesh import triangulate

__all__ = ["write_png", "png_bytes"]


def _pyplot():
    try:
        import matplotlib

        matplotlib.use("Agg", force=False)
        import matplotlib.pyplot as plt
        from matplotlib.colors import LightSource
        from mpl_toolkits.mplot3d.art3d import Poly3DCollection
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise InputError("a .png of the rotational free space needs matplotlib: pip install 'polyplace[plot]'") from exc
    return plt, LightSource, Poly3DCollection


def png_bytes(rfs, *, theta_scale: float | None = None, size: tuple[float, float] = (8.0, 6.0), dpi: int = 150,
              elev: float = 25.0, azim: float = -60.0, title: str | None = None) -> bytes:
    """The picture as PNG bytes."""
    plt, LightSource, Poly3DCollection = _pyplot()
    V, T, scale = triangulate(rfs, theta_scale)
    fig = plt.figure(figsize=size, dpi=dpi)
    try:
        ax = fig.add_subplot(projection="3d")
        if len(T):
            tri = V[T]  # (t, 3, 3)
            normals = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
            norm = np.linalg.norm(normals, axis=1, keepdims=True)
            normals = np.divide(normals, norm, out=np.zeros_like(normals), where=norm > 0)
            ls = LightSource(azdeg=315, altdeg=45)
            light = np.array(ls.direction)
            shade = 0.35 + 0.65 * np.abs(normals @ light)
            base = np.array([0.20, 0.62, 0.48])
            colours = np.clip(base[None, :] * shade[:, None] + 0.1 * (1 - shade[:, None]), 0, 1)
            coll = Poly3DCollection(tri, facecolors=colours, edgecolors="none", linewidths=0)
            ax.add_collection3d(coll)
            lo, hi = V.min(axis=0), V.max(axis=0)
        else:
            lo, hi = np.zeros(3), np.ones(3)
        container = rfs.obstacles.container
        if container is not None:
            z0 = rfs.angle_range[0] * scale
            for ring in container.rings:
                r = np.vstack([ring, ring[:1]])
                ax.plot(r[:, 0], r[:, 1], np.full(len(r), z0), color="#1f2937", linewidth=0.8)
            b = container.bounds
            lo = np.minimum(lo, [b[0], b[1], z0])
            hi = np.maximum(hi, [b[2], b[3], z0])
        ax.set_xlim(lo[0], hi[0])
        ax.set_ylim(lo[1], hi[1])
        ax.set_zlim(lo[2], max(hi[2], lo[2] + 1e-9))
        span = np.maximum(hi - lo, 1e-9)
        ax.set_box_aspect(tuple(span / span.max()))
        ax.set_xlabel("x")
        ax.set_ylabel("y")
        ax.set_zlabel(f"θ × {scale:.4g} (rad)")
        ax.view_init(elev=elev, azim=azim)
        ax.set_title(title or f"free space under rotation: {len(rfs.feasible_faces)} faces, "
                              f"{len(rfs.vertices)} triple contacts", fontsize=9)
        buf = _io.BytesIO()
        fig.savefig(buf, format="png")
        return buf.getvalue()
    finally:
        plt.close(fig)


def write_png(path: str | Path, rfs, **options) -> Path:
    """Write the picture to ``path`` whole or not at all; options as for :func:`png_bytes`."""
    return write_atomic(path, png_bytes(rfs, **options))
