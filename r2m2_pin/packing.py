"""Packed tables for the compiled kernels, laid out from one declaration per leaf.

A table is a NamedTuple whose fields are typed :data:`F1`, :data:`F2`, :data:`F3` (float64
arrays of 1, 2, 3 dimensions), :data:`I1` (int64, 1 dimension) or another such NamedTuple.
From that declaration alone follow the packing order (:func:`leaves`), the packing into one
float and one integer buffer with a layout row per leaf (``pack`` in r2m2_pin.forces), and the
compiled unpacking, whose source :func:`unpack_source` generates into r2m2_pin/force_unpack.py
(``python -m r2m2_pin.packing`` rewrites it; a test checks it is current). No offset or
position is written by hand.
"""

from __future__ import annotations

import sys
import typing
from pathlib import Path
from typing import Annotated

import numpy as np

F1 = Annotated[np.ndarray, ("f", 1)]
F2 = Annotated[np.ndarray, ("f", 2)]
F3 = Annotated[np.ndarray, ("f", 3)]
I1 = Annotated[np.ndarray, ("i", 1)]


def _fields(cls) -> list[tuple[str, object]]:
    hints = typing.get_type_hints(cls, include_extras=True)
    return [(name, hints[name]) for name in cls._fields]


def leaves(cls, prefix: str = "") -> tuple[tuple[str, int, bool], ...]:
    """(dotted name, ndim, integer) of every array of the table ``cls``, in packing order."""
    out = []
    for name, hint in _fields(cls):
        if typing.get_origin(hint) is Annotated:
            kind, ndim = hint.__metadata__[0]
            out.append((prefix + name, ndim, kind == "i"))
        else:  # a nested table
            out.extend(leaves(hint, f"{prefix}{name}."))
    return tuple(out)


def _unpack_expr(cls, counter: list, indent: str) -> str:
    args = []
    for _, hint in _fields(cls):
        if typing.get_origin(hint) is Annotated:
            kind, ndim = hint.__metadata__[0]
            buf = "ints" if kind == "i" else "floats"
            args.append(f"{indent}    _f{ndim}({buf}, layout[{counter[0]}]),")
            counter[0] += 1
        else:
            args.append(_unpack_expr(hint, counter, indent + "    ") + ",")
    return f"{indent}{cls.__name__}(\n" + "\n".join(args) + f"\n{indent})"


def unpack_source(cls, imports: dict[str, str]) -> str:
    """The source of the module r2m2_pin/force_unpack.py: ``unpack_tables(floats, ints,
    layout)`` returning a ``cls`` of views into the buffers; ``imports`` maps each table class
    name to the module it is imported from."""
    lines = [
        '"""Generated from the ForceTables declaration by r2m2_pin.packing (python -m',
        "r2m2_pin.packing): do not edit. tests/unit/test_force_layout.py checks it is current.",
        '"""',
        "",
        "from __future__ import annotations",
        "",
    ]
    for name, module in sorted(imports.items(), key=lambda kv: kv[1]):
        lines.append(f"from {module} import {name}")
    lines += ["from .jit import kernel", "", "", *_VIEWS, "", "", "@kernel",
              "def unpack_tables(floats, ints, layout):",
              f'    """{cls.__name__} of views into the buffers of pack_tables."""',
              "    return " + _unpack_expr(cls, [0], "    ").lstrip(), ""]  # fmt: skip
    return "\n".join(lines)


_VIEWS = [
    "@kernel",
    "def _f1(buf, row):",
    "    return buf[row[0] : row[0] + row[1]]",
    "",
    "",
    "@kernel",
    "def _f2(buf, row):",
    "    return buf[row[0] : row[0] + row[1] * row[2]].reshape((row[1], row[2]))",
    "",
    "",
    "@kernel",
    "def _f3(buf, row):",
    "    n = row[1] * row[2] * row[3]",
    "    return buf[row[0] : row[0] + n].reshape((row[1], row[2], row[3]))",
]

GENERATED = Path(__file__).with_name("force_unpack.py")


def generated_source() -> str:
    """What r2m2_pin/force_unpack.py must hold for today's ForceTables."""
    from .force_tables import ForceTables

    return unpack_source(
        ForceTables, {"ForceTables": ".force_tables", "AeroTables": ".aero.database"}
    )


if __name__ == "__main__":
    GENERATED.write_text(generated_source())
    print(f"wrote {GENERATED.name}", file=sys.stderr)
