"""``polyplace inspect``: through typer's CliRunner, --json equal to a direct library call."""

from __future__ import annotations

import json
from pathlib import Path

import ezdxf
import pytest
from typer.testing import CliRunner

from polyplace_cli.cli import app
from polyplace_cli.cli.inspect_cmd import inspect_files
from polyplace_cli.io import read_file

ROOT = Path(__file__).resolve().parents[1]
SAMPLES = ROOT / "samples"

runner = CliRunner()


def test_json_equals_the_library(tmp_path):
    files = [str(SAMPLES / "sheet.dxf"), str(SAMPLES / "parts")]
    res = runner.invoke(app, ["inspect", "--json", *files])
    assert res.exit_code == 0, res.output
    doc = json.loads(res.stdout)
    expected = {"files": [read_file(f).to_json() for f in
                          [str(SAMPLES / "sheet.dxf")] + sorted(str(p) for p in (SAMPLES / "parts").iterdir()
                                                                if p.suffix in (".dxf", ".svg"))]}
    assert doc == json.loads(json.dumps(expected))
    assert doc == json.loads(json.dumps(inspect_files(files)))
    f = doc["files"][0]
    assert set(f) >= {"path", "units", "units_source", "parts", "skipped", "warnings"}
    assert set(f["parts"][0]) >= {"name", "area", "holes", "vertices", "bounds"}


def test_the_readme_command_works():
    """The README's first command, as it stands until nesting lands."""
    res = runner.invoke(app, ["inspect", "samples/sheet.dxf", "samples/parts/"], catch_exceptions=False) \
        if Path.cwd() == ROOT else runner.invoke(app, ["inspect", str(SAMPLES / "sheet.dxf"), str(SAMPLES / "parts")])
    assert res.exit_code == 0, res.output
    for name in ("bracket", "flange", "washer", "star", "plate_in", "hook", "cam", "gasket"):
        assert name in res.output


def test_samples_hold_what_the_readme_promises():
    files = inspect_files([str(SAMPLES / "sheet.dxf"), str(SAMPLES / "parts")])["files"]
    by = {Path(f["path"]).stem: f for f in files}
    assert by["sheet"]["parts"][0]["holes"] == 1
    assert by["plate_in"]["units"] == "in" and by["gasket"]["units_source"] == "svg width"
    flange, washer = by["flange"]["parts"][0], by["washer"]["parts"][0]
    assert washer["bounds"][2] - washer["bounds"][0] < 30  # fits the flange's 30 mm bore
    assert flange["holes"] == 7
    assert any("gap" in w for w in by["hook"]["warnings"])


def test_options_reach_the_reader(tmp_path):
    doc = ezdxf.new("R2000")
    doc.header["$INSUNITS"] = 0
    doc.modelspace().add_lwpolyline([(0, 0), (2, 0), (2, 1), (0, 1)], close=True, dxfattribs={"layer": "CUT"})
    doc.modelspace().add_circle((10, 10), 1, dxfattribs={"layer": "MARK"})
    p = tmp_path / "u.dxf"
    doc.saveas(p)
    res = runner.invoke(app, ["inspect", "--json", "--units", "in", "--layer", "CUT", str(p)])
    assert res.exit_code == 0, res.output
    [f] = json.loads(res.stdout)["files"]
    assert (f["units"], f["units_source"]) == ("in", "--units") and len(f["parts"]) == 1
    assert f["layers"]["skipped"] == {"MARK": "not selected by --layer"}


def test_bad_input_exits_2_with_one_line(tmp_path):
    doc = ezdxf.new("R2000")
    msp = doc.modelspace()
    msp.add_lwpolyline([(0, 0), (100, 0), (100, 100), (0, 100)], close=True)
    msp.add_lwpolyline([(50, 50), (150, 50), (150, 150), (50, 150)], close=True)
    p = tmp_path / "cross.dxf"
    doc.saveas(p)
    res = runner.invoke(app, ["inspect", str(p)])
    assert res.exit_code == 2
    err = res.stderr.strip()
    assert err.startswith("polyplace: error: ") and "\n" not in err
    assert "cross.dxf" in err and "LWPOLYLINE #" in err and "at (" in err
    res = runner.invoke(app, ["inspect", str(tmp_path / "missing.dxf")])
    assert res.exit_code == 2 and "no such file" in res.stderr
    res = runner.invoke(app, ["inspect", "--units", "furlong", str(p)])
    assert res.exit_code == 2 and "unknown units" in res.stderr


@pytest.mark.parametrize("args", [["--help"], ["inspect", "--help"]])
def test_help(args):
    res = runner.invoke(app, args)
    assert res.exit_code == 0 and "inspect" in res.output
