"""Faults and determinism of ``polyplace nest`` as a process: interrupts, atomic writes, time limit, same bytes.

Each run is a real subprocess (the signals and the exit codes are the
process's), with an address-space limit (tests/corpus.run_cli). Every
layout written is passed through ``check_layout``.

INTERFACE.md: an interrupted run writes the best complete layout found so
far and says so, exit 0 (all placed) or 1 (some unplaced); a second Ctrl+C
ends at once (exit 130) writing nothing; no file is ever half-written;
``--time-limit`` is honoured to within max(1 s, 5 %); same input, options,
seed and ``--evaluations`` give the same layout.json (timing aside), DXF and
SVG, byte for byte.
"""

from __future__ import annotations

import json
import os
import random
import shlex
import signal
import subprocess
import sys
import time
import xml.etree.ElementTree as ET
from pathlib import Path

import ezdxf
import pytest

import corpus
from conftest import INSTANCES, need_shared, wait_for_cpu
from polyplace_cli.checking import check_layout

SHIRTS = INSTANCES / "shirts.json"


def _instance(tmp_path: Path) -> list[str]:
    """SHEET and PARTS of a sizeable instance: shirts on strip:40, or 60 generated parts when ../shared is absent."""
    if SHIRTS.exists():
        return ["strip:40", str(SHIRTS)]
    return ["strip:200", *corpus.random_instance(tmp_path / "gen", seed=11, n_types=30)]


def _popen(args: list[str]) -> subprocess.Popen:
    return subprocess.Popen(corpus.polyplace_argv() + args, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, env={**os.environ, "POLYPLACE_STRICT": "0"})


def _whole(out: Path) -> list[str]:
    """Problems with what is in ``out``: hidden temporaries, files that do not parse."""
    bad = []
    if not out.exists():
        return bad
    for f in sorted(out.iterdir()):
        if f.name.startswith(".") or f.suffix == ".tmp":
            bad.append(f"temporary left behind: {f.name}")
        elif f.name == "layout.json":
            try:
                json.loads(f.read_text())
            except ValueError as err:
                bad.append(f"layout.json does not parse: {err}")
        elif f.suffix == ".dxf":
            try:
                ezdxf.readfile(str(f))
            except Exception as err:  # noqa: BLE001 - ezdxf as the independent validator
                bad.append(f"{f.name} does not parse: {err}")
        elif f.suffix == ".svg":
            try:
                ET.parse(f)
            except ET.ParseError as err:
                bad.append(f"{f.name} does not parse: {err}")
    return bad


def _wait_for_search(proc: subprocess.Popen, seconds: float) -> None:
    wait_for_cpu(proc, seconds)  # searching by then, however slow the start
    assert proc.poll() is None, "the run ended before it was interrupted: " + proc.stderr.read()


@pytest.mark.slow
@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_sigint_writes_the_best_complete_layout_and_says_so(tmp_path, sig):
    # Ctrl+C, or a scheduler's or CI runner's SIGTERM: the same stop, the same complete output
    out = tmp_path / "out"
    proc = _popen(["nest", *_instance(tmp_path), "--time-limit", "600", "--out", str(out), "--json"])
    _wait_for_search(proc, 10.0)
    t0 = time.monotonic()
    proc.send_signal(sig)
    stdout, stderr = proc.communicate(timeout=120)
    stopped_in = time.monotonic() - t0
    summary = json.loads(stdout)
    assert proc.returncode == (1 if summary["unplaced"] else 0), stderr
    assert "interrupted: wrote the best layout found so far" in stderr
    assert summary["interrupted"] is True
    assert summary["placed"] + len(summary["unplaced"]) == summary["parts"]
    assert stopped_in < 30, f"the first Ctrl+C took {stopped_in:.1f} s to end the run"
    assert _whole(out) == []
    rep = check_layout(out / "layout.json")
    assert rep.ok, [str(p) for p in rep.problems]
    layout = json.loads((out / "layout.json").read_text())
    assert len([p for s in layout["sheets"] for p in s["placements"]]) == summary["placed"]


@pytest.mark.slow
@pytest.mark.parametrize("gap", [0.3], ids=["0.3 s apart"])
def test_a_second_sigint_ends_at_once_with_nothing_half_written(tmp_path, gap):
    out = tmp_path / "out"
    proc = _popen(["nest", *_instance(tmp_path), "--time-limit", "600", "--out", str(out), "--json"])
    _wait_for_search(proc, 4.0)
    proc.send_signal(signal.SIGINT)
    time.sleep(gap)
    t0 = time.monotonic()
    proc.send_signal(signal.SIGINT)
    stdout, stderr = proc.communicate(timeout=60)
    assert time.monotonic() - t0 < 10
    # a traceback is a failure, except the one of the known bug below (the second Ctrl+C raised
    # inside a weakref callback is swallowed: test_a_second_sigint_inside_a_callback_is_not_lost)
    if "Traceback" in stderr:
        assert "Exception ignored in" in stderr and "KeyboardInterrupt" in stderr, stderr
    # either the second Ctrl+C came while writing was still ahead (130, nothing written), or
    # the complete layout was already written (0/1, or 130 / killed by that SIGINT after
    # writing) -- never something in between
    assert proc.returncode in (130, -signal.SIGINT, 0, 1), stderr
    assert _whole(out) == []
    if proc.returncode == 130:
        assert "interrupted" in stderr
    if (out / "layout.json").exists():
        assert check_layout(out / "layout.json").ok


def test_an_interrupt_while_writing_leaves_old_files_or_new_ones_never_half(tmp_path, monkeypatch):
    """write_atomic interrupted in the middle of writing one file: the file keeps its old bytes, no temporary."""
    from polyplace_cli.io import atomic

    target = tmp_path / "out" / "layout.json"
    atomic.write_atomic(target, "old")
    real_fdopen = os.fdopen

    class Boom:
        def __init__(self, fd, mode):
            self.fh = real_fdopen(fd, mode)

        def __enter__(self):
            return self

        def __exit__(self, *exc):
            self.fh.close()

        def write(self, raw):
            self.fh.write(raw[: len(raw) // 2])
            raise KeyboardInterrupt

    monkeypatch.setattr(atomic.os, "fdopen", Boom)
    with pytest.raises(KeyboardInterrupt):
        atomic.write_atomic(target, "new content " * 1000)
    assert target.read_text() == "old"
    assert sorted(p.name for p in target.parent.iterdir()) == ["layout.json"]


def test_an_interrupt_between_files_leaves_one_runs_set(tmp_path, monkeypatch):
    """Regression: write_layout replaced the files one by one, so an interrupt after layout.json left it
    beside the previous run's sheet files."""
    from polyplace_cli import api, io
    from polyplace_cli.io import atomic, layout_write
    from polyplace_cli.model import NestOptions

    sq = corpus.dxf_text(corpus.dxf_polyline([(0, 0), (10, 0), (10, 10), (0, 10)]))
    (tmp_path / "sq.dxf").write_bytes(sq)
    out = tmp_path / "out"
    first = api.nest(["100x100"], [f"{tmp_path / 'sq.dxf'}:2"], NestOptions(evaluations=0))
    io.write_layout(first, out)
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    second = api.nest(["100x100"], [f"{tmp_path / 'sq.dxf'}:3"], NestOptions(evaluations=0))
    calls = {"n": 0}
    real = atomic.write_atomic

    def interrupted(path, data):
        calls["n"] += 1
        if calls["n"] == 2:
            raise KeyboardInterrupt
        return real(path, data)

    monkeypatch.setattr(layout_write, "write_atomic", interrupted)
    with pytest.raises(KeyboardInterrupt):
        io.write_layout(second, out)
    after = {p.name: p.read_bytes() for p in out.iterdir()}
    assert after == before, "a mixed set: " + ", ".join(n for n in after if after[n] != before.get(n))


@pytest.mark.slow
def test_the_time_limit_is_honoured(tmp_path):
    """A generous bound here (the machine is shared); benchmarks/bench_robustness measures it precisely."""
    limit = 8.0  # past the constructive pass (about 6 s for shirts here), so the search runs too
    sheet, *parts = _instance(tmp_path)
    run = corpus.run_cli(["nest", sheet, *parts, "--time-limit", str(limit), "--out", str(tmp_path / "o"),
                          "--json"], timeout=120, env={"POLYPLACE_STRICT": "0"})
    wall = run.seconds  # from the spawn to the exit (not this process's own compiles: run_cli)
    assert run.returncode in (0, 1), run.stderr
    summary = json.loads(run.stdout)
    # the run's clock starts with its process (cli/_clock): Python's start and the imports count;
    # what is left outside it is the spawn and the exit, allowed 1 s more on a loaded machine
    assert summary["seconds"] <= limit + max(1.0, 0.05 * limit), summary["seconds"]
    assert wall <= limit + max(1.0, 0.05 * limit) + 1.0, wall
    assert summary["evaluations"] > 0


def test_the_childs_time_is_not_this_processs_compile():
    """Regression (CI, 2026-12-23): the fork of a timed child waits for this process's kernel
    threads (warming's at-fork hook), and a compile started by an earlier in-process test made
    an 8 s nest be timed at 16.3 s. run_cli starts its clock after them."""
    from polyplace_cli import warming

    compiling = warming.start(lambda: time.sleep(3.0))
    run = corpus.run_cli(["--version"], timeout=60)
    assert run.returncode == 0, run.stderr
    assert not compiling.is_alive()
    assert run.seconds < 3.0, run.seconds


def test_the_time_limit_holds_while_the_kernels_compile(tmp_path):
    """Regression (CI): on a fresh install numba compiled the separator's kernels inside the first
    squeeze, one call of several seconds that no limit interrupts: an 8 s limit ended after 13 s.
    They compile in a thread from the start, and the first squeeze waits for them only as long as
    the budget allows. An empty NUMBA_CACHE_DIR makes this run compile them (without the thread it
    ended after 6.9 s)."""
    limit = 3.0
    parts = corpus.random_instance(tmp_path / "gen", seed=3, n_types=3)  # a constructive pass well under 1 s
    run = corpus.run_cli(["nest", "strip:150", *parts, "--rotations", "0", "--time-limit", str(limit),
                          "--out", str(tmp_path / "o"), "--json"], timeout=120,
                         env={"POLYPLACE_STRICT": "0", "NUMBA_CACHE_DIR": str(tmp_path / "numba")})
    assert run.returncode in (0, 1), run.stderr
    summary = json.loads(run.stdout)
    assert summary["seconds"] <= limit + max(1.0, 0.05 * limit), summary["seconds"]


def test_the_time_limits_clock_starts_with_the_process():
    # before, it started when `nest` was reached, 2-3 s after the process on a loaded machine
    import subprocess
    import sys

    code = ("import time; time.sleep(0.4)\n"
            "from polyplace_cli.cli import _clock\n"
            "_clock.mark(); print(time.monotonic() - _clock.run_started()); print(time.monotonic() - _clock.run_started())")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60, check=True)
    first, second = (float(v) for v in out.stdout.split())
    if sys.platform.startswith("linux"):
        assert first >= 0.4  # the sleep before the mark is counted
    assert second < 0.1  # a mark is used once; a run inside another program starts when it starts


def test_the_clock_does_not_count_the_wait_of_a_shell_that_execs_polyplace():
    """Regression: ``sh -c "install && polyplace nest ..."`` execs polyplace in the shell's process,
    whose start is the fork: the README's first command reported its nest, 3 s of work, as 34.6 s,
    the pip install's time included, and a time limit would have lost it. A wait before the exec
    (here 3 s of sleep) is not counted; Python's own start still is (the test above)."""
    if not sys.platform.startswith("linux"):
        pytest.skip("the process's age is read from /proc on Linux only")
    code = ("import time\n"
            "from polyplace_cli.cli import _clock\n"
            "_clock.mark(); print(time.monotonic() - _clock.run_started())")
    cmd = f"sleep 3; exec {shlex.quote(sys.executable)} -c {shlex.quote(code)}"
    out = subprocess.run(["sh", "-c", cmd], capture_output=True, text=True, timeout=60, check=True)
    assert float(out.stdout) < 1.0, out.stdout


def test_a_time_limit_shorter_than_the_constructive_pass_is_honoured(tmp_path):
    """Regression: the constructive pass ignored the deadline (--time-limit 1 on 297 parts ran ~20 s)."""
    shirts = need_shared(SHIRTS)
    run = corpus.run_cli(["nest", "strip:40", f"{shirts}:3", "--time-limit", "1", "--out", str(tmp_path / "o"),
                          "--json"], timeout=180, env={"POLYPLACE_STRICT": "0"})
    assert run.returncode in (0, 1), run.stderr
    assert json.loads(run.stdout)["seconds"] <= 2.0 + 0.5


def _strip_timing(doc: dict) -> dict:
    doc = json.loads(json.dumps(doc))
    doc.get("stats", {}).pop("seconds", None)
    return doc


@pytest.fixture(scope="module")
def three_runs(tmp_path_factory):
    """Three runs with the same input, options, seed and --evaluations."""
    tmp = tmp_path_factory.mktemp("det")
    parts = corpus.random_instance(tmp / "gen", seed=3, n_types=6)
    runs = []
    for k in range(3):
        out = tmp / f"o{k}"
        run = corpus.run_cli(["nest", "strip:150", *parts, "--seed", "7", "--evaluations", "200", "--rotations", "8",
                              "--spacing", "1", "--out", str(out)], timeout=300)
        assert run.returncode in (0, 1), run.stderr
        runs.append(out)
    return runs


def test_same_seed_and_evaluations_give_the_same_layout_and_svg(three_runs):
    first = three_runs[0]
    names = sorted(p.name for p in first.iterdir())
    assert "layout.json" in names and any(n.endswith(".svg") for n in names)
    assert check_layout(first / "layout.json").ok
    for other in three_runs[1:]:
        assert sorted(p.name for p in other.iterdir()) == names
        for n in names:
            a, b = (first / n).read_bytes(), (other / n).read_bytes()
            if n == "layout.json":
                assert _strip_timing(json.loads(a)) == _strip_timing(json.loads(b))
            elif n.endswith(".svg"):
                assert a == b, f"{n} differs between runs with the same seed and --evaluations"


def test_same_seed_and_evaluations_give_the_same_dxf_bytes(three_runs):
    """Regression: ezdxf's $TDCREATE/$TDUPDATE, random GUIDs and 'ezdxf @ <now>' made every DXF different."""
    first = three_runs[0]
    dxfs = sorted(p.name for p in first.iterdir() if p.suffix == ".dxf")
    assert dxfs
    for other in three_runs[1:]:
        for n in dxfs:
            assert (first / n).read_bytes() == (other / n).read_bytes(), f"{n} differs"


def test_nothing_is_written_and_no_input_is_overwritten_on_error(tmp_path):
    (tmp_path / "sq.dxf").write_bytes(corpus.dxf_text(corpus.dxf_polyline([(0, 0), (10, 0), (10, 10), (0, 10)])))
    original = (tmp_path / "sq.dxf").read_bytes()
    # the parts' own folder as --out: sheet files may go there, but never over an input
    run = corpus.run_cli(["nest", "100x100", str(tmp_path / "sq.dxf"), "--out", str(tmp_path), "--evaluations", "0"],
                         timeout=120)
    assert run.returncode == 0, run.stderr
    assert (tmp_path / "sq.dxf").read_bytes() == original
    # an input named sheet-1.dxf in --out is refused before anything is written
    (tmp_path / "in").mkdir()
    sneaky = tmp_path / "in" / "sheet-1.dxf"
    sneaky.write_bytes(original)
    run = corpus.run_cli(["nest", "100x100", str(sneaky), "--out", str(tmp_path / "in"), "--evaluations", "0"],
                         timeout=120)
    assert run.returncode == 2, run.stderr
    assert "sheet-1.dxf" in run.stderr and "Traceback" not in run.stderr
    assert sneaky.read_bytes() == original
    assert sorted(p.name for p in (tmp_path / "in").iterdir()) == ["sheet-1.dxf"]


_TWO_SIGINTS_IN_ONE_C_CALL = r"""
import hashlib, sys, time
from polyplace_cli.cli.nest_cmd import _Interrupt
with _Interrupt() as stop:
    print("ready", flush=True)
    t0 = time.monotonic()
    hashlib.pbkdf2_hmac("sha256", b"x", b"y", 4_000_000)  # one long C call, like a big solver step
    took = time.monotonic() - t0
    sys.stderr.write(f"one C call of {took:.1f} s\n")
    # Python runs its handler between bytecodes: here, once, for both signals
    for _ in range(50):
        time.sleep(0.01)
print("survived the second Ctrl+C", flush=True)
"""


def test_a_second_sigint_during_a_long_c_call_still_ends_the_run():
    proc = subprocess.Popen([sys.executable, "-c", _TWO_SIGINTS_IN_ONE_C_CALL], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    assert proc.stdout.readline().strip() == "ready"
    time.sleep(0.3)
    proc.send_signal(signal.SIGINT)
    time.sleep(0.2)
    proc.send_signal(signal.SIGINT)
    stdout, stderr = proc.communicate(timeout=120)
    assert "one C call of" in stderr or proc.returncode != 0, stderr
    assert "survived" not in stdout, stderr


_SIGINT_IN_A_WEAKREF_CALLBACK = r"""
import gc, signal, sys, weakref
from polyplace_cli.cli.nest_cmd import _Interrupt
class Obj: pass
with _Interrupt() as stop:
    stop.asked = True  # the first Ctrl+C has come; the next one must end the run
    signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
    signal.raise_signal(signal.SIGINT)  # pending: the second Ctrl+C
    def callback(ref):  # Python code run where exceptions cannot propagate (as in GC)
        signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT})
        sum(range(1000))  # the handler runs here, between bytecodes, and raises KeyboardInterrupt
    o = Obj()
    r = weakref.ref(o, callback)
    del o
    gc.collect()
print("survived the second Ctrl+C", flush=True)
"""


def test_a_second_sigint_inside_a_callback_is_not_lost():
    run = subprocess.run([sys.executable, "-c", _SIGINT_IN_A_WEAKREF_CALLBACK], capture_output=True, text=True,
                         timeout=60)
    assert "survived" not in run.stdout, run.stderr
    assert "Traceback" not in run.stderr
