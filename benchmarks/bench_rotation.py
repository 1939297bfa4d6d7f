"""Benchmark of the rotation solver: the full free space in (x, y, θ) and bottom-left under rotation.

    python benchmarks/bench_rotation.py            # the table, a profile, results/rotation.md
    python benchmarks/bench_rotation.py --quick    # smaller cases only

The reference case (issue 4): a 10-vertex non-convex part in a sheet with 5
defects and 10 placed parts. Around it, the part's vertex count m and the
number of placed parts vary, to see the time against m and n (n = obstacle
edges). Everything is seeded; the counts are deterministic.
"""

from __future__ import annotations

import argparse
import cProfile
import io
import math
import os
import platform
import pstats
import sys
import time
from pathlib import Path

import numpy as np
import shapely

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from polyplace_cli.geometry import Shape, Tolerance  # noqa: E402
from polyplace_cli.solver.rotation import bottom_left_rotating, rotational_free_space  # noqa: E402
from polyplace_cli.solver.types import ObstacleSet  # noqa: E402

RNG_SEED = 0
SHEET = (0.0, 0.0, 100.0, 60.0)


def star(n_points: int, r_in: float, r_out: float, phase: float = 0.0, cx: float = 0.0, cy: float = 0.0) -> Shape:
    pts = []
    for i in range(2 * n_points):
        r = r_out if i % 2 == 0 else r_in
        a = phase + math.pi * i / n_points
        pts.append((cx + r * math.cos(a), cy + r * math.sin(a)))
    return Shape(np.array(pts))


def moving_part(m: int) -> Shape:
    """A non-convex part with m vertices (a star for even m, a notched polygon otherwise)."""
    if m % 2 == 0 and m >= 6:
        return star(m // 2, 4.0, 9.0, 0.1)
    angles = np.linspace(0, 2 * math.pi, m, endpoint=False) + 0.1
    radii = np.where(np.arange(m) % 3 == 1, 4.5, 8.0)
    return Shape(np.column_stack([radii * np.cos(angles), radii * np.sin(angles)]))


def scene(n_placed: int, n_defects: int = 5, seed: int = RNG_SEED, sheet=SHEET) -> ObstacleSet:
    rng = np.random.default_rng(seed)
    x0, y0, x1, y1 = sheet
    taken: list = []
    holes = []
    for _ in range(n_defects):
        for _try in range(200):
            cx, cy = rng.uniform(x0 + 8, x1 - 8), rng.uniform(y0 + 8, y1 - 8)
            r = rng.uniform(1.5, 3.0)
            poly = shapely.Polygon([(cx - r, cy - r), (cx + r, cy - r), (cx + r, cy + r), (cx - r, cy + r)])
            if all(poly.distance(t) > 2.0 for t in taken):
                taken.append(poly)
                holes.append(np.asarray(poly.exterior.coords)[:-1][::-1])
                break
    placed = []
    for _ in range(n_placed):
        for _try in range(400):
            cx, cy = rng.uniform(x0 + 9, x1 - 9), rng.uniform(y0 + 9, y1 - 9)
            k = int(rng.integers(3, 5))
            shape = star(k, rng.uniform(2.5, 4.0), rng.uniform(6.0, 8.0), rng.uniform(0, math.pi), cx, cy)
            poly = shape.to_shapely()
            if all(poly.distance(t) > 1.0 for t in taken):
                taken.append(poly)
                placed.append(shape)
                break
    sheet = Shape(np.array([(x0, y0), (x1, y0), (x1, y1), (x0, y1)]), tuple(holes))
    return ObstacleSet(sheet, tuple(placed))


def obstacle_edges(obs: ObstacleSet) -> int:
    return sum(len(r) for r in obs.rings)


def run_case(m: int, n_placed: int, n_defects: int = 5, sheet=SHEET) -> dict:
    part = moving_part(m)
    obs = scene(n_placed, n_defects, sheet=sheet)
    tol = Tolerance.for_bounds(sheet)
    t0 = time.perf_counter()
    rfs = rotational_free_space(part, obs, tol)
    t1 = time.perf_counter()
    bl = bottom_left_rotating(part, obs, tol)
    t2 = time.perf_counter()
    s = rfs.stats
    return {
        "m": part.vertex_count, "placed": len(obs.placed), "n": obstacle_edges(obs),
        "contacts": s["contacts"], "swept": s["contacts_swept"], "pairs": s["pairs"],
        "slabs": s["slabs"], "quartics": s["quartics"], "faces": s["faces"],
        "feasible": s["feasible_faces"], "triple": s["vertices"], "pieces_tested": s["feasibility_tests"],
        "t_sweep": s["seconds_sweep"], "t_adj": s["seconds_adjacency"], "t_feas": s["seconds_feasibility"],
        "t_total": t1 - t0, "t_bl": t2 - t1,
        "bl": None if bl is None else (math.degrees(bl.angle), bl.x, bl.y),
    }


COLUMNS = [("m", "m"), ("placed", "placed"), ("n", "n"), ("contacts", "contacts"), ("swept", "swept"),
           ("pairs", "pairs"), ("slabs", "slabs"), ("quartics", "quartics"), ("faces", "faces"),
           ("feasible", "feasible faces"), ("triple", "triple contacts"), ("pieces_tested", "feasibility tests"),
           ("t_total", "full s"), ("t_sweep", "sweep s"), ("t_bl", "bottom-left s")]


def table(rows: list[dict]) -> str:
    head = "| " + " | ".join(h for _, h in COLUMNS) + " |"
    sep = "|" + "|".join("---:" for _ in COLUMNS) + "|"
    out = [head, sep]
    for r in rows:
        cells = []
        for k, _ in COLUMNS:
            v = r[k]
            cells.append(f"{v:.2f}" if isinstance(v, float) else str(v))
        out.append("| " + " | ".join(cells) + " |")
    return "\n".join(out)


def profile_case(m: int, n_placed: int, top: int = 24) -> str:
    part = moving_part(m)
    obs = scene(n_placed)
    tol = Tolerance.for_bounds(SHEET)
    pr = cProfile.Profile()
    pr.enable()
    rotational_free_space(part, obs, tol)
    pr.disable()
    buf = io.StringIO()
    st = pstats.Stats(pr, stream=buf)
    st.sort_stats("cumulative").print_stats(r"polyplace_cli|linalg", top)
    lines = [ln for ln in buf.getvalue().splitlines() if ln.strip()]
    start = next(i for i, ln in enumerate(lines) if ln.lstrip().startswith("ncalls"))
    return "\n".join(ln.replace(str(ROOT) + "/", "") for ln in lines[start:])


def write_result(path, text: str) -> None:
    """Write a results file whole or not at all (through a temporary file)."""
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_suffix(".md.tmp")
    tmp.write_text(text)
    os.replace(tmp, out)
    print(f"\nwrote {out}")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="small cases only (a minute)")
    ap.add_argument("--out", default=str(ROOT / "benchmarks" / "results" / "rotation.md"))
    args = ap.parse_args(argv)
    os.environ.setdefault("POLYPLACE_STRICT", "0")
    # the solver's kernels loaded (numba's import, its cache) before anything is timed: a query
    # starts them itself only once it has spent as long without them (solver/compiled.py)
    from polyplace_cli.solver import compiled

    compiled.warm()
    if args.quick:
        cases = [(6, 0), (6, 2), (10, 2)]
        reference = (10, 2)
    else:
        cases = [(6, 0), (6, 2), (6, 5), (6, 10), (10, 0), (10, 2), (10, 5), (10, 10)]
        reference = (10, 10)
    # the profile runs the reference case again under cProfile (about 1.5 times as long)
    profiled = reference
    rows = []
    for m, k in cases:
        r = run_case(m, k)
        rows.append(r)
        print(f"m={r['m']:3d} placed={r['placed']:2d} n={r['n']:4d}: {r['faces']:6d} faces, "
              f"{r['triple']:5d} triple contacts, full {r['t_total']:7.2f} s, bottom-left {r['t_bl']:6.2f} s",
              flush=True)
    tab = table(rows)
    print()
    print(tab)
    prof = profile_case(*profiled)
    print()
    print(prof)
    load = " / ".join(f"{v:.1f}" for v in os.getloadavg())
    ref = next(r for r in rows if (r["m"], r["placed"]) == (moving_part(reference[0]).vertex_count, reference[1]))
    text = f"""# Rotation solver benchmark

`python benchmarks/bench_rotation.py{' --quick' if args.quick else ''}` on {platform.machine()} ({os.cpu_count()} cores, load average
{load} while it ran: the machine was shared), Python {platform.python_version()}, numpy {np.__version__},
shapely {shapely.__version__}; seed {RNG_SEED}; strict checks off.

Sheet {SHEET[2]:g} x {SHEET[3]:g} with 5 square defects; placed parts are stars of 6 or 8 vertices
(radius 6-8); the moving part is a non-convex star (radius 9) with m vertices; n counts every
obstacle edge (sheet, defects, placed parts). "swept" are the contacts whose direction-test arc is
not empty; "pairs" the edge pairs within reach summed over contacts (locality, §6); "slabs" the
leaf slabs of all θ-sweeps (consecutive slabs with nothing free counted as one); "quartics" the trig2
root problems solved; "feasibility tests" one
per connected piece plus one per face at the tolerance's scale.

{tab}

Reference case (m = {ref['m']}, {ref['placed']} placed parts, n = {ref['n']}): {ref['faces']} faces
({ref['feasible']} feasible), {ref['triple']} free triple contacts, {ref['t_total']:.1f} s for the whole
free space, {ref['t_bl']:.1f} s for `bottom_left_rotating` (which sweeps contacts in order of a lower
bound of the objective and stops early), result (angle°, x, y) = {ref['bl']}.

## Where the time goes (cProfile, m = {moving_part(profiled[0]).vertex_count}, {profiled[1]} placed parts, cumulative)

```
{prof}
```
"""
    write_result(args.out, text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
