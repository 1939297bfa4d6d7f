"""The constructive step: insert one item into a layout by the seed's heuristic.

States are immutable (tuples all the way down), so a snapshot after every
item costs nothing and the search replays any prefix of an order for free:
the heuristic is deterministic given the prefix (the trick nfp_blf and
SVGnest use, here exact).

Sheets are tried in stock order: an item goes to the first open sheet where
it has a feasible placement (bottom-left inside that sheet); when it fits
none, the next available sheet of the stock is opened. Two facts save
questions to the solver: a part that found no place on a sheet finds none
after more parts are placed there (the free space only shrinks), and the
bottom-left placement on an empty sheet of a kind is always the same.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

from ..geometry import Shape
from .items import Item, Orientation, PartType
from .placer import Candidate, Placer
from .prefix import Prefix
from .sheets import SheetKindSlot, Stock

__all__ = ["Placed", "SheetState", "LayoutState", "Engine"]


@dataclass(frozen=True, eq=False)
class Placed:
    item: Item
    orientation: Orientation
    x: float
    y: float
    far: float
    container: int
    shape: Shape  # the part as placed
    grown: Shape  # the part as placed, grown by the spacing: what later parts keep clear of


@dataclass(frozen=True, eq=False)
class SheetState:
    kind: SheetKindSlot
    copy: int  # 1-based among the copies of its kind
    bound: float | None = None  # strip only: the far edge no part may pass
    # the placed parts, and their grown shapes (what the solver is asked against), sharing storage
    # with the snapshots before them (nesting/prefix.py)
    placed: Prefix = field(default_factory=Prefix)
    shapes: Prefix = field(default_factory=Prefix)
    failed: frozenset = frozenset()  # (type, orientation key) with no place here
    # kept as parts are placed: summing them at every report and score cost n^2 over a run
    used: float = 0.0  # the placed parts' area
    reach: float | None = None  # the placed parts' greatest far edge

    def with_placed(self, placed) -> "SheetState":
        """This sheet holding ``placed`` (fewer parts, or none), the sums taken again."""
        placed = list(placed)
        return replace(self, placed=Prefix(placed), shapes=Prefix(p.grown for p in placed),
                       used=sum(p.shape.area for p in placed), reach=max((p.far for p in placed), default=None))

    def plus(self, rec: "Placed") -> "SheetState":
        return replace(self, placed=self.placed.plus(rec), shapes=self.shapes.plus(rec.grown),
                       used=self.used + rec.shape.area,
                       reach=rec.far if self.reach is None else max(self.reach, rec.far))

    def containers(self) -> tuple[Shape, ...]:
        # a strip keeps its one long container whatever its bound: the bound filters candidates
        # (Placer.best's max_far), so the solver's incremental states stay valid across bounds
        return self.kind.containers()

    def max_far(self) -> float | None:
        return self.bound if self.kind.is_strip else None

    def far(self) -> float:
        return 0.0 if self.reach is None else self.reach

    def used_area(self) -> float:
        return self.used

    def sort_key(self) -> tuple[int, int]:
        return (self.kind.index, self.copy)


@dataclass(frozen=True, eq=False)
class LayoutState:
    sheets: tuple[SheetState, ...] = ()
    unplaced: Prefix = field(default_factory=Prefix)  # (item, why), shared like SheetState.placed

    def placed_count(self) -> int:
        return sum(len(s.placed) for s in self.sheets)


def _okey(orientations: list[Orientation] | None):
    return None if orientations is None else tuple(orientations)


@dataclass(eq=False)
class Engine:
    """Types, stock and the placer of one run; inserts and removes items."""

    types: list[PartType]
    stock: Stock
    placer: Placer
    _empty: dict = field(default_factory=dict)  # (kind, bound, type, okey) -> Candidate | None

    @property
    def tol(self) -> float:
        return self.placer.tol.position

    # -- one item -----------------------------------------------------------
    def _place(self, sheet: SheetState, ptype: PartType, item: Item, cand: Candidate) -> SheetState:
        o = cand.orientation
        shape = cand.shape if cand.shape is not None else ptype.oriented(o).translated(cand.x, cand.y)
        grown = ptype.grown(o).translated(cand.x, cand.y) if ptype.spacing > 0 else shape
        rec = Placed(item, o, cand.x, cand.y, cand.far, cand.container, shape, grown)
        return sheet.plus(rec)

    def place_at(self, sheet: SheetState, item: Item, o: Orientation, x: float, y: float) -> SheetState:
        """``sheet`` with ``item`` placed at orientation ``o``, reference point ``(x, y)`` (not checked)."""
        ptype = self.types[item.type]
        b = ptype.oriented(o).bounds
        return self._place(sheet, ptype, item, Candidate(o, x, y, x + b[2], y + b[1], 0))

    def _best_on(self, sheet: SheetState, ptype: PartType, orientations, hard: bool) -> Candidate | None:
        if not sheet.placed:
            key = (sheet.kind.index, sheet.bound, ptype.index, _okey(orientations))
            if key not in self._empty:
                c = self.placer.best(ptype, orientations, sheet.containers(), (), hard, sheet.max_far())
                # without its shape: each layout places a shape of its own (the solver's caches
                # know placed parts by identity, and layouts are told apart by them)
                self._empty[key] = None if c is None else replace(c, shape=None)
            return self._empty[key]
        return self.placer.best(ptype, orientations, sheet.containers(),
                                sheet.shapes.tuple(), hard, sheet.max_far())

    def insert(self, state: LayoutState, item: Item, orientations: list[Orientation] | None = None,
               hard: bool = True, open_sheets: bool = True, bound: float | None = None) -> LayoutState:
        """``state`` with ``item`` placed, or listed as unplaced with the reason."""
        ptype = self.types[item.type]
        fkey = (item.type, _okey(orientations))
        sheets = list(state.sheets)
        for i, sh in enumerate(sheets):
            if fkey in sh.failed:
                continue
            cand = self._best_on(sh, ptype, orientations, hard)
            if cand is not None:
                sheets[i] = self._place(sh, ptype, item, cand)
                return replace(state, sheets=tuple(sheets))
            sheets[i] = replace(sh, failed=sh.failed | {fkey})
        if open_sheets:
            for kind in self.stock.kinds:
                used_kind = sum(1 for s in sheets if s.kind is kind)
                if not self.stock.available(kind, used_kind, len(sheets)):
                    continue
                copies = {s.copy for s in sheets if s.kind is kind}
                copy = next(c for c in range(1, len(copies) + 2) if c not in copies)
                fresh = SheetState(kind, copy, bound if kind.is_strip and bound is not None
                                   else (kind.strip_length - kind.margin if kind.is_strip else None))
                cand = self._best_on(fresh, ptype, orientations, hard)
                if cand is None:
                    continue
                sheets.append(self._place(fresh, ptype, item, cand))
                sheets.sort(key=SheetState.sort_key)
                return replace(state, sheets=tuple(sheets))
        reason = self.reason(item, orientations, len(sheets), open_sheets, hard)
        return LayoutState(tuple(sheets), state.unplaced.plus((item, reason)))

    def reason(self, item: Item, orientations, sheets_open: int, open_sheets: bool, hard: bool) -> str:
        ptype = self.types[item.type]
        fits_somewhere = False
        for kind in self.stock.kinds:
            fresh = SheetState(kind, 1, kind.strip_length - kind.margin if kind.is_strip else None)
            if self._best_on(fresh, ptype, orientations, hard) is not None:
                fits_somewhere = True
                break
        if not fits_somewhere:
            if self.larger_than_every_sheet(ptype):
                return "larger than every sheet"
            return "no feasible placement at its allowed angles on any sheet"
        if not open_sheets:
            return "no room left on the sheets allowed"
        if self.stock.limit is not None and sheets_open >= self.stock.limit:
            return f"sheet limit reached (--sheets {self.stock.limit})"
        return "no sheet left: every copy of the sheets given is in use"

    def larger_than_every_sheet(self, ptype: PartType) -> bool:
        """Certainly fits no sheet: more area, or a bounding box too big at every allowed angle."""
        for kind in self.stock.kinds:
            for c in kind.containers():
                if ptype.area > c.area + self.tol:
                    continue
                cb = c.bounds
                if ptype.continuous:
                    return False
                for o in ptype.orientations:
                    b = ptype.oriented(o).bounds
                    if b[2] - b[0] <= cb[2] - cb[0] + self.tol and b[3] - b[1] <= cb[3] - cb[1] + self.tol:
                        return False
        return True

    # -- removal ------------------------------------------------------------
    @staticmethod
    def remove(state: LayoutState, drop) -> tuple[LayoutState, list[Placed]]:
        """``state`` without the placements for which ``drop(sheet, placed)`` holds; empty sheets close."""
        out, removed = [], []
        for sh in state.sheets:
            keep = []
            for p in sh.placed:
                (removed if drop(sh, p) else keep).append(p)
            if len(keep) != len(sh.placed):
                sh = replace(sh.with_placed(keep), failed=frozenset())
            if sh.placed:
                out.append(sh)
        return LayoutState(tuple(out), state.unplaced), removed
