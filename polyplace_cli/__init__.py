"""polyplace: exact free-placement nesting (Avnaim & Boissonnat 1989).

The public library API. Heavy modules load on first use, so that
``import polyplace_cli`` (and ``polyplace --version``) stays cheap.
"""

from __future__ import annotations

import importlib

from ._version import __version__

_LAZY: dict[str, str] = {
    "nest": ".api.nest",
    "free_space": ".placement_space.free_space",
    "FreeSpaceResult": ".placement_space.FreeSpaceResult",
    "check_layout": ".checking.check_layout",
    "CheckReport": ".checking.CheckReport",
    "load_job": ".job.load_job",
    "run_batch": ".batch.run_batch",
    "read_parts": ".io.read_parts",
    "read_sheets": ".io.read_sheets",
    "write_layout": ".io.write_layout",
}

__all__ = ["__version__", *_LAZY]


def __getattr__(name: str):
    target = _LAZY.get(name)
    if target is None:
        raise AttributeError(f"module 'polyplace_cli' has no attribute {name!r}")
    module, _, attr = target.rpartition(".")
    value = getattr(importlib.import_module(module, __name__), attr)
    globals()[name] = value
    return value
