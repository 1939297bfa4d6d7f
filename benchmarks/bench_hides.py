#!/usr/bin/env python3
"""The rotating questions of a nest of leather hides at any angle, each one timed, the answers hashed.

A nest of ``bins/baldacci1`` (hides with defects; its items give no allowed
orientations, which the format reads as any angle) asks the rotating solver
one question per part and hide tried: where does this part go, at any angle,
on this hide holding these parts? The constructive pass asks them in the same
order on every run of the same code, so the first ``--questions`` of them are
a fixed workload: run this in two checkouts and compare the times, and the
hash of the answers (angle, position and contacts, bit for bit), which must
be equal where a change only makes the solver faster.

    python benchmarks/bench_hides.py                   # baldacci1, the first 21 questions
    python benchmarks/bench_hides.py baldacci2 --questions 40
    python benchmarks/bench_hides.py --questions 60 --answers answers.jsonl   # to compare two checkouts

Prints a markdown table (one row per question: the hide's vertices, the parts
on it, the part's vertices, the answer or 'none', seconds) and the totals.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))

from bench_nesting import instance_files, load  # noqa: E402
from polyplace_cli.model import NestOptions  # noqa: E402
from polyplace_cli.nesting import nest  # noqa: E402
from polyplace_cli.nesting import placer as placer_module  # noqa: E402


class _Enough(Exception):
    """Raised by the timing hook after the last question asked for."""


def questions(path: Path, count: int) -> list[dict]:
    """The first ``count`` rotating questions of the constructive pass on ``path``, timed."""
    asked: list[dict] = []
    real = placer_module.Placer._rotating

    def timed(self, shape, obstacles):
        t0 = time.perf_counter()
        v = real(self, shape, obstacles)
        seconds = time.perf_counter() - t0
        answer = None if v is None else (v.angle.hex(), v.x.hex(), v.y.hex(), repr(v.contacts))
        asked.append(dict(sheet=obstacles.container.vertex_count, placed=len(obstacles.placed),
                          part=shape.vertex_count, answer=answer, angle=None if v is None else v.angle,
                          seconds=seconds))
        if len(asked) >= count:
            raise _Enough
        return v

    sheets, parts = load(path)
    placer_module.Placer._rotating = timed
    try:
        nest(sheets, parts, NestOptions())
    except _Enough:
        pass
    finally:
        placer_module.Placer._rotating = real
    return asked


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("instance", nargs="?", default="baldacci1")
    ap.add_argument("--questions", type=int, default=21)
    ap.add_argument("--answers", type=Path, help="write the answers (hex floats, contacts) as JSON lines here")
    a = ap.parse_args()
    files = instance_files([a.instance])
    if not files:
        sys.exit(f"no instance {a.instance!r} under the shared instances (../shared absent?)")
    from polyplace_cli import warming
    from polyplace_cli.solver import compiled

    compiled.warm()  # loaded (or compiled) before timing, as a long nest has them
    warming.join_all()
    asked = questions(files[0], a.questions)
    print("| # | hide vertices | parts on it | part vertices | answer (angle, rad) | s |")
    print("|---:|---:|---:|---:|---|---:|")
    for i, q in enumerate(asked, 1):
        ans = "none" if q["answer"] is None else f"{q['angle']:.6f}"
        print(f"| {i} | {q['sheet']} | {q['placed']} | {q['part']} | {ans} | {q['seconds']:.2f} |")
    if a.answers:
        a.answers.write_text("".join(json.dumps(q["answer"]) + "\n" for q in asked))
    found = [q for q in asked if q["answer"] is not None]
    none = [q for q in asked if q["answer"] is None]
    digest = hashlib.sha256(repr([q["answer"] for q in asked]).encode()).hexdigest()[:16]
    print(f"\n{len(asked)} questions in {sum(q['seconds'] for q in asked):.1f} s: {len(found)} placed "
          f"({sum(q['seconds'] for q in found):.1f} s), {len(none)} no place "
          f"({sum(q['seconds'] for q in none):.1f} s); answers' hash {digest}")


if __name__ == "__main__":
    main()
