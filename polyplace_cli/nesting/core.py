"""``nest``: the library's nesting entry point (no files, no terminal).

Like sparrow's ``optimize(instance, rng, listener, terminator)``, progress and
stopping come in as callbacks: ``progress(Progress)`` is told about the
constructive pass and every improvement; ``stop()`` is polled before every
question to the solver and, once true, ends the run with the best complete
layout found so far (inside the constructive pass: what is placed stays and
the rest is listed as unplaced, not placed before the stop).
"""

from __future__ import annotations

import math
import time
from typing import Callable

from ..errors import InputError
from ..geometry import Tolerance
from ..model import Layout, NestOptions, Part, Placement, Sheet, SheetKind, SheetLayout, Unplaced
from .budget import Budget
from .construct import Engine
from .items import build_types, initial_order
from .placer import Placer
from .search import Progress, Search
from .sheets import Stock, strip_length_bound

__all__ = ["nest", "oversized_parts", "Progress"]

#: vertices of one part or sheet outline that nest takes: 100,000 cost 9 s and 0.45 GB on its own
#: sheet; 1,000,000 (a curve flattened into dust) would not fit in 3 GiB
MAX_VERTICES = 250_000

#: share of the time limit kept back for writing the results
_WRITE_RESERVE = 0.02


def _validate(sheets: list[Sheet], parts: list[Part], options: NestOptions) -> None:
    if not sheets:
        raise InputError("no sheet given")
    if not parts:
        raise InputError("no part given")
    for name, v in (("--spacing", options.spacing), ("--margin", options.margin)):
        if not (math.isfinite(v) and v >= 0):
            raise InputError(f"{name} must be a non-negative number, got {v}")
    if options.sheets is not None and options.sheets < 1:
        raise InputError(f"--sheets must be at least 1, got {options.sheets}")
    if options.time_limit is not None and not (options.time_limit >= 0):
        raise InputError(f"--time-limit must be non-negative, got {options.time_limit}")
    if options.evaluations is not None and options.evaluations < 0:
        raise InputError(f"--evaluations must be non-negative, got {options.evaluations}")
    for p in parts:
        if p.quantity < 0:
            raise InputError(f"{p.source}: part {p.name!r} has a negative quantity {p.quantity}")
        if p.shape.vertex_count > MAX_VERTICES:
            raise InputError(f"{p.source}: part {p.name!r} has {p.shape.vertex_count:,} vertices; nest takes at "
                             f"most {MAX_VERTICES:,} per part (simplify the outline, or flatten its curves coarser)")
    for s in sheets:
        if s.shape is not None and s.shape.vertex_count > MAX_VERTICES:
            raise InputError(f"{s.source}: sheet {s.name!r} has {s.shape.vertex_count:,} vertices; nest takes at "
                             f"most {MAX_VERTICES:,} per sheet")


def _setup(sheets: list[Sheet], parts: list[Part], options: NestOptions, budget: Budget):
    types = build_types(parts, options)
    items = initial_order(types, options.order)
    widths = [types[it.type].width_bound() for it in items]
    strip_len = strip_length_bound(widths, options.spacing, options.margin)
    stock = Stock(sheets, options.margin, options.sheets, strip_len)
    # The checker judges each sheet with Tolerance.for_bounds of that sheet's
    # bounds; the nesting uses the smallest of those so it never accepts an
    # overlap the checker would call one (a strip's final length is at least
    # the parts' area over its height).
    total_area = sum(types[it.type].area for it in items)
    tols = []
    for s in sheets:
        if s.kind is SheetKind.STRIP:
            h = float(s.strip_height)
            tols.append(Tolerance.for_bounds((0.0, 0.0, max(total_area / h, max(widths, default=h)), h)))
        else:
            tols.append(Tolerance.for_bounds(s.shape.bounds))
    tol = min(tols, key=lambda t: t.position)
    placer = Placer(tol, budget, options.part_in_part)
    engine = Engine(types, stock, placer)
    return types, items, engine


def oversized_parts(sheets: list[Sheet], parts: list[Part], options: NestOptions) -> list[Part]:
    """Parts that certainly fit no sheet (more area than each, or too big a box at every angle)."""
    _validate(sheets, parts, options)
    types, _items, engine = _setup(sheets, parts, options, Budget())
    return [t.part for t in types if t.part.quantity > 0 and engine.larger_than_every_sheet(t)]


def nest(sheets: list[Sheet], parts: list[Part], options: NestOptions,
         progress: Callable[[Progress], None] | None = None,
         stop: Callable[[], bool] | None = None,
         started: float | None = None) -> Layout:
    """Nest ``parts`` (each ``quantity`` times) on ``sheets``.

    Without ``time_limit`` and ``evaluations`` this is the constructive pass
    alone; with either, the search runs within it. ``started`` (a
    ``time.monotonic()`` value) is when the whole run began, so that reading
    the input counts against the time limit.
    """
    _validate(sheets, parts, options)
    t0 = time.monotonic() if started is None else started
    limit = options.time_limit
    deadline_after = None if limit is None else max(0.0, limit * (1 - _WRITE_RESERVE) - (time.monotonic() - t0))
    evaluations = options.evaluations
    if limit is None and evaluations is None:
        evaluations = 0  # constructive pass only
    budget = Budget(evaluations, deadline_after, stop)
    types, items, engine = _setup(sheets, parts, options, budget)
    search = Search(engine, items, budget, options.seed, progress, limit, options.evaluations)
    best = search.run(tuple((it, -1) for it in items))

    layout = Layout(units=_units(sheets, parts, options), options=_options_json(parts, options))
    for k, sh in enumerate(best.sheets, start=1):
        placements = [Placement(types[p.item.type].part, p.item.copy, p.x, p.y, p.orientation.angle,
                                p.orientation.mirrored) for p in sh.placed]
        layout.sheets.append(SheetLayout(k, sh.kind.sheet, placements))
    for it, reason in sorted(best.unplaced, key=lambda u: (u[0].type, u[0].copy)):
        layout.unplaced.append(Unplaced(types[it.type].part, it.copy, reason))
    layout.evaluations = budget.count
    layout.seconds = time.monotonic() - t0
    if progress is not None:
        progress(Progress("done", budget.count, budget.elapsed(), len(layout.placements), len(items),
                          len(layout.sheets), layout.utilization(),
                          max((s.length() or 0.0 for s in layout.sheets), default=0.0) if search.strip else None,
                          False, limit, options.evaluations))
    return layout


def _options_json(parts: list[Part], options: NestOptions) -> dict:
    """The options in force: ``options``, and under ``per_part`` the parts whose own rotations or
    mirror (a job file's ``[[parts]]``, an instance's ``allowed_orientations``) replaced them."""
    out = options.to_json()
    own = []
    for p in parts:
        rot = options.rotations if p.rotations is None else p.rotations
        mirror = options.mirror if p.mirror is None else p.mirror
        if rot.describe() != options.rotations.describe() or mirror != options.mirror:
            own.append({"part": p.name, "source": p.source, "rotations": rot.describe(), "mirror": mirror})
    if own:
        out["per_part"] = own
    return out


def _units(sheets: list[Sheet], parts: list[Part], options: NestOptions) -> str:
    """The layout's unit: a file sheet's, else the parts' (``--units`` is only the files' fallback)."""
    for s in sheets:
        if s.kind is SheetKind.FILE and s.units:
            return s.units
    if parts and parts[0].units:
        return parts[0].units
    return options.units or "mm"
