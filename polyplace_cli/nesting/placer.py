"""The placement step: the one place the nesting asks the solver anything.

For one part type and one sheet, ask the solver for the bottom-left feasible
vertex at each allowed orientation (ALGORITHM.md §8: the free double contact,
exact-fit points included, of least x then y of the reference point) and keep
the best by the seed's objective: least far edge ``u.x + xmax`` of the placed
part, then least ``y``. Under continuous rotation the rotation solver gives
the triple contact of least x over the whole angle range.

Every call to the solver is one *evaluation* of the budget (``Budget.tick``),
which makes the search's work count deterministic. Swapping in a faster
(incremental, cached) query object of the solver means changing
``Placer._fixed`` and ``Placer._rotating`` and nothing else.

Every placement is checked with shapely against the container and every
placed part, with the one Tolerance, before it is taken. With
``POLYPLACE_STRICT=1`` (on in the tests) a failure is an ``InternalError``;
without, the candidate is dropped and the next best taken.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field, replace

import numpy as np

from ..errors import InternalError
from ..geometry import Shape, Tolerance
from ..solver.feasibility import depths
from ..solver.types import FreeVertex, ObstacleSet
from .budget import Budget
from .congruent import Congruence, distinct_orientations, mirror_is_turned, rotational_symmetry
from .items import Orientation, PartType

__all__ = ["Candidate", "Placer", "strict_enabled"]


def strict_enabled() -> bool:
    return os.environ.get("POLYPLACE_STRICT", "") not in ("", "0", "false", "no")


@dataclass(frozen=True)
class Candidate:
    """A feasible placement of a part type: reference point ``(x, y)`` at ``orientation``."""

    orientation: Orientation
    x: float
    y: float
    far: float  # the placed part's far edge, x + xmax
    low: float  # the placed part's lowest point, y + ymin
    container: int  # which piece of the shrunk sheet
    # the part as placed, once the overlap check made it (the placing reuses it, and its shapely
    # polygon, instead of making both again)
    shape: Shape | None = field(default=None, compare=False, repr=False)

    def key(self) -> tuple[float, float]:
        return (self.far, self.low)


def better(a: Candidate, b: Candidate | None, tol: float) -> bool:
    """``a`` beats ``b`` by least far edge, then lowest bottom (ties within ``tol`` keep ``b``)."""
    if b is None:
        return True
    if a.far < b.far - tol:
        return True
    if a.far > b.far + tol:
        return False
    return a.low < b.low - tol


class Placer:
    """Asks the solver; counts every question on the budget."""

    def __init__(self, tol: Tolerance, budget: Budget, part_in_part: bool = True):
        self.tol = tol
        self.budget = budget
        self.part_in_part = part_in_part
        self.strict = strict_enabled()
        self.rejected = 0  # candidates of the solver that failed the overlap check
        from ..solver.incremental import IncrementalSolver

        # one incremental solver for the whole run: its states are kept per prefix
        # of each sheet's placed parts, so replayed prefixes cost nothing
        self._incremental = IncrementalSolver(tol, part_in_part)
        self._congruence = Congruence(tol.position)
        self._boxes: dict = {}  # sheet piece -> _Boxes of its placed parts
        self._box_like: dict = {}  # sheet piece -> whether it is exactly its bounding box
        self._distinct: dict = {}  # (shape, orientations) -> those not a translate of an earlier one
        # ("order", shape) -> its rotational symmetry's order; ("axis", shape) -> its mirror image turned
        self._symmetries: dict = {}
        self._rotation_mod = None

    # -- the solver, in one place ------------------------------------------
    def _prepare(self, obstacles: ObstacleSet):
        """The solver's query context for one obstacle set (prepared once, asked per orientation)."""
        return (obstacles, self._incremental.allowed(obstacles.container, obstacles.placed))

    def _fixed(self, solver, shape: Shape, angle: float) -> FreeVertex | None:
        obstacles, allowed = solver
        # shapes are recognized by identity: the base shapes of a part type persist for the run;
        # a shape that is an earlier one moved is asked as that one (nesting/congruent.py)
        rep, d = self._congruence.representative(shape)
        v = self._incremental.bottom_left(rep, rep, angle, obstacles.container, obstacles.placed, allowed)
        if v is None or rep is shape:
            return v
        dx, dy = Congruence.shift(angle, d)
        return FreeVertex(v.x - float(dx), v.y - float(dy), v.contacts, v.angle)

    def _rotating(self, shape: Shape, obstacles: ObstacleSet) -> FreeVertex | None:
        if self._rotation_mod is None:
            from ..solver import rotation

            self._rotation_mod = rotation
        from ..solver.types import Interrupted
        from .budget import Exhausted

        # one rotating query can take long: the time limit and Ctrl+C reach inside it; an
        # interrupted query has no answer (never a partial one), so results stay reproducible
        budget = self.budget

        def stop() -> bool:
            if budget.external_stop():
                return True
            if budget.deadline is not None and budget.clock() >= budget.deadline:
                budget.timed_out = True
                return True
            return False

        # a part with a symmetry of order k is asked over a k-th of the turn: the rest repeats it
        # (the samples' star: 4.2 -> 0.9 s a question, the same placement)
        k = self.symmetry(shape)
        # the first incumbent's fixed-angle seeds as far apart as over a whole turn (16 a turn, the
        # period's two ends included): a 360-gon asked over one degree spent half its time on 16
        seeds = 16 if k == 1 else max(2, math.ceil(16 / k) + 1)
        try:
            return self._rotation_mod.bottom_left_rotating(shape, obstacles, self.tol, (0.0, 2.0 * math.pi / k),
                                                           seed_angles=seeds, stop=stop)
        except Interrupted:
            raise Exhausted() from None

    # -- queries -------------------------------------------------------------
    def distinct(self, ptype: PartType, orientations: list[Orientation]) -> list[Orientation]:
        """``orientations`` less those a symmetry of the part makes repeat an earlier one."""
        # a translate of another type's shape has the same symmetries: asked once per shape
        rep, _ = self._congruence.representative(ptype.part.shape)
        key = (rep, tuple(orientations))
        got = self._distinct.get(key)
        if got is None:
            got = distinct_orientations(ptype.oriented, list(orientations), 1e-3 * self.tol.position)
            self._distinct[key] = got
        return got

    def symmetry(self, shape: Shape) -> int:
        """The order of ``shape``'s rotational symmetry (congruent.rotational_symmetry), once per shape."""
        return self._memo("order", shape, rotational_symmetry)

    def mirror_repeats(self, shape: Shape) -> bool:
        """Is ``shape``'s mirror image ``shape`` turned (congruent.mirror_is_turned), once per shape?"""
        return self._memo("axis", shape, mirror_is_turned)

    def _memo(self, what: str, shape: Shape, test):
        key = (what, shape)
        got = self._symmetries.get(key)
        if got is None:
            got = self._symmetries[key] = test(shape, 1e-3 * self.tol.position)
        return got

    def obstacles(self, container: Shape, placed: tuple[Shape, ...]) -> ObstacleSet:
        if not self.part_in_part:
            placed = tuple(p.without_holes() if p.holes else p for p in placed)
        return ObstacleSet(container, placed, self.part_in_part)

    def best(self, ptype: PartType, orientations: list[Orientation] | None,
             containers: tuple[Shape, ...], placed: tuple[Shape, ...],
             hard: bool = True, max_far: float | None = None) -> Candidate | None:
        """The best feasible placement of ``ptype`` on one sheet, or None.

        ``orientations`` restricts the discrete angles tried (None: all the
        type allows). ``hard``: the budget may stop this query (the search) or
        only an external stop may (the constructive pass). ``max_far``: a
        strip's bound, which no placed part may pass.
        """
        found: list[Candidate] = []
        for ci, c in enumerate(containers):
            cb = c.bounds
            # one piece of sheet holds every placed part; of several, each sees those it meets
            near = placed if len(containers) == 1 else tuple(p for p in placed if _boxes_meet(p.bounds, cb))
            obs = self.obstacles(c, near)
            solver = None
            if ptype.continuous and orientations is None:
                # a part with an axis of symmetry is its own mirror image turned: at any angle its
                # mirrored placements are its placements, and the mirrored question is not asked
                # (its answer could only tie, and ties keep the unmirrored one)
                mirrors = (False, True) if ptype.mirror and not self.mirror_repeats(ptype.base(False)) else (False,)
                for m in mirrors:
                    self.budget.tick(hard)
                    v = self._rotating(ptype.base(m), obs)
                    if v is not None:
                        found.append(_candidate(ptype, Orientation(float(v.angle), m), v, ci))
            for o in self.distinct(ptype, orientations if orientations is not None else ptype.orientations):
                self.budget.tick(hard)
                if solver is None:
                    solver = self._prepare(obs)
                v = self._fixed(solver, ptype.base(o.mirrored), o.angle)
                if v is not None:
                    found.append(_candidate(ptype, o, v, ci))
        if max_far is not None:
            # exact: the bottom-left vertex has the least x, hence the least far edge, of its
            # orientation, so when it passes the bound no placement at that orientation stays inside
            found = [c for c in found if c.far <= max_far + self.tol.position]
        return self._first_verified(ptype, found, containers, placed)

    def _first_verified(self, ptype: PartType, found: list[Candidate], containers, placed) -> Candidate | None:
        """The best candidate that passes the overlap check (Deepnest's lesson: always check).

        The check is always on. Under POLYPLACE_STRICT a failure is an
        InternalError (a solver bug for the tests to catch); otherwise the
        candidate is dropped, counted in ``rejected``, and the next best taken,
        so an overlapping layout is never returned.
        """
        tol = self.tol.position
        ranked: list[Candidate] = []
        for cand in found:  # stable insertion by the objective: ties keep the earlier orientation
            k = len(ranked)
            while k > 0 and better(cand, ranked[k - 1], tol):
                k -= 1
            ranked.insert(k, cand)
        for cand in ranked:
            shape = ptype.oriented(cand.orientation).translated(cand.x, cand.y)
            problem = self.problem(shape, containers[cand.container], placed)
            if problem is None:
                return replace(cand, shape=shape)
            if self.strict:
                raise InternalError(problem)
            self.rejected += 1
        return None

    # -- the invariant -------------------------------------------------------
    def _meeting(self, container: Shape, placed: tuple, b) -> list:
        """The placed parts whose boxes meet ``b`` (a box array kept per sheet piece as it grows)."""
        boxes = self._boxes.get(container)
        if boxes is None:
            boxes = self._boxes[container] = _Boxes()
        return boxes.meeting(tuple(placed), b)

    def _is_box(self, container: Shape) -> bool:
        """Is the sheet piece exactly its bounding box (a strip, a WxH sheet)?"""
        got = self._box_like.get(container)
        if got is None:
            x0, y0, x1, y1 = container.bounds
            v = container.outer
            corners = {(float(x), float(y)) for x, y in v}
            got = self._box_like[container] = (
                not container.holes and corners == {(x0, y0), (x1, y0), (x1, y1), (x0, y1)}
                and abs(container.area) >= 0.5 * (x1 - x0) * (y1 - y0) > 0)  # not a bow tie
        return got

    def problem(self, shape: Shape, container: Shape, placed: tuple[Shape, ...]) -> str | None:
        """Why ``shape`` is not a valid placement (an overlap deeper than the tolerance), or None."""
        p = shape.to_shapely()
        # the checker's rule (ALGORITHM.md §7, checking/kernel.py): an overlap, or the part beyond
        # the sheet, is a problem when a piece of it is thicker (2 area / perimeter) than the
        # tolerance. The total area against tolerance x outline let a sliver 2.5e-6 thick under a
        # 60 mm part through, which `polyplace check` then refused (corpus: mut-hook-3)
        tol = self.tol.position
        b = shape.bounds
        if not (self._is_box(container) and _box_within(b, container.bounds)):  # else nothing is outside
            out = float(depths([p.difference(container.to_shapely())])[0])
            if out > tol:
                return f"placement leaves the sheet by depth {out:.3g} (tolerance {tol:.3g}) at {b}"
        for q in self._meeting(container, placed, b):
            qb = q.bounds
            if min(b[2], qb[2]) - max(b[0], qb[0]) <= 0.5 * tol or min(b[3], qb[3]) - max(b[1], qb[1]) <= 0.5 * tol:
                continue  # no overlap thicker than tol/2 fits there (feasibility._boxes_thicker's lemma)
            qs = (q.without_holes() if not self.part_in_part else q).to_shapely()
            d = float(depths([p.intersection(qs)])[0])
            if d > tol:
                return f"placement overlaps a placed part by depth {d:.3g} (tolerance {tol:.3g}) at {shape.bounds}"
        return None


class _Boxes:
    """The bounding boxes of a sequence of placed parts, as an array grown with the sequence."""

    def __init__(self) -> None:
        self.placed: tuple = ()
        self.boxes = np.zeros((0, 4))

    def meeting(self, placed: tuple, b) -> list:
        n = len(self.placed)
        if not (n <= len(placed) and self.placed == placed[:n]):
            n, self.boxes = 0, np.zeros((0, 4))
        if n < len(placed):
            self.boxes = np.vstack([self.boxes, np.array([q.bounds for q in placed[n:]], dtype=float)])
        self.placed = placed
        B = self.boxes
        hit = np.flatnonzero((B[:, 0] <= b[2]) & (b[0] <= B[:, 2]) & (B[:, 1] <= b[3]) & (b[1] <= B[:, 3]))
        return [placed[i] for i in hit]


def _candidate(ptype: PartType, o: Orientation, v: FreeVertex, container: int) -> Candidate:
    b = ptype.oriented(o).bounds
    x, y = float(v.x), float(v.y)
    return Candidate(o, x, y, x + b[2], y + b[1], container)


def _box_within(a, b) -> bool:
    """Does box ``a`` lie inside box ``b`` (boundaries included)?"""
    return b[0] <= a[0] and b[1] <= a[1] and a[2] <= b[2] and a[3] <= b[3]


def _boxes_meet(a, b) -> bool:
    return a[0] <= b[2] and b[0] <= a[2] and a[1] <= b[3] and b[1] <= a[3]
