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
