"""Compiled kernels compiled (or loaded from numba's cache) in a thread, never inside a timed call.

On a fresh install numba compiles a kernel on its first call: seconds inside
one call, where no time limit is read. Code that has a slower path of its own
starts the compilation here and takes that path until the kernel is ready;
code that has none waits for it between reads of its budget.

A process forked while such a thread compiles (holding numba's and the
import system's locks) would wait for them forever (the batch's workers after
a nest did): the fork waits for the threads first.
"""

from __future__ import annotations

import os
import threading

__all__ = ["THREAD_NAME", "join_all", "start"]

#: the name of the threads compiling kernels
THREAD_NAME = "polyplace-kernels"


def start(target) -> threading.Thread:
    """Run ``target`` (a call that compiles kernels) in a daemon thread; exceptions are dropped
    (the kernel's own call raises them where it matters)."""

    def run() -> None:
        try:
            target()
        except Exception:  # pragma: no cover - reported by the kernel's own call
            pass

    t = threading.Thread(target=run, name=THREAD_NAME, daemon=True)
    t.start()
    return t


def join_all() -> None:
    """Wait for every thread of this process compiling kernels (but the calling one)."""
    for t in threading.enumerate():
        if t.name == THREAD_NAME and t is not threading.current_thread():
            t.join()


if hasattr(os, "register_at_fork"):
    os.register_at_fork(before=join_all)
