"""Pinocchio's calls of the right-hand side from C++ (``dynamics.cpp``), built on first use.

From Python every Pinocchio call costs its Boost.Python crossing: a right-hand side makes about
twenty (kinematics, CoM, joint velocities, gravity, external forces, RNEA, CRBA, the base
solve) for about 5 us of algorithms and 22 us in all. ``dynamics.cpp`` makes them in two calls
on the caller's own ``pinocchio.Model``, ``Data`` and ``fext`` (same algorithms, same inputs;
results equal to round-off).

The extension is compiled against the installed ``pin`` wheel's own headers and libraries (and
the headers of the ``cmeel-eigen`` package) the first time it is needed, with the system's C++
compiler (``CXX``, default ``g++``), in about 10 s, and kept in a cache keyed by its source, the
Pinocchio, NumPy and Python versions: beside this file when the installation is writable, else
in ``$XDG_CACHE_HOME/r2m2-pin`` (``~/.cache``). Without a compiler, headers, or with
``R2M2_NATIVE=0``, :func:`load` returns None and the dynamics make the same calls from Python.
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
_state: dict = {}


def _prefix() -> Path:
    """The pin wheel's cmeel prefix (include/, lib/)."""
    import pinocchio

    path = Path(pinocchio.__file__).resolve()
    for parent in path.parents:
        if parent.name == "cmeel.prefix":
            return parent
    raise FileNotFoundError("pinocchio is not the pin wheel's (no cmeel.prefix)")


def _key() -> str:
    import numpy
    import pinocchio

    versions = f"{pinocchio.__version__} {numpy.__version__} {sys.version} "
    text = SOURCE.read_bytes() + versions.encode() + " ".join(FLAGS).encode()
    return hashlib.sha256(text).hexdigest()[:16]


def _cache_dirs() -> list[Path]:
    user = Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache")) / "r2m2-pin"
    return [Path(__file__).resolve().parent / "__pycache__", user]


def _built(name: str) -> Path | None:
    for folder in _cache_dirs():
        path = folder / (name + sysconfig.get_config_var("EXT_SUFFIX"))
        if path.is_file():
            return path
    return None


def cached() -> bool:
    """Whether the extension is built for this installation (or disabled: nothing to build)."""
    if os.environ.get("R2M2_NATIVE", "1") == "0":
        return True
    try:
        return _built(f"_dynamics_{_key()}") is not None
    except (OSError, ImportError):
        return True


def _compile(name: str) -> Path:
    prefix = _prefix()
    import numpy

    major, minor = sys.version_info[:2]
    cxx = os.environ.get("CXX", "g++")
    if shutil.which(cxx) is None:
        raise FileNotFoundError(f"no C++ compiler {cxx!r}")
    if not (prefix / "include" / "eigen3").is_dir():
        raise FileNotFoundError("Eigen's headers are missing (pip install cmeel-eigen)")
    flags = [
        *FLAGS, f"-DMODULE_NAME={name}",
        f"-I{prefix / 'include'}", f"-I{prefix / 'include' / 'eigen3'}",
        f"-I{sysconfig.get_paths()['include']}", f"-I{numpy.get_include()}",
    ]  # fmt: skip
    libs = [
        f"-L{prefix / 'lib'}", "-lpinocchio_default", f"-lboost_python{major}{minor}",
        "-leigenpy", f"-Wl,-rpath,{prefix / 'lib'}",
    ]  # fmt: skip
    errors = []
    for folder in _cache_dirs():
        try:
            folder.mkdir(parents=True, exist_ok=True)
            target = folder / (name + sysconfig.get_config_var("EXT_SUFFIX"))
            with tempfile.TemporaryDirectory(dir=folder) as tmp:
                out = Path(tmp) / target.name
                run = subprocess.run(
                    [cxx, *flags, str(SOURCE), "-o", str(out), *libs],
                    capture_output=True, text=True, timeout=900,
                )  # fmt: skip
                if run.returncode != 0:
                    raise RuntimeError(run.stderr.strip().splitlines()[-1:] or ["failed"])
                os.replace(out, target)  # atomic: a concurrent build finds it whole or not at all
            for stale in folder.glob("_dynamics_*"):  # builds of other sources or versions
                if stale != target:
                    stale.unlink(missing_ok=True)
            return target
        except (OSError, RuntimeError, subprocess.SubprocessError) as exc:
            errors.append(f"{folder}: {exc}")
    raise RuntimeError("; ".join(errors))


def load():
    """The compiled module (built on first use), or None if it cannot be had (the reason in
    :func:`why_not`)."""
    if "module" in _state:
        return _state["module"]
    module = None
    if os.environ.get("R2M2_NATIVE", "1") == "0":
        _state["why"] = "disabled by R2M2_NATIVE=0"
    else:
        try:
            name = f"_dynamics_{_key()}"
            path = _built(name) or _compile(name)
            loader = importlib.machinery.ExtensionFileLoader(name, str(path))
            spec = importlib.util.spec_from_file_location(name, path, loader=loader)
            module = importlib.util.module_from_spec(spec)
            loader.exec_module(module)
        except Exception as exc:  # noqa: BLE001 - any failure: the Python path does the same
            _state["why"] = f"{type(exc).__name__}: {exc}"
            module = None
    _state["module"] = module
    return module


def why_not() -> str | None:
    """Why :func:`load` gave None (None if it gave the module or was not called)."""
    return _state.get("why")
