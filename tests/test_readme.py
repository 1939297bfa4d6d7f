from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_ci_runs_the_readme_test_command():
    readme = ROOT.joinpath("README.md").read_text().splitlines()
    assert readme[0].startswith("# polyplace")
    block = readme[readme.index("```sh") + 1: readme.index("```sh") + 3]
    assert "polyplace" in block[0] and "samples/" in block[0]
    assert "pytest" in block[1]
    assert "README.md" in ROOT.joinpath(".ci/run").read_text()


def test_version_imports_nothing_heavy():
    import subprocess
    import sys

    code = ("import sys; sys.argv = ['polyplace', '--version']\n"
            "from polyplace_cli.cli import main; main()\n"
            "heavy = [m for m in sys.modules if m.split('.')[0] in ('numpy', 'shapely', 'ezdxf', 'typer', 'rich')]\n"
            "assert not heavy, heavy")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    assert out.stdout.startswith("polyplace ")
