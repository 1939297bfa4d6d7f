"""The ``polyplace`` command: parse, call the library, write, report, exit.

Only this package imports typer. Each command lives in its own module and
registers itself on ``app``; errors of the library become the exit codes of
INTERFACE.md here and nowhere else.
"""

from __future__ import annotations

import sys

from ._app import app, run

__all__ = ["app", "main"]


def main() -> None:
    """Console-script entry point."""
    # `polyplace --version` must work without importing anything heavy.
    if sys.argv[1:2] in (["--version"], ["-V"]):
        from .._version import __version__

        print(f"polyplace {__version__}")
        return
    run()
