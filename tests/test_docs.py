"""Every example of the documentation (docs/) runs, and the facts the pages state about the code hold.

The Python examples (docs/examples/*.py, included into the pages, and the Python blocks written in the
pages) run from a working directory of their own that sees the repository's docs/ and experiments/; the
YAML examples are checked by the experiment loader (and run by the Python examples that load them); each
``prrr ...`` command line of a page is a valid command line that names files that exist.
"""

from __future__ import annotations

import importlib.util
import re
import runpy
import shlex
import subprocess
import sys
import types
from pathlib import Path

import numpy as np
import pytest
import yaml

import prrr

ROOT = Path(__file__).resolve().parent.parent
DOCS = ROOT / "docs"
PAGES = sorted(DOCS.rglob("*.md"))
SNIPPET = re.compile(r'^--8<-- "([^"]+)"$')


def _hooks() -> types.ModuleType:
    spec = importlib.util.spec_from_file_location("docs_hooks", DOCS / "hooks.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _blocks(language: str) -> list[tuple[Path, str]]:
    """(page, code) of every fenced block of ``language`` in the pages."""
    pattern = re.compile(rf"^```{language}\n(.*?)^```", re.S | re.M)
    return [(page, code) for page in PAGES for code in pattern.findall(page.read_text(encoding="utf-8"))]


@pytest.fixture
def in_repo_copy(tmp_path, monkeypatch) -> Path:
    """A working directory whose docs/ and experiments/ are the repository's, so that what an example
    writes (results/...) lands here."""
    (tmp_path / "docs").symlink_to(DOCS)
    (tmp_path / "experiments").symlink_to(ROOT / "experiments")
    monkeypatch.chdir(tmp_path)
    return tmp_path


def test_every_python_block_of_a_page_is_an_example_file_or_runs(in_repo_copy):
    included = set()
    for page, code in _blocks("python"):
        match = SNIPPET.match(code.strip())
        if match:
            included.add(match.group(1))
        else:
            exec(compile(code, str(page), "exec"), {"__name__": "docs_example"})  # noqa: S102 - our own pages
    examples = {f"docs/examples/{p.name}" for p in (DOCS / "examples").glob("*.py")}
    assert included == examples  # every example file is on a page, and every included file exists


def test_core_analysis(in_repo_copy):
    scope = runpy.run_path(str(DOCS / "examples" / "core_analysis.py"))
    assert scope["J"].Jq.shape == (2, 3, 5) and scope["J"].Jx.shape == (2, 3, 3)
    assert scope["e"].tau.shape == (2, 3) and scope["legs"].ok.all()
    e, m = scope["e"], scope["m"]
    np.testing.assert_allclose(scope["value"], np.sum(e.tau**2, axis=-1), rtol=1e-12)  # Eq. 15, revolute
    assert scope["g"].dokr == 0 and m.dokr == 2


def test_one_variant(in_repo_copy, capsys):
    scope = runpy.run_path(str(DOCS / "examples" / "one_variant.py"))
    res, summary = scope["res"], scope["summary"]
    assert summary.peak_torque_norm == np.nanmax(np.linalg.norm(res.efforts.tau, axis=-1))
    np.testing.assert_allclose(res.sim.static.tau, res.efforts.tau, atol=1e-9)  # MuJoCo agrees
    out = capsys.readouterr()
    assert "no variant '4-DOKR'" in out.out and "3-RRR, 2-DOKR, 2-DOKR path" in out.out
    assert "started" in out.err  # progress=True: the plain progress lines off a terminal


def test_maps_and_sweeps(in_repo_copy):
    scope = runpy.run_path(str(DOCS / "examples" / "maps_and_sweeps.py"))
    maps, result = scope["maps"], scope["result"]
    assert [m.name for m in maps.maps] == ["3-RRR", "1-DOKR", "2-DOKR", "3-DOKR"]
    assert all(len(m.poses) == 81 for m in maps.maps)
    # a rail can only widen the reachable set at fixed φ: every pose the 3-RRR reaches, the 3-DOKR reaches
    assert np.all(maps.maps[3].reachable[maps.maps[0].reachable])
    assert [d.status for d in result.designs] == ["done"] * 6
    assert (in_repo_copy / "results" / "sweep_small" / "sweep.csv").is_file()


def test_on_all_cores_runs_as_a_script(in_repo_copy):
    """A script that asks for worker processes runs as the page says, guarded by ``__main__``."""
    done = subprocess.run(
        [sys.executable, "docs/examples/on_all_cores.py"], capture_output=True, text=True, timeout=300
    )
    assert done.returncode == 0, done.stderr[-2000:]
    assert done.stdout.startswith("2 variants in ")


def test_every_yaml_example_is_a_valid_file_or_section():
    checked = 0
    for page, code in _blocks("yaml"):
        match = SNIPPET.match(code.strip())
        doc = yaml.safe_load((ROOT / match.group(1)).read_text(encoding="utf-8") if match else code)
        doc = {"name": "docs_example", **doc} if "name" not in doc else doc
        if "sweep" in doc:
            assert prrr.load_sweep(doc).designs, page
        elif "workspace" in doc or not match:
            prrr.load_experiment(doc)
        else:
            prrr.load_experiment(ROOT / match.group(1))  # as the tutorial's `prrr run FILE` reads it
        checked += 1
    assert checked >= 5


def test_every_command_line_of_a_page_is_valid_and_names_files_that_exist():
    from prrr.app.cli import _parser

    lines = [
        line.split("  #")[0].strip()
        for page, code in _blocks("bash")
        for line in code.splitlines()
        if line.startswith("prrr ") and "[" not in line  # a usage line with [OPTIONS] is not a command
    ]
    assert len(lines) > 15
    for line in lines:
        args = _parser().parse_args(shlex.split(line)[1:])
        named = getattr(args, "experiment", None)
        if named is not None:
            assert (ROOT / named).is_file(), line


def test_every_experiment_file_the_docs_name_exists():
    """paper.yaml pointed to experiments/dynamics.yaml; the file is paper_dynamics.yaml."""
    for doc in [ROOT / "README.md", *PAGES, *sorted((ROOT / "experiments").glob("*.yaml"))]:
        for name in re.findall(r"experiments/([\w.-]+\.yaml)", doc.read_text(encoding="utf-8")):
            assert (ROOT / "experiments" / name).is_file() or (DOCS / "examples" / name).is_file(), (doc, name)


def test_usage_starts_by_activating_the_virtual_environment():
    """`prrr ...` is "command not found" until the venv is active: the usage block says so first."""
    text = (DOCS / "getting-started.md").read_text(encoding="utf-8")
    usage = text[text.index("## Using it") :]
    block = re.search(r"```bash\n(.*?)```", usage, re.S).group(1).splitlines()
    first = next(i for i, line in enumerate(block) if line.startswith("prrr "))
    assert "source .venv/bin/activate" in block[:first]
    assert ".venv/bin/prrr" in usage[: usage.index("```bash")]


def test_the_set_up_commands_are_the_readmes_and_ci_runs_the_test_command():
    def commands(path: Path) -> list[str]:
        return [b for b in re.findall(r"```bash\n(.*?)\n```", path.read_text(encoding="utf-8"), re.S)[:2]]

    readme = commands(ROOT / "README.md")
    assert commands(DOCS / "getting-started.md") == readme
    assert readme[1] + " || exit 1" in (ROOT / ".ci" / "run").read_text(encoding="utf-8").splitlines()


def test_every_command_line_argument_is_in_the_command_reference():
    from prrr.app.cli import _parser

    hooks = _hooks()
    page = hooks.render_commands((DOCS / "reference" / "commands.md").read_text(encoding="utf-8"))
    assert "<!-- prrr:command" not in page
    sections = dict(re.findall(r"^## `prrr (\w+)`\n(.*?)(?=^## |\Z)", page, re.S | re.M))
    commands = next(a for a in _parser()._actions if a.dest == "command").choices
    assert set(sections) == set(commands)
    for name, sub in commands.items():
        for action in sub._actions:
            for option in action.option_strings:
                if option not in ("-h", "--help"):
                    assert f"`{option}" in sections[name], f"prrr {name} {option} is not in the command reference"
            if "-h" not in action.option_strings:
                assert hooks._cell(action.help or "") in sections[name]


def test_the_schema_page_is_the_schemas_reference_and_in_the_navigation():
    hooks = _hooks()
    config = hooks.on_config({"nav": [{"Home": "index.md"}, {"Reference": [{"Experiment files": "x.md"}]}]})
    assert config["nav"][1]["Reference"][1] == {"Every key of the files": hooks.SCHEMA_PAGE}
    from prrr.config.schema import reference_markdown

    page = reference_markdown()
    for key in ("rail_limits", "redundant_legs", "torque_max", "population", "phi_deg"):
        assert f"`{key}`" in page, key


def test_the_readme_has_no_pointer_outside_the_repository():
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    assert "../shared" not in text and "shared/paper" not in text
    for target in re.findall(r"\]\(([^)#]+)", text):
        if not target.startswith("http"):
            assert (ROOT / target).exists(), target
