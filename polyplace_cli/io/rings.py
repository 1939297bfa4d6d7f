"""Curves and rings: the pieces of one entity, flattened into a closed contour.

A *curve* is the pieces of one original entity (a LINE, a closed
LWPOLYLINE, an SVG subpath …), open or closed; a *ring* is a closed contour,
from a closed curve or a face of the chains (``chains``). Flattening keeps,
beside the polyline, each curved piece's band (``pieces.Piece.band``) and the
exact integral ∮x dy - y dx, from which a ring's true area comes.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from shapely.geometry import Polygon

from .pieces import Piece

__all__ = ["Curve", "Ring", "Flat", "flatten", "ring_polygon", "shoelace2", "fmt"]


@dataclass
class Curve:
    """The pieces of one original entity, with what names it in messages."""

    pieces: list[Piece]
    closed: bool
    #: indices of the curve's entities in the file's spec list
    specs: tuple[int, ...]
    label: str
    #: a layer (DXF) or stroke colour (SVG): frames are told apart by it
    group: str = ""
    #: a HATCH boundary: used only where no outline covers it
    fallback: bool = False


@dataclass
class Ring:
    poly: Polygon
    labels: list[str]
    specs: set[int]
    #: regions that hold the curved pieces between their vertices (see pieces.Piece.band)
    curved: list
    group: str
    fallback: bool = False
    depth: int = 0
    parent: int | None = None
    order: int = 0
    #: the ring's true area from the exact piece integrals, when known
    exact: float | None = None


def fmt(p) -> str:
    return f"({p[0]:.6g}, {p[1]:.6g})"


@dataclass
class Flat:
    """A curve flattened: its polyline, the bands of its curved pieces, exact area terms."""

    pts: np.ndarray
    bands: list
    #: ∫ x dy - y dx along the whole curve, in the direction of ``pts`` (exact)
    integral: float
    #: (polyline, exact integral) of each curved piece, both in the direction of ``pts``
    arcs: list


def shoelace2(q: np.ndarray) -> float:
    return float(np.sum(q[:-1, 0] * q[1:, 1] - q[1:, 0] * q[:-1, 1]))


def flatten(curve: Curve, tol: float, bands: bool = True) -> Flat:
    """The curve's polyline, each piece turned to continue from the last."""
    pts, out_bands, arcs = [], [], []
    total = 0.0
    signs = []
    for i, piece in enumerate(curve.pieces):
        q = piece.flatten(tol)
        sign = 1.0
        if i == 1 and len(curve.pieces) > 1:
            first = pts[0]
            ends = (first[0], first[-1])
            if min(np.hypot(*(q[0] - e)) for e in ends) > min(np.hypot(*(q[-1] - e)) for e in ends):
                q, sign = q[::-1], -1.0
            if np.hypot(*(first[-1] - q[0])) > np.hypot(*(first[0] - q[0])):
                pts[0] = first[::-1]
                signs[0] = -signs[0]
                total = -total
                if arcs and arcs[0][2] == 0:
                    arcs[0] = (arcs[0][0][::-1], -arcs[0][1], 0)
        elif i > 1 and np.hypot(*(pts[-1][-1] - q[0])) > np.hypot(*(pts[-1][-1] - q[-1])):
            q, sign = q[::-1], -1.0
        integral = sign * piece.integral()
        total += integral
        signs.append(sign)
        if piece.curved:
            if bands:
                out_bands.append(piece.band(q, tol))
            arcs.append((q, integral, i))
        pts.append(q if i == 0 else q[1:])
    return Flat(np.vstack(pts), out_bands, total, arcs)


def ring_polygon(pts: np.ndarray) -> Polygon:
    if len(pts) > 1 and np.allclose(pts[0], pts[-1], rtol=0, atol=0):
        pts = pts[:-1]
    return Polygon(pts) if len(pts) >= 3 else Polygon()
