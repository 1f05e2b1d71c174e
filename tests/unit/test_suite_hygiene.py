"""The suite cannot hang: every subprocess a test or benchmark starts has a timeout, and
pytest-timeout puts a limit on every test."""

from __future__ import annotations

import ast
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
BLOCKING = {"run", "check_output", "check_call", "call"}  # subprocess functions that wait


def _calls_without_timeout(source: str, name: str) -> list[str]:
    found = []
    for node in ast.walk(ast.parse(source)):
        if not isinstance(node, ast.Call):
            continue
        func = node.func
        keywords = {k.arg for k in node.keywords}
        if isinstance(func, ast.Attribute) and isinstance(func.value, ast.Name):
            if (
                func.value.id == "subprocess"
                and func.attr in BLOCKING
                and "timeout" not in keywords
            ):
                found.append(f"{name}:{node.lineno} subprocess.{func.attr}")
            if func.attr in ("wait", "communicate") and not node.args and "timeout" not in keywords:
                if func.value.id in ("proc", "process", "p"):
                    found.append(f"{name}:{node.lineno} {func.value.id}.{func.attr}")
    return found


def test_every_subprocess_in_tests_and_benchmarks_has_a_timeout():
    files = [*(ROOT / "tests").rglob("*.py"), *(ROOT / "benchmarks").rglob("*.py")]
    missing = [hit for path in files for hit in _calls_without_timeout(path.read_text(), path.name)]
    assert not missing, f"subprocess calls that can hang: {missing}"


def test_the_hygiene_check_finds_a_call_without_timeout():
    source = "import subprocess\nsubprocess.run(['true'])\nproc.wait()\nproc.wait(timeout=1)\n"
    assert len(_calls_without_timeout(source, "probe.py")) == 2


def test_pytest_timeout_limits_every_test():
    config = tomllib.loads((ROOT / "pyproject.toml").read_text())
    options = config["tool"]["pytest"]["ini_options"]
    assert 0 < float(options["timeout"]) <= 600
    assert any(
        req.startswith("pytest-timeout")
        for req in config["project"]["optional-dependencies"]["test"]
    )
