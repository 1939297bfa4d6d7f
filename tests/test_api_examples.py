"""The README's library examples (between <!-- batch:begin --> and <!-- batch:end -->) run as written."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def section() -> str:
    text = ROOT.joinpath("README.md").read_text(encoding="utf-8")
    begin, end = text.index("<!-- batch:begin -->"), text.index("<!-- batch:end -->")
    return text[begin:end]


def python_blocks() -> list[str]:
    return re.findall(r"^```python\n(.*?)^```$", section(), flags=re.S | re.M)


def toml_blocks() -> list[str]:
    return re.findall(r"^```toml\n(.*?)^```$", section(), flags=re.S | re.M)


def first_words(code: str) -> str:
    """A readable test id: the first call of the example."""
    m = re.search(r"(?:polyplace_cli\.|io\.|load_job|run_batch)[\w.]*\(", code)
    return m.group(0).rstrip("(") if m else code.splitlines()[0]


@pytest.fixture
def checkout(tmp_path, monkeypatch) -> Path:
    """A folder that looks like a checkout's top folder (samples/ there), to run the examples in."""
    (tmp_path / "samples").symlink_to(ROOT / "samples")
    monkeypatch.chdir(tmp_path)
    return tmp_path


def test_the_section_has_an_example_of_each_door():
    code = "\n".join(python_blocks())
    for call in ("polyplace_cli.nest(", "polyplace_cli.free_space(", "io.read_parts(", "io.write_layout(",
                 "load_job(", "run_batch("):
        assert call in code, f"the README shows no {call}...)"


@pytest.mark.parametrize("code", [pytest.param(c, id=first_words(c)) for c in python_blocks()])
def test_example_runs(checkout, code, capsys):
    exec(compile(code, "README.md", "exec"), {"__name__": "__readme__"})
    assert capsys.readouterr().out.strip(), "an example shows its result"


def test_the_job_example_is_a_valid_job(checkout):
    """The complete job of the README is valid, shows every key, and reads the sample files."""
    from polyplace_cli.job import parse_job

    (text,) = toml_blocks()
    where = checkout / "samples" / "ci" / "example.toml"  # its paths are relative to samples/ci
    job = parse_job(text, where)
    assert [p.source for p in job.parts] == ["../parts/bracket.dxf", "../parts"]
    assert job.sheets[0].count == 2 and job.options.spacing == 2.0 and job.options.evaluations == 2000
    keys = set(re.findall(r"^#? ?(\w+) =", text, flags=re.M))
    from dataclasses import fields

    from polyplace_cli.model import NestOptions

    assert {f.name for f in fields(NestOptions)} <= keys, "the example shows every option"
    sheets, parts, options = job.resolve()
    assert len(sheets) == 1 and sheets[0].count == 2
    assert next(p for p in parts if p.name == "bracket").quantity == 12
    assert {p.rotations.describe() for p in parts if p.name != "bracket"} == {"any"}
