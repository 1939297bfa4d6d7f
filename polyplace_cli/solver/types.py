"""Result and input types of the placement-space solver (ALGORITHM.md §1-§5).

Glossary (as in Avnaim & Boissonnat 1989 and ALGORITHM.md):

- *contact*: a vertex of the moving part I on an edge of the obstacle set E
  (vertex-edge), or a vertex of E on an edge of I (edge-vertex);
- *contact segment*: the segment of translations ``u`` realizing a contact at
  a fixed angle;
- *forbidden parallelogram*: the open set of ``u`` for which one edge of I
  properly crosses one edge of E;
- *contact region*: a contact segment minus every forbidden parallelogram;
  the union of contact regions is the boundary of the free space;
- *double contact*: an end point of a contact region, where two contacts hold
  at once; *triple contact*: a vertex of the free space under rotation.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass, field

import numpy as np

from ..geometry import Shape

__all__ = [
    "Interrupted",
    "ContactKind",
    "Contact",
    "ObstacleSet",
    "FreeVertex",
    "FreeSegment",
    "Region",
    "FreeSpaceSlice",
]


class Interrupted(Exception):
    """A long query was asked to stop (its ``stop`` callback said so) and has no answer."""


class ContactKind(enum.Enum):
    VERTEX_EDGE = "vertex-edge"  # a vertex of the part on an edge of an obstacle ring
    EDGE_VERTEX = "edge-vertex"  # a vertex of an obstacle ring on an edge of the part


@dataclass(frozen=True, order=True)
class Contact:
    """One contact. Edges are named by the index of their first vertex.

    ``part_ring``/``part_index``: ring of the part (0 = outer) and its vertex
    (vertex-edge) or edge (edge-vertex). ``obstacle_ring``/``obstacle_index``:
    ring of the obstacle set (numbered as ``ObstacleSet.rings``) and its edge
    (vertex-edge) or vertex (edge-vertex).
    """

    kind: ContactKind
    part_ring: int
    part_index: int
    obstacle_ring: int
    obstacle_index: int

    def to_json(self) -> dict:
        if self.kind is ContactKind.VERTEX_EDGE:
            return {"type": self.kind.value, "part_vertex": [self.part_ring, self.part_index],
                    "obstacle_edge": [self.obstacle_ring, self.obstacle_index]}
        return {"type": self.kind.value, "part_edge": [self.part_ring, self.part_index],
                "obstacle_vertex": [self.obstacle_ring, self.obstacle_index]}


@dataclass(frozen=True, eq=False)
class ObstacleSet:
    """Everything the moving part must respect, in sheet coordinates.

    ``container`` is the sheet, already shrunk by the margin (its holes, the
    defects, already grown by it); ``None`` means the unbounded plane.
    ``placed`` are the parts already placed, each already grown by the
    spacing. Inside a hole of a placed part is allowed when ``part_in_part``.
    """

    container: Shape | None
    placed: tuple[Shape, ...] = ()
    part_in_part: bool = True

    @property
    def rings(self) -> list[np.ndarray]:
        """Every obstacle ring, numbered: container rings first, then each placed part's."""
        out: list[np.ndarray] = []
        if self.container is not None:
            out.extend(self.container.rings)
        for p in self.placed:
            out.extend(p.rings if self.part_in_part else (p.outer,))
        return out


@dataclass(frozen=True)
class FreeVertex:
    """A free double contact (fixed angle) or triple contact (rotation)."""

    x: float
    y: float
    contacts: tuple[Contact, ...] = ()
    angle: float = 0.0


@dataclass(frozen=True)
class FreeSegment:
    """A 1-D exact-fit piece: the part slides along it with no room on either side."""

    start: tuple[float, float]
    end: tuple[float, float]
    contact: Contact | None = None


@dataclass(frozen=True, eq=False)
class Region:
    """A 2-D piece of the free space: ``shell`` counter-clockwise, ``holes`` clockwise."""

    shell: np.ndarray
    holes: tuple[np.ndarray, ...] = ()


@dataclass(eq=False)
class FreeSpaceSlice:
    """The feasible free space of the part's reference point at one angle.

    ``regions`` (2-D), ``segments`` (1-D exact fits) and ``points`` (0-D
    exact fits) together are every feasible placement; ``vertices`` are every
    free double contact on their boundaries, with their two contacts.
    """

    angle: float
    regions: list[Region] = field(default_factory=list)
    segments: list[FreeSegment] = field(default_factory=list)
    points: list[FreeVertex] = field(default_factory=list)
    vertices: list[FreeVertex] = field(default_factory=list)

    @property
    def is_empty(self) -> bool:
        return not (self.regions or self.segments or self.points)
