"""A time-limited run replayed with its evaluation count gives the same layout, wherever the time ran out.

The wall clock is replaced by one that advances by one at each reading, so
that a deadline of ``d`` stops the run at the ``d``-th reading of the budget:
sweeping ``d`` stops it at every kind of check in turn (a question, a round
of separator moves, a wait for the kernels, a table build), deterministically.
"""

from __future__ import annotations

import math

import functools
from dataclasses import replace


import pytest

from polyplace_cli.model import NestOptions, Rotations, Sheet
from polyplace_cli.nesting import core, nest
from polyplace_cli.nesting.budget import Budget
from test_nesting_core import MIXED, signature

STRIP = [Sheet.parse_spec("strip:30")]


class Readings:
    """A clock that reads 1, 2, 3, ...: time is the number of times it was read."""

    def __init__(self):
        self.t = 0

    def __call__(self) -> float:
        self.t += 1
        return float(self.t)


def timed_and_replayed(monkeypatch, parts, options: NestOptions, readings: int, sheets=STRIP):
    """The run stopped at about the ``readings``-th reading of its clock, and its replay by count."""
    with monkeypatch.context() as m:
        m.setattr(core, "Budget", functools.partial(Budget, clock=Readings()))
        # core takes the write reserve off the limit (and the wall time since the start, about 0)
        timed = nest(sheets, parts, replace(options, time_limit=readings / (1 - core._WRITE_RESERVE)))
    again = nest(sheets, parts, replace(options, evaluations=timed.evaluations))
    return timed, again


def test_a_squeeze_that_needs_no_move_is_counted_when_taken(monkeypatch):
    # CI, 2026-12-24: a squeeze whose squeezed layout was already apart (no separator move) was
    # taken as the best after the count its replay stopped at; the replay came out 0.125 longer.
    # Deadlines around 1,800 evaluations of this seed hit that at 7 of 30 before the fix.
    for readings in range(700, 731, 2):
        timed, again = timed_and_replayed(monkeypatch, MIXED[:2], NestOptions(seed=0), readings)
        assert timed.evaluations > 1000
        assert signature(again) == signature(timed), readings
        assert again.evaluations == timed.evaluations


def test_a_search_over_sheets_is_replayed_wherever_it_stops(monkeypatch):
    # sheets, not a strip: no squeezes, and the first part on an empty sheet is answered from memory
    # without a question (Engine._best_on); 0 of 130 deadlines up to 2,600 evaluations disagreed
    sheets = [Sheet.parse_spec("30x30")]
    for readings in range(150, 1000, 85):
        timed, again = timed_and_replayed(monkeypatch, MIXED, NestOptions(seed=0), readings, sheets)
        assert signature(again) == signature(timed), readings


def test_a_rotating_question_the_time_limit_interrupts_leaves_what_its_replay_leaves(monkeypatch):
    from polyplace_cli.solver import rotation
    from polyplace_cli.solver.types import Interrupted

    interrupted = []
    query = rotation.bottom_left_rotating

    def recorded(*args, **kwargs):
        try:
            return query(*args, **kwargs)
        except Interrupted:
            interrupted.append(1)
            raise

    monkeypatch.setattr(rotation, "bottom_left_rotating", recorded)
    # no mirror: the rotating question is followed by one question only, the part at 0 degrees
    parts = [p.with_changes(mirror=False, quantity=1) for p in MIXED[:2]]
    for readings in range(2, 150, 7):
        timed, again = timed_and_replayed(monkeypatch, parts, NestOptions(rotations=Rotations.any()), readings)
        if timed.evaluations == 0:
            continue  # stopped before its first question: 0 as a limit is the constructive pass alone
        assert signature(again) == signature(timed), readings
    assert len(interrupted) >= 3  # the sweep stopped the run inside rotating questions


@pytest.mark.usefixtures("compiled_kernels")
def test_the_kernels_becoming_ready_at_any_question_changes_no_layout(monkeypatch):
    # the solver's kernels become ready in a thread, at a moment that depends on the machine: a
    # timed run and its replay switch from the numpy and shapely references at different questions
    from polyplace_cli.solver import compiled

    options = NestOptions(evaluations=600, rotations=Rotations.every(4))
    reference = signature(nest(STRIP, MIXED, options))
    calls = {"n": 0, "switch": math.inf}

    def ready(seconds: float = 0.0) -> bool:
        calls["n"] += 1
        return calls["n"] > calls["switch"]

    monkeypatch.setattr(compiled, "ready", ready)
    assert signature(nest(STRIP, MIXED, options)) == reference  # never ready: the references alone
    asked = calls["n"]  # how often a run without the kernels asks
    assert asked > 200
    for switch in (1, 40, asked // 3, asked - 10):
        calls.update(n=0, switch=switch)
        assert signature(nest(STRIP, MIXED, options)) == reference, switch
        assert calls["n"] > switch  # the switch came inside the run
