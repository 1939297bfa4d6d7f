"""``layout.json`` (INTERFACE.md): the model -> JSON, and a validating reader."""

from __future__ import annotations

import json
import math
from pathlib import Path

from ..errors import InputError
from ..model import Layout, SheetKind

__all__ = ["FORMAT", "VERSION", "layout_to_json", "dumps", "read_layout_json", "validate_layout"]

FORMAT = "polyplace.layout"
VERSION = 1


def _f(v) -> float:
    v = float(v)
    if not math.isfinite(v):
        raise InputError(f"layout.json: a number is not finite ({v})")
    return 0.0 if v == 0 else v


def _placement(p) -> dict:
    m = p.matrix
    return {
        "part": p.part.name,
        "source": p.part.source,
        "copy": int(p.copy),
        "x": _f(p.x),
        "y": _f(p.y),
        "angle_deg": _f(p.angle_deg),
        "mirrored": bool(p.mirrored),
        "matrix": [[_f(m[0][0]), _f(m[0][1]), _f(m[0][2])], [_f(m[1][0]), _f(m[1][1]), _f(m[1][2])]],
    }


def layout_to_json(layout: Layout) -> dict:
    """The ``layout.json`` document of a layout, exactly the keys of INTERFACE.md (plus sheet names)."""
    sheets = []
    for s in layout.sheets:
        d = {"index": int(s.index), "source": s.sheet.source, "name": s.sheet.name or s.sheet.source,
             "bounds": [_f(v) for v in s.bounds()]}
        if s.sheet.kind is SheetKind.STRIP:
            d["length"] = _f(s.length() or 0.0)
        d["utilization"] = _f(s.utilization())
        d["placements"] = [_placement(p) for p in s.placements]
        sheets.append(d)
    placed = sum(len(s.placements) for s in layout.sheets)
    options = dict(layout.options) if isinstance(layout.options, dict) else layout.options.to_json()
    return {
        "format": FORMAT,
        "version": VERSION,
        "units": layout.units,
        "options": options,
        "sheets": sheets,
        "unplaced": [{"part": u.part.name, "source": u.part.source, "copy": int(u.copy), "reason": u.reason}
                     for u in layout.unplaced],
        "stats": {
            "parts": placed + len(layout.unplaced),
            "placed": placed,
            "sheets": len([s for s in layout.sheets if s.placements]),
            "utilization": _f(layout.utilization()),
            "seconds": _f(layout.seconds),
            "evaluations": int(layout.evaluations),
        },
    }


def dumps(layout: Layout) -> str:
    return json.dumps(layout_to_json(layout), indent=2, allow_nan=False) + "\n"


# -- reading --------------------------------------------------------------------------

def _need(cond: bool, where: str, what: str) -> None:
    if not cond:
        raise InputError(f"{where}: {what}")


def _num(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def validate_layout(doc, label: str = "layout.json") -> dict:
    """Check a parsed layout document; InputError naming the key that is wrong."""
    _need(isinstance(doc, dict), label, "the document must be a JSON object")
    _need(doc.get("format") == FORMAT, f"{label}: format", f"must be {FORMAT!r}, got {doc.get('format')!r}")
    _need(doc.get("version") == VERSION, f"{label}: version", f"must be {VERSION}, got {doc.get('version')!r}")
    _need(isinstance(doc.get("units"), str), f"{label}: units", "must be a string")
    _need(isinstance(doc.get("options", {}), dict), f"{label}: options", "must be an object")
    _need(isinstance(doc.get("sheets"), list), f"{label}: sheets", "must be a list")
    for k, s in enumerate(doc["sheets"]):
        w = f"{label}: sheets[{k}]"
        _need(isinstance(s, dict), w, "must be an object")
        _need(isinstance(s.get("index"), int), f"{w}.index", "must be a whole number")
        _need(isinstance(s.get("source"), str), f"{w}.source", "must be a string")
        b = s.get("bounds")
        _need(isinstance(b, list) and len(b) == 4 and all(_num(v) for v in b), f"{w}.bounds",
              "must be [xmin, ymin, xmax, ymax]")
        if "length" in s:
            _need(_num(s["length"]), f"{w}.length", "must be a number")
        _need(_num(s.get("utilization", 0)), f"{w}.utilization", "must be a number")
        _need(isinstance(s.get("placements"), list), f"{w}.placements", "must be a list")
        for j, p in enumerate(s["placements"]):
            pw = f"{w}.placements[{j}]"
            _need(isinstance(p, dict), pw, "must be an object")
            _need(isinstance(p.get("part"), str), f"{pw}.part", "must be a string")
            _need(isinstance(p.get("source"), str), f"{pw}.source", "must be a string")
            _need(isinstance(p.get("copy"), int), f"{pw}.copy", "must be a whole number")
            for key in ("x", "y", "angle_deg"):
                _need(_num(p.get(key)), f"{pw}.{key}", "must be a number")
            _need(isinstance(p.get("mirrored"), bool), f"{pw}.mirrored", "must be true or false")
            m = p.get("matrix")
            _need(isinstance(m, list) and len(m) == 2 and all(isinstance(r, list) and len(r) == 3
                                                               and all(_num(v) for v in r) for r in m),
                  f"{pw}.matrix", "must be [[a, b, tx], [c, d, ty]]")
    _need(isinstance(doc.get("unplaced", []), list), f"{label}: unplaced", "must be a list")
    for k, u in enumerate(doc.get("unplaced", [])):
        uw = f"{label}: unplaced[{k}]"
        _need(isinstance(u, dict) and isinstance(u.get("part"), str) and isinstance(u.get("copy"), int),
              uw, "must be an object with part, source, copy, reason")
    st = doc.get("stats", {})
    _need(isinstance(st, dict), f"{label}: stats", "must be an object")
    for key in ("parts", "placed", "sheets"):
        if key in st:
            _need(isinstance(st[key], int), f"{label}: stats.{key}", "must be a whole number")
    return doc


def read_layout_json(path: str | Path) -> dict:
    """A ``layout.json`` file, read and validated."""
    path = Path(path)
    try:
        doc = json.loads(path.read_text(encoding="utf-8"))
    except OSError as err:
        raise InputError(f"{path}: cannot read the file ({err.strerror})") from None
    except (json.JSONDecodeError, UnicodeDecodeError) as err:
        raise InputError(f"{path}: not valid JSON ({err})") from None
    return validate_layout(doc, str(path))
