"""Writers: layout.json as INTERFACE.md gives it; DXF and SVG round trips through independent readers."""

from __future__ import annotations

import json
import math
import os

import ezdxf
import numpy as np
import pytest
import shapely
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from polyplace_cli.errors import InputError
from polyplace_cli.geometry import apply_matrix
from polyplace_cli.io import read_file, read_layout_json, read_parts, read_sheets, write_layout
from polyplace_cli.model import Layout, Placement, Sheet, SheetLayout, Unplaced

#: hypothesis runs the same examples every time (a CI run never depends on luck)
FIXED = dict(deadline=None, derandomize=True, suppress_health_check=[HealthCheck.function_scoped_fixture])


@pytest.fixture
def parts(tmp_path):
    """A mm part with a bulge, a circle, an arc chain and a spline; an inch part."""
    doc = ezdxf.new("R2000")
    doc.header["$INSUNITS"] = 4
    doc.layers.add("CUT")
    doc.layers.add("INNER")
    msp = doc.modelspace()
    msp.add_lwpolyline([(0, 0, 0), (80, 0, 0.4), (80, 40, 0), (0, 40, 0)], format="xyb", close=True,
                       dxfattribs={"layer": "CUT"})
    msp.add_circle((20, 20), 8, dxfattribs={"layer": "INNER"})
    msp.add_arc((55, 20), 6, 0, 180, dxfattribs={"layer": "INNER"})
    msp.add_arc((55, 20), 6, 180, 360, dxfattribs={"layer": "INNER"})
    msp.add_spline([(100, 0), (130, 10), (140, 40), (110, 45), (100, 0)], dxfattribs={"layer": "CUT"})
    doc.saveas(tmp_path / "mm.dxf")
    inch = ezdxf.new("R2000")
    inch.header["$INSUNITS"] = 1
    inch.modelspace().add_lwpolyline([(0, 0), (2, 0), (2, 1), (0, 1)], close=True)
    inch.saveas(tmp_path / "inch.dxf")
    a, b = read_parts(tmp_path / "mm.dxf")
    [c] = read_parts(tmp_path / "inch.dxf", target_units="mm")
    return a, b, c


def layout_of(parts):
    a, b, c = parts
    sheet = Sheet.parse_spec("1000x600")
    places = [
        Placement(a, 1, 100, 100, 0.0),
        Placement(a, 2, 400, 300, math.radians(90), mirrored=True),
        Placement(b, 1, 600, 100, math.radians(33.3)),
        Placement(c, 1, 800, 400, math.radians(180)),
    ]
    lay = Layout(units="mm", sheets=[SheetLayout(1, sheet, places)], options={"seed": 0, "spacing": 2.0},
                 unplaced=[Unplaced(c, 2, "no room left on the sheets")], seconds=1.5)
    return lay


def test_layout_json_is_the_interface(parts, tmp_path):
    lay = layout_of(parts)
    written = write_layout(lay, tmp_path / "out")
    assert [p.name for p in written] == ["layout.json", "sheet-1.dxf", "sheet-1.svg"]
    doc = json.loads((tmp_path / "out" / "layout.json").read_text())
    assert doc["format"] == "polyplace.layout" and doc["version"] == 1 and doc["units"] == "mm"
    assert doc["options"] == {"seed": 0, "spacing": 2.0}
    [s] = doc["sheets"]
    assert s["index"] == 1 and s["source"] == "1000x600" and s["bounds"] == [0, 0, 1000, 600]
    assert "length" not in s
    assert s["utilization"] == pytest.approx(sum(p.part.area for p in lay.placements) / 600000)
    p = s["placements"][1]
    assert set(p) == {"part", "source", "copy", "x", "y", "angle_deg", "mirrored", "matrix"}
    assert (p["part"], p["copy"], p["angle_deg"], p["mirrored"]) == ("mm", 2, 90.0, True)
    assert np.allclose(p["matrix"], [[0, -1, 400], [-1, 0, 300]], atol=1e-12)
    inch = s["placements"][3]
    assert inch["matrix"][0][0] == pytest.approx(-25.4)  # the unit scale is folded in
    assert doc["unplaced"] == [{"part": "inch", "source": str(parts[2].source), "copy": 2,
                                "reason": "no room left on the sheets"}]
    assert doc["stats"]["parts"] == 5 and doc["stats"]["placed"] == 4 and doc["stats"]["sheets"] == 1
    assert read_layout_json(tmp_path / "out" / "layout.json") == doc


def _key_points(e) -> np.ndarray:
    t = e.dxftype()
    if t == "CIRCLE":
        c = e.dxf.center
        return np.array([[c.x, c.y], [c.x + e.dxf.radius, c.y]])
    if t == "ARC":
        return np.array([[v.x, v.y] for v in (e.dxf.center, e.start_point, e.end_point)])
    if t == "LWPOLYLINE":
        return np.array([[x, y] for x, y, *_ in e.get_points("xy")])
    if t == "SPLINE":
        return np.array([[v[0], v[1]] for v in e.control_points] or [[v[0], v[1]] for v in e.fit_points])
    raise AssertionError(t)


def test_dxf_round_trip_through_ezdxf(parts, tmp_path):
    lay = layout_of(parts)
    write_layout(lay, tmp_path)
    doc = ezdxf.readfile(tmp_path / "sheet-1.dxf")
    assert doc.dxfversion == "AC1015" and doc.header["$INSUNITS"] == 4 and doc.header["$MEASUREMENT"] == 1
    msp = doc.modelspace()
    sheet = [e for e in msp if e.dxf.layer == "SHEET"]
    assert len(sheet) == 1 and sheet[0].dxftype() == "LWPOLYLINE"
    inserts = [e for e in msp if e.dxftype() == "INSERT"]
    assert len(inserts) == len(lay.placements)
    assert len({i.dxf.name for i in inserts}) == 3  # one block per part
    blk = doc.blocks.get(inserts[0].dxf.name)
    assert sorted(e.dxftype() for e in blk) == ["ARC", "ARC", "CIRCLE", "LWPOLYLINE"]  # arcs still arcs
    assert {e.dxf.layer for e in blk} == {"CUT", "INNER"}
    assert max(abs(b) for *_, b in next(e for e in blk if e.dxftype() == "LWPOLYLINE").get_points("xyb")) == 0.4
    size = 1000.0
    for ins, p in zip(inserts, lay.placements):
        assert ins.dxf.rotation == pytest.approx(p.angle_deg)
        assert ins.dxf.xscale == pytest.approx(-p.part.unit_scale if p.mirrored else p.part.unit_scale)
        originals = {s.label: s for s in p.part.native.entities}
        got = list(ins.virtual_entities())
        assert len(got) == len(originals)
        from polyplace_cli.io.native import build_entity

        for e, s in zip(got, p.part.native.entities):
            want = apply_matrix(p.matrix, _key_points(build_entity(s)))
            if p.mirrored and e.dxftype() != "SPLINE":
                from ezdxf import upright

                upright.upright(e)  # a mirrored insert gives entities in a flipped OCS
            have = _key_points(e) if e.dxftype() != "ARC" or not p.mirrored else None
            if have is None:  # a mirrored arc runs the other way: compare the sets of points
                have = _key_points(e)
                assert np.allclose(sorted(map(tuple, have)), sorted(map(tuple, want)), atol=1e-6 * size)
            else:
                if e.dxftype() == "CIRCLE":
                    have = np.array([[e.dxf.center.x, e.dxf.center.y]])
                    want = want[:1]
                assert np.allclose(have, want, atol=1e-6 * size)


def test_read_back_gives_the_placed_parts(parts, tmp_path):
    """Our own reader on the written DXF and SVG: each part where the matrix says, same area."""
    lay = layout_of(parts)
    write_layout(lay, tmp_path)
    placed = [p.part.outline.transformed(p.layout_matrix) for p in lay.placements]
    for name in ("sheet-1.dxf", "sheet-1.svg"):
        fc = read_file(tmp_path / name)
        assert any("sheet frame" in w for w in fc.report.repairs)
        assert len(fc.parts) == len(placed), name
        for want, p in zip(placed, sorted(lay.placements, key=lambda q: 0)):
            match = min(fc.parts, key=lambda q: shapely.Polygon(q.outline.outer).centroid.distance(
                shapely.Polygon(want.outer).centroid))
            assert match.area == pytest.approx(p.part.area, rel=1e-6), name
            assert match.outline.bounds == pytest.approx(want.bounds, abs=1e-6 * 1000 + 0.03), name


def test_exploded_dxf_keeps_arcs_upright(parts, tmp_path):
    lay = layout_of(parts)
    write_layout(lay, tmp_path, dxf_explode=True)
    msp = ezdxf.readfile(tmp_path / "sheet-1.dxf").modelspace()
    assert not [e for e in msp if e.dxftype() == "INSERT"]
    arcs = [e for e in msp if e.dxftype() in ("ARC", "CIRCLE")]
    assert arcs and all(e.dxf.extrusion.z > 0 for e in arcs)
    fc = read_file(tmp_path / "sheet-1.dxf")
    assert sorted(round(p.area, 6) for p in fc.parts) == sorted(round(p.part.area, 6) for p in lay.placements)


def test_svg_has_physical_size_and_a_group_per_placement(parts, tmp_path):
    lay = layout_of(parts)
    write_layout(lay, tmp_path)
    text = (tmp_path / "sheet-1.svg").read_text()
    assert 'width="1000mm" height="600mm" viewBox="0 0 1000 600"' in text
    assert text.count('class="placement"') == 4 and text.count('class="sheet"') == 1
    assert 'transform="matrix(1 0 0 -1 0 600)"' in text  # the one flip


def test_never_over_an_input_and_all_or_nothing(parts, tmp_path):
    lay = layout_of(parts)
    # a part file named like an output in the output folder
    victim = tmp_path / "sheet-1.dxf"
    victim.write_text("precious")
    a = parts[0].with_changes(source=str(victim))
    lay.sheets[0].placements[0] = Placement(a, 1, 100, 100)
    with pytest.raises(InputError, match="refusing to overwrite an input file"):
        write_layout(lay, tmp_path)
    assert victim.read_text() == "precious" and not (tmp_path / "layout.json").exists()
    assert not [f for f in os.listdir(tmp_path) if f.endswith(".tmp")]


def test_strip_layout_reports_length(parts, tmp_path):
    a = parts[0]
    strip = Sheet.parse_spec("strip:100")
    lay = Layout(units="mm", sheets=[SheetLayout(1, strip, [Placement(a, 1, 0, 0), Placement(a, 2, 200, 0)])])
    write_layout(lay, tmp_path)
    s = read_layout_json(tmp_path / "layout.json")["sheets"][0]
    assert s["length"] == pytest.approx(a.shape.bounds[2] + 200)
    assert s["bounds"] == pytest.approx([0, 0, s["length"], 100])


def test_file_sheet_outline_keeps_its_arcs(tmp_path, parts):
    doc = ezdxf.new("R2000")
    doc.header["$INSUNITS"] = 4
    msp = doc.modelspace()
    msp.add_lwpolyline([(0, 0), (600, 0), (600, 400), (0, 400)], close=True)
    msp.add_circle((450, 250), 30)
    doc.saveas(tmp_path / "sheet.dxf")
    [sheet] = read_sheets(tmp_path / "sheet.dxf")
    lay = Layout(units="mm", sheets=[SheetLayout(1, sheet, [Placement(parts[0], 1, 10, 10)])])
    write_layout(lay, tmp_path / "o")
    out = ezdxf.readfile(tmp_path / "o" / "sheet-1.dxf").modelspace()
    assert sorted(e.dxftype() for e in out if e.dxf.layer == "SHEET") == ["CIRCLE", "LWPOLYLINE"]


@pytest.mark.parametrize("edit, match", [
    pytest.param(lambda d: d.update(format="x"), "format", id="format"),
    pytest.param(lambda d: d["sheets"][0]["placements"][0].update(matrix=[[1, 0]]), r"placements\[0\]\.matrix",
                 id="matrix"),
    pytest.param(lambda d: d["sheets"][0].update(bounds=[0, 0]), r"sheets\[0\]\.bounds", id="bounds"),
    pytest.param(lambda d: d["sheets"][0]["placements"][0].update(mirrored="no"), "mirrored", id="mirrored"),
])
def test_read_layout_json_names_the_wrong_key(parts, tmp_path, edit, match):
    write_layout(layout_of(parts), tmp_path)
    doc = json.loads((tmp_path / "layout.json").read_text())
    edit(doc)
    (tmp_path / "bad.json").write_text(json.dumps(doc))
    with pytest.raises(InputError, match=match):
        read_layout_json(tmp_path / "bad.json")


def test_svg_part_round_trip_keeps_its_orientation(tmp_path):
    """An SVG part (y-down file, y-up frame) written into a sheet SVG looks the same way up."""
    (tmp_path / "flag.svg").write_text(
        '<svg xmlns="http://www.w3.org/2000/svg" width="100mm" height="100mm" viewBox="0 0 100 100">'
        '<path d="M 10 10 L 60 10 L 60 30 L 30 30 L 30 90 L 10 90 Z" fill="none" stroke="#000"/>'
        '<circle cx="45" cy="20" r="5" fill="none" stroke="#000"/></svg>')
    [flag] = read_parts(tmp_path / "flag.svg")
    assert flag.shape.bounds == pytest.approx((10, 10, 60, 90))
    top = flag.outline.outer[:, 1].max()
    assert max(x for x, y in flag.outline.outer if y == top) == pytest.approx(60)  # the flag's arm is at the top
    lay = Layout(units="mm", sheets=[SheetLayout(1, Sheet.parse_spec("300x200"),
                                                 [Placement(flag, 1, 100, 50, math.radians(30))])])
    write_layout(lay, tmp_path / "o")
    [back] = read_parts(tmp_path / "o" / "sheet-1.svg")
    want = flag.outline.transformed(lay.placements[0].layout_matrix)
    assert back.outline.bounds == pytest.approx(want.bounds, abs=1e-6)
    assert back.area == pytest.approx(flag.area, rel=1e-9)
    assert len(back.outline.holes) == 1


def test_the_same_layout_gives_the_same_bytes(parts, tmp_path):
    import time

    write_layout(layout_of(parts), tmp_path / "a")
    time.sleep(1.1)
    write_layout(layout_of(parts), tmp_path / "b")
    for name in ("sheet-1.dxf", "sheet-1.svg"):
        assert (tmp_path / "a" / name).read_bytes() == (tmp_path / "b" / name).read_bytes(), name


def test_an_interrupt_leaves_the_previous_set(parts, tmp_path, monkeypatch):
    from polyplace_cli.io import layout_write

    out = tmp_path / "out"
    first = layout_of(parts)
    write_layout(first, out)
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    second = layout_of(parts)
    second.sheets[0].placements.pop()
    calls = {"n": 0}
    real = layout_write.write_atomic

    def interrupted(path, data):
        calls["n"] += 1
        if calls["n"] == 3:
            raise KeyboardInterrupt
        return real(path, data)

    monkeypatch.setattr(layout_write, "write_atomic", interrupted)
    with pytest.raises(KeyboardInterrupt):
        write_layout(second, out)
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before
    monkeypatch.setattr(layout_write, "write_atomic", real)
    write_layout(second, out)
    assert json.loads((out / "layout.json").read_text())["stats"]["placed"] == 3


@settings(max_examples=12, **FIXED)
@given(angle=st.floats(0, 360), mirrored=st.booleans(), x=st.floats(-500, 500), y=st.floats(-500, 500))
def test_any_placement_round_trips_through_ezdxf(parts, tmp_path_factory, angle, mirrored, x, y):
    """A random placement: the INSERT exploded by ezdxf puts every key point where the matrix says."""
    from ezdxf import upright

    from polyplace_cli.io.native import build_entity

    out = tmp_path_factory.mktemp("rt")
    p = Placement(parts[2] if mirrored and angle > 180 else parts[0], 1, x, y, math.radians(angle), mirrored)
    lay = Layout(units="mm", sheets=[SheetLayout(1, Sheet.parse_spec("1000x600"), [p])])
    write_layout(lay, out)
    [ins] = [e for e in ezdxf.readfile(out / "sheet-1.dxf").modelspace() if e.dxftype() == "INSERT"]
    for e, s in zip(ins.virtual_entities(), p.part.native.entities):
        if e.dxftype() != "SPLINE":
            upright.upright(e)
        want = apply_matrix(p.matrix, _key_points(build_entity(s)))
        have = _key_points(e)
        if e.dxftype() == "CIRCLE":
            have, want = have[:1], want[:1]
        assert np.allclose(sorted(map(tuple, np.round(have, 6))), sorted(map(tuple, np.round(want, 6))),
                           atol=1e-6 * 1000)


def test_lwpolyline_points_are_written_as_ezdxf_would():
    # build_entity sets an LWPOLYLINE's points in one array (ezdxf's set_points appends them one
    # by one, quadratic: 100,000 vertices took 30 s to write); same points, widths and bulges
    import ezdxf

    from polyplace_cli.io.native import EntitySpec, build_entity

    pts = tuple((float(i), float(i % 7), 0.0, 0.0, 0.5 if i % 3 == 0 else 0.0) for i in range(50))
    spec = EntitySpec("LWPOLYLINE", (("flags", 1), ("layer", "CUT")), pts)
    doc = ezdxf.new("R2000")
    ours = build_entity(spec, doc.modelspace())
    theirs = doc.modelspace().add_lwpolyline([p[:2] + p[2:] for p in pts], format="xyseb", close=True)
    assert list(ours.get_points("xyseb")) == list(theirs.get_points("xyseb"))
    assert ours.closed and ours.dxf.layer == "CUT"
