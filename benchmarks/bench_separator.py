"""The separator's rate: moves a second over the first squeezes of a strip instance.

For each instance: the constructive pass (seed 0), then ``--attempts``
squeezes as the search makes them (``Search._squeeze_strip``: a shorter
length, the separator's rounds until nothing overlaps or its strikes run out,
the separated layout verified and taken), with no time limit. A round counts
the moves of the worker that made most, as the search's budget does. Run
twice, the first to compile the kernels (or load them from numba's cache);
the second is timed, and builds its own pair tables as a search does.

The last column is a hash of the best layout at the end and of the count:
equal between two versions of the code, the two made the same moves, and
the rates compare the same work.

    python benchmarks/bench_separator.py                  # shirts, dagli, jakobs1, albano, trousers
    python benchmarks/bench_separator.py shapes1 --attempts 20
"""

from __future__ import annotations

import argparse
import hashlib
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(Path(__file__).resolve().parent))

from bench_nesting import INSTANCES, load  # noqa: E402
from polyplace_cli.model import NestOptions  # noqa: E402
from polyplace_cli.nesting import core  # noqa: E402
from polyplace_cli.nesting.budget import Budget  # noqa: E402
from polyplace_cli.nesting.search import Search  # noqa: E402


def squeezes(name: str, attempts: int) -> tuple[int, int, float, str, float]:
    """(successes, moves, seconds, hash, density) of ``attempts`` squeezes of ``name`` from its constructive layout."""
    sheets, parts = load(INSTANCES / f"{name}.json")
    budget = Budget(0)
    _types, items, engine = core._setup(sheets, parts, NestOptions(), budget)
    search = Search(engine, items, budget, 0, None, None, 0)
    search.run(tuple((it, -1) for it in items))  # the constructive pass: the best so far
    search.budget = engine.placer.budget = Budget()  # no limit
    t = time.perf_counter()
    ok = sum(bool(search._squeeze_strip()) for _ in range(attempts))
    secs = time.perf_counter() - t
    sig = repr([(p.item.type, p.item.copy, p.x, p.y) for p in search.best.sheets[0].placed]) + str(search.budget.count)
    used = search.best.sheets[0]
    density = used.used_area() / (used.far() * used.kind.containers()[0].bounds[3])
    return ok, search.budget.count, secs, hashlib.sha1(sig.encode()).hexdigest()[:12], density


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("instances", nargs="*", default=["shirts", "dagli", "jakobs1", "albano", "trousers"])
    ap.add_argument("--attempts", type=int, default=30)
    a = ap.parse_args(argv)
    missing = [n for n in a.instances if not (INSTANCES / f"{n}.json").exists()]
    if missing:
        print(f"no instance {', '.join(missing)} in {INSTANCES} (POLYPLACE_SHARED sets where shared/ is)", file=sys.stderr)
        return 2
    print("| instance | attempts | separated | moves | time | moves a second | density | hash |")
    print("|---|---|---|---|---|---|---|---|")
    for name in a.instances:
        squeezes(name, a.attempts)  # the kernels compiled
        ok, moves, secs, h, density = squeezes(name, a.attempts)
        print(f"| {name} | {a.attempts} | {ok} | {moves} | {secs:.2f} s | {moves / secs:,.0f} | {100 * density:.2f} % | {h} |",
              flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
