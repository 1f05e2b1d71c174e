"""Generated from the ForceTables declaration by r2m2_pin.packing (python -m
r2m2_pin.packing): do not edit. tests/unit/test_force_layout.py checks it is current.
"""

from __future__ import annotations

from .aero.database import AeroTables
from .force_tables import ForceTables
from .jit import kernel


@kernel
def _f1(buf, row):
    return buf[row[0] : row[0] + row[1]]


@kernel
def _f2(buf, row):
    return buf[row[0] : row[0] + row[1] * row[2]].reshape((row[1], row[2]))


@kernel
def _f3(buf, row):
    n = row[1] * row[2] * row[3]
    return buf[row[0] : row[0] + n].reshape((row[1], row[2], row[3]))


@kernel
def unpack_tables(floats, ints, layout):
    """ForceTables of views into the buffers of pack_tables."""
    return ForceTables(
        _f1(floats, layout[0]),
        AeroTables(
            _f1(floats, layout[1]),
            _f1(floats, layout[2]),
            _f1(ints, layout[3]),
            _f1(ints, layout[4]),
            _f2(floats, layout[5]),
            _f3(floats, layout[6]),
            _f1(floats, layout[7]),
            _f3(floats, layout[8]),
        ),
        _f2(floats, layout[9]),
        _f2(floats, layout[10]),
        _f2(floats, layout[11]),
        _f2(floats, layout[12]),
        _f1(floats, layout[13]),
        _f1(floats, layout[14]),
        _f2(floats, layout[15]),
        _f2(floats, layout[16]),
        _f2(floats, layout[17]),
        _f2(floats, layout[18]),
        _f2(floats, layout[19]),
        _f2(floats, layout[20]),
        _f2(floats, layout[21]),
        _f2(floats, layout[22]),
        _f2(floats, layout[23]),
        _f2(floats, layout[24]),
        _f2(floats, layout[25]),
        _f1(floats, layout[26]),
    )
