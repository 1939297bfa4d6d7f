"""What ``polyplace check`` found: problems, counts, least gap and margin."""

from __future__ import annotations

import enum
from dataclasses import dataclass, field

__all__ = ["ProblemKind", "PartRef", "Problem", "CheckReport"]


class ProblemKind(str, enum.Enum):
    """The kinds of problem a layout can have."""

    OVERLAP = "overlap"  # two parts overlap deeper than the tolerance
    PART_IN_PART = "part_in_part"  # a part in another's hole while part-in-part is off
    GAP = "gap"  # two parts closer than the spacing
    OUTSIDE = "outside"  # a part beyond the sheet's edge
    IN_HOLE = "in_hole"  # a part in a hole or defect zone of the sheet
    MARGIN = "margin"  # a part closer to the sheet's edge, holes or defects than the margin
    LENGTH = "length"  # strip: the placed geometry's length is not the length the layout reports
    MATRIX = "matrix"  # a matrix that disagrees with its x, y, angle_deg, mirrored and units
    INVALID = "invalid"  # a rebuilt part polygon that is not valid (self-crossing): nothing about it is proven


@dataclass(frozen=True)
class PartRef:
    """One placed copy of a part, as the layout names it."""

    name: str
    copy: int
    source: str

    def __str__(self) -> str:
        return f"{self.name} #{self.copy}"

    def to_json(self) -> dict:
        return {"part": self.name, "copy": self.copy, "source": self.source}


@dataclass(frozen=True)
class Problem:
    """One problem: its kind, the sheet (index from 1), the parts, and how bad.

    ``measure`` is in layout units: the depth of an overlap or of the part
    beyond the sheet (see ``polyplace_cli.checking.kernel``), the distance
    found for ``gap`` and ``margin``, the length's error for ``length``, the
    largest displacement of a vertex for ``matrix``. ``area`` is the area of
    the overlap or of the part outside; ``where`` a point in it (sheet
    coordinates).
    """

    kind: ProblemKind
    sheet: int
    parts: tuple[PartRef, ...]
    measure: float
    where: tuple[float, float] | None = None
    area: float | None = None
    detail: str = ""

    def sort_key(self) -> tuple:
        order = list(ProblemKind).index(self.kind)
        return (self.sheet, order, tuple((r.name, r.copy) for r in self.parts))

    def to_json(self) -> dict:
        return {
            "kind": self.kind.value,
            "sheet": self.sheet,
            "parts": [p.to_json() for p in self.parts],
            "measure": self.measure,
            "area": self.area,
            "where": list(self.where) if self.where is not None else None,
            "detail": self.detail,
        }


@dataclass
class CheckReport:
    """The result of checking one layout. ``ok`` when there is no problem."""

    layout: str
    units: str
    spacing: float = 0.0
    margin: float = 0.0
    part_in_part: bool = True
    sheets: int = 0
    parts: int = 0
    pairs_tested: int = 0
    tolerance: float = 0.0  # the largest position tolerance of the sheets checked
    least_gap: float | None = None
    least_margin: float | None = None
    problems: list[Problem] = field(default_factory=list)
    seconds: float = 0.0

    @property
    def ok(self) -> bool:
        return not self.problems

    @property
    def counts(self) -> dict[str, int]:
        """Problems by kind (every kind listed, zeros included)."""
        out = {k.value: 0 for k in ProblemKind}
        for p in self.problems:
            out[p.kind.value] += 1
        return out

    def to_json(self) -> dict:
        return {
            "format": "polyplace.check",
            "version": 1,
            "layout": self.layout,
            "ok": self.ok,
            "units": self.units,
            "options": {"spacing": self.spacing, "margin": self.margin, "part_in_part": self.part_in_part},
            "tolerance": self.tolerance,
            "sheets": self.sheets,
            "parts": self.parts,
            "pairs_tested": self.pairs_tested,
            "least_gap": self.least_gap,
            "least_margin": self.least_margin,
            "counts": self.counts,
            "problems": [p.to_json() for p in self.problems],
        }
