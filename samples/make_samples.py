"""Make the sample sheet and parts of the README (run: python samples/make_samples.py).

samples/sheet.dxf        a 600 x 400 mm sheet with a round defect (r 30 mm)
samples/parts/
  bracket.dxf            L-bracket: rounded corners as LWPOLYLINE bulges, two holes
  flange.dxf             round flange: CIRCLE outline, six bolt holes, a 30 mm bore
  washer.dxf             a small washer that fits in the flange's bore
  star.dxf               a non-convex star outline
  plate_in.dxf           a plate drawn in inches ($INSUNITS = 1) with a slot
  hook.dxf               loose LINEs and ARCs (gaps of 1e-5 mm) with a hole, no polyline at all
  cam.dxf                a closed SPLINE outline with an ELLIPSE hole
  gasket.svg             an SVG in mm: rounded rectangle with round holes
"""

from __future__ import annotations

import math
from pathlib import Path

import ezdxf

HERE = Path(__file__).resolve().parent
PARTS = HERE / "parts"


def new_doc(insunits: int = 4):
    doc = ezdxf.new("R2000", setup=False)
    doc.header["$INSUNITS"] = insunits
    doc.header["$MEASUREMENT"] = 0 if insunits == 1 else 1
    doc.layers.add("CUT", color=7)
    return doc, doc.modelspace()


CUT = {"layer": "CUT"}


def sheet() -> None:
    doc, msp = new_doc()
    doc.layers.add("SHEET", color=8)
    msp.add_lwpolyline([(0, 0), (600, 0), (600, 400), (0, 400)], close=True, dxfattribs={"layer": "SHEET"})
    msp.add_circle((450, 250), 30, dxfattribs={"layer": "SHEET"})
    doc.saveas(HERE / "sheet.dxf")


def bracket() -> None:
    doc, msp = new_doc()
    b = math.tan(math.radians(90) / 4)  # bulge of a quarter circle
    # L-shape 120 x 80, arm width 30, outer corners rounded r = 10
    msp.add_lwpolyline([(10, 0, 0, 0, 0), (110, 0, 0, 0, b), (120, 10, 0, 0, 0), (120, 30, 0, 0, 0),
                        (30, 30, 0, 0, 0), (30, 70, 0, 0, b), (20, 80, 0, 0, 0), (10, 80, 0, 0, b),
                        (0, 70, 0, 0, 0), (0, 10, 0, 0, b)], format="xyseb", close=True, dxfattribs=CUT)
    msp.add_circle((100, 15), 6, dxfattribs=CUT)
    msp.add_circle((15, 60), 6, dxfattribs=CUT)
    doc.saveas(PARTS / "bracket.dxf")


def flange() -> None:
    doc, msp = new_doc()
    msp.add_circle((0, 0), 60, dxfattribs=CUT)
    msp.add_circle((0, 0), 15, dxfattribs=CUT)
    for k in range(6):
        a = math.radians(60 * k)
        msp.add_circle((45 * math.cos(a), 45 * math.sin(a)), 5, dxfattribs=CUT)
    doc.saveas(PARTS / "flange.dxf")


def washer() -> None:
    doc, msp = new_doc()
    msp.add_circle((0, 0), 12, dxfattribs=CUT)
    msp.add_circle((0, 0), 5, dxfattribs=CUT)
    doc.saveas(PARTS / "washer.dxf")


def star() -> None:
    doc, msp = new_doc()
    pts = []
    for k in range(10):
        r = 50 if k % 2 == 0 else 22
        a = math.radians(90 + 36 * k)
        pts.append((r * math.cos(a), r * math.sin(a)))
    msp.add_lwpolyline(pts, close=True, dxfattribs=CUT)
    doc.saveas(PARTS / "star.dxf")


def plate_in() -> None:
    doc, msp = new_doc(insunits=1)
    msp.add_lwpolyline([(0, 0), (4, 0), (4, 2.5), (0, 2.5)], close=True, dxfattribs=CUT)
    # a slot 2 in long, 0.5 in wide: two straight edges, two half circles
    msp.add_lwpolyline([(1, 1, 0, 0, 0), (3, 1, 0, 0, 1), (3, 1.5, 0, 0, 0), (1, 1.5, 0, 0, 1)],
                       format="xyseb", close=True, dxfattribs=CUT)
    doc.saveas(PARTS / "plate_in.dxf")


def hook() -> None:
    """A tab with a round top and a round hole, all loose LINEs and ARCs with small gaps."""
    doc, msp = new_doc()
    e = 1e-5  # the gaps CAD exports leave between pieces
    msp.add_line((0, 0), (60, 0), dxfattribs=CUT)
    msp.add_line((60, e), (60, 40), dxfattribs=CUT)
    msp.add_arc((30, 40), 30, 0, 180, dxfattribs=CUT)  # (60, 40) over the top to (0, 40)
    msp.add_line((0, 40 - e), (0, 0), dxfattribs=CUT)
    msp.add_arc((30, 40), 8, 0, 180, dxfattribs=CUT)  # the hole as two half circles
    msp.add_arc((30, 40 + e), 8, 180, 360, dxfattribs=CUT)
    doc.saveas(PARTS / "hook.dxf")


def cam() -> None:
    doc, msp = new_doc()
    pts = [(40 * math.cos(a) * (1 + 0.3 * math.cos(a)), 30 * math.sin(a))
           for a in (2 * math.pi * k / 12 for k in range(12))]
    msp.add_spline(pts + [pts[0]], dxfattribs=CUT).closed = False
    msp.add_ellipse((5, 0), major_axis=(10, 0), ratio=0.5, dxfattribs=CUT)
    doc.saveas(PARTS / "cam.dxf")


def gasket_svg() -> None:
    w, h, r = 90.0, 50.0, 8.0
    d = (f"M {r} 0 H {w - r} A {r} {r} 0 0 1 {w} {r} V {h - r} A {r} {r} 0 0 1 {w - r} {h} "
         f"H {r} A {r} {r} 0 0 1 0 {h - r} V {r} A {r} {r} 0 0 1 {r} 0 Z")
    holes = "\n".join(f'  <circle id="hole{k + 1}" cx="{x}" cy="{y}" r="5" fill="none" stroke="#000"/>'
                      for k, (x, y) in enumerate([(15, 25), (45, 25), (75, 25)]))
    text = f"""<?xml version="1.0" encoding="UTF-8"?>
<svg xmlns="http://www.w3.org/2000/svg" width="100mm" height="60mm" viewBox="0 0 100 60">
 <g id="gasket" transform="translate(5 5)">
  <path id="outline" d="{d}" fill="none" stroke="#000"/>
{holes}
 </g>
</svg>
"""
    (PARTS / "gasket.svg").write_text(text)


def main() -> None:
    PARTS.mkdir(parents=True, exist_ok=True)
    sheet()
    for make in (bracket, flange, washer, star, plate_in, hook, cam, gasket_svg):
        make()


if __name__ == "__main__":
    main()
