"""A format reader's Drawing -> Parts or Sheets: tolerances, units, names.

Tolerances, in the file's units (``chord`` is given in target units):

- chord ``t``: each curve is flattened with its chords within ``t`` of it;
  by default ``min(0.05 mm, 5e-4 × the drawing's diameter)``;
- gap: chain ends closer than this are joined; ``min(0.05 mm, 5e-4 ×
  diameter)``, at least ``1e-9 × diameter`` (CorelDraw exports leave 0.03 mm);
- the true area is exact from the pieces' integrals (contours); where it
  cannot be (a repaired contour, holes touching the outline) it comes from a
  second flattening at ``min(t / 8, 2e-6 × diameter)``.
"""

from __future__ import annotations

import math
from pathlib import Path

from ..errors import GeometryError, InputError
from ..geometry import Shape
from ..model import Part, Sheet, SheetKind
from .contours import Region, assemble, regions_with_area
from .drawing import Drawing
from .native import NativePart
from .report import FileContents
from .units import MM_PER_UNIT, extent_warning, factor, normalize_units

__all__ = ["contents_of", "default_tolerances", "MIN_EXTENT_MM"]

#: a drawing smaller than this is degenerate: no nesting tolerance is meaningful below it
MIN_EXTENT_MM = 1e-6


def default_tolerances(extent: float, units: str) -> tuple[float, float]:
    """(chord, gap) in ``units`` for a drawing of diameter ``extent``."""
    mm = MM_PER_UNIT[units]
    chord = min(0.05 / mm, 5e-4 * extent) if extent > 0 else 0.05 / mm
    gap = min(0.05 / mm, 5e-4 * extent) if extent > 0 else 0.05 / mm
    gap = max(gap, 1e-9 * extent)
    return chord, gap


def _shape(poly, scale: float) -> Shape:
    s = Shape.from_shapely(poly)
    if scale == 1.0:
        return s
    return Shape(s.outer * scale, tuple(h * scale for h in s.holes))


def _names(stem: str, n: int) -> list[str]:
    return [stem if i == 0 else f"{stem}#{i + 1}" for i in range(n)]


def contents_of(drawing: Drawing, *, role: str = "parts", target_units: str | None = None,
                chord: float | None = None, quantity: int = 1, sheet_frame: str = "auto",
                source: str | None = None) -> FileContents:
    """Assemble a drawing into parts (or sheets) in ``target_units``; InputError when it holds none."""
    report = drawing.report
    where = drawing.path
    src = source if source is not None else where
    file_units = report.units
    target = normalize_units(target_units) if target_units else file_units
    scale = factor(file_units, target)
    if not drawing.curves:
        raise InputError(f"{where}: nothing to read: {_skipped_summary(report)}")
    extent = drawing.extent()
    if not math.isfinite(extent):
        raise InputError(f"{where}: a coordinate is not a finite number")
    if extent * MM_PER_UNIT[file_units] < MIN_EXTENT_MM:
        raise InputError(f"{where}: the drawing is only {extent:.3g} {file_units} across: degenerate "
                         f"(below {MIN_EXTENT_MM:g} mm); check the units (--units)")
    warn = extent_warning(extent, file_units)
    if warn:
        report.warn(f"{where}: {warn}")
    if chord is not None and not chord > 0:
        raise InputError(f"chord tolerance must be positive, got {chord}")
    t_def, gap = default_tolerances(extent, file_units)
    tol = chord / scale if chord is not None else t_def
    regions = assemble(drawing.curves, tol=tol, gap=gap, where=where, report=report, role=role,
                       frame=sheet_frame)
    if not regions:
        chains = [w for w in report.warnings if "left out an open chain" in w]
        if chains:  # a contour that cannot be closed: say where it is open
            raise GeometryError(f"{where}: no closed contour found; {_skipped_summary(report)}; "
                                f"{chains[0].split(': ', 1)[-1]}")
        raise InputError(f"{where}: no closed contour found; {_skipped_summary(report)}")
    fine = min(tol / 8.0, 2e-6 * extent) if extent > 0 else tol / 8.0
    regions_with_area(drawing.curves, regions, tol=fine, gap=gap, where=where, role=role, frame=sheet_frame)
    out = FileContents(path=where, report=report)
    stem = Path(where).stem
    if role == "parts":
        for name, r in zip(_names(stem, len(regions)), regions):
            out.parts.append(_part(r, name, src, drawing, scale, target, quantity))
    else:
        regions.sort(key=lambda g: -g.raw.area)
        for name, r in zip(_names(stem, len(regions)), regions):
            out.sheets.append(Sheet(source=src, kind=SheetKind.FILE, shape=_shape(r.polygon, scale), units=target,
                                    count=quantity, name=name, native=_native(r, drawing, src)))
    return out


def _native(r: Region, drawing: Drawing, src: str) -> NativePart:
    return NativePart(src, drawing.report.units, tuple(drawing.specs[i] for i in r.specs), drawing.report.format)


def _part(r: Region, name: str, src: str, drawing: Drawing, scale: float, target: str, quantity: int) -> Part:
    return Part(
        name=name,
        source=src,
        shape=_shape(r.polygon, scale),
        area=float(r.area) * scale * scale,
        unit_scale=scale,
        units=target,
        native=_native(r, drawing, src),
        quantity=quantity,
        outline=_shape(r.raw, scale),
    )


def _skipped_summary(report) -> str:
    bits = [f"{s.count} {s.what} ({s.why})" for s in report.skipped]
    return "left out: " + ", ".join(bits) if bits else "the file holds no lines, arcs, curves or shapes"

