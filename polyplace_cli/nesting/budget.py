"""The budget of a run: evaluations counted, an optional deadline, an external stop.

One *evaluation* is one question to the solver, or one move of the
separator in a squeeze (separate.py; its workers move copies of one layout
side by side, and a round counts the moves of the worker that made most),
counted over the whole run (the constructive pass included). The count is the clock of the search: a
run limited by ``evaluations`` stops at exactly the same question whatever
the machine's load, and a time-limited run reports the count it reached, so
rerunning with ``evaluations`` set to that count stops at the same question
and gives the same layout. Time is read only to decide when to stop, never
to decide anything else. The time limit covers the constructive pass too;
``evaluations=0`` is the constructive pass alone.

Why the replay agrees: it stops at the first check of the budget at its
count, the timed run at a later one (the first after the deadline), and
between the two the timed run must change nothing the result is made of.
So taking a new best layout counts one evaluation (``Search._offer``): a
squeeze can find its squeezed layout already apart without a single move,
and a timed run took such a layout after the count its replay stopped at
(CI, 2026-12-24: the replay 0.125 longer; a clock that advances by one at
each reading found it at 7 of 30 deadlines, ``test_search_replay``). A
question the time limit interrupts (one rotating query can take seconds) is
counted and has no answer; the replay answers it and stops at the next, the
fixed-angle question that follows every rotating one in the same insert
(placer.py), so the part stays unplaced either way. (A run stopped before
its first question reports 0, which as a limit means the constructive pass
alone: there is nothing to replay.)
"""

from __future__ import annotations

import time
from typing import Callable

__all__ = ["Budget", "Exhausted"]


class Exhausted(Exception):
    """The budget ran out (or a stop was asked) before a question to the solver."""


class Budget:
    def __init__(self, evaluations: int | None = None, time_limit: float | None = None,
                 stop: Callable[[], bool] | None = None, clock: Callable[[], float] = time.monotonic):
        self.limit = evaluations
        self.clock = clock
        self.start = clock()
        self.deadline = None if time_limit is None else self.start + float(time_limit)
        self.stop = stop
        self.count = 0
        self.stopped = False  # an external stop was asked
        self.timed_out = False

    def elapsed(self) -> float:
        return self.clock() - self.start

    def remaining_seconds(self) -> float | None:
        return None if self.deadline is None else max(0.0, self.deadline - self.clock())

    def external_stop(self) -> bool:
        if not self.stopped and self.stop is not None and self.stop():
            self.stopped = True
        return self.stopped

    def exhausted(self) -> bool:
        """Whether the search must end now (checked between and inside candidates)."""
        if self.external_stop():
            return True
        if self.limit is not None and self.count >= self.limit:
            return True
        if self.deadline is not None and self.clock() >= self.deadline:
            self.timed_out = True
            return True
        return False

    def tick(self, hard: bool = True) -> None:
        """Count one question; raise Exhausted first when it may not be asked.

        ``hard=False`` (the constructive pass): an external stop and the time
        limit interrupt it; an evaluation budget only when it is positive and
        smaller than the pass (0 means the constructive pass alone), so that
        rerunning a time-limited run that ended inside the pass with its
        count ends at the same question.
        """
        if hard:
            if self.exhausted():
                raise Exhausted()
        elif self.external_stop():
            raise Exhausted()
        elif self.deadline is not None and self.clock() >= self.deadline:
            self.timed_out = True
            raise Exhausted()
        elif self.limit and self.count >= self.limit:
            raise Exhausted()
        self.count += 1

    def allowance(self) -> int:
        """How many evaluations may be counted now, in one go (a round of separator moves); raises
        Exhausted when none may. The time limit and a stop are read only here, between rounds."""
        if self.exhausted():
            raise Exhausted()
        return (1 << 62) if self.limit is None else self.limit - self.count

    def spend(self, n: int) -> None:
        """Count ``n`` evaluations made within an allowance."""
        self.count += n

    def why(self) -> str:
        """What ended the run early, as a reason for the parts it did not reach."""
        if self.stopped:
            return "not placed: the run was stopped before its turn"
        # one text for the time limit and the evaluations, so that a replay gives the same bytes
        return "not placed: the run's budget ran out before its turn"
