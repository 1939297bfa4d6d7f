"""The typer app and the one place that maps exceptions to exit codes."""

from __future__ import annotations

import importlib
import sys
from typing import Optional

import typer

from .._version import __version__
from ..errors import PolyplaceError

app = typer.Typer(
    name="polyplace",
    help="Exact free-placement nesting of DXF and SVG parts on sheets.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)

#: command modules, each registering itself on ``app`` when imported
COMMAND_MODULES = ("inspect_cmd", "check_cmd", "free_space_cmd", "nest_cmd", "batch_cmd")

DEBUG = {"on": False}


def _version(value: bool) -> None:
    if value:
        typer.echo(f"polyplace {__version__}")
        raise typer.Exit(0)


@app.callback()
def _root(
    version: Optional[bool] = typer.Option(None, "--version", "-V", callback=_version, is_eager=True,
                                           help="Print the version and exit."),
    debug: bool = typer.Option(False, "--debug", help="Show tracebacks of internal errors."),
) -> None:
    DEBUG["on"] = debug


def fail(err: BaseException) -> "typer.Exit":
    """Report ``err`` on stderr in one line and return the Exit to raise."""
    if isinstance(err, PolyplaceError):
        code = err.exit_code
        msg = str(err)
    else:
        code = 3
        msg = f"internal error: {type(err).__name__}: {err}"
    if DEBUG["on"] and code == 3:
        import traceback

        traceback.print_exception(err, file=sys.stderr)
    typer.echo(f"polyplace: error: {msg}", err=True)
    return typer.Exit(code)


def guarded(fn):
    """Decorator for command bodies: library errors become exit codes, never tracebacks."""
    import functools

    @functools.wraps(fn)
    def wrapper(*args, **kwargs):
        try:
            return fn(*args, **kwargs)
        except typer.Exit:
            raise
        except KeyboardInterrupt:
            typer.echo("polyplace: interrupted", err=True)
            raise typer.Exit(130) from None
        except Exception as err:  # noqa: BLE001 - the one place that maps errors
            raise fail(err) from None

    return wrapper


def _register() -> None:
    for name in COMMAND_MODULES:
        try:
            importlib.import_module(f"{__package__}.{name}")
        except ModuleNotFoundError as err:
            if err.name != f"{__package__}.{name}":
                raise


_register()


def run() -> None:
    app()
