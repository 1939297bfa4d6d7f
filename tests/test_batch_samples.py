"""samples/ci: the jobs and the GitHub Actions workflow run as CI would run them."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from polyplace_cli.job import load_job

ROOT = Path(__file__).resolve().parents[1]
CI = ROOT / "samples" / "ci"


def workflow_steps() -> dict[str, dict]:
    yaml = pytest.importorskip("yaml")
    flow = yaml.safe_load((CI / "nest.yml").read_text())
    (job,) = flow["jobs"].values()
    return {s.get("name", s.get("uses", "")): s for s in job["steps"]}


def test_the_sample_jobs_are_valid():
    jobs = sorted(CI.glob("*.toml"))
    assert 2 <= len(jobs) <= 3
    for path in jobs:
        job = load_job(path)
        assert job.options.evaluations is not None and job.options.time_limit is None, \
            f"{path.name}: CI jobs need a deterministic budget"


def test_the_workflow_installs_runs_uploads_and_fails_on_unplaced_parts():
    steps = workflow_steps()
    assert steps["Install polyplace"]["run"].startswith("pip install .")
    batch = steps["Nest every job"]["run"]
    assert batch.startswith("polyplace batch samples/ci/*.toml")
    assert "|| true" not in batch and "continue-on-error" not in steps["Nest every job"], \
        "exit 1 (unplaced parts) must fail the workflow"
    upload = steps["Upload the layouts"]
    assert upload["uses"].startswith("actions/upload-artifact@") and upload["if"] == "always()"
    assert upload["with"]["path"].rstrip("/") == batch.split("--out ")[1].split()[0]


@pytest.fixture(scope="module")
def ci_run(tmp_path_factory):
    """The workflow's batch and check steps, run in a checkout-like folder."""
    steps = workflow_steps()
    work = tmp_path_factory.mktemp("checkout")
    (work / "samples").symlink_to(ROOT / "samples")
    env = {**os.environ, "PATH": f"{Path(sys.executable).parent}{os.pathsep}{os.environ.get('PATH', '')}"}
    runs = {}
    for name in ("Nest every job", "Check every layout"):
        runs[name] = subprocess.run(["bash", "-eo", "pipefail", "-c", steps[name]["run"]], cwd=work, env=env,
                                    capture_output=True, text=True, timeout=120)
    return work, runs


def test_the_sample_batch_places_every_part(ci_run):
    work, runs = ci_run
    batch = runs["Nest every job"]
    assert batch.returncode == 0, batch.stderr
    out = work / "nest-out"
    summary = json.loads((out / "batch.json").read_text())
    assert json.loads((work / "nest-out.json").read_text()) == summary, "--json prints batch.json"
    names = sorted(p.stem for p in CI.glob("*.toml"))
    assert [j["name"] for j in summary["jobs"]] == names
    for entry in summary["jobs"]:
        assert entry["status"] == "ok" and entry["unplaced"] == 0, entry
        layout = json.loads((out / entry["name"] / "layout.json").read_text())
        assert layout["stats"]["placed"] == entry["placed"] == entry["parts"] > 0
    lines = [line for line in batch.stderr.splitlines() if line.startswith("[")]
    assert len(lines) == len(names), "one progress line per job"
    assert "\x1b[" not in batch.stderr, "no colour where stderr is not a terminal"


def test_every_sample_layout_passes_check(ci_run):
    _, runs = ci_run
    check = runs["Check every layout"]
    assert check.returncode == 0, check.stdout + check.stderr
    assert check.stdout.count("ok:") == len(list(CI.glob("*.toml")))


def test_parts_in_inches_join_a_layout_in_mm():
    """Regression: with no file sheet, parts were read in their own units and
    an inch part landed 25.4 times too small in a mm layout."""
    job = load_job(CI / "strip.toml")
    _, parts, _ = job.resolve()
    assert {p.units for p in parts} == {"mm"}
    inch = next(p for p in parts if p.name == "plate_in")
    assert inch.unit_scale == pytest.approx(25.4)


def test_a_job_names_its_files_as_nest_names_its_arguments(monkeypatch):
    """Without for_output, layouts name files by their path from where the job
    was loaded, which polyplace check finds from there (as for nest's arguments)."""
    monkeypatch.chdir(ROOT)
    sheets, parts, _ = load_job("samples/ci/sheet.toml").resolve()
    assert sheets[0].source == "samples/ci/../sheet.dxf"
    assert {p.source for p in parts} == {f"samples/ci/../parts/{n}" for n in ("bracket.dxf", "washer.dxf", "gasket.svg")}
    assert all(Path(p.source).is_file() for p in parts)


def test_a_terminal_gets_a_progress_bar_and_the_same_lines(tmp_path):
    pty = pytest.importorskip("pty")
    master, slave = pty.openpty()
    exe = Path(sys.executable).parent / "polyplace"
    proc = subprocess.Popen([str(exe), "batch", str(CI / "strip.toml"), "--out", str(tmp_path / "out")],
                            stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=slave)
    os.close(slave)
    chunks = []
    while True:
        try:
            data = os.read(master, 65536)
        except OSError:  # EIO: the other end closed
            break
        if not data:
            break
        chunks.append(data)
    os.close(master)
    assert proc.wait(timeout=120) == 0
    shown = b"".join(chunks).decode("utf-8", "replace")
    assert "[1/1] strip: ok, 1 sheet" in shown
    assert "\x1b[" in shown and "1/1" in shown, "a live bar, drawn with terminal codes"
