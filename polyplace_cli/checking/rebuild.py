"""Rebuild a layout from layout.json alone: sheets from their sources, parts from their files.

Every placed part is read again from its source file (a path relative to the
layout.json's folder first, then as given) and mapped by its ``matrix``,
which takes the part *as drawn in its file, in the file's units* to sheet
coordinates (INTERFACE.md). Nothing the nesting computed is trusted except
what layout.json states.
"""

from __future__ import annotations

import json
import math
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import shapely

from ..errors import InputError
from ..geometry import Shape, Tolerance
from ..model import Sheet, SheetKind
from .kernel import PlacedPart, SheetRegion
from .report import PartRef

__all__ = ["LoadedLayout", "load_layout", "Rebuilder"]


@dataclass
class LoadedLayout:
    data: dict
    base_dir: Path
    label: str  # how messages name the layout


def load_layout(layout: str | Path | dict, base_dir: str | Path | None = None) -> LoadedLayout:
    """Read and validate the top of a layout.json (path or already-parsed dict)."""
    if isinstance(layout, dict):
        data, label = layout, "layout"
        base = Path(base_dir) if base_dir is not None else Path.cwd()
    else:
        path = Path(layout)
        if path.is_dir() and (path / "layout.json").is_file():  # `polyplace check nest-out`
            path = path / "layout.json"
        label = str(path)
        try:
            text = path.read_text(encoding="utf-8")
        except FileNotFoundError:
            raise InputError(f"{path}: no such file") from None
        except IsADirectoryError:
            raise InputError(f"{path}: is a folder without a layout.json") from None
        except (OSError, UnicodeDecodeError) as err:
            raise InputError(f"{path}: cannot read: {err}") from None
        try:
            data = json.loads(text)
        except json.JSONDecodeError as err:
            raise InputError(f"{path}: not valid JSON: {err.msg} at line {err.lineno} column {err.colno}") from None
        base = Path(base_dir) if base_dir is not None else path.resolve().parent
    if not isinstance(data, dict):
        raise InputError(f"{label}: a layout is a JSON object, got {type(data).__name__}")
    if data.get("format") != "polyplace.layout":
        raise InputError(f"{label}: not a polyplace layout (format is {data.get('format')!r}, "
                         "expected 'polyplace.layout')")
    if data.get("version") != 1:
        raise InputError(f"{label}: layout version {data.get('version')!r} is not supported (expected 1)")
    if not isinstance(data.get("sheets"), list):
        raise InputError(f"{label}: 'sheets' must be a list")
    return LoadedLayout(data=data, base_dir=base, label=label)


def _num(label: str, where: str, v: Any) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
        raise InputError(f"{label}: {where} must be a finite number, got {v!r}")
    return float(v)


def _matrix(label: str, where: str, m: Any) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
    if not (isinstance(m, (list, tuple)) and len(m) == 2
            and all(isinstance(r, (list, tuple)) and len(r) == 3 for r in m)):
        raise InputError(f"{label}: {where}.matrix must be [[a, b, tx], [c, d, ty]], got {m!r}")
    (a, b, tx), (c, d, ty) = ([_num(label, f"{where}.matrix", v) for v in r] for r in m)
    if abs(a * d - b * c) == 0:
        raise InputError(f"{label}: {where}.matrix is singular: {m!r}")
    return (a, b, tx), (c, d, ty)


class Rebuilder:
    """Reads sheets and part files once each and rebuilds placed geometry."""

    def __init__(self, loaded: LoadedLayout):
        self.loaded = loaded
        self.label = loaded.label
        data = loaded.data
        self.units = str(data.get("units") or "mm")
        opts = data.get("options") or {}
        if not isinstance(opts, dict):
            raise InputError(f"{self.label}: 'options' must be an object")
        self.options = opts
        self._parts: dict[str, dict[str, Any]] = {}
        self._sheets: dict[str, list[Sheet]] = {}
        self._resolved: dict[str, Path] = {}
        # per part (by id): its polygon in its file's frame and units, radius, unit scale
        self._templates: dict[int, tuple[shapely.Polygon, float, float]] = {}

    # -- options ---------------------------------------------------------------
    def option(self, name: str, default: float) -> float:
        v = self.options.get(name, default)
        if v is None:
            return default
        return _num(self.label, f"options.{name}", v)

    @property
    def part_in_part(self) -> bool:
        v = self.options.get("part_in_part", True)
        return True if v is None else bool(v)

    # -- files -------------------------------------------------------------------
    def resolve(self, source: str, where: str) -> Path:
        """A source path: relative to the layout's folder first, then as given."""
        if not isinstance(source, str) or not source:
            raise InputError(f"{self.label}: {where}.source must be a path, got {source!r}")
        if source in self._resolved:
            return self._resolved[source]
        for cand in (self.loaded.base_dir / source, Path(source)):
            if cand.is_file():
                self._resolved[source] = cand
                return cand
        raise InputError(f"{self.label}: {where}: source file {source!r} not found "
                         f"(looked in {self.loaded.base_dir} and as given)")

    def _read_kw(self) -> dict[str, Any]:
        """The reading options the layout was made with, so files read as they were then."""
        kw: dict[str, Any] = {"target_units": self.units}
        for key in ("units", "layer", "svg_dpi", "chord"):
            if self.options.get(key) is not None:
                kw[key] = self.options[key]
        return kw

    def _read_parts(self, path: Path):
        key = str(path)
        if key not in self._parts:
            from ..io import read_parts

            self._parts[key] = {p.name: p for p in read_parts(path, **self._read_kw())}
        return self._parts[key]

    # -- sheets ------------------------------------------------------------------
    def sheet_region(self, k: int, entry: dict, placed: list[PlacedPart]) -> SheetRegion:
        where = f"sheets[{k}]"
        if not isinstance(entry, dict):
            raise InputError(f"{self.label}: {where} must be an object")
        index = int(entry.get("index", k + 1))
        source = entry.get("source")
        if not isinstance(source, str) or not source:
            raise InputError(f"{self.label}: {where}.source must be a sheet: a file, WIDTHxHEIGHT or strip:HEIGHT")
        raw_bounds = entry.get("bounds")
        bounds = None
        if raw_bounds is not None:
            if not (isinstance(raw_bounds, list) and len(raw_bounds) == 4):
                raise InputError(f"{self.label}: {where}.bounds must be [xmin, ymin, xmax, ymax]")
            bounds = [_num(self.label, f"{where}.bounds", v) for v in raw_bounds]
        spec = Sheet.parse_spec(source)
        if spec is not None and spec.kind is SheetKind.STRIP:
            return self._strip(index, where, spec, entry, bounds, placed)
        if spec is not None:
            shape = spec.shape
        else:
            shape = self._file_sheet(where, source, bounds, entry.get("name"))
        poly = shape.to_shapely()
        outer = shapely.Polygon(poly.exterior)
        holes = shapely.union_all([shapely.Polygon(r) for r in poly.interiors]) if poly.interiors \
            else shapely.MultiPolygon()
        b = bounds if bounds is not None else list(shape.bounds)
        tol = Tolerance.for_bounds(b, shape.bounds)
        return SheetRegion(index=index, region=poly, outer=outer, holes=holes,
                           edges=shapely.MultiLineString([poly.exterior, *poly.interiors]), tol=tol)

    def _strip(self, index, where, spec: Sheet, entry, bounds, placed) -> SheetRegion:
        h = float(spec.strip_height)
        x0, y0 = (bounds[0], bounds[1]) if bounds is not None else (0.0, 0.0)
        length = entry.get("length")
        length = _num(self.label, f"{where}.length", length) if length is not None else None
        if bounds is not None and abs((bounds[3] - bounds[1]) - h) > 1e-9 * max(h, 1.0):
            raise InputError(f"{self.label}: {where}: bounds {bounds} disagree with the strip height {h:g}")
        xs = [x0 + (length or 0.0)]
        if bounds is not None:
            xs.append(bounds[2])
        if placed:
            xs.append(float(shapely.bounds(np.array([p.shape for p in placed], dtype=object))[:, 2].max()))
        far = max(xs) + h + 1.0  # the open end: far enough never to matter
        tol = Tolerance.for_bounds(bounds if bounds is not None else [x0, y0, x0 + (length or 0.0), y0 + h])
        rect = shapely.box(x0, y0, far, y0 + h)
        edges = shapely.LineString([(far, y0), (x0, y0), (x0, y0 + h), (far, y0 + h)])
        return SheetRegion(index=index, region=rect, outer=rect, holes=shapely.MultiPolygon(), edges=edges,
                           tol=tol, strip_length=length, strip_xmin=x0)

    def _file_sheet(self, where: str, source: str, bounds, name=None) -> Shape:
        src = source
        try:
            path = self.resolve(src, where)
        except InputError:
            m = re.fullmatch(r"(.*):(\d+)", source)  # remnant.dxf:3 — a count
            if not m:
                raise
            path = self.resolve(m.group(1), where)
        key = str(path.resolve())
        if key not in self._sheets:
            from ..io import read_sheets

            self._sheets[key] = list(read_sheets(path, **self._read_kw()))
        sheets = [s for s in self._sheets[key] if s.shape is not None]
        if not sheets:
            raise InputError(f"{self.label}: {where}: {path} holds no sheet outline")
        named = [s for s in sheets if name and s.name == name]
        if len(named) == 1:  # a file of several sheets names them <stem>, <stem>#2, ...
            return named[0].shape
        shapes = [s.shape for s in sheets]
        if bounds is None or len(shapes) == 1:
            return shapes[0]
        # a file of several sheets: the one whose bounds the layout states
        err = [max(abs(a - b) for a, b in zip(s.bounds, bounds)) for s in shapes]
        best = int(np.argmin(err))
        scale = max(bounds[2] - bounds[0], bounds[3] - bounds[1], 1.0)
        if err[best] > 1e-6 * scale:
            raise InputError(f"{self.label}: {where}: no sheet in {path} has the bounds {bounds}")
        return shapes[best]

    # -- parts -------------------------------------------------------------------
    def placed_parts(self, k: int, entry: dict) -> tuple[list[PlacedPart], list[tuple[PartRef, float, tuple]]]:
        """The placed polygons of sheet entry ``k``, and each matrix's deviation from what
        the placement's ``x, y, angle_deg, mirrored`` and the units say (ref, length, point).

        Placements are validated one by one; the transforms and deviations are done
        per part type, vectorized (a copy of the part's polygon per placement, its
        coordinates set at once).
        """
        where_s = f"sheets[{k}]"
        pls = entry.get("placements", [])
        if not isinstance(pls, list):
            raise InputError(f"{self.label}: {where_s}.placements must be a list")
        n = len(pls)
        refs: list[PartRef] = []
        kinds: list[int] = []  # template id per placement
        mats = np.empty((n, 2, 3))
        stated = np.full((n, 4), np.nan)  # x, y, angle (rad), mirror sign
        for i, pl in enumerate(pls):
            where = f"{where_s}.placements[{i}]"
            if not isinstance(pl, dict):
                raise InputError(f"{self.label}: {where} must be an object")
            name = pl.get("part")
            if not isinstance(name, str):
                raise InputError(f"{self.label}: {where}.part must be the part's name, got {name!r}")
            copy = pl.get("copy", 1)
            if isinstance(copy, bool) or not isinstance(copy, int):
                raise InputError(f"{self.label}: {where}.copy must be an integer, got {copy!r}")
            if "matrix" not in pl:
                raise InputError(f"{self.label}: {where} has no 'matrix'")
            m = pl["matrix"]
            if not (type(m) in (list, tuple) and len(m) == 2 and type(m[0]) in (list, tuple)
                    and type(m[1]) in (list, tuple) and len(m[0]) == 3 and len(m[1]) == 3
                    and all(type(v) in (int, float) for v in m[0]) and all(type(v) in (int, float) for v in m[1])):
                _matrix(self.label, where, m)  # raises, naming what is wrong
            mats[i] = m
            path = self.resolve(pl.get("source"), where)
            parts = self._read_parts(path)
            part = parts.get(name)
            if part is None:
                raise InputError(f"{self.label}: {where}: {path} holds no part named {name!r} "
                                 f"(it holds {', '.join(sorted(parts)) or 'nothing'})")
            refs.append(PartRef(name=name, copy=copy, source=str(pl.get("source"))))
            if id(part) not in self._templates:
                poly = _file_units(part)
                radius = float(np.sqrt((shapely.get_coordinates(poly) ** 2).sum(axis=1)).max())
                self._templates[id(part)] = (poly, radius, float(part.unit_scale) or 1.0)
            kinds.append(id(part))
            x, y, ang = pl.get("x"), pl.get("y"), pl.get("angle_deg")
            if all(type(v) in (int, float) for v in (x, y, ang)):
                stated[i] = (x, y, math.radians(ang), -1.0 if pl.get("mirrored") else 1.0)
        if n == 0:
            return [], []
        if not np.isfinite(mats).all():
            i = int(np.flatnonzero(~np.isfinite(mats).all(axis=(1, 2)))[0])
            raise InputError(f"{self.label}: {where_s}.placements[{i}].matrix must hold finite numbers")
        det = mats[:, 0, 0] * mats[:, 1, 1] - mats[:, 0, 1] * mats[:, 1, 0]
        if (det == 0).any():
            i = int(np.flatnonzero(det == 0)[0])
            raise InputError(f"{self.label}: {where_s}.placements[{i}].matrix is singular: {pls[i]['matrix']!r}")
        kinds_a = np.array(kinds)
        shapes = np.empty(n, dtype=object)
        radius = np.empty(n)
        scale = np.empty(n)
        for tid in dict.fromkeys(kinds):
            idx = np.flatnonzero(kinds_a == tid)
            poly, r, s = self._templates[tid]
            shapes[idx] = _apply_many(mats[idx], poly)
            radius[idx], scale[idx] = r, s
        dev = _deviations(mats, stated, radius, scale)
        out = [PlacedPart(ref=refs[i], shape=shapes[i]) for i in range(n)]
        deviations = [(refs[i], float(dev[i]), (float(mats[i, 0, 2]), float(mats[i, 1, 2])))
                      for i in np.flatnonzero(np.isfinite(dev))]
        return out, deviations


def _file_units(part) -> shapely.Polygon:
    """The part's nesting polygon as drawn in its file, in the file's units."""
    s = float(part.unit_scale) or 1.0
    shape = part.shape
    if s != 1.0:
        shape = shape.transformed(((1.0 / s, 0.0, 0.0), (0.0, 1.0 / s, 0.0)))
    return shape.to_shapely()


def _apply_many(mats: np.ndarray, poly) -> np.ndarray:
    """``poly`` mapped by each 2x3 matrix of ``mats``: one new polygon per matrix."""
    xy = shapely.get_coordinates(poly)
    moved = np.einsum("mij,kj->mki", mats[:, :, :2], xy) + mats[:, None, :, 2]
    same = np.empty(len(mats), dtype=object)
    same[:] = [poly] * len(mats)
    # transform copies the geometries and hands it their coordinates in this order
    return shapely.transform(same, lambda _xy: moved.reshape(-1, 2))


def _deviations(mats: np.ndarray, stated: np.ndarray, radius: np.ndarray, scale: np.ndarray) -> np.ndarray:
    """How far (layout units, bounded at the part's farthest vertex) each matrix moves a
    point from where its ``x, y, angle_deg, mirrored`` and the unit scale put it; NaN
    where the placement does not state them."""
    x, y, ang, mir = stated.T
    c, sn = np.cos(ang), np.sin(ang)
    a, b, tx = mats[:, 0, 0], mats[:, 0, 1], mats[:, 0, 2]
    cc, d, ty = mats[:, 1, 0], mats[:, 1, 1], mats[:, 1, 2]
    lin = np.maximum(np.abs(a - c * mir * scale) + np.abs(b + sn * scale),
                     np.abs(cc - sn * mir * scale) + np.abs(d - c * scale))
    return lin * radius + np.maximum(np.abs(tx - x), np.abs(ty - y))
