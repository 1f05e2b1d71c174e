"""The wheel is a complete installation: every shipped name works from any working directory,
and commands write into the working directory, never into the installed package.

The wheel is built from this checkout without network (``--no-build-isolation``: setuptools and
wheel come with the test extra) and installed with ``--no-deps`` into a fresh venv that sees
this environment's dependencies through a ``.pth`` line (no download).
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import subprocess
import sys
import sysconfig
from pathlib import Path

import pytest

from ..conftest import ROOT

pytestmark = pytest.mark.slow  # end-to-end: pytest -m "not slow" skips it


def _tree_digest(folder: Path) -> str:
    digest = hashlib.sha256()
    for path in sorted(folder.rglob("*")):
        if path.is_file():
            digest.update(str(path.relative_to(folder)).encode() + path.read_bytes())
    return digest.hexdigest()


@pytest.fixture(scope="module")
def installed(tmp_path_factory) -> Path:
    """bin/ of a fresh venv holding the wheel built from this checkout."""
    base = tmp_path_factory.mktemp("wheel")
    dist = base / "dist"
    build = subprocess.run(
        [sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "-q"]
        + ["-w", str(dist), str(ROOT)],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert build.returncode == 0, build.stderr[-3000:]
    wheel = next(dist.glob("r2m2_pin-*.whl"))
    venv = base / "venv"
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True, timeout=300)
    python = venv / "bin" / "python"
    site = subprocess.run(
        [str(python), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
        capture_output=True,
        text=True,
        check=True,
        timeout=600,
    ).stdout.strip()
    deps = sysconfig.get_paths()["purelib"]  # this environment's packages, .pth files included
    (Path(site) / "_r2m2_test_deps.pth").write_text(f"import site; site.addsitedir({deps!r})\n")
    install = subprocess.run(
        [str(python), "-m", "pip", "install", "-q", "--no-deps", "--no-index", str(wheel)],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert install.returncode == 0, install.stderr[-3000:]
    return venv / "bin"


def _package_dir(bin_dir: Path) -> Path:
    out = subprocess.run(
        [str(bin_dir / "python"), "-c", "import r2m2_pin; print(r2m2_pin.__file__)"],
        capture_output=True,
        text=True,
        check=True,
        cwd="/",
        timeout=600,
    ).stdout.strip()
    return Path(out).parent


def test_the_installed_package_is_the_wheel_not_the_checkout(installed):
    package = _package_dir(installed)
    assert ROOT not in package.parents, package
    assert (package / "data" / "vehicles" / "benchmark-ascent.toml").is_file()
    assert (package / "data" / "urdf" / "benchmark.urdf").is_file()


def _r2m2(bin_dir: Path, cwd: Path, *args: str) -> subprocess.CompletedProcess:
    run = subprocess.run(
        [str(bin_dir / "r2m2"), *args], cwd=cwd, capture_output=True, text=True, timeout=600
    )
    assert run.returncode == 0, run.stderr[-3000:]
    return run


def test_shipped_scenario_and_build_work_from_an_empty_folder(installed, tmp_path):
    data = _package_dir(installed) / "data"
    before = _tree_digest(data)
    run = _r2m2(installed, tmp_path, "simulate", "dropped-sphere", "--out", "out", "--no-plots")
    assert "impact" in run.stdout and (tmp_path / "out" / "summary.json").is_file()
    # the wheel carries the extension's source: its first run builds it and flies on it
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    if shutil.which(os.environ.get("CXX", "g++")) or os.environ.get("CI") == "true":
        assert summary["native"]["path"] == "one-call", summary["native"]
    # the return mission: its phases, guidance package and the descent table (to separation)
    run = _r2m2(installed, tmp_path, "simulate", "booster-return", "--set", "end.time=75",
                "--out", "ret", "--no-plots")  # fmt: skip
    assert "phase separation" in run.stdout and (tmp_path / "ret" / "summary.json").is_file()
    _r2m2(installed, tmp_path, "build", "benchmark")
    written = (tmp_path / "benchmark.urdf").read_text()
    assert written == (ROOT / "urdf" / "benchmark.urdf").read_text()
    _r2m2(installed, tmp_path, "aero", "benchmark")
    assert (tmp_path / "benchmark_ascent.toml").is_file()
    assert _tree_digest(data) == before, "a command wrote into the installed package's data"
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        "benchmark.urdf",
        "benchmark_ascent.toml",
        "out",
        "ret",
    ]
