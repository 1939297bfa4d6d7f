"""Benchmark instances (jagua-rs / sparrow JSON): exact items, the strip, bins with defect zones."""

from __future__ import annotations

import json

import pytest

from conftest import INSTANCES, need_shared
from polyplace_cli.errors import InputError
from polyplace_cli.io import read_file, read_parts, read_sheets
from polyplace_cli.model import RotationKind, SheetKind


def test_items_are_exact_parts(tmp_path):
    doc = {"name": "t", "strip_height": 10.0, "items": [
        {"id": 0, "demand": 3, "allowed_orientations": [0.0, 180.0],
         "shape": {"type": "simple_polygon", "data": [[0, 0], [4, 0], [4, 1], [0, 1], [0, 0]]}},
        {"id": 7, "demand": 1, "shape": {"type": "simple_polygon", "data": [[0, 0], [3, 0], [0, 3]]}},
    ]}
    p = tmp_path / "t.json"
    p.write_text(json.dumps(doc))
    a, b = read_parts(p)
    assert (a.name, a.quantity, a.area, a.shape.vertex_count) == ("item0", 3, 4.0, 4)
    assert a.rotations.kind is RotationKind.DISCRETE and a.rotations.angles_deg == (0.0, 180.0)
    assert b.name == "item7" and b.rotations.kind is RotationKind.CONTINUOUS
    assert b.shape.bounds == (0.0, 0.0, 3.0, 3.0) and b.unit_scale == 1.0
    [strip] = read_sheets(p)
    assert strip.kind is SheetKind.STRIP and strip.strip_height == 10.0
    assert [q.quantity for q in read_parts(str(p) + ":2")] == [6, 2]


@pytest.mark.shared
@pytest.mark.parametrize("name, types, items, area", [
    pytest.param("albano.json", 8, 24, None, id="albano"),
    pytest.param("dighe1.json", 16, 16, 10000.0, id="dighe1 fills 100 x 100"),
    pytest.param("shapes0.json", 4, 43, None, id="shapes0"),
])
def test_shared_instances(name, types, items, area):
    path = need_shared(INSTANCES / name)
    parts = read_parts(path)
    assert len(parts) == types and sum(p.quantity for p in parts) == items
    if area is not None:
        assert sum(p.area * p.quantity for p in parts) == pytest.approx(area, rel=1e-9)
    doc = json.loads(path.read_text())
    assert read_sheets(path)[0].strip_height == doc["strip_height"]


@pytest.mark.shared
def test_bins_with_defect_zones():
    path = need_shared(INSTANCES / "bins" / "baldacci1.json")
    sheets = read_sheets(path)
    doc = json.loads(path.read_text())
    assert len(sheets) == len(doc["bins"])
    assert all(s.kind is SheetKind.FILE for s in sheets)
    assert [s.area for s in sheets] == sorted((s.area for s in sheets), reverse=True)
    assert sum(len(s.shape.holes) for s in sheets) > 0  # zones are holes
    assert len(read_parts(path)) == len(doc["items"])


@pytest.mark.parametrize("doc, match", [
    pytest.param({"items": [{"id": 1, "shape": {"type": "simple_polygon", "data": [[0, 0], [1, 1]]}}]},
                 "item 1: a polygon needs at least 3 points", id="two points"),
    pytest.param({"items": [{"id": 2, "shape": {"type": "circle", "data": []}}]}, "shape type 'circle'",
                 id="unknown type"),
    pytest.param({"items": [{"id": 3, "demand": -1, "shape": {"type": "simple_polygon",
                                                                "data": [[0, 0], [1, 0], [0, 1]]}}]},
                 "demand must be", id="negative demand"),
    pytest.param({"nothing": 1}, "not a benchmark instance", id="not an instance"),
])
def test_bad_instances_name_the_item(tmp_path, doc, match):
    p = tmp_path / "bad.json"
    p.write_text(json.dumps(doc))
    with pytest.raises(InputError, match=match):
        read_file(p)
