"""Every file r2m2-pin reads or writes goes through here.

Reading: a missing file, a folder, an unreadable or non-UTF-8 file, an oversized file, or a
damaged JSON / NPZ file becomes a one-line :class:`~r2m2_pin.errors.SpecError` naming the file.
A run can also read from memory: inside :func:`provided` every read is served from a mapping
(absolute path -> bytes) and nothing is read from disk, which is how Monte Carlo workers fly runs
whose files live on the client's machine only; :func:`recording` collects such a mapping.
Writing: each file is written under a temporary name in its folder and renamed into place
(atomic on POSIX), so a reader never sees half a file; an I/O failure (disk full, file size
limit, permission) removes the temporary file and raises :class:`~r2m2_pin.errors.OutputError`.
"""

from __future__ import annotations

import contextlib
import contextvars
import io
import json
import os
import tomllib
import uuid
import zipfile
from collections.abc import Callable, Iterator
from pathlib import Path

from .errors import MISSING, OutputError, SpecError

MAX_INPUT_BYTES = 64 * 1024 * 1024  # no spec, table or profile is anywhere near this


_PROVIDED: contextvars.ContextVar[dict[str, bytes] | None] = contextvars.ContextVar(
    "r2m2_provided_files", default=None
)
_RECORDING: contextvars.ContextVar[dict[str, bytes] | None] = contextvars.ContextVar(
    "r2m2_recorded_files", default=None
)


def _key(path: str | Path) -> str:
    return os.path.abspath(path)


@contextlib.contextmanager
def provided(files: dict[str, bytes]) -> Iterator[None]:
    """Serve every read (and :func:`is_file`) from ``files`` (absolute path -> bytes) in this
    context; a file not in the mapping is "not found"."""
    token = _PROVIDED.set(files)
    try:
        yield
    finally:
        _PROVIDED.reset(token)


@contextlib.contextmanager
def recording() -> Iterator[dict[str, bytes]]:
    """Collect every file read in this context into the yielded mapping (for :func:`provided`)."""
    files: dict[str, bytes] = {}
    token = _RECORDING.set(files)
    try:
        yield files
    finally:
        _RECORDING.reset(token)


def is_file(path: str | Path) -> bool:
    """``Path(path).is_file()``, or whether the provided mapping holds it. While recording, a
    file checked for is recorded too (a spec checks that its tables exist)."""
    files = _PROVIDED.get()
    if files is not None:
        return _key(path) in files
    found = Path(path).is_file()
    if found and _RECORDING.get() is not None:
        read_bytes(path)
    return found


def is_dir(path: str | Path) -> bool:
    """``Path(path).is_dir()`` (never, when reading from a provided mapping)."""
    return False if _PROVIDED.get() is not None else Path(path).is_dir()


def _fail(path, message: str):
    raise SpecError(str(path), "<file>", MISSING, message) from None


def read_bytes(path: str | Path, what: str = "file") -> bytes:
    """The bytes of ``path``; every way of not being a readable file is a SpecError."""
    path = Path(path)
    files = _PROVIDED.get()
    if files is not None:
        if _key(path) not in files:
            _fail(path, f"{what} not found (not among the files the client sent)")
        return files[_key(path)]
    data = _read(path, what)
    recorded = _RECORDING.get()
    if recorded is not None:
        recorded[_key(path)] = data
    return data


def _read(path: Path, what: str) -> bytes:
    try:
        if path.is_dir():
            _fail(path, f"is a folder, not a {what}")
        size = path.stat().st_size
        if size > MAX_INPUT_BYTES:
            _fail(path, f"{size} bytes is too large for a {what} (limit {MAX_INPUT_BYTES})")
        return path.read_bytes()
    except FileNotFoundError:
        _fail(path, f"{what} not found")
    except PermissionError:
        _fail(path, f"{what} cannot be read (permission denied)")
    except OSError as exc:
        _fail(path, f"{what} cannot be read ({exc.strerror or exc})")


def read_text(path: str | Path, what: str = "file") -> str:
    """UTF-8 text of ``path`` (binary or other encodings are a SpecError)."""
    data = read_bytes(path, what)
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        _fail(path, f"not a UTF-8 text {what} (undecodable byte at offset {exc.start})")
    if "\x00" in text:
        _fail(path, f"not a text {what} (contains NUL bytes)")
    return text


def read_toml(path: str | Path, what: str = "file") -> dict:
    """Parsed TOML of ``path``; a syntax error names the file and the line."""
    text = read_text(path, what)
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        _fail(path, f"not valid TOML: {exc}")
    except RecursionError:  # arrays or tables nested thousands deep
        _fail(path, "not a usable TOML file: values nested too deeply")


def read_json(path: str | Path, what: str = "file") -> object:
    """Parsed JSON of ``path``; a damaged file names itself."""
    text = read_text(path, what)
    try:
        return json.loads(text)
    except RecursionError:
        _fail(path, f"damaged {what}: values nested too deeply")
    except json.JSONDecodeError as exc:
        _fail(path, f"damaged {what}: not valid JSON ({exc.msg} at line {exc.lineno})")


def read_npz(path: str | Path, what: str = "time-series file") -> dict:
    """Arrays of an ``.npz`` file; a truncated or damaged archive names itself."""
    import numpy as np

    raw = read_bytes(path, what)  # existence, kind and size, with their messages
    try:
        with np.load(io.BytesIO(raw), allow_pickle=False) as data:
            return {k: data[k] for k in data.files}
    except (zipfile.BadZipFile, ValueError, OSError, EOFError, KeyError) as exc:
        _fail(path, f"damaged {what} ({type(exc).__name__}: {exc})")


# ------------------------------------------------------------------------------ writing
def ensure_folder(path: str | Path, what: str = "output folder", create: bool = True) -> Path:
    """Check that files can be written into ``path`` before any work is done, creating it (and
    its parents) unless ``create`` is False (then its nearest existing ancestor is checked and
    nothing is created). A file in the way or an unwritable folder is a SpecError."""
    path = Path(path)
    if path.exists() and not path.is_dir():
        _fail(path, f"is a file, not a folder (choose another {what})")
    if not create and not path.exists():
        ancestor = path.parent
        while not ancestor.exists() and ancestor != ancestor.parent:
            ancestor = ancestor.parent
        if not ancestor.is_dir():
            _fail(path, f"cannot be created: {ancestor} is a file (choose another {what})")
        _probe(ancestor, path, what)
        return path
    try:
        path.mkdir(parents=True, exist_ok=True)
    except FileExistsError:
        _fail(path, f"cannot be created: a file is in the way (choose another {what})")
    except NotADirectoryError:
        _fail(path, f"cannot be created: a parent is a file (choose another {what})")
    except PermissionError:
        _fail(path, f"cannot be created (permission denied; choose another {what})")
    except OSError as exc:
        _fail(path, f"cannot be created ({exc.strerror or exc})")
    _probe(path, path, what)
    return path


def _probe(folder: Path, named: Path, what: str) -> None:
    probe = folder / f".r2m2-write-test-{uuid.uuid4().hex[:8]}"
    try:
        probe.write_bytes(b"")
        probe.unlink()
    except OSError as exc:
        _fail(named, f"{what} is not writable ({exc.strerror or exc})")


def write_atomic(path: str | Path, write: Callable[[Path], None]) -> Path:
    """Call ``write(tmp)`` on a temporary path beside ``path``, then rename it into place."""
    path = Path(path)
    tmp = path.with_name(f".{path.name}.tmp-{uuid.uuid4().hex[:8]}")
    try:
        write(tmp)
        os.replace(tmp, path)
    except OSError as exc:
        tmp.unlink(missing_ok=True)
        raise OutputError(str(path), exc.strerror or str(exc)) from None
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    return path


def write_text_atomic(path: str | Path, text: str) -> Path:
    """UTF-8 ``text`` to ``path``, atomically."""
    return write_atomic(path, lambda tmp: tmp.write_text(text, encoding="utf-8"))
