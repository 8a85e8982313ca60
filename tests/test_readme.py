"""README.md is the entry page: its tables of steps and knobs are the step files' own (made by
`lesson-app steps --markdown`, put in place by `lesson-app steps --write-readme README.md`), every
relative link in it and in docs/*.md reaches a file, and it stays short."""

from __future__ import annotations

import re
import shutil
from pathlib import Path

import pytest

from lesson_app import steps as steps_module
from lesson_app import steps_command
from lesson_app.cli import main

ROOT = Path(__file__).resolve().parent.parent
README = ROOT / "README.md"
PAGES = [README, *sorted((ROOT / "docs").glob("*.md"))]
REGENERATE = "lesson-app steps --write-readme README.md"


def test_readme_tables_are_the_step_files():
    text = README.read_text(encoding="utf-8")
    for name, table in steps_command.tables().items():
        assert steps_command.between(text, name) == table, (
            f"README.md's table of {name} differs from the step files; run `{REGENERATE}`")


def test_a_copy_of_the_tables_goes_stale_when_a_knob_is_added(tmp_path):
    """The check above is not vacuous: a knob added to a step file changes the knob table, and
    the README's copy no longer passes."""
    folder = tmp_path / "steps"
    shutil.copytree(steps_module.resources.steps_dir(), folder)
    with open(folder / "02_pcf.toml", "a", encoding="utf-8") as f:
        f.write('\n[[knobs]]\nname = "rotate"\ntype = "bool"\ndefault = false\n'
                'help = "rotate the kernel per pixel"\n')
    edited = steps_module.load_all(folder)
    table = steps_command.knobs_table(edited)
    assert "| `rotate` | 2 | bool | `false` |  | rotate the kernel per pixel |" in table
    assert steps_command.between(README.read_text(encoding="utf-8"), "knobs") != table


def test_write_readme_puts_the_tables_between_the_markers(tmp_path, capsys):
    text = README.read_text(encoding="utf-8")
    emptied = text
    for name in steps_command.MARKERS:
        emptied = emptied.replace(steps_command.between(text, name), "| stale |")
    copy = tmp_path / "README.md"
    copy.write_text(emptied, encoding="utf-8")
    assert main(["steps", "--write-readme", str(copy)]) == 0
    written = copy.read_text(encoding="utf-8")
    for name, table in steps_command.tables().items():
        assert steps_command.between(written, name) == table
    assert main(["steps", "--write-readme", str(copy)]) == 0  # a second run changes nothing
    assert copy.read_text(encoding="utf-8") == written
    assert "already up to date" in capsys.readouterr().out


def test_write_readme_without_markers_is_bad_input(tmp_path, capsys):
    copy = tmp_path / "README.md"
    copy.write_text("# no tables here\n", encoding="utf-8")
    assert main(["steps", "--write-readme", str(copy)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "<!-- steps:begin -->" in err[0]
    assert copy.read_text(encoding="utf-8") == "# no tables here\n"


def test_markdown_prints_both_tables_and_plain_steps_lists_them(capsys):
    assert main(["steps", "--markdown"]) == 0
    tables = steps_command.tables()
    assert capsys.readouterr().out == f"{tables['steps']}\n\n{tables['knobs']}\n"
    assert main(["steps"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].split() == ["#", "id", "slide", "title"]
    assert len(lines) == 1 + len(steps_module.all_steps())


def test_every_knob_of_every_step_is_in_the_table_once():
    table = steps_command.tables()["knobs"]
    names = [row.split("|")[1].strip().strip("`") for row in table.splitlines()[2:]]
    assert len(names) == len(set(names))
    for step in steps_module.all_steps():
        assert set(step.knobs) <= set(names), step.id


def test_readme_is_at_most_200_lines():
    lines = README.read_text(encoding="utf-8").count("\n")
    assert lines <= 200, f"README.md has {lines} lines; move detail into a page under docs/"


# -- links ------------------------------------------------------------------------------------
_LINK = re.compile(r"!?\[[^\]]*\]\(([^)\s]+)(?:\s+\"[^\"]*\")?\)")


def _prose(text: str) -> str:
    """The text without fenced code blocks and inline code, where brackets are not links."""
    text = re.sub(r"^```.*?^```", "", text, flags=re.S | re.M)
    return re.sub(r"`[^`\n]*`", "", text)


def _anchors(path: Path) -> set[str]:
    """GitHub's anchors for a page's headings: lower case, punctuation dropped, spaces to `-`."""
    heads = re.findall(r"^#{1,6}\s+(.*?)\s*$", _prose(path.read_text(encoding="utf-8")), flags=re.M)
    return {re.sub(r"[^\w\- ]", "", h.lower()).replace(" ", "-") for h in heads}


def _links():
    for page in PAGES:
        for target in dict.fromkeys(_LINK.findall(_prose(page.read_text(encoding="utf-8")))):
            if not re.match(r"[a-z]+:", target):  # http:, https:, mailto:
                yield pytest.param(page, target, id=f"{page.relative_to(ROOT)}->{target}")


@pytest.mark.parametrize("page, target", list(_links()))
def test_relative_link_points_at_a_file(page, target):
    file, _, anchor = target.partition("#")
    path = (page.parent / file).resolve() if file else page
    assert path.is_file(), f"{page.relative_to(ROOT)}: link to {target}: no such file"
    if anchor and path.suffix == ".md":
        assert anchor in _anchors(path), f"{page.relative_to(ROOT)}: link to {target}: no such heading"


def test_every_page_under_docs_is_linked_from_the_readme():
    text = _prose(README.read_text(encoding="utf-8"))
    linked = {(ROOT / t.partition("#")[0]).resolve() for t in _LINK.findall(text)}
    for page in PAGES[1:]:
        assert page.resolve() in linked, f"README.md does not link {page.relative_to(ROOT)}"
