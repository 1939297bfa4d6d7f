"""Batch machinery that needs no nesting: names, invalid jobs, atomic writes, exit codes."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import pytest
from typer.testing import CliRunner

from polyplace_cli.batch import (BATCH_FILE, BatchReport, JobResult, Status, _folder_names, make_tasks,
                                 run_batch, write_job_files)
from polyplace_cli.cli import app
from polyplace_cli.errors import InputError

ROOT = Path(__file__).resolve().parents[1]


def test_folder_names_are_stems_made_unique():
    paths = [Path("a/plate.toml"), Path("b/plate.toml"), Path("c/Plate.toml"), Path("d/my job.toml"),
             Path("e/.hidden.toml")]
    assert _folder_names(paths) == ["plate", "plate-2", "Plate-3", "my_job", "job.hidden"]


@pytest.mark.parametrize(("statuses", "code"), [
    pytest.param([], 0, id="no jobs"),
    pytest.param(["ok", "ok"], 0, id="all placed"),
    pytest.param(["ok", "unplaced"], 1, id="some unplaced"),
    pytest.param(["unplaced", "invalid", "ok"], 2, id="invalid beats unplaced"),
    pytest.param(["invalid", "error"], 3, id="internal error beats invalid"),
    pytest.param(["error", "interrupted", "ok"], 130, id="interrupted"),
])
def test_exit_code_is_the_worst_job(tmp_path, statuses, code):
    results = [JobResult(i, f"j{i}", f"j{i}.toml", Status(s)) for i, s in enumerate(statuses)]
    report = BatchReport(results, tmp_path, 1, "local")
    assert report.exit_code == code
    assert report.to_json()["stats"]["exit_code"] == code


def result_with(files: dict[str, bytes], name: str = "plate") -> JobResult:
    return JobResult(0, name, "plate.toml", Status.OK, files=files)


def test_job_files_replace_an_earlier_run_whole(tmp_path):
    write_job_files(tmp_path, result_with({"layout.json": b"old", "sheet-2.dxf": b"old"}))
    write_job_files(tmp_path, result_with({"layout.json": b"new", "sheet-1.dxf": b"new"}))
    folder = tmp_path / "plate"
    assert sorted(p.name for p in folder.iterdir()) == ["layout.json", "sheet-1.dxf"]
    assert (folder / "layout.json").read_bytes() == b"new"
    assert [p.name for p in tmp_path.iterdir()] == ["plate"], "no temporary folder left"


def test_a_failed_write_keeps_the_earlier_run(tmp_path):
    write_job_files(tmp_path, result_with({"layout.json": b"old"}))
    # "x" as a file and as a folder cannot both be written: the write fails midway
    with pytest.raises(OSError):
        write_job_files(tmp_path, result_with({"layout.json": b"new", "x": b"1", "x/y": b"2"}))
    assert (tmp_path / "plate" / "layout.json").read_bytes() == b"old"
    assert [p.name for p in tmp_path.iterdir()] == ["plate"], "no temporary folder left"


def test_a_job_without_results_removes_stale_ones(tmp_path):
    write_job_files(tmp_path, result_with({"layout.json": b"old"}))
    write_job_files(tmp_path, JobResult(0, "plate", "plate.toml", Status.INVALID, message="bad"))
    assert not (tmp_path / "plate").exists()
    (tmp_path / "mine").mkdir()
    (tmp_path / "mine" / "notes.txt").write_text("not ours")
    write_job_files(tmp_path, JobResult(0, "mine", "mine.toml", Status.INVALID, message="bad"))
    assert (tmp_path / "mine" / "notes.txt").exists(), "a folder without a layout.json is not ours to delete"


BAD_JOB = '[sheet]\nsize = [100, 100]\n[[parts]]\nsource = "missing.dxf"\n'


def test_invalid_jobs_are_reported_not_run(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text(BAD_JOB)
    tasks, invalid = make_tasks([bad, tmp_path / "absent.toml"], tmp_path / "out")
    assert tasks == []
    assert [r.status for r in invalid] == [Status.INVALID, Status.INVALID]
    assert invalid[0].message.startswith(f"{bad}:4: parts[1].source: no such file")
    assert "no such job file" in invalid[1].message


def test_a_batch_of_invalid_jobs_writes_its_summary(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text(BAD_JOB)
    seen = []
    report = run_batch([bad], tmp_path / "out", progress=lambda r, done, total: seen.append((r.name, done, total)))
    assert report.exit_code == 2 and seen == [("bad", 1, 1)]
    summary = json.loads((tmp_path / "out" / BATCH_FILE).read_text())
    assert summary["format"] == "polyplace.batch"
    (entry,) = summary["jobs"]
    assert entry["status"] == "invalid" and entry["out"] is None and "parts[1].source" in entry["message"]
    assert summary["stats"] == {"jobs": 1, "ok": 0, "unplaced": 0, "invalid": 1, "error": 0, "interrupted": 0,
                                "exit_code": 2}


def test_batch_arguments_are_checked(tmp_path):
    with pytest.raises(InputError, match="at least one job"):
        run_batch([], tmp_path)
    with pytest.raises(InputError, match="--workers"):
        run_batch([tmp_path / "x.toml"], tmp_path, workers=0)
    with pytest.raises(InputError, match="--shared-storage applies to --scheduler"):
        run_batch([tmp_path / "x.toml"], tmp_path, shared_storage=True)


def test_cli_reports_invalid_jobs_with_exit_2(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text(BAD_JOB)
    result = CliRunner().invoke(app, ["batch", str(bad), "--out", str(tmp_path / "out"), "--json"])
    assert result.exit_code == 2, result.output
    assert json.loads(result.stdout)["jobs"][0]["status"] == "invalid"
    assert "[1/1] bad: invalid: " in result.stderr
    assert "Traceback" not in result.output


def test_scheduler_without_dask_says_how_to_install(tmp_path, monkeypatch):
    from polyplace_cli.distributed import require_dask

    monkeypatch.setitem(sys.modules, "dask.distributed", None)
    with pytest.raises(InputError, match=r"pip install 'polyplace\[distributed\]'"):
        require_dask()


def test_unreachable_scheduler_is_an_input_error(tmp_path, monkeypatch):
    pytest.importorskip("dask.distributed")
    import polyplace_cli.distributed as dist

    (tmp_path / "part.dxf").write_text("")
    job = tmp_path / "job.toml"
    job.write_text('[sheet]\nsize = [100, 100]\n[[parts]]\nsource = "part.dxf"\n')

    monkeypatch.setattr(dist, "CONNECT_TIMEOUT", 1)
    with pytest.raises(InputError, match="cannot reach a Dask scheduler"):
        run_batch([job], tmp_path / "out", scheduler="tcp://127.0.0.1:9")


def test_results_never_replace_inputs_or_foreign_folders(tmp_path):
    parts = tmp_path / "parts"
    parts.mkdir()
    (parts / "a.dxf").write_text("")
    job = tmp_path / "parts.toml"  # its folder would be tmp_path/parts, the input folder
    job.write_text('[sheet]\nsize = [100, 100]\n[[parts]]\nsource = "parts/a.dxf"\n')
    other = tmp_path / "notes.toml"
    other.write_text('[sheet]\nsize = [100, 100]\n[[parts]]\nsource = "parts/a.dxf"\n')
    (tmp_path / "notes").mkdir()
    (tmp_path / "notes" / "todo.txt").write_text("mine")
    report = run_batch([job, other], tmp_path, workers=1)
    assert [r.status for r in report.results] == [Status.INVALID, Status.INVALID]
    assert "would hold the input" in report.results[0].message
    assert "refusing to replace" in report.results[1].message
    assert (parts / "a.dxf").exists() and (tmp_path / "notes" / "todo.txt").read_text() == "mine"
    assert report.exit_code == 2


@pytest.mark.parametrize("address", [
    pytest.param("nonsense", id="no port"),
    pytest.param("tcp://127.0.0.1:notaport", id="port not a number"),
])
def test_a_malformed_scheduler_address_is_an_input_error(address):
    pytest.importorskip("dask.distributed")
    from polyplace_cli.distributed import check_address

    with pytest.raises(InputError, match="not a scheduler address"):
        check_address(address)


def test_well_formed_scheduler_addresses_pass():
    pytest.importorskip("dask.distributed")
    from polyplace_cli.distributed import check_address

    for address in ("tcp://10.0.0.5:8786", "127.0.0.1:8786", "tls://host.example:8786"):
        check_address(address)


def test_a_folder_of_jobs_gives_its_toml_files_in_order(tmp_path):
    from polyplace_cli.batch import expand_jobs

    (tmp_path / "jobs").mkdir()
    for name in ("b.toml", "a.toml", "notes.txt"):
        (tmp_path / "jobs" / name).write_text("")
    assert expand_jobs([tmp_path / "jobs", "x.toml"]) == [tmp_path / "jobs" / "a.toml", tmp_path / "jobs" / "b.toml",
                                                         Path("x.toml")]
    (tmp_path / "none").mkdir()
    with pytest.raises(InputError, match="holds no .toml job file"):
        expand_jobs([tmp_path / "none"])


def _batch_after_a_nest(tmp_path, evaluations: int, check: str = "", env=None):
    """In a fresh process: a strip nest of samples/ci/strip.toml, then ``check``, then run_batch of
    the same job with one forked worker; the batch must end (exit code 0) within the timeout."""
    import os
    import subprocess
    import sys

    code = f"""
import os
os.chdir({str(ROOT)!r})
from polyplace_cli import nest
from polyplace_cli.batch import run_batch
from polyplace_cli.job import load_job
from polyplace_cli.nesting import separate
sheets, parts, options = load_job("samples/ci/strip.toml").with_overrides(evaluations={evaluations}).resolve()
nest(sheets, parts, options)
{check}
report = run_batch(["samples/ci/strip.toml"], {str(tmp_path / "out")!r}, workers=1)
print(report.exit_code)
"""
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60,
                         env={**os.environ, **(env or {})})
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip().splitlines()[-1] == "0"


def test_a_batch_after_a_strip_nest_in_the_same_process_does_not_hang(tmp_path):
    """Regression: a strip nest compiles the separator's kernels in a thread (Search._warm_kernels);
    run_batch then forked its workers while the thread held numba's and the import system's locks,
    and the workers waited for them forever (the README's library example hung). A fork now waits for
    the thread. An empty NUMBA_CACHE_DIR keeps the thread compiling for seconds."""
    _batch_after_a_nest(tmp_path, 5, env={"NUMBA_CACHE_DIR": str(tmp_path / "numba")})


def test_a_batch_after_a_squeeze_in_the_same_process_does_not_hang(tmp_path):
    """Regression: a squeeze makes the separator's threads once per process (a thread pool then, the
    calling thread's helpers now); run_batch's workers, forked after it, inherited them without their
    threads, and their first round waited forever."""
    _batch_after_a_nest(tmp_path, 3000, check='assert separate._HELPERS.helpers, "the nest squeezed"')
