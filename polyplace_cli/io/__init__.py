"""File formats at the edge: DXF, SVG and JSON <-> the model. The one public door of ``io``.

Readers are chosen by suffix through ``READERS``; each returns a
:class:`FileContents` (parts or sheets and the report). Writers put a
:class:`~polyplace_cli.model.Layout` into ``layout.json`` and one DXF and
one SVG per used sheet, each written whole or not at all.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Callable

from ..errors import InputError
from ..model import Part, Sheet
from .report import FileContents, ReadReport, Skipped
from .units import MM_PER_UNIT, factor, normalize_units

__all__ = [
    "READERS",
    "SUFFIXES",
    "FileContents",
    "ReadReport",
    "Skipped",
    "MM_PER_UNIT",
    "factor",
    "normalize_units",
    "parse_source_spec",
    "expand_sources",
    "read_file",
    "read_parts",
    "read_sheets",
    "prepare_writers",
    "write_layout",
    "layout_to_json",
    "read_layout_json",
]


def _read_drawing(reader: Callable) -> Callable:
    def read(path, *, role, units, layer, svg_dpi, target_units, chord, quantity, sheet_frame, source):
        from .parts import contents_of

        d = reader(path, units=units, layer=layer, svg_dpi=svg_dpi)
        return contents_of(d, role=role, target_units=target_units, chord=chord, quantity=quantity,
                           sheet_frame=sheet_frame, source=source)

    return read


def _dxf(path, *, units, layer, svg_dpi):
    from .dxf_read import read_dxf

    return read_dxf(path, units=units, layer=layer)


def _svg(path, *, units, layer, svg_dpi):
    from .svg_read import read_svg

    return read_svg(path, units=units, layer=layer, svg_dpi=svg_dpi)


def _json(path, *, role, units, layer, svg_dpi, target_units, chord, quantity, sheet_frame, source):
    from .instance_json import read_instance

    return read_instance(path, role=role, units=units, quantity=quantity, source=source)


#: suffix -> reader(path, *, role, units, layer, svg_dpi, target_units, chord, quantity, sheet_frame, source)
READERS: dict[str, Callable[..., FileContents]] = {
    ".dxf": _read_drawing(_dxf),
    ".svg": _read_drawing(_svg),
    ".json": _json,
}
#: the suffixes a folder is searched for (instances are read only when named)
SUFFIXES = (".dxf", ".svg")

_COUNT = re.compile(r"^(.+):(\d+)$")


def parse_source_spec(text: str | Path) -> tuple[Path, int]:
    """``"bracket.dxf:12"`` -> ``(Path("bracket.dxf"), 12)``; no suffix -> count 1.

    Only a trailing ``:<digits>`` is a count, so ``C:/parts/a.dxf`` stays a
    path; a file whose real name ends in ``:<digits>`` is taken as it is.
    """
    s = str(text)
    m = _COUNT.match(s)
    if m and not Path(s).exists():
        count = int(m.group(2))
        if count < 1:
            raise InputError(f"{s}: a quantity must be at least 1")
        return Path(m.group(1)), count
    return Path(s), 1


def expand_sources(items) -> list[str]:
    """Files and folders -> files: a folder gives every .dxf/.svg inside it, in sorted order."""
    out = []
    for item in items:
        p, count = parse_source_spec(item)
        if p.is_dir():
            found = sorted(q for q in p.iterdir() if q.is_file() and q.suffix.lower() in SUFFIXES)
            if not found:
                raise InputError(f"{p}: the folder holds no .dxf or .svg file")
            out += [str(q) if count == 1 else f"{q}:{count}" for q in found]
        else:
            out.append(str(item))
    return out


def read_file(path: str | Path, *, units: str | None = None, layer: str | None = None, svg_dpi: float = 96.0,
              target_units: str | None = None, chord: float | None = None, role: str = "parts",
              sheet_frame: str = "auto") -> FileContents:
    """Everything read from one file: its parts (``role="parts"``) or sheets, and the report.

    ``path`` may end in ``:N`` (N copies). ``units`` is the fallback for files
    that declare none; ``target_units`` the units of the result (default: the
    file's); ``chord`` the flattening tolerance in target units;
    ``sheet_frame`` ``"auto"`` leaves out a rectangle drawn around all parts
    in a layer or colour of its own, ``"keep"`` keeps it.
    """
    p, count = parse_source_spec(path)
    if sheet_frame not in ("auto", "keep"):
        raise InputError(f"sheet_frame must be 'auto' or 'keep', got {sheet_frame!r}")
    if not p.exists():
        raise InputError(f"{p}: no such file")
    if p.is_dir():
        raise InputError(f"{p}: is a folder; give a file (or use expand_sources)")
    reader = READERS.get(p.suffix.lower())
    if reader is None:
        raise InputError(f"{p}: unknown file type {p.suffix or '(none)'!r}; polyplace reads "
                         + ", ".join(READERS))
    if units is not None:
        units = normalize_units(units)
    return reader(p, role=role, units=units, layer=layer, svg_dpi=svg_dpi, target_units=target_units,
                  chord=chord, quantity=count, sheet_frame=sheet_frame, source=str(p))


def read_parts(path: str | Path, *, units: str | None = None, layer: str | None = None, svg_dpi: float = 96.0,
               target_units: str | None = None, chord: float | None = None,
               sheet_frame: str = "auto") -> list[Part]:
    """The parts of one file (see :func:`read_file`)."""
    return read_file(path, units=units, layer=layer, svg_dpi=svg_dpi, target_units=target_units, chord=chord,
                     sheet_frame=sheet_frame).parts


def read_sheets(path: str | Path, *, units: str | None = None, layer: str | None = None, svg_dpi: float = 96.0,
                target_units: str | None = None, chord: float | None = None) -> list[Sheet]:
    """The sheets of one file, largest first: every closed outer contour, holes as defects."""
    return read_file(path, units=units, layer=layer, svg_dpi=svg_dpi, target_units=target_units, chord=chord,
                     role="sheets").sheets


def prepare_writers() -> None:
    """Import what writing a layout needs (ezdxf among it) now, so that the writing itself is quick.

    ``nest`` calls this before its run: the layout written after a Ctrl+C then
    takes a fraction of a second, not ezdxf's import on top of it.
    """
    import ezdxf  # noqa: F401
    import ezdxf.math  # noqa: F401

    from . import dxf_write, layout_write, svg_write  # noqa: F401


def write_layout(layout, out_dir, *, dxf_explode: bool = False, inputs=()):
    """Write layout.json and sheet-<k>.dxf/.svg per used sheet; returns the paths written."""
    from .layout_write import write_layout as _w

    return _w(layout, out_dir, dxf_explode=dxf_explode, inputs=inputs)


def layout_to_json(layout) -> dict:
    """The ``layout.json`` document of INTERFACE.md as a dict."""
    from .layout_json import layout_to_json as _j

    return _j(layout)


def read_layout_json(path: str | Path) -> dict:
    """A ``layout.json`` read and validated; InputError naming the key that is wrong."""
    from .layout_json import read_layout_json as _r

    return _r(path)
