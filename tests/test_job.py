"""Job files: parsing, validation that names key and line, overrides (polyplace_cli/job.py)."""

from __future__ import annotations

import os
import pickle
from dataclasses import fields
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from polyplace_cli.errors import InputError, JobError
from polyplace_cli.job import KeyLines, load_job, parse_job
from polyplace_cli.model import NestOptions, Order, RotationKind, Rotations


@pytest.fixture
def jobdir(tmp_path: Path) -> Path:
    """A job folder with (empty) part and sheet files: load_job only checks they exist."""
    (tmp_path / "parts").mkdir()
    for name in ("bracket.dxf", "plate.svg", "notes.txt"):
        (tmp_path / "parts" / name).write_text("")
    (tmp_path / "sheet.dxf").write_text("")
    (tmp_path / "empty").mkdir()
    return tmp_path


def write(folder: Path, text: str, name: str = "job.toml") -> Path:
    path = folder / name
    path.write_text(text)
    return path


FULL = """\
# every key a job may hold
[sheet]
source = "sheet.dxf"
count = 2

[[parts]]
source = "parts/bracket.dxf"
quantity = 12
rotations = [0, 180]
mirror = false

[[parts]]
source = "parts"        # a folder: every .dxf/.svg inside
rotations = "any"

[options]
spacing = 2.5
margin = 5
rotations = 8
mirror = true
sheets = 3
part_in_part = false
time_limit = 30
evaluations = 4000
seed = 7
order = "length"
units = "MM"
layer = "^CUT"
svg_dpi = 90
out = "results"
"""


def test_full_job(jobdir):
    job = load_job(write(jobdir, FULL))
    assert len(job.sheets) == 1
    sheet = job.sheets[0]
    assert (sheet.source, sheet.path, sheet.count, sheet.line) == ("sheet.dxf", jobdir / "sheet.dxf", 2, 2)
    first, second = job.parts
    assert first.path == jobdir / "parts/bracket.dxf" and first.quantity == 12
    assert first.rotations == Rotations.of([0, 180]) and first.mirror is False and first.line == 6
    assert second.rotations.kind is RotationKind.CONTINUOUS and second.quantity is None and second.mirror is None
    assert [f.name for f in second.files()] == ["bracket.dxf", "plate.svg"]
    assert job.options == NestOptions(
        spacing=2.5, margin=5.0, rotations=Rotations.every(8), mirror=True, sheets=3, part_in_part=False,
        time_limit=30.0, evaluations=4000, seed=7, order=Order.LENGTH, units="mm", layer="^CUT", svg_dpi=90.0)
    assert job.out == jobdir / "results"
    assert job.input_files() == [jobdir / "sheet.dxf", jobdir / "parts/bracket.dxf", jobdir / "parts/plate.svg"]


def test_defaults_are_the_options_of_nest(jobdir):
    job = load_job(write(jobdir, '[sheet]\nsize = [100, 50]\n[[parts]]\nsource = "parts/bracket.dxf"\n'))
    assert job.options == NestOptions()
    assert job.sheets[0].source == "100x50" and job.sheets[0].path is None
    assert job.out is None


def test_several_sheets(jobdir):
    job = load_job(write(jobdir, """\
[[sheets]]
size = [3000, 1500.5]
count = 1
[[sheets]]
strip_height = 4900
[[sheets]]
source = "1250x2500"
[[sheets]]
source = "sheet.dxf:3"
[[parts]]
source = "parts/bracket.dxf:4"
"""))
    assert [s.source for s in job.sheets] == ["3000x1500.5", "strip:4900", "1250x2500", "sheet.dxf:3"]
    assert [s.count for s in job.sheets] == [1, None, None, 3]
    assert [s.line for s in job.sheets] == [1, 4, 6, 8]
    assert job.sheets[3].path == jobdir / "sheet.dxf"
    assert job.parts[0].quantity == 4 and job.parts[0].path == jobdir / "parts/bracket.dxf"


def test_paths_are_relative_to_the_job_file(jobdir, monkeypatch, tmp_path_factory):
    sub = jobdir / "jobs"
    sub.mkdir()
    job_file = write(sub, '[sheet]\nsource = "../sheet.dxf"\n[[parts]]\nsource = "../parts/plate.svg"\n')
    monkeypatch.chdir(tmp_path_factory.mktemp("elsewhere"))
    job = load_job(job_file)
    assert job.sheets[0].path.resolve() == (jobdir / "sheet.dxf").resolve()
    assert job.parts[0].path.resolve() == (jobdir / "parts/plate.svg").resolve()
    assert job.parts[0].source == "../parts/plate.svg"


def test_absolute_paths_stay(jobdir, tmp_path_factory):
    elsewhere = tmp_path_factory.mktemp("jobs")
    job = load_job(write(elsewhere, f'[sheet]\nsize = [10, 10]\n[[parts]]\nsource = "{jobdir / "parts"}"\n'))
    assert job.parts[0].path == jobdir / "parts"


BASE = '[sheet]\nsize = [100, 50]\n\n[[parts]]\nsource = "parts/bracket.dxf"\n'

# (job text, line, key as named in the message, words of the message)
INVALID = [
    pytest.param(BASE + "quantity = 0\n", 6, "parts[1].quantity", "≥ 1", id="quantity zero"),
    pytest.param(BASE + 'quantity = "12"\n', 6, "parts[1].quantity", "whole number", id="quantity as text"),
    pytest.param(BASE + "quantity = 2.5\n", 6, "parts[1].quantity", "whole number", id="quantity fraction"),
    pytest.param(BASE + "mirror = 1\n", 6, "parts[1].mirror", "true or false", id="mirror as number"),
    pytest.param(BASE + "rotations = []\n", 6, "parts[1].rotations", "at least one angle", id="no rotations"),
    pytest.param(BASE + 'rotations = "sometimes"\n', 6, "parts[1].rotations", "'any'", id="rotations word"),
    pytest.param(BASE + "rotations = [0, true]\n", 6, "parts[1].rotations", "angles", id="rotations bool"),
    pytest.param(BASE + "rotations = -4\n", 6, "parts[1].rotations", "≥ 0", id="rotations negative"),
    pytest.param(BASE + "grain = 90\n", 6, "parts[1].grain", "unknown key", id="unknown part key"),
    pytest.param(BASE + "quantiy = 3\n", 6, "parts[1].quantiy", "did you mean 'quantity'", id="typo suggests"),
    pytest.param(BASE + '[[parts]]\nsource = "parts/missing.dxf"\n', 7, "parts[2].source", "no such file",
                 id="missing part file"),
    pytest.param(BASE + '[[parts]]\nsource = "empty"\n', 7, "parts[2].source", "holds no", id="empty folder"),
    pytest.param(BASE + "[[parts]]\nquantity = 2\n", 6, "parts[2]", "needs a source", id="part without source"),
    pytest.param(BASE + '[[parts]]\nsource = "parts/bracket.dxf:3"\nquantity = 2\n', 8, "parts[2].quantity",
                 "already says 3", id="quantity twice"),
    pytest.param('[sheet]\nsize = [100, 0]\n[[parts]]\nsource = "parts"\n', 2, "sheet.size", "> 0",
                 id="zero height"),
    pytest.param('[sheet]\nsize = [100]\n[[parts]]\nsource = "parts"\n', 2, "sheet.size", "[width, height]",
                 id="size one number"),
    pytest.param('[sheet]\nstrip_height = -3\n[[parts]]\nsource = "parts"\n', 2, "sheet.strip_height", "> 0",
                 id="negative strip"),
    pytest.param('[sheet]\nsize = [1, 2]\nstrip_height = 3\n[[parts]]\nsource = "parts"\n', 3,
                 "sheet.strip_height", "exactly one", id="size and strip"),
    pytest.param('[sheet]\ncount = 3\n[[parts]]\nsource = "parts"\n', 1, "sheet", "exactly one",
                 id="sheet without shape"),
    pytest.param('[sheet]\nsize = [1, 2]\ncount = 0\n[[parts]]\nsource = "parts"\n', 3, "sheet.count", "≥ 1",
                 id="count zero"),
    pytest.param('[sheet]\nsource = "strip:0"\n[[parts]]\nsource = "parts"\n', 2, "sheet.source", "positive",
                 id="strip spec zero"),
    pytest.param('[sheet]\nsource = "nope.dxf"\n[[parts]]\nsource = "parts"\n', 2, "sheet.source", "no such file",
                 id="missing sheet file"),
    pytest.param('[[sheets]]\nsize = [1, 2]\n[[sheets]]\nsource = "empty"\n[[parts]]\nsource = "parts"\n', 4,
                 "sheets[2].source", "holds no", id="empty sheet folder"),
    pytest.param('[sheet]\nsize = [1, 2]\n[[sheets]]\nsize = [1, 2]\n[[parts]]\nsource = "parts"\n', 3, "sheets",
                 "not both", id="sheet and sheets"),
    pytest.param('[sheet]\nsize = [1, 2]\n[[parts]]\nsource = "parts"\n[options]\nspacing = -1\n', 6,
                 "options.spacing", "≥ 0", id="negative spacing"),
    pytest.param('[sheet]\nsize = [1, 2]\n[[parts]]\nsource = "parts"\n[options]\ntime_limit = 0\n', 6,
                 "options.time_limit", "> 0", id="zero time limit"),
    pytest.param('[sheet]\nsize = [1, 2]\n[[parts]]\nsource = "parts"\n[options]\ntime-limit = 5\n', 6,
                 "options.time-limit", "did you mean 'time_limit'", id="dash in option"),
    pytest.param('[sheet]\nsize = [1, 2]\n[[parts]]\nsource = "parts"\n[options]\norder = "random"\n', 6,
                 "options.order", "area, length, input", id="unknown order"),
    pytest.param('[sheet]\nsize = [1, 2]\n[[parts]]\nsource = "parts"\n[options]\nlayer = "(["\n', 6,
                 "options.layer", "regular expression", id="bad layer regex"),
    pytest.param('[sheet]\nsize = [1, 2]\n[[parts]]\nsource = "parts"\n[options]\n\nseed = -1\n', 7,
                 "options.seed", "≥ 0", id="negative seed"),
    pytest.param('[sheet]\nsize = [1, 2]\n[[parts]]\nsource = "parts"\n[options]\nsheets = true\n', 6,
                 "options.sheets", "whole number", id="sheets bool"),
    pytest.param('[sheet]\nsize = [1, 2]\nparts = 3\n', 3, "sheet.parts", "unknown key", id="parts inside sheet"),
    pytest.param('title = "x"\n[sheet]\nsize = [1, 2]\n', 1, "title", "unknown key", id="unknown top key"),
    pytest.param('[sheet]\nsize = [1, 2]\nparts = 3\n'.replace("parts = 3\n", "") + "parts = 3\n", 3, "sheet.parts",
                 "unknown key", id="top key after table"),
    pytest.param('[sheet]\nsize = {w = 1, h = 2}\n[[parts]]\nsource = "parts"\n', 2, "sheet.size",
                 "[width, height]", id="inline table size"),
    pytest.param('sheet = {size = [1, 2]}\nparts = [{source = "parts"}, {source = "parts", quantity = 0}]\n', 2,
                 "parts[2].quantity", "≥ 1", id="inline array of tables"),
]


@pytest.mark.parametrize(("text", "line", "key", "words"), INVALID)
def test_invalid_job_names_key_and_line(jobdir, text, line, key, words):
    path = write(jobdir, text)
    with pytest.raises(JobError) as info:
        load_job(path)
    message = str(info.value)
    assert message.startswith(f"{path}:{line}: {key}: "), message
    assert words in message
    assert info.value.exit_code == 2


@pytest.mark.parametrize(("text", "words"), [
    pytest.param('[[parts]]\nsource = "parts"\n', "no sheet", id="no sheet"),
    pytest.param("[sheet]\nsize = [1, 2]\n", "no parts", id="no parts"),
    pytest.param('[sheet]\nsize = [1, 2\n', "not valid TOML: Unclosed array", id="unclosed array"),
    pytest.param('[sheet]\nsize = = 2\n', ":2: not valid TOML", id="toml syntax"),
    pytest.param('[sheet]\nsize = [1, 2]\n[sheet]\n', ":3: not valid TOML", id="table twice"),
])
def test_invalid_job_without_a_key(jobdir, text, words):
    path = write(jobdir, text)
    with pytest.raises(JobError, match=words) as info:
        load_job(path)
    assert str(info.value).startswith(str(path))


def test_unreadable_job_files(jobdir):
    with pytest.raises(JobError, match="no such job file"):
        load_job(jobdir / "missing.toml")
    with pytest.raises(JobError, match="is a folder"):
        load_job(jobdir / "parts")
    bad = jobdir / "latin1.toml"
    bad.write_bytes(b'[sheet]\nsource = "caf\xe9"\n')
    with pytest.raises(JobError, match="not UTF-8"):
        load_job(bad)


@pytest.mark.parametrize("option", [f.name for f in fields(NestOptions)])
def test_every_nest_option_is_a_job_key(jobdir, option):
    value = {"rotations": '"0,90"', "mirror": "true", "part_in_part": "false", "order": '"input"',
             "units": '"in"', "layer": '"CUT"'}.get(option, "3")
    job = load_job(write(jobdir, f'{BASE}[options]\n{option} = {value}\n'))
    assert getattr(job.options, option) != getattr(NestOptions(), option)


def test_with_overrides(jobdir):
    job = load_job(write(jobdir, FULL))
    over = job.with_overrides(spacing=1, seed=None, rotations="0,90", order="area", out="elsewhere")
    assert over.options.spacing == 1.0 and over.options.seed == 7
    assert over.options.rotations == Rotations.of([0, 90]) and over.options.order is Order.AREA
    assert over.out == Path("elsewhere")
    assert over.parts == job.parts and over.sheets == job.sheets
    assert job.options.spacing == 2.5, "the job itself is unchanged"
    assert job.with_overrides() == job
    with pytest.raises(InputError, match="--time-limit: expected a number > 0"):
        job.with_overrides(time_limit=-2)
    with pytest.raises(InputError, match="unknown option 'colour'"):
        job.with_overrides(colour="red")


def test_job_is_plain_data(jobdir):
    job = load_job(write(jobdir, FULL))
    assert pickle.loads(pickle.dumps(job)) == job
    moved = {p: Path("/copy") / p.name for p in [s.path for s in job.sheets] + [p.path for p in job.parts]}
    copy = job.rebased(moved)
    assert copy.parts[1].path == Path("/copy/parts") and copy.sheets[0].path == Path("/copy/sheet.dxf")
    assert copy.parts[1].source == "parts" and copy.path == job.path
    assert copy.parts[1].label == (jobdir / "parts").as_posix(), "layouts still name the original files"


def test_layouts_name_files_relative_to_the_output_folder(jobdir):
    job = load_job(write(jobdir, FULL)).for_output(jobdir / "out" / "full")
    assert job.sheets[0].label == "../../sheet.dxf"
    assert [p.label for p in job.parts] == ["../../parts/bracket.dxf", "../../parts"]
    assert job.parts[0].source == "parts/bracket.dxf", "messages keep the job's spelling"
    spec = load_job(write(jobdir, BASE)).for_output(jobdir / "out")
    assert spec.sheets[0].label is None and spec.sheets[0].source == "100x50"


def test_parse_job_without_a_file(jobdir):
    job = parse_job(BASE, jobdir / "virtual.toml")
    assert job.parts[0].path == jobdir / "parts/bracket.dxf"


# --------------------------------------------------------------------------- KeyLines


def test_key_lines():
    text = '''\
top = 1
[a]
x = 1
"quoted key" = 2
notes = """
y = 'not a key'
"""
y = 3
[[b]]
k = 1
[[b]]
k = 2 # comment
[ c . d ]
e.f = 1
inline = { g = 1 }
'''
    lines = KeyLines(text)
    assert lines.lookup(("top",)) == 1
    assert lines.lookup(("a",)) == 2
    assert lines.lookup(("a", "x")) == 3
    assert lines.lookup(("a", "quoted key")) == 4
    assert lines.lookup(("a", "y")) == 8, "a key inside a multi-line string is no key"
    assert lines.lookup(("b", 0, "k")) == 10
    assert lines.lookup(("b", 1, "k")) == 12
    assert lines.lookup(("c", "d", "e", "f")) == 14
    assert lines.lookup(("c", "d", "e")) == 14
    assert lines.lookup(("c", "d", "inline", "g")) == 15, "falls back to the enclosing key"
    assert lines.lookup(("nowhere",)) is None


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(
    blanks=st.lists(st.integers(0, 3), min_size=8, max_size=8),
    n_parts=st.integers(1, 5),
    data=st.data(),
)
def test_reported_line_is_where_the_bad_value_was_written(jobdir, blanks, n_parts, data):
    """Oracle: the generator knows the line it wrote the bad value on."""
    bad_part = data.draw(st.integers(0, n_parts - 1))
    key, bad = data.draw(st.sampled_from([("quantity", "-1"), ("mirror", '"yes"'), ("rotations", "[]")]))
    out: list[str] = ["# generated", "[sheet]", "size = [100, 100]"]
    expected = None
    for i in range(n_parts):
        out += [""] * blanks[i] + ["[[parts]]", '  source = "parts/bracket.dxf"', "# a comment = 3"]
        if i == bad_part:
            out.append(f"{key} = {bad}")
            expected = len(out)
        else:
            out.append(f"{key} = " + {"quantity": "2", "mirror": "true", "rotations": "[0, 90]"}[key])
    path = write(jobdir, "\n".join(out) + "\n", "generated.toml")
    with pytest.raises(JobError) as info:
        load_job(path)
    assert str(info.value).startswith(f"{path}:{expected}: parts[{bad_part + 1}].{key}: ")


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(
    job_dir=st.lists(st.sampled_from(["a", "b", "jobs"]), max_size=3),
    part_dir=st.lists(st.sampled_from(["a", "parts", "lib"]), max_size=3),
    out_dir=st.lists(st.sampled_from(["a", "out", "batch-out"]), max_size=3),
)
def test_labels_lead_from_the_output_folder_to_the_files(tmp_path, job_dir, part_dir, out_dir):
    """Oracle: the file system. polyplace check resolves a layout's sources from its folder."""
    root = tmp_path / "root"
    folder = root.joinpath(*job_dir)
    parts = root.joinpath(*part_dir)
    parts.mkdir(parents=True, exist_ok=True)
    folder.mkdir(parents=True, exist_ok=True)
    (parts / "p.dxf").write_text("")
    rel = Path(os.path.relpath(parts / "p.dxf", folder)).as_posix()
    job = parse_job(f'[sheet]\nsize = [1, 1]\n[[parts]]\nsource = "{rel}"\n', folder / "j.toml")
    out = root.joinpath(*out_dir, "j")
    label = job.for_output(out).parts[0].label
    assert (out / label).resolve() == (parts / "p.dxf").resolve()
    assert not Path(label).is_absolute()
