"""The one exception family of polyplace.

The library raises these; only the CLI turns them into exit codes
(INTERFACE.md: 2 for invalid input, 3 for internal errors).
"""

from __future__ import annotations

__all__ = [
    "PolyplaceError",
    "InputError",
    "GeometryError",
    "UnitsError",
    "JobError",
    "InternalError",
]


class PolyplaceError(Exception):
    """Base of every error polyplace raises on purpose."""

    exit_code = 3


class InputError(PolyplaceError):
    """Invalid input: a file, option or value the user can fix (exit 2)."""

    exit_code = 2


class GeometryError(InputError):
    """A contour that cannot be read as a part or sheet (exit 2)."""


class UnitsError(InputError):
    """Unknown or contradictory units (exit 2)."""


class JobError(InputError):
    """An invalid job file: names the key and, where known, the line (exit 2)."""


class InternalError(PolyplaceError):
    """A broken invariant inside polyplace: a bug to report (exit 3)."""

    exit_code = 3
