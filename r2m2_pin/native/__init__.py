"""Pinocchio's calls of the right-hand side from C++ (``dynamics.cpp``), built on first use.

From Python every Pinocchio call costs its Boost.Python crossing: a right-hand side makes about
twenty (kinematics, CoM, joint velocities, gravity, external forces, RNEA, CRBA, the base
solve) for about 5 us of algorithms and 22 us in all. ``dynamics.cpp`` makes them in two calls
on the caller's own ``pinocchio.Model``, ``Data`` and ``fext`` (same algorithms, same inputs;
results equal to round-off).

The extension is compiled against the installed ``pin`` wheel's own headers and libraries (and
the headers of the ``cmeel-eigen`` package) the first time it is needed, with the system's C++
compiler (``CXX``, default ``g++``): about 40 s on two cores and up to about 1.4 GB of memory. It
is kept in a cache keyed by its source, the flags, the Pinocchio, NumPy, cmeel-eigen, Python and
compiler versions: beside this file when the installation is writable, else in
``$XDG_CACHE_HOME/r2m2-pin`` (``~/.cache``), or only in ``R2M2_NATIVE_CACHE`` if set.

* One build at a time per cache folder and key (a file lock): a process that waits uses the
  build the first one made.
* A failed build is remembered for its key (a ``.failed`` file with the compiler's last line),
  so every later process falls back at once instead of compiling again; ``R2M2_NATIVE_RETRY=1``
  (or deleting the file) tries again. A new compiler or library version is a new key.
* A cached library that fails to load is rebuilt once.
* Builds of other keys are kept while recently used (``KEEP_DAYS``), so two environments
  sharing a cache folder do not delete each other's; older ones and leftover temporary build
  folders are removed.

Without a compiler, headers, or with ``R2M2_NATIVE=0``, :func:`load` returns None (the reason
in :func:`why_not`) and the dynamics make the same calls from Python, about 3.4x slower: a
run's summary says which path flew (``summary["native"]``) and the CLI says so on stderr.
"""

from __future__ import annotations

import hashlib
import importlib.machinery
import importlib.util
import os
import shutil
import subprocess
import sys
import sysconfig
import tempfile
import threading
import time
from pathlib import Path

SOURCE = Path(__file__).with_name("dynamics.cpp")
#: compiler flags besides the paths; NDEBUG as Pinocchio's own build (its debug assertions
#: abort the process on a non-finite state, which the simulation reports as a divergence)
FLAGS = (
    "-O2", "-DNDEBUG", "-std=c++17", "-shared", "-fPIC", "-w",
    "-DBOOST_MPL_CFG_NO_PREPROCESSED_HEADERS", "-DBOOST_MPL_LIMIT_LIST_SIZE=30",
    "-DBOOST_MPL_LIMIT_VECTOR_SIZE=30", "-DBOOST_FUSION_INVOKE_MAX_ARITY=12",
    "-DPINOCCHIO_ENABLE_TEMPLATE_INSTANTIATION",
)  # fmt: skip
MODULE = "_dynamics"  # the module's own name; each build's file is named by its key
KEEP_DAYS = 30  # builds of other keys unused this long are removed from a cache folder
STALE_BUILD_S = 3600.0  # a temporary build folder older than this is a leftover
_LOCK = threading.Lock()  # one load per process; _LOADED is written only under it
_LOADED: dict = {}  # "module" (or None) and "why": the process's one loaded extension


def _prefix() -> Path:
    """The pin wheel's cmeel prefix (include/, lib/)."""
    import pinocchio

    path = Path(pinocchio.__file__).resolve()
    for parent in path.parents:
        if parent.name == "cmeel.prefix":
            return parent
    raise FileNotFoundError("pinocchio is not the pin wheel's (no cmeel.prefix)")


def _compiler() -> str:
    return os.environ.get("CXX", "g++")


def _compiler_version(cxx: str) -> str:
    """First line of ``cxx --version`` ("none" without the compiler)."""
    if shutil.which(cxx) is None:
        return "none"
    try:
        run = subprocess.run([cxx, "--version"], capture_output=True, text=True, timeout=30)
    except (OSError, subprocess.SubprocessError):
        return "none"
    return (run.stdout.strip().splitlines() or ["unknown"])[0]


def _package_version(name: str) -> str:
    from importlib import metadata

    try:
        return metadata.version(name)
    except metadata.PackageNotFoundError:
        return "none"


def _key() -> str:
    import numpy
    import pinocchio

    versions = (
        f"{pinocchio.__version__} {numpy.__version__} {sys.version} "
        f"eigen {_package_version('cmeel-eigen')} {_compiler_version(_compiler())} "
    )
    text = SOURCE.read_bytes() + versions.encode() + " ".join((*FLAGS, MODULE)).encode()
    return hashlib.sha256(text).hexdigest()[:16]


def _cache_dirs() -> list[Path]:
    """Where builds are kept: ``R2M2_NATIVE_CACHE`` alone if set, else beside this file, then
    the user's cache."""
    if os.environ.get("R2M2_NATIVE_CACHE"):
        return [Path(os.environ["R2M2_NATIVE_CACHE"])]
    user = Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache")) / "r2m2-pin"
    return [Path(__file__).resolve().parent / "__pycache__", user]


def _library(folder: Path, name: str) -> Path:
    return folder / (name + sysconfig.get_config_var("EXT_SUFFIX"))


def _built(name: str) -> Path | None:
    for folder in _cache_dirs():
        path = _library(folder, name)
        if path.is_file():
            return path
    return None


def _failed(name: str) -> str | None:
    """The remembered reason a build of ``name`` failed, if any (and retries are not asked)."""
    if os.environ.get("R2M2_NATIVE_RETRY", "0") == "1":
        return None
    for folder in _cache_dirs():
        try:
            return (folder / f"{name}.failed").read_text().strip() or "failed"
        except OSError:
            continue
    return None


def cached() -> bool:
    """Whether nothing is left to build: the extension is built for this installation, its
    build failed before (remembered), or it is disabled."""
    if os.environ.get("R2M2_NATIVE", "1") == "0":
        return True
    try:
        name = f"_dynamics_{_key()}"
        return _built(name) is not None or _failed(name) is not None
    except (OSError, ImportError):
        return True


def _prune(folder: Path, keep: Path) -> None:
    """Remove builds of other keys unused for KEEP_DAYS and leftover temporary build folders
    (a build in progress elsewhere is younger than STALE_BUILD_S)."""
    now = time.time()
    for path in folder.glob("_dynamics_*"):
        try:
            age = now - path.stat().st_mtime
            if path.name.startswith(keep.name.split(".")[0]):
                continue
            if path.is_dir() and path.name.startswith("_dynamics_build") and age > STALE_BUILD_S:
                shutil.rmtree(path, ignore_errors=True)
            elif path.is_file() and age > KEEP_DAYS * 86400.0:
                path.unlink(missing_ok=True)
        except OSError:
            continue


class _FileLock:
    """An exclusive advisory lock on a file (POSIX flock; a no-op where there is none)."""

    def __init__(self, path: Path):
        self.path, self.fd = path, None

    def __enter__(self):
        self.fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
        try:
            import fcntl

            fcntl.flock(self.fd, fcntl.LOCK_EX)
        except ImportError:  # no flock on this platform: builds may race; os.replace keeps
            pass  # the library whole
        return self

    def __exit__(self, *exc):
        os.close(self.fd)  # closing releases the lock


def _compile_into(folder: Path, name: str) -> Path:
    """Build ``name`` into ``folder`` under its lock (or use the build another process made
    while this one waited); a failure is remembered there."""
    folder.mkdir(parents=True, exist_ok=True)
    target = _library(folder, name)
    with _FileLock(folder / f"{name}.lock"):
        if target.is_file():
            return target  # built by the process that held the lock
        try:
            _run_compiler(folder, target, name)
        except RuntimeError as exc:
            (folder / f"{name}.failed").write_text(f"{exc}\n")
            raise
    (folder / f"{name}.failed").unlink(missing_ok=True)
    _prune(folder, target)
    return target


def _run_compiler(folder: Path, target: Path, name: str) -> None:
    prefix = _prefix()
    import numpy

    major, minor = sys.version_info[:2]
    cxx = _compiler()
    if shutil.which(cxx) is None:
        raise RuntimeError(f"no C++ compiler {cxx!r} (install g++ or set CXX)")
    if not (prefix / "include" / "eigen3").is_dir():
        raise RuntimeError("Eigen's headers are missing (pip install cmeel-eigen)")
    flags = [
        *FLAGS, f"-DMODULE_NAME={MODULE}",
        f"-I{prefix / 'include'}", f"-I{prefix / 'include' / 'eigen3'}",
        f"-I{sysconfig.get_paths()['include']}", f"-I{numpy.get_include()}",
    ]  # fmt: skip
    libs = [
        f"-L{prefix / 'lib'}", "-lpinocchio_default", f"-lboost_python{major}{minor}",
        "-leigenpy", f"-Wl,-rpath,{prefix / 'lib'}",
    ]  # fmt: skip
    with tempfile.TemporaryDirectory(dir=folder, prefix="_dynamics_build") as tmp:
        out = Path(tmp) / target.name
        try:
            run = subprocess.run(
                [cxx, *flags, str(SOURCE), "-o", str(out), *libs],
                capture_output=True, text=True, timeout=900,
            )  # fmt: skip
        except (OSError, subprocess.SubprocessError) as exc:
            raise RuntimeError(f"{cxx}: {exc}") from exc
        if run.returncode != 0:
            last = (run.stderr.strip().splitlines() or ["failed"])[-1]
            raise RuntimeError(f"{cxx} exited {run.returncode}: {last}")
        os.replace(out, target)  # atomic: a reader finds it whole or not at all


def _compile(name: str) -> Path:
    """Build ``name`` in the first cache folder that can hold it."""
    errors = []
    for folder in _cache_dirs():
        try:
            return _compile_into(folder, name)
        except RuntimeError as exc:  # the compiler failed: the same anywhere else
            raise RuntimeError(str(exc)) from None
        except OSError as exc:  # this folder is not writable: the next one
            errors.append(f"{folder}: {exc}")
    raise RuntimeError("no writable cache folder: " + "; ".join(errors))


def _import(path: Path):
    loader = importlib.machinery.ExtensionFileLoader(MODULE, str(path))
    spec = importlib.util.spec_from_file_location(MODULE, path, loader=loader)
    module = importlib.util.module_from_spec(spec)
    loader.exec_module(module)
    return module


def _load(name: str):
    path = _built(name)
    if path is not None:
        try:
            module = _import(path)
            os.utime(path)  # recently used: kept by other environments' pruning
            return module
        except ImportError:  # a broken or foreign library: build it again
            path.unlink(missing_ok=True)
    reason = _failed(name)
    if reason is not None:
        raise RuntimeError(f"the build failed before ({reason}); R2M2_NATIVE_RETRY=1 retries")
    return _import(_compile(name))


def check_environment() -> None:
    """The native build's environment variables, checked: R2M2_NATIVE and R2M2_NATIVE_RETRY
    are 0 or 1, R2M2_NATIVE_CACHE and CXX are not empty when set."""
    from ..errors import SpecError

    for name in ("R2M2_NATIVE", "R2M2_NATIVE_RETRY"):
        value = os.environ.get(name)
        if value is not None and value not in ("0", "1"):
            raise SpecError("environment", name, value, "expected 0 or 1")
    for name in ("R2M2_NATIVE_CACHE", "CXX"):
        value = os.environ.get(name)
        if value is not None and not value.strip():
            raise SpecError("environment", name, value, "is set but empty: unset it or name one")


def load():
    """The compiled module (built on first use), or None if it cannot be had (the reason in
    :func:`why_not`). Thread-safe: one load per process. A malformed environment variable
    (:func:`check_environment`) is a SpecError."""
    check_environment()
    with _LOCK:
        if "module" in _LOADED:
            return _LOADED["module"]
        module = None
        if os.environ.get("R2M2_NATIVE", "1") == "0":
            _LOADED["why"] = "disabled by R2M2_NATIVE=0"
        else:
            try:
                module = _load(f"_dynamics_{_key()}")
            except Exception as exc:  # noqa: BLE001 - any failure: the Python path does the same
                _LOADED["why"] = f"{type(exc).__name__}: {exc}"
                module = None
        _LOADED["module"] = module
        return module


def why_not() -> str | None:
    """Why :func:`load` gave None (None if it gave the module or was not called)."""
    return _LOADED.get("why")
