"""``check_layout``: rebuild a layout from layout.json and report every problem."""

from __future__ import annotations

import time
from pathlib import Path

from .kernel import check_sheet
from .rebuild import Rebuilder, load_layout
from .report import CheckReport, Problem, ProblemKind

__all__ = ["check_layout"]


def _least(a: float | None, b: float | None) -> float | None:
    if a is None:
        return b
    if b is None:
        return a
    return min(a, b)


def check_layout(layout: str | Path | dict, *, base_dir: str | Path | None = None) -> CheckReport:
    """Check a layout (a layout.json path, or its parsed content with ``base_dir``).

    Every placed part is rebuilt from its source file and matrix, every sheet
    from its source; then, per sheet, with that sheet's one Tolerance
    (``Tolerance.for_bounds`` of its bounds): overlaps deeper than the
    tolerance, parts in holes of parts when ``options.part_in_part`` is
    false, gaps under ``options.spacing``, parts beyond the sheet or in its
    holes and defects, distances to its edges under ``options.margin``,
    strip lengths shorter than the geometry, and matrices that disagree with
    the placement's ``x, y, angle_deg, mirrored``.

    Raises ``InputError`` (exit 2 in the CLI) for a layout that cannot be
    read or rebuilt: missing or unreadable files, bad JSON, unknown parts.
    """
    t0 = time.perf_counter()
    loaded = load_layout(layout, base_dir)
    rb = Rebuilder(loaded)
    spacing = rb.option("spacing", 0.0)
    margin = rb.option("margin", 0.0)
    report = CheckReport(layout=loaded.label, units=rb.units, spacing=spacing, margin=margin,
                         part_in_part=rb.part_in_part)
    for k, entry in enumerate(loaded.data["sheets"]):
        placed, deviations = rb.placed_parts(k, entry)
        sheet = rb.sheet_region(k, entry, placed)
        res = check_sheet(sheet, placed, spacing=spacing, margin=margin, part_in_part=rb.part_in_part)
        for ref, dev, where in deviations:
            if dev > sheet.tol.position:
                report.problems.append(Problem(
                    kind=ProblemKind.MATRIX, sheet=sheet.index, parts=(ref,), measure=dev, where=where,
                    detail=f"the matrix moves the part up to {dev:.6g} from where x, y, angle_deg, "
                           "mirrored and the units put it"))
        report.problems.extend(res.problems)
        report.sheets += 1
        report.parts += len(placed)
        report.pairs_tested += res.pairs_tested
        report.tolerance = max(report.tolerance, sheet.tol.position)
        report.least_gap = _least(report.least_gap, res.least_gap)
        report.least_margin = _least(report.least_margin, res.least_margin)
    report.problems.sort(key=Problem.sort_key)
    report.seconds = time.perf_counter() - t0
    return report
