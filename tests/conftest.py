"""Shared test configuration: the optional ../shared data and strict checks."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SHARED = Path(os.environ.get("POLYPLACE_SHARED", ROOT.parent / "shared"))
REAL_FILES = SHARED / "data" / "real-files"
INSTANCES = SHARED / "data" / "instances"

# Expensive invariant checks on in tests (STYLE.md habit 9).
os.environ.setdefault("POLYPLACE_STRICT", "1")


def wait_for_cpu(proc, seconds: float, timeout: float = 120.0) -> None:
    """Wait until the process ``proc`` has used ``seconds`` of CPU time (and at least that long).

    A test that signals a run "once it is searching" waits for work done, not
    for wall time: on a loaded machine (CI, two test workers) a run's start,
    imports and reading can take longer than any fixed sleep. Without /proc
    (not Linux), it sleeps ``seconds``.
    """
    import time

    time.sleep(seconds)
    stat = Path(f"/proc/{proc.pid}/stat")
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline and proc.poll() is None:
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except (OSError, IndexError):
            return
        used = (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")  # utime + stime
        if used >= seconds:
            return
        time.sleep(0.05)


def need_shared(path: Path) -> Path:
    """Skip the calling test, with a reason, when ../shared is not there."""
    if not path.exists():
        pytest.skip(f"needs {path} (the ../shared data folder is absent in this checkout)")
    return path


@pytest.fixture
def real_files() -> Path:
    return need_shared(REAL_FILES)


@pytest.fixture
def instances() -> Path:
    return need_shared(INSTANCES)


@pytest.fixture(scope="module")
def compiled_kernels():
    """The solver's compiled kernels loaded and checked against their references, for the tests
    that hold a kernel to its reference and those that must go through it (not through shapely
    while it compiles)."""
    from polyplace_cli.solver import compiled

    compiled.warm()
    assert compiled.ready()
