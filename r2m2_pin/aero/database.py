"""Aerodynamic coefficient database: file format, validation and fast lookup (paper eq. 4-6).

A database is a TOML file::

    [header]
    name = "benchmark ascent"
    source = "how the numbers were made"
    reference_area = 10.7521        # m^2
    reference_length = 3.7          # m (or reference_lengths = [l_roll, l_pitch, l_yaw])
    moment_reference = [11.1, 0, 0] # m, assembly frame A; or "com" (moments about the current CoM)
    damping_min_airspeed = 0.0      # m/s, optional floor of V in the rate terms' L / (2 V)
    axes = "body"                   # F_B = -q S [cx cy cz], M = q S L [cl cm cn] (paper eq. 6)
    mach = [0.0, 0.5, ...]          # strictly increasing

    [cx]                            # one table per coefficient, rows = mach, columns = angle
    angle = "alpha_tot"             # cx, cl: alpha_tot; cz, cm: alpha; cy, cn: beta
    angle_deg = [0.0, 5.0, ...]     # strictly increasing, degrees in the file
    values = [[...], ...]

    [damping]                       # optional: clp, cmq, cnr (per unit p L/2V, ...), each one
    clp = [...]                     # value, one per Mach, or rows per Mach of values per
    cmq = [[...], ...]              # alpha_tot_deg (then the axis is given):
    cnr = [[...], ...]
    alpha_tot_deg = [0.0, 10.0, ...]

Reference lengths per axis follow aircraft and missile databases: roll and yaw moments use
the span-like length, pitch the chord-like one; one ``reference_length`` serves all three.

Angles: alpha = atan2(w, u) in (-180, 180] deg, beta = asin(v / V) in [-90, 90] deg,
alpha_tot = acos(cos alpha cos beta) in [0, 180] deg, with (u, v, w) the air-relative velocity
in body axes (paper eq. 2). Lookups are bilinear; outside a table's axes the input is clamped to
the edge and the lookup says so (:attr:`Coefficients.clamped`).
"""

from __future__ import annotations

import hashlib
import math
from dataclasses import dataclass
from pathlib import Path
from typing import NamedTuple

import numpy as np

from ..errors import MISSING, SpecError
from ..fileio import read_bytes, read_toml
from ..jit import kernel
from ..packing import F1, F2, F3, I1

COEFFICIENTS = {
    "cx": "alpha_tot",
    "cy": "beta",
    "cz": "alpha",
    "cl": "alpha_tot",
    "cm": "alpha",
    "cn": "beta",
}
DAMPING = ("clp", "cmq", "cnr")
MAX_AXIS_POINTS = 1000  # Mach or angle points of one table axis


class Coefficients(NamedTuple):
    """Body coefficients at one flight condition; ``clamped`` is True if any axis was clamped."""

    cx: float
    cy: float
    cz: float
    cl: float
    cm: float
    cn: float
    clp: float
    cmq: float
    cnr: float
    clamped: bool


@dataclass(frozen=True)
class Table2D:
    """Coefficient over (mach, angle): values[i][j] at mach[i], angle[j] (rad)."""

    angle_kind: str
    angles: tuple[float, ...]
    values: tuple[tuple[float, ...], ...]


@dataclass(frozen=True)
class AeroDatabase:
    """A validated coefficient database (angles in rad inside)."""

    name: str
    source: str
    reference_area: float
    reference_length: float
    moment_reference: tuple[float, float, float] | None  # None: about the instantaneous CoM
    mach: tuple[float, ...]
    tables: dict[str, Table2D]
    damping: dict[str, tuple]  # name -> (value,), per-Mach values, or per-Mach rows over alpha
    path: str = "<memory>"
    reference_lengths: tuple[float, float, float] | None = None  # roll, pitch, yaw (m)
    damping_alpha: tuple[float, ...] | None = None  # alpha_tot axis of 2-D damping rows, rad
    damping_min_airspeed: float = 0.0  # m/s

    @property
    def lengths(self) -> tuple[float, float, float]:
        """Reference lengths of the roll, pitch and yaw moments (m)."""
        return self.reference_lengths or (self.reference_length,) * 3

    # -------------------------------------------------------------- lookup
    def __post_init__(self):
        object.__setattr__(self, "packed", pack_tables(self))

    def lookup(self, mach: float, alpha: float, beta: float, alpha_tot: float) -> Coefficients:
        """All coefficients at (mach, alpha, beta, alpha_tot), angles rad; bilinear, clamped."""
        return lookup_tables(self.packed, float(mach), float(alpha), float(beta), float(alpha_tot))


class AeroTables(NamedTuple):
    """A database as arrays for the compiled kernels.

    ``header`` (HEADER_SIZE,): reference area (m^2), reference lengths of roll, pitch, yaw (m),
    1 if a fixed moment reference point is given (else moments are about the CoM), its
    coordinates in A (m), the airspeed floor of the damping terms (m/s). ``mach`` (n_mach,);
    ``kinds`` (6,) angle of each coefficient cx cy cz cl cm cn (0 alpha, 1 beta, 2 alpha_tot);
    ``n_angles`` (6,) grid lengths; ``angles`` (6, n_max) rad, zero-padded; ``values``
    (6, n_mach, n_max); ``damping_angles`` (n_da,) alpha_tot axis of the damping tables (rad;
    one point when they do not depend on it); ``damping`` (3, n_mach, n_da) clp cmq cnr, zero
    where absent.
    """

    header: F1
    mach: F1
    kinds: I1
    n_angles: I1
    angles: F2
    values: F3
    damping_angles: F1
    damping: F3


_KIND_CODE = {"alpha": 0, "beta": 1, "alpha_tot": 2}
HEADER_SIZE = 9


def pack_tables(db: AeroDatabase) -> AeroTables:
    """The arrays of :class:`AeroTables` for ``db``."""
    keys = tuple(COEFFICIENTS)
    nm = len(db.mach)
    n_max = max(len(db.tables[k].angles) for k in keys)
    angles = np.zeros((6, n_max))
    values = np.zeros((6, nm, n_max))
    for c, key in enumerate(keys):
        table = db.tables[key]
        na = len(table.angles)
        angles[c, :na] = table.angles
        values[c, :, :na] = np.asarray(table.values, float).reshape(nm, na)
    damping_angles = np.asarray(db.damping_alpha or (0.0,), float)
    damping = np.zeros((3, nm, damping_angles.size))
    for c, key in enumerate(DAMPING):
        rows = db.damping.get(key)
        if rows is not None:  # (value,), per-Mach values or per-Mach rows: broadcast to the grid
            grid = np.asarray(rows, float)
            damping[c] = grid.reshape(-1, 1) if grid.ndim == 1 and grid.size == nm else grid
    ref = db.moment_reference
    header = np.array(
        [
            db.reference_area,
            *db.lengths,
            0.0 if ref is None else 1.0,
            *(ref or (0.0,) * 3),
            db.damping_min_airspeed,
        ]
    )
    return AeroTables(
        header,
        np.asarray(db.mach, float),
        np.array([_KIND_CODE[db.tables[k].angle_kind] for k in keys], np.int64),
        np.array([len(db.tables[k].angles) for k in keys], np.int64),
        angles,
        values,
        damping_angles,
        damping,
    )


@kernel
def locate(grid, n: int, x: float) -> tuple[int, float, bool]:
    """(index, weight, clamped) of ``x`` in the first ``n`` entries of a strictly increasing
    ``grid``; outside the grid, the edge with a clamped flag."""
    if n == 1:
        return 0, 0.0, x != grid[0]
    if x <= grid[0]:
        return 0, 0.0, x < grid[0]
    if x >= grid[n - 1]:
        return n - 2, 1.0, x > grid[n - 1]
    lo, hi = 0, n - 1  # grid[lo] <= x < grid[hi]
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if grid[mid] <= x:
            lo = mid
        else:
            hi = mid
    return lo, (x - grid[lo]) / (grid[lo + 1] - grid[lo]), False


@kernel
def _coefficient(tables: AeroTables, c: int, i: int, i1: int, wm: float, angle: float):
    """Coefficient ``c`` (0..5 = cx cy cz cl cm cn) at Mach cell (i, i1, weight wm) and its angle;
    (value, clamped)."""
    na = tables.n_angles[c]
    j, wa, clip = locate(tables.angles[c], na, angle)
    j1 = j + 1 if na > 1 else j
    r0, r1 = tables.values[c, i], tables.values[c, i1]
    lo = r0[j] + wa * (r0[j1] - r0[j])
    hi = r1[j] + wa * (r1[j1] - r1[j])
    return lo + wm * (hi - lo), clip


@kernel
def _damping(tables: AeroTables, c: int, i: int, i1: int, wm: float, j: int, j1: int, wa: float):
    """Damping derivative ``c`` (0..2 = clp cmq cnr), bilinear in (Mach, alpha_tot)."""
    r0, r1 = tables.damping[c, i], tables.damping[c, i1]
    lo = r0[j] + wa * (r0[j1] - r0[j])
    hi = r1[j] + wa * (r1[j1] - r1[j])
    return lo + wm * (hi - lo)


@kernel
def lookup_tables(
    tables: AeroTables, mach: float, alpha: float, beta: float, alpha_tot: float
) -> Coefficients:
    """Bilinear lookup of all coefficients at (mach, angles in rad), clamped at the edges."""
    nm = tables.mach.shape[0]
    i, wm, clamped = locate(tables.mach, nm, mach)
    i1 = i + 1 if nm > 1 else i
    angle_of = (alpha, beta, alpha_tot)
    k = tables.kinds
    cx, c0 = _coefficient(tables, 0, i, i1, wm, angle_of[k[0]])
    cy, c1 = _coefficient(tables, 1, i, i1, wm, angle_of[k[1]])
    cz, c2 = _coefficient(tables, 2, i, i1, wm, angle_of[k[2]])
    cl, c3 = _coefficient(tables, 3, i, i1, wm, angle_of[k[3]])
    cm, c4 = _coefficient(tables, 4, i, i1, wm, angle_of[k[4]])
    cn, c5 = _coefficient(tables, 5, i, i1, wm, angle_of[k[5]])
    nd = tables.damping_angles.shape[0]
    j, wa, _ = locate(tables.damping_angles, nd, alpha_tot)  # clamped silently: a flat edge
    j1 = j + 1 if nd > 1 else j
    return Coefficients(
        cx,
        cy,
        cz,
        cl,
        cm,
        cn,
        _damping(tables, 0, i, i1, wm, j, j1, wa),
        _damping(tables, 1, i, i1, wm, j, j1, wa),
        _damping(tables, 2, i, i1, wm, j, j1, wa),
        clamped or c0 or c1 or c2 or c3 or c4 or c5,
    )


# ------------------------------------------------------------------ file format
def _fail(path, field, value, message):
    raise SpecError(str(path), field, value, message)


def _axis(path, field, raw, scale=1.0) -> tuple[float, ...]:
    if not isinstance(raw, list) or not raw:
        _fail(path, field, raw, "must be a non-empty list of numbers")
    if len(raw) > MAX_AXIS_POINTS:
        _fail(path, field, f"{len(raw)} points", f"at most {MAX_AXIS_POINTS} points per axis")
    try:
        values = [float(x) * scale for x in raw]
    except (TypeError, ValueError):
        _fail(path, field, raw, "must contain numbers only")
    for k, v in enumerate(values):
        if not math.isfinite(v):
            _fail(path, f"{field}[{k}]", raw[k], "is not finite (NaN or inf)")
    for k in range(len(values) - 1):
        if values[k + 1] <= values[k]:
            _fail(path, f"{field}[{k + 1}]", raw[k + 1], "axis must increase strictly")
    return tuple(values)


def _positive(value) -> bool:
    return (
        isinstance(value, (int, float))
        and not isinstance(value, bool)
        and math.isfinite(value)
        and value > 0
    )


def database_from_dict(raw: dict, path: str = "<memory>") -> AeroDatabase:
    """Validate a parsed database mapping; errors name the file, field and value."""
    allowed = {"header", "damping", *COEFFICIENTS}
    for key in raw:
        if key not in allowed:
            _fail(path, key, MISSING, f"unknown table (expected {', '.join(sorted(allowed))})")
    header = raw.get("header")
    if not isinstance(header, dict):
        _fail(path, "header", MISSING, "missing [header] table")
    for key in header:
        if key not in (
            "name",
            "source",
            "reference_area",
            "reference_length",
            "reference_lengths",
            "moment_reference",
            "axes",
            "mach",
            "damping_min_airspeed",
        ):
            _fail(path, f"header.{key}", header[key], "unknown header field")
    lengths = header.get("reference_lengths")
    if lengths is not None:
        if (
            not isinstance(lengths, list)
            or len(lengths) != 3
            or not all(_positive(v) for v in lengths)
        ):
            _fail(
                path,
                "header.reference_lengths",
                lengths,
                "must be [l_roll, l_pitch, l_yaw], positive numbers (m)",
            )
        header.setdefault("reference_length", lengths[1])
    for key in ("reference_area", "reference_length"):
        value = header.get(key, MISSING)
        if not _positive(value):
            _fail(path, f"header.{key}", value, "must be a positive number")
    v_min = header.get("damping_min_airspeed", 0.0)
    if not (_positive(v_min) or v_min == 0.0) or isinstance(v_min, bool):
        _fail(path, "header.damping_min_airspeed", v_min, "must be a number >= 0 (m/s)")
    if header.get("axes", "body") != "body":
        _fail(path, "header.axes", header["axes"], "only body axes (paper eq. 6) are supported")
    ref = header.get("moment_reference", MISSING)
    if ref == "com":
        moment_reference = None
    elif (
        isinstance(ref, list)
        and len(ref) == 3
        and all(isinstance(x, (int, float)) and math.isfinite(x) for x in ref)
    ):
        moment_reference = tuple(float(x) for x in ref)
    else:
        _fail(
            path, "header.moment_reference", ref, 'must be [x, y, z] (m, assembly frame) or "com"'
        )
    mach = _axis(path, "header.mach", header.get("mach", MISSING))
    if mach[0] < 0:
        _fail(path, "header.mach[0]", mach[0], "Mach numbers cannot be negative")

    tables = {}
    for key, kind in COEFFICIENTS.items():
        t = raw.get(key)
        if not isinstance(t, dict):
            _fail(path, key, MISSING, f"missing coefficient table [{key}]")
        for k in t:
            if k not in ("angle", "angle_deg", "values"):
                _fail(path, f"{key}.{k}", t[k], "unknown field (angle, angle_deg, values)")
        if t.get("angle", kind) != kind:
            _fail(path, f"{key}.angle", t["angle"], f"{key} is tabulated against {kind} (eq. 4-5)")
        angles = _axis(path, f"{key}.angle_deg", t.get("angle_deg", MISSING), math.pi / 180.0)
        values = t.get("values", MISSING)
        if not isinstance(values, list) or len(values) != len(mach):
            _fail(
                path,
                f"{key}.values",
                "..." if isinstance(values, list) else values,
                f"needs {len(mach)} rows, one per Mach number"
                + (f" (has {len(values)})" if isinstance(values, list) else ""),
            )
        rows = []
        for r, row in enumerate(values):
            if not isinstance(row, list) or len(row) != len(angles):
                _fail(
                    path,
                    f"{key}.values[{r}]",
                    f"{len(row) if isinstance(row, list) else row} entries",
                    f"ragged grid: needs {len(angles)} entries, one per angle",
                )
            for c, v in enumerate(row):
                if not isinstance(v, (int, float)) or not math.isfinite(v):
                    _fail(path, f"{key}.values[{r}][{c}]", v, "must be a finite number")
            rows.append(tuple(float(v) for v in row))
        tables[key] = Table2D(kind, angles, tuple(rows))

    damping, damping_alpha = _damping_tables(path, raw.get("damping") or {}, len(mach))
    return AeroDatabase(
        str(header.get("name", Path(path).stem)),
        str(header.get("source", "")),
        float(header["reference_area"]),
        float(header["reference_length"]),
        moment_reference,
        mach,
        tables,
        damping,
        str(path),
        tuple(float(v) for v in lengths) if lengths is not None else None,
        damping_alpha,
        float(v_min),
    )


def _damping_tables(path, raw: dict, n_mach: int):
    """(damping dict, alpha_tot axis or None) of a [damping] table: each derivative one value,
    one per Mach, or rows per Mach of values per ``alpha_tot_deg``."""
    axis = None
    if "alpha_tot_deg" in raw:
        axis = _axis(path, "damping.alpha_tot_deg", raw["alpha_tot_deg"], math.pi / 180.0)
    damping = {}
    for key, rows in raw.items():
        if key == "alpha_tot_deg":
            continue
        if key not in DAMPING:
            _fail(
                path, f"damping.{key}", rows, f"unknown damping derivative ({', '.join(DAMPING)})"
            )
        if not isinstance(rows, list) or not rows:
            _fail(path, f"damping.{key}", rows, "must be a list of numbers")
        if all(isinstance(r, list) for r in rows):
            if axis is None:
                _fail(path, f"damping.{key}", "...", "rows per Mach need damping.alpha_tot_deg")
            if len(rows) != n_mach or any(len(r) != len(axis) for r in rows):
                _fail(
                    path,
                    f"damping.{key}",
                    f"{len(rows)} rows",
                    f"needs {n_mach} rows (one per Mach) of {len(axis)} values (one per alpha)",
                )
            values = [v for r in rows for v in r]
        else:
            if len(rows) not in (1, n_mach):
                _fail(path, f"damping.{key}", rows, f"needs 1 or {n_mach} values")
            values = rows
        for c, v in enumerate(values):
            if not isinstance(v, (int, float)) or isinstance(v, bool) or not math.isfinite(v):
                _fail(path, f"damping.{key}[{c}]", v, "must be a finite number")
        if all(isinstance(r, list) for r in rows):
            damping[key] = tuple(tuple(float(v) for v in r) for r in rows)
        elif axis is not None:  # 1-D beside a 2-D one: constant in alpha
            per_mach = rows * n_mach if len(rows) == 1 else rows
            damping[key] = tuple((float(v),) * len(axis) for v in per_mach)
        else:
            damping[key] = tuple(float(v) for v in rows)
    return damping, axis


def load_database(path: str | Path) -> AeroDatabase:
    """Read and validate a database file. The validated database of the same file with the
    same content is kept (a Monte Carlo worker prepares hundreds of runs on one table, whose
    parsing costs about 0.1 s each time); the database is immutable."""
    data = read_bytes(path, "aerodynamic database")
    key = (str(path), hashlib.sha256(data).hexdigest())
    db = _LOADED.get(key)
    if db is None:
        db = database_from_dict(read_toml(path, "aerodynamic database"), str(path))
        if len(_LOADED) >= 16:
            _LOADED.pop(next(iter(_LOADED)))
        _LOADED[key] = db
    return db


_LOADED: dict[tuple[str, str], AeroDatabase] = {}  # (path, content hash) -> database


def database_to_toml(db: AeroDatabase) -> str:
    """Text of a database file (angles written in degrees)."""

    def fmt(values) -> str:
        return "[" + ", ".join(f"{v:.6g}" for v in values) + "]"

    ref = '"com"' if db.moment_reference is None else fmt(db.moment_reference)
    lines = [
        "# Aerodynamic coefficient database (r2m2-pin format, see r2m2_pin.aero.database).",
        "[header]",
        f"name = {db.name!r}".replace("'", '"'),
        f"source = {db.source!r}".replace("'", '"'),
        f"reference_area = {db.reference_area:.6g}",
        f"reference_length = {db.reference_length:.6g}",
        *([f"reference_lengths = {fmt(db.reference_lengths)}"] if db.reference_lengths else []),
        *(
            [f"damping_min_airspeed = {db.damping_min_airspeed:.6g}"]
            if db.damping_min_airspeed
            else []
        ),
        f"moment_reference = {ref}",
        'axes = "body"',
        f"mach = {fmt(db.mach)}",
        "",
    ]
    for key in COEFFICIENTS:
        t = db.tables[key]
        lines += [
            f"[{key}]",
            f'angle = "{t.angle_kind}"',
            f"angle_deg = {fmt(np.degrees(t.angles))}",
            "values = [",
        ]
        lines += [f"  {fmt(row)}," for row in t.values] + ["]", ""]
    if db.damping:
        lines.append("[damping]")
        if db.damping_alpha is not None:
            lines.append(f"alpha_tot_deg = {fmt(np.degrees(db.damping_alpha))}")
        for k, v in db.damping.items():
            if v and isinstance(v[0], tuple):
                lines += [f"{k} = ["] + [f"  {fmt(row)}," for row in v] + ["]"]
            else:
                lines.append(f"{k} = {fmt(v)}")
    return "\n".join(lines) + "\n"
