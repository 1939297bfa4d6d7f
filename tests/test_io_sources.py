"""Naming what to read: ``file:N`` counts, folders, the suffix registry."""

from __future__ import annotations

from pathlib import Path

import ezdxf
import pytest

from polyplace_cli.errors import InputError
from polyplace_cli.io import READERS, expand_sources, parse_source_spec, read_parts


@pytest.mark.parametrize("text, path, count", [
    pytest.param("bracket.dxf:12", "bracket.dxf", 12, id="count"),
    pytest.param("bracket.dxf", "bracket.dxf", 1, id="no count"),
    pytest.param("C:/parts/a.dxf", "C:/parts/a.dxf", 1, id="drive letter"),
    pytest.param("C:\\parts\\a.dxf:3", "C:\\parts\\a.dxf", 3, id="drive letter and count"),
    pytest.param("dir/x.svg:007", "dir/x.svg", 7, id="leading zeros"),
])
def test_parse_source_spec(text, path, count):
    assert parse_source_spec(text) == (Path(path), count)


def test_zero_copies_and_real_names_with_colons(tmp_path):
    with pytest.raises(InputError, match="at least 1"):
        parse_source_spec("a.dxf:0")
    odd = tmp_path / "a.dxf:2"
    odd.write_text("")
    assert parse_source_spec(str(odd)) == (odd, 1)  # the file exists under that very name


def _part(path: Path) -> Path:
    doc = ezdxf.new("R2000")
    doc.header["$INSUNITS"] = 4
    doc.modelspace().add_circle((0, 0), 5)
    doc.saveas(path)
    return path


def test_folders_expand_sorted_and_counts_carry(tmp_path):
    for name in ("b.dxf", "a.DXF", "c.svg", "notes.txt"):
        (tmp_path / name).write_text("")
    got = expand_sources([str(tmp_path) + ":2", "x.dxf:3"])
    assert got == [f"{tmp_path / 'a.DXF'}:2", f"{tmp_path / 'b.dxf'}:2", f"{tmp_path / 'c.svg'}:2", "x.dxf:3"]
    empty = tmp_path / "empty"
    empty.mkdir()
    with pytest.raises(InputError, match="holds no .dxf or .svg"):
        expand_sources([str(empty)])


def test_quantity_reaches_the_parts(tmp_path):
    p = _part(tmp_path / "disc.dxf")
    [part] = read_parts(f"{p}:5")
    assert part.quantity == 5 and part.source == str(p) and part.name == "disc"


def test_registry_lists_the_formats():
    assert set(READERS) == {".dxf", ".svg", ".json"}
