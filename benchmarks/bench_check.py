"""Benchmark of ``polyplace check``: layouts of 100 / 1,000 / 10,000 parts, and the
checker's predicate against the exact oracle on 20,000 random pairs.

    python benchmarks/bench_check.py            # everything, writes BENCHMARKS.md ## Checking
    python benchmarks/bench_check.py --no-write # print only
    python benchmarks/bench_check.py --pairs 2000

Layouts are tight (every part touches its neighbours: the most candidate
pairs per part), built from three DXF part files (a square, an L, a
triangle) with quarter-turn rotations and mirroring, and timed through
``check_layout`` from the layout.json on disk: reading, rebuilding every
placement from its file and matrix, and all checks. A copy with three
injected defects shows they are found at each size.
"""

from __future__ import annotations

import argparse
import json
import math
import multiprocessing as mp
import os
import platform
import sys
import tempfile
import time
from pathlib import Path

import ezdxf

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))  # the shared exact oracles

from polyplace_cli.checking import check_layout  # noqa: E402
from polyplace_cli.geometry import Tolerance, placement_matrix  # noqa: E402

S = 10.0
SIZES = (100, 1_000, 10_000)


def _dxf(path: Path, ring) -> None:
    doc = ezdxf.new("R2000")
    doc.header["$INSUNITS"] = 4
    doc.modelspace().add_lwpolyline(ring, close=True)
    doc.saveas(path)


def _pl(part, k, x, y, angle_deg=0.0, mirrored=False):
    m = placement_matrix(math.radians(angle_deg), x, y, mirrored)
    return {"part": part, "source": f"parts/{part}.dxf", "copy": k, "x": x, "y": y, "angle_deg": angle_deg,
            "mirrored": mirrored, "matrix": [list(m[0]), list(m[1])]}


def tight_layout(n: int) -> dict:
    """``n`` parts in 2S x S cells, by turns: a square and one turned a quarter; two
    triangles tiling the left half (its right half empty); a mirrored square and a square."""
    cols = max(1, int(math.sqrt(n / 2)))
    pls = []
    k = 0
    cell = 0
    while k < n:
        cx, cy = (cell % cols) * 2 * S, (cell // cols) * S
        kind = cell % 3
        if kind == 0:  # two squares, the second turned a quarter about its origin
            pls.append(_pl("square", k + 1, cx, cy))
            pls.append(_pl("square", k + 2, cx + 2 * S, cy, 90.0))
        elif kind == 1:  # two triangles on the diagonal of a square, then the square's right half mirrored
            pls.append(_pl("triangle", k + 1, cx, cy))
            pls.append(_pl("triangle", k + 2, cx + S, cy + S, 180.0))
        else:
            pls.append(_pl("square", k + 1, cx + S, cy, 0.0, mirrored=True))
            pls.append(_pl("square", k + 2, cx + S, cy))
        k += 2
        cell += 1
    pls = pls[:n]
    rows = math.ceil(cell / cols)
    w, h = cols * 2 * S, rows * S
    return {"format": "polyplace.layout", "version": 1, "units": "mm",
            "options": {"spacing": 0.0, "margin": 0.0, "part_in_part": True},
            "sheets": [{"index": 1, "source": f"{w:g}x{h:g}", "bounds": [0, 0, w, h], "placements": pls}],
            "unplaced": [], "stats": {}}


def washer_layout(n: int) -> dict:
    """``n`` washers (r 12, a hole of r 6, both circles flattened by the reader) touching in a grid."""
    cols = max(1, int(math.sqrt(n)))
    pls = [_pl("washer", k + 1, 12 + 24 * (k % cols), 12 + 24 * (k // cols), 0.0) for k in range(n)]
    w, h = 24 * cols, 24 * math.ceil(n / cols)
    return {"format": "polyplace.layout", "version": 1, "units": "mm",
            "options": {"spacing": 0.0, "margin": 0.0, "part_in_part": True},
            "sheets": [{"index": 1, "source": f"{w:g}x{h:g}", "bounds": [0, 0, w, h], "placements": pls}],
            "unplaced": [], "stats": {}}


def with_defects(data: dict) -> dict:
    """Three defects: a part moved 1e-3 of its size into a neighbour, one pushed over the
    bottom edge, one whose matrix disagrees with its x."""
    d = json.loads(json.dumps(data))
    pls = d["sheets"][0]["placements"]
    mid = 2 * (3 * (len(pls) // 12)) if pls[0]["part"] != "washer" else len(pls) // 2
    pls[mid]["matrix"][0][2] += 1e-3 * S  # overlap (and a matrix problem)
    pls[0]["y"] -= 1e-3 * S
    pls[0]["matrix"][1][2] -= 1e-3 * S  # outside
    return d


def bench_layouts(sizes=SIZES, washers=(1_000, 10_000)) -> list[dict]:
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        base = Path(tmp)
        (base / "parts").mkdir()
        _dxf(base / "parts" / "square.dxf", [(0, 0), (S, 0), (S, S), (0, S)])
        _dxf(base / "parts" / "triangle.dxf", [(0, 0), (S, 0), (S, S)])
        doc = ezdxf.new("R2000")
        doc.header["$INSUNITS"] = 4
        doc.modelspace().add_circle((0, 0), 12)
        doc.modelspace().add_circle((0, 0), 6)
        doc.saveas(base / "parts" / "washer.dxf")
        for family, n in [("polygons", n) for n in sizes] + [("washers", n) for n in washers]:
            data = tight_layout(n) if family == "polygons" else washer_layout(n)
            path = base / f"layout-{n}.json"
            path.write_text(json.dumps(data))
            bad = base / f"layout-{n}-bad.json"
            bad.write_text(json.dumps(with_defects(data)))
            reps = 3 if n <= 1_000 else 2
            times, cpu = [], []
            for _ in range(reps):
                t, c = time.perf_counter(), time.process_time()
                rep = check_layout(path)
                times.append(time.perf_counter() - t)
                cpu.append(time.process_time() - c)
            t = time.perf_counter()
            brep = check_layout(bad)
            tb = time.perf_counter() - t
            rows.append({"family": family, "parts": rep.parts, "pairs": rep.pairs_tested,
                         "seconds": min(times), "cpu_seconds": min(cpu), "problems": len(rep.problems), "defect_seconds": tb,
                         "defects_found": dict((k, v) for k, v in brep.counts.items() if v)})
            print(rows[-1], flush=True)
    return rows


def _judge(chunk):
    from oracles import compare_with_oracle
    from polyplace_cli.checking import overlap_depths

    pairs, kinds, tol = chunk
    depth, _a, _w = overlap_depths([p[0] for p in pairs], [p[1] for p in pairs])
    res = compare_with_oracle(pairs, depth, tol)
    out = {k: (v if isinstance(v, int) else len(v)) for k, v in res.items()}
    by_kind = {}
    for kind in sorted(set(kinds)):
        idx = [i for i, k in enumerate(kinds) if k == kind]
        r = compare_with_oracle([pairs[i] for i in idx], depth[idx], tol)
        by_kind[kind] = {k: (v if isinstance(v, int) else len(v)) for k, v in r.items()}
    out["by_kind"] = by_kind
    return out


def bench_pairs(n: int, seed: int = 6, workers: int = 2) -> dict:
    from oracles import make_pairs
    from polyplace_cli.checking import overlap_depths

    tol = Tolerance.for_bounds((0.0, 0.0, 100.0, 100.0)).position
    t = time.perf_counter()
    pairs, kinds = make_pairs(n, seed, tol)
    t_gen = time.perf_counter() - t
    t = time.perf_counter()
    overlap_depths([p[0] for p in pairs], [p[1] for p in pairs])
    t_checker = time.perf_counter() - t
    t = time.perf_counter()
    chunks = [(pairs[i::workers], kinds[i::workers], tol) for i in range(workers)]
    with mp.get_context("fork").Pool(workers) as pool:
        parts = pool.map(_judge, chunks)
    t_oracle = time.perf_counter() - t
    total = {k: sum(p[k] for p in parts) for k in parts[0] if k != "by_kind"}
    total["by_kind"] = {kind: {k: sum(p["by_kind"][kind][k] for p in parts) for k in parts[0]["by_kind"][kind]}
                        for kind in parts[0]["by_kind"]}
    total.update(generate_seconds=t_gen, checker_seconds=t_checker, oracle_seconds=t_oracle, seed=seed, tol=tol)
    print(total, flush=True)
    return total


def section(rows, pairs) -> str:
    lines = ["## Checking", "",
             f"`python benchmarks/bench_check.py` on {platform.machine()} with {os.cpu_count()} cores, "
             f"Python {platform.python_version()} ({time.strftime('%Y-%m-%d %H:%M', time.gmtime())} UTC, "
             f"load average {os.getloadavg()[0]:.1f} at the end: other work shared the machine, so CPU "
             "seconds of this process are given too).", "",
             "`check_layout` from layout.json on disk (read, rebuild every placement from its DXF file and "
             "matrix, every check), tight layouts where every part touches its neighbours; best of 2-3 runs. "
             "Polygons: squares and triangles (4 and 3 vertices), turned and mirrored; washers: two DXF "
             "circles each, read as conservative polygons of about 100 vertices in all (61 outside, 42 in the hole). "
             "The same layout with three injected defects (a part moved 1e-3 of its size into a neighbour by its "
             "matrix only, a part pushed 1e-3 of its size over the sheet edge); found: problems by kind:", "",
             "| parts | count | pairs touching, examined | seconds | CPU seconds | problems (clean) | "
             "seconds (defects) | found |",
             "|---|---:|---:|---:|---:|---:|---:|---|"]
    for r in rows:
        found = ", ".join(f"{v} {k}" for k, v in r["defects_found"].items())
        lines.append(f"| {r['family']} | {r['parts']:,} | {r['pairs']:,} | {r['seconds']:.3f} | "
                     f"{r['cpu_seconds']:.3f} | {r['problems']} | "
                     f"{r['defect_seconds']:.3f} | {found} |")
    if pairs:
        p = pairs
        lines += ["",
                  f"The checker's overlap predicate (depth = 2·area/perimeter of the deepest piece of the "
                  f"intersection, > tol) against the exact rational oracle (`tests/oracles.py`) on "
                  f"{p['pairs']:,} random pairs (seed {p['seed']}, tol {p['tol']:.3g} on a 100 x 100 sheet; "
                  "stars, polyominoes with holes, vertex on edge or vertex, mirrored touching, nested in holes, "
                  "contained, and touching pairs moved ±¼ tol, ±4 tol or 1e-3 of their size):", "",
                  "| pairs | exact overlaps | caught | missed | false alarms | tolerance cases | "
                  "checker s | oracle s (2 processes) |",
                  "|---:|---:|---:|---:|---:|---:|---:|---:|",
                  f"| {p['pairs']:,} | {p['overlapping']:,} | {p['caught']:,} | {p['missed']} | "
                  f"{p['false_alarms']} | {p['tolerance_cases']} | {p['checker_seconds']:.2f} | "
                  f"{p['oracle_seconds']:.1f} |", "",
                  "| kind | pairs | exact overlaps | caught | missed | false alarms | tolerance cases |",
                  "|---|---:|---:|---:|---:|---:|---:|",
                  *[f"| {k} | {v['pairs']:,} | {v['overlapping']:,} | {v['caught']:,} | {v['missed']} | "
                    f"{v['false_alarms']} | {v['tolerance_cases']} |" for k, v in p["by_kind"].items()],
                  "",
                  "Tolerance cases are exact overlaps at most 2·tol deep that the checker calls touching, as "
                  "ALGORITHM.md §7 asks. The test suite runs the same 20,000 pairs "
                  "(`tests/test_check_pairs.py`, in one process)."]
    return "\n".join(lines) + "\n"


def write_section(text: str, path: Path = ROOT / "BENCHMARKS.md") -> None:
    """Replace (or append) the ``## Checking`` section, leaving every other section alone."""
    old = path.read_text() if path.exists() else "# Benchmarks\n"
    lines = old.splitlines(keepends=True)
    start = next((i for i, l in enumerate(lines) if l.rstrip() == "## Checking"), None)
    if start is None:
        new = old.rstrip("\n") + "\n\n" + text
    else:
        end = next((i for i in range(start + 1, len(lines)) if lines[i].startswith("## ")), len(lines))
        new = "".join(lines[:start]) + text + ("\n" + "".join(lines[end:]) if end < len(lines) else "")
    path.write_text(new)


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--pairs", type=int, default=20_000)
    ap.add_argument("--sizes", type=int, nargs="*", default=list(SIZES))
    ap.add_argument("--washers", type=int, nargs="*", default=[1_000, 10_000])
    ap.add_argument("--no-write", action="store_true")
    a = ap.parse_args(argv)
    rows = bench_layouts(a.sizes, a.washers)
    pairs = bench_pairs(a.pairs) if a.pairs else None
    text = section(rows, pairs)
    print(text)
    if not a.no_write:
        write_section(text)


if __name__ == "__main__":
    main()
