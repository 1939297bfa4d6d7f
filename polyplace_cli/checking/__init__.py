"""``polyplace check``: rebuild a layout from layout.json alone and prove it clean.

The checker has its own code path (shapely on the polygons rebuilt from the
part files and matrices), so a bug in the solver or the nesting cannot hide
itself. Depth of an overlap, the one rule: ``2 · area / perimeter`` of each
connected piece, compared with ``Tolerance.position`` (see ``kernel``).
"""

from .api import check_layout
from .kernel import PlacedPart, SheetRegion, SheetResult, check_sheet, depths, overlap_depths
from .report import CheckReport, PartRef, Problem, ProblemKind

__all__ = [
    "check_layout",
    "CheckReport",
    "Problem",
    "ProblemKind",
    "PartRef",
    "check_sheet",
    "SheetRegion",
    "SheetResult",
    "PlacedPart",
    "depths",
    "overlap_depths",
]
