"""What a reader found in a file: the parts or sheets and the report about them.

The report is what ``polyplace inspect`` shows: units and where they came
from, layers used and skipped, entities skipped with the reason, repairs and
warnings. Nothing a reader leaves out goes unreported.
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass, field

from ..model import Part, Sheet

__all__ = ["Skipped", "ReadReport", "FileContents"]


@dataclass(frozen=True)
class Skipped:
    """``count`` entities of kind ``what`` left out, and why."""

    what: str
    count: int
    why: str

    def to_json(self) -> dict:
        return {"what": self.what, "count": self.count, "why": self.why}


@dataclass
class ReadReport:
    """Everything a reader has to say about one file."""

    path: str
    format: str = ""
    units: str = "mm"
    #: "$INSUNITS" | "svg width" | "assumed" | "--units" | "instance"
    units_source: str = "assumed"
    layers_used: list[str] = field(default_factory=list)
    #: layer -> why it was skipped ("off", "frozen", "not selected by --layer")
    layers_skipped: dict[str, str] = field(default_factory=dict)
    warnings: list[str] = field(default_factory=list)
    repairs: list[str] = field(default_factory=list)
    _skipped: Counter = field(default_factory=Counter)

    def skip(self, what: str, why: str, count: int = 1) -> None:
        self._skipped[(what, why)] += count

    def warn(self, message: str) -> None:
        if message not in self.warnings:
            self.warnings.append(message)

    def repair(self, message: str) -> None:
        """A repair is also a warning: it changed what the file says."""
        if message not in self.repairs:
            self.repairs.append(message)
        self.warn(message)

    @property
    def skipped(self) -> list[Skipped]:
        return [Skipped(w, n, y) for (w, y), n in sorted(self._skipped.items(), key=lambda kv: (-kv[1], kv[0]))]


@dataclass
class FileContents:
    """The parts (or sheets) read from one file, with its report."""

    path: str
    report: ReadReport
    parts: list[Part] = field(default_factory=list)
    sheets: list[Sheet] = field(default_factory=list)

    def to_json(self) -> dict:
        """The per-file record of ``polyplace inspect --json`` (INTERFACE.md)."""
        r = self.report
        return {
            "path": self.path,
            "format": r.format,
            "units": r.units,
            "units_source": r.units_source,
            "parts": [_part_json(p) for p in self.parts],
            "sheets": [_sheet_json(s) for s in self.sheets],
            "layers": {"used": list(r.layers_used), "skipped": dict(r.layers_skipped)},
            "skipped": [s.to_json() for s in r.skipped],
            "repairs": list(r.repairs),
            "warnings": list(r.warnings),
        }


def _bounds(b) -> list[float]:
    return [round(float(v), 9) for v in b]


def _part_json(p: Part) -> dict:
    return {
        "name": p.name,
        "area": round(float(p.area), 9),
        "holes": len(p.shape.holes),
        "vertices": p.shape.vertex_count,
        "bounds": _bounds(p.shape.bounds),
        "quantity": p.quantity,
    }


def _sheet_json(s: Sheet) -> dict:
    return {
        "name": s.name,
        "area": round(float(s.area), 9),
        "holes": len(s.shape.holes) if s.shape is not None else 0,
        "vertices": s.shape.vertex_count if s.shape is not None else 0,
        "bounds": _bounds(s.shape.bounds) if s.shape is not None else None,
        "count": s.count,
    }
