"""The stock: which sheets a run may open, in which order, and their free area.

``SHEET`` arguments expand to a sequence of sheet *kinds* (a file's sheets
largest first, a rectangle, a strip), each with a count (``None``: as many as
needed). ``--sheets N`` caps the number of sheets opened in all. A strip is a
rectangle of height ``H`` whose length bound is large enough for every item
side by side (the sum of their widths, plus the spacing and margins); the
result reports the length used, and the search shortens the bound.

The *containers* of a sheet are its shape shrunk by the margin (its holes and
defects grown by it): one or more pieces, largest first.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from ..geometry import Shape
from ..model import Sheet, SheetKind
from .offsets import shrink

__all__ = ["SheetKindSlot", "Stock", "strip_length_bound"]


@dataclass(eq=False)
class SheetKindSlot:
    """One sheet kind of the stock with its count and (for strips) the length bound."""

    index: int
    sheet: Sheet
    count: int | None
    margin: float
    strip_length: float | None = None
    _containers: dict = field(default_factory=dict, repr=False)

    @property
    def is_strip(self) -> bool:
        return self.sheet.kind is SheetKind.STRIP

    def outline(self, length: float | None = None) -> Shape:
        if self.is_strip:
            return Shape.rectangle(0.0, 0.0, float(length if length is not None else self.strip_length),
                                   float(self.sheet.strip_height))
        return self.sheet.shape

    def containers(self, length: float | None = None) -> tuple[Shape, ...]:
        """The sheet shrunk by the margin: the region the parts' reference shapes must stay in."""
        key = length if self.is_strip else None
        c = self._containers.get(key)
        if c is None:
            if self.is_strip:
                L = float(length if length is not None else self.strip_length)
                H = float(self.sheet.strip_height)
                m = self.margin
                c = (Shape.rectangle(m, m, L - m, H - m),) if L > 2 * m and H > 2 * m else ()
            else:
                c = tuple(shrink(self.sheet.shape, self.margin))
            if len(self._containers) < 64:
                self._containers[key] = c
        return c

    def area(self) -> float:
        return sum(c.area for c in self.containers())

    def bounds(self) -> tuple[float, float, float, float]:
        return self.outline().bounds


def strip_length_bound(widths: list[float], spacing: float, margin: float) -> float:
    """Long enough for every item side by side."""
    return float(sum(widths)) + spacing * (len(widths) + 1) + 2.0 * margin + 1.0


class Stock:
    """The sheet kinds in order, and the sheet cap of ``--sheets``."""

    def __init__(self, sheets: list[Sheet], margin: float, limit: int | None, strip_length: float):
        self.kinds: list[SheetKindSlot] = []
        for i, s in enumerate(sheets):
            count = s.count
            if s.kind is SheetKind.STRIP and count is None:
                count = 1
            self.kinds.append(SheetKindSlot(i, s, count, float(margin),
                                            strip_length if s.kind is SheetKind.STRIP else None))
        self.limit = limit

    def available(self, kind: SheetKindSlot, used_of_kind: int, used_total: int) -> bool:
        if self.limit is not None and used_total >= self.limit:
            return False
        return kind.count is None or used_of_kind < kind.count
