"""Files written whole or not at all, and never over an input file."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path
from typing import Iterable

from ..errors import InputError

__all__ = ["write_atomic", "refuse_inputs"]


def refuse_inputs(targets: Iterable[Path], inputs: Iterable[str | Path]) -> None:
    """Raise InputError when any target path is one of the input files."""
    resolved = set()
    for p in inputs:
        try:
            resolved.add(Path(p).resolve())
        except (OSError, RuntimeError):
            continue
    for t in targets:
        if Path(t).resolve() in resolved:
            raise InputError(f"{t}: refusing to overwrite an input file; choose another output folder")


def write_atomic(path: str | Path, data: bytes | str) -> Path:
    """Write ``data`` to ``path`` through a temporary file in the same folder and os.replace.

    A crash or interrupt leaves either the old file or the new one, never half of one.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    raw = data.encode("utf-8") if isinstance(data, str) else data
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(raw)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise
    return path
