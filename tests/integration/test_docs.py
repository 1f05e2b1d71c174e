"""The documentation: the site builds with --strict (a broken link, a missing page or a bad
API reference fails), every example is listed, the README stays short and starts with the two
commands."""

from __future__ import annotations

import subprocess
import sys

import pytest

from ..conftest import ROOT

pytestmark = pytest.mark.slow


def test_the_site_builds_strictly(tmp_path):
    run = subprocess.run(
        [sys.executable, "-m", "mkdocs", "build", "--strict", "-d", str(tmp_path / "site")],
        cwd=ROOT, capture_output=True, text=True, timeout=300,
        env={"NO_MKDOCS_2_WARNING": "1", **__import__("os").environ},
    )  # fmt: skip
    assert run.returncode == 0, run.stderr[-3000:]
    site = tmp_path / "site"
    assert (site / "index.html").is_file()
    for page in ("return-mission", "legs", "campaigns", "flight-software", "verification"):
        assert (site / page / "index.html").is_file(), page
    reference = (tmp_path / "site" / "reference" / "index.html").read_text()
    assert "simulate" in reference and "ChannelError" in reference


def test_every_example_is_listed_in_the_docs():
    page = (ROOT / "docs" / "examples.md").read_text()
    for script in sorted((ROOT / "examples").glob("*.py")):
        assert f"## {script.stem}" in page, f"{script.name} not in docs/examples.md"


def test_every_page_is_in_the_navigation():
    nav = (ROOT / "mkdocs.yml").read_text()
    for page in (ROOT / "docs").glob("*.md"):
        assert f": {page.name}" in nav, f"{page.name} is not in mkdocs.yml's nav"


def test_the_readme_is_short_and_starts_with_the_two_commands():
    lines = (ROOT / "README.md").read_text().splitlines()
    assert len(lines) <= 150
    assert lines[4] == "```bash" and lines[7] == "```"
    assert lines[5].endswith("r2m2 simulate benchmark-ascent")
    assert lines[6].endswith("pytest -q -n 2")
    ci = (ROOT / ".ci" / "run").read_text()
    assert lines[6] in ci, "the CI runs the README's test command verbatim"
