"""The documentation site, held to the code: it builds with ``mkdocs build --strict`` (a
broken link, a missing page or include fails it), before and after the docstrings' Sphinx
roles are converted; every guide's script and every code block runs and prints what it
says; every committed benchmark table is included with a command that regenerates it; each
layer has its API page; the changelog has every version.  The reference pages are held to
the parsers in test_docs_reference.py."""

from __future__ import annotations

import os
import re
import shlex
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
sys.path.insert(0, str(DOCS / "_scripts"))
import codeblocks  # noqa: E402
import convert_roles  # noqa: E402
from doctables import PAGES, SNIPPET  # noqa: E402

GUIDES = sorted((DOCS / "guides").glob("*.py"))


def _mkdocs(root: Path, out: Path) -> subprocess.CompletedProcess:
    if shutil.which("mkdocs") is None and not (Path(sys.executable).parent / "mkdocs").exists():
        if not os.environ.get("CI"):
            pytest.skip("mkdocs is not installed: pip install -e '.[docs]'")
    env = {**os.environ, "PYTHONPATH": str(root), "NO_MKDOCS_2_WARNING": "1"}
    return subprocess.run([sys.executable, "-m", "mkdocs", "build", "--strict", "-d", str(out)], cwd=root,
                          capture_output=True, text=True, timeout=900, env=env)


def _assert_built(done: subprocess.CompletedProcess) -> None:
    log = done.stdout + done.stderr
    warnings = [line for line in log.splitlines() if "WARNING" in line or "ERROR" in line]
    assert done.returncode == 0 and not warnings, "\n".join(warnings) or log[-3000:]


# -- the build ----------------------------------------------------------------------------
def test_the_site_builds_strictly(tmp_path):
    done = _mkdocs(ROOT, tmp_path / "site")
    _assert_built(done)
    site = tmp_path / "site"
    assert "0.7001 s, feasible: True" in (site / "guides" / "single-motion.html").read_text()
    assert "Plan quality: time" in (site / "benchmarks" / "planning.html").read_text()
    assert (site / "images" / "main_job" / "path3d.png").is_file()


def test_the_docstrings_carry_no_sphinx_role_and_converting_again_changes_nothing():
    """The roles are converted in the repository (the API pages link where a docstring
    names): a new docstring written with a Sphinx role fails here until it is converted."""
    script = [sys.executable, str(ROOT / "docs" / "_scripts" / "convert_roles.py"), "--check"]
    again = subprocess.run(script, cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert again.returncode == 0, again.stdout
    left = [str(p.relative_to(ROOT)) for package in ("aubo_env", "optimizers")
            for p in (ROOT / package).rglob("*.py") if convert_roles.ROLE.search(p.read_text())]
    assert not left, "run python docs/_scripts/convert_roles.py"


def test_convert_roles_writes_cross_references_for_documented_names_and_code_spans_else():
    collection = convert_roles._loader()
    known = convert_roles.documented(collection)
    # Independent facts: the facades' __all__ say what the API pages render.
    from aubo_env import geometry, scenario

    assert "aubo_env.scenario.scenario.Scenario" in known and "Scenario" in scenario.__all__
    assert "aubo_env.geometry.tool.Tool" in known and "Tool" in geometry.__all__
    assert "aubo_env.scenario.scenario.collision_reason" not in known
    source = ('"""See :class:`Scenario` and :func:`collision_reason`,\n'
              ':class:`~aubo_env.geometry.tool.Tool`, :mod:`aubo_env.motion.modes`."""\n'
              'MESSAGE = "kept: :class:`Scenario`"\n# a comment: :data:`SCENARIO_KEYS`\n'
              'def f():\n    """Back to :meth:`Scenario.load`."""\n')
    out = convert_roles.convert_source(source, "aubo_env.scenario.scenario", collection, known)
    assert out == ('"""See [`Scenario`][aubo_env.scenario.scenario.Scenario] and `collision_reason`,\n'
                   '[`Tool`][aubo_env.geometry.tool.Tool], `aubo_env.motion.modes`."""\n'
                   'MESSAGE = "kept: :class:`Scenario`"\n# a comment: `SCENARIO_KEYS`\n'
                   'def f():\n    """Back to '
                   '[`Scenario.load`][aubo_env.scenario.scenario.Scenario.load]."""\n')
    assert convert_roles.convert_source(out, "aubo_env.scenario.scenario", collection, known) == out


def test_a_converted_line_too_long_for_ruff_is_broken_at_a_space():
    old = '    """' + "word " * 9 + ":class:`Tool` and more words after it, up to the limit."
    new = old.replace(":class:`Tool`", "[`Tool`][aubo_env.geometry.tool.Tool]")
    assert len(old) <= convert_roles.LIMIT < len(new)
    wrapped = convert_roles._wrap(old + "\n", new + "\n")
    lines = wrapped.splitlines()
    assert len(lines) == 2 and all(len(line) <= convert_roles.LIMIT for line in lines)
    assert " ".join(w for line in lines for w in line.split()) == " ".join(new.split())
    assert lines[1].startswith("    ") and not lines[1].startswith("     ")


# -- code that runs -------------------------------------------------------------------------
@pytest.mark.parametrize("script", GUIDES, ids=[g.stem for g in GUIDES])
def test_each_guide_script_runs_and_prints_what_it_says(script):
    code = script.read_text()
    assert len(codeblocks.expected(code)) >= 3
    problems = codeblocks.check(code, codeblocks.run(script=script))
    assert not problems, problems


def test_every_code_block_is_of_a_kind_a_test_checks():
    for page in PAGES:
        for kind, _ in codeblocks.blocks(page.read_text()):
            assert kind in ("python", "bash", "yaml", "text"), f"{page}: a ```{kind} block no test checks"
            assert kind != "text" or page.name == "getting-started.md", f"{page}: a text block no test checks"
    assert {kind for kind, _ in codeblocks.blocks((ROOT / "README.md").read_text())} == {"python", "bash"}


def test_each_guide_script_is_shown_on_a_guide_page():
    shown = {name for page in PAGES for name in SNIPPET.findall(page.read_text())}
    assert {f"docs/guides/{g.name}" for g in GUIDES} <= shown
    for page in (DOCS / "guides").glob("*.md"):
        assert any(name.startswith("docs/guides/") for name in SNIPPET.findall(page.read_text())), page


def _page_blocks(lang: str) -> list[tuple[str, str]]:
    out = []
    for page in PAGES:
        for kind, code in codeblocks.blocks(page.read_text()):
            if kind == lang and not SNIPPET.fullmatch(code.strip()):
                out.append((str(page.relative_to(DOCS)), code))
    return out


PYTHON_BLOCKS = _page_blocks("python")


@pytest.mark.parametrize("index", range(len(PYTHON_BLOCKS)), ids=[p for p, _ in PYTHON_BLOCKS])
def test_each_python_block_runs_and_prints_what_it_says(index):
    code = PYTHON_BLOCKS[index][1]
    problems = codeblocks.check(code, codeblocks.run(code))
    assert not problems, problems


@pytest.mark.parametrize("page, code", _page_blocks("yaml"), ids=[p for p, _ in _page_blocks("yaml")])
def test_each_yaml_block_is_a_file_its_reader_takes(page, code, tmp_path):
    from aubo_env.cycle.cycle import resolve_cycle
    from aubo_env.files.readers import load_yaml, read_mapping
    from aubo_env.geometry.tool import Tool
    from aubo_env.scenario.scenario import Scenario
    from optimizers.app.sweep import load_grid

    data = load_yaml(code)
    if "cycle" in data:  # the example's points: the cycle loads with the example's cell
        example = read_mapping(ROOT / "examples" / "cycle.yaml")
        assert data["cycle"] == example["cycle"] and data["closed"] == example["closed"]
        assert len(resolve_cycle({**example, **data}).legs) == 3
    elif "scenarios" in data:
        (tmp_path / "grid.yaml").write_text(code)
        assert load_grid(tmp_path / "grid.yaml")["tasks"]
    elif set(data) == {"tool"}:
        assert Tool.from_dict(data["tool"]).shapes
    else:
        assert Scenario.from_dict(data).obstacles


def _shell_lines() -> list[tuple[str, list[str]]]:
    lines = []
    for page in PAGES:
        text = page.read_text()
        for kind, code in codeblocks.blocks(text):
            if kind == "bash":
                lines += [(page.name, shlex.split(line.split(" #")[0])) for line in code.splitlines() if line]
        prose = "\n".join(line for line in text.splitlines() if not line.startswith("#"))  # not headings
        quoted = re.findall(r"`((?:aubo-kite|python benchmarks/)[^`]+)`", prose)
        lines += [(page.name, shlex.split(c)) for c in quoted if "<" not in c and "COMMAND" not in c]
    return lines


def test_every_command_in_the_docs_names_real_options_and_files():
    from optimizers.app.parser import build_parser

    makefile = (ROOT / "Makefile").read_text()
    benchmarks = set()
    checked = 0
    for page, argv in _shell_lines():
        if argv[0] == "aubo-kite" and len(argv) > 1 and argv[1] in ("optimize", "train", "compare", "sweep"):
            try:
                build_parser().parse_args(argv[1:])
            except SystemExit as stop:
                assert stop.code == 0, f"{page}: {' '.join(argv)}"
            for option, value in zip(argv[2:], argv[3:], strict=False):
                if option in ("--scenario", "--policy", "--select-from") and not value.isupper():  # inputs
                    assert (ROOT / value).exists() or value.startswith("sweep"), f"{page}: {value}"
        elif argv[:2] == ["python", "benchmarks/run.py"]:
            if "--only" in argv:
                benchmarks.add(argv[argv.index("--only") + 1])
        elif argv[0] == "make":
            assert re.search(rf"^{argv[1]}:", makefile, re.M), f"{page}: make {argv[1]}"
        elif argv[:2] == ["pip", "install"]:
            continue
        else:
            continue
        checked += 1
    assert checked >= 20
    source = (ROOT / "benchmarks" / "run.py").read_text()
    choices = set(re.findall(r'"([\w-]+)"', source.split('"--only", choices=(')[1].split(")")[0]))
    assert benchmarks and benchmarks <= choices, benchmarks - choices


def test_the_summary_shown_is_the_summary_the_planner_prints():
    from optimizers.planning import plan
    from optimizers.report import summary

    shown = next(code for kind, code in codeblocks.blocks((DOCS / "getting-started.md").read_text())
                 if kind == "text")
    printed = summary(plan(None, "pipeline", 3_030, seed=0, progress=False)).splitlines()
    for line in shown.strip().splitlines():
        assert line in printed, line


# -- the rest of the site -------------------------------------------------------------------
def test_every_committed_benchmark_table_is_included_with_its_command():
    tables = {str(p.relative_to(ROOT)) for p in (ROOT / "benchmarks" / "results").rglob("*.md")}
    included = {}
    for page in PAGES:
        text = page.read_text()
        for name in SNIPPET.findall(text):
            included[name] = text
    assert tables <= set(included), tables - set(included)
    for name in tables:
        section = included[name].split(f'--8<-- "{name}"')[0].rsplit("\n## ", 1)[-1]
        assert re.search(r"Regenerate: `[^`]+`", section) or "quality" in name, name


def test_each_layer_has_one_api_page():
    layers = {f"{package}.{d.name}" for package in ("aubo_env", "optimizers")
              for d in (ROOT / package).iterdir() if (d / "__init__.py").is_file()}
    pages = {m for p in (DOCS / "api").glob("*.md")
             for m in re.findall(r"^::: ([\w.]+)", p.read_text(), re.M)}
    assert pages == layers
    nav = (ROOT / "mkdocs.yml").read_text()
    assert all(f"api/{layer}.md" in nav for layer in layers)


def test_the_changelog_has_every_version_and_the_site_includes_it():
    text = (ROOT / "CHANGELOG.md").read_text()
    versions = re.findall(r"^## \[([\w.]+)\]", text, re.M)
    assert versions[0] == "Unreleased"
    assert versions[1:] == ["0.6.2", "0.6.1", "0.6.0", "0.5.0", "0.4.0", "0.3.1", "0.3.0", "0.2.0", "0.1.0"]
    from aubo_env import __version__

    assert __version__ == versions[1]
    assert SNIPPET.findall((DOCS / "changelog.md").read_text()) == ["CHANGELOG.md"]


def test_no_page_links_a_machine_path_or_a_folder_outside_git():
    for page in PAGES:
        text = page.read_text()
        assert "/work/" not in text and "../shared" not in text, page



def test_the_block_checker_catches_a_wrong_print_a_missing_one_and_a_failure():
    code = 'print(1 + 1)  # -> 2\nprint("a b")  # -> a ...\n'
    ran = subprocess.CompletedProcess([], 0, stdout="2\na b\n", stderr="")
    assert codeblocks.check(code, ran) == []
    assert codeblocks.check(code.replace("-> 2", "-> 3"), ran)
    assert codeblocks.check(code, subprocess.CompletedProcess([], 0, stdout="2\na b\nmore\n", stderr=""))
    assert codeblocks.check(code, subprocess.CompletedProcess([], 1, stdout="2\na b\n", stderr="boom"))
    assert not codeblocks.matches("a ...", "b c")
