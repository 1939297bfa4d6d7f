"""Bad input never ends in a traceback, exit 3 or a hang; nests never overlap.

Part 1 runs a representative subset of the adversarial corpus
(tests/corpus.py) through ``polyplace inspect --json`` and ``polyplace nest
... --evaluations 0`` as subprocesses, with a timeout and an address-space
limit: each must exit 2 with one line naming the file, or succeed (with a
warning where the input is malformed); nothing may leak the secret file an
external entity points at. Cases that misbehave today are strict xfails
naming the bug. Hypothesis mutates the sample files and reads them in
process: only ``InputError`` (naming the file) may come out.

Part 2 nests the samples and small random instances (spacing on and off)
and passes every written layout through ``polyplace check``; with
``--spacing D`` the checker's least gap must be at least D - tol.

The full corpus is ``benchmarks/bench_robustness.py``.
"""

from __future__ import annotations

import dataclasses
import json
import warnings
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from typer.testing import CliRunner

import corpus
from polyplace_cli import io
from polyplace_cli.cli import app
from polyplace_cli.errors import InputError

runner = CliRunner()

#: corpus cases that misbehave today: case id -> the bug (the owner's module and function).
#: Fixed since the corpus found them, and kept as plain regression cases of the subset: NaN and
#: infinite DXF coordinates, a 1e-9 part, 5,000 nested <g>, self-inserting and 40-deep blocks
#: unnamed, a CIRCLE without its centre, an entity without a layer, scale(nan), a 10^8 <use>
#: fan-out (was: killed after 90 s at 700 MB), messages of two lines, ezdxf log lines on stderr.
KNOWN_BUGS: dict[str, str] = {}
# fixed: dxf-sheet-1e9 (solver/contacts.part_edges dropped every edge shorter than the tolerance,
# which on a 1e9 sheet is longer than a washer's edges: exit 3)


def _case_params():
    out = []
    for c in corpus.subset():
        marks = [pytest.mark.xfail(strict=True, reason=KNOWN_BUGS[c.id])] if c.id in KNOWN_BUGS else []
        out.append(pytest.param(c, ("inspect", "nest"), id=c.id, marks=marks))
    # refused quickly today; a short timeout so that a regression costs seconds, not minutes
    out.append(pytest.param(dataclasses.replace(corpus.case("svg-use-fanout"), timeout=20), ("inspect", "nest"),
                            id="svg-use-fanout"))
    return out


@pytest.mark.slow
@pytest.mark.parametrize("case,commands", _case_params())
def test_bad_input_through_the_cli(case, commands, tmp_path):
    records = corpus.run_case(case, tmp_path, commands=commands, mem_mb=3072, check=True)
    bad = [f"{r['command']}: {r['verdict']} (exit {r['exit']}): {r['detail']}" for r in records
           if r["verdict"] in corpus.BAD]
    assert not bad, "\n".join(bad)
    if len(records) < 2:
        return
    inspect, nest = records
    if inspect["verdict"].startswith("rejected"):
        # what inspect refuses, nest refuses too (and writes nothing)
        assert nest["verdict"].startswith("rejected"), nest


def test_the_secret_is_never_read_through_any_xml_door(tmp_path):
    """Every case that points an entity, DTD, XInclude, <use> or <image> at a local file: in process, fast."""
    cases = [c for c in corpus.all_cases(0) if c.secret]
    assert len(cases) >= 6
    for case in cases:
        root = case.materialize(tmp_path)
        res = runner.invoke(app, ["inspect", str(root / case.target), "--json"])
        assert corpus.SECRET_MARKER not in res.output, case.id
        assert res.exit_code in (0, 2), (case.id, res.output)
        if res.exception is not None and not isinstance(res.exception, SystemExit):
            raise AssertionError(f"{case.id}: {res.exception!r}")


def _read_or_input_error(tmp_path: Path, suffix: str, data: bytes, what) -> None:
    path = tmp_path / f"m{suffix}"
    path.write_bytes(data)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            io.read_file(path)
    except InputError as err:
        assert path.name in str(err), f"{what}: {err}"


_strategies = corpus.strategies()


@settings(max_examples=60, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])
@given(_strategies["mutated"])
def test_mutated_samples_read_or_raise_input_error(tmp_path, mutated):
    suffix, data, names = mutated
    _read_or_input_error(tmp_path, suffix, data, names)


@settings(max_examples=80, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])
@given(_strategies["polygon_dxf"])
def test_random_rings_read_or_raise_input_error(tmp_path, ring):
    suffix, data, what = ring
    _read_or_input_error(tmp_path, suffix, data, what)


def test_a_damaged_dxf_is_refused_in_one_line(tmp_path):
    """Regression: the message quoted ezdxf's exception text with a raw file line and its newline."""
    case = corpus.case("dxf-byteflip-1")
    root = case.materialize(tmp_path)
    with pytest.raises(InputError) as err:
        io.read_file(root / case.target)
    assert "\n" not in str(err.value)


def test_a_refused_file_prints_one_line_only(tmp_path):
    """Regression: ezdxf's recover-mode log lines were printed on stderr beside the one-line message."""
    case = corpus.case("dxf-number-space")
    root = case.materialize(tmp_path)
    run = corpus.run_cli(["inspect", str(root / case.target)], timeout=60)
    assert run.returncode == 2
    assert len(run.stderr.strip().splitlines()) == 1, run.stderr


# --------------------------------------------------------------------------- nothing overlapping

COUNTS = {"layouts": 0, "parts": 0, "overlaps": 0}


def _nest_and_check(tmp_path: Path, name: str, sheet: str, parts: list[str], opts: list[str], spacing: float):
    out = tmp_path / name
    res = runner.invoke(app, ["nest", sheet, *parts, *opts, "--out", str(out), "--json"])
    assert res.exit_code in (0, 1), res.output
    chk = runner.invoke(app, ["check", str(out / "layout.json"), "--json"])
    doc = json.loads(chk.stdout)
    COUNTS["layouts"] += 1
    COUNTS["parts"] += doc["parts"]
    COUNTS["overlaps"] += doc["counts"].get("overlap", 0)
    assert chk.exit_code == 0, doc["problems"]
    if spacing and doc["least_gap"] is not None:
        assert doc["least_gap"] >= spacing - doc["tolerance"], (doc["least_gap"], spacing)
    summary = json.loads(res.stdout)
    assert doc["parts"] == summary["placed"]
    return doc


def _instances(tmp_path):
    items = list(corpus.nest_instances(tmp_path, n_random=6))
    # the sample runs with rotations "any" and strips are the benchmark's; keep two sample runs here
    return [it for it in items if it[0] in ("samples-spacing", "samples-x3-rect") or it[0].startswith("random")]


@pytest.mark.slow
def test_every_layout_checks_clean(tmp_path):
    items = _instances(tmp_path)
    for name, sheet, parts, opts, spacing in items:
        _nest_and_check(tmp_path, name, sheet, parts, opts, spacing)
    assert COUNTS["layouts"] == len(items) and COUNTS["overlaps"] == 0
    assert COUNTS["parts"] > 40


def test_reading_many_small_contours_stays_small(tmp_path):
    """Regression: reading cost 0.6 MB per contour (1,000 r = 1 circles peaked at 680 MB, 20,000 ran out of
    3 GiB) until 70b7c33 took a drawing's extent from quarter points instead of a 1e-9 flattening."""
    f = tmp_path / "circles.dxf"
    f.write_bytes(corpus.dxf_text("".join(corpus.dxf_circle((i * 3.0, 0), 1) for i in range(1000))))
    run = corpus.run_cli(["inspect", str(f), "--json"], timeout=120, mem_mb=4096)
    assert run.returncode == 0, run.stderr
    assert len(json.loads(run.stdout)["files"][0]["parts"]) == 1000
    assert run.maxrss_mb < 400, f"peak {run.maxrss_mb:.0f} MB for 1,000 circles"


@pytest.mark.slow
def test_a_part_of_100k_vertices_that_fits_is_placed(tmp_path):
    import polyplace_cli
    from polyplace_cli.model import NestOptions, Rotations

    f = tmp_path / "disc.dxf"
    f.write_bytes(corpus.case("dxf-100k-vertices").files["m.dxf"](tmp_path))
    layout = polyplace_cli.nest(["1000x1000"], [str(f)], NestOptions(rotations=Rotations.of([0]), evaluations=0))
    assert not layout.unplaced, layout.unplaced[0].reason
    assert len(layout.placements) == 1
