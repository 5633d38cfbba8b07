"""The project's files never cite an issue by its number: a user cannot look it up, so a target is named by what
it checks. Scanned: README.md, dvc.yaml, params.yaml, Makefile and every text file under src/, notebooks/, docs/,
benchmarks/, tests/, profiles/ and examples/. A link to another project's issue tracker (a URL) is allowed."""

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
FILES = ("README.md", "dvc.yaml", "params.yaml", "Makefile")
FOLDERS = ("src", "notebooks", "docs", "benchmarks", "tests", "profiles", "examples")
SUFFIXES = {".py", ".md", ".ipynb", ".yaml", ".yml", ".toml", ".txt", ".cfg"}
CITATION = re.compile(r"\b[Ii]ssues? ?#?\d+|\b[Ii]ssue-\d+|(?:^|[\s(\[,;])#\d{1,3}\b", re.M)


def project_files() -> list[Path]:
    found = [ROOT / name for name in FILES if (ROOT / name).is_file()]
    for folder in FOLDERS:
        found += sorted(path for path in (ROOT / folder).rglob("*")
                        if path.is_file() and path.suffix in SUFFIXES and "egg-info" not in str(path))
    return found


def citations(text: str) -> list[str]:
    """Every issue citation in `text`, with the line it is on."""
    return [line.strip() for line in text.splitlines() if CITATION.search(line)]


@pytest.mark.parametrize("text, cited", [
    ("the SLAM-branch accuracy target: median <= 0.20", False),
    ("Issue 13's target: median <= 0.20", True),
    ("see issue 11, section 1", True),
    ("fixed in #42.", True),
    ("the pre-issue-13 choice", True),
    ("style='color:#555'", False),
    ("https://github.com/isl-org/Open3D/issues/7270", False),
])
def test_the_pattern_tells_a_citation_from_other_text(text, cited):
    assert bool(citations(text)) is cited


def test_no_file_of_the_project_cites_an_issue_number():
    files = project_files()
    assert len(files) > 100 and ROOT / "README.md" in files
    this = Path(__file__).resolve()
    found = {str(path.relative_to(ROOT)): hits for path in files if path.resolve() != this
             and (hits := citations(path.read_text(errors="replace")))}
    assert not found, found
