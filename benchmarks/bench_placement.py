"""The placement step's cost as the layout grows: full fixed-angle query vs the incremental one.

    python benchmarks/bench_placement.py [--parts 600] [--out FILE]

One part type (a 10-vertex star) placed bottom-left, one copy after another,
on a wide sheet, at one angle; the time of each query is recorded. The full
query (``FixedAngleSolver.bottom_left``) looks at every contact left of the
answer, so its time grows with the layout; the incremental one
(``IncrementalSolver``, what ``polyplace nest`` uses) clips only near the new
part, so its time should stay flat. Both give the same layout (checked).
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from polyplace_cli.geometry import Shape, Tolerance  # noqa: E402
from polyplace_cli.solver import FixedAngleSolver, ObstacleSet  # noqa: E402
from polyplace_cli.solver.incremental import IncrementalSolver  # noqa: E402


def star() -> Shape:
    a = np.linspace(0, 2 * math.pi, 10, endpoint=False)
    r = np.where(np.arange(10) % 2 == 0, 1.0, 0.55)
    return Shape(np.c_[r * np.cos(a), r * np.sin(a)])


def run(n: int, incremental: bool):
    part = star()
    container = Shape.rectangle(0, 0, 2.2 * n / 8 + 10, 16)
    tol = Tolerance.for_bounds(container.bounds)
    inc = IncrementalSolver(tol)
    placed: list[Shape] = []
    times = []
    for _ in range(n):
        t = time.perf_counter()
        if incremental:
            v = inc.bottom_left(part, part, 0.0, container, tuple(placed))
        else:
            v = FixedAngleSolver(ObstacleSet(container, tuple(placed)), tol).bottom_left(part, 0.0)
        times.append(time.perf_counter() - t)
        if v is None:
            break
        placed.append(part.translated(v.x, v.y))
    return placed, np.array(times)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--parts", type=int, default=600)
    ap.add_argument("--out")
    args = ap.parse_args()
    n = args.parts
    full_layout, full_t = run(n, False)
    inc_layout, inc_t = run(n, True)
    same = len(full_layout) == len(inc_layout) and all(
        np.allclose(a.outer, b.outer, atol=1e-7) for a, b in zip(full_layout, inc_layout))
    buckets = [(0, 50), (n // 2 - 25, n // 2 + 25), (n - 50, n)]
    lines = ["## The placement step as the layout grows", "",
             f"`python benchmarks/bench_placement.py --parts {n}`: one 10-vertex star placed {n} times, bottom-left, "
             "one angle, on a 16-high sheet; mean seconds per query over 50 placements.", "",
             "| placements so far | full fixed-angle query | incremental query (used by nest) | ratio |",
             "|---|---|---|---|"]
    for lo, hi in buckets:
        f, i = full_t[lo:hi].mean(), inc_t[lo:hi].mean()
        lines.append(f"| {lo}-{hi} | {f:.4f} | {i:.4f} | {f / i:.1f} |")
    lines += ["", f"Same layout from both: {same}. Totals: full {full_t.sum():.1f} s, incremental {inc_t.sum():.1f} s.",
              ""]
    text = "\n".join(lines)
    print(text)
    if args.out:
        Path(args.out).write_text(text + "\n")


if __name__ == "__main__":
    main()
