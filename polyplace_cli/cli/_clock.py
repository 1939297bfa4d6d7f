"""When this run began, on the ``time.monotonic()`` clock.

``--time-limit`` is the wall-clock budget of the whole run (INTERFACE.md), so
when ``polyplace`` runs as its own process its clock starts when the process
does, not when ``nest`` is reached: Python's start and the imports before it
take 0.3 s on a quiet machine and 2-3 s on a loaded one. ``main`` calls
``mark()`` first of all; on Linux the kernel's start time of the process
(/proc/self/stat, clock ticks since boot) gives its age, elsewhere the clock
starts at ``mark()``. A command run inside another program (``app`` called
in-process, as the tests do) starts its clock when it starts.

A process's start is its fork, and an ``exec`` keeps it: ``sh -c "pip
install ... && polyplace nest ..."`` runs ``polyplace`` in the shell's own
process when it is the last command, so the age read was the shell's, and the
nest of the README's first command reported 34.6 s for 3 s of work (a
``--time-limit`` would have lost the 30 s of the install). Python's start is
work, not waiting: an age more than ``MAX_WAIT`` times the CPU time the
process has used (and over ``FLOOR`` s) is a wait before the ``exec``, and the
clock starts at ``mark()`` instead. From Python's start to ``mark()`` took
0.04-0.046 s for 0.035-0.04 s of CPU on this machine, quiet: a start slowed by
load stays under the floor unless it is slowed some 25 times.
"""

from __future__ import annotations

import os
import time

__all__ = ["mark", "run_started"]

_marked: float | None = None

#: an age is Python's own start when it is at most FLOOR seconds or MAX_WAIT times the CPU time used
FLOOR = 1.0
MAX_WAIT = 20.0


def _age_from_proc() -> float | None:
    try:
        with open("/proc/self/stat", "rb") as f:
            stat = f.read().decode("ascii", "replace")
        # the command name (field 2) is in parentheses and may hold spaces
        fields = stat[stat.rindex(")") + 2:].split()
        start_ticks = int(fields[19])  # field 22 of proc(5): starttime
        age = time.clock_gettime(time.CLOCK_BOOTTIME) - start_ticks / os.sysconf("SC_CLK_TCK")
    except (OSError, ValueError, IndexError, AttributeError):
        return None
    # a wrong reading must never extend the budget nor eat it whole
    if not 0.0 <= age < 60.0:
        return None
    # an exec after a wait keeps the process's start: that wait is not this run's
    return age if age <= max(FLOOR, MAX_WAIT * time.process_time()) else None


def mark() -> None:
    """This process is a ``polyplace`` run: its clock started when the process did."""
    global _marked
    now = time.monotonic()
    age = _age_from_proc()
    _marked = now if age is None else now - age


def run_started() -> float:
    """The ``time.monotonic()`` value at which this run began (taken once: a mark is used up)."""
    global _marked
    started, _marked = _marked, None
    now = time.monotonic()
    # a mark left by another command of a long-lived process is not this run's start
    return now if started is None or now - started > 60.0 else started
