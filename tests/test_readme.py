"""README stays true and short: its commands and its Python example are what the project runs,
and it and the docs/ pages cite only pages the user has."""

from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text()


def test_quick_start_has_exactly_two_commands_and_ci_runs_the_test_one():
    quick = README.split("## Quick start", 1)[1].split("\n## ", 1)[0]
    commands = re.findall(r"```bash\n(.*?)\n```", quick, flags=re.S)
    assert len(commands) == 2, commands
    assert "nhplan run configs/ball_planning.yaml" in commands[0]
    assert "pytest" in commands[1] and "ruff check" in commands[1]
    ci = (ROOT / ".ci/run").read_text()
    assert "<!-- test-command -->" in ci  # .ci/run reads the command from README itself
    assert "<!-- test-command -->\n```bash\n" + commands[1] in quick


def test_python_example_runs_and_prints_what_it_says(capsys, monkeypatch):
    block = re.search(r"```python\n(.*?)\n```", README, flags=re.S).group(1)
    monkeypatch.chdir(ROOT)
    namespace: dict = {}
    exec(compile(block, "README.md", "exec"), namespace)  # noqa: S102
    result = namespace["result"]
    assert result.converged and result.iterations == 522
    assert result.error < 1e-4
    printed = capsys.readouterr().out.split()
    assert printed[:2] == ["True", "522"]
    assert f"{result.error:.2e}" == "9.94e-05"


# -- the pages a user reads: short, self-contained, every link resolves -------------------------
#: README and docs/ pages written by hand (docs/schema.md is generated from the schema code)
PAGES = [
    ROOT / "README.md",
    *sorted(p for p in (ROOT / "docs").glob("*.md") if p.name != "schema.md"),
]


def test_readme_is_read_in_one_sitting():
    assert len(README.splitlines()) <= 350


def test_pages_cite_only_documents_the_user_has():
    for page in PAGES:
        text = page.read_text()
        found = re.findall(r"SPEC|[Ii]ssue \d+", text)
        assert not found, (page.name, found)


def test_every_relative_link_of_the_pages_resolves():
    for page in [*PAGES, ROOT / "docs" / "schema.md"]:
        for target in re.findall(r"\]\(([^)#\s]+)(?:#[^)]*)?\)", page.read_text()):
            if "://" not in target:
                assert (page.parent / target).exists(), (page.name, target)


def test_layout_page_names_every_package():
    layout = (ROOT / "docs" / "layout.md").read_text()
    packages = sorted(p.name for p in (ROOT / "nhplan").iterdir()
                      if (p / "__init__.py").exists())  # fmt: skip
    missing = [name for name in packages if f"nhplan/{name}/" not in layout]
    assert not missing, missing
