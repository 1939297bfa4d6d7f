"""The library door of ``polyplace free-space``: read a sheet, a part and placed parts, ask the solver.

``free_space(...)`` returns a :class:`FreeSpaceResult` holding the solver's
slices (and, with ``rotate``, the rotational free space) together with the
obstacles that were used, so writers can draw what was computed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Sequence

from .errors import InputError
from .geometry import Shape, Tolerance
from .model import Part, Placement, Sheet
from .solver import FixedAngleSolver, FreeSpaceSlice, FreeVertex, ObstacleSet

__all__ = ["FreeSpaceResult", "free_space", "placed_from_layout", "slice_to_json"]


@dataclass(eq=False)
class FreeSpaceResult:
    """Everything ``free-space`` computed, in the sheet's units."""

    sheet: Sheet
    part: Part
    units: str
    containers: tuple[Shape, ...]  # the sheet shrunk by the margin (one or more pieces)
    placed: tuple[Shape, ...]  # the placed parts grown by the spacing
    tol: Tolerance
    slices: list[FreeSpaceSlice] = field(default_factory=list)
    rotational: list = field(default_factory=list)  # RotationalFreeSpace per container piece
    bottom_left: FreeVertex | None = None

    def to_json(self) -> dict:
        doc = {
            "format": "polyplace.free-space", "version": 1, "units": self.units,
            "reference": "origin of the part's source file",
            "sheet": self.sheet.source, "part": self.part.name, "part_source": self.part.source,
            "slices": [slice_to_json(s) for s in self.slices],
        }
        if self.rotational:
            faces, vertices = [], []
            for r in self.rotational:
                j = r.to_json()
                faces.extend(j["faces"])
                vertices.extend(j["vertices"])
            doc["faces"] = faces
            doc["vertices"] = vertices
        if self.bottom_left is not None:
            v = self.bottom_left
            doc["bottom_left"] = {"angle_deg": math.degrees(v.angle), "x": v.x, "y": v.y,
                                  "contacts": [c.to_json() for c in v.contacts]}
        return doc


def slice_to_json(s: FreeSpaceSlice) -> dict:
    def ring(r):
        return [[float(x), float(y)] for x, y in r]

    return {
        "angle_deg": math.degrees(s.angle),
        "regions": [{"shell": ring(r.shell), "holes": [ring(h) for h in r.holes]} for r in s.regions],
        "segments": [[list(g.start), list(g.end)] for g in s.segments],
        "points": [[p.x, p.y] for p in s.points],
        "vertices": [{"x": v.x, "y": v.y, "contacts": [c.to_json() for c in v.contacts]} for v in s.vertices],
    }


def _merge(slices: list[FreeSpaceSlice], angle: float) -> FreeSpaceSlice:
    out = FreeSpaceSlice(angle=angle)
    for s in slices:
        out.regions += s.regions
        out.segments += s.segments
        out.points += s.points
        out.vertices += s.vertices
    return out


def placed_from_layout(layout_path: str | Path, units: str, sheet_index: int = 1) -> list[Shape]:
    """The placed parts of one sheet of a layout.json, rebuilt from their sources and placements."""
    from . import io

    doc = io.read_layout_json(layout_path)
    base = Path(layout_path).resolve().parent
    sheets = [s for s in doc["sheets"] if int(s.get("index", 0)) == sheet_index]
    if not sheets:
        raise InputError(f"{layout_path}: no sheet {sheet_index} in the layout")
    cache: dict[str, list[Part]] = {}
    out = []
    for pl in sheets[0]["placements"]:
        src = str(pl["source"])
        path = Path(src) if Path(src).is_absolute() else base / src
        if not path.exists():
            path = Path(src)
        if src not in cache:
            cache[src] = io.read_parts(path, target_units=units)
        named = [p for p in cache[src] if p.name == pl["part"]]
        if not named:
            raise InputError(f"{layout_path}: part {pl['part']!r} is not in {src}")
        p = Placement(named[0], int(pl.get("copy", 1)), float(pl["x"]), float(pl["y"]),
                      math.radians(float(pl.get("angle_deg", 0.0))), bool(pl.get("mirrored", False)))
        out.append(p.placed_shape())
    return out


def _read_sheet(sheet: str | Sheet, units: str | None) -> Sheet:
    if isinstance(sheet, Sheet):
        return sheet
    spec = Sheet.parse_spec(str(sheet))
    if spec is not None:
        if spec.shape is None:
            raise InputError("free-space needs a bounded sheet: WIDTHxHEIGHT or a file, not a strip")
        return spec.with_changes(units=units or "mm")
    from . import io

    sheets = io.read_sheets(io.parse_source_spec(str(sheet))[0], units=units)
    if not sheets:
        raise InputError(f"{sheet}: no closed contour to use as a sheet")
    return sheets[0]


def _read_part(part: str | Part, units: str) -> Part:
    if isinstance(part, Part):
        return part
    from . import io

    path, _ = io.parse_source_spec(str(part))
    parts = io.read_parts(path, target_units=units)
    if not parts:
        raise InputError(f"{part}: no part in the file")
    return parts[0]


def free_space(sheet: str | Sheet, part: str | Part, *, placed: str | Path | Sequence[Shape] | None = None,
               angles_deg: Sequence[float] = (0.0,), rotate: bool = False, spacing: float = 0.0,
               margin: float = 0.0, units: str | None = None, part_in_part: bool = True,
               mirrored: bool = False) -> FreeSpaceResult:
    """The feasible free space of ``part`` on ``sheet`` at each angle (and over all angles with ``rotate``)."""
    from .nesting.offsets import grow, shrink

    sh = _read_sheet(sheet, units)
    layout_units = sh.units or units or "mm"
    pt = _read_part(part, layout_units)
    shape = pt.shape.transformed(((-1.0, 0.0, 0.0), (0.0, 1.0, 0.0))) if mirrored else pt.shape
    if placed is None:
        placed_shapes: list[Shape] = []
    elif isinstance(placed, (str, Path)):
        placed_shapes = placed_from_layout(placed, layout_units)
    else:
        placed_shapes = list(placed)
    if spacing < 0 or margin < 0:
        raise InputError("--spacing and --margin must not be negative")
    grown = tuple(grow(p, spacing) for p in placed_shapes)
    containers = tuple(shrink(sh.shape, margin)) if margin > 0 else (sh.shape,)
    tol = Tolerance.for_bounds(sh.shape.bounds, *(s.bounds for s in grown), shape.bounds)
    result = FreeSpaceResult(sh, pt, layout_units, containers, grown, tol)
    solvers = [FixedAngleSolver(ObstacleSet(c, grown, part_in_part), tol) for c in containers]
    best = None
    for a in angles_deg:
        theta = math.radians(float(a))
        result.slices.append(_merge([s.free_space(shape, theta) for s in solvers], theta))
        for s in solvers:
            v = s.bottom_left(shape, theta)
            if v is not None and (best is None or (v.x, v.y) < (best.x, best.y)):
                best = v
    if rotate:
        from .solver.rotation import rotational_free_space

        for c in containers:
            result.rotational.append(rotational_free_space(shape, ObstacleSet(c, grown, part_in_part), tol))
        # the extreme point of the space already built, not a second sweep
        vs = [v for v in (r.bottom_left() for r in result.rotational) if v is not None]
        if vs:
            best = min(vs, key=lambda v: (v.x + _xmax(shape, v.angle), v.y))
    result.bottom_left = best
    return result


def _xmax(shape: Shape, angle: float) -> float:
    return shape.placed(angle).bounds[2]
