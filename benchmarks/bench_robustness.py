"""The full bad-input corpus (tests/corpus.py) through the CLI, and nests checked for overlaps.

    python benchmarks/bench_robustness.py [--cases N] [--skip-slow] [--jobs 2] [--no-write]

Part 1, bad input: every case through ``polyplace inspect --json`` and
``polyplace nest ... --evaluations 0`` in a subprocess with a timeout and an
address-space limit (RLIMIT_AS, 3 GiB); every successful nest is passed
through ``polyplace check``. Misbehaviour is a traceback, exit 3, a hang, a
crash, a message naming no file, a silent read of a file that should have
been refused or warned about, anything written on an error, or the secret
file an external entity points at showing up anywhere.

Part 2, nothing overlapping: nests of the samples and of small random
instances, with and without spacing, each layout through ``polyplace check
--json``; counts layouts, overlaps and the least gap against the spacing.

Figures go to the ``## Bad input`` section of BENCHMARKS.md, every record to
$TMPDIR/polyplace-robustness-results.json.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(ROOT / "tests"))

import corpus  # noqa: E402


def replace_section(md: Path, heading: str, body: str) -> None:
    """Put ``body`` under ``heading`` in ``md``, up to the next ``## `` heading; append the section if absent.

    Re-reads the file just before writing: other sections belong to others and may change meanwhile.
    """
    lines = md.read_text().splitlines(keepends=True) if md.exists() else []
    start = next((i for i, ln in enumerate(lines) if ln.rstrip() == heading), None)
    block = [heading + "\n", "\n", body if body.endswith("\n") else body + "\n"]
    if start is None:
        if lines and not lines[-1].endswith("\n"):
            lines[-1] += "\n"
        lines += (["\n"] if lines and lines[-1].strip() else []) + block
    else:
        end = next((j for j in range(start + 1, len(lines)) if lines[j].startswith("## ")), len(lines))
        tail = lines[end:]
        lines = lines[:start] + block + (["\n"] if tail else []) + tail
    md.write_text("".join(lines))


def run_corpus(cases, jobs: int) -> list[dict]:
    records: list[dict] = []
    with tempfile.TemporaryDirectory(prefix="pp-corpus-") as tmp:
        def one(case):
            base = Path(tmp) / f"c{id(case)}"
            base.mkdir()
            return corpus.run_case(case, base, check=True)

        with ThreadPoolExecutor(max_workers=jobs) as pool:
            for k, recs in enumerate(pool.map(one, cases)):
                for r in recs:
                    flag = "  <-- " if r["verdict"] in corpus.BAD else ""
                    print(f"[{k + 1}/{len(cases)}] {r['case']:<40} {r['command']:<8} exit {r['exit']} "
                          f"{r['verdict']:<14} {r['seconds']:7.2f} s {r['maxrss_mb']:7.0f} MB{flag} "
                          f"{r['detail'][:100] if flag else ''}", flush=True)
                records.extend(recs)
    return records


def overlap_runs(jobs: int) -> dict:
    """Nests of samples and random instances; every layout through ``polyplace check --json``."""
    results = []
    with tempfile.TemporaryDirectory(prefix="pp-overlap-") as tmp:
        def one(item):
            name, sheet, parts, opts, spacing = item
            out = Path(tmp) / name
            run = corpus.run_cli(["nest", sheet, *parts, *opts, "--out", str(out), "--json"], 600)
            rec = {"name": name, "exit": run.returncode, "spacing": spacing, "seconds": round(run.seconds, 2)}
            if run.returncode in (0, 1):
                chk = corpus.run_cli(["check", str(out / "layout.json"), "--json"], 300)
                doc = json.loads(chk.stdout) if chk.stdout.strip().startswith("{") else {}
                rec.update(check_exit=chk.returncode, counts=doc.get("counts", {}), least_gap=doc.get("least_gap"),
                           parts=doc.get("parts"))
            else:
                rec.update(error=(run.stderr.strip().splitlines() or ["?"])[-1][:200])
            print(f"overlap run {name}: {rec}", flush=True)
            return rec

        with ThreadPoolExecutor(max_workers=jobs) as pool:
            results = list(pool.map(one, corpus.nest_instances(Path(tmp))))
    return {"runs": results}


def summarize(records: list[dict], n_cases: int) -> dict:
    by = {}
    for r in records:
        by.setdefault(r["verdict"], []).append(r)
    per_case: dict[str, set] = {}
    for r in records:
        per_case.setdefault(r["case"], set()).add(r["verdict"])
    bad = sorted(c for c, v in per_case.items() if v & set(corpus.BAD))
    good = {c: v for c, v in per_case.items() if c not in bad}
    rejected = sum(1 for v in good.values() if any(x.startswith("rejected") for x in v))
    noisy = sum(1 for v in good.values() if "rejected, noisy" in v)
    warned = sum(1 for v in good.values() if "warned" in v and not any(x.startswith("rejected") for x in v))
    slowest = max(records, key=lambda r: r["seconds"])
    largest = max(records, key=lambda r: r["maxrss_mb"])
    return {"cases": n_cases, "runs": len(records), "rejected": rejected, "noisy": noisy, "warned": warned,
            "read": n_cases - rejected - warned - len(bad), "misbehaved": bad,
            "verdicts": {k: len(v) for k, v in sorted(by.items())}, "slowest": slowest, "largest": largest}


def markdown(s: dict, records: list[dict], overlap: dict | None, args) -> str:
    n_mut = len({r["case"] for r in records if r["case"].startswith("mut-")})
    lines = [f"`python benchmarks/bench_robustness.py{' --skip-slow' if args.skip_slow else ''}` on "
             f"{platform.machine()} with 2 cores, Python {platform.python_version()} ({time.strftime('%Y-%m-%d')}); "
             "each run a subprocess with RLIMIT_AS = 3 GiB and a per-case timeout (30-480 s); other engineers' jobs "
             "shared the machine, so times are upper bounds.",
             "",
             f"The corpus (`tests/corpus.py`): {s['cases']} inputs ({s['cases'] - n_mut} named cases: "
             "truncated, bit-flipped, binary and empty DXF/SVG/JSON, empty folders, `1.0E 20`, `10,5`, NaN, inf and "
             "1e999 coordinates and radii, 1e9 and 1e-9 squares, zero-area, two-point, duplicate-vertex, collinear, "
             "spiked and self-crossing outlines, holes across their outline, open chains, parts larger than every "
             "sheet, unknown and unitless units, billion laughs, a quadratic blow-up, external entities, an external "
             "DTD, a parameter entity, XInclude, external `<use>`/`<image>` (all pointing at a local secret file), "
             "200 / 5,000 / 100,000 nested groups, a `<use>` cycle and a 10^8 `<use>` fan-out, a self-inserting "
             "and 40-deep DXF blocks, 10^5 and 10^6 vertex paths, 20,000 circles in one file, radius 1e7 and 1e12 "
             f"circles; and {n_mut} seeded byte mutations of the sample files), each through "
             "`polyplace inspect --json` and `polyplace nest SHEET PARTS --evaluations 0` "
             f"({s['runs']} runs; successful nests also through `polyplace check`).",
             "",
             "| inputs | rejected cleanly (exit 2, file named) | of which with stray stderr lines | read with a warning "
             "| read cleanly | misbehaved |",
             "|---:|---:|---:|---:|---:|---:|",
             f"| {s['cases']} | {s['rejected']} | {s['noisy']} | {s['warned']} | {s['read']} | {len(s['misbehaved'])} |",
             "",
             "Stray stderr lines: other lines printed beside the one-line message.",
             "",
             "History. The first run of this corpus (2026-12-14 18:35 UTC, 130 inputs) had 48 misbehave: exit 3 "
             "on NaN, inf and 1e999 coordinates and radii, a 1e-9 part, a 1e9 sheet, 5,000 and 100,000 nested "
             "`<g>`, a CIRCLE without its centre, an entity without a layer (duplicated handles); a `<use>` fan-out "
             "killed after 90 s at 700 MB; `scale(nan)` read silently; block-depth messages naming no file; "
             "messages of two lines; ezdxf's log lines on stderr; all fixed that evening and kept as regression "
             "cases in tests/test_robustness.py. The next run left 3: the two 10^6-vertex outlines (since refused "
             "by `nest`, exit 2) and 20,000 circles on one sheet, out of 3 GiB. On 2026-12-15 (00:33 UTC) 20,000 "
             "circles nested, but `polyplace check` refused four layouts (a part through the sheet's corner, 2.5e-6 "
             "thick outside it, from three mutations of hook.dxf; a 100,000-vertex disc 1.75e-6 past the edge): "
             "the feasibility test now applies the checker's rule (solver/feasibility.py), and the suite's corpus "
             "cases are checked too. The table above is the run after those fixes.",
             "",
             f"Slowest run: `{s['slowest']['case']}` ({s['slowest']['command']}), {s['slowest']['seconds']:.1f} s; "
             f"largest memory: `{s['largest']['case']}` ({s['largest']['command']}), ru_maxrss "
             f"{s['largest']['maxrss_mb']:.0f} MB.",
             "",
             "Verdicts over all runs: " + ", ".join(f"{k} {v}" for k, v in s["verdicts"].items()) + "."]
    if s["misbehaved"]:
        lines += ["", "Misbehaved (each a bug; these need minutes and gigabytes, so they are here, not in the test "
                  "suite; nest memory is the Scale section's per-type and part-pair cost):", "",
                  "| case | command | exit | verdict | detail |", "|---|---|---:|---|---|"]
        for r in records:
            if r["verdict"] in corpus.BAD:
                d = r["detail"].replace("|", "\\|").replace("\n", " ")[:160]
                lines.append(f"| `{r['case']}` | {r['command']} | {r['exit']} | {r['verdict']} | {d} |")
    heavy = sorted(records, key=lambda r: -r["seconds"])[:5]
    lines += ["", "The five slowest runs:", "", "| case | command | exit | verdict | s | MB |", "|---|---|---:|---|---:|---:|"]
    lines += [f"| `{r['case']}` | {r['command']} | {r['exit']} | {r['verdict']} | {r['seconds']:.1f} | "
              f"{r['maxrss_mb']:.0f} |" for r in heavy]
    if overlap:
        runs = overlap["runs"]
        checked = [r for r in runs if "check_exit" in r]
        overlaps = sum(r["counts"].get("overlap", 0) for r in checked)
        problems = sum(sum(r["counts"].values()) for r in checked)
        spaced = [r for r in checked if r["spacing"] and r["least_gap"] is not None]
        worst = min((r["least_gap"] - r["spacing"] for r in spaced), default=None)
        lines += ["", "### Nothing overlapping", "",
                  f"{len(runs)} nests (the samples on their sheet and on rectangles and strips, rotations 4 / any, "
                  "mirror, spacing 0 / 1 / 2.5 / 5 mm with margins, and seeded random instances of 5-30 polygons), each "
                  "layout through `polyplace check --json`:", "",
                  "| nests | layouts checked | parts checked | overlaps | other problems | with spacing | "
                  "least (gap − spacing) |", "|---:|---:|---:|---:|---:|---:|---:|",
                  f"| {len(runs)} | {len(checked)} | {sum(r['parts'] or 0 for r in checked)} | {overlaps} | "
                  f"{problems - overlaps} | {len(spaced)} | {worst if worst is None else f'{worst:.3g}'} |"]
        failed = [r for r in runs if "check_exit" not in r or r["check_exit"] != 0]
        if failed:
            lines.append("")
        for r in failed:
            if r["exit"] is None:
                lines.append(f"- `{r['name']}`: killed after {r['seconds']:.0f} s, no layout to check (the "
                             "constructive pass with continuous rotation, mirroring and spacing on the 8 samples "
                             "does not finish in 10 minutes here: a cost, not an overlap)")
            else:
                lines.append(f"- `{r['name']}`: exit {r['exit']}, check {r.get('check_exit')}: "
                             f"{r.get('counts') or r.get('error')}")
    return "\n".join(lines) + "\n"


# --------------------------------------------------------------------------- faults and determinism

def _instance(tmp: Path) -> list[str]:
    shirts = ROOT.parent / "shared" / "data" / "instances" / "shirts.json"
    if shirts.exists():
        return ["strip:40", str(shirts)]
    return ["strip:200", *corpus.random_instance(tmp / "gen", seed=11, n_types=30)]


def _dxf_sans_stamps(raw: bytes) -> bytes:
    """A DXF without what ezdxf stamps on each save: $TDCREATE/$TDUPDATE, the two GUIDs, 'ezdxf @ <time>'."""
    import re

    lines = raw.decode("utf-8", "replace").splitlines()
    out, skip = [], 0
    for k, ln in enumerate(lines):
        if skip:
            skip -= 1
            continue
        if ln.strip() in ("$TDCREATE", "$TDUPDATE", "$TDUCREATE", "$TDUUPDATE", "$FINGERPRINTGUID", "$VERSIONGUID",
                          "$TDINDWG", "$TDUSRTIMER"):
            skip = 2
            continue
        out.append(re.sub(r"@ \d{4}-\d\d-\d\dT[\d:.+]+", "@ <time>", ln))
    return "\n".join(out).encode()


def faults(tmp: Path, runs: int, limits: list[float]) -> dict:
    import os
    import signal
    import subprocess

    inst = _instance(tmp)
    res: dict = {"instance": " ".join(Path(a).name for a in inst), "load": os.getloadavg()[0]}
    # time limit: the whole process's wall clock against the limit
    rows = []
    for limit in limits:
        t0 = time.monotonic()
        run = corpus.run_cli(["nest", *inst, "--time-limit", str(limit), "--out", str(tmp / f"tl{limit}"), "--json"],
                             limit + 600, env={"POLYPLACE_STRICT": "0"})
        wall = time.monotonic() - t0
        s = json.loads(run.stdout) if run.returncode in (0, 1) else {}
        rows.append({"limit": limit, "wall": round(wall, 2), "reported": round(s.get("seconds", float("nan")), 2),
                     "evaluations": s.get("evaluations"), "exit": run.returncode,
                     "within": wall <= limit + max(1.0, 0.05 * limit)})
        print("time limit", rows[-1], flush=True)
    res["time_limit"] = rows
    # replay: each time-limited run again in a fresh process with --evaluations set to its count
    # (the kernels become ready at another question there, the time runs out nowhere)
    def placements(o):
        d = json.loads((o / "layout.json").read_text())
        return [p for sh in d["sheets"] for p in sh["placements"]], d["unplaced"]

    replays = []
    for r in rows:
        if r["evaluations"] is None:
            continue
        out = tmp / f"re{r['limit']}"
        t0 = time.monotonic()
        run = corpus.run_cli(["nest", *inst, "--evaluations", str(r["evaluations"]), "--out", str(out), "--json"],
                             r["limit"] + 900, env={"POLYPLACE_STRICT": "0"})
        replays.append({"limit": r["limit"], "evaluations": r["evaluations"], "wall": round(time.monotonic() - t0, 2),
                        "same": run.returncode in (0, 1) and placements(out) == placements(tmp / f"tl{r['limit']}")})
        print("replay", replays[-1], flush=True)
    res["replay"] = replays
    # determinism: `runs` runs, same seed and --evaluations
    parts = corpus.random_instance(tmp / "det", seed=3, n_types=6)
    outs = []
    for k in range(runs):
        out = tmp / f"det{k}"
        run = corpus.run_cli(["nest", "strip:150", *parts, "--seed", "7", "--evaluations", "400", "--rotations", "8",
                              "--spacing", "1", "--out", str(out)], 600)
        assert run.returncode in (0, 1), run.stderr
        outs.append(out)
    def layout(o):
        d = json.loads((o / "layout.json").read_text())
        d["stats"].pop("seconds", None)
        return d
    first = outs[0]
    res["determinism"] = {
        "runs": runs,
        "layout_json_same": sum(layout(o) == layout(first) for o in outs),
        "svg_same": sum(all((o / f.name).read_bytes() == f.read_bytes() for f in first.glob("*.svg")) for o in outs),
        "dxf_same": sum(all((o / f.name).read_bytes() == f.read_bytes() for f in first.glob("*.dxf")) for o in outs),
        "dxf_same_sans_stamps": sum(all(_dxf_sans_stamps((o / f.name).read_bytes()) == _dxf_sans_stamps(f.read_bytes())
                                        for f in first.glob("*.dxf")) for o in outs),
    }
    print("determinism", res["determinism"], flush=True)
    # SIGINT: once (the layout so far), twice with gaps
    trials = []
    argv = corpus.polyplace_argv()
    for k, gap in enumerate([None, None, 0.0, 0.05, 0.2, 0.5, 1.0, 2.0]):
        out = tmp / f"int{k}"
        proc = subprocess.Popen(argv + ["nest", *inst, "--time-limit", "600", "--out", str(out), "--json"],
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                                env={**os.environ, "POLYPLACE_STRICT": "0"})
        time.sleep(12.0)
        t0 = time.monotonic()
        proc.send_signal(signal.SIGINT)
        if gap is not None:
            time.sleep(gap)
            proc.send_signal(signal.SIGINT)
        stdout, stderr = proc.communicate(timeout=300)
        latency = time.monotonic() - t0
        leftovers = [f.name for f in out.iterdir() if f.name.startswith(".")] if out.exists() else []
        ok = None
        if (out / "layout.json").exists():
            chk = corpus.run_cli(["check", str(out / "layout.json")], 300)
            ok = chk.returncode == 0
        trials.append({"second_after": gap, "exit": proc.returncode, "seconds_to_exit": round(latency, 2),
                       "said_so": "interrupted" in stderr, "layout_written": (out / "layout.json").exists(),
                       "check_ok": ok, "temporaries_left": leftovers, "traceback": "Traceback" in stderr})
        print("sigint", trials[-1], flush=True)
    res["sigint"] = trials
    return res


def faults_markdown(f: dict) -> str:
    tl = f["time_limit"]
    d = f["determinism"]
    lines = [f"`python benchmarks/bench_robustness.py --faults` ({time.strftime('%Y-%m-%d')}, {os.cpu_count()} cores, "
             f"load average {f.get('load', float('nan')):.1f} at the start). Instance: `{f['instance']}` (shirts: 99 "
             "parts).", "",
             "**Time limit** (INTERFACE.md: within max(1 s, 5 %)): wall clock of the whole `polyplace nest` process, "
             "Python's start included, and the `seconds` it reports:", "",
             "| --time-limit s | wall s | reported s | evaluations | within max(1 s, 5 %) |", "|---:|---:|---:|---:|---|"]
    lines += [f"| {r['limit']:g} | {r['wall']:.2f} | {r['reported']:.2f} | {r['evaluations']} | "
              f"{'yes' if r['within'] else '**no**'} |" for r in tl]
    within = sum(1 for r in tl if r["within"])
    worst = max((r["wall"] - r["limit"] for r in tl), default=0.0)
    lines += ["", f"{within} of {len(tl)} limits end within max(1 s, 5 %) of the process's wall clock; the "
              f"largest overshoot is {worst:.2f} s. The run's clock starts with the process (`cli/_clock`: the "
              "kernel's start time of the process, so Python's start and the imports count against the limit; "
              "before, they ran 2-3 s outside it on a loaded machine), and a limit shorter than the constructive "
              "pass ends it, the parts not reached listed as unplaced (exit 1).", "",
              "**Replay**: each of those runs again, in a fresh process, with `--evaluations` set to the count it "
              "reported (README: it reproduces the layout; the solver's kernels become ready in a thread at a "
              "moment of each process's own):", "",
              "| --time-limit s | evaluations | replay wall s | placements and unplaced the same |", "|---:|---:|---:|---|"]
    lines += [f"| {r['limit']:g} | {r['evaluations']} | {r['wall']:.2f} | {'yes' if r['same'] else '**no**'} |"
              for r in f.get("replay", [])]
    lines += ["", f"**Determinism**: {d['runs']} runs of `nest strip:150` on 6 random part types (seed 7, "
              "`--evaluations 400`, `--rotations 8`, `--spacing 1`):", "",
              "| runs | layout.json equal (timing aside) | SVG equal | DXF byte-equal | DXF equal but for ezdxf's stamps |",
              "|---:|---:|---:|---:|---:|",
              f"| {d['runs']} | {d['layout_json_same']} | {d['svg_same']} | {d['dxf_same']} | {d['dxf_same_sans_stamps']} |",
              "", "Before 92a3cdb no two DXF files were equal (ezdxf's $TDCREATE/$TDUPDATE, random GUIDs and an "
              "`ezdxf @ <time>` string); now they are byte for byte "
              "(`test_same_seed_and_evaluations_give_the_same_dxf_bytes`).", "",
              "**Ctrl+C** on `nest` with `--time-limit 600`, sent 12 s in (searching by then), then a second "
              "one after the gap given:", "",
              "| second SIGINT after s | exit | s to exit | said so | layout.json | check | temporaries left | traceback |",
              "|---|---:|---:|---|---|---|---|---|"]
    for t in f["sigint"]:
        lines.append(f"| {'–' if t['second_after'] is None else t['second_after']} | {t['exit']} | "
                     f"{t['seconds_to_exit']:.2f} | {'yes' if t['said_so'] else 'no'} | "
                     f"{'written' if t['layout_written'] else 'none'} | "
                     f"{'–' if t['check_ok'] is None else ('ok' if t['check_ok'] else '**problems**')} | "
                     f"{', '.join(t['temporaries_left']) or 'none'} | {'**yes**' if t['traceback'] else 'no'} |")
    lines += ["", "Python runs a signal handler between bytecodes, once however many signals arrived: two Ctrl+C "
              "during one long C call (a solver step) would look like one. `cli/nest_cmd._Interrupt` counts them "
              "through a wakeup fd, and the second ends the process at once with `os._exit(130)`, which also works "
              "where an exception could not propagate (a weakref callback): "
              "`test_a_second_sigint_during_a_long_c_call_still_ends_the_run`, "
              "`test_a_second_sigint_inside_a_callback_is_not_lost`. A row with exit 0 or 1 after a second Ctrl+C is "
              "a run that was already writing its layout when the second came (files are moved into place with "
              "interrupts held) or had ended."]
    lines += ["", "Files are staged and moved into place with interrupts held (`io/layout_write.write_layout`, "
              "since 92a3cdb; before, an interrupt between layout.json and the sheet files left the new layout.json "
              "beside the previous run's sheets): `test_an_interrupt_between_files_leaves_one_runs_set`."]
    return "\n".join(lines) + "\n"


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--mutations", type=int, default=40)
    ap.add_argument("--skip-slow", action="store_true", help="leave out the 10^6-vertex and 20,000-part files")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--only", default=None, help="run the cases whose id contains this")
    ap.add_argument("--no-overlap", action="store_true")
    ap.add_argument("--no-write", action="store_true")
    ap.add_argument("--faults", action="store_true", help="only the faults and determinism part")
    ap.add_argument("--runs", type=int, default=20)
    ap.add_argument("--limits", default="2,5,10,30,60")
    ap.add_argument("--markdown-from", type=Path, help="write the sections from a results JSON of an earlier run")
    args = ap.parse_args()
    if args.markdown_from:
        doc = json.loads(args.markdown_from.read_text())
        if "sigint" in doc:
            replace_section(ROOT / "BENCHMARKS.md", "## Faults and determinism", faults_markdown(doc))
        else:
            replace_section(ROOT / "BENCHMARKS.md", "## Bad input", markdown(doc["summary"], doc["records"],
                                                                           doc["overlap"], argparse.Namespace(**doc["args"])))
        return
    if args.faults:
        with tempfile.TemporaryDirectory(prefix="pp-faults-") as tmp:
            f = faults(Path(tmp), args.runs, [float(x) for x in args.limits.split(",")])
        print(json.dumps(f, indent=1))
        (Path(tempfile.gettempdir()) / "polyplace-faults-results.json").write_text(json.dumps(f, indent=1))
        if not args.no_write:
            replace_section(ROOT / "BENCHMARKS.md", "## Faults and determinism", faults_markdown(f))
        return
    cases = corpus.all_cases(args.mutations)
    if args.skip_slow:
        cases = [c for c in cases if "slow" not in c.tags]
    if args.only:
        cases = [c for c in cases if args.only in c.id]
    t0 = time.monotonic()
    records = run_corpus(cases, args.jobs)
    s = summarize(records, len(cases))
    overlap = None if args.no_overlap else overlap_runs(args.jobs)
    print(json.dumps({k: v for k, v in s.items() if k not in ("slowest", "largest")}, indent=1))
    print(f"total {time.monotonic() - t0:.0f} s")
    (Path(tempfile.gettempdir()) / "polyplace-robustness-results.json").write_text(json.dumps({"summary": s, "records": records, "args": vars(args),
                                                              "overlap": overlap}, indent=1, default=str))
    if not args.no_write and not args.only:
        replace_section(ROOT / "BENCHMARKS.md", "## Bad input", markdown(s, records, overlap, args))


if __name__ == "__main__":
    main()
