"""``polyplace nest`` through CliRunner on small DXF files with known answers.

Every layout written here is passed through ``check_layout``.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import ezdxf
import pytest
from typer.testing import CliRunner

from conftest import wait_for_cpu
from polyplace_cli.checking import check_layout
from polyplace_cli.cli import app

runner = CliRunner()


def dxf(path: Path, *rings, insunits: int = 4) -> str:
    doc = ezdxf.new("R2000", setup=False)
    doc.header["$INSUNITS"] = insunits  # 4 mm, 1 inch
    msp = doc.modelspace()
    for ring in rings:
        msp.add_lwpolyline(ring, close=True)
    doc.saveas(path)
    return str(path)


def rect(x0, y0, x1, y1):
    return [(x0, y0), (x1, y0), (x1, y1), (x0, y1)]


def nest(tmp_path: Path, *args: str, check: bool = True):
    out = tmp_path / "out"
    res = runner.invoke(app, ["nest", *args, "--out", str(out), "--json"])
    layout = None
    if (out / "layout.json").exists():
        layout = json.loads((out / "layout.json").read_text())
        if check:
            rep = check_layout(out / "layout.json")
            assert rep.ok, [str(p) for p in rep.problems]
    return res, layout


def placements(layout):
    return [p for s in layout["sheets"] for p in s["placements"]]


def test_four_squares_fill_the_sheet_exactly(tmp_path):
    sq = dxf(tmp_path / "sq.dxf", rect(0, 0, 50, 50))
    res, lay = nest(tmp_path, "100x100", f"{sq}:4", "--sheets", "1")
    assert res.exit_code == 0, res.output
    assert len(placements(lay)) == 4 and lay["unplaced"] == []
    assert lay["sheets"][0]["utilization"] == pytest.approx(1.0)
    summary = json.loads(res.stdout)
    assert summary["placed"] == 4 and summary["sheets"] == 1


def test_a_part_that_fits_only_mirrored(tmp_path):
    pocket = dxf(tmp_path / "pocket.dxf", [(0, 0), (10, 0), (0, 10)])
    tri = dxf(tmp_path / "tri.dxf", [(0, 0), (10, 0), (10, 10)])
    res, lay = nest(tmp_path, pocket, tri, "--rotations", "0")
    assert res.exit_code == 1
    assert [u["reason"] for u in lay["unplaced"]] == ["no feasible placement at its allowed angles on any sheet"]
    res, lay = nest(tmp_path, pocket, tri, "--rotations", "0", "--mirror")
    assert res.exit_code == 0, res.output
    (p,) = placements(lay)
    assert p["mirrored"] is True
    assert lay["options"]["mirror"] is True and lay["options"]["rotations"] == [0.0]


def test_a_part_that_fits_only_inside_another_ones_hole(tmp_path):
    frame = dxf(tmp_path / "frame.dxf", rect(0, 0, 100, 100), rect(30, 30, 70, 70))
    plug = dxf(tmp_path / "plug.dxf", rect(0, 0, 40, 40))
    res, lay = nest(tmp_path, "100x100", frame, plug, "--sheets", "1")
    assert res.exit_code == 0, res.output
    (p,) = [p for p in placements(lay) if p["part"] == "plug"]
    (a, b, tx), (c, d, ty) = p["matrix"]
    corners = sorted((round(a * x + b * y + tx, 6), round(c * x + d * y + ty, 6)) for x, y in rect(0, 0, 40, 40))
    assert corners == sorted((float(x), float(y)) for x, y in rect(30, 30, 70, 70))
    res, lay = nest(tmp_path, "100x100", frame, plug, "--sheets", "1", "--no-part-in-part")
    assert res.exit_code == 1
    assert lay["unplaced"][0]["part"] == "plug"
    assert lay["unplaced"][0]["reason"] == "sheet limit reached (--sheets 1)"
    assert lay["options"]["part_in_part"] is False


def test_a_defect_forces_a_second_sheet(tmp_path):
    sheet = dxf(tmp_path / "sheet.dxf", rect(0, 0, 100, 50), rect(30, 20, 70, 30))
    part = dxf(tmp_path / "p.dxf", rect(0, 0, 30, 50))
    res, lay = nest(tmp_path, f"{sheet}:2", f"{part}:3", "--rotations", "0")
    assert res.exit_code == 0, res.output
    assert [len(s["placements"]) for s in lay["sheets"]] == [2, 1]
    res, lay = nest(tmp_path, sheet, f"{part}:3", "--rotations", "0")
    assert res.exit_code == 1
    assert len(lay["sheets"]) == 1 and len(lay["unplaced"]) == 1


def test_spacing_and_margin_are_kept_as_measured_by_the_checker(tmp_path):
    tri = dxf(tmp_path / "tri.dxf", [(0, 0), (20, 0), (10, 15)])
    sq = dxf(tmp_path / "sq.dxf", rect(0, 0, 12, 12))
    out = tmp_path / "out"
    res = runner.invoke(app, ["nest", "200x60", f"{tri}:5", f"{sq}:3", "--spacing", "2", "--margin", "3",
                              "--out", str(out)])
    assert res.exit_code == 0, res.output
    rep = check_layout(out / "layout.json")
    assert rep.ok, [str(p) for p in rep.problems]
    assert rep.least_gap >= 2 - rep.tolerance
    assert rep.least_margin >= 3 - rep.tolerance
    assert rep.least_gap <= 2 * 1.05


def test_a_layout_has_one_unit_the_first_part_files_on_a_rectangle(tmp_path):
    inch = dxf(tmp_path / "a_inch.dxf", rect(0, 0, 1, 1), insunits=1)
    mm = dxf(tmp_path / "b_mm.dxf", rect(0, 0, 25.4, 25.4))
    res, lay = nest(tmp_path, "2x1", inch, mm, "--sheets", "1")
    assert res.exit_code == 0, res.output
    assert lay["units"] == "in"
    assert len(placements(lay)) == 2  # the 25.4 mm square is one inch: both fit the 2 x 1 inch sheet


def test_a_strip_reports_its_length(tmp_path):
    r = dxf(tmp_path / "r.dxf", rect(0, 0, 100, 50))
    res, lay = nest(tmp_path, "strip:100", f"{r}:3")
    assert res.exit_code == 0, res.output
    assert lay["sheets"][0]["length"] == pytest.approx(150.0)
    assert json.loads(res.stdout)["length"] == pytest.approx(150.0)


def _mixed(tmp_path):
    ell = dxf(tmp_path / "ell.dxf", [(0, 0), (20, 0), (20, 5), (5, 5), (5, 20), (0, 20)])
    tri = dxf(tmp_path / "tri.dxf", [(0, 0), (14, 0), (7, 11)])
    return [f"{ell}:4", f"{tri}:5"]


def _without_timing(layout):
    layout = json.loads(json.dumps(layout))
    layout["stats"].pop("seconds", None)
    return layout


def test_same_seed_and_evaluations_give_the_same_layout_json(tmp_path):
    parts = _mixed(tmp_path)
    res1, a = nest(tmp_path / "a", "strip:30", *parts, "--seed", "3", "--evaluations", "150")
    res2, b = nest(tmp_path / "b", "strip:30", *parts, "--seed", "3", "--evaluations", "150")
    assert res1.exit_code == res2.exit_code == 0
    assert _without_timing(a) == _without_timing(b)
    assert a["options"]["seed"] == 3 and a["options"]["evaluations"] == 150


def test_a_time_limited_run_is_reproduced_with_its_evaluation_count(tmp_path):
    parts = _mixed(tmp_path)
    t0 = time.monotonic()
    res, timed = nest(tmp_path / "t", "strip:30", *parts, "--time-limit", "1")
    assert time.monotonic() - t0 < 5.0
    assert res.exit_code == 0
    n = json.loads(res.stdout)["evaluations"]
    res, again = nest(tmp_path / "e", "strip:30", *parts, "--evaluations", str(n))
    assert res.exit_code == 0
    assert placements(timed) == placements(again)


def test_a_time_limited_run_is_reproduced_by_its_count_in_another_process(tmp_path):
    # two fresh processes: their own imports, kernel caches and threads (the kernels' switch at a
    # different question in each is test_search_replay's)
    parts = _mixed(tmp_path)

    def run(out, *budget):
        proc = subprocess.run([sys.executable, "-c", "from polyplace_cli.cli import main; main()", "nest",
                               "strip:30", *parts, *budget, "--out", str(out), "--json"],
                              capture_output=True, text=True, timeout=120,
                              env={**os.environ, "POLYPLACE_STRICT": "0"})
        assert proc.returncode == 0, proc.stderr
        return json.loads(proc.stdout), json.loads((out / "layout.json").read_text())

    summary, timed = run(tmp_path / "t", "--time-limit", "3")
    _, again = run(tmp_path / "e", "--evaluations", str(summary["evaluations"]))
    assert placements(again) == placements(timed)


def test_the_json_summary_is_the_library_call(tmp_path):
    import polyplace_cli
    from polyplace_cli.model import NestOptions, Rotations

    parts = _mixed(tmp_path)
    res, lay = nest(tmp_path, "strip:30", *parts, "--rotations", "2")
    lib = polyplace_cli.nest(["strip:30"], parts, NestOptions(rotations=Rotations.every(2)))
    summary = json.loads(res.stdout)
    assert summary["placed"] == len(lib.placements)
    assert summary["length"] == pytest.approx(lib.sheets[0].length())
    assert [(p["x"], p["y"], p["angle_deg"]) for p in placements(lay)] == \
        [(p.x, p.y, p.angle_deg) for p in lib.placements]


def test_a_part_larger_than_every_sheet_is_an_input_error(tmp_path):
    big = dxf(tmp_path / "big.dxf", rect(0, 0, 300, 300))
    res, lay = nest(tmp_path, "100x100", big)
    assert res.exit_code == 2
    assert "big.dxf" in res.output and "larger than every sheet" in res.output
    assert lay is None and not (tmp_path / "out").exists()


@pytest.mark.parametrize("args,needle", [
    pytest.param(["--rotations", "sideways"], "--rotations", id="bad rotations"),
    pytest.param(["--order", "random"], "--order", id="bad order"),
    pytest.param(["--spacing", "-1"], "--spacing", id="negative spacing"),
])
def test_invalid_options_exit_2(tmp_path, args, needle):
    sq = dxf(tmp_path / "sq.dxf", rect(0, 0, 5, 5))
    res, lay = nest(tmp_path, "100x100", sq, *args)
    assert res.exit_code == 2
    assert needle in res.output
    assert "Traceback" not in res.output


def test_a_job_file_with_options_overridden(tmp_path):
    sq = dxf(tmp_path / "sq.dxf", rect(0, 0, 50, 50))
    job = tmp_path / "job.toml"
    job.write_text('[sheet]\nsource = "100x100"\n\n[[parts]]\nsource = "sq.dxf"\nquantity = 5\n\n'
                   '[options]\nsheets = 1\nseed = 4\n')
    # a job's layout names files as the job does (relative to the job's folder): write it there
    res = runner.invoke(app, ["nest", "--job", str(job), "--seed", "9", "--out", str(tmp_path)])
    assert res.exit_code == 1, res.output  # the fifth square has no room on the one sheet
    rep = check_layout(tmp_path / "layout.json")
    assert rep.ok, [str(p) for p in rep.problems]
    lay = json.loads((tmp_path / "layout.json").read_text())
    assert len(placements(lay)) == 4
    assert lay["options"]["seed"] == 9 and lay["options"]["sheets"] == 1


def test_sigint_writes_the_best_layout_found_so_far(tmp_path):
    parts = _mixed(tmp_path)
    out = tmp_path / "out"
    proc = subprocess.Popen([sys.executable, "-c", "from polyplace_cli.cli import main; main()", "nest",
                             "strip:30", *parts, "--evaluations", "100000000", "--out", str(out), "--json"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env={**os.environ, "POLYPLACE_STRICT": "0"})
    wait_for_cpu(proc, 4.0)  # searching by then, however slow the start
    proc.send_signal(signal.SIGINT)
    stdout, stderr = proc.communicate(timeout=60)
    assert proc.returncode == 0, stderr
    assert "interrupted" in stderr
    summary = json.loads(stdout)
    assert summary["interrupted"] is True and summary["placed"] == 9
    assert check_layout(out / "layout.json").ok



def test_a_layout_names_the_parts_whose_own_rotations_were_in_force(tmp_path):
    """Regression: layout.json's options said rotations [0, 90, 180, 270] (the default) for a run
    whose parts all turned freely (an instance's items without allowed_orientations)."""
    sq = dxf(tmp_path / "sq.dxf", rect(0, 0, 30, 10))
    bar = dxf(tmp_path / "bar.dxf", rect(0, 0, 40, 5))
    job = tmp_path / "job.toml"
    job.write_text('[sheet]\nsource = "100x100"\n\n[[parts]]\nsource = "sq.dxf"\nrotations = [0, 180]\n'
                   'mirror = true\n\n[[parts]]\nsource = "bar.dxf"\n\n[options]\nrotations = 2\n')
    res = runner.invoke(app, ["nest", "--job", str(job), "--out", str(tmp_path), "--json"])
    assert res.exit_code == 0, res.output
    lay = json.loads((tmp_path / "layout.json").read_text())
    assert lay["options"]["rotations"] == [0.0, 180.0] and lay["options"]["mirror"] is False
    # the bar follows the options; the square's own rotations equal them, its mirror does not
    assert lay["options"]["per_part"] == [{"part": "sq", "source": "sq.dxf", "rotations": [0.0, 180.0],
                                           "mirror": True}]
    assert json.loads(res.stdout)["options"]["per_part"] == lay["options"]["per_part"]
    assert check_layout(tmp_path / "layout.json").ok


def test_a_layout_of_parts_that_follow_the_options_has_no_per_part_entry(tmp_path):
    sq = dxf(tmp_path / "sq.dxf", rect(0, 0, 30, 10))
    res, lay = nest(tmp_path, "100x100", sq, "--rotations", "any")
    assert res.exit_code == 0, res.output
    assert lay["options"]["rotations"] == "any" and "per_part" not in lay["options"]


def test_a_job_layout_checks_from_any_folder(tmp_path, monkeypatch):
    """Regression: `nest --job` named sources relative to the job, `check` looks relative to the layout."""
    import ezdxf

    from polyplace_cli.checking import check_layout

    jobs = tmp_path / "jobs"
    (jobs / "parts").mkdir(parents=True)
    doc = ezdxf.new("R2000")
    doc.header["$INSUNITS"] = 4
    doc.modelspace().add_lwpolyline([(0, 0), (10, 0), (10, 5), (0, 5)], close=True)
    doc.saveas(jobs / "parts" / "bar.dxf")
    (jobs / "job.toml").write_text('[sheet]\nsize = [40, 20]\n[[parts]]\nsource = "parts/bar.dxf"\nquantity = 3\n')
    monkeypatch.chdir(tmp_path)
    r = CliRunner().invoke(app, ["nest", "--job", "jobs/job.toml", "--out", "elsewhere/out"])
    assert r.exit_code == 0, r.output
    monkeypatch.chdir(jobs)
    assert check_layout(tmp_path / "elsewhere" / "out" / "layout.json").ok
