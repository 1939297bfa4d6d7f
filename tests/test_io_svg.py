"""SVG reading: transforms, viewBox, <use>, what is skipped, the y-up frame, XML safety."""

from __future__ import annotations

import math

import pytest

from polyplace_cli.errors import InputError
from polyplace_cli.io import read_file, read_parts

HEAD = '<svg xmlns="http://www.w3.org/2000/svg" xmlns:xlink="http://www.w3.org/1999/xlink" ' \
       'width="200mm" height="100mm" viewBox="0 0 200 100">'


def svg(tmp_path, body, head=HEAD, name="t.svg"):
    p = tmp_path / name
    p.write_text(f'<?xml version="1.0"?>\n{head}\n{body}\n</svg>\n')
    return p


def test_y_is_flipped_about_the_page(tmp_path):
    """A square drawn at the top-left of the page (SVG y down) is at the top-left in the y-up frame."""
    [p] = read_parts(svg(tmp_path, '<rect x="10" y="5" width="20" height="10" stroke="#000" fill="none"/>'))
    assert p.shape.bounds == pytest.approx((10, 85, 30, 95), abs=1e-9)
    assert p.native.units == "mm"


def test_transforms_groups_and_use(tmp_path):
    body = """
    <defs><rect id="sq" width="10" height="10"/></defs>
    <g transform="translate(100 50)"><g transform="rotate(45)">
      <rect x="-5" y="-10" width="10" height="20" stroke="#000" fill="none"/></g></g>
    <use xlink:href="#sq" transform="translate(150 20) scale(2)"/>
    """
    parts = read_parts(svg(tmp_path, body))
    areas = sorted(round(p.area, 6) for p in parts)
    assert areas == [200.0, 400.0]
    rot = next(p for p in parts if round(p.area) == 200)
    b = rot.shape.bounds
    assert ((b[0] + b[2]) / 2, (b[1] + b[3]) / 2) == pytest.approx((100, 50), abs=1e-9)
    assert b[2] - b[0] == pytest.approx(30 / math.sqrt(2), abs=1e-9)


def test_arcs_under_skew_stay_exact(tmp_path):
    """A circle under a non-uniform scale and rotation is an exact ellipse (conjugate diameters)."""
    body = '<g transform="rotate(30) scale(2 1)"><circle cx="40" cy="20" r="10" stroke="#000" fill="none"/></g>'
    [p] = read_parts(svg(tmp_path, body))
    assert p.area == pytest.approx(math.pi * 20 * 10, rel=1e-5)
    assert {s.dxftype for s in p.native.entities} == {"ELLIPSE"}
    body = '<path d="M 10 10 A 20 20 0 0 1 50 10 Z" stroke="#000" fill="none"/>'
    [h] = read_parts(svg(tmp_path, body, name="half.svg"))
    assert h.area == pytest.approx(math.pi * 400 / 2, rel=1e-5)
    assert h.native.entities[0].dxftype == "LWPOLYLINE" and abs(h.native.entities[0].points[0][4]) == pytest.approx(1)


def test_path_with_hole_and_bezier(tmp_path):
    body = ('<path d="M 0 0 H 100 V 60 H 0 Z M 20 20 C 20 10 40 10 40 20 C 40 30 20 30 20 20 Z" '
            'stroke="#000" fill="none" fill-rule="evenodd"/>')
    [p] = read_parts(svg(tmp_path, body))
    assert len(p.shape.holes) == 1
    assert {s.dxftype for s in p.native.entities} == {"LWPOLYLINE", "SPLINE"}


def test_hidden_defs_clip_and_text_are_skipped_and_reported(tmp_path):
    body = """
    <defs><rect id="r" width="5" height="5"/></defs>
    <clipPath id="c"><rect width="50" height="50"/></clipPath>
    <rect x="0" y="0" width="10" height="10" stroke="#000" fill="none"/>
    <rect x="20" y="0" width="10" height="10" style="display:none" stroke="#000"/>
    <g visibility="hidden"><circle cx="50" cy="50" r="3" stroke="#000"/></g>
    <text x="5" y="50">label</text>
    <rect x="40" y="0" width="10" height="10" fill="none" stroke="none"/>
    """
    fc = read_file(svg(tmp_path, body))
    assert len(fc.parts) == 1
    got = {(s.what, s.why): s.count for s in fc.report.skipped}
    assert got[("rect", "inside <defs>")] == 1 and got[("rect", "clip path")] == 1
    assert got[("rect", "hidden")] == 1 and got[("circle", "hidden")] == 1
    assert got[("text", "text")] == 1 and got[("rect", "no fill, no stroke")] == 1


def test_sheet_frame_in_its_own_colour(tmp_path):
    body = """
    <rect x="1" y="1" width="198" height="98" stroke="#ff0000" fill="none"/>
    <rect x="10" y="10" width="20" height="20" stroke="#000000" fill="none"/>
    <circle cx="60" cy="50" r="10" stroke="#000000" fill="none"/>
    """
    path = svg(tmp_path, body)
    fc = read_file(path)
    assert len(fc.parts) == 2
    assert any("sheet frame" in w and "#ff0000" in w for w in fc.report.repairs)
    [kept] = read_parts(path, sheet_frame="keep")
    assert len(kept.shape.holes) == 2


def test_unitless_file_warns_with_the_dpi(tmp_path):
    head = '<svg xmlns="http://www.w3.org/2000/svg" width="4322.8345" height="2161.4172">'
    fc = read_file(svg(tmp_path, '<rect width="10" height="10" stroke="#000"/>', head=head), svg_dpi=96)
    w = next(w for w in fc.report.warnings if "dpi" in w)
    assert "assumed 96 dpi" in w and "1220 x 610 mm at 90 dpi" in w


BOMB = """<?xml version="1.0"?>
<!DOCTYPE svg [
 <!ENTITY a "aaaaaaaaaa">
 <!ENTITY b "&a;&a;&a;&a;&a;&a;&a;&a;&a;&a;">
 <!ENTITY c "&b;&b;&b;&b;&b;&b;&b;&b;&b;&b;">
]>
<svg xmlns="http://www.w3.org/2000/svg"><text>&c;</text></svg>
"""

EXTERNAL = """<?xml version="1.0"?>
<!DOCTYPE svg [ <!ENTITY x SYSTEM "file:///etc/passwd"> ]>
<svg xmlns="http://www.w3.org/2000/svg"><text>&x;</text></svg>
"""

ILLUSTRATOR = """<?xml version="1.0"?>
<!DOCTYPE svg [ <!ENTITY ns_svg "http://www.w3.org/2000/svg"> ]>
<svg xmlns="&ns_svg;" width="100mm" height="100mm" viewBox="0 0 100 100">
<rect width="10" height="10" stroke="#000" fill="none"/></svg>
"""


@pytest.mark.parametrize("text, match", [
    pytest.param(BOMB, "expands other entities", id="billion laughs"),
    pytest.param(EXTERNAL, "external entity", id="external entity"),
])
def test_unsafe_xml_is_refused(tmp_path, text, match):
    p = tmp_path / "bad.svg"
    p.write_text(text)
    with pytest.raises(InputError, match=match):
        read_parts(p)


def test_simple_text_entities_are_fine(tmp_path):
    p = tmp_path / "ai.svg"
    p.write_text(ILLUSTRATOR)
    [part] = read_parts(p)
    assert part.area == pytest.approx(100)


def test_not_xml(tmp_path):
    p = tmp_path / "x.svg"
    p.write_text("<svg><g></svg>")
    with pytest.raises(InputError, match="not well-formed"):
        read_parts(p)


# -- regression cases from the adversarial corpus (tests/corpus.py) -------------------------------

def test_deep_nesting_is_refused(tmp_path):
    body = '<g>' * 5000 + '<rect width="1" height="1" stroke="#000"/>' + '</g>' * 5000
    with pytest.raises(InputError, match="nested more than 256 deep"):
        read_parts(svg(tmp_path, body))


def test_use_fanout_is_bounded(tmp_path):
    defs = ['<rect id="l0" width="1" height="1" stroke="#000"/>']
    for k in range(1, 9):
        defs.append(f'<g id="l{k}">' + "".join(f'<use xlink:href="#l{k - 1}" x="{i}"/>' for i in range(10)) + "</g>")
    body = "<defs>" + "".join(defs) + '</defs><use xlink:href="#l8"/>'
    import time

    t0 = time.monotonic()
    with pytest.raises(InputError, match="more than 1000000 elements once <use> references are expanded"):
        read_parts(svg(tmp_path, body))
    assert time.monotonic() - t0 < 10


def test_a_non_finite_transform_is_refused(tmp_path):
    body = '<rect id="r1" width="10" height="10" stroke="#000" transform="scale(nan)"/>'
    with pytest.raises(InputError, match=r"<rect id='r1'> transform='scale\(nan\)' is not finite"):
        read_parts(svg(tmp_path, body))
