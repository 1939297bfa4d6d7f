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

#: corpus cases that misbehave today: case id -> the bug (the owner's module and function)
KNOWN_BUGS = {
    "dxf-coord-nan": "io/contours.py: a NaN vertex coordinate in a DXF POLYLINE reaches shapely "
                     "(GEOSException: CGAlgorithmsDD::orientationIndex) and exits 3; non-finite coordinates "
                     "must be refused with the file and entity (exit 2)",
    "dxf-coord-inf": "io/pieces.py Line/flatten: an infinite vertex coordinate (inf, 1e999) runs through the "
                     "flattening with numpy RuntimeWarnings and exits 3 instead of 2",
    "dxf-tiny-1e-9": "solver/contacts.part_edges: a 1e-9 square is accepted by io, then every edge is below the "
                     "tolerance and np.concatenate([]) raises ValueError (exit 3); io should refuse it as degenerate",
    "dxf-sheet-1e9": "solver/contacts.part_edges: on a 1e9 sheet the tolerance (for_bounds) exceeds the washer's "
                     "edges, none is left and np.concatenate([]) raises ValueError (exit 3)",
    "svg-nested-groups-5000": "io/svg_read.py: 5,000 nested <g> end in RecursionError (exit 3): the recursive "
                              "walks (_report_unseen, svgelements' parse) need a depth limit and an InputError",
    "dxf-circle-without-center": "io/pieces.py _xy/_circle: a CIRCLE without its centre (group 10) gives "
                                 "TypeError: 'NoneType' object is not subscriptable (exit 3)",
    "mut-hook-3-duplicate_span": "io/dxf_read.py _Walker.walk: e.dxf.get('layer') raises DXFAttributeError on "
                                 "an entity without a layer attribute (hook.dxf with a duplicated span: "
                                 "non-unique handles), exit 3",
    "svg-transform-nan": "io/svg_read.py: transform=\"scale(nan)\" is dropped without a word and the rect read "
                         "at scale 1 (inspect reports no warning)",
    "dxf-blocks-nested-40": "io/dxf_read.py _Walker.walk: 'blocks nested deeper than 16 levels' names neither "
                            "the file nor a handle ('INSERT #? in block B24')",
    "dxf-block-self-insert": "io/dxf_read.py _Walker.walk: a block inserting itself is refused, but the message "
                             "names neither the file nor a handle ('INSERT #? in block LOOP')",
}
#: cases that hang today: run inspect only, with a short timeout (each costs its timeout)
HANGS = {
    "svg-use-fanout": "io/svg_read.py: 8 levels of <use> fanning out 10 each (1e8 rects) are expanded by "
                      "svgelements: > 90 s and 700 MB, killed; <use> expansion needs a bound",
}


def _case_params():
    out = []
    for c in corpus.subset():
        marks = [pytest.mark.xfail(strict=True, reason=KNOWN_BUGS[c.id])] if c.id in KNOWN_BUGS else []
        out.append(pytest.param(c, ("inspect", "nest"), id=c.id, marks=marks))
    for cid, why in HANGS.items():
        c = dataclasses.replace(corpus.case(cid), timeout=15)
        out.append(pytest.param(c, ("inspect",), id=cid, marks=[pytest.mark.xfail(strict=True, reason=why)]))
    return out


@pytest.mark.slow
@pytest.mark.parametrize("case,commands", _case_params())
def test_bad_input_through_the_cli(case, commands, tmp_path):
    records = corpus.run_case(case, tmp_path, commands=commands, mem_mb=3072)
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
    if b"nan" in data or b"inf" in data:
        return  # known: KNOWN_BUGS["dxf-coord-nan"], ["dxf-coord-inf"]
    _read_or_input_error(tmp_path, suffix, data, what)


@pytest.mark.xfail(strict=True, reason="io/dxf_read._load: the message quotes ezdxf's exception text, which "
                   "holds the raw line with its newline ('Invalid group code \" 20*297.0\\n\" at line 51'): "
                   "the one-line message of INTERFACE.md becomes two")
def test_a_damaged_dxf_is_refused_in_one_line(tmp_path):
    case = corpus.case("dxf-byteflip-1")
    root = case.materialize(tmp_path)
    with pytest.raises(InputError) as err:
        io.read_file(root / case.target)
    assert "\n" not in str(err.value)


@pytest.mark.xfail(strict=True, reason="io/dxf_read._load (recover mode): ezdxf's logger prints 'recovered "
                   "invalid floating point value ...' lines on stderr beside polyplace's one-line message; "
                   "they should become report warnings, not stray stderr lines")
def test_a_refused_file_prints_one_line_only(tmp_path):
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
