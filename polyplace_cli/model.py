"""The nesting model: parts, sheets, rotations, placements, layouts, options.

Frames and units (STYLE.md habit 4, "normalize inside, answer in the user's frame"):

- ``Part.shape`` is the part *as drawn in its source file*, scaled to the
  layout's units by ``Part.unit_scale`` and nothing else: no recentering. Its
  origin is the file's origin, the reference point of every placement.
- A ``Placement`` maps a point ``p`` of ``Part.shape`` to
  ``R(angle) @ M p + (x, y)`` (``M`` the mirror x -> -x when ``mirrored``);
  ``Placement.matrix`` folds ``unit_scale`` in, so it maps the part as drawn in
  its file, in the file's units, to sheet coordinates (INTERFACE.md).
- Angles are radians in the model; ``angle_deg`` only at the boundary.
"""

from __future__ import annotations

import enum
import math
import re
from dataclasses import dataclass, field, replace
from typing import Any

from .errors import InputError
from .geometry import Matrix, Shape, placement_matrix

__all__ = [
    "RotationKind",
    "Rotations",
    "Part",
    "SheetKind",
    "Sheet",
    "Placement",
    "Unplaced",
    "SheetLayout",
    "Layout",
    "Order",
    "NestOptions",
]


class RotationKind(enum.Enum):
    NONE = "none"
    DISCRETE = "discrete"
    CONTINUOUS = "continuous"


@dataclass(frozen=True)
class Rotations:
    """Allowed rotations: none, a list of angles (degrees), or any angle."""

    kind: RotationKind
    angles_deg: tuple[float, ...] = (0.0,)

    @classmethod
    def none(cls) -> "Rotations":
        return cls(RotationKind.NONE, (0.0,))

    @classmethod
    def every(cls, n: int) -> "Rotations":
        if n <= 1:
            return cls.none()
        return cls(RotationKind.DISCRETE, tuple(360.0 * k / n for k in range(n)))

    @classmethod
    def of(cls, angles_deg) -> "Rotations":
        angles = []
        for a in angles_deg:
            a = float(a) % 360.0
            if not any(abs(a - b) < 1e-9 for b in angles):
                angles.append(a)
        if not angles:
            raise InputError("a rotation list needs at least one angle")
        if angles == [0.0]:
            return cls.none()
        return cls(RotationKind.DISCRETE, tuple(angles))

    @classmethod
    def any(cls) -> "Rotations":
        return cls(RotationKind.CONTINUOUS, (0.0,))

    @classmethod
    def parse(cls, text: str | int | list | tuple) -> "Rotations":
        """``0`` none; ``0,90,180`` a list in degrees; ``N`` every 360/N degrees; ``any``."""
        if isinstance(text, (list, tuple)):
            return cls.of(text)
        if isinstance(text, int):
            return cls.every(text)
        s = str(text).strip().lower()
        if s in ("any", "continuous"):
            return cls.any()
        if s in ("0", "none", ""):
            return cls.none()
        try:
            if "," in s:
                return cls.of(float(p) for p in s.split(",") if p.strip())
            n = int(s)
        except ValueError:
            raise InputError(f"--rotations: expected 0, N, a list like 0,90,180 or 'any', got {text!r}") from None
        if n < 0:
            raise InputError(f"--rotations: N must be positive, got {n}")
        return cls.every(n)

    @property
    def angles(self) -> tuple[float, ...]:
        """The discrete angles in radians (for CONTINUOUS: the angles also tried)."""
        return tuple(math.radians(a) for a in self.angles_deg)

    def describe(self) -> str | list[float]:
        if self.kind is RotationKind.CONTINUOUS:
            return "any"
        return list(self.angles_deg)


@dataclass(frozen=True, eq=False)
class Part:
    """One part type read from a file.

    ``shape`` is the conservative nesting polygon (it contains the true
    outline and lies inside the true holes), in layout units, in the file's
    frame. ``area`` is the true area in layout units². ``native`` is the
    reader's handle on the original entities, for the writers (opaque here).
    """

    name: str
    source: str
    shape: Shape
    area: float
    unit_scale: float = 1.0
    units: str = "mm"
    native: Any = None
    quantity: int = 1
    rotations: Rotations | None = None
    mirror: bool | None = None
    outline: Shape | None = None

    def with_changes(self, **changes) -> "Part":
        return replace(self, **changes)


class SheetKind(enum.Enum):
    RECTANGLE = "rectangle"
    FILE = "file"
    STRIP = "strip"


@dataclass(frozen=True, eq=False)
class Sheet:
    """A sheet to nest on. ``shape`` holds the outline and its holes/defects.

    For a strip, ``shape`` is ``None`` and ``strip_height`` is set: its
    length along +x is unbounded and is the result.
    """

    source: str
    kind: SheetKind
    shape: Shape | None = None
    strip_height: float | None = None
    units: str = "mm"
    count: int | None = 1
    name: str = ""
    native: Any = None

    @classmethod
    def parse_spec(cls, text: str) -> "Sheet | None":
        """``WIDTHxHEIGHT`` or ``strip:HEIGHT``; ``None`` when ``text`` is neither (a path)."""
        s = text.strip()
        m = re.fullmatch(r"strip:\s*([0-9]*\.?[0-9]+(?:[eE][-+]?\d+)?)", s)
        if m:
            h = float(m.group(1))
            if not (h > 0 and math.isfinite(h)):
                raise InputError(f"sheet {text!r}: the strip height must be positive")
            return cls(source=s, kind=SheetKind.STRIP, strip_height=h, count=None, name=s)
        m = re.fullmatch(r"([0-9]*\.?[0-9]+(?:[eE][-+]?\d+)?)\s*[xX]\s*([0-9]*\.?[0-9]+(?:[eE][-+]?\d+)?)", s)
        if m:
            w, h = float(m.group(1)), float(m.group(2))
            if not (w > 0 and h > 0 and math.isfinite(w) and math.isfinite(h)):
                raise InputError(f"sheet {text!r}: width and height must be positive")
            return cls(source=s, kind=SheetKind.RECTANGLE, shape=Shape.rectangle(0, 0, w, h), count=None, name=s)
        return None

    @property
    def area(self) -> float:
        return self.shape.area if self.shape is not None else math.inf

    def with_changes(self, **changes) -> "Sheet":
        return replace(self, **changes)


@dataclass(frozen=True, eq=False)
class Placement:
    """Where one copy of a part went: ``R(angle) @ M p + (x, y)``."""

    part: Part
    copy: int
    x: float
    y: float
    angle: float = 0.0
    mirrored: bool = False

    @property
    def angle_deg(self) -> float:
        a = math.degrees(self.angle) % 360.0
        return 0.0 if abs(a - 360.0) < 1e-9 else a

    @property
    def matrix(self) -> Matrix:
        """Maps the part as drawn in its file, in the file's units, to the sheet."""
        return placement_matrix(self.angle, self.x, self.y, self.mirrored, self.part.unit_scale)

    @property
    def layout_matrix(self) -> Matrix:
        """Maps ``part.shape`` (layout units) to the sheet."""
        return placement_matrix(self.angle, self.x, self.y, self.mirrored)

    def placed_shape(self) -> Shape:
        return self.part.shape.transformed(self.layout_matrix)


@dataclass(frozen=True)
class Unplaced:
    part: Part
    copy: int
    reason: str


@dataclass
class SheetLayout:
    index: int
    sheet: Sheet
    placements: list[Placement] = field(default_factory=list)

    def length(self) -> float | None:
        """Strip only: xmax of the placed geometry minus the strip's xmin (0)."""
        if self.sheet.kind is not SheetKind.STRIP:
            return None
        if not self.placements:
            return 0.0
        return max(p.placed_shape().bounds[2] for p in self.placements)

    def bounds(self) -> tuple[float, float, float, float]:
        if self.sheet.kind is SheetKind.STRIP:
            return (0.0, 0.0, float(self.length() or 0.0), float(self.sheet.strip_height))
        return self.sheet.shape.bounds

    def used_area(self) -> float:
        return sum(p.part.area for p in self.placements)

    def utilization(self) -> float:
        if self.sheet.kind is SheetKind.STRIP:
            length = self.length() or 0.0
            denom = float(self.sheet.strip_height) * length
        else:
            denom = self.sheet.shape.area
        return self.used_area() / denom if denom > 0 else 0.0


@dataclass
class Layout:
    units: str
    sheets: list[SheetLayout] = field(default_factory=list)
    unplaced: list[Unplaced] = field(default_factory=list)
    options: dict = field(default_factory=dict)
    seconds: float = 0.0
    evaluations: int = 0

    @property
    def placements(self) -> list[Placement]:
        return [p for s in self.sheets for p in s.placements]

    def utilization(self) -> float:
        used = sum(s.used_area() for s in self.sheets)
        denom = 0.0
        for s in self.sheets:
            if s.sheet.kind is SheetKind.STRIP:
                denom += float(s.sheet.strip_height) * (s.length() or 0.0)
            else:
                denom += s.sheet.shape.area
        return used / denom if denom > 0 else 0.0


class Order(enum.Enum):
    """The order the constructive pass takes parts in."""

    AREA = "area"  # decreasing area (default)
    LENGTH = "length"  # decreasing longest bounding-box side
    INPUT = "input"  # as given


@dataclass(frozen=True)
class NestOptions:
    """Every option of ``polyplace nest`` (INTERFACE.md), frozen, with defaults."""

    spacing: float = 0.0
    margin: float = 0.0
    rotations: Rotations = field(default_factory=lambda: Rotations.every(4))
    mirror: bool = False
    sheets: int | None = None
    part_in_part: bool = True
    time_limit: float | None = None
    evaluations: int | None = None
    seed: int = 0
    order: Order = Order.AREA
    units: str | None = None
    layer: str | None = None
    svg_dpi: float = 96.0

    def with_changes(self, **changes) -> "NestOptions":
        return replace(self, **changes)

    def to_json(self) -> dict:
        return {
            "spacing": self.spacing,
            "margin": self.margin,
            "rotations": self.rotations.describe(),
            "mirror": self.mirror,
            "sheets": self.sheets,
            "part_in_part": self.part_in_part,
            "time_limit": self.time_limit,
            "evaluations": self.evaluations,
            "seed": self.seed,
            "order": self.order.value,
            "units": self.units,
            "layer": self.layer,
            "svg_dpi": self.svg_dpi,
        }
