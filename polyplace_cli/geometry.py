"""Geometric primitives shared by every layer: the one Tolerance, Shape, transforms.

Conventions (used everywhere in polyplace):

- A *ring* is an ``(k, 2)`` float64 numpy array of vertices with no repeated
  closing vertex. Outer rings are counter-clockwise, holes clockwise (Shape
  normalizes this on construction).
- Angles are radians inside the library; names ending in ``_deg`` are degrees,
  only at the boundary (files, CLI).
- A placement maps a point ``p`` of a shape to ``R(theta) @ p + u``; mirroring,
  when asked for, is ``x -> -x`` applied before the rotation.

The tolerance policy (ALGORITHM.md §7): positions closer than
``Tolerance.position`` are equal; overlaps thinner than it count as touching.
The solver, the nesting and ``polyplace check`` all use the same rule, built
from the same instance scale.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field
from typing import Iterable, Sequence

import numpy as np

__all__ = [
    "Tolerance",
    "Shape",
    "Matrix",
    "signed_area",
    "as_ring",
    "rotation_matrix",
    "placement_matrix",
    "apply_matrix",
    "compose",
    "invert",
]

#: relative size of the position tolerance against the instance's diameter
POSITION_RELATIVE = 1e-9
#: angle tolerance, radians
ANGLE_TOLERANCE = 1e-12


@dataclass(frozen=True)
class Tolerance:
    """The one tolerance of an instance.

    ``position`` is an absolute length in the instance's units (about 1e-9 of
    its diameter); ``angle`` is in radians. Build it with ``for_extent`` from
    the bounding box of everything in play (sheet, parts, placed parts) so the
    solver, the nesting and the checker agree.
    """

    position: float = 1e-9
    angle: float = ANGLE_TOLERANCE

    @classmethod
    def for_extent(cls, diameter: float) -> "Tolerance":
        diameter = float(diameter)
        if not math.isfinite(diameter) or diameter <= 0:
            diameter = 1.0
        return cls(position=POSITION_RELATIVE * diameter)

    @classmethod
    def for_bounds(cls, *bounds: Sequence[float]) -> "Tolerance":
        """Tolerance for the union of several ``(xmin, ymin, xmax, ymax)`` boxes."""
        xs = [b[0] for b in bounds] + [b[2] for b in bounds]
        ys = [b[1] for b in bounds] + [b[3] for b in bounds]
        return cls.for_extent(math.hypot(max(xs) - min(xs), max(ys) - min(ys)))

    def area(self, scale: float) -> float:
        """Area below which an overlap of shapes of size ``scale`` is touching."""
        return self.position * max(scale, self.position)


def roll_rows(a: np.ndarray, k: int) -> np.ndarray:
    """``np.roll(a, k, axis=0)`` for ``|k| <= len(a)``, in one concatenation (np.roll's own
    bookkeeping cost more than the copy on a placed part's rings: 1.5 % of shirts' pass)."""
    return np.concatenate((a[-k:], a[:-k])) if k else a.copy()


def signed_area(ring: np.ndarray) -> float:
    """Shoelace area, positive for counter-clockwise rings."""
    x = ring[:, 0]
    y = ring[:, 1]
    # the same products and sum as with np.roll, 3 us instead of 12 on a 12-gon
    return 0.5 * float(np.dot(x, roll_rows(y, -1)) - np.dot(roll_rows(x, -1), y))


def as_ring(points: Iterable[Sequence[float]]) -> np.ndarray:
    """An ``(k, 2)`` float array without a repeated closing vertex."""
    ring = np.asarray(list(points) if not isinstance(points, np.ndarray) else points, dtype=float)
    if ring.ndim != 2 or ring.shape[1] != 2:
        raise ValueError(f"a ring needs (k, 2) coordinates, got shape {ring.shape}")
    if len(ring) > 1 and np.array_equal(ring[0], ring[-1]):
        ring = ring[:-1]
    return np.ascontiguousarray(ring)


def _oriented(ring: np.ndarray, ccw: bool) -> np.ndarray:
    a = signed_area(ring)
    if (a > 0) != ccw and a != 0:
        ring = ring[::-1]
    return np.ascontiguousarray(ring)


@dataclass(frozen=True, eq=False)
class Shape:
    """A polygon with holes: ``outer`` counter-clockwise, ``holes`` clockwise."""

    outer: np.ndarray
    holes: tuple[np.ndarray, ...] = field(default_factory=tuple)

    def __post_init__(self) -> None:
        object.__setattr__(self, "outer", _oriented(as_ring(self.outer), True))
        object.__setattr__(self, "holes", tuple(_oriented(as_ring(h), False) for h in self.holes))

    # -- construction -------------------------------------------------------
    @classmethod
    def rectangle(cls, x0: float, y0: float, x1: float, y1: float) -> "Shape":
        return cls(np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]], dtype=float))

    @classmethod
    def from_shapely(cls, poly) -> "Shape":
        """From a shapely Polygon (not MultiPolygon)."""
        return cls(
            np.asarray(poly.exterior.coords, dtype=float),
            tuple(np.asarray(r.coords, dtype=float) for r in poly.interiors),
        )

    # -- queries -------------------------------------------------------------
    @property
    def rings(self) -> tuple[np.ndarray, ...]:
        return (self.outer, *self.holes)

    @functools.cached_property
    def area(self) -> float:
        # cached like bounds: progress reports and the search's scores sum it over every placed part
        return signed_area(self.outer) + sum(signed_area(h) for h in self.holes)

    @functools.cached_property
    def bounds(self) -> tuple[float, float, float, float]:
        # cached: a shape's rings are not changed after it is made, and the nesting asks this of
        # every placed part at every placement
        lo = self.outer.min(axis=0)
        hi = self.outer.max(axis=0)
        return (float(lo[0]), float(lo[1]), float(hi[0]), float(hi[1]))

    @property
    def vertex_count(self) -> int:
        return sum(len(r) for r in self.rings)

    @property
    def radius(self) -> float:
        """Largest distance of a vertex from the shape's own origin (r_I of §6)."""
        return float(np.sqrt((self.outer**2).sum(axis=1)).max())

    def to_shapely(self):
        """The shapely Polygon, made once (geometries are immutable; a placed part is asked for
        it at every placement near it)."""
        g = self.__dict__.get("_shapely")
        if g is None:
            import shapely

            g = shapely.Polygon(self.outer, [h for h in self.holes])
            object.__setattr__(self, "_shapely", g)
        return g

    def __getstate__(self) -> dict:
        state = dict(self.__dict__)
        state.pop("_shapely", None)  # made again where it is needed, not sent to workers
        state.pop("_moved_from", None)  # for this process's caches only
        return state

    # -- transforms ----------------------------------------------------------
    @staticmethod
    def _oriented_already(outer: np.ndarray, holes: tuple) -> "Shape":
        """A shape of rings known to be oriented (outer counter-clockwise, holes clockwise) and
        contiguous, made without ``__post_init__``'s signed area per ring."""
        out = object.__new__(Shape)
        object.__setattr__(out, "outer", outer)
        object.__setattr__(out, "holes", holes)
        return out

    def transformed(self, matrix: "Matrix") -> "Shape":
        """The shape mapped by an affine 2x3 matrix (orientation re-normalized)."""
        return Shape(apply_matrix(matrix, self.outer), tuple(apply_matrix(matrix, h) for h in self.holes))

    def mapped(self, matrix: "Matrix") -> "Shape":
        """``transformed`` for the nesting's own shapes, each ring's orientation following the
        matrix's determinant instead of being measured again: kept when it is positive (a
        rotation), reversed when negative (a mirror). The same rings as ``transformed`` gives
        wherever a ring's area is not lost in rounding; made once per part and orientation, the
        signed areas were 5 % of fu's constructive pass."""
        (a, b, _), (c, d, _) = matrix
        det = a * d - b * c
        if det == 0:
            return self.transformed(matrix)
        rings = [apply_matrix(matrix, r) for r in self.rings]
        if det < 0:
            rings = [np.ascontiguousarray(r[::-1]) for r in rings]
        return Shape._oriented_already(rings[0], tuple(rings[1:]))

    def placed(self, angle: float, x: float = 0.0, y: float = 0.0, mirrored: bool = False) -> "Shape":
        return self.transformed(placement_matrix(angle, x, y, mirrored))

    def translated(self, x: float, y: float) -> "Shape":
        d = np.array([x, y], dtype=float)
        # made without __post_init__: a translate keeps each ring's orientation, so re-orienting
        # it (a signed area per ring) only cost time, 5 % of shapes0's constructive pass, which
        # makes a shape per candidate and per placed part
        out = Shape._oriented_already(self.outer + d, tuple(h + d for h in self.holes))
        known = self.__dict__
        if "bounds" in known:
            # bit for bit what the moved vertices give: adding d rounds monotonically, so the least
            # coordinate moved is the least of the moved coordinates
            b = known["bounds"]
            out.__dict__["bounds"] = (b[0] + d[0].item(), b[1] + d[1].item(), b[2] + d[0].item(), b[3] + d[1].item())
        if "area" in known:
            # a translate's area is its original's (measured on the moved vertices it differs only
            # by rounding): the nesting sums it over every placed part, a shoelace per placement
            out.__dict__["area"] = known["area"]
        if "_moved_from" not in self.__dict__:
            # its vertices are exactly self's + d: caches of self's geometry serve it, moved
            object.__setattr__(out, "_moved_from", (self, d))
        return out

    def moved_from(self) -> "tuple[Shape, np.ndarray] | None":
        """``(base, d)`` when this shape was made as ``base.translated(*d)`` (its vertices are
        ``base``'s plus ``d``, bit for bit), else None."""
        return self.__dict__.get("_moved_from")

    def without_holes(self) -> "Shape":
        return Shape(self.outer)


#: an affine map as a 2x3 nested tuple ((a, b, tx), (c, d, ty))
Matrix = tuple[tuple[float, float, float], tuple[float, float, float]]


def rotation_matrix(angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, -s], [s, c]])


def placement_matrix(angle: float, x: float, y: float, mirrored: bool = False, scale: float = 1.0) -> Matrix:
    """Mirror (x -> -x) first when ``mirrored``, then scale, rotate by ``angle``, translate."""
    c, s = math.cos(angle), math.sin(angle)
    m = -1.0 if mirrored else 1.0
    return ((c * m * scale, -s * scale, float(x)), (s * m * scale, c * scale, float(y)))


def apply_matrix(matrix: Matrix, points: np.ndarray) -> np.ndarray:
    (a, b, tx), (c, d, ty) = matrix
    p = np.asarray(points, dtype=float)
    return np.column_stack((a * p[:, 0] + b * p[:, 1] + tx, c * p[:, 0] + d * p[:, 1] + ty))


def compose(outer: Matrix, inner: Matrix) -> Matrix:
    """The matrix of ``outer(inner(p))``."""
    A = np.array([list(outer[0]), list(outer[1]), [0.0, 0.0, 1.0]])
    B = np.array([list(inner[0]), list(inner[1]), [0.0, 0.0, 1.0]])
    C = A @ B
    return (tuple(float(v) for v in C[0]), tuple(float(v) for v in C[1]))  # type: ignore[return-value]


def invert(matrix: Matrix) -> Matrix:
    A = np.array([list(matrix[0]), list(matrix[1]), [0.0, 0.0, 1.0]])
    C = np.linalg.inv(A)
    return (tuple(float(v) for v in C[0]), tuple(float(v) for v in C[1]))  # type: ignore[return-value]
