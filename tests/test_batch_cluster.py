"""Batches that nest: local processes, a Dask LocalCluster on loopback, and dying workers.

A cluster run must leave the same bytes as a local run (the measured seconds
aside), and a worker killed mid-job must cost nothing but time.
"""

from __future__ import annotations

import json
import os
import re
import signal
import threading
import time
from pathlib import Path

import pytest

from polyplace_cli.batch import BATCH_FILE, Status, run_batch

PARTS = {"bracket": [(0, 0), (120, 0), (120, 20), (20, 20), (20, 60), (0, 60)],
         "plate": [(0, 0), (80, 0), (80, 80), (0, 80)],
         "wedge": [(0, 0), (90, 0), (0, 45)]}


def _dxf(path: Path, ring, hole: float = 0.0) -> None:
    import ezdxf

    doc = ezdxf.new("R2000")
    doc.header["$INSUNITS"] = 4
    msp = doc.modelspace()
    msp.add_lwpolyline(ring, close=True)
    if hole:
        msp.add_circle((40, 40), hole)
    doc.saveas(path)


@pytest.fixture(scope="module")
def jobs(tmp_path_factory) -> list[Path]:
    """Four small jobs with deterministic budgets; one leaves parts unplaced."""
    root = tmp_path_factory.mktemp("jobs")
    (root / "parts").mkdir()
    for name, ring in PARTS.items():
        _dxf(root / "parts" / f"{name}.dxf", ring, hole=15.0 if name == "plate" else 0.0)
    texts = {
        "sheets": """
[sheet]
size = [300, 200]
[[parts]]
source = "parts/bracket.dxf"
quantity = 3
rotations = [0, 180]
[[parts]]
source = "parts/plate.dxf:2"
[options]
spacing = 2
evaluations = 40
""",
        "strip": """
[sheet]
strip_height = 150
[[parts]]
source = "parts"
quantity = 2
[options]
evaluations = 30
seed = 3
""",
        "long": """
# long enough (about 2 s) to be killed mid-job
[sheet]
size = [300, 200]
[[parts]]
source = "parts/bracket.dxf"
quantity = 3
rotations = [0, 180]
[[parts]]
source = "parts/plate.dxf:2"
[options]
spacing = 2
evaluations = 150
""",
        "crowded": """
[sheet]
size = [200, 150]
[[parts]]
source = "parts/wedge.dxf"
[[parts]]
source = "parts/plate.dxf"
quantity = 6
[options]
sheets = 1
evaluations = 60
""",
    }
    paths = []
    for name, text in texts.items():
        (root / f"{name}.toml").write_text(text)
        paths.append(root / f"{name}.toml")
    return paths


#: what differs between two runs on purpose: the measured seconds, and what
#: ezdxf stamps into every DXF it writes (creation times, GUIDs, its own
#: version @ time) -- io's writer does not fix those yet; nothing else may differ
VOLATILE = {
    ".json": [(rb'"seconds": [0-9.eE+-]+', b'"seconds": 0')],
    ".dxf": [(rb"(\$(?:TDCREATE|TDUCREATE|TDUPDATE|TDUUPDATE|FINGERPRINTGUID|VERSIONGUID)\r?\n *\d+\r?\n)[^\r\n]*",
              rb"\1-"),
             (rb"\d+\.\d+\.\d+ @ \d{4}-\d\d-\d\dT[0-9:.+-]+", b"ezdxf @ -")],
}


def tree(folder: Path) -> dict[str, bytes]:
    """Every file under ``folder`` with its bytes, the VOLATILE parts blanked."""
    out = {}
    for p in sorted(folder.rglob("*")):
        if p.is_file():
            data = p.read_bytes()
            for pattern, blank in VOLATILE.get(p.suffix, []):
                data = re.sub(pattern, blank, data)
            out[p.relative_to(folder).as_posix()] = data
    return out


@pytest.fixture(scope="module")
def local_run(jobs, tmp_path_factory):
    out = tmp_path_factory.mktemp("local") / "out"
    lines = []
    report = run_batch(jobs, out, workers=2, progress=lambda r, done, total: lines.append((r.name, done, total)))
    return report, out, lines


def test_local_batch(local_run, jobs):
    report, out, lines = local_run
    assert [r.status for r in report.results] == [Status.OK, Status.OK, Status.OK, Status.UNPLACED]
    assert report.exit_code == 1
    assert sorted(n for n, _, _ in lines) == ["crowded", "long", "sheets", "strip"], "one line per finished job"
    assert [(d, t) for _, d, t in lines] == [(1, 4), (2, 4), (3, 4), (4, 4)]
    summary = json.loads((out / BATCH_FILE).read_text())
    for entry, result in zip(summary["jobs"], report.results):
        layout = json.loads((out / entry["name"] / "layout.json").read_text())
        assert entry["out"] == entry["name"]
        assert entry["sheets"] == len(layout["sheets"]) == layout["stats"]["sheets"]
        assert entry["unplaced"] == len(layout["unplaced"])
        assert entry["placed"] == layout["stats"]["placed"]
        assert entry["utilization"] == pytest.approx(layout["stats"]["utilization"], abs=1e-6)
        assert entry["evaluations"] == result.evaluations
        assert (out / entry["name"] / "sheet-1.dxf").is_file() and (out / entry["name"] / "sheet-1.svg").is_file()
    crowded = json.loads((out / "crowded" / "layout.json").read_text())
    assert {u["part"] for u in crowded["unplaced"]} == {"plate"} and len(crowded["sheets"]) == 1
    assert not [p for p in out.iterdir() if p.name.startswith(".")], "no temporary folder left"
    assert all(r.files == {} and r.out == r.name for r in report.results), "bytes let go once written"


def test_layouts_name_sources_that_check_finds(local_run):
    from polyplace_cli.checking import check_layout

    report, out, _ = local_run
    for r in report.results:
        layout = json.loads((out / r.name / "layout.json").read_text())
        sources = {p["source"] for s in layout["sheets"] for p in s["placements"]}
        assert all(s.startswith("../../") for s in sources), sources
        assert check_layout(out / r.name / "layout.json").ok, r.name


def test_a_part_larger_than_every_sheet_is_invalid_input(jobs, tmp_path):
    """As for `polyplace nest` (exit 2), not a part left unplaced (exit 1)."""
    big = tmp_path / "big.dxf"
    _dxf(big, [(0, 0), (500, 0), (500, 500), (0, 500)])
    job = tmp_path / "big.toml"
    job.write_text(f'[sheet]\nsize = [300, 200]\n[[parts]]\nsource = "{big}"\n')
    report = run_batch([job, jobs[-1]], tmp_path / "out", workers=2)
    assert [r.status for r in report.results] == [Status.INVALID, Status.UNPLACED]
    assert "larger than every sheet" in report.results[0].message and report.exit_code == 2
    assert not (tmp_path / "out" / "big").exists()


def test_the_reported_evaluations_reproduce_a_time_limited_job(jobs, tmp_path):
    parts = jobs[0].parent / "parts"
    text = f"""
[sheet]
size = [300, 200]
[[parts]]
source = "{parts / 'bracket.dxf'}"
quantity = 3
[[parts]]
source = "{parts / 'wedge.dxf'}"
quantity = 2
[options]
"""
    (tmp_path / "a").mkdir()
    (tmp_path / "b").mkdir()
    timed = tmp_path / "a" / "job.toml"
    timed.write_text(text + "time_limit = 1\n")
    first = run_batch([timed], tmp_path / "out-a", workers=1).results[0]
    assert first.status is Status.OK and first.evaluations > 0
    counted = tmp_path / "b" / "job.toml"
    counted.write_text(text + f"evaluations = {first.evaluations}\n")
    again = run_batch([counted], tmp_path / "out-b", workers=1).results[0]
    assert again.evaluations == first.evaluations
    a, b = tree(tmp_path / "out-a" / "job"), tree(tmp_path / "out-b" / "job")
    assert a.keys() == b.keys()
    assert {k: v for k, v in a.items() if k.endswith((".dxf", ".svg"))} == \
        {k: v for k, v in b.items() if k.endswith((".dxf", ".svg"))}
    la, lb = (json.loads(x["layout.json"]) for x in (a, b))
    assert la["sheets"] == lb["sheets"] and la["unplaced"] == lb["unplaced"]


@pytest.mark.parametrize("how", ["ctrl-c", "sigterm"])
def test_ctrl_c_stops_the_batch_and_says_which_jobs_finished(jobs, tmp_path, how):
    """Ctrl-C (SIGINT to the whole process group) or SIGTERM to the batch's process:
    the running job stops at once, not when it finishes; no traceback, no scratch folder left.

    Regression: the workers took the terminal's SIGINT too, and a KeyboardInterrupt
    landing in a temporary folder's finalizer printed a traceback (about 1 run in 8)."""
    import subprocess
    import sys

    long = [j for j in jobs if j.stem == "long"][0]
    endless = tmp_path / "endless.toml"  # would run a minute
    endless.write_text(long.read_text().replace("evaluations = 150", "time_limit = 60")
                       .replace('source = "parts/', f'source = "{long.parent.as_posix()}/parts/'))
    exe = Path(sys.executable).parent / "polyplace"
    out = tmp_path / "out"
    scratch = tmp_path / "tmp"
    scratch.mkdir()
    proc = subprocess.Popen([str(exe), "batch", str(long), str(endless), str(long), "--workers", "1", "--out", str(out)],
                            stderr=subprocess.PIPE, text=True, start_new_session=True,
                            env={**os.environ, "TMPDIR": str(scratch)})
    deadline = time.monotonic() + 60
    while not (out / "long").is_dir() and time.monotonic() < deadline:  # the first job done: inside the endless one
        time.sleep(0.05)
    time.sleep(1.0)
    if how == "ctrl-c":
        os.killpg(proc.pid, signal.SIGINT)  # as a terminal's Ctrl-C: the whole process group
    else:
        os.kill(proc.pid, signal.SIGTERM)  # as `kill`, or a scheduler at its time limit
    _, err = proc.communicate(timeout=30)  # the endless job had some 58 s to go
    assert proc.returncode == 130, err
    assert "Traceback" not in err and "Exception ignored" not in err and "interrupted" in err, err
    summary = json.loads((out / BATCH_FILE).read_text())
    statuses = [j["status"] for j in summary["jobs"]]
    assert statuses == ["ok", "interrupted", "interrupted"], statuses
    assert not [p for p in out.iterdir() if p.name.startswith(".")], "no temporary folder left"
    assert not list(scratch.iterdir()), "no scratch folder left"
    for j in summary["jobs"]:
        assert (out / j["name"]).is_dir() == (j["status"] == "ok")


def _kill_when_running(pids, delay: float, killed: list) -> threading.Thread:
    """Kill the first process in ``pids()`` after ``delay`` seconds of the job running."""
    def run():
        deadline = time.monotonic() + 30
        while time.monotonic() < deadline:
            found = pids()
            if found:
                time.sleep(delay)
                os.kill(found[0], signal.SIGKILL)
                killed.append(found[0])
                return
            time.sleep(0.02)

    t = threading.Thread(target=run, daemon=True)
    t.start()
    return t


def test_a_local_worker_killed_mid_job_costs_only_time(local_run, jobs, tmp_path):
    psutil = pytest.importorskip("psutil")
    _, out, _ = local_run
    me = psutil.Process()
    killed: list[int] = []
    # the pool's processes are forked: they share our command line (a Dask nanny's is different)
    watcher = _kill_when_running(lambda: [c.pid for c in me.children() if c.cmdline() == me.cmdline()], 0.3, killed)
    long = [j for j in jobs if j.stem == "long"]
    report = run_batch(long, tmp_path / "out", workers=1)
    watcher.join()
    assert killed, "a worker process was killed"
    (result,) = report.results
    assert result.status is Status.OK and result.attempts == 2, "the job ran again, once"
    assert not result.worker.endswith(f":{killed[0]}")
    got = tree(tmp_path / "out")
    assert {k: v for k, v in got.items() if k != BATCH_FILE} == \
        {k: v for k, v in tree(out).items() if k.startswith("long/")}, "the rerun wrote the same bytes"


def test_jobs_queued_behind_a_dying_job_are_not_blamed(jobs, tmp_path, monkeypatch):
    """Regression: every unfinished job counted an attempt when a pool broke, so
    a job that kills its worker each time took the jobs queued behind it down too."""
    import polyplace_cli.batch as batch

    monkeypatch.setattr(batch, "ATTEMPTS", 2)
    psutil = pytest.importorskip("psutil")
    me = psutil.Process()
    stop = threading.Event()

    def killer():  # kill the first two pool processes once each has run 0.3 s
        seen: dict[int, float] = {}
        killed = 0
        while killed < 2 and not stop.is_set():
            for c in me.children():
                try:  # a child that just exited is a zombie until reaped: psutil raises on it
                    ours = c.cmdline() == me.cmdline()
                except psutil.Error:
                    continue
                if ours:
                    first = seen.setdefault(c.pid, time.monotonic())
                    if time.monotonic() - first > 0.3 and c.is_running():
                        try:
                            os.kill(c.pid, signal.SIGKILL)
                            killed += 1
                        except ProcessLookupError:
                            pass
            time.sleep(0.02)

    thread = threading.Thread(target=killer, daemon=True)
    thread.start()
    long = [j for j in jobs if j.stem == "long"]
    try:
        report = run_batch(long * 3, tmp_path / "out", workers=1)
    finally:
        stop.set()
        thread.join()
    # one worker, jobs in order: the first job dies twice (ERROR); the two queued behind it still run
    assert [r.status for r in report.results] == [Status.ERROR, Status.OK, Status.OK]
    assert [r.attempts for r in report.results] == [2, 1, 1]

# --------------------------------------------------------------------------- Dask


@pytest.fixture(scope="module")
def cluster():
    dd = pytest.importorskip("dask.distributed")
    with dd.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                         dashboard_address=None, silence_logs=40) as c:
        yield c


def test_a_cluster_run_writes_what_a_local_run_writes(cluster, local_run, jobs, tmp_path):
    _, out, _ = local_run
    report = run_batch(jobs, tmp_path / "out", scheduler=cluster.scheduler_address)
    assert report.exit_code == 1 and report.workers == 2
    assert tree(tmp_path / "out") == tree(out)


def test_workers_on_shared_storage_write_the_same(cluster, local_run, jobs, tmp_path):
    _, out, _ = local_run
    some = [j for j in jobs if j.stem in ("sheets", "strip")]
    report = run_batch(some, tmp_path / "out", scheduler=cluster.scheduler_address, shared_storage=True)
    assert report.exit_code == 0
    got = tree(tmp_path / "out")
    assert {k: v for k, v in got.items() if k != BATCH_FILE} == \
        {k: v for k, v in tree(out).items() if k.split("/")[0] in ("sheets", "strip")}


def test_a_dask_worker_killed_mid_job_reruns_elsewhere(cluster, local_run, jobs, tmp_path):
    import dask.distributed as dd

    _, out, _ = local_run
    watch = dd.Client(cluster.scheduler_address, set_as_default=False)
    try:
        def busy_pids():
            busy = [addr for addr, keys in watch.processing().items() if keys]
            if not busy:
                return []
            return list(watch.run(os.getpid, workers=busy[:1]).values())

        killed: list[int] = []
        watcher = _kill_when_running(busy_pids, 0.3, killed)
        long = [j for j in jobs if j.stem == "long"]
        report = run_batch(long, tmp_path / "out", scheduler=cluster.scheduler_address)
        watcher.join()
    finally:
        watch.close()
    assert killed, "a worker was killed"
    assert report.results[0].status is Status.OK
    assert not report.results[0].worker.endswith(f":{killed[0]}"), "the result came from another worker"
    expected = {k: v for k, v in tree(out).items() if k.startswith("long/")}
    got = tree(tmp_path / "out")
    assert {k: v for k, v in got.items() if k.startswith("long/")} == expected
    assert not [p for p in (tmp_path / "out").iterdir() if p.name.startswith(".")]


# --------------------------------------------------------------------------- one task, in this process


def test_a_task_carries_its_inputs_to_workers_without_the_clients_files(jobs, tmp_path):
    """What a Dask worker does, here: the job's files exist only as the bytes sent with it."""
    import shutil

    from polyplace_cli.batch import execute, make_tasks

    root = tmp_path / "client"
    shutil.copytree(jobs[0].parent, root)
    (task,), _ = make_tasks([root / "sheets.toml"], tmp_path / "out", send_inputs=True)
    assert sorted(p.name for p in task.inputs) == ["bracket.dxf", "plate.dxf"]
    shutil.rmtree(root)  # the worker cannot see the client's folders
    result = execute(task)
    assert result.status is Status.OK, result.message
    layout = json.loads(result.files["layout.json"])
    sources = {p["source"] for s in layout["sheets"] for p in s["placements"]}
    assert sources == {"../../client/parts/bracket.dxf", "../../client/parts/plate.dxf"}, \
        "layouts name the client's files, not the worker's copies"


def test_a_worker_of_another_version_refuses_the_job(jobs, tmp_path):
    from dataclasses import replace

    from polyplace_cli.batch import execute, make_tasks

    (task,), _ = make_tasks(jobs[:1], tmp_path / "out", send_inputs=None)
    assert task.inputs is None and all(p.path.is_absolute() for p in task.job.parts)
    result = execute(replace(task, version="0.0.0-other"))
    assert result.status is Status.ERROR and "install the same version" in result.message
    assert result.files == {}


def test_an_unreadable_part_file_makes_the_job_invalid(tmp_path):
    from polyplace_cli.batch import execute, make_tasks

    (tmp_path / "broken.dxf").write_text("this is no DXF\n")
    job = tmp_path / "broken.toml"
    job.write_text('[sheet]\nsize = [100, 100]\n\n[[parts]]\nsource = "broken.dxf"\n')
    (task,), _ = make_tasks([job], tmp_path / "out")
    result = execute(task)
    assert result.status is Status.INVALID and result.files == {}
    assert result.message.startswith(f"{job}:4: part 'broken.dxf': "), result.message
