"""``polyplace inspect FILE...``: what polyplace reads in each file, before any nesting."""

from __future__ import annotations

import json
import sys
from typing import List, Optional

import typer

from ._app import app, guarded

__all__ = ["inspect_files", "inspect"]


def inspect_files(files: List[str], *, units: Optional[str] = None, layer: Optional[str] = None,
                  svg_dpi: float = 96.0) -> dict:
    """The ``--json`` document: one record per file (folders give their .dxf/.svg files, sorted)."""
    from .. import io

    return {"files": [io.read_file(f, units=units, layer=layer, svg_dpi=svg_dpi).to_json()
                      for f in io.expand_sources(files)]}


def _human(doc: dict) -> None:
    from rich.console import Console
    from rich.table import Table

    console = Console(highlight=False, soft_wrap=True)
    for f in doc["files"]:
        console.print(f"[bold]{f['path']}[/bold]  units {f['units']} ({f['units_source']})")
        t = Table(show_edge=False, pad_edge=False)
        qty = any(p.get("quantity", 1) != 1 for p in f["parts"])
        cols = ("part", "qty", "area", "holes", "vertices", "bounds") if qty else (
            "part", "area", "holes", "vertices", "bounds")
        for col in cols:
            t.add_column(col, justify="left" if col in ("part", "bounds") else "right")
        for p in f["parts"]:
            b = ", ".join(f"{v:.6g}" for v in p["bounds"])
            row = [p["name"], f"{p['area']:.6g}", str(p["holes"]), str(p["vertices"]), f"[{b}]"]
            t.add_row(*(row[:1] + [str(p["quantity"])] + row[1:] if qty else row))
        console.print(t)
        layers = f["layers"]
        if layers["used"]:
            console.print("  layers used: " + ", ".join(layers["used"]))
        for name, why in layers["skipped"].items():
            console.print(f"  layer skipped: {name} ({why})")
        for s in f["skipped"]:
            console.print(f"  skipped: {s['count']} × {s['what']} ({s['why']})")
        for w in f["warnings"]:
            console.print(f"  [yellow]warning:[/yellow] {w}")
        console.print()


@app.command("inspect")
@guarded
def inspect(
    files: List[str] = typer.Argument(..., help="DXF, SVG or instance JSON files, or folders of them; FILE:N for N copies."),
    as_json: bool = typer.Option(False, "--json", help="Print the report as JSON on stdout."),
    units: Optional[str] = typer.Option(None, "--units", help="Units of files that declare none (else mm)."),
    layer: Optional[str] = typer.Option(None, "--layer", help="Regular expression of the layers holding cut geometry."),
    svg_dpi: float = typer.Option(96.0, "--svg-dpi", help="Dots per inch of SVG files without physical units."),
) -> None:
    """Show the parts, units, layers, skipped entities and repairs polyplace reads in each file."""
    doc = inspect_files(files, units=units, layer=layer, svg_dpi=svg_dpi)
    if as_json:
        sys.stdout.write(json.dumps(doc, indent=2) + "\n")
    else:
        _human(doc)
