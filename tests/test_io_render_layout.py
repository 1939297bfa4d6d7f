"""The layout picture (render.layout): an SVG always, a PNG with matplotlib."""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET

import pytest

from polyplace_cli.geometry import Shape
from polyplace_cli.model import Layout, Part, Placement, Sheet, SheetLayout
from polyplace_cli.render.layout import layout_png, layout_svg, part_colour


def _layout():
    sq = Shape.rectangle(0, 0, 10, 10)
    a = Part(name="sq", source="sq.dxf", shape=sq, area=100.0, outline=sq)
    b = Part(name="tri", source="tri.dxf", shape=Shape([[0, 0], [20, 0], [0, 20]]), area=200.0)
    s1 = SheetLayout(1, Sheet.parse_spec("100x50"), [Placement(a, 1, 5, 5), Placement(b, 1, 40, 5, math.pi / 2)])
    s2 = SheetLayout(2, Sheet.parse_spec("100x50"), [Placement(a, 2, 0, 0)])
    return Layout(units="mm", sheets=[s1, s2, SheetLayout(3, Sheet.parse_spec("100x50"), [])])


def test_svg_draws_every_used_sheet_and_placement():
    text = layout_svg(_layout())
    root = ET.fromstring(text)
    ns = "{http://www.w3.org/2000/svg}"
    sheets = root.findall(f"{ns}g")
    assert [g.get("id") for g in sheets] == ["sheet-1", "sheet-2"]  # the empty sheet is not drawn
    assert len(sheets[0].findall(f"{ns}path")) == 3 and len(sheets[1].findall(f"{ns}path")) == 2
    assert "sq #1" in text and "tri #1" in text and part_colour("sq") in text
    assert part_colour("sq") == part_colour("sq") != part_colour("tri")


def test_png(tmp_path):
    pytest.importorskip("matplotlib")
    out = layout_png(_layout(), tmp_path / "layout.png", dpi=40)
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
