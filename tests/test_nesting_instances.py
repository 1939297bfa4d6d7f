"""The nesting on the shared benchmark instances (skipped when ../shared is absent)."""

from __future__ import annotations

import json

import pytest

from polyplace_cli import io
from polyplace_cli.checking import check_layout
from polyplace_cli.model import NestOptions
from polyplace_cli.nesting import nest


def _run(instances, name, **options):
    path = instances / f"{name}.json"
    return nest(io.read_sheets(path), io.read_parts(path), NestOptions(**options))


@pytest.mark.shared
@pytest.mark.parametrize("name,evaluations", [("dighe1", 300), ("dighe2", 100000)])
def test_jigsaws_pack_to_their_exact_optimum(instances, tmp_path, name, evaluations):
    # pieces that tile a 100 x 100 square: every piece of the tiling is an exact fit. dighe1 falls
    # to the contact greedy at once; dighe2 to its randomized passes (seed 0 within 100,000
    # evaluations, about 5 s; seeds 1, 3 and 4 within 60,000, seed 2 past 100,000, and seeds 0-3 at
    # 30 s; most evaluations are the separator's cheap moves. Before the passes' share counted in
    # work, seeds 0-4 took 10,000: the passes had most of the time, which cost shapes0 its
    # squeezes; with a move weighed 0.03 of a question, seed 0 took 30,000)
    lay = _run(instances, name, evaluations=evaluations, seed=0)
    assert not lay.unplaced
    assert lay.sheets[0].length() == pytest.approx(100.0, abs=1e-9)
    assert lay.utilization() == pytest.approx(1.0, abs=1e-9)
    io.write_layout(lay, tmp_path)
    rep = check_layout(tmp_path / "layout.json")
    assert rep.ok, [str(p) for p in rep.problems]


@pytest.mark.shared
def test_the_constructive_pass_matches_the_classical_bottom_left(instances):
    # nfp_blf (Clipper no-fit polygons, same objective) reaches 76.87 % on fu in one pass
    lay = _run(instances, "fu")
    assert lay.utilization() >= 0.7687 - 1e-4
    # 12 items x 4 orientations, one question each, less the 13 that a part's symmetry makes repeat
    # an earlier orientation (a rectangle turned by 180 degrees is its own translate)
    assert lay.evaluations == 35


@pytest.mark.shared
def test_instance_layouts_pass_the_checker(instances, tmp_path):
    lay = _run(instances, "jakobs1", evaluations=200)
    io.write_layout(lay, tmp_path)
    rep = check_layout(tmp_path / "layout.json")
    assert rep.ok, [str(p) for p in rep.problems]
    doc = json.loads((tmp_path / "layout.json").read_text())
    assert doc["options"]["evaluations"] == 200
    assert doc["sheets"][0]["length"] == pytest.approx(lay.sheets[0].length())
