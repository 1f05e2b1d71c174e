"""Exceptions raised by r2m2-pin, and the CLI's exit code of each.

Every user-facing error carries the file, the field path and the offending value, so the CLI can
print one line and exit non-zero without a traceback. Exit codes: 0 ok, 1 a run ended abnormally
(diverged, aborted, error), 2 bad input (:class:`SpecError`), 3 an I/O or system fault
(:class:`OutputError`, :class:`ClusterError`), 4 an internal error (a bug), 130 interrupted.
"""

from __future__ import annotations

import difflib

MAX_VALUE_CHARS = 80  # a value quoted in a message is cut to this many characters


class R2M2Error(Exception):
    """Base class of every error the CLI reports as a one-line message (exit status 2)."""

    exit_code = 2


FILE = "<file>"  # the field of an error about a whole file


class SpecError(R2M2Error):
    """Invalid vehicle or scenario specification, or any other bad input file or argument.

    Parameters
    ----------
    source : str
        File the spec came from (or ``"<dict>"`` for in-memory specs, ``"--set"`` ...).
    field : str
        Field path in the spec, e.g. ``engines[2].isp_s`` (``<file>`` for the file itself).
    value : object
        The value found there (:data:`MISSING` when the field is missing).
    message : str
        What is wrong with it.
    """

    def __init__(self, source: str, field: str, value: object, message: str):
        self.source = source
        self.field = field
        self.value = value
        self.message = message
        shown = "" if value is _MISSING else f" = {short(value)}"
        where = "" if field in ("", FILE) else f"{field}{shown}: "  # (the file itself: no field)
        super().__init__(f"{source}: {where}{message}")


class OutputError(R2M2Error):
    """A result could not be written (disk full, file too large, no permission): exit 3."""

    exit_code = 3

    def __init__(self, path: str, reason: str):
        self.path, self.reason = path, reason
        super().__init__(f"{path}: could not write: {reason}")


class ClusterError(R2M2Error):
    """The Dask scheduler cannot be reached or the cluster failed: exit 3."""

    exit_code = 3


def short(value: object, limit: int = MAX_VALUE_CHARS) -> str:
    """``repr(value)``, cut to ``limit`` characters so a message stays one short line."""
    text = repr(value).replace("\n", " ")
    return text if len(text) <= limit else text[: limit - 3] + "..."


def did_you_mean(word: object, options) -> str:
    """The text ' (did you mean x?)' for the option closest to ``word``, or '' if none is
    close."""
    near = difflib.get_close_matches(str(word), [str(o) for o in options], n=1, cutoff=0.6)
    return f" (did you mean {near[0]}?)" if near else ""


def closest(word: object, options, n: int = 3) -> str:
    """The few options closest to ``word``, as text for a message ("a, b, c" or "a, b, ...
    (12 in all)"), so a list of choices never floods the line."""
    options = [str(o) for o in options]
    if len(options) <= n:
        return ", ".join(options) if options else "none"
    near = difflib.get_close_matches(str(word), options, n=n, cutoff=0.0)
    return f"{', '.join(near)}, ... ({len(options)} in all)"


class _Missing:
    def __repr__(self) -> str:
        return "<missing>"


_MISSING = _Missing()
MISSING = _MISSING
