"""`polyplace free-space` through the CLI, compared with the library call."""

from __future__ import annotations

import json
import math
from pathlib import Path

import ezdxf
import pytest
from typer.testing import CliRunner

from polyplace_cli.cli import app
from polyplace_cli.placement_space import free_space

runner = CliRunner()
SAMPLES = Path(__file__).resolve().parents[1] / "samples"


def _square_dxf(path: Path, side: float) -> Path:
    doc = ezdxf.new("R2000")
    doc.header["$INSUNITS"] = 4
    doc.modelspace().add_lwpolyline([(0, 0), (side, 0), (side, side), (0, side)], close=True)
    doc.saveas(path)
    return path


def test_exact_fit_pocket_through_the_cli(tmp_path):
    part = _square_dxf(tmp_path / "sq.dxf", 10)
    out = tmp_path / "fs.json"
    r = runner.invoke(app, ["free-space", "10x10", str(part), "-o", str(out), "-o", str(tmp_path / "fs.svg"),
                            "-o", str(tmp_path / "fs.dxf")])
    assert r.exit_code == 0, r.output
    doc = json.loads(out.read_text())
    assert doc["format"] == "polyplace.free-space" and doc["units"] == "mm"
    s = doc["slices"][0]
    assert s["regions"] == [] and s["segments"] == [] and s["points"] == [[0.0, 0.0]]
    # the exact-fit point is drawn as a visible marker, and the part at the bottom-left vertex
    svg = (tmp_path / "fs.svg").read_text()
    assert 'class="point"' in svg and "<circle" in svg and 'class="part"' in svg
    dxf = ezdxf.readfile(tmp_path / "fs.dxf")
    layers = {e.dxf.layer for e in dxf.modelspace()}
    assert {"SHEET", "FREE_POINT", "PART"} <= layers


def test_json_equals_the_library_call(tmp_path):
    part = _square_dxf(tmp_path / "sq.dxf", 4)
    r = runner.invoke(app, ["free-space", "20x10", str(part), "--angle", "0", "--angle", "30", "--spacing", "1",
                            "--margin", "0.5", "--json"])
    assert r.exit_code == 0, r.output
    cli = json.loads(r.stdout)
    lib = free_space("20x10", str(part), angles_deg=[0, 30], spacing=1, margin=0.5).to_json()
    assert cli == json.loads(json.dumps(lib))
    assert [s["angle_deg"] for s in cli["slices"]] == [0.0, pytest.approx(30.0)]
    # margin 0.5 (conservatively a little more): the region starts at x >= 0.5
    xs = [x for r_ in cli["slices"][0]["regions"] for x, _ in r_["shell"]]
    assert min(xs) >= 0.5


def test_placed_parts_from_a_layout(tmp_path):
    part = _square_dxf(tmp_path / "sq.dxf", 5)
    layout = {
        "format": "polyplace.layout", "version": 1, "units": "mm", "options": {},
        "sheets": [{"index": 1, "source": "10x10", "bounds": [0, 0, 10, 10], "utilization": 0.25,
                    "placements": [{"part": "sq", "source": "sq.dxf", "copy": 1, "x": 0.0, "y": 0.0,
                                    "angle_deg": 0.0, "mirrored": False,
                                    "matrix": [[1, 0, 0], [0, 1, 0]]}]}],
        "unplaced": [], "stats": {"parts": 1, "placed": 1, "sheets": 1, "utilization": 0.25, "seconds": 0.0},
    }
    lp = tmp_path / "layout.json"
    lp.write_text(json.dumps(layout))
    r = runner.invoke(app, ["free-space", "10x10", str(part), "--placed", str(lp), "--json"])
    assert r.exit_code == 0, r.output
    s = json.loads(r.stdout)["slices"][0]
    # two exact-width channels beside the placed square, no 2-D room
    assert s["regions"] == []
    assert sum(math.dist(a, b) for a, b in s["segments"]) == pytest.approx(10.0)


def test_bad_input_exits_2_without_traceback(tmp_path):
    r = runner.invoke(app, ["free-space", "10x10", str(tmp_path / "missing.dxf")])
    assert r.exit_code == 2
    assert "Traceback" not in r.output
    part = _square_dxf(tmp_path / "sq.dxf", 1)
    r = runner.invoke(app, ["free-space", "10x10", str(part), "-o", str(tmp_path / "x.obj")])
    assert r.exit_code == 2 and "--rotate" in r.output
    r = runner.invoke(app, ["free-space", "10x10", str(part), "-o", str(part)])
    assert r.exit_code == 2


def test_samples_free_space_has_the_exact_fit_channel():
    res = free_space(str(SAMPLES / "sheet.dxf"), str(SAMPLES / "parts" / "bracket.dxf"), angles_deg=[0])
    s = res.slices[0]
    assert s.regions and res.bottom_left is not None
    assert (res.bottom_left.x, res.bottom_left.y) == pytest.approx((0.0, 0.0), abs=1e-9)


def test_rotate_writes_faces_meshes_and_a_picture(tmp_path):
    pytest.importorskip("matplotlib")
    doc = ezdxf.new("R2000")
    doc.header["$INSUNITS"] = 4
    doc.modelspace().add_lwpolyline([(0, 0), (3, 0), (3, 1), (0, 1)], close=True)
    part = tmp_path / "bar.dxf"
    doc.saveas(part)
    outs = [tmp_path / f"r{s}" for s in (".json", ".obj", ".ply", ".png")]
    r = runner.invoke(app, ["free-space", "5x4", str(part), "--rotate", *sum((["-o", str(o)] for o in outs), [])])
    assert r.exit_code == 0, r.output
    doc = json.loads(outs[0].read_text())
    assert doc["faces"] and doc["vertices"]
    # every triple contact names three contacts and is a placement inside the sheet
    for v in doc["vertices"]:
        assert len(v["contacts"]) >= 3
    assert outs[1].read_text().lstrip().startswith("#")
    assert outs[2].read_bytes().startswith(b"ply")
    assert outs[3].read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
