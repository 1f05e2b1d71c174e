"""Exceptions raised by r2m2-pin.

Every user-facing error carries the file, the field path and the offending value, so the CLI can
print one line and exit non-zero without a traceback.
"""

from __future__ import annotations


class R2M2Error(Exception):
    """Base class of every error the CLI reports as a one-line message."""


class SpecError(R2M2Error):
    """Invalid vehicle or scenario specification.

    Parameters
    ----------
    source : str
        File the spec came from (or ``"<dict>"`` for in-memory specs).
    field : str
        Field path in the spec, e.g. ``engines[2].isp_s``.
    value : object
        The value found there (``None`` when the field is missing).
    message : str
        What is wrong with it.
    """

    def __init__(self, source: str, field: str, value: object, message: str):
        self.source = source
        self.field = field
        self.value = value
        self.message = message
        shown = "" if value is _MISSING else f" = {value!r}"
        super().__init__(f"{source}: {field}{shown}: {message}")


class _Missing:
    def __repr__(self) -> str:
        return "<missing>"


_MISSING = _Missing()
MISSING = _MISSING
