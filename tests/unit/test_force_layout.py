"""The force kernel's packed layout follows from its declarations alone (r2m2_pin.packing):
the generated unpacking is current, packing then unpacking gives back every leaf of a real
plant's tables, and the ``sc`` offsets are the running sums of the declared lengths."""

from __future__ import annotations

import numpy as np

from r2m2_pin import forces
from r2m2_pin.force_unpack import unpack_tables
from r2m2_pin.packing import GENERATED, generated_source, leaves
from r2m2_pin.run import prepare


def test_the_generated_unpacking_is_current():
    assert GENERATED.read_text() == generated_source(), "run: python -m r2m2_pin.packing"


def _leaf(tables, name):
    for part in name.split("."):
        tables = getattr(tables, part)
    return np.asarray(tables)


def test_pack_then_unpack_gives_back_every_leaf():
    plant = prepare("booster-return").plant  # aero tables, fins, RCS, engine dynamics, legs
    floats, ints, layout = forces.pack_tables(plant.tables)
    back = unpack_tables(floats, ints, layout)
    names = [name for name, _, _ in leaves(forces.ForceTables)]
    assert names == [name for name, _, _ in forces.TABLE_LEAVES] and len(names) == layout.shape[0]
    for name, ndim, integer in forces.TABLE_LEAVES:
        want, got = _leaf(plant.tables, name), _leaf(back, name)
        assert got.ndim == ndim and got.dtype == (np.int64 if integer else np.float64), name
        np.testing.assert_array_equal(got, want, err_msg=name)


def test_sc_offsets_are_the_running_sums_of_the_declared_lengths():
    start = 0
    for name, length in forces.SC_LAYOUT:
        assert getattr(forces, name) == start, name
        start += length
    assert forces.N_SCALARS == start
