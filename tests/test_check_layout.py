"""``check_layout`` and ``polyplace check`` end to end: layout.json + part files -> report.

Parts are tiny DXF files written here with ezdxf (LWPOLYLINE outlines);
sheets are ``WIDTHxHEIGHT``, ``strip:HEIGHT`` or a DXF with a defect hole.
"""

from __future__ import annotations

import copy
import json
import math
from pathlib import Path

import ezdxf
import pytest
from typer.testing import CliRunner

from polyplace_cli.checking import check_layout
from polyplace_cli.cli import app
from polyplace_cli.geometry import placement_matrix

S = 10.0


def write_dxf(path: Path, rings, insunits: int = 4) -> Path:
    """One part (or sheet): the first ring is the outline, the others its holes."""
    doc = ezdxf.new("R2000")
    doc.header["$INSUNITS"] = insunits
    msp = doc.modelspace()
    for ring in rings:
        msp.add_lwpolyline(ring, close=True)
    doc.saveas(path)
    return path


def square(s=S):
    return [(0, 0), (s, 0), (s, s), (0, s)]


def placement(part, source, copy_, x, y, angle_deg=0.0, mirrored=False, scale=1.0):
    m = placement_matrix(math.radians(angle_deg), x, y, mirrored, scale)
    return {"part": part, "source": source, "copy": copy_, "x": x, "y": y, "angle_deg": angle_deg,
            "mirrored": mirrored, "matrix": [list(m[0]), list(m[1])]}


def layout(sheets, *, spacing=0.0, margin=0.0, part_in_part=True, units="mm"):
    return {"format": "polyplace.layout", "version": 1, "units": units,
            "options": {"spacing": spacing, "margin": margin, "part_in_part": part_in_part, "seed": 0},
            "sheets": sheets, "unplaced": [], "stats": {}}


def sheet(source, bounds, placements, index=1, **extra):
    return {"index": index, "source": source, "bounds": list(bounds), "placements": placements, **extra}


@pytest.fixture
def parts_dir(tmp_path):
    d = tmp_path / "parts"
    d.mkdir()
    write_dxf(d / "square.dxf", [square()])
    write_dxf(d / "ell.dxf", [[(0, 0), (20, 0), (20, 10), (10, 10), (10, 20), (0, 20)]])
    write_dxf(d / "frame.dxf", [square(30), [(5, 5), (25, 5), (25, 25), (5, 25)]])
    write_dxf(d / "square_in.dxf", [square(0.5)], insunits=1)  # half an inch: 12.7 mm
    return d


def tight_grid(cols=10, rows=6):
    """Touching squares filling a 100 x 60 sheet; every other one turned a quarter about its origin."""
    pls = []
    for k in range(cols * rows):
        x, y = (k % cols) * S, (k // cols) * S
        if k % 2:
            pls.append(placement("square", "parts/square.dxf", k + 1, x + S, y, 90.0))
        else:
            pls.append(placement("square", "parts/square.dxf", k + 1, x, y))
    return pls


def save(tmp_path, data, name="layout.json") -> Path:
    p = tmp_path / name
    p.write_text(json.dumps(data))
    return p


def kinds(report):
    return sorted(p.kind.value for p in report.problems)


def test_a_tight_layout_passes(tmp_path, parts_dir):
    path = save(tmp_path, layout([sheet("100x60", (0, 0, 100, 60), tight_grid())]))
    rep = check_layout(path)
    assert rep.ok, rep.problems
    assert rep.parts == 60 and rep.sheets == 1
    assert rep.least_gap == pytest.approx(0.0, abs=1e-9)
    assert rep.tolerance == pytest.approx(1e-9 * math.hypot(100, 60))


def test_an_empty_sheet_and_one_part(tmp_path, parts_dir):
    rep = check_layout(layout([sheet("100x60", (0, 0, 100, 60), [])]), base_dir=tmp_path)
    assert rep.ok and rep.parts == 0 and rep.least_gap is None and rep.least_margin is None
    rep = check_layout(layout([sheet("100x60", (0, 0, 100, 60), [placement("square", "parts/square.dxf", 1, 5, 7)])],
                              margin=4.0), base_dir=tmp_path)
    assert rep.ok and rep.least_gap is None and rep.least_margin == pytest.approx(5.0)
    assert json.loads(json.dumps(rep.to_json()))["least_gap"] is None


def test_a_folder_means_its_layout_json(tmp_path, parts_dir):
    save(tmp_path, layout([sheet("100x60", (0, 0, 100, 60), tight_grid())]))
    assert check_layout(tmp_path).ok
    res = runner.invoke(app, ["check", str(parts_dir)])
    assert res.exit_code == 2 and "is a folder without a layout.json" in res.stderr


def test_dict_input_with_base_dir(tmp_path, parts_dir):
    data = layout([sheet("100x60", (0, 0, 100, 60), tight_grid())])
    assert check_layout(data, base_dir=tmp_path).ok


@pytest.mark.parametrize("defect, kind", [
    pytest.param("into_neighbour", "overlap", id="moved 1e-3 of its size into a neighbour"),
    pytest.param("over_edge", "outside", id="pushed over the sheet edge"),
    pytest.param("matrix_only", "overlap", id="matrix moved, x/y not: both found"),
])
def test_injected_defects_are_caught(tmp_path, parts_dir, defect, kind):
    pls = tight_grid()
    k = 22  # copy 23: an even one, unrotated, inside the grid
    if defect == "over_edge":
        k = 58  # copy 59, unrotated, in the top row: push it up
        pls[k]["y"] += 1e-3 * S
        pls[k]["matrix"][1][2] += 1e-3 * S
    elif defect == "into_neighbour":
        pls[k]["x"] += 1e-3 * S
        pls[k]["matrix"][0][2] += 1e-3 * S
    else:
        pls[k]["matrix"][0][2] += 1e-3 * S
    rep = check_layout(save(tmp_path, layout([sheet("100x60", (0, 0, 100, 60), pls)])))
    found = kinds(rep)
    assert kind in found
    p = next(p for p in rep.problems if p.kind.value == kind)
    assert pls[k]["copy"] in {r.copy for r in p.parts} and p.sheet == 1
    assert p.measure == pytest.approx(1e-3 * S, rel=1e-3)
    assert all(r.name == "square" for r in p.parts)
    if defect == "matrix_only":
        assert "matrix" in found
    else:
        assert "matrix" not in found


def test_spacing_narrowed_and_margin(tmp_path, parts_dir):
    pls = [placement("square", "parts/square.dxf", k + 1, 2 + 12 * (k % 5), 2 + 12 * (k // 5)) for k in range(10)]
    data = layout([sheet("100x60", (0, 0, 100, 60), pls)], spacing=2.0, margin=2.0)
    rep = check_layout(save(tmp_path, data))
    assert rep.ok and rep.least_gap == pytest.approx(2.0) and rep.least_margin == pytest.approx(2.0)
    bad = copy.deepcopy(data)
    bad["sheets"][0]["placements"][1]["x"] -= 0.01
    bad["sheets"][0]["placements"][1]["matrix"][0][2] -= 0.01
    rep = check_layout(save(tmp_path, bad))
    assert kinds(rep) == ["gap"] and rep.problems[0].measure == pytest.approx(1.99)
    bad = copy.deepcopy(data)
    bad["options"]["margin"] = 2.5
    rep = check_layout(save(tmp_path, bad))
    assert kinds(rep) == ["margin"] * 6  # the bottom row, and copy 6 at the left edge
    assert rep.least_margin == pytest.approx(2.0)


def test_a_part_into_a_defect_hole_of_a_file_sheet(tmp_path, parts_dir):
    write_dxf(tmp_path / "hide.dxf", [[(0, 0), (100, 0), (100, 60), (0, 60)], [(40, 20), (50, 20), (50, 30), (40, 30)]])
    ok = [placement("square", "parts/square.dxf", 1, 30, 20), placement("square", "parts/square.dxf", 2, 50, 30)]
    rep = check_layout(save(tmp_path, layout([sheet("hide.dxf", (0, 0, 100, 60), ok)])))
    assert rep.ok, rep.problems
    bad = copy.deepcopy(ok)
    bad[0]["x"] += 0.01
    bad[0]["matrix"][0][2] += 0.01
    rep = check_layout(save(tmp_path, layout([sheet("hide.dxf", (0, 0, 100, 60), bad)])))
    assert kinds(rep) == ["in_hole"]
    assert rep.problems[0].measure == pytest.approx(0.01, rel=1e-3)


def test_part_in_part(tmp_path, parts_dir):
    pls = [placement("frame", "parts/frame.dxf", 1, 0, 0), placement("square", "parts/square.dxf", 1, 10, 10)]
    assert check_layout(save(tmp_path, layout([sheet("100x60", (0, 0, 100, 60), pls)]))).ok
    rep = check_layout(save(tmp_path, layout([sheet("100x60", (0, 0, 100, 60), pls)], part_in_part=False)))
    assert kinds(rep) == ["part_in_part"]
    rep = check_layout(save(tmp_path, layout([sheet("100x60", (0, 0, 100, 60), pls)], spacing=6.0)))
    assert kinds(rep) == ["gap"] and rep.problems[0].measure == pytest.approx(5.0)


def test_units_are_folded_into_the_matrix(tmp_path, parts_dir):
    """A part drawn in inches on a mm layout: the matrix carries the 25.4."""
    pls = [placement("square_in", "parts/square_in.dxf", k + 1, 12.7 * k, 0.0, scale=25.4) for k in range(4)]
    assert check_layout(save(tmp_path, layout([sheet("100x60", (0, 0, 100, 60), pls)]))).ok
    pls[1]["matrix"][0][0] = pls[1]["matrix"][1][1] = 1.0  # as if the unit scale were forgotten
    rep = check_layout(save(tmp_path, layout([sheet("100x60", (0, 0, 100, 60), pls)])))
    assert "matrix" in kinds(rep)


def test_strip_length(tmp_path, parts_dir):
    pls = [placement("square", "parts/square.dxf", k + 1, S * k, 0.0) for k in range(5)]
    good = sheet("strip:10", (0, 0, 50, 10), pls, length=50.0)
    assert check_layout(save(tmp_path, layout([good]))).ok
    short = sheet("strip:10", (0, 0, 40, 10), pls, length=40.0)
    rep = check_layout(save(tmp_path, layout([short])))
    assert kinds(rep) == ["length"] and rep.problems[0].measure == pytest.approx(10.0)
    long = sheet("strip:10", (0, 0, 60, 10), pls, length=60.0)  # claims more than it uses
    rep = check_layout(save(tmp_path, layout([long])))
    assert kinds(rep) == ["length"] and rep.problems[0].measure == pytest.approx(10.0)
    high = copy.deepcopy(good)
    high["placements"][2]["y"] = 0.5
    high["placements"][2]["matrix"][1][2] = 0.5
    assert kinds(check_layout(save(tmp_path, layout([high])))) == ["outside"]


def test_mirrored_and_rotated_ells_touch(tmp_path, parts_dir):
    """Two Ls tile a 30 x 20 block (one turned a half); a mirrored third sits on top."""
    pls = [placement("ell", "parts/ell.dxf", 1, 0.0, 0.0),
           placement("ell", "parts/ell.dxf", 2, 30.0, 20.0, 180.0),
           placement("ell", "parts/ell.dxf", 3, 30.0, 20.0, 0.0, mirrored=True)]
    rep = check_layout(save(tmp_path, layout([sheet("100x60", (0, 0, 100, 60), pls)])))
    assert rep.ok, rep.problems
    low = copy.deepcopy(pls)
    low[2]["y"] -= 0.01
    low[2]["matrix"][1][2] -= 0.01
    rep = check_layout(save(tmp_path, layout([sheet("100x60", (0, 0, 100, 60), low)])))
    assert kinds(rep) == ["overlap"] and {r.copy for r in rep.problems[0].parts} == {2, 3}
    unmirrored = copy.deepcopy(pls)
    unmirrored[2]["matrix"][0][0] = 1.0  # the matrix forgot the mirror the placement states
    rep = check_layout(save(tmp_path, layout([sheet("100x60", (0, 0, 100, 60), unmirrored)])))
    assert kinds(rep) == ["matrix"]


# -- the command line ----------------------------------------------------------

runner = CliRunner()


def test_cli_json_equals_the_library(tmp_path, parts_dir):
    pls = tight_grid()
    pls[22]["matrix"][0][2] += 0.01
    path = save(tmp_path, layout([sheet("100x60", (0, 0, 100, 60), pls)]))
    res = runner.invoke(app, ["check", str(path), "--json"])
    assert res.exit_code == 1, res.output
    assert json.loads(res.stdout) == json.loads(json.dumps(check_layout(path).to_json()))


def test_cli_clean_layout_exits_0(tmp_path, parts_dir):
    path = save(tmp_path, layout([sheet("100x60", (0, 0, 100, 60), tight_grid())]))
    res = runner.invoke(app, ["check", str(path)])
    assert res.exit_code == 0, res.output
    out = " ".join(res.stdout.split())
    assert "ok: no overlap" in out and "60 parts on 1 sheet" in out


def test_cli_reports_problems_exit_1(tmp_path, parts_dir):
    pls = tight_grid()
    pls[22]["x"] += 0.01
    pls[22]["matrix"][0][2] += 0.01
    res = runner.invoke(app, ["check", str(save(tmp_path, layout([sheet("100x60", (0, 0, 100, 60), pls)])))])
    assert res.exit_code == 1
    out = " ".join(res.stdout.split())
    assert "overlap" in out and "square #23" in out and "1 problem(s): 1 overlap" in out


def test_cli_unreadable_part_file_exits_2(tmp_path, parts_dir):
    (parts_dir / "broken.dxf").write_text("0\nSECTION\n2\nENTITIES\n0\nLWPOLYLINE\n")
    data = layout([sheet("100x60", (0, 0, 100, 60), [placement("broken", "parts/broken.dxf", 1, 0, 0)])])
    res = runner.invoke(app, ["check", str(save(tmp_path, data))])
    assert res.exit_code == 2, res.output
    assert "broken.dxf" in res.stderr and "Traceback" not in res.output


@pytest.mark.parametrize("content, needle", [
    pytest.param(None, "no such file", id="missing file"),
    pytest.param("{not json", "not valid JSON", id="bad JSON"),
    pytest.param(json.dumps({"format": "something"}), "not a polyplace layout", id="not a layout"),
    pytest.param(json.dumps(layout([sheet("100x60", (0, 0, 100, 60), [placement("gone", "parts/gone.dxf", 1, 0, 0)])])),
                 "gone.dxf", id="missing part file"),
    pytest.param(json.dumps(layout([sheet("100x60", (0, 0, 100, 60), [placement("nope", "parts/square.dxf", 1, 0, 0)])])),
                 "no part named 'nope'", id="unknown part name"),
    pytest.param(json.dumps(layout([sheet("100x60", (0, 0, 100, 60), [{"part": "square", "source": "parts/square.dxf",
                                                                      "copy": 1}])])),
                 "no 'matrix'", id="no matrix"),
])
def test_cli_invalid_input_exits_2(tmp_path, parts_dir, content, needle):
    path = tmp_path / "layout.json"
    if content is not None:
        path.write_text(content)
    res = runner.invoke(app, ["check", str(path)])
    assert res.exit_code == 2, res.output
    assert needle in res.stderr and "layout.json" in res.stderr
    assert "Traceback" not in res.output


# -- layouts written by io's writer -----------------------------------------------

def test_a_layout_written_by_io_checks_clean_and_a_moved_part_does_not(tmp_path, parts_dir):
    """The model -> write_layout -> check_layout round trip: the format contract both sides keep."""
    from polyplace_cli.io import read_parts, read_sheets, write_layout
    from polyplace_cli.model import Layout, NestOptions, Placement, Sheet, SheetLayout

    write_dxf(tmp_path / "remnants.dxf", [[(0, 0), (100, 0), (100, 60), (0, 60)],
                                          [(40, 20), (50, 20), (50, 30), (40, 30)]])
    (sq,) = read_parts(parts_dir / "square.dxf", target_units="mm")
    (inch,) = read_parts(parts_dir / "square_in.dxf", target_units="mm")
    (ell,) = read_parts(parts_dir / "ell.dxf", target_units="mm")
    (hide,) = read_sheets(tmp_path / "remnants.dxf", target_units="mm")
    opts = NestOptions(spacing=0.0)
    sheets = [
        SheetLayout(1, Sheet.parse_spec("100x60"), [Placement(sq, k + 1, S * k, 0.0) for k in range(10)]
                    + [Placement(ell, 1, 0.0, 10.0), Placement(ell, 2, 30.0, 30.0, math.pi)]),
        SheetLayout(2, hide, [Placement(sq, 11, 30.0, 20.0), Placement(sq, 12, 50.0, 30.0),
                              Placement(inch, 1, 12.7, 0.0, math.pi / 2)]),
        SheetLayout(3, Sheet.parse_spec("strip:10"), [Placement(sq, 13 + k, S * k, 0.0) for k in range(3)]),
    ]
    out = tmp_path / "out"
    write_layout(Layout(units="mm", sheets=sheets, options=opts.to_json()), out)
    rep = check_layout(out / "layout.json")
    assert rep.ok, rep.problems
    assert rep.parts == 18 and rep.sheets == 3
    data = json.loads((out / "layout.json").read_text())
    pl = data["sheets"][1]["placements"][0]  # copy 11, just left of the defect
    pl["x"] += 0.01
    pl["matrix"][0][2] += 0.01
    rep = check_layout(data, base_dir=out)
    assert kinds(rep) == ["in_hole"] and rep.problems[0].sheet == 2


SAMPLES = Path(__file__).resolve().parents[1] / "samples" / "parts"


@pytest.mark.skipif(not (SAMPLES / "gasket.svg").exists(), reason="needs samples/parts (make_samples.py)")
def test_svg_and_curved_parts_by_absolute_path(tmp_path):
    """An SVG gasket with arcs and three circular holes, a washer, a plate drawn in inches."""
    gasket, washer, plate = (str(SAMPLES / n) for n in ("gasket.svg", "washer.dxf", "plate_in.dxf"))
    pls = [placement("gasket", gasket, 1, 0.0, 0.0), placement("gasket", gasket, 2, 0.0, 60.0),
           placement("washer", washer, 1, 150.0, 30.0),
           placement("plate_in", plate, 1, 0.0, 120.0, scale=25.4)]
    path = save(tmp_path, layout([sheet("300x200", (0, 0, 300, 200), pls)]))
    rep = check_layout(path)
    assert rep.ok, rep.problems
    pls[1]["y"] = pls[1]["matrix"][1][2] = 46.0  # 4 mm into copy 1 (the gasket spans y 5..55 in its file)
    rep = check_layout(save(tmp_path, layout([sheet("300x200", (0, 0, 300, 200), pls)])))
    assert kinds(rep) == ["overlap"] and rep.problems[0].measure > 3.0


# -- benchmark instances (../shared) ------------------------------------------------

@pytest.mark.parametrize("name", ["jakobs1", "shirts", "albano"])
def test_instance_parts_on_a_strip(instances, tmp_path, name):
    """Every item of a benchmark instance, each in a cell of its own on a strip, turned a half:
    clean; then one item slid into its neighbour is found, by name and copy."""
    from polyplace_cli.io import read_parts

    src = str(instances / f"{name}.json")
    parts = read_parts(src, target_units="mm")
    cell = max(max(p.shape.bounds[2] - p.shape.bounds[0], p.shape.bounds[3] - p.shape.bounds[1]) for p in parts)
    pls, k, length = [], 0, 0.0
    for p in parts:
        for c in range(1, p.quantity + 1):
            # turned a half about the file origin, then moved so its box starts at (k * cell, 0)
            x0, y0, x1, y1 = p.shape.bounds
            pls.append(placement(p.name, src, c, k * cell + x1, y1, 180.0))
            length = max(length, k * cell + x1 - x0)
            k += 1
    height = cell
    data = layout([sheet(f"strip:{height:.17g}", (0, 0, length, height), pls, length=length)])
    rep = check_layout(data, base_dir=tmp_path)
    assert rep.ok, rep.problems[:3]
    assert rep.parts == len(pls)
    # slide the first placement right until its box reaches well into the second's
    pl = data["sheets"][0]["placements"][0]
    x0, _y0, x1, _y1 = next(p for p in parts if p.name == pl["part"]).shape.bounds
    shift = cell - (x1 - x0) + 0.3 * cell
    pl["x"] += shift
    pl["matrix"][0][2] += shift
    rep = check_layout(data, base_dir=tmp_path)
    over = [p for p in rep.problems if p.kind.value == "overlap"]
    assert over and {p.kind.value for p in rep.problems} == {"overlap"}
    first = (pls[0]["part"], 1)
    assert all(first in {(r.name, r.copy) for r in p.parts} for p in over)


def test_a_file_of_two_remnants_by_name_and_by_bounds(tmp_path, parts_dir):
    """rem.dxf holds two sheets (rem, rem#2 with a defect); each layout sheet finds its own."""
    write_dxf(tmp_path / "rem.dxf", [[(0, 0), (100, 0), (100, 60), (0, 60)]])
    doc = ezdxf.readfile(tmp_path / "rem.dxf")
    doc.modelspace().add_lwpolyline([(200, 0), (250, 0), (250, 40), (200, 40)], close=True)
    doc.modelspace().add_lwpolyline([(210, 10), (220, 10), (220, 20), (210, 20)], close=True)
    doc.saveas(tmp_path / "rem.dxf")
    first = [placement("square", "parts/square.dxf", 1, 10, 10)]
    second = [placement("square", "parts/square.dxf", 2, 225, 10)]
    by_name = layout([sheet("rem.dxf:2", (0, 0, 100, 60), first, index=1, name="rem"),
                      sheet("rem.dxf:2", (200, 0, 250, 40), second, index=2, name="rem#2")])
    assert check_layout(save(tmp_path, by_name)).ok
    by_bounds = copy.deepcopy(by_name)
    for s in by_bounds["sheets"]:
        del s["name"]
    assert check_layout(save(tmp_path, by_bounds)).ok
    into_defect = copy.deepcopy(by_name)
    pl = into_defect["sheets"][1]["placements"][0]
    pl["x"] = pl["matrix"][0][2] = 215.0
    rep = check_layout(save(tmp_path, into_defect))
    assert kinds(rep) == ["in_hole"] and rep.problems[0].sheet == 2
    on_first = copy.deepcopy(by_name)
    on_first["sheets"][0]["placements"] = copy.deepcopy(second)  # x = 225 is off the first remnant
    rep = check_layout(save(tmp_path, on_first))
    assert kinds(rep) == ["outside"] and rep.problems[0].sheet == 1
