"""How the rotation solver's time grows with n (at constant density) and with m.

    python benchmarks/bench_rotation_growth.py          # both series, results/rotation_growth.md
    python benchmarks/bench_rotation_growth.py --quick  # the smaller cases only

The paper bounds the whole (x, y, θ) free space by O((m²n² + T) log mn), T
the free triple contacts. With locality (§6) a contact only meets the edge
pairs within the part's reach, so for a part of bounded size in a scene of
constant density the pairs, the faces and the time should all grow about
like n. The n series keeps the reference case's density (10 placed stars and
5 defects per 100 x 60) and widens the sheet; the m series is the reference
scene (10 placed parts on 100 x 60) with parts of more vertices. Each series
gets its least-squares exponents of time against n (or m) and against the
work the paper counts, pairs within reach + T.
"""

from __future__ import annotations

import argparse
import os
import platform
import sys
from pathlib import Path

import numpy as np
import shapely

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "benchmarks"))

from bench_rotation import RNG_SEED, SHEET, run_case, write_result  # noqa: E402

DENSITY = 10 / (100.0 * 60.0)  # placed parts per unit area, as in the reference case


def exponent(x, y) -> float:
    """Least-squares slope of log y against log x."""
    return float(np.polyfit(np.log(np.asarray(x, float)), np.log(np.asarray(y, float)), 1)[0])


COLUMNS = [("sheet", "sheet"), ("m", "m"), ("placed", "placed"), ("n", "n"), ("contacts", "contacts"),
           ("pairs", "pairs"), ("slabs", "slabs"), ("faces", "faces"), ("triple", "triple contacts"),
           ("t_total", "full s"), ("us_per_work", "µs per (pair + T)"), ("t_bl", "bottom-left s")]


def table(rows) -> str:
    out = ["| " + " | ".join(h for _, h in COLUMNS) + " |", "|" + "|".join("---:" for _ in COLUMNS) + "|"]
    for r in rows:
        out.append("| " + " | ".join(f"{r[k]:.2f}" if isinstance(r[k], float) else str(r[k]) for k, _ in COLUMNS)
                   + " |")
    return "\n".join(out)


def case(m: int, placed: int, width: float) -> dict:
    sheet = (0.0, 0.0, width, SHEET[3])
    r = run_case(m, placed, n_defects=max(1, round(placed / 2)), sheet=sheet)
    r["sheet"] = f"{width:g} x {SHEET[3]:g}"
    r["us_per_work"] = 1e6 * r["t_total"] / (r["pairs"] + r["triple"])
    print(f"sheet {r['sheet']:>10} m={r['m']:3d} placed={r['placed']:3d} n={r['n']:4d}: pairs {r['pairs']:7d}, "
          f"{r['faces']:6d} faces, {r['triple']:5d} triple, full {r['t_total']:7.2f} s, "
          f"bottom-left {r['t_bl']:6.2f} s", flush=True)
    return r


def fits(rows, var: str) -> str:
    x = [r[var] for r in rows]
    work = [r["pairs"] + r["triple"] for r in rows]
    return (f"time ∝ {var}^{exponent(x, [r['t_total'] for r in rows]):.2f}, "
            f"pairs ∝ {var}^{exponent(x, [r['pairs'] for r in rows]):.2f}, "
            f"faces ∝ {var}^{exponent(x, [r['faces'] for r in rows]):.2f}, "
            f"time ∝ (pairs + T)^{exponent(work, [r['t_total'] for r in rows]):.2f}, "
            f"bottom-left ∝ {var}^{exponent(x, [r['t_bl'] for r in rows]):.2f}")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="the smaller cases only")
    ap.add_argument("--out", default=str(ROOT / "benchmarks" / "results" / "rotation_growth.md"))
    args = ap.parse_args(argv)
    os.environ.setdefault("POLYPLACE_STRICT", "0")
    # the solver's kernels loaded (numba's import, its cache) before anything is timed: a query
    # starts them itself only once it has spent as long without them (solver/compiled.py)
    from polyplace_cli.solver import compiled

    compiled.warm()
    placed = [5, 10, 20] if args.quick else [5, 10, 20, 40]
    ms = [6, 10, 16] if args.quick else [6, 10, 16, 24]
    n_rows = [case(10, k, k / DENSITY / SHEET[3]) for k in placed]
    m_rows = [case(m, 10, SHEET[2]) for m in ms]
    fit_n, fit_m = fits(n_rows, "n"), fits(m_rows, "m")
    print(fit_n)
    print(fit_m)
    load = " / ".join(f"{v:.1f}" for v in os.getloadavg())
    text = f"""# Rotation solver: growth with n and m

`python benchmarks/bench_rotation_growth.py{' --quick' if args.quick else ''}` on {platform.machine()} ({os.cpu_count()} cores, load average
{load} at the end), Python {platform.python_version()}, numpy {np.__version__}, shapely {shapely.__version__};
seed {RNG_SEED}; strict checks off. Scenes as in `bench_rotation.py`: stars of 6 or 8 vertices placed
at random, square defects, a non-convex moving part of radius 9 with m vertices; n counts every
obstacle edge. "pairs" are the edge pairs within reach summed over contacts (locality, §6), T the
free triple contacts; "full s" the whole free space in (x, y, θ).

## n at constant density (m = 10; 10 placed parts and 5 defects per 100 x 60)

{table(n_rows)}

Least squares over the rows: {fit_n}.

## m (10 placed parts and 5 defects on 100 x 60)

{table(m_rows)}

Least squares over the rows: {fit_m}.
"""
    write_result(args.out, text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
