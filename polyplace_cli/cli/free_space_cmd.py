"""``polyplace free-space SHEET PART``: the exact free placement space of a part."""

from __future__ import annotations

import json
from pathlib import Path
from typing import List, Optional

import typer

from ..errors import InputError
from ._app import app, guarded

__all__ = ["free_space_cmd", "write_outputs"]

FIXED_SUFFIXES = (".json", ".svg", ".dxf")
ROTATE_SUFFIXES = (".obj", ".ply", ".png")


def write_outputs(result, outputs: List[str], inputs: List[str]) -> list[Path]:
    """Write each ``-o`` file by its suffix, whole or not at all; never over an input."""
    from ..io.atomic import refuse_inputs, write_atomic
    from ..render.free_space import free_space_dxf, free_space_svg

    paths = [Path(o) for o in outputs]
    for p in paths:
        suf = p.suffix.lower()
        if suf in ROTATE_SUFFIXES and not result.rotational:
            raise InputError(f"{p}: {suf} files are written only with --rotate")
        if suf not in FIXED_SUFFIXES + ROTATE_SUFFIXES:
            raise InputError(f"{p}: unknown output suffix {suf!r} (use .json, .svg, .dxf; with --rotate .obj, .ply, .png)")
    refuse_inputs(paths, inputs)
    written = []
    for p in paths:
        suf = p.suffix.lower()
        if suf == ".json":
            write_atomic(p, json.dumps(result.to_json(), indent=1) + "\n")
        elif suf == ".svg":
            write_atomic(p, free_space_svg(result))
        elif suf == ".dxf":
            write_atomic(p, free_space_dxf(result))
        else:
            _write_rotational(p, suf, result)
        written.append(p)
    return written


def _write_rotational(path: Path, suf: str, result) -> None:
    rfs = result.rotational[0]
    if suf in (".obj", ".ply"):
        try:
            from ..io import mesh
        except ImportError:
            raise InputError("mesh output is not available in this installation") from None
        (mesh.write_obj if suf == ".obj" else mesh.write_ply)(path, rfs)
    else:
        try:
            from ..render import rotation
        except ImportError:
            raise InputError("PNG output is not available in this installation") from None
        rotation.write_png(path, rfs)


@app.command("free-space")
@guarded
def free_space_cmd(
    sheet: str = typer.Argument(..., help="WIDTHxHEIGHT or a DXF/SVG file (its largest outer contour)."),
    part: str = typer.Argument(..., help="A DXF/SVG part file (its first part)."),
    placed: Optional[Path] = typer.Option(None, "--placed", help="layout.json whose first sheet's parts are obstacles."),
    angle: List[float] = typer.Option([], "--angle", help="Angle in degrees (repeatable; default 0)."),
    rotate: bool = typer.Option(False, "--rotate", help="Also the free space under rotation (faces, triple contacts)."),
    spacing: float = typer.Option(0.0, "--spacing", help="Least distance to placed parts."),
    margin: float = typer.Option(0.0, "--margin", help="Least distance to the sheet's edges and holes."),
    mirror: bool = typer.Option(False, "--mirror", help="Use the part mirrored (x -> -x)."),
    no_part_in_part: bool = typer.Option(False, "--no-part-in-part", help="Holes of placed parts are not free."),
    units: Optional[str] = typer.Option(None, "--units", help="Units of a WIDTHxHEIGHT sheet (default mm)."),
    output: List[str] = typer.Option([], "-o", "--output", help="Output file: .json, .svg, .dxf; with --rotate .obj, .ply, .png."),
    as_json: bool = typer.Option(False, "--json", help="Print the free space as JSON on stdout."),
) -> None:
    """The exact set of free placements of PART on SHEET (Avnaim & Boissonnat 1989)."""
    from ..placement_space import free_space

    result = free_space(sheet, part, placed=placed, angles_deg=angle or [0.0], rotate=rotate, spacing=spacing,
                        margin=margin, units=units, part_in_part=not no_part_in_part, mirrored=mirror)
    inputs = [sheet, part] + ([str(placed)] if placed else [])
    written = write_outputs(result, output, inputs)
    if as_json:
        typer.echo(json.dumps(result.to_json()))
        return
    from rich.console import Console

    err = Console(stderr=True, highlight=False)
    for s in result.slices:
        import math

        area = sum(_area(r) for r in s.regions)
        err.print(f"angle {math.degrees(s.angle):g}°: {len(s.regions)} regions (area {area:.6g} {result.units}²), "
                  f"{len(s.segments)} exact-fit segments, {len(s.points)} exact-fit points, "
                  f"{len(s.vertices)} double contacts")
    for r in result.rotational:
        err.print(f"rotation: {len(r.feasible_faces)} feasible faces of {len(r.faces)}, "
                  f"{len(r.vertices)} free triple contacts")
    bl = result.bottom_left
    if bl is None:
        err.print("no feasible placement")
    else:
        import math

        err.print(f"bottom-left: x {bl.x:.9g}, y {bl.y:.9g} at {math.degrees(bl.angle):g}°")
    for p in written:
        err.print(f"wrote {p}")


def _area(r) -> float:
    from ..geometry import signed_area

    return signed_area(r.shell) + sum(signed_area(h) for h in r.holes)
