"""Every real file in ../shared/data/real-files loads into the parts a person sees, or fails saying why.

Pinned per file: parts, holes (of the outline as drawn; the nesting polygon
may split a hole narrower than twice the chord tolerance) and the true area
in the file's units. Where the pins differ from MANIFEST.md's quick loader,
the reason is in the case's comment (the manifest is a guide, not a verdict).
"""

from __future__ import annotations

import pytest

from conftest import REAL_FILES, need_shared
from polyplace_cli.errors import GeometryError, InputError
from polyplace_cli.io import read_file


def ok(name, parts, holes, area, why=""):
    return pytest.param(name, parts, holes, area, None, id=name)


def bad(name, error, match):
    return pytest.param(name, None, None, None, (error, match), id=name)


CASES = [
    ok("chris2048_alice_blade.svg", 4, 13, 10547.84216),
    ok("chris2048_filter_box.svg", 6, 3, 68747.69324),
    # a red sheet rectangle around twelve black gaskets: left out, twelve parts (the manifest kept it)
    ok("chris2048_gasket_parts.svg", 12, 0, 5023.816073),
    ok("chris2048_geartest_master.svg", 21, 34, 66464.51553),
    # one cover with a window and 13 screw holes (the manifest split the window off as parts)
    ok("chris2048_prusa_cover_front.svg", 1, 14, 83798.21805),
    # five registration circles in a frame of their own colours each: the frame is a part, not left out
    ok("chris2048_ring_test.svg", 1, 5, 739650.0254),
    ok("dns_20x20outer10x10hole.dxf", 1, 1, 300),
    ok("dns_Donut.dxf", 1, 1, 8466.800339),
    ok("dns_OneSquare.svg", 1, 0, 120.9999041),
    # a DeepNestSharp nest export: the plate on its own layer is left out as a sheet frame
    ok("dns_ReadMeExampleSmall.dxf", 15, 18, 67110.50102),
    bad("dns_TopsNestVert.dxf", GeometryError, r"no closed contour found; left out: 1 open chain.* from \("),
    ok("dns__1.dxf", 1, 1, 2185.840535),
    ok("dns_svg_18.svg", 1, 0, 254.0042529),
    # one part with 29 holes (the 30 polygons nest)
    ok("dns_svg_7.svg", 1, 29, 913.0580612),
    ok("ezdxf_AC1003_LINE_Example.dxf", 4, 1, 2.864324714),
    bad("ezdxf_Leica_Disto_S910.dxf", InputError, r"no closed contour found; left out: 11 POINT \(point\), 11 TEXT"),
    bad("ezdxf_POLI-ALL210_12.dxf", InputError, r"30 POLYLINE \(not in the XY plane\)"),
    bad("ezdxf_bin_dxf_r2000.dxf", InputError, r"nothing to read: left out: 1 TEXT \(text\)"),
    bad("ezdxf_circle_radius_le_0.dxf", InputError, r"2 CIRCLE \(zero radius\)"),
    ok("ezdxf_clockwise_arcs_hatch.dxf", 2, 0, 2820.47965721),
    # circles with inscribed squares touching at the corners: cutting both gives four pieces each
    ok("ezdxf_custom_blocks.dxf", 16, 0, 9.13195633),
    ok("ezdxf_dimension_in_nested_blocks.dxf", 8, 2, 11200),
    # junctions split the chains into faces (polygonize), not an outline around them
    ok("ezdxf_edgeminer_1_polylines.dxf", 16, 0, 13156.77046),
    ok("ezdxf_hatch_text_box_in_hole.dxf", 1, 1, 30354),
    ok("ezdxf_insert_bricscad_level_1.dxf", 6, 0, 144.3733353),
    ok("ezdxf_optimize_forms.dxf", 23, 17, 374721.9685),
    # a house front, not a parts file: every closed face is a part
    ok("ezdxf_recover01.dxf", 137, 20, 624251.4253),
    ok("freecad_bracket.dxf", 2, 0, 5030.848174),
    bad("koppi_gear.dxf", InputError, r"not a readable DXF file \(DXFStructureError: missing 'AcDbPolyline'"),
    ok("nostradomus_sliders_front_panel.svg", 1, 12, 4741.49562),
    # the bowl's ellipse crosses the support's outline: no reading of that is unambiguous
    bad("qcad_cat_food_bowl.dxf", GeometryError, r"ELLIPSE #B3 on layer 'Bowl' crosses .* at \(459\.607, 210\)"),
    # one plank carries a cut line across: two parts
    ok("qcad_dog_memorial.dxf", 4, 0, 24250),
    bad("qcad_telephone_stand.dxf", InputError, r"no closed contour found; left out: 6 XLINE"),
    ok("qcad_test.dxf", 8, 0, 17),
    ok("smartie_collector_back_panel.dxf", 1, 4, 61845.88147),
    # filled letters of a sign overlap: a hole may not cross its outline
    bad("smartie_name_sign.svg", GeometryError, r"<path> #19 crosses <path> #17 at \(65\.5222, 0\.185304\)"),
    # every contour is drawn twice: read once (the manifest found two parts)
    ok("smartie_sorted_smarties_cover.dxf", 1, 8, 68688),
    bad("thibauts_spline.dxf", GeometryError, r"no closed contour found; left out: 1 open chain.*SPLINE #"),
]


@pytest.mark.shared
@pytest.mark.parametrize("name, parts, holes, area, error", CASES)
def test_real_file(name, parts, holes, area, error):
    path = need_shared(REAL_FILES / name)
    if error is not None:
        kind, match = error
        with pytest.raises(kind, match=match) as err:
            read_file(path)
        assert name in str(err.value) and "\n" not in str(err.value)
        return
    fc = read_file(path)
    assert len(fc.parts) == parts
    assert sum(len(p.outline.holes) for p in fc.parts) == holes
    assert sum(p.area for p in fc.parts) == pytest.approx(area, rel=1e-6)
    for p in fc.parts:  # the nesting polygon contains the outline as drawn
        assert p.shape.to_shapely().buffer(1e-6 * max(1.0, p.shape.radius)).covers(p.outline.to_shapely())


@pytest.mark.shared
def test_every_real_file_is_pinned():
    names = {p.name for p in need_shared(REAL_FILES).iterdir() if p.suffix.lower() in (".dxf", ".svg")}
    assert names == {c.values[0] for c in CASES}
