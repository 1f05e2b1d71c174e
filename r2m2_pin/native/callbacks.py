"""The tank, force and RKMK4 kernels as C callbacks of the native right-hand side and step
(``NativeRhs`` in ``dynamics.cpp``): the same compiled functions (r2m2_pin.model.base_parameters,
r2m2_pin.forces.applied_forces_packed, r2m2_pin.integrator's stage algebra) behind a C signature
of plain pointers, so one call from Python runs a whole evaluation, or a whole step. numba
compiles them once and caches them like the kernels.

Every array is passed by its data pointer; ``dims`` (N_DIMS,) gives their sizes, in DIMS
order: the packed tables' float and integer buffers and layout rows, nq, nv, the extra state,
engines, fins, tanks, the held-input buffer and the tank table's columns.
"""

from __future__ import annotations

from numba import carray, cfunc, types

from ..forces import N_SCALARS, applied_forces_packed
from ..integrator import _finish, _next_stage, _stage
from ..jit import CACHE
from ..model import base_parameters

#: the entries of ``dims``
DIMS = (
    "floats ints layout_rows nq nv nx ne nf nt held tank_columns"
).split()  # fmt: skip
N_DIMS = len(DIMS)
(D_FLOATS, D_INTS, D_LAYOUT, D_NQ, D_NV, D_NX, D_NE, D_NF, D_NT, D_HELD, D_TANK_COLS) = range(11)

_f8p, _i8p = types.CPointer(types.float64), types.CPointer(types.int64)
OPTIONS = dict(nopython=True, cache=CACHE, error_model="numpy")


@cfunc(types.void(_f8p, _f8p, _f8p, _f8p, _f8p, _f8p, _i8p), **OPTIONS)
def tanks(params_dry, tank_table, x, tank_masses, params, tank_states, dims):
    """The tank masses x[:nt] (kg) into ``tank_masses``, the base body's dynamic parameters
    into ``params`` (10) and the tank states into ``tank_states`` (nt, 7)."""
    nt = dims[D_NT]
    masses = carray(tank_masses, (nt,))
    xs = carray(x, (dims[D_NX],))
    for k in range(nt):
        masses[k] = xs[k]
    base_parameters(
        carray(params_dry, (10,)), carray(tank_table, (nt, dims[D_TANK_COLS])), masses,
        carray(params, (10,)), carray(tank_states, (nt, 7)),
    )  # fmt: skip


@cfunc(
    types.void(types.float64, _f8p, _i8p, _i8p, _i8p, _f8p, _f8p, _f8p, _f8p, _f8p, _f8p, _f8p,
               _f8p, _f8p, _f8p, _f8p, _f8p, _f8p, _i8p),
    **OPTIONS,
)  # fmt: skip
def forces(t, floats, ints, layout, sizes, q, v, x, kin, fin_v, wind, held, tank_states, sc,
           engines_out, fins_out, a, xdot, dims):  # fmt: skip
    """applied_forces_packed on the arrays at these pointers (see its docstring)."""
    nv, nx, ne, nf, nt = dims[D_NV], dims[D_NX], dims[D_NE], dims[D_NF], dims[D_NT]
    applied_forces_packed(
        carray(floats, (dims[D_FLOATS],)), carray(ints, (dims[D_INTS],)),
        carray(layout, (dims[D_LAYOUT], 4)), carray(sizes, (4,)), t, carray(q, (dims[D_NQ],)),
        carray(v, (nv,)), carray(x, (nx,)), carray(kin, (7,)), carray(fin_v, (nf, 6)),
        carray(wind, (3,)), carray(held, (dims[D_HELD],)), carray(tank_states, (nt, 7)),
        carray(sc, (N_SCALARS,)), carray(engines_out, (3, ne)), carray(fins_out, (3, nf)),
        carray(a, (nv,)), carray(xdot, (nx,)),
    )  # fmt: skip


@cfunc(types.void(types.float64, types.int64, types.int64, _f8p, _f8p, _f8p, _f8p, _f8p, _f8p,
                  _f8p, _f8p), **OPTIONS)  # fmt: skip
def stage(c, nv, nx, k, v, a, x, xd, xi, v_s, x_s):
    """r2m2_pin.integrator._stage on the arrays at these pointers."""
    _stage(
        c, carray(k, (nv,)), carray(v, (nv,)), carray(a, (nv,)), carray(x, (nx,)),
        carray(xd, (nx,)), carray(xi, (nv,)), carray(v_s, (nv,)), carray(x_s, (nx,)),
    )  # fmt: skip


@cfunc(types.void(types.float64, types.int64, types.int64, _f8p, _f8p, _f8p, _f8p, _f8p, _f8p,
                  _f8p, _f8p), **OPTIONS)  # fmt: skip
def next_stage(c, nv, nx, xi, v_s, k, v, a, x, xd, x_s):
    """r2m2_pin.integrator._next_stage on the arrays at these pointers."""
    _next_stage(
        c, carray(xi, (nv,)), carray(v_s, (nv,)), carray(k, (nv,)), carray(v, (nv,)),
        carray(a, (nv,)), carray(x, (nx,)), carray(xd, (nx,)), carray(x_s, (nx,)),
    )  # fmt: skip


@cfunc(types.void(types.float64, types.int64, types.int64, *([_f8p] * 18)), **OPTIONS)
def finish(h6, nv, nx, xi, v_s, k2, k3, k4, v, a1, a2, a3, a4, x, x1, x2, x3, x4, step, v_new,
           x_new):  # fmt: skip
    """r2m2_pin.integrator._finish on the arrays at these pointers."""
    _finish(h6, carray(xi, (nv,)), carray(v_s, (nv,)), carray(k2, (nv,)), carray(k3, (nv,)),
            carray(k4, (nv,)), carray(v, (nv,)), carray(a1, (nv,)), carray(a2, (nv,)),
            carray(a3, (nv,)), carray(a4, (nv,)), carray(x, (nx,)), carray(x1, (nx,)),
            carray(x2, (nx,)), carray(x3, (nx,)), carray(x4, (nx,)), carray(step, (nv,)),
            carray(v_new, (nv,)), carray(x_new, (nx,)))  # fmt: skip
