"""Units: names, factors, where a file's units come from, implausible sizes."""

from __future__ import annotations

import ezdxf
import pytest

from polyplace_cli.errors import UnitsError
from polyplace_cli.io import factor, normalize_units, read_file
from polyplace_cli.io.units import extent_warning

HEADERLESS = "\n".join(
    ["0", "SECTION", "2", "ENTITIES"]
    + [t for a, b in [((0, 0), (10, 0)), ((10, 0), (10, 5)), ((10, 5), (0, 5)), ((0, 5), (0, 0))]
       for t in ("0", "LINE", "8", "0", "10", str(a[0]), "20", str(a[1]), "11", str(b[0]), "21", str(b[1]))]
    + ["0", "ENDSEC", "0", "EOF", ""]
)


def test_names_and_factors():
    assert normalize_units("Inches") == "in" and normalize_units("millimetre") == "mm"
    assert factor("in", "mm") == pytest.approx(25.4) and factor("mm", "cm") == pytest.approx(0.1)
    with pytest.raises(UnitsError, match="unknown units 'furlong'"):
        normalize_units("furlong")


def _dxf(tmp_path, insunits, name="u.dxf"):
    doc = ezdxf.new("R2000")
    doc.modelspace().add_lwpolyline([(0, 0), (10, 0), (10, 5), (0, 5)], close=True)
    if insunits is not None:
        doc.header["$INSUNITS"] = insunits
    p = tmp_path / name
    doc.saveas(p)
    return p


@pytest.mark.parametrize("code, units, area_mm2", [
    pytest.param(4, "mm", 50.0, id="mm"),
    pytest.param(5, "cm", 5000.0, id="cm"),
    pytest.param(1, "in", 50 * 25.4**2, id="inch"),
])
def test_dxf_units_matrix(tmp_path, code, units, area_mm2):
    fc = read_file(_dxf(tmp_path, code), target_units="mm")
    assert (fc.report.units, fc.report.units_source) == (units, "$INSUNITS")
    [p] = fc.parts
    assert p.area == pytest.approx(area_mm2) and p.unit_scale == pytest.approx(factor(units, "mm"))
    assert p.shape.bounds[2] == pytest.approx(10 * factor(units, "mm"))
    assert p.native.units == units


def test_unitless_dxf_falls_back(tmp_path):
    path = _dxf(tmp_path, 0)
    fc = read_file(path)
    assert (fc.report.units, fc.report.units_source) == ("mm", "assumed")
    assert any("$INSUNITS = 0 (unitless); assumed mm" in w for w in fc.report.warnings)
    fc = read_file(path, units="in")
    assert (fc.report.units, fc.report.units_source) == ("in", "--units")


def test_headerless_dxf_is_not_meters(tmp_path):
    """ezdxf invents $INSUNITS = 6 for a file without a header: only the file's own bytes count."""
    p = tmp_path / "bare.dxf"
    p.write_text(HEADERLESS)
    assert ezdxf.readfile(p).header.get("$INSUNITS") == 6
    fc = read_file(p)
    assert (fc.report.units, fc.report.units_source) == ("mm", "assumed")
    assert fc.parts[0].area == pytest.approx(50)


def test_declared_units_win_over_the_option(tmp_path):
    fc = read_file(_dxf(tmp_path, 4), units="in")
    assert fc.report.units == "mm" and any("--units in ignored" in w for w in fc.report.warnings)


def test_implausible_size_warns_with_alternatives():
    w = extent_warning(20000, "mm")
    assert "over 10 m" in w and "2000 mm if drawn in cm" not in w
    w = extent_warning(58.3, "m")
    assert "58.3 mm if drawn in mm" in w
    assert extent_warning(0.05, "mm").startswith("the drawing is 0.05 mm across (under 0.1 mm)")
    assert extent_warning(300, "mm") is None


SVG = """<svg xmlns="http://www.w3.org/2000/svg" {size}>
<rect x="10" y="10" width="40" height="20" fill="none" stroke="#000"/></svg>"""


@pytest.mark.parametrize("size, dpi, units, width_mm, source", [
    pytest.param('width="100mm" height="50mm" viewBox="0 0 200 100"', 96, None, 20.0, "svg width", id="mm+viewBox"),
    pytest.param('width="4in" height="2in" viewBox="0 0 100 50"', 72, None, 40 * 101.6 / 100, "svg width",
                 id="in, dpi irrelevant"),
    pytest.param('width="400px" height="200px"', 96, None, 40 * 25.4 / 96, "assumed", id="px at 96"),
    pytest.param('width="400" height="200"', 90, None, 40 * 25.4 / 90, "assumed", id="unitless at 90"),
    pytest.param('width="400" height="200"', 96, "mm", 40.0, "--units", id="unitless as mm"),
])
def test_svg_units_matrix(tmp_path, size, dpi, units, width_mm, source):
    p = tmp_path / "u.svg"
    p.write_text(SVG.format(size=size))
    fc = read_file(p, svg_dpi=dpi, units=units)
    assert fc.report.units_source == source
    [part] = fc.parts
    b = part.shape.bounds
    assert b[2] - b[0] == pytest.approx(width_mm, rel=1e-9)
    if source == "assumed":
        assert any(f"assumed {dpi} dpi" in w for w in fc.report.warnings)


def test_svg_physical_width_wins_over_the_option(tmp_path):
    p = tmp_path / "mm.svg"
    p.write_text(SVG.format(size='width="100mm" height="50mm" viewBox="0 0 100 50"'))
    fc = read_file(p, units="in")
    assert fc.report.units_source == "svg width" and any("--units in ignored" in w for w in fc.report.warnings)
    assert fc.parts[0].shape.bounds[2] == pytest.approx(50)
