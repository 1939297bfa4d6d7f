"""What a format reader hands on: the entities of a file as specs and curves."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .contours import Curve
from .native import EntitySpec, Unsupported
from .pieces import pieces_of
from .report import ReadReport

__all__ = ["Drawing"]


@dataclass
class Drawing:
    """A file's entities in its own frame and units, and the report so far."""

    path: str
    report: ReadReport
    specs: list[EntitySpec] = field(default_factory=list)
    curves: list[Curve] = field(default_factory=list)

    def _pieces(self, s: EntitySpec, what: str):
        """``pieces_of(s)``, or None with the reason reported (never a traceback)."""
        try:
            return pieces_of(s)
        except Unsupported as err:
            self.report.skip(what, str(err))
        except (TypeError, ValueError, IndexError, KeyError, ZeroDivisionError) as err:
            # a damaged entity (a CIRCLE without its centre …): reported, never a traceback
            self.report.skip(what, f"unreadable ({type(err).__name__}: {err})")
        return None

    def add(self, s: EntitySpec, label: str, group: str, what: str) -> bool:
        """Add one entity as a curve; a piece that cannot be read is reported, not dropped."""
        got = self._pieces(s, what)
        if got is None:
            return False
        pieces, closed = got
        self.specs.append(s)
        self.curves.append(Curve(pieces, closed, (len(self.specs) - 1,), label, group))
        return True

    def add_group(self, specs: list[EntitySpec], label: str, group: str, what: str, fallback: bool,
                  closed: bool = True) -> bool:
        """Several entities that together form one boundary (a HATCH path, an SVG subpath)."""
        pieces = []
        idx = []
        for s in specs:
            got = self._pieces(s, what)
            if got is None:
                return False
            pieces += got[0]
        for s in specs:
            self.specs.append(s)
            idx.append(len(self.specs) - 1)
        if pieces:
            self.curves.append(Curve(pieces, closed, tuple(idx), label, group, fallback))
        return bool(pieces)

    def extent(self) -> float:
        """The diameter of the bounding box of all curves (roughly: it sets default tolerances)."""
        pts = [_rough(p) for c in self.curves for p in c.pieces]
        if not pts:
            return 0.0
        a = np.vstack(pts)
        lo, hi = a.min(axis=0), a.max(axis=0)
        return float(np.hypot(*(hi - lo)))


def _rough(p) -> np.ndarray:
    """A few points whose box is about the piece's: its ends, an arc's quarter points, control points."""
    from .pieces import Arc, Bezier, EllipseArc, SplinePiece

    if isinstance(p, Arc):
        return p.flatten(p.radius)
    if isinstance(p, EllipseArc):
        return p.flatten(float(np.hypot(*p.major)) or 1.0)
    if isinstance(p, Bezier):
        return p.points
    if isinstance(p, SplinePiece):
        return np.asarray([(q[0], q[1]) for q in p.tool.control_points], dtype=float)
    return np.array([p.start, p.end], dtype=float)
