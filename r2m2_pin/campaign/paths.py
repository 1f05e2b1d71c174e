"""Addressing fields of raw (unvalidated) spec mappings by path, for dispersions and overrides.

Path syntax: dotted keys; ``[k]`` indexes a list, ``[*]`` means every element, and a bare word
after a list of named tables picks the element with that ``name`` (``tanks.oxidizer.initial_mass``).
A field written in a file with a unit suffix (``thrust_max_kN``) is found under its SI name
(``thrust_max``) and read / written in SI units.
"""

from __future__ import annotations

import re
from typing import Any

from ..errors import closest
from ..vehicle.spec import UNIT_SUFFIXES

_TOKEN = re.compile(r"\[(\*|\d+)\]|([^.\[\]]+)")


def tokens(path: str) -> list[str | int]:
    """'engines[*].thrust_max' -> ['engines', '*', 'thrust_max'] (ints for indices)."""
    out: list[str | int] = []
    for index, word in _TOKEN.findall(path):
        if index:
            out.append("*" if index == "*" else int(index))
        else:
            out.append(word)
    if not out:
        raise KeyError(f"empty path {path!r}")
    return out


def _children(node: Any, token: str | int, path: str) -> list[Any]:
    if isinstance(node, list):
        if token == "*":
            return node
        if isinstance(token, int):
            if token >= len(node):
                raise KeyError(f"{path}: index {token} out of range ({len(node)} elements)")
            return [node[token]]
        named = [item for item in node if isinstance(item, dict) and item.get("name") == token]
        if not named:
            names = [item.get("name") for item in node if isinstance(item, dict)]
            raise KeyError(f"{path}: no element named {token!r} (have {closest(token, names)})")
        return named
    if isinstance(node, dict):
        if token not in node:
            raise KeyError(f"{path}: no table {token!r} (closest: {closest(token, sorted(node))})")
        return [node[token]]
    raise KeyError(f"{path}: {token!r} is not inside a table or list")


def _parents(raw: dict, path: str) -> tuple[list[dict], str, int | None]:
    """All tables holding the last key of ``path``, that key, and an index into a vector field
    (``payload.com[0]``) or None."""
    parts = tokens(path)
    index = None
    if len(parts) > 1 and isinstance(parts[-1], int) and isinstance(parts[-2], str):
        index = parts[-1]
        parts = parts[:-1]
    nodes: list[Any] = [raw]
    for token in parts[:-1]:
        nodes = [child for node in nodes for child in _children(node, token, path)]
    last = parts[-1]
    if not isinstance(last, str) or last == "*":
        raise KeyError(f"{path}: must end with a field name")
    return nodes, last, index


def _locate_key(table: dict, key: str) -> tuple[str, float]:
    """(key as written, factor to SI) of ``key`` in a table, suffix forms included."""
    if key in table:
        return key, 1.0
    for suffix, factor in UNIT_SUFFIXES.items():
        if key + suffix in table:
            return key + suffix, factor
    raise KeyError(key)


def get_values(raw: dict, path: str) -> list[float]:
    """SI values at ``path`` (one per matched element)."""
    tables, key, index = _parents(raw, path)
    out = []
    for table in tables:
        if not isinstance(table, dict):
            raise KeyError(f"{path}: not a table")
        try:
            written, factor = _locate_key(table, key)
        except KeyError:
            raise KeyError(
                f"{path}: no field {key!r} (closest: {closest(key, sorted(table))})"
            ) from None
        value = table[written]
        if index is not None:
            if not isinstance(value, (list, tuple)) or index >= len(value):
                raise KeyError(f"{path}: {key} has no element {index}")
            value = value[index]
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise KeyError(f"{path}: {value!r} is not a number")
        out.append(float(value) * factor)
    return out


def set_values(raw: dict, path: str, values: list[float] | float) -> None:
    """Write SI values at ``path`` (a scalar is written to every match); a suffixed field is
    replaced by its SI form. A missing last key is created (scenario options with defaults)."""
    tables, key, index = _parents(raw, path)
    if not isinstance(values, list):
        values = [values] * len(tables)
    if len(values) != len(tables):
        raise KeyError(f"{path}: {len(values)} values for {len(tables)} fields")
    for table, value in zip(tables, values):
        if index is not None:
            written, factor = _locate_key(table, key)
            vector = list(table.pop(written))
            vector = [v * factor for v in vector]
            vector[index] = value
            table[key] = vector
            continue
        try:
            written, _ = _locate_key(table, key)
            del table[written]
        except KeyError:
            pass
        table[key] = value


def flatten(overrides: dict, prefix: str = "") -> dict:
    """{'end': {'time': 30}} -> {'end.time': 30}; profile tables {time, value} stay whole."""
    out = {}
    for key, value in overrides.items():
        path = f"{prefix}.{key}" if prefix else str(key)
        if isinstance(value, dict) and value and not {"time", "value"} <= set(value):
            out.update(flatten(value, path))
        else:
            out[path] = value
    return out
