"""DXF in: model-space entities, blocks exploded, annotations skipped, units from the file's own bytes.

Facts this relies on (IO-NOTES.md): ``LWPolyline.vertices()`` drops bulges
(specs keep them); ezdxf invents a header with ``$INSUNITS = 6`` for files
that have none, so units are taken only when the file's bytes hold
``$INSUNITS``; ``virtual_entities()`` would decompose DIMENSIONs into LINEs,
so types are skipped before any INSERT is exploded, and entities on layer
``0`` inside a block take the layer of their INSERT.
"""

from __future__ import annotations

import contextlib
import logging
import re
from pathlib import Path

from ..errors import InputError
from .drawing import Drawing
from .native import Unsupported, non_finite, snapshot, specs_from_path
from .report import ReadReport
from .units import INSUNITS, normalize_units

__all__ = ["read_dxf", "SKIP_TYPES"]

#: entity types left out before blocks are exploded, with the reason reported
SKIP_TYPES: dict[str, str] = {
    **dict.fromkeys(("TEXT", "MTEXT", "ATTRIB", "ATTDEF", "SHAPE"), "text"),
    **dict.fromkeys(("DIMENSION", "ARC_DIMENSION", "LARGE_RADIAL_DIMENSION", "LEADER", "MLEADER",
                     "MULTILEADER", "TOLERANCE"), "annotation"),
    **dict.fromkeys(("XLINE", "RAY"), "construction line (infinite)"),
    "POINT": "point",
    **dict.fromkeys(("SOLID", "TRACE", "3DFACE", "MESH", "3DSOLID", "REGION", "BODY", "SURFACE",
                     "IMAGE", "WIPEOUT", "OLE2FRAME", "OLEFRAME", "VIEWPORT", "UNDERLAY", "PDFUNDERLAY",
                     "DWFUNDERLAY", "DGNUNDERLAY", "ACAD_TABLE", "HELIX", "LIGHT", "SUN"), "not cut geometry"),
}

_MAX_DEPTH = 16


def _one_line(err: BaseException) -> str:
    """An exception's text on one line (ezdxf quotes raw file lines, newlines included)."""
    return " ".join(f"{type(err).__name__}: {err}".split())


class _Captured(logging.Handler):
    """ezdxf's log records while a file is read: they become report warnings, not stray stderr lines."""

    def __init__(self) -> None:
        super().__init__(logging.WARNING)  # ezdxf's INFO chatter ("creating ACAD_COLOR …") is not for users
        self.messages: list[str] = []

    def emit(self, record: logging.LogRecord) -> None:
        try:
            self.messages.append(" ".join(record.getMessage().split()))
        except Exception:  # noqa: BLE001 - a log record that cannot format itself is dropped
            pass


@contextlib.contextmanager
def _capture_ezdxf_log():
    logger = logging.getLogger("ezdxf")
    handler = _Captured()
    propagate = logger.propagate
    logger.addHandler(handler)
    logger.propagate = False
    try:
        yield handler.messages
    finally:
        logger.removeHandler(handler)
        logger.propagate = propagate


def _load(path: Path, report: ReadReport):
    import ezdxf
    from ezdxf import recover

    try:
        return ezdxf.readfile(str(path))
    except IOError as err:
        raise InputError(f"{path}: cannot read the file ({_one_line(err)})") from None
    except Exception as first:  # noqa: BLE001 - any structure error: try the recover loader
        try:
            doc, auditor = recover.readfile(str(path))
        except Exception as err:  # noqa: BLE001
            raise InputError(f"{path}: not a readable DXF file ({_one_line(first)}; "
                             f"recover mode: {_one_line(err)})") from None
        fixes = len(auditor.fixes)
        report.repair(f"{path}: damaged file ({_one_line(first)}); read in recover mode, {fixes} fix(es)")
        if auditor.has_errors:
            report.warn(f"{path}: {len(auditor.errors)} unrecoverable error(s) left: "
                        + "; ".join(" ".join(str(e.message).split()) for e in auditor.errors[:3]))
        return doc


def _own_insunits(raw: bytes) -> bool:
    head = raw[: raw.find(b"ENDSEC")] if b"ENDSEC" in raw else raw
    return b"$INSUNITS" in head


def _units(path: Path, doc, raw: bytes, units: str | None, report: ReadReport) -> None:
    code = None
    if _own_insunits(raw):
        try:
            code = int(doc.header.get("$INSUNITS", 0))
        except (TypeError, ValueError):
            code = None
    if code in INSUNITS:
        report.units, report.units_source = INSUNITS[code], "$INSUNITS"
        if units is not None and normalize_units(units) != report.units:
            report.warn(f"{path}: the file declares {report.units} ($INSUNITS = {code}); --units {units} ignored")
        return
    said = "$INSUNITS = 0 (unitless)" if code == 0 else (
        f"$INSUNITS = {code}, not a length unit polyplace knows" if code is not None else "no $INSUNITS")
    if units is not None:
        report.units, report.units_source = normalize_units(units), "--units"
    else:
        report.units, report.units_source = "mm", "assumed"
        report.warn(f"{path}: {said}; assumed mm (give --units to change)")


class _Walker:
    def __init__(self, doc, drawing: Drawing, layer_re) -> None:
        self.doc = doc
        self.d = drawing
        self.r = drawing.report
        self.layer_re = layer_re
        self.used: set[str] = set()
        self.hatches = []

    def layer_ok(self, layer: str, insert: bool = False) -> bool:
        """Off and frozen layers hide everything; --layer picks the layers of cut entities, not of INSERTs."""
        if layer in self.r.layers_skipped and not (insert and self.r.layers_skipped[layer].startswith("not")):
            return False
        lay = self.doc.layers.get(layer) if self.doc.layers.has_entry(layer) else None
        why = None
        if lay is not None and lay.is_frozen():
            why = "frozen"
        elif lay is not None and lay.is_off():
            why = "off"
        elif self.layer_re is not None and not insert and not self.layer_re.fullmatch(layer):
            why = "not selected by --layer"
        if why:
            self.r.layers_skipped[layer] = why
            return False
        return True

    def walk(self, e, layer: str, where: str, depth: int, root: str = "") -> None:
        t = e.dxftype()
        try:
            own = str(e.dxf.get("layer", "0") or "0")
        except Exception:  # noqa: BLE001 - a damaged entity without the attribute at all
            own = "0"
        eff = layer if (own == "0" and layer) else own
        if t in SKIP_TYPES:
            self.r.skip(t, SKIP_TYPES[t])
            return
        if not self.layer_ok(eff, insert=(t == "INSERT")):
            self.r.skip(t, f"on layer {eff!r}, {self.r.layers_skipped[eff]}")
            return
        handle = e.dxf.get("handle") or ""
        label = f"{t}{' #' + handle if handle else ''}{where} on layer {eff!r}"
        if t == "INSERT":
            self.insert(e, eff, label, depth, root or handle)
            return
        if t == "HATCH":
            self.hatches.append((e, eff, label))
            return
        try:
            if t == "CIRCLE" and not float(e.dxf.get("radius", 0.0) or 0.0) > 0:
                self.r.skip(t, "zero radius")
                return
            s = snapshot(e)
        except Unsupported as err:
            self.r.skip(t, str(err))
            return
        except Exception as err:  # noqa: BLE001 - a damaged entity: reported, never a traceback
            self.r.skip(t, f"unreadable ({_one_line(err)})")
            return
        bad = non_finite(s)
        if bad:
            raise InputError(f"{self.d.path}: {label}: a coordinate is not a finite number ({bad})")
        s = s.with_attribs(layer=eff)
        s = type(s)(s.dxftype, s.attribs, s.points, s.control_points, s.knots, s.weights, s.fit_points,
                    f"{handle}{where}".strip())
        if self.d.add(s, label, eff, t):
            self.used.add(eff)

    def insert(self, e, layer: str, label: str, depth: int, root: str = "") -> None:
        if depth >= _MAX_DEPTH:
            raise InputError(f"{self.d.path}: INSERT #{root or '?'} on layer {layer!r}: blocks nested deeper than "
                             f"{_MAX_DEPTH} levels ({label}; a block that inserts itself?)")
        for a in getattr(e, "attribs", []):
            self.r.skip("ATTRIB", "text")
        inserts = list(e.multi_insert()) if e.mcount > 1 else [e]
        name = e.dxf.get("name", "?")
        for ins in inserts:
            try:
                children = list(ins.virtual_entities(skipped_entity_callback=self._skipped))
            except Exception as err:  # noqa: BLE001 - ezdxf raises on broken blocks
                raise InputError(f"{self.d.path}: {label}: cannot explode block {name!r} ({_one_line(err)})") from None
            for v in children:
                self.walk(v, layer, f" in block {name!r} (INSERT #{e.dxf.get('handle') or root or '?'})", depth + 1,
                          root)

    def _skipped(self, entity, reason: str) -> None:
        self.r.skip(entity.dxftype(), f"cannot transform inside a block ({reason})")

    def add_hatches(self) -> None:
        from ezdxf.path import from_hatch_boundary_path

        for h, layer, label in self.hatches:
            ocs = h.ocs()
            elevation = float(h.dxf.elevation[2]) if h.dxf.hasattr("elevation") else 0.0
            for k, bp in enumerate(h.paths):
                if bp.path_type_flags & 8:  # a text box: not a boundary anyone cuts
                    self.r.skip("HATCH text box", "annotation")
                    continue
                tag = f"{h.dxf.get('handle')}.{k}"
                try:
                    specs = _hatch_specs(bp, layer, tag) if _upright(h) else None
                    if specs is None:  # a tilted or mirrored hatch: through ezdxf's path (arcs as Béziers)
                        specs = specs_from_path(from_hatch_boundary_path(bp, ocs, elevation), {"layer": layer}, tag)
                except Exception as err:  # noqa: BLE001
                    self.r.skip("HATCH", f"unreadable boundary ({err})")
                    continue
                if specs and self.d.add_group(specs, f"{label} boundary {k + 1}", layer, "HATCH", True):
                    self.used.add(layer)


def _upright(h) -> bool:
    ext = h.dxf.get("extrusion", (0.0, 0.0, 1.0))
    return abs(ext[0]) < 1e-12 and abs(ext[1]) < 1e-12 and ext[2] > 0


def _hatch_specs(bp, layer: str, tag: str):
    """The exact entities of one boundary path of an upright HATCH (arcs stay arcs), or None."""
    from ezdxf.entities.boundary_paths import BoundaryPathType, EdgeType

    from .native import spec

    at = {"layer": layer}
    if bp.type == BoundaryPathType.POLYLINE:
        pts = [(float(v[0]), float(v[1]), 0.0, 0.0, float(v[2]) if len(v) > 2 else 0.0) for v in bp.vertices]
        return [spec("LWPOLYLINE", tag, points=pts, flags=1, **at)]
    out = []
    for e in bp.edges:
        if e.type == EdgeType.LINE:
            out.append(spec("LINE", tag, start=(e.start[0], e.start[1], 0.0), end=(e.end[0], e.end[1], 0.0), **at))
        elif e.type == EdgeType.ARC:
            a = e.construction_tool()
            out.append(spec("ARC", tag, center=(a.center[0], a.center[1], 0.0), radius=a.radius,
                            start_angle=a.start_angle, end_angle=a.end_angle, **at))
        elif e.type == EdgeType.ELLIPSE:
            el = e.construction_tool()
            out.append(spec("ELLIPSE", tag, center=(el.center[0], el.center[1], 0.0),
                            major_axis=(el.major_axis[0], el.major_axis[1], 0.0), ratio=el.ratio,
                            start_param=el.start_param, end_param=el.end_param, **at))
        elif e.type == EdgeType.SPLINE:
            b = e.construction_tool()
            out.append(spec("SPLINE", tag, degree=b.degree, flags=8, control_points=list(b.control_points),
                            knots=list(b.knots()), weights=list(b.weights()), **at))
        else:
            return None
    return out


def read_dxf(path: str | Path, *, units: str | None = None, layer: str | None = None) -> Drawing:
    """The model-space curves of a DXF file, in the file's frame and units."""
    path = Path(path)
    report = ReadReport(str(path), format="dxf")
    try:
        raw = path.read_bytes()
    except OSError as err:
        raise InputError(f"{path}: cannot read the file ({err.strerror})") from None
    with _capture_ezdxf_log() as log:
        doc = _load(path, report)
        _units(path, doc, raw, units, report)
        d = _walk_all(path, doc, report, layer)
    for msg in dict.fromkeys(log):
        report.warn(f"{path}: ezdxf: {msg}")
    return d


def _walk_all(path: Path, doc, report: ReadReport, layer: str | None) -> Drawing:
    try:
        layer_re = re.compile(layer, re.IGNORECASE) if layer else None
    except re.error as err:
        raise InputError(f"--layer {layer!r}: not a regular expression ({err})") from None
    d = Drawing(str(path), report)
    w = _Walker(doc, d, layer_re)
    for e in doc.modelspace():
        w.walk(e, "", "", 0)
    w.add_hatches()
    paper = sum(len(lay) for lay in doc.layouts if not lay.is_modelspace)
    if paper:
        report.skip("paper space", "only model space is read", paper)
    report.layers_used = sorted(w.used)
    return d
