"""``polyplace check LAYOUT.json [--json]``: exit 0 clean, 1 problems, 2 invalid input."""

from __future__ import annotations

import json
from pathlib import Path

import typer

from ._app import app, guarded

__all__ = ["check"]


@app.command("check")
@guarded
def check(
    layout: Path = typer.Argument(..., help="The layout.json to check (as written by `polyplace nest`)."),
    as_json: bool = typer.Option(False, "--json", help="Print the report as JSON on stdout."),
) -> None:
    """Rebuild a layout from its part files and matrices; report overlaps, gaps and parts off the sheet."""
    from ..checking import check_layout

    report = check_layout(layout)
    if as_json:
        typer.echo(json.dumps(report.to_json(), indent=2))
    else:
        _print_report(report)
    raise typer.Exit(0 if report.ok else 1)


_LEGEND = ("measure: depth (2·area/perimeter of the overlap, or of the part beyond the sheet or in its "
           "holes) for overlap, part_in_part, outside, in_hole; the distance found for gap and margin; "
           "the error for length; the displacement for matrix")


def _fmt(v: float | None) -> str:
    return "–" if v is None else f"{v:.6g}"


def _print_report(report) -> None:
    from rich.console import Console
    from rich.table import Table

    console = Console(highlight=False)
    head = (f"{report.layout}: {report.parts} parts on {report.sheets} sheet(s), "
            f"{report.pairs_tested} pairs touching or within the spacing examined; tolerance {report.tolerance:.3g} {report.units}; "
            f"least gap {_fmt(report.least_gap)}, least margin {_fmt(report.least_margin)} "
            f"(spacing {report.spacing:g}, margin {report.margin:g})")
    console.print(head, soft_wrap=True)
    if report.ok:
        console.print("[green]ok[/green]: no overlap, every part on its sheet, spacing and margin kept")
        return
    table = Table(show_lines=False)
    for col in ("kind", "sheet", "parts", "measure", "area", "where"):
        table.add_column(col)
    for p in report.problems:
        where = "–" if p.where is None else f"({p.where[0]:.6g}, {p.where[1]:.6g})"
        measure = "–" if p.kind.value == "invalid" else _fmt(p.measure)
        table.add_row(p.kind.value, str(p.sheet), ", ".join(str(r) for r in p.parts), measure,
                      _fmt(p.area), where)
    console.print(table)
    console.print(_LEGEND, soft_wrap=True)
    for p in report.problems:
        if p.kind.value == "invalid":
            console.print(f"{', '.join(str(r) for r in p.parts)} on sheet {p.sheet}: {p.detail}", soft_wrap=True)
    counts = ", ".join(f"{n} {k}" for k, n in report.counts.items() if n)
    console.print(f"[red]{len(report.problems)} problem(s)[/red]: {counts}")
