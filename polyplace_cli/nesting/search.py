"""The search over the heuristic, within the budget, keeping the best layout.

Four kinds of moves, drawn from one seeded ``random.Random``:

- *order moves* change what the heuristic is given: swap two items of the
  order, move one, or force one item's orientation (or free it again). The
  new order is replayed from the first position that differs (prefix reuse)
  and abandoned as soon as it is worse than the current order's result
  (unplaced count, sheets and strip length never decrease while building).
  A hill climb over orders that accepts ties (plateau moves).
- *compaction moves* change the best layout itself. On a strip: pick a
  shorter bound, take out every part whose far edge passes it (the parts that
  stick out furthest) and a few others at random, and put them back into the
  free space that remains inside the bound; success is a strictly shorter
  layout. On sheets: empty the last sheet into the others (one fewer sheet)
  or pull back the parts of the last sheet that reach furthest, repairing the
  same way.
- *contact-greedy passes*, where one is cheap: the next part is the one whose
  outline touches most (then bottom-left), so pockets get the part that fits
  them; one deterministic pass starts the search, randomized ones (GRASP)
  take up to ``GRASP_SHARE`` of the evaluations. Exact fits come from these
  (the jigsaws dighe1/dighe2 pack to their optimum).
- *squeezes*, on a strip of one rectangle, up to ``SQUEEZE_SHARE`` of the
  work (a separator move weighed as ``MOVE_COST`` of a question): push the
  best layout's parts inside a slightly shorter length, which makes some
  overlap, and let the separator (separate.py) move them until none does.
  The parts may overlap on the way, so a squeeze reaches layouts that no
  sequence of overlap-free moves from a bottom-left layout does; a failed
  attempt is kept and the next one goes on from it, disrupted, as sparrow's
  exploration does; the result is taken only when every part passes the
  placer's overlap rule (the checker's).

Every question to the solver, and every move of the separator, is counted
(``Budget``); the search stops at one, never inside one, and the candidate in
progress is dropped, so the best layout is always complete. Time decides
only when to stop.
"""

from __future__ import annotations

import random
import threading
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Callable

from .. import warming
from .budget import Budget, Exhausted
from .construct import Engine, LayoutState
from .items import Item
from .prefix import Prefix

if TYPE_CHECKING:
    from .separate import Piece

__all__ = ["Progress", "Search", "score"]

#: share of order moves; the rest compact the best layout. Counted over 2,000 evaluations of fu,
#: jakobs1 and mao, compaction improved the best 1 time in 138 moves and order moves 14 in 135, so
#: compaction gets the smaller share (9 instances x 2 seeds at 0.85 instead of 0.5: +0.29 points of
#: density on average, 5 instances up, 4 down by at most 2)
ORDER_SHARE = 0.85
#: share of the search's work (MOVE_COST) that randomized contact-greedy passes may take, where one
#: is cheap (GREEDY_COST). Until run 10 the share was of evaluations, a separator move counting as
#: much as a placement: on shapes0 the passes took 20 of 30 s
GRASP_SHARE = 0.3
#: how much the contact of each candidate is randomly boosted in those passes (0.3: up to 30 %)
GRASP_NOISE = 0.3
#: the contact greedy starts the search when it costs at most this many evaluations
GREEDY_COST = 300
#: the search ends after this many moves in a row that asked the solver nothing
IDLE_MOVES = 200
#: share of the search's work that squeezing the strip may take, a separator move counting as
#: MOVE_COST of a question to the solver, so that the count stays the clock. 0.03 was a move's cost
#: in time when it was set (run 7). Measured again on d773c2d (14 strips, 20 s, seed 0: the time
#: inside squeezes per move against the time inside order moves per question), a move costs
#: 0.009-0.026 of a question (35-100 us against 2.8-4.5 ms), median 0.012: at 0.03 squeezes had
#: 70-75 % of the time, and order moves, which improved the best 0-1 times in 10-63 tries a run,
#: 15-25 %. At 0.01, 30 s, seeds 0-3 (runs 36-39): +0.22 points of density over the 48 non-jigsaw
#: strip-seeds (26 up, 20 down), 45 of 48 at 0.97 of sparrow against 44 (BENCHMARKS.md). (0.015
#: was tried on b551660, whose squeezes went on from the best, not their own line: jakobs1 lost
#: 5.5 points.)
SQUEEZE_SHARE = 0.9
MOVE_COST = 0.01
#: the squeeze's first (and largest) share of the length, and its least
#: (0.02 until run 9: 7 attempts in 30 s on shirts, each about 4 s; 0.005 until run 47: at 900,000
#: evaluations, seeds 0-3, 0.002 moved shapes1 off its 56-long rows at three seeds of four, 71.55 %
#: -> 73.15 % on average, and shapes0 65.81 % -> 66.69 %, the two strips below 0.97 of sparrow;
#: over the 12 non-jigsaw strips +0.11 points on average, 25 up, 20 down, marques -0.59, jakobs1 -0.56)
SQUEEZE_START = 0.002
SQUEEZE_LEAST = 0.0005
#: failed attempts at one squeezed length before the squeeze starts again from the best, smaller;
#: and the spread (half-normal, a share of the pool) of the failed layout the next attempt starts from
SQUEEZE_TRIES = 8
SQUEEZE_POOL_SPREAD = 0.25
#: the separator keeps dense n x n matrices of overlaps and weights: 400 parts are 2.6 MB of them,
#: 10,000 would be 1.6 GB, so longer strips are not squeezed
SQUEEZE_MAX_PARTS = 400


@dataclass(frozen=True)
class Progress:
    """What a progress callback is told (phase "constructive", "search" or "done")."""

    phase: str
    evaluations: int
    elapsed: float
    placed: int
    parts: int
    sheets: int
    utilization: float
    length: float | None
    improved: bool = False
    time_limit: float | None = None
    evaluation_limit: int | None = None


#: a genome: the order, each item with a forced orientation index (-1: free)
Genome = tuple[tuple[Item, int], ...]


@dataclass(eq=False)
class Trace:
    genome: Genome
    snapshots: list[LayoutState]  # snapshots[k]: the state after the first k items

    @property
    def final(self) -> LayoutState:
        return self.snapshots[-1]


def _is_strip(state: LayoutState, engine: Engine) -> bool:
    return all(k.is_strip for k in engine.stock.kinds)


def score(state: LayoutState, strip: bool) -> tuple:
    """Smaller is better: unplaced items first, then length (strip) or sheets, their area, the last sheet's reach."""
    unplaced = len(state.unplaced)
    if strip:
        length = max((s.far() for s in state.sheets), default=0.0)
        # among equal lengths, prefer the layout whose parts reach less far on average (a gradient
        # on the plateaus of the length)
        n = max(1, sum(len(s.placed) for s in state.sheets))
        return (unplaced, length, sum(p.far for s in state.sheets for p in s.placed) / n)
    area = sum(s.kind.area() for s in state.sheets)
    last = state.sheets[-1].far() if state.sheets else 0.0
    return (unplaced, len(state.sheets), area, last)


def less(a: tuple, b: tuple, tol: float) -> bool:
    for x, y in zip(a, b):
        t = 0 if isinstance(x, int) else tol
        if x < y - t:
            return True
        if x > y + t:
            return False
    return False


class Search:
    def __init__(self, engine: Engine, items: list[Item], budget: Budget, seed: int,
                 progress: Callable[[Progress], None] | None = None,
                 time_limit: float | None = None, evaluation_limit: int | None = None):
        self.engine = engine
        self.items = items
        self.budget = budget
        self.rng = random.Random(seed)
        self.progress = progress
        self.strip = _is_strip(LayoutState(), engine)
        self.tol = engine.tol
        self.time_limit = time_limit
        self.evaluation_limit = evaluation_limit
        self.best: LayoutState | None = None
        self.best_score: tuple | None = None
        self.interrupted = False
        self.partial: LayoutState | None = None
        #: per move kind: [moves, improvements of the best, evaluations spent]
        self.stats: dict[str, list[int]] = {}
        self._pieces: dict = {}  # (type, orientations) -> separate.Piece
        self._store = None  # the separator's part kinds and pair tables (penetration.PairStore), kept for the run
        self._squeeze = SQUEEZE_START
        self._sq: dict | None = None  # the squeeze under way (_squeeze_strip)
        self._line: LayoutState | None = None  # the layout the squeezes go on from; None: the best
        self._warming: threading.Thread | None = None  # the separator's kernels compiling (_warm_kernels)

    # -- reporting ----------------------------------------------------------
    def _report(self, phase: str, state: LayoutState, improved: bool = False) -> None:
        if self.progress is None:
            return
        used = sum(s.used_area() for s in state.sheets)
        if self.strip:
            length = max((s.far() for s in state.sheets), default=0.0)
            denom = sum(float(s.kind.sheet.strip_height) * length for s in state.sheets)
        else:
            length = None
            denom = sum(s.kind.outline().area for s in state.sheets)
        self.progress(Progress(phase, self.budget.count, self.budget.elapsed(), state.placed_count(),
                               len(self.items), len(state.sheets), used / denom if denom > 0 else 0.0,
                               length, improved, self.time_limit, self.evaluation_limit))

    def _offer(self, state: LayoutState) -> bool:
        """Take ``state`` as the best if it is better; taking it counts one evaluation (budget.py)."""
        s = score(state, self.strip)
        if self.best_score is None or less(s, self.best_score, self.tol):
            self.budget.tick()  # raises when the budget is spent: the best stays as the replay has it
            self.best, self.best_score = state, s
            self._report("search", state, improved=True)
            return True
        return False

    # -- building from a genome --------------------------------------------
    def _orientations(self, item: Item, forced: int):
        if forced < 0:
            return None
        return [self.engine.types[item.type].orientations[forced]]

    def construct(self, genome: Genome, parent: Trace | None = None, worse_than: tuple | None = None,
                  hard: bool = True) -> Trace | None:
        """Build ``genome`` (reusing ``parent``'s common prefix); None when abandoned as worse."""
        k = 0
        if parent is not None:
            n = min(len(genome), len(parent.genome))
            while k < n and genome[k] == parent.genome[k]:
                k += 1
            snaps = parent.snapshots[:k + 1]
        else:
            snaps = [LayoutState()]
        state = snaps[-1]
        for item, forced in genome[k:]:
            self.partial = state
            state = self.engine.insert(state, item, self._orientations(item, forced), hard=hard)
            snaps.append(state)
            if hard is False:
                self._report("constructive", state)
            if worse_than is not None and self._worse_partial(state, worse_than):
                return None
        return Trace(genome, snaps)

    def _worse_partial(self, state: LayoutState, target: tuple) -> bool:
        s = score(state, self.strip)
        if s[0] > target[0]:
            return True
        if self.strip:
            return s[1] > target[1] + self.tol
        return s[1] > target[1]

    # -- moves ----------------------------------------------------------------
    def _mutate(self, genome: Genome) -> Genome:
        g = list(genome)
        n = len(g)
        r = self.rng.random()
        types = self.engine.types
        if r < 0.2:
            choices = [i for i, (it, _) in enumerate(g) if len(types[it.type].orientations) > 1]
            if choices:
                i = self.rng.choice(choices)
                it, f = g[i]
                opts = [-1] + list(range(len(types[it.type].orientations)))
                opts.remove(f)
                g[i] = (it, self.rng.choice(opts))
                return tuple(g)
        if n < 2:
            return tuple(g)
        if r < 0.6:
            i, j = self.rng.sample(range(n), 2)
            if g[i][0].type == g[j][0].type and g[i][1] == g[j][1]:
                return tuple(g)
            g[i], g[j] = g[j], g[i]
        else:
            i, j = self.rng.sample(range(n), 2)
            x = g.pop(i)
            g.insert(j, x)
        return tuple(g)

    def _repair(self, state: LayoutState, removed, bound: float | None) -> LayoutState | None:
        """Put ``removed`` back (largest first, sometimes shuffled) without opening sheets; None if one fails."""
        items = [p.item for p in removed]
        if self.rng.random() < 0.3:
            self.rng.shuffle(items)
        else:
            items.sort(key=lambda it: (-self.engine.types[it.type].area, it.type, it.copy))
        n_unplaced = len(state.unplaced)
        for it in items:
            state = self.engine.insert(state, it, None, hard=True, open_sheets=False, bound=bound)
            if len(state.unplaced) > n_unplaced:
                return None
        return state

    def _ruin(self, state: LayoutState, protect: set, k: int) -> set:
        """Up to ``k`` random placed items (not in ``protect``) to take out as well."""
        pool = [p.item for s in state.sheets for p in s.placed if p.item not in protect]
        return set(self.rng.sample(pool, min(k, len(pool)))) if pool else set()

    def _compact_strip(self, step: float) -> bool:
        """Shorter strip and repair: the parts past the new bound, and the tail before it, go back in."""
        best = self.best
        length = self.best_score[1]
        bound = length - step
        if bound <= 0:
            return False
        sheets = tuple(replace(s, bound=bound, failed=frozenset()) for s in best.sheets)
        state = LayoutState(sheets, best.unplaced)
        placed = [p for s in sheets for p in s.placed]
        if not placed:
            return False
        out = {p.item for p in placed if p.far > bound + self.tol}
        r = self.rng.random()
        if r < 0.5:
            # ruin the tail: every part reaching past a random line near the end
            widest = max(self.engine.types[p.item.type].width_bound() for p in placed)
            line = bound - self.rng.uniform(0.0, 1.5) * widest
            out |= {p.item for p in placed if p.far > line}
        else:
            out |= self._ruin(state, out, self.rng.choice((0, 1, 2, 3)))
        state, removed = self.engine.remove(state, lambda s, p: p.item in out)
        state = self._repair(state, removed, bound)
        return state is not None and self._offer(state)

    def _compact_sheets(self) -> bool:
        best = self.best
        if not best.sheets:
            return False
        last = best.sheets[-1]
        if len(best.sheets) > 1 and self.rng.random() < 0.5:
            out = {p.item for p in last.placed}  # one fewer sheet
        else:
            reach = sorted(last.placed, key=lambda p: -p.far)
            out = {p.item for p in reach[:self.rng.randint(1, max(1, min(4, len(reach))))]}
        out |= self._ruin(best, out, self.rng.choice((0, 1, 2, 3)))
        state, removed = self.engine.remove(best, lambda s, p: p.item in out)
        state = self._repair(state, removed, None)
        return state is not None and self._offer(state)

    # -- overlap minimization ------------------------------------------------------
    def _separable(self) -> bool:
        """A strip of one rectangular piece holding every part: what the separator works in."""
        best = self.best
        if best is None or len(best.sheets) != 1 or best.unplaced or not best.sheets[0].kind.is_strip:
            return False
        cs = best.sheets[0].containers()
        return len(cs) == 1 and not cs[0].holes and 1 < len(best.sheets[0].placed) <= SQUEEZE_MAX_PARTS

    def _piece(self, ptype, orientations: tuple) -> Piece:
        key = (ptype.index, orientations)
        got = self._pieces.get(key)
        if got is None:
            pip = self.engine.placer.part_in_part
            shapes = tuple(ptype.oriented(o).to_shapely() for o in orientations)
            grown = shapes
            if ptype.spacing > 0 or not pip:
                grown = tuple((ptype.grown(o) if ptype.spacing > 0 else ptype.oriented(o)) for o in orientations)
                grown = tuple((g if pip else g.without_holes()).to_shapely() for g in grown)
            from .separate import Piece  # numba and its compiled kernels only where a strip is squeezed

            got = self._pieces[key] = Piece.of(shapes, grown)
        return got

    def _verified(self, state: LayoutState) -> bool:
        """Every part of the one strip passes the placer's overlap rule against all the others."""
        sheet = state.sheets[0]
        container = sheet.containers()[0]
        grown = [p.grown for p in sheet.placed]
        for k, p in enumerate(sheet.placed):
            if self.engine.placer.problem(p.shape, container, tuple(grown[:k] + grown[k + 1:])) is not None:
                self.stats.setdefault("squeeze rejected", [0, 0, 0])[0] += 1
                return False
        return True

    def _work(self, spent: int) -> tuple[float, float]:
        """The squeezes' work and the whole search's, of ``spent`` evaluations: a move costs ``MOVE_COST``."""
        moves = self.stats.get("squeeze", [0, 0, 0])[2]
        return MOVE_COST * moves, spent - (1.0 - MOVE_COST) * moves

    def _grasp_turn(self, spent: int) -> bool:
        """Whether the randomized contact-greedy passes have had less than ``GRASP_SHARE`` of the work."""
        return self.stats.get("grasp", [0, 0, 0])[2] <= GRASP_SHARE * self._work(spent)[1]

    def _squeeze_turn(self, spent: int) -> bool:
        """Whether squeezes have had less than ``SQUEEZE_SHARE`` of the work."""
        squeezes, work = self._work(spent)
        return squeezes <= SQUEEZE_SHARE * work

    def _squeeze_strip(self) -> bool:
        """One attempt to separate the strip squeezed shorter (separate.py); True when the best improved.

        The squeezes go on from their own line: the last layout they
        separated, whether or not the best is shorter. A layout the order
        search builds bottom-left can be shorter than the line and still a
        poor start, its parts locked against each other (jakobs1: the order
        search found length 12 exactly, and at seed 0 no squeeze got below
        11.9 from it in 30 s; going on from their line, they reach 11.30). The line
        moves to the best only when it stalls: every attempt failed at the
        least amount.

        An attempt squeezes the line: the parts right of a random cut move
        left by the amount taken off the length (as sparrow narrows its
        strip), the rest only as far as the new end needs. The amount starts
        at ``SQUEEZE_START`` of the length, grows by half after a success (up
        to that) and halves after ``SQUEEZE_TRIES`` failed attempts at one
        target (down to ``SQUEEZE_LEAST``), when the squeeze starts again
        from the line. Between those, a failed attempt leaves its
        least-overlap layout in a pool; the next starts from one of the
        pool's better layouts with two large parts swapped (sparrow's
        disruption), weights kept.
        """
        line = self._line or self.best
        sq = self._sq
        if sq is None:
            sq = self._sq = self._squeeze_start(line, score(line, True)[1])
        sep, limit = sq["sep"], sq["limit"]
        if sq["pool"]:
            pool = sq["pool"]
            k = min(int(abs(self.rng.gauss(0.0, SQUEEZE_POOL_SPREAD)) * len(pool)), len(pool) - 1)
            sep.load(*pool[k][1:])
            sep.disrupt(limit)
        if sep.separate(limit):
            sheet = line.sheets[0]
            squeezed = replace(sheet.with_placed(()), failed=frozenset())
            for p, opts, o, (x, y) in zip(sq["placed"], sq["orients"], sep.orient, sep.pos):
                squeezed = self.engine.place_at(squeezed, p.item, opts[int(o)], float(x), float(y))
            state = LayoutState((squeezed,), line.unplaced)
            self._sq = None  # taken, or refused by the overlap rule: either way not a layout to go on from
            if not self._verified(state):
                return False
            self._line = state
            self._squeeze = min(SQUEEZE_START, self._squeeze * 1.5)
            return self._offer(state)
        sq["pool"].append((sep.total(), sep.orient.copy(), sep.pos.copy()))
        sq["pool"].sort(key=lambda e: e[0])
        if len(sq["pool"]) >= SQUEEZE_TRIES:
            if self._squeeze <= SQUEEZE_LEAST:
                self._line = None  # stalled: go on from the best
            self._squeeze = max(SQUEEZE_LEAST, self._squeeze * 0.5)
            self._sq = None
        return False

    def _squeeze_start(self, best: LayoutState, length: float) -> dict:
        """The best layout squeezed into a shorter length, loaded in a new separator."""
        sheet = best.sheets[0]
        container = sheet.containers()[0]
        placed = list(sheet.placed)
        types = self.engine.types
        pieces, orient, pos, orients = [], [], [], []
        for p in placed:
            ptype = types[p.item.type]
            opts = list(self.engine.placer.distinct(ptype, ptype.orientations)) if ptype.orientations else []
            if p.orientation not in opts:
                opts.insert(0, p.orientation)
            opts = tuple(opts)
            pieces.append(self._piece(ptype, opts))
            orients.append(opts)
            orient.append(opts.index(p.orientation))
            pos.append((p.x, p.y))
        limit = length * (1.0 - self._squeeze * self.rng.uniform(0.5, 1.0))
        x0 = container.bounds[0]
        cut = x0 + (length - x0) * self.rng.uniform(0.2, 0.8)
        moved = []
        for (x, y), p in zip(pos, placed):
            b = p.shape.bounds
            dx = length - limit if (b[0] + b[2]) / 2 > cut else 0.0
            # never past the strip's start: a part wider than the room left of the cut stays in
            moved.append((x - min(max(dx, p.far - limit), b[0] - x0), y))
        from .penetration import PairStore
        from .separate import Separator

        if self._store is None:
            self._store = PairStore()
        sep = Separator(pieces, container.bounds, self.rng, self.budget, 0.25 * self.tol,
                        self._store)
        sep.load(orient, moved)
        return {"sep": sep, "limit": limit, "placed": placed, "orients": orients, "pool": []}

    # -- the contact greedy --------------------------------------------------------
    def _contact(self, sheet, rec) -> float:
        """Share of the placed part's outline lying on the container's or a placed part's boundary."""
        import shapely

        shape = rec.shape.to_shapely()
        b = rec.shape.bounds
        eps = 1e3 * self.tol
        near = [p.grown.to_shapely().boundary for p in sheet.placed
                if p.grown.bounds[0] <= b[2] + eps and b[0] <= p.grown.bounds[2] + eps
                and p.grown.bounds[1] <= b[3] + eps and b[1] <= p.grown.bounds[3] + eps]
        near.append(sheet.containers()[rec.container].to_shapely().boundary)
        touching = shape.boundary.intersection(shapely.union_all(near).buffer(eps, quad_segs=2))
        return touching.length / shape.boundary.length

    def contact_greedy(self, genome: Genome, window: int, noise: float = 0.0) -> Trace:
        """A constructive pass that picks, among the next ``window`` part types of the order, the
        placement whose outline touches most (then the bottom-left objective).

        It fills pockets with the part that fits them, which is what exact fits need (a jigsaw of
        dighe1 packs to its optimum this way). The result is a genome with the chosen orientations
        forced, so that replaying it gives the same layout and the order search goes on from it.
        """
        types = self.engine.types
        remaining = [it for it, _ in genome]
        state = LayoutState()
        snaps, out = [state], []
        while remaining:
            best = None
            seen: list[int] = []
            for it in remaining:
                if it.type in seen:
                    continue
                if len(seen) >= window:
                    break
                seen.append(it.type)
                ptype = types[it.type]
                distinct = set(self.engine.placer.distinct(ptype, ptype.orientations))
                choices = [(-1, None)] if ptype.continuous else [(k, [o]) for k, o in enumerate(ptype.orientations)
                                                                 if o in distinct]
                for forced, orients in choices:
                    new = self.engine.insert(state, it, orients, hard=True)
                    if len(new.unplaced) > len(state.unplaced):
                        continue
                    before = {sh.sort_key(): sh for sh in state.sheets}
                    pos, sheet = next((i, sh) for i, sh in enumerate(new.sheets)
                                      if len(sh.placed) > len(before.get(sh.sort_key(), sh).placed)
                                      or sh.sort_key() not in before)
                    rec = sheet.placed[-1]
                    old = before.get(sheet.sort_key(), sheet.with_placed(()))
                    touch = self._contact(old, rec)
                    if noise:
                        touch *= 1.0 + noise * self.rng.random()
                    key = (pos, -round(touch, 4), rec.far, rec.shape.bounds[1])
                    if best is None or key < best[0]:
                        best = (key, it, forced, new)
            if best is None:  # the first remaining item fits nowhere: list it as the heuristic does
                it = remaining[0]
                best = (None, it, -1, self.engine.insert(state, it, None, hard=True))
            _, it, forced, state = best
            remaining.remove(it)
            out.append((it, forced))
            snaps.append(state)
        return Trace(tuple(out), snaps)

    # -- the run ----------------------------------------------------------------
    def _warm_kernels(self) -> None:
        """Where squeezes may come, compile the separator's kernels in a thread from the start.

        On a fresh install numba compiles them on first use: several seconds
        inside one call, where no time limit is read (an 8 s limit ended
        after 13 s). The thread does it while the constructive pass runs, and
        the first squeeze waits for it only as long as the budget allows
        (_kernels_ready). It changes when work is done, never what: the
        count and the layouts are the same.
        """
        if not self.strip or not 1 < len(self.items) <= SQUEEZE_MAX_PARTS or self.budget.limit == 0:
            return  # no squeeze can come (evaluations=0: the constructive pass alone)

        def warm() -> None:
            from .separate import warm as compile_kernels

            compile_kernels()

        self._warming = warming.start(warm)

    def _kernels_ready(self) -> None:
        """Wait for the kernels' thread, reading the budget between short waits (raises Exhausted)."""
        while self._warming is not None and self._warming.is_alive():
            if self.budget.exhausted():
                raise Exhausted()
            self._warming.join(0.05)
        self._warming = None

    def run(self, genome: Genome) -> LayoutState:
        self._warm_kernels()
        try:
            trace = self.construct(genome, hard=False)
        except Exhausted:
            # ended inside the constructive pass: what is placed stays, the rest is listed
            self.interrupted = self.budget.stopped
            state = self.partial or LayoutState()
            done = {p.item for s in state.sheets for p in s.placed} | {it for it, _ in state.unplaced}
            why = self.budget.why()
            rest = tuple((it, why) for it, _ in genome if it not in done)
            self.best = LayoutState(state.sheets, Prefix((*state.unplaced, *rest)))
            return self.best
        self.best, self.best_score = trace.final, score(trace.final, self.strip)
        self._report("search", self.best, improved=True)
        current, current_score = trace, self.best_score
        step = None
        try:
            n_types = len({it.type for it in self.items})
            cost = len(self.items) * n_types * max(len(t.orientations) for t in self.engine.types)
            cheap_greedy = cost <= GREEDY_COST
            if cheap_greedy and not self.budget.exhausted():
                g = self.contact_greedy(trace.genome, n_types)
                s = score(g.final, self.strip)
                self.stats["contact greedy"] = [1, int(self._offer(g.final)), self.budget.count]
                if not less(current_score, s, self.tol):
                    current, current_score = g, s
            idle = 0
            search_start = self.budget.count
            while not self.budget.exhausted():
                before = self.budget.count
                if idle > IDLE_MOVES:
                    break  # nothing left to try (one item, one orientation, nothing to compact)
                r = self.rng.random()
                if cheap_greedy and r < 0.5 and self._grasp_turn(self.budget.count - search_start):
                    # a randomized contact greedy (GRASP): exact fits are found by it (dighe2)
                    kind = "grasp"
                    g = self.contact_greedy(current.genome, n_types, noise=GRASP_NOISE)
                    s = score(g.final, self.strip)
                    improved = self._offer(g.final)
                    if not less(current_score, s, self.tol):
                        current, current_score = g, s
                elif (self.strip and self._squeeze_turn(self.budget.count - search_start) and self._separable()):
                    kind = "squeeze"
                    self._kernels_ready()
                    improved = self._squeeze_strip()
                elif r < ORDER_SHARE:
                    kind = "order"
                    g = self._mutate(current.genome)
                    improved = False
                    if g == current.genome:
                        idle += 1
                        continue
                    t = self.construct(g, current, worse_than=current_score)
                    if t is not None:
                        s = score(t.final, self.strip)
                        if not less(current_score, s, self.tol):  # ties accepted
                            current, current_score = t, s
                            improved = self._offer(t.final)
                elif self.strip:
                    kind = "compact"
                    length = self.best_score[1]
                    if step is None:
                        step = 0.01 * length
                    improved = self._compact_strip(step)
                    if improved:
                        step = min(step * 1.5, 0.05 * length)
                    else:
                        step = max(step * 0.8, 1e-4 * length)
                else:
                    kind = "compact"
                    improved = self._compact_sheets()
                idle = idle + 1 if self.budget.count == before else 0
                st = self.stats.setdefault(kind, [0, 0, 0])
                st[0] += 1
                st[1] += int(bool(improved))
                st[2] += self.budget.count - before
        except Exhausted:
            pass
        self.interrupted = self.budget.stopped
        return self.best
