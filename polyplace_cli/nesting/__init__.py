"""Nesting: the seed's extreme-placement heuristic and the search over it."""
