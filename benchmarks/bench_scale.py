"""How time and memory grow: many parts, many defect holes, many vertices.

    python benchmarks/bench_scale.py [--parts 100,300,1000,3000,10000] [--cap 600] [--no-write]

Each run is ``polyplace nest ... --evaluations 0`` (the constructive pass) in
a subprocess, its peak memory the child's own ru_maxrss (os.wait4); a run
past ``--cap`` seconds is killed and reported as not finished, and larger
sizes of the same series are then skipped (they would not finish either).

- parts: 100 part types (random star-shaped polygons of 4-9 vertices, 10-30
  mm across, coordinates to 1e-3 mm) × k copies, on 150 × 150 mm sheets, as
  many as they need;
- holes: a 400 × 400 sheet with h square defect holes (h = 25 … 200) in a
  grid, 30 copies of a 10 mm part;
- vertices: a part of v vertices (v = 250 … 2000, a finely flattened wavy
  closed spline) × 2 on a 400 × 400 sheet (the second copy meets the first).

For each series, each step's time ratio against the n log n ratio of the
same step. Figures go to the ``## Scale`` section of BENCHMARKS.md.
"""

from __future__ import annotations

import argparse
import json
import math
import platform
import random
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(ROOT / "tests"))
sys.path.insert(0, str(HERE))

import corpus  # noqa: E402
from bench_robustness import replace_section  # noqa: E402


#: address-space limit of each run (the machine is shared: 24 GB, others' jobs beside)
MEM_MB = 6144


def _doc():
    import ezdxf

    doc = ezdxf.new("R2000", setup=False)
    doc.header["$INSUNITS"] = 4
    return doc


def part_types(folder: Path, n: int = 100, seed: int = 1) -> list[Path]:
    folder.mkdir(parents=True, exist_ok=True)
    rng = random.Random(seed)
    out = []
    for k in range(n):
        doc = _doc()
        doc.modelspace().add_lwpolyline(corpus.random_polygon(rng, rng.randrange(4, 10), rng.uniform(5, 15)),
                                        close=True)
        p = folder / f"t{k:03d}.dxf"
        doc.saveas(p)
        out.append(p)
    return out


def holed_sheet(path: Path, holes: int) -> Path:
    doc = _doc()
    msp = doc.modelspace()
    msp.add_lwpolyline([(0, 0), (400, 0), (400, 400), (0, 400)], close=True)
    side = math.ceil(math.sqrt(holes))
    pitch = 400 / side
    for k in range(holes):
        i, j = divmod(k, side)
        x, y = (i + 0.5) * pitch, (j + 0.5) * pitch
        s = min(4.0, pitch / 6)
        msp.add_lwpolyline([(x - s, y - s), (x + s, y - s), (x + s, y + s), (x - s, y + s)], close=True)
    doc.saveas(path)
    return path


def wavy_part(path: Path, vertices: int) -> Path:
    """A closed wavy outline of ``vertices`` vertices, 60 mm across (as a spline flattened finely)."""
    doc = _doc()
    pts = []
    for i in range(vertices):
        a = 2 * math.pi * i / vertices
        r = 30 + 3 * math.sin(7 * a) + 1.5 * math.sin(19 * a)
        pts.append((round(r * math.cos(a), 6), round(r * math.sin(a), 6)))
    doc.modelspace().add_lwpolyline(pts, close=True)
    doc.saveas(path)
    return path


def run_nest(args: list[str], cap: float, out: Path) -> dict:
    t0 = time.monotonic()
    run = corpus.run_cli(["nest", *args, "--evaluations", "0", "--out", str(out), "--json"], cap, mem_mb=MEM_MB,
                         env={"POLYPLACE_STRICT": "0"})
    rec = {"seconds": round(run.seconds, 2), "maxrss_mb": round(run.maxrss_mb, 1), "finished": not run.timed_out,
           "exit": run.returncode}
    if run.returncode in (0, 1):
        s = json.loads(run.stdout)
        rec.update(placed=s["placed"], parts=s["parts"], sheets=s["sheets"], nest_seconds=round(s["seconds"], 2),
                   utilization=round(s["utilization"], 4))
    elif not run.timed_out:
        rec["error"] = run.stderr.strip()[-300:]
        if "MemoryError" in run.stderr:
            rec["finished"] = False
            rec["error"] = f"out of memory (RLIMIT_AS {MEM_MB} MB)"
    print(f"  {args[0]} ... : {rec}  ({time.monotonic() - t0:.0f} s)", flush=True)
    return rec


def series_parts(tmp: Path, sizes: list[int], cap: float) -> list[dict]:
    types = part_types(tmp / "types")
    rows = []
    for n in sizes:
        copies = max(1, n // len(types))
        args = ["150x150", *[f"{p}:{copies}" for p in types]]
        print(f"parts: {n} ({len(types)} types x {copies})", flush=True)
        rec = {"n": copies * len(types), **run_nest(args, cap, tmp / f"o-parts-{n}")}
        rows.append(rec)
        if not rec["finished"]:
            break
    return rows


def series_holes(tmp: Path, sizes: list[int], cap: float) -> list[dict]:
    part = tmp / "p20.dxf"
    doc = _doc()
    doc.modelspace().add_lwpolyline([(0, 0), (10, 0), (10, 6), (5, 10), (0, 6)], close=True)
    doc.saveas(part)
    rows = []
    for h in sizes:
        sheet = holed_sheet(tmp / f"sheet-{h}.dxf", h)
        print(f"holes: {h}", flush=True)
        rec = {"n": h, **run_nest([str(sheet), f"{part}:30"], cap, tmp / f"o-holes-{h}")}
        rows.append(rec)
        if not rec["finished"]:
            break
    return rows


#: copies of the many-vertex part: the second one meets the first (part against part, v x v edges)
VERTEX_COPIES = 2


def series_vertices(tmp: Path, sizes: list[int], cap: float) -> list[dict]:
    rows = []
    for v in sizes:
        part = wavy_part(tmp / f"wavy-{v}.dxf", v)
        print(f"vertices: {v}", flush=True)
        rec = {"n": v, **run_nest(["400x400", f"{part}:{VERTEX_COPIES}"], cap, tmp / f"o-verts-{v}")}
        rows.append(rec)
        if not rec["finished"]:
            break
    return rows


def _nlogn(n: float) -> float:
    return n * math.log2(max(n, 2))


def table(rows: list[dict], label: str) -> list[str]:
    out = [f"| {label} | finished | placed | sheets | seconds | peak MB | time ratio | n log n ratio | MB per part |",
           "|---:|---|---:|---:|---:|---:|---:|---:|---:|"]
    prev = None
    for r in rows:
        ratio = nl = "–"
        if prev is not None and prev["finished"] and r["finished"]:
            ratio = f"{r['seconds'] / prev['seconds']:.2f}"
            nl = f"{_nlogn(r['n']) / _nlogn(prev['n']):.2f}"
        per = f"{r['maxrss_mb'] / r['parts']:.2f}" if r.get("parts") else "–"
        done = "yes" if r["finished"] else r.get("error") or f"no (killed at {r['seconds']:.0f} s)"
        out.append(f"| {r['n']:,} | {done} | {r.get('placed', '–')} | "
                   f"{r.get('sheets', '–')} | {r['seconds']:.1f} | {r['maxrss_mb']:.0f} | {ratio} | {nl} | {per} |")
        prev = r
    return out


def markdown(res: dict, args) -> str:
    lines = [f"`python benchmarks/bench_scale.py --parts {args.parts} --cap {args.cap:g}` on {platform.machine()} "
             f"with 2 cores, Python {platform.python_version()} ({time.strftime('%Y-%m-%d')}); `nest "
             "--evaluations 0` (the constructive pass) in a subprocess, peak memory its own ru_maxrss; the machine "
             "was shared with other engineers' test runs (load 3-7), so seconds are upper bounds. A step's time "
             "ratio is worse than n log n when it exceeds the n log n ratio beside it.", ""]
    lines += ["### Many parts", "",
              "100 part types (random star-shaped polygons, 4-9 vertices, 10-30 mm, coordinates to 1e-3 mm) × k "
              "copies on 150 × 150 mm sheets, as many as needed:", ""]
    lines += table(res["parts"], "parts")
    lines += ["", "### Defect holes", "", "A 400 × 400 sheet with h square defects (up to 8 mm) in a grid, 30 "
              "copies of a 10 mm pentagon:", ""]
    lines += table(res["holes"], "holes")
    lines += ["", "### Vertices", "", f"A wavy closed outline of v vertices (60 mm across) × {VERTEX_COPIES} on a 400 × 400 sheet:", ""]
    lines += table(res["vertices"], "vertices")
    for note in res.get("notes", []):
        lines += ["", note]
    return "\n".join(lines) + "\n"


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--parts", default="100,300,1000,3000,10000")
    ap.add_argument("--holes", default="25,50,100,200")
    ap.add_argument("--vertices", default="250,500,1000,2000")
    ap.add_argument("--cap", type=float, default=600.0, help="seconds before a run is killed")
    ap.add_argument("--only", choices=("parts", "holes", "vertices"))
    ap.add_argument("--no-write", action="store_true")
    args = ap.parse_args()
    res = {"parts": [], "holes": [], "vertices": []}
    with tempfile.TemporaryDirectory(prefix="pp-scale-") as tmp:
        tmp = Path(tmp)
        if args.only in (None, "holes"):
            res["holes"] = series_holes(tmp, [int(x) for x in args.holes.split(",")], args.cap)
        if args.only in (None, "vertices"):
            res["vertices"] = series_vertices(tmp, [int(x) for x in args.vertices.split(",")], args.cap)
        if args.only in (None, "parts"):
            res["parts"] = series_parts(tmp, [int(x) for x in args.parts.split(",")], args.cap)
    store = Path(tempfile.gettempdir()) / "polyplace-scale-results.json"
    if args.only is not None and store.exists():  # one series again: keep the others from the last run
        old = json.loads(store.read_text())
        rows = {r["n"]: r for r in old.get(args.only, [])} | {r["n"]: r for r in res[args.only]}
        res = {**old, args.only: [rows[n] for n in sorted(rows)]}
    store.write_text(json.dumps(res, indent=1))
    print(json.dumps(res, indent=1))
    if not args.no_write and all(res.get(k) for k in ("parts", "holes", "vertices")):
        replace_section(ROOT / "BENCHMARKS.md", "## Scale", markdown(res, args))


if __name__ == "__main__":
    main()
