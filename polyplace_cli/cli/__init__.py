"""The ``polyplace`` command: parse, call the library, write, report, exit.

Only this package imports typer. Each command lives in its own module and
registers itself on ``app``; errors of the library become the exit codes of
INTERFACE.md here and nowhere else. ``polyplace --version`` answers before
anything heavy is imported (not even typer or numpy).
"""

from __future__ import annotations

import sys

__all__ = ["app", "main"]


def __getattr__(name: str):
    if name == "app":
        from ._app import app

        return app
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def main() -> None:
    """Console-script entry point."""
    from . import _clock

    _clock.mark()  # the time limit's clock starts with the process, before anything slow

    if sys.argv[1:2] in (["--version"], ["-V"]):
        from .._version import __version__

        print(f"polyplace {__version__}")
        return
    from ._app import run

    run()
