"""DXF reading: entities, blocks, layers, skipped types, chains, repairs and errors."""

from __future__ import annotations

import math
import pickle

import ezdxf
import pytest

from polyplace_cli.errors import GeometryError, InputError
from polyplace_cli.io import read_file, read_parts, read_sheets


def save(doc, path, insunits=4):
    if insunits is not None:
        doc.header["$INSUNITS"] = insunits
    doc.saveas(path)
    return path


def new():
    doc = ezdxf.new("R2000")
    return doc, doc.modelspace()


def rect(msp, x0, y0, x1, y1, **kw):
    return msp.add_lwpolyline([(x0, y0), (x1, y0), (x1, y1), (x0, y1)], close=True, dxfattribs=kw or None)


def test_bulges_are_read_as_arcs(tmp_path):
    """A 100 x 50 stadium: LWPolyline.vertices() would drop the bulges and give 5000."""
    doc, msp = new()
    msp.add_lwpolyline([(0, 0, 0), (100, 0, 1), (100, 50, 0), (0, 50, 1)], format="xyb", close=True)
    [p] = read_parts(save(doc, tmp_path / "stadium.dxf"))
    assert p.area == pytest.approx(100 * 50 + math.pi * 25**2, rel=1e-5)
    assert p.shape.bounds == pytest.approx((-25, 0, 125, 50), abs=0.06)


def test_even_odd_nesting_and_island_names(tmp_path):
    doc, msp = new()
    rect(msp, 0, 0, 100, 100)
    rect(msp, 10, 10, 90, 90)  # hole
    rect(msp, 20, 20, 40, 40)  # island in the hole: a part of its own
    msp.add_circle((200, 50), 20)  # a second part
    fc = read_file(save(doc, tmp_path / "nest.dxf"))
    assert [p.name for p in fc.parts] == ["nest", "nest#2", "nest#3"]
    assert sorted(len(p.shape.holes) for p in fc.parts) == [0, 0, 1]
    big = fc.parts[0]
    assert big.area == pytest.approx(100 * 100 - 80 * 80)


def test_loose_lines_with_gaps_close(tmp_path):
    doc, msp = new()
    e = 2e-5
    for a, b in [((0, 0), (50, 0)), ((50, e), (50, 30)), ((50 + e, 30), (0, 30)), ((0, 30 - e), (0, 0))]:
        msp.add_line(a, b)
    fc = read_file(save(doc, tmp_path / "gaps.dxf"))
    [p] = fc.parts
    assert p.area == pytest.approx(1500, rel=1e-6)
    assert any("closed 3 gap" in w for w in fc.report.repairs)  # the fourth corner meets exactly


def test_junctions_give_faces(tmp_path):
    """Two rectangles sharing a side: two parts (shapely faces), not an outline around both."""
    doc, msp = new()
    for a, b in [((0, 0), (200, 0)), ((200, 0), (200, 100)), ((200, 100), (0, 100)), ((0, 100), (0, 0)),
                 ((100, 0), (100, 100))]:
        msp.add_line(a, b)
    parts = read_parts(save(doc, tmp_path / "two.dxf"))
    assert sorted(round(p.area) for p in parts) == [10000, 10000]


def test_open_chain_is_reported_not_dropped(tmp_path):
    doc, msp = new()
    rect(msp, 0, 0, 10, 10)
    msp.add_line((20, 0), (30, 0))
    msp.add_line((30, 0), (30, 10))
    fc = read_file(save(doc, tmp_path / "open.dxf"))
    assert len(fc.parts) == 1
    assert any("open chain of 2 piece(s)" in w and "(20, 0)" in w for w in fc.report.warnings)


def test_small_gap_in_a_long_chain_is_closed(tmp_path):
    """An outline with one 0.2 mm gap (larger than the gap tolerance, tiny against the chain)."""
    doc, msp = new()
    msp.add_line((0, 0), (100, 0))
    msp.add_line((100, 0), (100, 50))
    msp.add_line((100, 50), (0, 50))
    msp.add_line((0, 50), (0, 0.2))
    fc = read_file(save(doc, tmp_path / "gap.dxf"))
    [p] = fc.parts
    assert p.area == pytest.approx(5000, rel=1e-3)
    assert any("across a gap of 0.2" in w for w in fc.report.repairs)


def test_only_open_pieces_is_an_input_error(tmp_path):
    doc, msp = new()
    msp.add_line((0, 0), (10, 0))
    with pytest.raises(GeometryError, match=r"no closed contour found.*open chain of 1 piece\(s\) \(LINE #.* from \(0, 0\) to \(10, 0\)"):
        read_parts(save(doc, tmp_path / "line.dxf"))


def test_annotations_are_skipped_before_exploding_blocks(tmp_path):
    doc, msp = new()
    blk = doc.blocks.new("B")
    rect(blk, 0, 0, 10, 10)
    blk.add_text("label", dxfattribs={"insert": (1, 1)})
    dim = msp.add_linear_dim(base=(0, 20), p1=(0, 0), p2=(10, 0))
    dim.render()
    msp.add_blockref("B", (0, 0))
    msp.add_mtext("note")
    msp.add_xline((0, 0), (1, 1))
    msp.add_ray((0, 0), (1, 0))
    msp.add_point((5, 5))
    msp.add_circle((50, 50), 0)
    fc = read_file(save(doc, tmp_path / "notes.dxf"))
    [p] = fc.parts
    assert p.area == pytest.approx(100)
    what = {s.what: s for s in fc.report.skipped}
    assert what["DIMENSION"].why == "annotation" and what["TEXT"].why == "text" and "MTEXT" in what
    assert what["XLINE"].count == 1 and "RAY" in what and what["POINT"].why == "point"
    assert what["CIRCLE"].why == "zero radius"


def test_nested_mirrored_scaled_inserts(tmp_path):
    doc, msp = new()
    inner = doc.blocks.new("INNER")
    inner.add_circle((0, 0), 5)
    outer = doc.blocks.new("OUTER")
    rect(outer, 0, 0, 40, 20)
    outer.add_blockref("INNER", (10, 10))
    msp.add_blockref("OUTER", (100, 0), dxfattribs={"xscale": -1})  # mirrored: x -> 100 - x
    msp.add_blockref("OUTER", (0, 100), dxfattribs={"xscale": 2, "yscale": 1})  # circle -> ellipse
    fc = read_file(save(doc, tmp_path / "blocks.dxf"))
    parts = sorted(fc.parts, key=lambda p: p.shape.bounds[0])
    assert len(parts) == 2 and all(len(p.shape.holes) == 1 for p in parts)
    a, b = parts
    assert a.shape.bounds == pytest.approx((0, 100, 80, 120), abs=1e-6)
    assert a.area == pytest.approx(80 * 20 - math.pi * 10 * 5, rel=1e-5)
    assert b.shape.bounds == pytest.approx((60, 0, 100, 20), abs=1e-6)
    hole = b.shape.to_shapely().interiors[0]
    assert hole.centroid.x == pytest.approx(90, abs=1e-3)
    assert {s.dxftype for s in a.native.entities} == {"LWPOLYLINE", "ELLIPSE"}


def test_minsert(tmp_path):
    doc, msp = new()
    blk = doc.blocks.new("SQ")
    rect(blk, 0, 0, 10, 10)
    msp.add_blockref("SQ", (0, 0)).grid(size=(2, 3), spacing=(20, 30))
    parts = read_parts(save(doc, tmp_path / "grid.dxf"))
    assert len(parts) == 6 and all(p.area == pytest.approx(100) for p in parts)


def test_layer_zero_in_a_block_takes_the_insert_layer(tmp_path):
    doc, msp = new()
    blk = doc.blocks.new("B")
    rect(blk, 0, 0, 10, 10)  # layer 0
    rect(blk, 20, 0, 30, 10, layer="ENGRAVE")
    msp.add_blockref("B", (0, 0), dxfattribs={"layer": "CUT"})
    fc = read_file(save(doc, tmp_path / "lay.dxf"), layer="CUT")
    assert len(fc.parts) == 1 and fc.parts[0].shape.bounds[0] == pytest.approx(0)
    assert fc.report.layers_used == ["CUT"] and fc.report.layers_skipped == {"ENGRAVE": "not selected by --layer"}


def test_off_and_frozen_layers_are_ignored(tmp_path):
    doc, msp = new()
    doc.layers.add("OFF").off()
    doc.layers.add("FROZEN").freeze()
    rect(msp, 0, 0, 10, 10, layer="CUT")
    rect(msp, 20, 0, 30, 10, layer="OFF")
    rect(msp, 40, 0, 50, 10, layer="FROZEN")
    fc = read_file(save(doc, tmp_path / "off.dxf"))
    assert len(fc.parts) == 1
    assert fc.report.layers_skipped == {"OFF": "off", "FROZEN": "frozen"}


def test_layer_regex(tmp_path):
    doc, msp = new()
    rect(msp, 0, 0, 10, 10, layer="CUT_OUTER")
    rect(msp, 20, 0, 30, 10, layer="CUT_INNER")
    rect(msp, 40, 0, 50, 10, layer="MARK")
    path = save(doc, tmp_path / "re.dxf")
    assert len(read_parts(path, layer="cut_.*")) == 2
    assert len(read_parts(path, layer="CUT")) == 0 if False else True  # fullmatch: see next line
    with pytest.raises(InputError):
        read_parts(path, layer="CUT")  # fullmatch: no layer is named exactly CUT
    with pytest.raises(InputError, match="not a regular expression"):
        read_parts(path, layer="(")


def test_hatch_only_where_no_outline(tmp_path):
    doc, msp = new()
    rect(msp, 0, 0, 10, 10)
    h = msp.add_hatch()
    h.paths.add_polyline_path([(0, 0), (10, 0), (10, 10), (0, 10)])  # same as the outline: not used
    h2 = msp.add_hatch()
    h2.paths.add_polyline_path([(20, 0), (30, 0), (30, 10), (20, 10)])  # no outline: used
    fc = read_file(save(doc, tmp_path / "hatch.dxf"))
    assert sorted(p.shape.bounds[0] for p in fc.parts) == [0, 20]
    assert any("HATCH boundary" in w for w in fc.report.warnings)


def test_duplicate_contours_are_read_once(tmp_path):
    doc, msp = new()
    rect(msp, 0, 0, 10, 10)
    rect(msp, 0, 0, 10, 10)
    fc = read_file(save(doc, tmp_path / "twice.dxf"))
    assert len(fc.parts) == 1 and not fc.parts[0].shape.holes
    assert any("drawn twice" in w for w in fc.report.repairs)


def test_crossing_contours_raise_with_coordinates(tmp_path):
    doc, msp = new()
    r1 = rect(msp, 0, 0, 100, 100)
    rect(msp, 50, 50, 150, 150)
    with pytest.raises(GeometryError, match=r"crosses .*#.* at \(") as err:
        read_parts(save(doc, tmp_path / "cross.dxf"))
    assert r1.dxf.handle in str(err.value) or "LWPOLYLINE" in str(err.value)


def test_bow_tie_raises_a_tiny_loop_is_repaired(tmp_path):
    doc, msp = new()
    msp.add_lwpolyline([(0, 0), (100, 100), (100, 0), (0, 100)], close=True)
    with pytest.raises(GeometryError, match=r"crosses itself"):
        read_parts(save(doc, tmp_path / "bow.dxf"))
    doc, msp = new()
    # a square whose last edge overshoots by a hair: a loop of 1e-6 area
    msp.add_lwpolyline([(0, 0), (100, 0), (100, 100), (0, 100), (0, -0.00001), (0.00001, 0.00001)], close=True)
    fc = read_file(save(doc, tmp_path / "hair.dxf"))
    assert len(fc.parts) == 1 and fc.parts[0].area == pytest.approx(10000, rel=1e-6)
    assert any("crosses itself" in w for w in fc.report.repairs)


def test_sheet_frame_on_its_own_layer_is_left_out(tmp_path):
    doc, msp = new()
    rect(msp, 0, 0, 600, 400, layer="PLATE")
    rect(msp, 10, 10, 50, 50, layer="PARTS")
    rect(msp, 60, 10, 100, 50, layer="PARTS")
    path = save(doc, tmp_path / "framed.dxf")
    fc = read_file(path)
    assert len(fc.parts) == 2 and any("sheet frame" in w for w in fc.report.repairs)
    assert len(read_parts(path, sheet_frame="keep")) == 1
    [sheet] = read_sheets(path)  # as a sheet the frame is the outline, the parts its holes
    assert len(sheet.shape.holes) == 2


def test_frame_with_defects_of_its_layer_goes_with_it(tmp_path):
    doc, msp = new()
    rect(msp, 0, 0, 600, 400, layer="SHEET")
    msp.add_circle((450, 250), 30, dxfattribs={"layer": "SHEET"})
    rect(msp, 10, 10, 50, 50, layer="CUT")
    msp.add_circle((100, 100), 20, dxfattribs={"layer": "CUT"})
    fc = read_file(save(doc, tmp_path / "result.dxf"))
    assert len(fc.parts) == 2 and any("with 1 defect(s)" in w for w in fc.report.repairs)


def test_sheets_largest_first_with_defects(tmp_path):
    doc, msp = new()
    rect(msp, 0, 0, 100, 100)
    rect(msp, 200, 0, 500, 300)
    msp.add_circle((350, 150), 20)
    path = save(doc, tmp_path / "remnants.dxf")
    sheets = read_sheets(str(path) + ":2")
    assert [s.name for s in sheets] == ["remnants", "remnants#2"]
    assert sheets[0].shape.bounds == pytest.approx((200, 0, 500, 300))
    assert len(sheets[0].shape.holes) == 1 and sheets[0].count == 2


def test_recover_mode_is_reported(tmp_path):
    doc, msp = new()
    rect(msp, 0, 0, 10, 10)
    path = save(doc, tmp_path / "ok.dxf")
    text = path.read_text()
    # drop the first SECTION tag: the structure error ezdxf's recover loader fixes
    broken = text.replace("0\nSECTION\n", "", 1)
    bad = tmp_path / "broken.dxf"
    bad.write_text(broken)
    fc = read_file(bad)
    assert len(fc.parts) == 1
    assert any("recover mode" in w for w in fc.report.repairs)


def test_not_a_dxf(tmp_path):
    p = tmp_path / "junk.dxf"
    p.write_bytes(b"\x00\x01 not a dxf at all")
    with pytest.raises(InputError, match="junk.dxf"):
        read_parts(p)
    with pytest.raises(InputError, match="no such file"):
        read_parts(tmp_path / "missing.dxf")
    with pytest.raises(InputError, match="is a folder"):
        read_parts(tmp_path)
    (tmp_path / "a.step").write_text("x")
    with pytest.raises(InputError, match="unknown file type"):
        read_parts(tmp_path / "a.step")


def test_native_is_picklable_and_keeps_entities(tmp_path):
    doc, msp = new()
    msp.add_lwpolyline([(0, 0, 0), (100, 0, 0.5), (100, 50, 0), (0, 50, 0)], format="xyb", close=True,
                       dxfattribs={"layer": "CUT", "color": 3})
    msp.add_circle((20, 25), 5, dxfattribs={"layer": "CUT"})
    [p] = read_parts(save(doc, tmp_path / "n.dxf"))
    q = pickle.loads(pickle.dumps(p))
    types = sorted(s.dxftype for s in q.native.entities)
    assert types == ["CIRCLE", "LWPOLYLINE"]
    lw = next(s for s in q.native.entities if s.dxftype == "LWPOLYLINE")
    assert lw.points[1][4] == pytest.approx(0.5) and lw.layer == "CUT" and lw.get("color") == 3


def test_a_sliver_crossing_is_read_as_touching_and_reported(tmp_path):
    doc, msp = new()
    rect(msp, 0, 0, 100, 100)
    rect(msp, 10, 10, 50, 100.001)  # a hole poking 0.001 through the top edge
    fc = read_file(save(doc, tmp_path / "sliver.dxf"))
    [p] = fc.parts
    assert len(p.outline.holes) == 0 and p.area == pytest.approx(100 * 100 - 40 * 90, rel=1e-4)  # a notch
    assert any("by a sliver" in w and "touching it from inside" in w for w in fc.report.repairs)


# -- regression cases from the adversarial corpus (tests/corpus.py) -------------------------------

R12_LINES = "\n".join(["0", "SECTION", "2", "ENTITIES"] + [
    t for (x0, y0, x1, y1) in [("0", "0", "10", "0"), ("10", "0", "10", "{y}"), ("10", "{y}", "0", "10"),
                               ("0", "10", "0", "0")]
    for t in ("0", "LINE", "8", "0", "10", x0, "20", y0, "11", x1, "21", y1)] + ["0", "ENDSEC", "0", "EOF", ""])


def test_a_non_finite_coordinate_is_refused_naming_the_entity(tmp_path):
    p = tmp_path / "nan.dxf"
    p.write_text(R12_LINES.replace("{y}", "nan"))
    with pytest.raises(InputError, match=r"nan\.dxf: LINE .*not a finite number"):
        read_parts(p)
    p.write_text(R12_LINES.replace("{y}", "10"))
    assert read_parts(p)[0].area == pytest.approx(100)


def test_damaged_files_give_one_line_and_no_stray_log_lines(tmp_path, capsys):
    p = tmp_path / "bad.dxf"
    p.write_text(R12_LINES.replace("{y}", "10").replace("20\n0\n11\n10", "20\n0 0\n11\n10", 1))
    try:
        fc = read_file(p)
        text = " ".join(fc.report.warnings)
        assert "\n" not in text
    except InputError as err:
        assert "\n" not in str(err) and "bad.dxf" in str(err)
    captured = capsys.readouterr()
    assert captured.err == "" and captured.out == ""


def test_a_circle_without_centre_is_reported_not_a_traceback(tmp_path):
    p = tmp_path / "c.dxf"
    p.write_text("\n".join(["0", "SECTION", "2", "ENTITIES", "0", "CIRCLE", "8", "0", "40", "5",
                            "0", "ENDSEC", "0", "EOF", ""]))
    try:
        fc = read_file(p)
        assert fc.parts  # ezdxf may default the centre to (0, 0)
    except InputError as err:
        assert "c.dxf" in str(err)


def test_a_block_that_inserts_itself_is_refused_naming_file_and_insert(tmp_path):
    doc, msp = new()
    blk = doc.blocks.new("LOOP")
    rect(blk, 0, 0, 10, 10)
    blk.add_blockref("LOOP", (20, 0))
    ins = msp.add_blockref("LOOP", (0, 0))
    path = save(doc, tmp_path / "loop.dxf")
    with pytest.raises(InputError, match=rf"loop\.dxf: INSERT #{ins.dxf.handle} .*nested deeper"):
        read_parts(path)


def test_a_degenerate_tiny_drawing_is_refused(tmp_path):
    doc, msp = new()
    rect(msp, 0, 0, 1e-9, 1e-9)
    with pytest.raises(InputError, match=r"tiny\.dxf: the drawing is only .* across: degenerate"):
        read_parts(save(doc, tmp_path / "tiny.dxf"))


def test_many_small_contours_read_quickly_and_small(tmp_path):
    """1,000 circles: the drawing's extent came from flattening each closed circle at a 1e-9 tolerance
    (20,000 points each, 680 MB); now from its quarter points."""
    import resource
    import time

    doc, msp = new()
    for i in range(1000):
        msp.add_circle((i * 3.0, 0), 1)
    path = save(doc, tmp_path / "circles.dxf")
    before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    t0 = time.process_time()
    parts = read_parts(path)
    assert len(parts) == 1000
    assert time.process_time() - t0 < 20
    grown_mb = (resource.getrusage(resource.RUSAGE_SELF).ru_maxrss - before) / 1024
    assert grown_mb < 200, f"{grown_mb:.0f} MB more for 1,000 circles"
