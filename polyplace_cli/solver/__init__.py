"""The free placement space of a part (Avnaim & Boissonnat 1989).

The solver answers one question: where can this part go? It knows nothing
of files, terminals or nesting. Public door: import from here.
"""

from .fixed import FixedAngleSolver, bottom_left, free_space, is_feasible
from .incremental import IncrementalSolver
from .rotation import RotationalFreeSpace, bottom_left_rotating, rotational_free_space
from .types import *  # noqa: F401,F403
from .types import __all__ as _types_all

__all__ = ["FixedAngleSolver", "free_space", "bottom_left", "is_feasible", "IncrementalSolver",
           "RotationalFreeSpace", "rotational_free_space", "bottom_left_rotating", *_types_all]
