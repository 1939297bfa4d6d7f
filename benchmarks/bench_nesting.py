#!/usr/bin/env python3
"""Nesting benchmark: polyplace against its peers on the shared instances, same machine, same run.

For every instance in ../shared/data/instances/ (the strip ones and bins/):

- the constructive pass of polyplace (decreasing area, no search) against the
  constructive pass of ``anchors/nfp_blf.py --mode cached`` (Clipper no-fit
  polygons, cached per pair), density and time side by side;
- with ``--time-limit T`` (any number of T): polyplace's search for T seconds
  against sparrow through ``anchors/run_spyrrow.py --time T --workers 2``;
- every layout of polyplace written with ``io.write_layout`` and passed
  through ``check_layout``.

Peers run in their own virtual environment (``POLYPLACE_PEER_PYTHON``, default
``../peer-venv/bin/python`` next to the checkout) through subprocess: no code of
theirs is imported here. A peer that is not installed is reported as such.

    python benchmarks/bench_nesting.py                       # constructive (best of --repeat 3), all instances
    python benchmarks/bench_nesting.py --time-limit 30 60 --write
    python benchmarks/bench_nesting.py --profile shirts      # where the time goes
    python benchmarks/bench_nesting.py baldacci1 baldacci2 --rotations 8 --time-limit 30

``--rotations R`` (as ``nest --rotations``) puts every part at those
rotations instead of the instance's own: the bins/ items give no
``allowed_orientations``, which the format reads as any angle.

``--write`` replaces the ``## Nesting`` section of BENCHMARKS.md.
"""

from __future__ import annotations

import argparse
import cProfile
import io as _io
import json
import os
import pstats
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SHARED = Path(os.environ.get("POLYPLACE_SHARED", ROOT.parent / "shared"))
INSTANCES = SHARED / "data" / "instances"
ANCHORS = SHARED / "anchors"
PEER_PYTHON = Path(os.environ.get("POLYPLACE_PEER_PYTHON", ROOT.parent / "peer-venv" / "bin" / "python"))

sys.path.insert(0, str(ROOT))

from polyplace_cli import io  # noqa: E402
from polyplace_cli.model import NestOptions, SheetKind  # noqa: E402
from polyplace_cli.nesting import nest  # noqa: E402


def instance_files(names: list[str] | None) -> list[Path]:
    files = sorted(INSTANCES.glob("*.json")) + sorted((INSTANCES / "bins").glob("*.json"))
    if names:
        files = [f for f in files if f.stem in names]
    return files


#: the rotations every part is given instead of the instance's (--rotations), or None
ROTATIONS = None


def load(path: Path):
    parts = io.read_parts(path)
    if ROTATIONS is not None:
        import dataclasses

        parts = [dataclasses.replace(p, rotations=ROTATIONS) for p in parts]
    return io.read_sheets(path), parts


def density(layout) -> float:
    return layout.utilization()


def describe(layout) -> str:
    if layout.sheets and layout.sheets[0].sheet.kind is SheetKind.STRIP:
        return f"L={layout.sheets[0].length():.6g}"
    return f"{len(layout.sheets)} sheets"


def check(layout) -> str:
    """Write the layout and run the checker on it: 'ok', or the first problem."""
    try:
        from polyplace_cli.checking import check_layout
    except ImportError as err:  # pragma: no cover - the checker not installed
        return f"checker absent ({err})"
    with tempfile.TemporaryDirectory() as d:
        try:
            io.write_layout(layout, d)
        except Exception as err:  # noqa: BLE001 - reported in the table
            return f"not written ({type(err).__name__}: {err})"
        rep = check_layout(Path(d) / "layout.json")
        if rep.ok:
            return "ok"
        return "FAIL: " + "; ".join(str(p) for p in rep.problems[:2])


def run_ours(path: Path, **options):
    sheets, parts = load(path)
    t0 = time.perf_counter()
    lay = nest(sheets, parts, NestOptions(**options))
    return lay, time.perf_counter() - t0


def peer(args: list[str], timeout: float) -> tuple[str | None, str]:
    if not PEER_PYTHON.exists():
        return None, f"peer venv absent ({PEER_PYTHON})"
    try:
        r = subprocess.run([str(PEER_PYTHON), *args], capture_output=True, text=True, timeout=timeout, cwd=ANCHORS)
    except subprocess.TimeoutExpired:
        return None, "timed out"
    if r.returncode != 0:
        return None, (r.stderr.strip().splitlines() or ["failed"])[-1]
    return r.stdout, ""


def nfp_blf(path: Path, repeat: int = 1) -> dict:
    """nfp_blf's cached pass, its own figure of its wall time (imports excluded), the least of ``repeat``."""
    best = None
    for _ in range(repeat):
        out, why = peer([str(ANCHORS / "nfp_blf.py"), str(path), "--mode", "cached"], 600)
        if out is None:
            return {"error": why}
        d = json.loads(out.strip().splitlines()[-1])
        got = {"density": d["density"], "seconds": d["wall_s"], "ok": d["verify"]["ok"], "L": d["L"]}
        if best is None or got["seconds"] < best["seconds"]:
            best = got
    return best


def sparrow(path: Path, seconds: float, seed: int = 0) -> dict:
    out, why = peer([str(ANCHORS / "run_spyrrow.py"), str(path), "--time", str(int(seconds)) if float(seconds).is_integer() else str(seconds), "--seed", str(seed),
                     "--workers", "2"], seconds * 3 + 120)
    if out is None:
        return {"error": why}
    m = re.search(r"RESULT .*length=([0-9.eE+-]+).*density_recomputed=([0-9.]+)%", out)
    if not m:
        return {"error": "no RESULT line"}
    return {"L": float(m.group(1)), "density": float(m.group(2)) / 100}


def pct(x) -> str:
    return "–" if x is None else f"{100 * x:.2f} %"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("instances", nargs="*", help="instance names (default: all)")
    ap.add_argument("--time-limit", type=float, nargs="*", default=[], help="search budgets in seconds")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--repeat", type=int, default=3,
                    help="constructive passes (polyplace's and nfp_blf's) timed this many times, the least kept")
    ap.add_argument("--no-peers", action="store_true")
    ap.add_argument("--no-check", action="store_true")
    ap.add_argument("--write", action="store_true", help="replace the ## Nesting section of BENCHMARKS.md")
    ap.add_argument("--profile", metavar="NAME", help="cProfile the constructive pass and the search of one instance")
    ap.add_argument("--peer-python", type=Path, default=None, help=f"default {PEER_PYTHON}")
    ap.add_argument("--rotations", metavar="R", default=None,
                    help="every part at these rotations (as nest --rotations) instead of the instance's; "
                         "for bins/ (the peers, strip packers, keep the instance's)")
    a = ap.parse_args(argv)
    if a.rotations is not None:
        from polyplace_cli.model import Rotations

        globals()["ROTATIONS"] = Rotations.parse(a.rotations)
    if a.peer_python is not None:
        globals()["PEER_PYTHON"] = a.peer_python
    if not INSTANCES.exists():
        print(f"needs {INSTANCES}", file=sys.stderr)
        return 2
    # the solver's kernels loaded (numba's import, its cache) before anything is timed, as the
    # imports are and as nfp_blf's own figure excludes its imports: a nest starts them itself only
    # once it has spent as long without them (solver/compiled.py)
    from polyplace_cli.solver import compiled

    compiled.warm()
    if a.profile:
        return profile(a.profile, a.time_limit[0] if a.time_limit else 10.0)

    rows, search_rows = [], []
    a.load_start = os.getloadavg()[0]
    for path in instance_files(a.instances):
        name = path.stem if path.parent == INSTANCES else f"bins/{path.stem}"
        strip = path.parent == INSTANCES
        try:
            runs = [run_ours(path) for _ in range(a.repeat)]
            lay, secs = runs[0][0], min(t for _, t in runs)
        except Exception as err:  # noqa: BLE001 - an instance the readers reject is reported, not fatal
            print(f"{name:12s} not run: {type(err).__name__}: {err}", flush=True)
            rows.append((name, None, 0.0, f"not run: {err}", {"error": "–"}))
            continue
        ok = "–" if a.no_check else check(lay)
        ref = nfp_blf(path, a.repeat) if strip and not a.no_peers else {"error": "strip packer only" if not strip else "not run"}
        rows.append((name, lay, secs, ok, ref))
        ratio = f" time ratio {secs / ref['seconds']:.2f}x" if ref.get("seconds") else ""
        print(f"{name:12s} constructive {pct(density(lay))} {describe(lay)} {secs:.4f} s check={ok} | "
              f"nfp_blf {pct(ref.get('density'))} {ref.get('seconds', 0):.4f} s {ref.get('error', '')}{ratio}", flush=True)
        for T in a.time_limit:
            lay_t, secs_t = run_ours(path, time_limit=T, seed=a.seed)
            ok_t = "–" if a.no_check else check(lay_t)
            sp = sparrow(path, T, a.seed) if strip and not a.no_peers else {"error": "strip packer only" if not strip else "not run"}
            search_rows.append((name, T, lay_t, secs_t, ok_t, sp))
            print(f"{name:12s} {T:g} s: ours {pct(density(lay_t))} {describe(lay_t)} ({lay_t.evaluations} evaluations, "
                  f"{secs_t:.1f} s) check={ok_t} | sparrow {pct(sp.get('density'))} {sp.get('error', '')}", flush=True)
    a.load_end = os.getloadavg()[0]
    if a.write:
        write_section(rows, search_rows, a)
    return 0


def write_section(rows, search_rows, a) -> None:
    lines = ["## Nesting", "",
             f"Measured {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())} on this machine "
             f"({os.cpu_count()} cores; load average {a.load_start:.1f} at the start, {a.load_end:.1f} at the "
             "end: other work shared the machine), polyplace and the peers in the same run, one after the other:",
             "",
             "    python benchmarks/bench_nesting.py " + " ".join(a.instances)
             + (" --time-limit " + " ".join(f"{t:g}" for t in a.time_limit) if a.time_limit else "") + " --write",
             "",
             f"### Constructive pass (decreasing area, bottom-left, no search; time: the least of {a.repeat} runs)", "",
             "| instance | polyplace density | result | time | check | nfp_blf density | nfp_blf time | density ratio | time ratio |",
             "|---|---|---|---|---|---|---|---|---|"]
    for name, lay, secs, ok, ref in rows:
        if lay is None:
            lines.append(f"| {name} | – | {ok} | – | – | – | – | – | – |")
            continue
        d = density(lay)
        rd = ref.get("density")
        ratio = f"{d / rd:.3f}" if rd else "–"
        tr = f"{secs / ref['seconds']:.1f}×" if ref.get("seconds") else "–"
        lines.append(f"| {name} | {pct(d)} | {describe(lay)} | {secs:.3f} s | {ok} | {pct(rd) if rd else ref.get('error')} | "
                     f"{ref['seconds']:.3f} s |" if rd else
                     f"| {name} | {pct(d)} | {describe(lay)} | {secs:.3f} s | {ok} | {ref.get('error')} | – |")
        lines[-1] += f" {ratio} | {tr} |"
    if search_rows:
        lines += ["", "### Search within a time limit, against sparrow (spyrrow, 2 workers, seed "
                  f"{a.seed}, same time)", "",
                  "| instance | limit | polyplace density | result | evaluations | wall | check | sparrow density | ratio |",
                  "|---|---|---|---|---|---|---|---|---|"]
        for name, T, lay, secs, ok, sp in search_rows:
            d = density(lay)
            sd = sp.get("density")
            lines.append(f"| {name} | {T:g} s | {pct(d)} | {describe(lay)} | {lay.evaluations} | {secs:.1f} s | {ok} | "
                         f"{pct(sd) if sd else sp.get('error')} | {f'{d / sd:.3f}' if sd else '–'} |")
    text = "\n".join(lines) + "\n"
    path = ROOT / "BENCHMARKS.md"
    old = path.read_text() if path.exists() else "# Benchmarks\n"
    m = re.search(r"^## Nesting\n.*?(?=^## |\Z)", old, flags=re.S | re.M)
    extra = ""
    if m:
        notes = re.search(r"^### Notes\n.*?(?=^## |\Z)", m.group(0), flags=re.S | re.M)
        extra = "\n" + notes.group(0).rstrip() + "\n" if notes else ""
        new = old[:m.start()] + text + extra + ("\n" if old[m.end():] else "") + old[m.end():]
    else:
        new = old.rstrip() + "\n\n" + text
    path.write_text(new)


def profile(name: str, seconds: float) -> int:
    (path,) = [p for p in instance_files([name])]
    for label, opts in (("constructive pass", {}), (f"search, {seconds:g} s", {"time_limit": seconds})):
        prof = cProfile.Profile()
        prof.enable()
        lay, secs = run_ours(path, **opts)
        prof.disable()
        s = _io.StringIO()
        pstats.Stats(prof, stream=s).sort_stats("cumulative").print_stats(25)
        print(f"== {name}: {label}: {pct(density(lay))} {describe(lay)} in {secs:.2f} s, {lay.evaluations} evaluations")
        print(s.getvalue())
        s = _io.StringIO()
        pstats.Stats(prof, stream=s).sort_stats("tottime").print_stats(15)
        print(s.getvalue())
    return 0


if __name__ == "__main__":
    sys.exit(main())
