"""Every reference in the code, configuration and docs resolves inside the repository: a path a docstring,
comment or document names exists (generated outputs under data/, reports/ and outputs/ aside), a section a
document is cited by (docs/<name>.md, "<section>") is one of its headings, and nothing cites documents that do
not ship with the project."""

from __future__ import annotations

import re
import subprocess

import pytest

from pipeline.study.params import ROOT

#: the history of the project cites what it replaced; everything else must resolve
EXCLUDED = {"CHANGELOG.md"}
SUFFIXES = (".py", ".md", ".yaml", ".toml", ".cfg")
PATH = re.compile(r"(?<![\w./-])((?:robot|controller|pipeline|conf|docs|tests|tools|gaitmap|sensitivity)/[\w./-]*\w)")
SECTION = re.compile(r"(docs/[\w-]+\.md)`?,\s*\n?\s*(?:#\s*)?\"([^\"]+)\"")
GENERATED = ("data/", "reports/", "outputs/")
OUTSIDE = re.compile(r"shared[/]reference|controller\.md section|a1_model\.md|hardware_logs\.md|\.\.[/]shared")


def _files() -> list[str]:
    listed = subprocess.run(["git", "ls-files"], cwd=ROOT, capture_output=True, text=True, check=True).stdout
    return [f for f in listed.split() if f.endswith(SUFFIXES) and f not in EXCLUDED and (ROOT / f).is_file()]


FILES = _files()


def _headings(doc: str) -> set[str]:
    text = (ROOT / doc).read_text()
    return {re.sub(r"^#+\s*", "", line).strip() for line in text.splitlines() if line.startswith("#")}


def test_the_walk_sees_the_project():
    assert len(FILES) > 100 and "controller/bounding.py" in FILES and "README.md" in FILES


@pytest.mark.parametrize("name", FILES)
def test_every_path_a_file_names_exists(name):
    text = (ROOT / name).read_text()
    missing = set()
    for token in PATH.findall(text):
        token = token.rstrip(".")
        if any(c in token for c in "<>{}*$") or token.startswith(GENERATED):
            continue
        if not (ROOT / token).exists() and not (ROOT / token.split(":")[0]).exists():
            missing.add(token)
    assert not missing, f"{name} names paths that do not exist: {sorted(missing)}"


@pytest.mark.parametrize("name", FILES)
def test_every_cited_section_is_a_heading(name):
    text = (ROOT / name).read_text()
    wrong = []
    for doc, section in SECTION.findall(text):
        section = re.sub(r"\s*\n\s*(#\s*)?", " ", section)
        if not (ROOT / doc).exists():
            wrong.append(f"{doc} (no such document)")
        elif not any(h == section or h.startswith(section) for h in _headings(doc)):
            wrong.append(f'{doc}, "{section}"')
    assert not wrong, f"{name} cites sections that do not exist: {wrong}"


@pytest.mark.parametrize("name", FILES)
def test_nothing_cites_documents_outside_the_project(name):
    hits = [line.strip() for line in (ROOT / name).read_text().splitlines() if OUTSIDE.search(line)]
    if name == "tests/test_references.py":
        hits = [h for h in hits if "OUTSIDE = " not in h]
    assert not hits, f"{name} cites documents that are not in the repository: {hits[:3]}"
