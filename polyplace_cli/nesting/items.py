"""Part types, their orientations, and the orders the constructive pass takes.

A *part type* is one ``Part`` of the input; an *item* is one copy of it. An
*orientation* is ``(angle, mirrored)``: the placed part is
``R(angle) M p + u`` with ``M`` the mirror ``x -> -x`` when ``mirrored``
(model.Placement). What does not change between placements is computed once
per type and orientation here: the oriented shape (mirror, then rotation),
its bounding box (the far edge of a placement at ``u`` is
``u.x + xmax``), and its spacing-grown outline.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..geometry import Shape, placement_matrix
from ..model import NestOptions, Order, Part, RotationKind, Rotations
from .offsets import grow

__all__ = ["Orientation", "PartType", "Item", "build_types", "initial_order"]


@dataclass(frozen=True)
class Orientation:
    angle: float  # radians
    mirrored: bool = False


def mirrored_shape(shape: Shape) -> Shape:
    """``M shape`` (x -> -x), the shape a mirrored placement rotates."""
    return shape.mapped(placement_matrix(0.0, 0.0, 0.0, True))


@dataclass(eq=False)
class PartType:
    """One part of the input with everything cached per orientation."""

    index: int
    part: Part
    rotations: Rotations
    mirror: bool
    spacing: float
    orientations: list[Orientation] = field(default_factory=list)
    _oriented: dict = field(default_factory=dict, repr=False)
    _grown: dict = field(default_factory=dict, repr=False)
    _mirrored: Shape | None = field(default=None, repr=False)

    def __post_init__(self) -> None:
        mirrors = (False, True) if self.mirror else (False,)
        self.orientations = [Orientation(a, m) for m in mirrors for a in self.rotations.angles]

    @property
    def continuous(self) -> bool:
        return self.rotations.kind is RotationKind.CONTINUOUS

    @property
    def area(self) -> float:
        return self.part.area

    def base(self, mirrored: bool) -> Shape:
        """The shape handed to the solver: ``M shape`` when mirrored (the solver rotates)."""
        if not mirrored:
            return self.part.shape
        if self._mirrored is None:
            self._mirrored = mirrored_shape(self.part.shape)
        return self._mirrored

    def oriented(self, o: Orientation) -> Shape:
        """``R(angle) M shape``: the part as placed with its reference point at the origin."""
        s = self._oriented.get(o)
        if s is None:
            s = self.part.shape.mapped(placement_matrix(o.angle, 0.0, 0.0, o.mirrored))
            if len(self._oriented) < 4096:
                self._oriented[o] = s
        return s

    def xmax(self, o: Orientation) -> float:
        """Far edge offset: a placement at ``u`` reaches ``u.x + xmax``."""
        return self.oriented(o).bounds[2]

    def grown(self, o: Orientation) -> Shape:
        """The oriented shape grown by the spacing (what later parts must keep clear of)."""
        s = self._grown.get(o)
        if s is None:
            s = grow(self.oriented(o), self.spacing)
            if len(self._grown) < 4096:
                self._grown[o] = s
        return s

    def width_bound(self) -> float:
        """An upper bound of the placed width over every allowed orientation."""
        if self.continuous:
            pts = np.vstack(self.part.shape.rings)
            c = (pts.min(axis=0) + pts.max(axis=0)) / 2
            return 2.0 * float(np.sqrt(((pts - c) ** 2).sum(axis=1)).max())
        return max(self.oriented(o).bounds[2] - self.oriented(o).bounds[0] for o in self.orientations)

    def longest_side(self) -> float:
        b = self.part.shape.bounds
        return max(b[2] - b[0], b[3] - b[1])


@dataclass(frozen=True, order=True)
class Item:
    """One copy of a part type (``copy`` from 1)."""

    type: int
    copy: int


def build_types(parts: list[Part], options: NestOptions) -> list[PartType]:
    out = []
    for i, p in enumerate(parts):
        rot = p.rotations if p.rotations is not None else options.rotations
        mir = p.mirror if p.mirror is not None else options.mirror
        out.append(PartType(i, p, rot, bool(mir), float(options.spacing)))
    return out


def initial_order(types: list[PartType], order: Order) -> list[Item]:
    """Every item, in the order of the constructive pass (ties keep the input order)."""
    items = [Item(t.index, c) for t in types for c in range(1, t.part.quantity + 1)]
    if order is Order.AREA:
        items.sort(key=lambda it: (-types[it.type].area, it.type, it.copy))
    elif order is Order.LENGTH:
        items.sort(key=lambda it: (-types[it.type].longest_side(), -types[it.type].area, it.type, it.copy))
    return items


def angle_key(a: float) -> float:
    """Angles compared modulo 2π, for caches keyed by angle."""
    return round(math.fmod(a, 2 * math.pi), 12)
