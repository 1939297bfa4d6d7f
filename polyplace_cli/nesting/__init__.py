"""Nesting: the seed's extreme-placement heuristic and the search over it.

The one public door of the package (STYLE.md habit 5): import from here.
Nothing in it reads files or prints; progress and stop come in as callbacks.
"""

from .core import Progress, nest, oversized_parts
from .offsets import conservative_radius, grow, shrink

__all__ = ["nest", "oversized_parts", "Progress", "grow", "shrink", "conservative_radius"]
