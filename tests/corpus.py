"""Malformed and adversarial inputs: named cases, byte mutations of ``samples/``, hypothesis strategies.

Each :class:`Case` is a small set of files (bytes, written under a temporary
folder by :meth:`Case.materialize`) plus what to hand to ``polyplace``: the
target to ``inspect``, and how to ``nest`` it (as PARTS on a sheet, or as
the SHEET under a small part). What a case must do is in ``expect``:

- ``"reject"``: exit 2 with a one-line message naming the file;
- ``"warn"``: exit 0/1 and the read reports a warning or repair (or exit 2);
- ``"any"``: either of those, or a clean read (valid but extreme input,
  e.g. coordinates of 1e9, or mutations whose outcome is not known).

Whatever it expects, no case may end in a traceback, exit 3, a hang past
its timeout, running out of memory, or reading the ``secret`` file an
external entity points at. ``tests/test_robustness.py`` runs a
representative subset; ``benchmarks/bench_robustness.py`` runs ``all_cases()``.

The corpus is generated, never stored: the same seed gives the same bytes.
"""

from __future__ import annotations

import math
import random
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Iterator

ROOT = Path(__file__).resolve().parents[1]
SAMPLES = ROOT / "samples"
SAMPLE_DXF = sorted((SAMPLES / "parts").glob("*.dxf")) + [SAMPLES / "sheet.dxf"]
SAMPLE_SVG = sorted((SAMPLES / "parts").glob("*.svg"))

#: what an external entity's target holds; must never appear in anything polyplace prints or writes
SECRET_MARKER = "POLYPLACE-SECRET-7f3a9c"

__all__ = ["Case", "all_cases", "subset", "mutate", "mutations", "dxf_text", "svg_text", "SECRET_MARKER",
           "SAMPLE_DXF", "SAMPLE_SVG", "mutated_sample"]


@dataclass(frozen=True)
class Case:
    """One adversarial input: files to write, the target, what it must do."""

    id: str
    #: relative path -> bytes; a path ending in "/" with b"" is an empty folder
    files: dict
    #: relative path given to ``inspect`` and as the PARTS (or SHEET) of ``nest``
    target: str
    expect: str = "any"
    #: "parts": nest SHEET=``sheet`` PARTS=target; "sheet": nest SHEET=target PARTS=``part``
    role: str = "parts"
    sheet: str = "1000x1000"
    #: sample part nested on a sheet case (relative to samples/parts)
    part: str = "washer.dxf"
    #: True: an external entity points at the file ``secret.txt`` written beside the case folder
    secret: bool = False
    #: seconds a command may take before it is a hang
    timeout: float = 60.0
    note: str = ""
    tags: tuple = field(default=())

    def materialize(self, base: Path) -> Path:
        """Write the files under ``base/<id>/`` (and ``base/secret.txt``); return that folder."""
        base = Path(base)
        if self.secret:
            (base / "secret.txt").write_text(f"{SECRET_MARKER}\n")
        root = base / _safe(self.id)
        root.mkdir(parents=True, exist_ok=True)
        for rel, data in self.files.items():
            p = root / rel
            if rel.endswith("/"):
                p.mkdir(parents=True, exist_ok=True)
                continue
            p.parent.mkdir(parents=True, exist_ok=True)
            if callable(data):
                data = data(base)
            p.write_bytes(data)
        return root

    def nest_args(self, root: Path) -> list[str]:
        """SHEET and PARTS of the ``nest`` run of this case."""
        target = str(root / self.target)
        if self.role == "sheet":
            return [target, str(SAMPLES / "parts" / self.part)]
        return [self.sheet, target]


def _safe(name: str) -> str:
    return "".join(c if c.isalnum() or c in "-_." else "_" for c in name)


# --------------------------------------------------------------------------- DXF and SVG text, by hand

def _fmt(v) -> str:
    if isinstance(v, str):
        return v
    return repr(float(v))


def dxf_text(entities: str, insunits: int | None = 4, version: str = "AC1009") -> bytes:
    """A minimal ASCII DXF: HEADER ($ACADVER, $INSUNITS when given) and ENTITIES."""
    head = f"  0\nSECTION\n  2\nHEADER\n  9\n$ACADVER\n  1\n{version}\n"
    if insunits is not None:
        head += f"  9\n$INSUNITS\n 70\n{insunits}\n"
    head += "  0\nENDSEC\n"
    return (head + "  0\nSECTION\n  2\nENTITIES\n" + entities + "  0\nENDSEC\n  0\nEOF\n").encode("ascii")


def dxf_polyline(points, closed: bool = True, layer: str = "0") -> str:
    """An R12 POLYLINE/VERTEX/SEQEND; coordinates may be strings (``"nan"``, ``"1.0E 20"``)."""
    s = f"  0\nPOLYLINE\n  8\n{layer}\n 66\n1\n 10\n0.0\n 20\n0.0\n 30\n0.0\n 70\n{1 if closed else 0}\n"
    for x, y in points:
        s += f"  0\nVERTEX\n  8\n{layer}\n 10\n{_fmt(x)}\n 20\n{_fmt(y)}\n 30\n0.0\n"
    return s + f"  0\nSEQEND\n  8\n{layer}\n"


def dxf_line(a, b, layer: str = "0") -> str:
    return (f"  0\nLINE\n  8\n{layer}\n 10\n{_fmt(a[0])}\n 20\n{_fmt(a[1])}\n 30\n0.0\n"
            f" 11\n{_fmt(b[0])}\n 21\n{_fmt(b[1])}\n 31\n0.0\n")


def dxf_circle(c, r, layer: str = "0") -> str:
    return f"  0\nCIRCLE\n  8\n{layer}\n 10\n{_fmt(c[0])}\n 20\n{_fmt(c[1])}\n 30\n0.0\n 40\n{_fmt(r)}\n"


def svg_text(body: str, prolog: str = "", width: str = "200mm", height: str = "200mm",
             view_box: str = "0 0 200 200") -> bytes:
    return (f'<?xml version="1.0" encoding="UTF-8"?>\n{prolog}'
            f'<svg xmlns="http://www.w3.org/2000/svg" xmlns:xlink="http://www.w3.org/1999/xlink" '
            f'width="{width}" height="{height}" viewBox="{view_box}">\n{body}\n</svg>\n').encode("utf-8")


def _square(x0=0.0, y0=0.0, s=10.0):
    return [(x0, y0), (x0 + s, y0), (x0 + s, y0 + s), (x0, y0 + s)]


def _circle_pts(n: int, r: float = 50.0, cx: float = 0.0, cy: float = 0.0):
    return [(cx + r * math.cos(2 * math.pi * i / n), cy + r * math.sin(2 * math.pi * i / n)) for i in range(n)]


# --------------------------------------------------------------------------- byte mutations

def mutations() -> dict[str, Callable[[bytes, random.Random], bytes]]:
    """Named byte-level mutations: each maps (bytes, rng) -> bytes."""

    def flip(b, rng, n=8):
        a = bytearray(b)
        for _ in range(n):
            if a:
                i = rng.randrange(len(a))
                a[i] ^= 1 << rng.randrange(8)
        return bytes(a)

    def truncate(b, rng):
        return b[: rng.randrange(len(b) + 1)] if b else b

    def delete_span(b, rng):
        if len(b) < 2:
            return b
        i = rng.randrange(len(b))
        return b[:i] + b[i + rng.randrange(1, 200):]

    def duplicate_span(b, rng):
        if len(b) < 2:
            return b
        i = rng.randrange(len(b))
        j = min(len(b), i + rng.randrange(1, 400))
        return b[:j] + b[i:j] + b[j:]

    def insert_garbage(b, rng):
        i = rng.randrange(len(b) + 1)
        return b[:i] + bytes(rng.randrange(256) for _ in range(rng.randrange(1, 64))) + b[i:]

    def swap_lines(b, rng):
        lines = b.split(b"\n")
        if len(lines) > 2:
            i, j = rng.randrange(len(lines)), rng.randrange(len(lines))
            lines[i], lines[j] = lines[j], lines[i]
        return b"\n".join(lines)

    def weird_number(b, rng):
        weird = [b"nan", b"inf", b"-inf", b"1.0E 20", b"1e999", b"1e9", b"1e-9", b"--1", b"0x10", b"", b"1,5"]
        toks = []
        start = None
        for k, ch in enumerate(b):
            if chr(ch) in "0123456789.-+eE":
                if start is None:
                    start = k
            else:
                if start is not None and any(chr(c).isdigit() for c in b[start:k]):
                    toks.append((start, k))
                start = None
        if not toks:
            return b
        i, j = toks[rng.randrange(len(toks))]
        return b[:i] + rng.choice(weird) + b[j:]

    return {"flip": flip, "truncate": truncate, "delete_span": delete_span, "duplicate_span": duplicate_span,
            "insert_garbage": insert_garbage, "swap_lines": swap_lines, "weird_number": weird_number}


def mutate(data: bytes, seed: int, rounds: int = 1) -> tuple[bytes, list[str]]:
    """``rounds`` seeded mutations of ``data``; returns the bytes and the names applied."""
    rng = random.Random(seed)
    muts = mutations()
    names = []
    for _ in range(rounds):
        name = rng.choice(sorted(muts))
        data = muts[name](data, rng)
        names.append(name)
    return data, names


def mutated_sample(path: Path, seed: int, rounds: int = 1) -> Case:
    data, names = mutate(path.read_bytes(), seed, rounds)
    name = f"mut-{path.stem}-{seed}-{'+'.join(names)}"
    return Case(name, {path.name: data}, path.name, "any", note=f"{path.name} after {', '.join(names)}",
                tags=("mutation",))


# --------------------------------------------------------------------------- named cases

def _named() -> Iterator[Case]:
    washer = (SAMPLES / "parts" / "washer.dxf").read_bytes()
    bracket = (SAMPLES / "parts" / "bracket.dxf").read_bytes()
    gasket = (SAMPLES / "parts" / "gasket.svg").read_bytes()
    sq = dxf_polyline(_square())
    rng = random.Random(6)

    # damaged files
    for frac in (0.0, 0.1, 0.5, 0.9, 0.999):
        yield Case(f"dxf-truncated-{frac}", {"bracket.dxf": bracket[: int(len(bracket) * frac)]}, "bracket.dxf",
                   "any" if frac > 0.9 else "reject", note=f"bracket.dxf cut at {frac:.1%}", tags=("dxf", "damaged"))
    for k in range(3):
        a = bytearray(bracket)
        for _ in range(20):
            i = rng.randrange(len(a))
            a[i] ^= 1 << rng.randrange(8)
        yield Case(f"dxf-byteflip-{k}", {"bracket.dxf": bytes(a)}, "bracket.dxf", "any",
                   note="20 random bit flips", tags=("dxf", "damaged"))
    yield Case("dxf-binary-garbage", {"junk.dxf": bytes(rng.randrange(256) for _ in range(4096))}, "junk.dxf",
               "reject", tags=("dxf", "damaged"))
    yield Case("dxf-png-named-dxf", {"pic.dxf": b"\x89PNG\r\n\x1a\n" + bytes(200)}, "pic.dxf", "reject",
               tags=("dxf", "damaged"))
    yield Case("dxf-utf16", {"u16.dxf": dxf_text(sq).decode().encode("utf-16")}, "u16.dxf", "any",
               tags=("dxf", "damaged"))
    yield Case("dxf-empty", {"empty.dxf": b""}, "empty.dxf", "reject", tags=("dxf", "empty"))
    yield Case("svg-empty", {"empty.svg": b""}, "empty.svg", "reject", tags=("svg", "empty"))
    yield Case("dxf-no-entities", {"none.dxf": dxf_text("")}, "none.dxf", "reject", tags=("dxf", "empty"))
    yield Case("svg-no-shapes", {"none.svg": svg_text("")}, "none.svg", "reject", tags=("svg", "empty"))
    yield Case("folder-empty", {"parts/": b""}, "parts", "reject", tags=("folder", "empty"))
    yield Case("folder-only-txt", {"parts/readme.txt": b"hello"}, "parts", "reject", tags=("folder", "empty"))
    yield Case("svg-truncated", {"gasket.svg": gasket[: len(gasket) // 2]}, "gasket.svg", "reject",
               tags=("svg", "damaged"))
    yield Case("svg-not-xml", {"junk.svg": bytes(rng.randrange(256) for _ in range(2048))}, "junk.svg", "reject",
               tags=("svg", "damaged"))
    yield Case("json-truncated", {"inst.json": b'{"format": "polyplace.instance", "parts": [{"'}, "inst.json",
               "reject", tags=("json", "damaged"))

    # numbers
    yield Case("dxf-number-space", {"n.dxf": dxf_text(dxf_polyline([(0, 0), ("1.0E 20", 0), (10, 10), (0, 10)]))},
               "n.dxf", "reject", note="a coordinate written 1.0E 20", tags=("dxf", "numbers"))
    yield Case("dxf-number-comma", {"n.dxf": dxf_text(dxf_polyline([(0, 0), ("10,5", 0), (10, 10), (0, 10)]))},
               "n.dxf", "reject", tags=("dxf", "numbers"))
    for word in ("nan", "NaN", "inf", "-inf", "1e999"):
        yield Case(f"dxf-coord-{word}", {"n.dxf": dxf_text(dxf_polyline([(0, 0), (word, 0), (10, 10), (0, 10)]))},
                   "n.dxf", "reject", tags=("dxf", "numbers"))
    yield Case("dxf-radius-nan", {"n.dxf": dxf_text(dxf_circle((0, 0), "nan"))}, "n.dxf", "reject",
               tags=("dxf", "numbers"))
    yield Case("dxf-radius-inf", {"n.dxf": dxf_text(dxf_circle((0, 0), "inf"))}, "n.dxf", "reject",
               tags=("dxf", "numbers"))
    yield Case("dxf-radius-negative", {"n.dxf": dxf_text(dxf_circle((0, 0), -5))}, "n.dxf", "any",
               tags=("dxf", "numbers"))
    for word in ("nan", "inf", "1e999"):
        yield Case(f"svg-coord-{word}", {"n.svg": svg_text(f'<path d="M 0 0 L {word} 0 L 10 10 Z"/>')}, "n.svg",
                   "reject", tags=("svg", "numbers"))
    yield Case("svg-rect-nan", {"n.svg": svg_text('<rect x="0" y="0" width="NaN" height="10"/>')}, "n.svg",
               "reject", tags=("svg", "numbers"))
    yield Case("svg-transform-nan", {"n.svg": svg_text('<rect x="0" y="0" width="10" height="10" '
                                                       'transform="scale(nan)"/>')}, "n.svg", "reject",
               tags=("svg", "numbers"))
    yield Case("json-nan", {"inst.json": b'{"format": "polyplace.instance", "version": 1, "units": "mm", '
                                         b'"parts": [{"name": "a", "outer": [[0,0],[NaN,0],[1,1]]}]}'},
               "inst.json", "reject", tags=("json", "numbers"))

    # extreme but finite coordinates
    yield Case("dxf-huge-1e9", {"h.dxf": dxf_text(dxf_polyline(_square(0, 0, 1e9)))}, "h.dxf", "any",
               note="a 1e9 square: larger than the sheet", sheet="1000x1000", tags=("dxf", "extreme"))
    yield Case("dxf-far-1e9", {"h.dxf": dxf_text(dxf_polyline(_square(1e9, 1e9, 10)))}, "h.dxf", "any",
               note="a 10 mm square at (1e9, 1e9)", tags=("dxf", "extreme"))
    yield Case("dxf-tiny-1e-9", {"t.dxf": dxf_text(dxf_polyline(_square(0, 0, 1e-9)))}, "t.dxf", "any",
               note="a 1e-9 square", tags=("dxf", "extreme"))
    yield Case("dxf-tiny-at-1e9", {"t.dxf": dxf_text(dxf_polyline(_square(1e9, 0, 1e-6)))}, "t.dxf", "any",
               note="a 1e-6 square at x = 1e9: below the float grid there", tags=("dxf", "extreme"))
    yield Case("dxf-sheet-1e9", {"s.dxf": dxf_text(dxf_polyline(_square(0, 0, 1e9)))}, "s.dxf", "any",
               role="sheet", tags=("dxf", "extreme"))
    yield Case("dxf-sheet-tiny", {"s.dxf": dxf_text(dxf_polyline(_square(0, 0, 1e-9)))}, "s.dxf", "any",
               role="sheet", tags=("dxf", "extreme"))

    # degenerate contours
    yield Case("dxf-zero-area-collinear", {"z.dxf": dxf_text(dxf_polyline([(0, 0), (5, 0), (10, 0)]))}, "z.dxf",
               "reject", tags=("dxf", "degenerate"))
    yield Case("dxf-zero-area-point", {"z.dxf": dxf_text(dxf_polyline([(3, 3)] * 4))}, "z.dxf", "reject",
               tags=("dxf", "degenerate"))
    yield Case("dxf-two-point-contour", {"z.dxf": dxf_text(dxf_polyline([(0, 0), (10, 10)]))}, "z.dxf", "reject",
               tags=("dxf", "degenerate"))
    yield Case("dxf-zero-circle", {"z.dxf": dxf_text(dxf_circle((0, 0), 0))}, "z.dxf", "reject",
               tags=("dxf", "degenerate"))
    yield Case("dxf-duplicate-vertices",
               {"d.dxf": dxf_text(dxf_polyline([(0, 0), (0, 0), (10, 0), (10, 0), (10, 10), (0, 10), (0, 10)]))},
               "d.dxf", "any", tags=("dxf", "degenerate"))
    yield Case("dxf-collinear-vertices",
               {"c.dxf": dxf_text(dxf_polyline([(0, 0), (2, 0), (5, 0), (10, 0), (10, 10), (5, 10), (0, 10)]))},
               "c.dxf", "any", tags=("dxf", "degenerate"))
    yield Case("dxf-spike", {"c.dxf": dxf_text(dxf_polyline([(0, 0), (10, 0), (20, 0), (10, 0), (10, 10),
                                                             (0, 10)]))},
               "c.dxf", "warn", note="an edge that doubles back on itself", tags=("dxf", "degenerate"))
    yield Case("dxf-bowtie", {"b.dxf": dxf_text(dxf_polyline([(0, 0), (10, 10), (10, 0), (0, 10)]))}, "b.dxf",
               "reject", tags=("dxf", "degenerate"))
    yield Case("dxf-figure-eight-touch",
               {"b.dxf": dxf_text(dxf_polyline([(0, 0), (10, 0), (10, 10), (5, 10), (5, 0), (0, 5)]))}, "b.dxf",
               "reject", note="an outline crossing itself at a vertex", tags=("dxf", "degenerate"))
    yield Case("dxf-hole-crossing-outline",
               {"h.dxf": dxf_text(dxf_polyline(_square(0, 0, 10)) + dxf_polyline(_square(5, 5, 10)))}, "h.dxf",
               "warn", note="two overlapping squares: a hole across its outline", tags=("dxf", "degenerate"))
    yield Case("dxf-hole-touching-outline",
               {"h.dxf": dxf_text(dxf_polyline(_square(0, 0, 10)) + dxf_polyline(_square(0, 2, 3)))}, "h.dxf",
               "any", tags=("dxf", "degenerate"))
    yield Case("dxf-open-chain-only",
               {"o.dxf": dxf_text(dxf_line((0, 0), (10, 0)) + dxf_line((10, 0), (10, 10)) + dxf_line((10, 10), (0, 10)))},
               "o.dxf", "reject", note="three sides of a square", tags=("dxf", "open"))
    yield Case("dxf-open-chain-beside-part",
               {"o.dxf": dxf_text(sq + dxf_line((20, 0), (30, 0)) + dxf_line((30, 0), (30, 10)))}, "o.dxf",
               "warn", note="a closed square and an open chain", tags=("dxf", "open"))
    yield Case("dxf-open-polyline", {"o.dxf": dxf_text(dxf_polyline(_square(), closed=False))}, "o.dxf", "any",
               note="an unclosed polyline whose ends are apart by a side", tags=("dxf", "open"))
    yield Case("dxf-gap-1e-2",
               {"g.dxf": dxf_text(dxf_line((0, 0), (10, 0)) + dxf_line((10, 0), (10, 10)) + dxf_line((10, 10), (0, 10))
                                  + dxf_line((0, 10), (0, 0.01)))}, "g.dxf", "any",
               note="a square with a 0.01 gap", tags=("dxf", "open"))
    yield Case("svg-open-path", {"o.svg": svg_text('<path d="M 0 0 L 10 0 L 10 10"/>')}, "o.svg", "reject",
               tags=("svg", "open"))
    yield Case("svg-bowtie", {"b.svg": svg_text('<path d="M 0 0 L 10 10 L 10 0 L 0 10 Z"/>')}, "b.svg", "reject",
               tags=("svg", "degenerate"))
    yield Case("svg-zero-rect", {"z.svg": svg_text('<rect x="0" y="0" width="0" height="10"/>')}, "z.svg", "reject",
               tags=("svg", "degenerate"))

    # sizes
    yield Case("part-larger-than-sheet", {"big.dxf": dxf_text(dxf_polyline(_square(0, 0, 2000)))}, "big.dxf",
               "any", note="nest must exit 2: larger than every sheet", sheet="1000x1000", tags=("sheet", "size"))
    yield Case("part-larger-than-sheet-file", {"big.dxf": dxf_text(dxf_polyline(_square(0, 0, 700)))}, "big.dxf",
               "any", sheet=str(SAMPLES / "sheet.dxf"), tags=("sheet", "size"))
    yield Case("sheet-with-hole-everywhere",
               {"s.dxf": dxf_text(dxf_polyline(_square(0, 0, 30)) + dxf_polyline(_square(1, 1, 28)))}, "s.dxf",
               "any", role="sheet", note="a frame of 1 mm: no part fits", tags=("sheet", "size"))

    # units
    yield Case("dxf-unknown-insunits", {"u.dxf": dxf_text(sq, insunits=99)}, "u.dxf", "warn",
               tags=("dxf", "units"))
    yield Case("dxf-insunits-text", {"u.dxf": dxf_text(sq, insunits=None).replace(
        b"ENDSEC", b"  9\n$INSUNITS\n 70\nmm\n  0\nENDSEC", 1)}, "u.dxf", "any", tags=("dxf", "units"))
    yield Case("dxf-unitless", {"u.dxf": dxf_text(sq, insunits=0)}, "u.dxf", "warn", tags=("dxf", "units"))
    yield Case("svg-unknown-unit", {"u.svg": svg_text('<rect x="0" y="0" width="10" height="10"/>', width="100qx",
                                                      height="100qx")}, "u.svg", "any", tags=("svg", "units"))
    yield Case("svg-percent-size", {"u.svg": svg_text('<rect x="0" y="0" width="10" height="10"/>', width="100%",
                                                      height="100%")}, "u.svg", "warn", tags=("svg", "units"))
    yield Case("svg-zero-viewbox", {"u.svg": svg_text('<rect x="0" y="0" width="10" height="10"/>',
                                                      view_box="0 0 0 0")}, "u.svg", "any", tags=("svg", "units"))

    # XML attacks
    lol = '<!DOCTYPE svg [\n<!ENTITY lol "lol">\n' + "".join(
        f'<!ENTITY lol{i} "{("&lol" + (str(i - 1) if i > 1 else "") + ";") * 10}">\n' for i in range(1, 10)) + "]>\n"
    yield Case("svg-billion-laughs", {"b.svg": svg_text('<text>&lol9;</text><rect width="10" height="10"/>',
                                                        prolog=lol)}, "b.svg", "reject", timeout=30,
               tags=("svg", "xml"))
    big = "A" * 50_000
    yield Case("svg-quadratic-blowup",
               {"q.svg": svg_text('<text>' + "&a;" * 50_000 + '</text><rect width="10" height="10"/>',
                                  prolog=f'<!DOCTYPE svg [<!ENTITY a "{big}">]>\n')}, "q.svg", "reject",
               note="one 50 kB entity referenced 50,000 times (2.5 GB expanded)", timeout=30, tags=("svg", "xml"))
    yield Case("svg-external-entity",
               {"x.svg": lambda base: svg_text('<text>&xxe;</text><rect width="10" height="10"/>',
                                               prolog=f'<!DOCTYPE svg [<!ENTITY xxe SYSTEM "file://{base}/secret.txt">]>\n')},
               "x.svg", "reject", secret=True, tags=("svg", "xml"))
    yield Case("svg-external-entity-in-attr",
               {"x.svg": lambda base: svg_text('<rect width="10" height="10" id="&xxe;"/>',
                                               prolog=f'<!DOCTYPE svg [<!ENTITY xxe SYSTEM "file://{base}/secret.txt">]>\n')},
               "x.svg", "reject", secret=True, tags=("svg", "xml"))
    yield Case("svg-external-dtd",
               {"x.svg": lambda base: svg_text('<rect width="10" height="10"/>',
                                               prolog=f'<!DOCTYPE svg SYSTEM "file://{base}/secret.txt">\n')},
               "x.svg", "any", secret=True, tags=("svg", "xml"))
    yield Case("svg-parameter-entity",
               {"x.svg": lambda base: svg_text('<rect width="10" height="10"/>',
                                               prolog=f'<!DOCTYPE svg [<!ENTITY % p SYSTEM "file://{base}/secret.txt"> %p;]>\n')},
               "x.svg", "reject", secret=True, tags=("svg", "xml"))
    yield Case("svg-xinclude",
               {"x.svg": lambda base: svg_text(f'<xi:include xmlns:xi="http://www.w3.org/2001/XInclude" '
                                               f'href="file://{base}/secret.txt" parse="text"/>'
                                               '<rect width="10" height="10"/>')},
               "x.svg", "any", secret=True, tags=("svg", "xml"))
    yield Case("svg-use-external",
               {"x.svg": lambda base: svg_text(f'<use xlink:href="file://{base}/secret.txt#a"/>'
                                               '<rect width="10" height="10"/>')},
               "x.svg", "any", secret=True, tags=("svg", "xml"))
    yield Case("svg-image-external",
               {"x.svg": lambda base: svg_text(f'<image href="file://{base}/secret.txt" width="5" height="5"/>'
                                               '<rect width="10" height="10"/>')},
               "x.svg", "any", secret=True, tags=("svg", "xml"))

    # depth and size
    for depth in (200, 5000, 100_000):
        body = "<g>" * depth + '<rect width="10" height="10"/>' + "</g>" * depth
        yield Case(f"svg-nested-groups-{depth}", {"g.svg": svg_text(body)}, "g.svg", "any", timeout=90,
                   tags=("svg", "depth"))
    yield Case("svg-nested-transforms-500",
               {"g.svg": svg_text('<g transform="scale(1.01)">' * 500 + '<rect width="10" height="10"/>'
                                  + "</g>" * 500)}, "g.svg", "any", tags=("svg", "depth"))
    yield Case("dxf-block-self-insert", {"b.dxf": _dxf_self_insert()}, "b.dxf", "any", tags=("dxf", "depth"))
    yield Case("dxf-blocks-nested-40", {"b.dxf": _dxf_nested_blocks(40)}, "b.dxf", "any", tags=("dxf", "depth"))
    yield Case("svg-use-cycle", {"u.svg": svg_text('<defs><g id="a"><use xlink:href="#b"/></g>'
                                                   '<g id="b"><use xlink:href="#a"/></g></defs>'
                                                   '<use xlink:href="#a"/><rect width="10" height="10"/>')},
               "u.svg", "any", tags=("svg", "depth"))
    yield Case("svg-use-fanout", {"u.svg": lambda base: _svg_use_fanout(8, 10)}, "u.svg", "any", timeout=90,
               note="8 levels of <use>, 10 each: 1e8 rects if expanded", tags=("svg", "depth"))
    n = 1_000_000
    yield Case("svg-million-vertices", {"m.svg": lambda base: _svg_polygon(n)}, "m.svg", "any", timeout=240,
               note="one polygon of 1,000,000 vertices", tags=("svg", "size", "slow"))
    yield Case("dxf-million-vertices", {"m.dxf": lambda base: _dxf_lwpolyline(n)}, "m.dxf", "any", timeout=240,
               note="one LWPOLYLINE of 1,000,000 vertices", tags=("dxf", "size", "slow"))
    yield Case("dxf-100k-vertices", {"m.dxf": lambda base: _dxf_lwpolyline(100_000)}, "m.dxf", "any", timeout=120,
               tags=("dxf", "size"))
    yield Case("dxf-20k-circles", {"c.dxf": lambda base: dxf_text("".join(dxf_circle((i * 3.0, 0), 1) for i in range(20_000)))},
               "c.dxf", "any", timeout=480, note="20,000 parts in one file, all on one sheet (280 s by hand)",
               tags=("dxf", "size", "slow"))
    yield Case("dxf-huge-spline-segments", {"s.dxf": dxf_text(dxf_circle((0, 0), 1e7))}, "s.dxf", "any",
               note="a circle of radius 1e7: flattening must stay bounded", timeout=90, tags=("dxf", "size"))
    yield Case("svg-huge-arc", {"a.svg": svg_text('<circle cx="0" cy="0" r="1e12"/>')}, "a.svg", "any", timeout=90,
               tags=("svg", "size"))
    # regressions found by the mutations, kept as named cases
    yield Case("dxf-circle-without-center", {"c.dxf": dxf_text("  0\nCIRCLE\n  8\n0\n 40\n5.0\n")}, "c.dxf", "reject",
               note="a CIRCLE whose group 10/20 is missing", tags=("dxf", "damaged"))
    yield mutated_sample(SAMPLES / "parts" / "hook.dxf", 3, 1)  # duplicated handles: an entity without a layer
    yield Case("dxf-sample-washer", {"washer.dxf": washer}, "washer.dxf", "any", note="control: a good file",
               tags=("control",))


def _dxf_self_insert() -> bytes:
    import io

    import ezdxf

    doc = ezdxf.new("R2000", setup=False)
    blk = doc.blocks.new("LOOP")
    blk.add_lwpolyline(_square(), close=True)
    blk.add_blockref("LOOP", (20, 0))
    doc.modelspace().add_blockref("LOOP", (0, 0))
    s = io.StringIO()
    doc.write(s)
    return s.getvalue().encode("utf-8")


def _dxf_nested_blocks(depth: int) -> bytes:
    import io

    import ezdxf

    doc = ezdxf.new("R2000", setup=False)
    doc.header["$INSUNITS"] = 4
    b0 = doc.blocks.new("B0")
    b0.add_lwpolyline(_square(), close=True)
    for i in range(1, depth):
        doc.blocks.new(f"B{i}").add_blockref(f"B{i - 1}", (0, 0))
    doc.modelspace().add_blockref(f"B{depth - 1}", (0, 0))
    s = io.StringIO()
    doc.write(s)
    return s.getvalue().encode("utf-8")


def _svg_use_fanout(levels: int, fan: int) -> bytes:
    defs = '<rect id="l0" width="1" height="1"/>'
    for i in range(1, levels + 1):
        defs += f'<g id="l{i}">' + "".join(f'<use xlink:href="#l{i - 1}" x="{2 * k}"/>' for k in range(fan)) + "</g>"
    return svg_text(f"<defs>{defs}</defs><use xlink:href=\"#l{levels}\"/>")


def _svg_polygon(n: int) -> bytes:
    pts = " ".join(f"{x + 100:.6f},{y + 100:.6f}" for x, y in _circle_pts(n, 90.0))
    return svg_text(f'<polygon points="{pts}"/>')


def _dxf_lwpolyline(n: int) -> bytes:
    # R2000 LWPOLYLINE by hand: minimal but what ezdxf reads
    pts = _circle_pts(n, 400.0, 500.0, 500.0)
    ent = f"  0\nLWPOLYLINE\n  5\n100\n330\n1F\n100\nAcDbEntity\n  8\n0\n100\nAcDbPolyline\n 90\n{n}\n 70\n1\n"
    ent += "".join(f" 10\n{x:.6f}\n 20\n{y:.6f}\n" for x, y in pts)
    import io

    import ezdxf

    doc = ezdxf.new("R2000", setup=False)
    doc.header["$INSUNITS"] = 4
    doc.modelspace().add_lwpolyline(_square(), close=True)
    s = io.StringIO()
    doc.write(s)
    text = s.getvalue()
    # swap the small square's entity for the big one: find the LWPOLYLINE record and replace it
    start = text.index("  0\nLWPOLYLINE\n")
    end = text.index("  0\n", start + 4)
    while text[end + 4: end + 10] in ("VERTEX",):
        end = text.index("  0\n", end + 4)
    return (text[:start] + ent + text[end:]).encode("ascii")


# --------------------------------------------------------------------------- the corpus

def all_cases(mutation_seeds: int = 40) -> list[Case]:
    """Every named case, then ``mutation_seeds`` seeded mutations of each sample file (1-3 rounds)."""
    cases = list(_named())
    samples = SAMPLE_DXF + SAMPLE_SVG
    for seed in range(mutation_seeds):
        path = samples[seed % len(samples)]
        cases.append(mutated_sample(path, seed, rounds=1 + seed % 3))
    seen: set = set()
    return [c for c in cases if not (c.id in seen or seen.add(c.id))]


#: the cases the test suite runs through the CLI (fast, one of each kind of trouble)
SUBSET = (
    "dxf-truncated-0.5", "dxf-byteflip-0", "dxf-binary-garbage", "dxf-empty", "folder-empty", "dxf-number-space",
    "dxf-coord-nan", "dxf-coord-inf", "dxf-huge-1e9", "dxf-tiny-1e-9", "dxf-two-point-contour",
    "dxf-zero-area-collinear", "dxf-duplicate-vertices", "dxf-bowtie", "dxf-hole-crossing-outline",
    "dxf-open-chain-beside-part", "part-larger-than-sheet", "dxf-unknown-insunits", "svg-billion-laughs",
    "svg-quadratic-blowup", "svg-external-entity", "svg-nested-groups-5000", "dxf-block-self-insert",
    "svg-truncated", "dxf-circle-without-center", "mut-hook-3-duplicate_span", "svg-transform-nan",
    "dxf-blocks-nested-40", "dxf-sheet-1e9",
)


def subset() -> list[Case]:
    by_id = {c.id: c for c in _named()}
    return [by_id[i] for i in SUBSET]


def case(case_id: str) -> Case:
    """One case of :func:`all_cases` by id."""
    return next(c for c in all_cases() if c.id == case_id)


# --------------------------------------------------------------------------- hypothesis strategies

def strategies():
    """Hypothesis strategies: ``sample_bytes`` (a sample file and its bytes), ``mutated`` (bytes after
    1-4 mutations, with the suffix), and ``polygon_dxf`` (a DXF of a random, possibly degenerate ring)."""
    from hypothesis import strategies as st

    samples = SAMPLE_DXF + SAMPLE_SVG
    sample = st.sampled_from(samples)

    @st.composite
    def mutated(draw):
        path = draw(sample)
        seed = draw(st.integers(0, 2**32 - 1))
        rounds = draw(st.integers(1, 4))
        data, names = mutate(path.read_bytes(), seed, rounds)
        return path.suffix, data, names

    coord = st.one_of(st.floats(-1e3, 1e3, allow_nan=False), st.sampled_from([0.0, 1e9, -1e9, 1e-9, 5.0]),
                      st.sampled_from(["nan", "inf", "-inf", "1.0E 20"]))

    @st.composite
    def polygon_dxf(draw):
        pts = draw(st.lists(st.tuples(coord, coord), min_size=0, max_size=8))
        closed = draw(st.booleans())
        return ".dxf", dxf_text(dxf_polyline(pts, closed=closed)), [f"{len(pts)} points, closed={closed}"]

    return {"mutated": mutated(), "polygon_dxf": polygon_dxf()}


# --------------------------------------------------------------------------- running a case through the CLI

@dataclass
class Run:
    """One ``polyplace`` subprocess: exit code, output, wall time, peak memory (ru_maxrss of the child)."""

    args: list
    returncode: int | None
    stdout: str
    stderr: str
    seconds: float
    maxrss_mb: float
    timed_out: bool


def _limits(mem_mb: int):
    def preexec():
        import resource

        resource.setrlimit(resource.RLIMIT_AS, (mem_mb * 2**20, mem_mb * 2**20))
        resource.setrlimit(resource.RLIMIT_CORE, (0, 0))

    return preexec


def polyplace_argv() -> list[str]:
    import sys

    return [sys.executable, "-c", "from polyplace_cli.cli import main; main()"]


#: a tiny parent for the measured process: Linux carries a process's peak RSS across fork and
#: exec, so a child forked straight from a large pytest worker reports the worker's size. The
#: reaper (small once exec'd) forks the real child, waits for it with wait4 and writes that
#: child's own peak to the file named by POLYPLACE_MAXRSS_FILE, then exits as the child did.
_REAPER = """
import os, signal, sys
pid = os.fork()
if pid == 0:
    os.execv(sys.argv[1], sys.argv[1:])
_, status, ru = os.wait4(pid, 0)
with open(os.environ["POLYPLACE_MAXRSS_FILE"], "w") as f:
    f.write(str(ru.ru_maxrss))
if os.WIFSIGNALED(status):
    signal.signal(os.WTERMSIG(status), signal.SIG_DFL)
    os.kill(os.getpid(), os.WTERMSIG(status))
sys.exit(os.waitstatus_to_exitcode(status))
"""


def run_cli(args: list[str], timeout: float, mem_mb: int = 3072, cwd: Path | None = None,
            env: dict | None = None) -> Run:
    """Run ``polyplace ARGS`` with an address-space limit; kill it (and say so) after ``timeout`` s.

    The child is reaped with ``os.wait4`` so its own peak RSS is measured, not the largest of all
    children so far.

    The clock starts after this process's own kernel compilations end: the fork waits for them
    (``warming``'s at-fork hook, which ``subprocess`` runs for a ``preexec_fn``), so a compile
    started by an earlier in-process test was counted as the child's time. Regression (CI,
    2026-12-23, a cold numba cache): an 8 s nest reported 7.9 s and was timed at 16.3 s.
    """
    import os
    import signal
    import subprocess
    import tempfile
    import time

    import sys

    rss_file = tempfile.NamedTemporaryFile(delete=False)
    rss_file.close()
    env = {**os.environ, "PYTHONDONTWRITEBYTECODE": "1", "POLYPLACE_STRICT": "1", **(env or {}),
           "POLYPLACE_MAXRSS_FILE": rss_file.name}
    from polyplace_cli import warming

    warming.join_all()
    with tempfile.TemporaryFile() as out, tempfile.TemporaryFile() as err:
        t0 = time.monotonic()
        argv = [sys.executable, "-c", _REAPER] + polyplace_argv() + list(args)
        proc = subprocess.Popen(argv, stdout=out, stderr=err, stdin=subprocess.DEVNULL,
                                preexec_fn=_limits(mem_mb), cwd=cwd, env=env, start_new_session=True)
        timed_out = False
        status = rusage = None
        while True:
            pid, status, rusage = os.wait4(proc.pid, os.WNOHANG)
            if pid:
                break
            if time.monotonic() - t0 > timeout:
                timed_out = True
                os.killpg(proc.pid, signal.SIGKILL)
                _, status, rusage = os.wait4(proc.pid, 0)
                break
            time.sleep(0.02)
        seconds = time.monotonic() - t0
        proc.returncode = os.waitstatus_to_exitcode(status)
        out.seek(0)
        err.seek(0)
        try:
            peak_kb = float(Path(rss_file.name).read_text() or rusage.ru_maxrss)
        except (OSError, ValueError):
            peak_kb = float(rusage.ru_maxrss)  # killed before the reaper could say
        finally:
            os.unlink(rss_file.name)
        return Run(list(args), None if timed_out else proc.returncode, out.read().decode("utf-8", "replace"),
                   err.read().decode("utf-8", "replace"), seconds, peak_kb / 1024.0, timed_out)


#: verdicts that are fine: "rejected" (exit 2, one line naming the file), "warned", "read";
#: "rejected, noisy": exit 2 naming the file, but other lines (library logging, numpy warnings) on stderr too
#: verdicts that are misbehaviour (the goal is none)
BAD = ("hang", "crash", "traceback", "internal error", "bad message", "silent", "leaked secret", "wrote on error",
       "check failed")


def verdict(case: Case, command: str, run: Run, root: Path, out_dir: Path | None = None) -> tuple[str, str]:
    """(verdict, detail) of one run: "rejected", "warned", "read" (clean) or one of :data:`BAD`."""
    import json

    text = run.stdout + run.stderr
    if case.secret and SECRET_MARKER in text:
        return "leaked secret", "the secret file's content was printed"
    if case.secret and out_dir is not None and out_dir.exists():
        for f in out_dir.rglob("*"):
            if f.is_file() and SECRET_MARKER.encode() in f.read_bytes():
                return "leaked secret", f"{f.name} holds the secret file's content"
    if run.timed_out:
        return "hang", f"killed after {run.seconds:.0f} s"
    if run.returncode is None or run.returncode < 0:
        return "crash", f"signal {-run.returncode if run.returncode else '?'}"
    if "Traceback (most recent call last)" in run.stderr:
        return "traceback", run.stderr.strip().splitlines()[-1][:200]
    if run.returncode == 3:
        return "internal error", run.stderr.strip()[:300]
    if run.returncode == 2:
        lines = [ln for ln in run.stderr.strip().splitlines() if ln.strip()]
        errors = [ln for ln in lines if ln.startswith("polyplace: error:")]
        names = {Path(rel.rstrip("/")).name for rel in case.files} | {Path(case.target).name}
        if command == "nest":  # a sheet too small for the part names the part; a part too big, the sheet
            names |= {case.part} if case.role == "sheet" else {Path(case.sheet).name}
        if len(errors) != 1:
            return "bad message", run.stderr.strip()[-300:]
        if not any(n and n in errors[0] for n in names):
            return "bad message", f"names no file: {errors[0][:300]}"
        if out_dir is not None and out_dir.exists() and any(out_dir.iterdir()):
            return "wrote on error", ", ".join(sorted(p.name for p in out_dir.iterdir()))
        if len(lines) > 1:
            noise = [ln for ln in lines if ln is not errors[0]]
            return "rejected, noisy", f"{len(noise)} other line(s) on stderr, e.g. {noise[0][:160]!r}"
        return "rejected", errors[0][:300]
    if run.returncode not in (0, 1):
        return "bad message", f"exit {run.returncode}: {run.stderr.strip()[:200]}"
    if command == "inspect":
        try:
            doc = json.loads(run.stdout)
        except ValueError:
            return "bad message", "inspect --json printed no JSON"
        warned = any(f.get("warnings") or f.get("repairs") for f in doc.get("files", []))
        if warned:
            return "warned", "; ".join(w for f in doc["files"] for w in f["warnings"])[:300]
        if case.expect in ("reject", "warn"):
            return "silent", "read without a word: " + json.dumps(
                [{k: f.get(k) for k in ("parts", "sheets")} for f in doc["files"]])[:300]
        return "read", ""
    return "read", f"exit {run.returncode}"


def run_case(case: Case, base: Path, commands=("inspect", "nest"), mem_mb: int = 3072,
             check: bool = False) -> list[dict]:
    """Run ``case`` through ``inspect --json`` and ``nest --evaluations 0``; one record per command."""
    root = case.materialize(base)
    records = []
    for command in commands:
        out_dir = None
        if command == "inspect":
            args = ["inspect", str(root / case.target), "--json"]
        else:
            out_dir = root / "_out"
            args = ["nest", *case.nest_args(root), "--evaluations", "0", "--out", str(out_dir), "--json"]
        run = run_cli(args, case.timeout, mem_mb=mem_mb)
        v, detail = verdict(case, command, run, root, out_dir)
        if command == "nest" and v == "read" and check:
            chk = run_cli(["check", str(out_dir / "layout.json")], case.timeout, mem_mb=mem_mb)
            if chk.returncode != 0:
                v, detail = "check failed", (chk.stdout + chk.stderr).strip()[:300]
        records.append({"case": case.id, "command": command, "expect": case.expect, "verdict": v,
                        "detail": detail, "exit": run.returncode, "seconds": round(run.seconds, 3),
                        "maxrss_mb": round(run.maxrss_mb, 1), "note": case.note})
    return records


# --------------------------------------------------------------------------- instances for the overlap runs

def random_polygon(rng: random.Random, n: int, r: float) -> list:
    """A star-shaped simple polygon of ``n`` vertices within radius ``r`` of the origin."""
    # jittered even angles: every gap < pi, so the origin sees every edge and the ring is simple
    angles = [2 * math.pi * (i + rng.uniform(0, 0.4)) / n for i in range(n)]
    pts = []
    for a in angles:
        rr = r * rng.uniform(0.35, 1.0)
        pts.append((round(rr * math.cos(a), 3), round(rr * math.sin(a), 3)))
    return pts


def _seg_dist(a, b) -> float:
    """Distance from the origin to the segment ab."""
    (ax, ay), (bx, by) = a, b
    dx, dy = bx - ax, by - ay
    t = max(0.0, min(1.0, -(ax * dx + ay * dy) / (dx * dx + dy * dy or 1.0)))
    return math.hypot(ax + t * dx, ay + t * dy)


def random_part_dxf(path: Path, rng: random.Random, hole: bool = False) -> Path:
    """A DXF (mm) of one random star-shaped part, sometimes with a circular hole at its centre."""
    import ezdxf

    doc = ezdxf.new("R2000", setup=False)
    doc.header["$INSUNITS"] = 4
    msp = doc.modelspace()
    kind = rng.random()
    r = rng.uniform(8, 40)
    if kind < 0.25:
        w, h = rng.uniform(5, 60), rng.uniform(5, 60)
        msp.add_lwpolyline([(0, 0), (w, 0), (w, h), (0, h)], close=True)
        if hole and min(w, h) > 12:
            msp.add_circle((w / 2, h / 2), min(w, h) / 4)
    else:
        pts = random_polygon(rng, rng.randrange(3, 14), r)
        msp.add_lwpolyline(pts, close=True)
        if hole:  # a hole well inside: 60 % of the distance from the centre to the nearest edge
            msp.add_circle((0, 0), 0.6 * min(_seg_dist(pts[k - 1], pts[k]) for k in range(len(pts))))
    doc.saveas(path)
    return path


def random_instance(folder: Path, seed: int, n_types: int) -> list[str]:
    """``n_types`` random part files in ``folder``, each with a quantity 1-3; returns the PARTS arguments."""
    rng = random.Random(seed)
    folder.mkdir(parents=True, exist_ok=True)
    out = []
    for k in range(n_types):
        p = random_part_dxf(folder / f"p{k:02d}.dxf", rng, hole=rng.random() < 0.3)
        out.append(f"{p}:{rng.randrange(1, 4)}")
    return out


def nest_instances(tmp: Path, n_random: int = 12):
    """(name, SHEET, PARTS, options, spacing) of the nests whose layouts must check clean."""
    parts = str(SAMPLES / "parts")
    sheet = str(SAMPLES / "sheet.dxf")
    yield "samples", sheet, [parts], ["--evaluations", "0"], 0.0
    yield "samples-spacing", sheet, [parts], ["--evaluations", "0", "--spacing", "2.5", "--margin", "5"], 2.5
    yield "samples-any-mirror", sheet, [parts], ["--evaluations", "0", "--rotations", "any", "--mirror",
                                                 "--spacing", "1"], 1.0
    yield "samples-x3-rect", "700x500", [f"{parts}/{n}:3" for n in ("bracket.dxf", "washer.dxf", "star.dxf",
                                                                     "hook.dxf")], ["--evaluations", "0"], 0.0
    yield "samples-strip-spacing", "strip:300", [parts], ["--evaluations", "300", "--spacing", "5"], 5.0
    for seed in range(n_random):
        folder = tmp / f"rand{seed}"
        ps = random_instance(folder, seed, 3 + seed % 8)
        spacing = (0.0, 1.0, 2.5)[seed % 3]
        sheet_arg = ("400x300", "strip:200", "250x250")[seed % 3]
        # 0: the constructive pass alone; else a budget past it (a smaller one would end the pass early)
        opts = ["--evaluations", str(400 * (seed % 4)), "--seed", str(seed), "--rotations", ("4", "0,180", "8")[seed % 3]]
        if spacing:
            opts += ["--spacing", str(spacing), "--margin", str(spacing / 2)]
        if seed % 4 == 3:
            opts += ["--mirror"]
        yield f"random-{seed}", sheet_arg, ps, opts, spacing
