"""Job files: one nesting run described in TOML (INTERFACE.md, "A job file").

A job names its sheets, its parts and the options of ``polyplace nest``::

    [sheet]                      # or several [[sheets]] tables
    source = "sheet.dxf"         # a file or folder, or "3000x1500", "strip:4900"
    # size = [3000, 1500]        # instead of source: a rectangle
    # strip_height = 4900        # instead of source: a strip
    count = 2                    # at most this many copies

    [[parts]]
    source = "parts/bracket.dxf" # a file or a folder of them
    quantity = 12
    rotations = [0, 180]         # degrees, or "any", or N (every 360/N)
    mirror = false

    [options]                    # the long option names, "_" for "-"
    spacing = 2.0
    evaluations = 2000

Relative paths are relative to the job file. ``tomllib`` reports no
positions for valid TOML, so :class:`KeyLines` finds the line of each key in
the text itself; every :class:`JobError` names the file, the line and the key.

:func:`load_job` only reads and validates the TOML (and checks that the files
it names exist); :meth:`Job.resolve` reads the geometry through
:mod:`polyplace_cli.io`. A :class:`Job` is plain, picklable data, so it can be
sent to another process or machine; :meth:`Job.rebased` points it at copies of
its input files there.
"""

from __future__ import annotations

import difflib
import math
import os
import re
import tomllib
from dataclasses import dataclass, field, fields, replace
from pathlib import Path
from typing import Any, Iterable

from .errors import InputError, JobError
from .model import NestOptions, Order, Part, Rotations, Sheet, SheetKind

__all__ = ["Job", "SheetSpec", "PartSpec", "KeyLines", "load_job", "parse_job", "PART_SUFFIXES"]

#: the suffixes of part and sheet files, as the readers take them
PART_SUFFIXES = (".dxf", ".svg")

_SHEET_KEYS = ("source", "size", "strip_height", "count")
_PART_KEYS = ("source", "quantity", "rotations", "mirror")
_TOP_KEYS = ("sheet", "sheets", "parts", "options")
#: [options] keys: the NestOptions fields, plus ``out`` (where ``nest --job`` writes)
_OPTION_KEYS = tuple(f.name for f in fields(NestOptions)) + ("out",)


# --------------------------------------------------------------------------- lines


class KeyLines:
    """Where each key of a TOML text is: ``lookup(("parts", 1, "quantity")) -> 14``.

    Table headers count ``[[array]]`` entries from 0, so the second
    ``[[parts]]`` table is ``("parts", 1)``. Keys inside inline tables or
    inline arrays are not located separately: the lookup falls back to the
    line of the nearest enclosing key it knows, then to ``None``.
    """

    _HEADER = re.compile(r"^\s*(\[\[?)\s*(?P<name>[^\[\]]+?)\s*\]\]?\s*(#.*)?$")
    _KEY = re.compile(r"""^\s*(?P<key>(?:[A-Za-z0-9_-]+|"[^"]*"|'[^']*')(?:\s*\.\s*(?:[A-Za-z0-9_-]+|"[^"]*"|'[^']*'))*)\s*=""")
    _SEGMENT = re.compile(r"""[A-Za-z0-9_-]+|"[^"]*"|'[^']*'""")

    def __init__(self, text: str) -> None:
        self._lines: dict[tuple, int] = {}
        counters: dict[tuple, int] = {}
        table: tuple = ()
        in_string: str | None = None
        for number, line in enumerate(text.splitlines(), start=1):
            if in_string is not None:
                if line.count(in_string) % 2 == 1:
                    in_string = None
                continue
            header = self._HEADER.match(line)
            if header:
                names = self._segments(header.group("name"))
                if header.group(1) == "[[":
                    index = counters.get(tuple(names), -1) + 1
                    counters[tuple(names)] = index
                    table = (*names, index)
                    self._lines.setdefault(tuple(names), number)
                else:
                    table = tuple(names)
                self._lines.setdefault(table, number)
                continue
            key = self._KEY.match(line)
            if key:
                path = (*table, *self._segments(key.group("key")))
                for end in range(len(table) + 1, len(path) + 1):
                    self._lines.setdefault(path[:end], number)
            rest = line[key.end():] if key else line
            for quote in ('"""', "'''"):
                if rest.count(quote) % 2 == 1:
                    in_string = quote
                    break

    @classmethod
    def _segments(cls, dotted: str) -> list[str]:
        return [s[1:-1] if s[0] in "\"'" else s for s in cls._SEGMENT.findall(dotted)]

    def lookup(self, path: Iterable) -> int | None:
        path = tuple(path)
        while path:
            if path in self._lines:
                return self._lines[path]
            path = path[:-1]
        return None


# --------------------------------------------------------------------------- specs


@dataclass(frozen=True)
class SheetSpec:
    """One ``[sheet]`` / ``[[sheets]]`` table.

    ``source`` is as written in the job (a path, or a ``WxH`` / ``strip:H``
    spec); ``path`` is the file or folder it names, resolved against the
    job's folder, or ``None`` for a spec, a ``size`` or a ``strip_height``.
    ``label`` is how layouts name the file: by default ``path`` (relative to
    where the job was loaded from, as ``polyplace nest`` names its arguments);
    see :meth:`Job.for_output`.
    """

    source: str
    path: Path | None = None
    count: int | None = None
    line: int | None = None
    label: str | None = None

    def to_sheets(self, job: "Job", options: NestOptions) -> list[Sheet]:
        if self.path is None:
            sheet = Sheet.parse_spec(self.source)
            assert sheet is not None, self.source  # checked by parse_job
            sheets = [sheet]
        else:
            from . import io

            sheets = []
            for file in _folder_files(self.path):
                try:
                    read = io.read_sheets(file, units=options.units, layer=options.layer, svg_dpi=options.svg_dpi)
                except InputError as err:
                    raise JobError(f"{job.where(self.line)}: sheet {self.source!r}: {err}") from None
                written = _member(self.label or self.path.as_posix(), file, self.path)
                sheets.extend(s.with_changes(source=_relabel(s.source, file, written)) for s in read)
        if self.count is not None:
            sheets = [s.with_changes(count=self.count) for s in sheets]
        return sheets


@dataclass(frozen=True)
class PartSpec:
    """One ``[[parts]]`` table: a file or folder and its per-part settings.

    ``rotations`` and ``mirror`` are ``None`` when the table leaves them to
    ``[options]``. ``label`` is how layouts name the file, as for
    :class:`SheetSpec`.
    """

    source: str
    path: Path
    quantity: int | None = None
    rotations: Rotations | None = None
    mirror: bool | None = None
    line: int | None = None
    label: str | None = None

    def files(self) -> list[Path]:
        """The part files this table names: the file, or a folder's files in sorted order."""
        return _folder_files(self.path)

    def to_parts(self, job: "Job", options: NestOptions, target_units: str | None) -> tuple[list[Part], str | None]:
        """The parts read, and the layout's units: ``target_units``, or when
        that is ``None`` the first part file's (as ``polyplace_cli.nest`` does)."""
        from . import io

        parts: list[Part] = []
        for file in self.files():
            try:
                read = io.read_parts(file, units=options.units, layer=options.layer,
                                     svg_dpi=options.svg_dpi, target_units=target_units)
            except InputError as err:
                raise JobError(f"{job.where(self.line)}: part {self.source!r}: {err}") from None
            if target_units is None and read:
                target_units = read[0].units
            for part in read:
                written = _member(self.label or self.path.as_posix(), file, self.path)
                changes: dict[str, Any] = {"source": _relabel(part.source, file, written)}
                if self.quantity is not None:
                    changes["quantity"] = self.quantity
                if self.rotations is not None:
                    changes["rotations"] = self.rotations
                if self.mirror is not None:
                    changes["mirror"] = self.mirror
                parts.append(part.with_changes(**changes))
        return parts, target_units


def _member(label: str, file: Path, spec: Path) -> str:
    """``file`` as layouts name it: the label itself, or label/name for a file of a folder."""
    if file == spec:
        return label
    return f"{label.rstrip('/')}/{file.name}"


def _relabel(read_source: str, path: Path, written: str) -> str:
    """The reader's source string with the file's path replaced by ``written``.

    Layouts then name files the same whatever folder the job was read from
    (or copied to, on a worker), so two runs give the same bytes.
    """
    for spelling in (str(path), path.as_posix()):
        if read_source.startswith(spelling):
            return written + read_source[len(spelling):]
    return read_source if read_source else written


# --------------------------------------------------------------------------- job


@dataclass(frozen=True)
class Job:
    """A parsed, validated job file. ``resolve()`` reads its geometry."""

    path: Path
    sheets: tuple[SheetSpec, ...]
    parts: tuple[PartSpec, ...]
    options: NestOptions = field(default_factory=NestOptions)
    out: Path | None = None

    @property
    def name(self) -> str:
        return self.path.stem

    @property
    def folder(self) -> Path:
        return self.path.parent

    def where(self, line: int | None) -> str:
        return f"{self.path}:{line}" if line else str(self.path)

    def input_files(self) -> list[Path]:
        """Every file the job reads: its sheet and part files, folders expanded."""
        files: list[Path] = []
        for s in self.sheets:
            if s.path is not None:
                files.extend(_folder_files(s.path))
        for p in self.parts:
            files.extend(p.files())
        seen: set[Path] = set()
        return [f for f in files if not (f in seen or seen.add(f))]

    def resolve(self) -> tuple[list[Sheet], list[Part], NestOptions]:
        """Read the sheets and parts through ``polyplace_cli.io``: ``(sheets, parts, options)``.

        Parts are read in the units of the first file sheet, else in those of
        the first part file, so the whole layout has one unit (the rule of
        ``polyplace_cli.nest``).
        """
        sheets = [s for spec in self.sheets for s in spec.to_sheets(self, self.options)]
        if not sheets:
            raise JobError(f"{self.where(self.sheets[0].line)}: sheet {self.sheets[0].source!r}: "
                           "no closed contour to use as a sheet")
        target = next((s.units for s in sheets if s.kind is SheetKind.FILE), None)
        parts: list[Part] = []
        for spec in self.parts:
            read, target = spec.to_parts(self, self.options, target)
            parts.extend(read)
        if not parts:
            raise JobError(f"{self.where(self.parts[0].line)}: [[parts]]: the part files hold no part")
        return sheets, parts, self.options

    def with_overrides(self, **cli_options: Any) -> "Job":
        """This job with options of the command line in force (``nest --job``).

        Keys are the ``[options]`` names; a value of ``None`` means "not
        given" and leaves the job's value. Values are checked as in the file,
        and may be given as the command line spells them (``rotations="0,90"``).
        """
        changes: dict[str, Any] = {}
        out = self.out
        for key, value in cli_options.items():
            if value is None:
                continue
            if key not in _OPTION_KEYS:
                raise InputError(f"unknown option {key!r} (known: {', '.join(_OPTION_KEYS)})")
            if key == "out":
                out = Path(value)
                continue
            try:
                changes[key] = _OPTION_CHECKS[key](value)
            except _Invalid as err:
                raise InputError(f"--{key.replace('_', '-')}: {err}") from None
        return replace(self, options=self.options.with_changes(**changes), out=out)

    def for_output(self, folder: str | Path) -> "Job":
        """This job with layouts naming its files relative to ``folder``.

        ``polyplace check`` finds a layout's sources relative to the
        layout's folder, so a job whose results go to ``folder`` should name
        its files from there (``../../parts/bracket.dxf``). Where no relative
        path exists (another drive), the absolute path is used.
        """
        base = Path(folder).resolve()

        def label(p: Path | None) -> str | None:
            if p is None:
                return None
            target = p.resolve()
            try:
                return Path(os.path.relpath(target, base)).as_posix()
            except ValueError:
                return target.as_posix()

        return replace(
            self,
            sheets=tuple(replace(s, label=label(s.path)) for s in self.sheets),
            parts=tuple(replace(p, label=label(p.path)) for p in self.parts),
        )

    def absolute(self) -> "Job":
        """The same job with absolute file paths, for workers that share the
        client's storage but not its working folder."""
        paths = [s.path for s in self.sheets if s.path is not None] + [p.path for p in self.parts]
        return self.rebased({p: p.absolute() for p in paths})

    def rebased(self, files: dict[Path, Path]) -> "Job":
        """The same job reading copies of its inputs: ``files`` maps each
        sheet and part path (file or folder) to its copy. ``path``, the
        sources as written and the labels stay, so messages and layouts do too."""
        return replace(
            self,
            sheets=tuple(s if s.path is None else replace(s, path=files[s.path], label=s.label or s.path.as_posix())
                         for s in self.sheets),
            parts=tuple(replace(p, path=files[p.path], label=p.label or p.path.as_posix()) for p in self.parts),
        )


def _folder_files(path: Path) -> list[Path]:
    if path.is_dir():
        return sorted(p for p in path.iterdir() if p.is_file() and p.suffix.lower() in PART_SUFFIXES)
    return [path]


def load_job(path: str | Path) -> Job:
    """Read and validate a job file; raises :class:`JobError` naming the key and line."""
    path = Path(path)
    try:
        text = path.read_bytes().decode("utf-8")
    except FileNotFoundError:
        raise JobError(f"{path}: no such job file") from None
    except IsADirectoryError:
        raise JobError(f"{path}: is a folder, not a job file") from None
    except UnicodeDecodeError as err:
        raise JobError(f"{path}: not UTF-8 text ({err.reason} at byte {err.start})") from None
    except OSError as err:
        raise JobError(f"{path}: cannot read the job file: {err.strerror}") from None
    return parse_job(text, path)


# --------------------------------------------------------------------------- validation


class _Invalid(Exception):
    """A value that fails its check; the caller adds file, line and key."""


def _number(value: Any, *, minimum: float = 0.0, strict: bool = False) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise _Invalid(f"expected a number, got {_show(value)}")
    value = float(value)
    if not math.isfinite(value) or value < minimum or (strict and value <= minimum):
        raise _Invalid(f"expected a number {'>' if strict else '≥'} {minimum:g}, got {value:g}")
    return value


def _integer(value: Any, *, minimum: int) -> int:
    if isinstance(value, float) and value.is_integer():
        value = int(value)
    if isinstance(value, bool) or not isinstance(value, int):
        raise _Invalid(f"expected a whole number, got {_show(value)}")
    if value < minimum:
        raise _Invalid(f"expected a whole number ≥ {minimum}, got {value}")
    return value


def _boolean(value: Any) -> bool:
    if not isinstance(value, bool):
        raise _Invalid(f"expected true or false, got {_show(value)}")
    return value


def _text(value: Any) -> str:
    if not isinstance(value, str):
        raise _Invalid(f"expected a string, got {_show(value)}")
    return value


def _rotations(value: Any) -> Rotations:
    """A list of degrees, ``"any"``, ``N`` (every 360/N), or the command line's text."""
    if isinstance(value, bool):
        raise _Invalid(f'expected a list of degrees, "any" or a whole number N, got {_show(value)}')
    if isinstance(value, list):
        for item in value:
            if isinstance(item, bool) or not isinstance(item, (int, float)) or not math.isfinite(item):
                raise _Invalid(f"expected angles in degrees, got {_show(item)} in the list")
    elif isinstance(value, int):
        if value < 0:
            raise _Invalid(f"N must be ≥ 0, got {value}")
    elif not isinstance(value, str):
        raise _Invalid(f'expected a list of degrees, "any" or a whole number N, got {_show(value)}')
    try:
        return Rotations.parse(value)
    except InputError as err:
        raise _Invalid(str(err).removeprefix("--rotations: ")) from None


def _order(value: Any) -> Order:
    if isinstance(value, Order):
        return value
    try:
        return Order(_text(value).lower())
    except ValueError:
        raise _Invalid(f"expected one of {', '.join(o.value for o in Order)}, got {_show(value)}") from None


def _layer(value: Any) -> str:
    value = _text(value)
    try:
        re.compile(value)
    except re.error as err:
        raise _Invalid(f"not a regular expression: {err}") from None
    return value


_OPTION_CHECKS = {
    "spacing": lambda v: _number(v),
    "margin": lambda v: _number(v),
    "rotations": _rotations,
    "mirror": _boolean,
    "sheets": lambda v: _integer(v, minimum=1),
    "part_in_part": _boolean,
    "time_limit": lambda v: _number(v, strict=True),
    "evaluations": lambda v: _integer(v, minimum=0),
    "seed": lambda v: _integer(v, minimum=0),
    "order": _order,
    "units": lambda v: _text(v).strip().lower(),
    "layer": _layer,
    "svg_dpi": lambda v: _number(v, strict=True),
}
assert set(_OPTION_CHECKS) == {f.name for f in fields(NestOptions)}, "every NestOption needs a job check"


def _show(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return repr(value)
    if isinstance(value, dict):
        return "a table"
    if isinstance(value, list):
        return "a list"
    return f"{value!r} ({type(value).__name__})"


class _Checker:
    """Validation with positions: ``fail(path, message)`` raises a JobError at ``path``'s line."""

    def __init__(self, text: str, file: Path) -> None:
        self.file = file
        self.lines = KeyLines(text)

    def line(self, path: tuple) -> int | None:
        return self.lines.lookup(path)

    def fail(self, path: tuple, message: str) -> "JobError":
        line = self.line(path)
        where = f"{self.file}:{line}" if line else str(self.file)
        return JobError(f"{where}: {_key_name(path)}: {message}")

    def check(self, path: tuple, fn, value):
        try:
            return fn(value)
        except _Invalid as err:
            raise self.fail(path, str(err)) from None

    def known(self, path: tuple, table: dict, keys: tuple[str, ...]) -> None:
        for key in table:
            if key not in keys:
                close = difflib.get_close_matches(key, keys, n=1)
                hint = f" (did you mean {close[0]!r}?)" if close else f" (known keys: {', '.join(keys)})"
                raise self.fail((*path, key), f"unknown key{hint}")


def _key_name(path: tuple) -> str:
    """``("parts", 1, "quantity")`` -> ``parts[2].quantity`` (entries counted from 1)."""
    out = ""
    for p in path:
        out += f"[{p + 1}]" if isinstance(p, int) else (f".{p}" if out else p)
    return out or "job"


def parse_job(text: str, path: str | Path) -> Job:
    """Validate the TOML ``text`` of the job file at ``path`` (paths resolve against its folder)."""
    path = Path(path)
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        message = str(err)
        at = re.search(r"\s*\(at line (\d+), column (\d+)\)$", message)
        if at:
            message = f"{path}:{at.group(1)}: not valid TOML: {message[:at.start()]} (column {at.group(2)})"
        else:
            message = f"{path}: not valid TOML: {message}"
        raise JobError(message) from None
    c = _Checker(text, path)
    folder = path.parent
    c.known((), data, _TOP_KEYS)

    # sheets ---------------------------------------------------------------
    if "sheet" in data and "sheets" in data:
        raise c.fail(("sheets",), "give either one [sheet] table or [[sheets]] tables, not both")
    if "sheet" in data:
        if not isinstance(data["sheet"], dict):
            raise c.fail(("sheet",), "expected a [sheet] table")
        sheet_tables = [(("sheet",), data["sheet"])]
    elif "sheets" in data:
        raw = data["sheets"]
        if not isinstance(raw, list) or not all(isinstance(t, dict) for t in raw):
            raise c.fail(("sheets",), "expected [[sheets]] tables")
        if not raw:
            raise c.fail(("sheets",), "needs at least one sheet")
        sheet_tables = [(("sheets", i), t) for i, t in enumerate(raw)]
    else:
        raise JobError(f"{path}: the job has no sheet: add a [sheet] table (source, size or strip_height)")
    sheets = tuple(_sheet(c, at, table, folder) for at, table in sheet_tables)

    # parts ----------------------------------------------------------------
    raw_parts = data.get("parts")
    if raw_parts is None:
        raise JobError(f"{path}: the job has no parts: add a [[parts]] table with a source")
    if not isinstance(raw_parts, list) or not all(isinstance(t, dict) for t in raw_parts):
        raise c.fail(("parts",), "expected [[parts]] tables, one per part file")
    if not raw_parts:
        raise c.fail(("parts",), "needs at least one part")
    parts = tuple(_part(c, ("parts", i), t, folder) for i, t in enumerate(raw_parts))

    # options --------------------------------------------------------------
    raw_options = data.get("options", {})
    if not isinstance(raw_options, dict):
        raise c.fail(("options",), "expected an [options] table")
    c.known(("options",), raw_options, _OPTION_KEYS)
    changes: dict[str, Any] = {}
    out = None
    for key, value in raw_options.items():
        at = ("options", key)
        if key == "out":
            out = folder / c.check(at, _text, value)
        else:
            changes[key] = c.check(at, _OPTION_CHECKS[key], value)
    return Job(path=path, sheets=sheets, parts=parts, options=NestOptions().with_changes(**changes), out=out)


def _sheet(c: _Checker, at: tuple, table: dict, folder: Path) -> SheetSpec:
    c.known(at, table, _SHEET_KEYS)
    given = [k for k in ("source", "size", "strip_height") if k in table]
    if len(given) != 1:
        what = "none" if not given else " and ".join(given)
        raise c.fail(at if not given else (*at, given[-1]),
                     f"give exactly one of source, size or strip_height (got {what})")
    line = c.line(at)
    count = c.check((*at, "count"), lambda v: _integer(v, minimum=1), table["count"]) if "count" in table else None
    key = given[0]
    value = table[key]
    if key == "size":
        def size(v):
            if not isinstance(v, list) or len(v) != 2:
                raise _Invalid(f"expected [width, height], got {_show(v)}")
            return [_number(x, strict=True) for x in v]

        w, h = c.check((*at, "size"), size, value)
        return SheetSpec(source=f"{w:g}x{h:g}", count=count, line=line)
    if key == "strip_height":
        h = c.check((*at, "strip_height"), lambda v: _number(v, strict=True), value)
        return SheetSpec(source=f"strip:{h:g}", count=count, line=line)
    source = c.check((*at, "source"), _text, value)
    try:
        spec = Sheet.parse_spec(source)
    except InputError as err:
        raise c.fail((*at, "source"), str(err)) from None
    if spec is not None:
        return SheetSpec(source=spec.source, count=count, line=line)
    file, copies = _existing(c, (*at, "source"), source, folder)
    if copies is not None:
        if count is not None:
            raise c.fail((*at, "count"), f"the source {source!r} already says {copies} copies")
        count = copies
    if not _folder_files(file):
        raise c.fail((*at, "source"), f"the folder {source!r} holds no {' or '.join(PART_SUFFIXES)} file")
    return SheetSpec(source=source, path=file, count=count, line=line)


def _part(c: _Checker, at: tuple, table: dict, folder: Path) -> PartSpec:
    c.known(at, table, _PART_KEYS)
    if "source" not in table:
        raise c.fail(at, "needs a source (a part file or a folder of them)")
    source = c.check((*at, "source"), _text, table["source"])
    file, copies = _existing(c, (*at, "source"), source, folder)
    quantity = c.check((*at, "quantity"), lambda v: _integer(v, minimum=1), table["quantity"]) if "quantity" in table else None
    if copies is not None:
        if quantity is not None:
            raise c.fail((*at, "quantity"), f"the source {source!r} already says {copies} copies")
        quantity = copies
    rotations = c.check((*at, "rotations"), _rotations, table["rotations"]) if "rotations" in table else None
    mirror = c.check((*at, "mirror"), _boolean, table["mirror"]) if "mirror" in table else None
    spec = PartSpec(source=source, path=file, quantity=quantity, rotations=rotations, mirror=mirror,
                    line=c.line(at))
    if not spec.files():
        raise c.fail((*at, "source"), f"the folder {source!r} holds no {' or '.join(PART_SUFFIXES)} file")
    return spec


_COPIES = re.compile(r"^(?P<path>.+):(?P<n>\d+)$")


def _existing(c: _Checker, at: tuple, source: str, folder: Path) -> tuple[Path, int | None]:
    """The file or folder ``source`` names (``x.dxf:3`` is x.dxf, 3 copies); it must exist."""
    if not source.strip():
        raise c.fail(at, "is empty")
    file = folder / Path(source).expanduser()
    if file.exists():
        return file, None
    m = _COPIES.match(source)
    if m and (folder / m.group("path")).exists():
        copies = int(m.group("n"))
        if copies < 1:
            raise c.fail(at, f"{source!r}: the number of copies must be ≥ 1")
        return folder / m.group("path"), copies
    raise c.fail(at, f"no such file or folder: {source!r} (looked for {file})")
