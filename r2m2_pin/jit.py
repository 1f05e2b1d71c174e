"""Compiled kernels for the hot path (numba).

The dynamics right-hand side runs hundreds of thousands of times per flight. Its non-Pinocchio
physics (environment, aerodynamics, propulsion, tank models, variable-mass terms, servos) are small
scalar functions of floats; run as CPython bytecode they cost several times more than the
Pinocchio calls they feed. Each domain module therefore writes its hot functions once, in plain
Python on floats, tuples and NumPy arrays, and decorates them with :data:`kernel`: numba compiles
them to machine code on first use and caches the result on disk, so a later process (a Monte Carlo
worker, the next run) loads them in milliseconds. The same functions stay callable from Python, so
the tests exercise exactly the code that flies.

No fast-math: results are IEEE-exact and bit-reproducible between processes. Setting the
environment variable ``NUMBA_DISABLE_JIT=1`` runs every kernel as ordinary Python (for debugging
or coverage). numba's on-disk cache is keyed on the source file of each kernel only, so this module
drops the package's cached kernels whenever any of its source files changed (a stamp of their
hash is kept beside the cache).
"""

from __future__ import annotations

import hashlib
import os
import sys
from pathlib import Path

import numba

NO_CACHE_NOTE = (
    "r2m2: no writable folder for the compiled kernels' cache (NUMBA_CACHE_DIR, the package's "
    "__pycache__, the user's ~/.cache/numba): they are compiled again in every process; set "
    "NUMBA_CACHE_DIR to a writable folder to keep them"
)


def cache_available(py_file: str | None = None) -> bool:
    """Whether numba can keep kernels of ``py_file`` (default: this module) on disk: one of its
    cache locators (NUMBA_CACHE_DIR, the source's __pycache__, the user-wide cache) finds a
    writable folder. Without one, ``cache=True`` would fail at import ("no locator")."""
    from numba.core import caching

    py_file = py_file or __file__
    impl = getattr(caching, "CacheImpl", None) or getattr(caching, "_CacheImpl", None)
    classes = getattr(impl, "_locator_classes", None)
    if not classes:  # another numba: let it decide
        return True
    return any(cls.from_function(cache_available, py_file) is not None for cls in classes)


#: kernels are kept on disk where a cache folder can be written; else compiled in memory
CACHE = bool(numba.config.DISABLE_JIT) or cache_available()
if not CACHE:
    print(NO_CACHE_NOTE, file=sys.stderr, flush=True)

# error_model="numpy": a division by zero gives inf/NaN as in NumPy instead of raising, so a
# state that blows up propagates to the simulation's divergence check (which names it) rather
# than stopping the run inside a kernel.
kernel = numba.njit(cache=CACHE, nogil=True, error_model="numpy")


def _purge_stale_cache(root: Path | None = None) -> None:
    """Drop the cached kernels under ``root`` (default: this package) when any of its source
    files changed since they were compiled (numba checks only the kernel's own file, not the
    files of the kernels it calls)."""
    root = Path(__file__).resolve().parent if root is None else Path(root)
    try:
        sources = sorted(root.rglob("*.py"))
        digest = hashlib.sha256(b"".join(p.read_bytes() for p in sources)).hexdigest()
        stamp = root / "__pycache__" / "kernels.sha256"
        if stamp.is_file() and stamp.read_text() == digest:
            return
        for cached in root.rglob("__pycache__/*.nb[ic]"):
            cached.unlink(missing_ok=True)
        stamp.parent.mkdir(exist_ok=True)
        stamp.write_text(digest)
    except OSError:  # a read-only installation: numba keeps its cache elsewhere
        pass


_purge_stale_cache()


def kernels_cached() -> bool:
    """Whether the compiled force kernel is in numba's on-disk cache, i.e. a run will load the
    kernels rather than compile them (True when JIT is disabled: nothing to compile)."""
    if numba.config.DISABLE_JIT:
        return True
    from .forces import applied_forces

    try:
        return os.path.exists(applied_forces._cache._cache_file._index_path)
    except AttributeError:  # another numba layout: say nothing rather than guess
        return True
