"""The native extension's build cache: one build at a time, failures remembered, broken
libraries rebuilt, other environments' builds kept, leftovers removed. A stand-in compiler (a
shell script) counts its calls and "builds" by copying the real library, so each case takes
a second, not a C++ build."""

from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path

import pytest

from r2m2_pin import native
from tests.helpers import stand_in_compiler as _compiler

PROBE = (
    "from r2m2_pin import native; m = native.load(); "
    "print('loaded' if m is not None and hasattr(m, 'NativeRhs') else 'none', native.why_not())"
)


def _env(tmp: Path, cc: Path, **extra) -> dict:
    env = dict(os.environ, CXX=str(cc), R2M2_NATIVE_CACHE=str(tmp / "cache"), **extra)
    env.pop("R2M2_NATIVE", None)
    return env


def _probe(env: dict) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-c", PROBE], env=env, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)  # fmt: skip


def _result(proc: subprocess.Popen) -> str:
    out, err = proc.communicate(timeout=120)
    assert proc.returncode == 0, err[-1500:]
    return out.strip()


def _calls(tmp: Path) -> int:
    path = tmp / "calls.txt"
    return len(path.read_text().splitlines()) if path.exists() else 0


@pytest.fixture(scope="module")
def real_library() -> Path:
    if native.load() is None:
        if os.environ.get("CI") == "true":
            pytest.fail(f"the native extension is missing in CI: {native.why_not()}")
        pytest.skip(native.why_not())
    return Path(native.load().__file__)


def test_one_build_at_a_time_and_waiting_processes_use_it(tmp_path, real_library):
    env = _env(tmp_path, _compiler(tmp_path, real_library, delay=2.0))
    procs = [_probe(env) for _ in range(3)]
    outs = [_result(p) for p in procs]
    assert outs == ["loaded None"] * 3, outs
    assert _calls(tmp_path) == 1  # the two that waited found the first one's build
    assert not list((tmp_path / "cache").glob("_dynamics_build*"))  # no temporary folder left


def test_a_failed_build_is_remembered_and_retried_on_request(tmp_path):
    env = _env(tmp_path, _compiler(tmp_path, None, fail=True))
    first = _result(_probe(env))
    assert first.startswith("none") and "stand-in failure" in first, first
    second = _result(_probe(env))
    assert "failed before" in second and "stand-in failure" in second, second
    assert _calls(tmp_path) == 1  # not compiled again by the second process
    _result(_probe(dict(env, R2M2_NATIVE_RETRY="1")))
    assert _calls(tmp_path) == 2


def test_a_broken_cached_library_is_rebuilt(tmp_path, real_library):
    env = _env(tmp_path, _compiler(tmp_path, real_library))
    assert _result(_probe(env)) == "loaded None"
    (library,) = (tmp_path / "cache").glob("_dynamics_*.so")
    library.write_bytes(b"not a shared library")
    assert _result(_probe(env)) == "loaded None"
    assert _calls(tmp_path) == 2
    assert library.stat().st_size > 1000


def test_builds_of_other_environments_are_kept_while_recent(tmp_path, real_library):
    cache = tmp_path / "cache"
    cache.mkdir()
    suffix = Path(real_library).name.split(".", 1)[1]
    recent = cache / f"_dynamics_0123456789abcdef.{suffix}"
    old = cache / f"_dynamics_fedcba9876543210.{suffix}"
    leftover = cache / "_dynamics_buildabc123"
    for path in (recent, old):
        path.write_bytes(b"x")
    leftover.mkdir()
    (leftover / "partial.so").write_bytes(b"x")
    day = 86400.0
    now = time.time()
    os.utime(old, (now - (native.KEEP_DAYS + 1) * day,) * 2)
    os.utime(leftover, (now - 2 * native.STALE_BUILD_S,) * 2)
    env = _env(tmp_path, _compiler(tmp_path, real_library))
    assert _result(_probe(env)) == "loaded None"
    assert recent.exists()  # another environment's build, used lately
    assert not old.exists() and not leftover.exists()


def test_the_key_follows_the_compiler_and_eigen(tmp_path, monkeypatch):
    key = native._key()
    monkeypatch.setenv("CXX", str(_compiler(tmp_path, None)))
    assert native._key() != key
    monkeypatch.delenv("CXX")
    monkeypatch.setattr(native, "_package_version", lambda name: "0.0.0")
    assert native._key() != key
