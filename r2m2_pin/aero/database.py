"""Aerodynamic coefficient database: file format, validation and fast lookup (paper eq. 4-6).

A database is a TOML file::

    [header]
    name = "benchmark ascent"
    source = "how the numbers were made"
    reference_area = 10.7521        # m^2
    reference_length = 3.7          # m
    moment_reference = [11.1, 0, 0] # m, assembly frame A; or "com" (moments about the current CoM)
    axes = "body"                   # F_B = -q S [cx cy cz], M = q S L [cl cm cn] (paper eq. 6)
    mach = [0.0, 0.5, ...]          # strictly increasing

    [cx]                            # one table per coefficient, rows = mach, columns = angle
    angle = "alpha_tot"             # cx, cl: alpha_tot; cz, cm: alpha; cy, cn: beta
    angle_deg = [0.0, 5.0, ...]     # strictly increasing, degrees in the file
    values = [[...], ...]

    [damping]                       # optional, per mach: clp, cmq, cnr (per unit p L/2V, ...)
    clp = [...]
    cmq = [...]
    cnr = [...]

Angles: alpha = atan2(w, u) in (-180, 180] deg, beta = asin(v / V) in [-90, 90] deg,
alpha_tot = acos(cos alpha cos beta) in [0, 180] deg, with (u, v, w) the air-relative velocity
in body axes (paper eq. 2). Lookups are bilinear; outside a table's axes the input is clamped to
the edge and the lookup says so (:attr:`Coefficients.clamped`).
"""

from __future__ import annotations

import math
import tomllib
from bisect import bisect_right
from dataclasses import dataclass
from pathlib import Path
from typing import NamedTuple

import numpy as np

from ..errors import MISSING, SpecError

COEFFICIENTS = {
    "cx": "alpha_tot",
    "cy": "beta",
    "cz": "alpha",
    "cl": "alpha_tot",
    "cm": "alpha",
    "cn": "beta",
}
DAMPING = ("clp", "cmq", "cnr")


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
    damping: dict[str, tuple[float, ...]]
    path: str = "<memory>"

    # -------------------------------------------------------------- lookup
    def __post_init__(self):
        # Per angle kind: the grid and rows of (coefficient pairs) for one bilinear pass.
        pairs = {"alpha_tot": ("cx", "cl"), "beta": ("cy", "cn"), "alpha": ("cz", "cm")}
        fast = []
        for kind, (k1, k2) in pairs.items():
            t1, t2 = self.tables[k1], self.tables[k2]
            if t1.angles != t2.angles:
                fast = None
                break
            rows = tuple(tuple(zip(r1, r2)) for r1, r2 in zip(t1.values, t2.values))
            fast.append((kind, t1.angles, rows))
        object.__setattr__(self, "_fast", tuple(fast) if fast is not None else None)
        object.__setattr__(self, "_damping_rows", tuple(self.damping.get(k) for k in DAMPING))

    def lookup(self, mach: float, alpha: float, beta: float, alpha_tot: float) -> Coefficients:
        """All coefficients at (mach, alpha, beta, alpha_tot), angles rad; bilinear, clamped."""
        machs = self.mach
        clamped = False
        n = len(machs)
        if n == 1:
            i, wm = 0, 0.0
        elif mach <= machs[0]:
            i, wm, clamped = 0, 0.0, mach < machs[0]
        elif mach >= machs[-1]:
            i, wm, clamped = n - 2, 1.0, mach > machs[-1]
        else:
            i = bisect_right(machs, mach) - 1
            wm = (mach - machs[i]) / (machs[i + 1] - machs[i])
        i1 = i + 1 if n > 1 else i
        if self._fast is None:
            return self._lookup_general(i, i1, wm, clamped, alpha, beta, alpha_tot)
        values = {}
        for kind, grid, rows in self._fast:
            angle = alpha if kind == "alpha" else (beta if kind == "beta" else alpha_tot)
            j, wa, clip = _locate(grid, angle)
            clamped = clamped or clip
            j1 = j + 1 if len(grid) > 1 else j
            (a00, b00), (a01, b01) = rows[i][j], rows[i][j1]
            (a10, b10), (a11, b11) = rows[i1][j], rows[i1][j1]
            lo_a, hi_a = a00 + wa * (a01 - a00), a10 + wa * (a11 - a10)
            lo_b, hi_b = b00 + wa * (b01 - b00), b10 + wa * (b11 - b10)
            values[kind] = (lo_a + wm * (hi_a - lo_a), lo_b + wm * (hi_b - lo_b))
        cx, cl = values["alpha_tot"]
        cy, cn = values["beta"]
        cz, cm = values["alpha"]
        damp = [
            0.0 if row is None else row[0] if len(row) == 1 else row[i] + wm * (row[i1] - row[i])
            for row in self._damping_rows
        ]
        return Coefficients(cx, cy, cz, cl, cm, cn, damp[0], damp[1], damp[2], clamped)

    def _lookup_general(self, i, i1, wm, clamped, alpha, beta, alpha_tot) -> Coefficients:
        out = []
        for key in ("cx", "cy", "cz", "cl", "cm", "cn"):
            table = self.tables[key]
            grid = table.angles
            angle = {"alpha": alpha, "beta": beta, "alpha_tot": alpha_tot}[table.angle_kind]
            j, wa, clip = _locate(grid, angle)
            clamped = clamped or clip
            j1 = j + 1 if len(grid) > 1 else j
            r0, r1 = table.values[i], table.values[i1]
            lo = r0[j] + wa * (r0[j1] - r0[j])
            hi = r1[j] + wa * (r1[j1] - r1[j])
            out.append(lo + wm * (hi - lo))
        damp = [
            0.0 if row is None else row[0] if len(row) == 1 else row[i] + wm * (row[i1] - row[i])
            for row in self._damping_rows
        ]
        return Coefficients(*out, *damp, clamped)


def _locate(grid: tuple[float, ...], angle: float) -> tuple[int, float, bool]:
    """(index, weight, clamped) of ``angle`` in a strictly increasing grid."""
    if len(grid) == 1:
        return 0, 0.0, angle != grid[0]
    if angle <= grid[0]:
        return 0, 0.0, angle < grid[0]
    if angle >= grid[-1]:
        return len(grid) - 2, 1.0, angle > grid[-1]
    j = bisect_right(grid, angle) - 1
    return j, (angle - grid[j]) / (grid[j + 1] - grid[j]), False


# ------------------------------------------------------------------ file format
def _fail(path, field, value, message):
    raise SpecError(str(path), field, value, message)


def _axis(path, field, raw, scale=1.0) -> tuple[float, ...]:
    if not isinstance(raw, list) or not raw:
        _fail(path, field, raw, "must be a non-empty list of numbers")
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
            "moment_reference",
            "axes",
            "mach",
        ):
            _fail(path, f"header.{key}", header[key], "unknown header field")
    for key in ("reference_area", "reference_length"):
        value = header.get(key, MISSING)
        if not isinstance(value, (int, float)) or not value > 0 or not math.isfinite(value):
            _fail(path, f"header.{key}", value, "must be a positive number")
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

    damping = {}
    for key, row in (raw.get("damping") or {}).items():
        if key not in DAMPING:
            _fail(path, f"damping.{key}", row, f"unknown damping derivative ({', '.join(DAMPING)})")
        if not isinstance(row, list) or len(row) not in (1, len(mach)):
            _fail(path, f"damping.{key}", row, f"needs 1 or {len(mach)} values")
        for c, v in enumerate(row):
            if not isinstance(v, (int, float)) or not math.isfinite(v):
                _fail(path, f"damping.{key}[{c}]", v, "must be a finite number")
        damping[key] = tuple(float(v) for v in row)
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
    )


def load_database(path: str | Path) -> AeroDatabase:
    """Read and validate a database file."""
    path = Path(path)
    try:
        with path.open("rb") as handle:
            raw = tomllib.load(handle)
    except FileNotFoundError:
        raise SpecError(str(path), "<file>", MISSING, "aerodynamic database not found") from None
    except tomllib.TOMLDecodeError as exc:
        raise SpecError(str(path), "<file>", MISSING, f"not valid TOML: {exc}") from None
    return database_from_dict(raw, str(path))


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
        lines += [f"{k} = {fmt(v)}" for k, v in db.damping.items()]
    return "\n".join(lines) + "\n"


def drag_only_database(
    cd: float, reference_area: float, reference_length: float = 1.0, cmq: float = 0.0
) -> AeroDatabase:
    """A body whose aerodynamic force is pure drag of constant coefficient ``cd`` (a sphere):
    cx = cd cos(alpha_tot), cy = cd sin(beta), cz = cd sin(alpha), no moment about the CoM.

    F = -q S cd v/|v| exactly when alpha or beta is zero; in general |F| is off by at most the
    factor cos(beta) on the z-component (the paper's table structure has cz(Ma, alpha) only).
    """
    alpha = np.radians(np.linspace(-180.0, 180.0, 145))
    beta = np.radians(np.linspace(-90.0, 90.0, 73))
    tot = np.radians(np.linspace(0.0, 180.0, 73))

    def t(kind, grid, row):
        return Table2D(kind, tuple(grid), (tuple(row), tuple(row)))

    tables = {
        "cx": t("alpha_tot", tot, cd * np.cos(tot)),
        "cy": t("beta", beta, cd * np.sin(beta)),
        "cz": t("alpha", alpha, cd * np.sin(alpha)),
        "cl": t("alpha_tot", tot, np.zeros(tot.size)),
        "cm": t("alpha", alpha, np.zeros(alpha.size)),
        "cn": t("beta", beta, np.zeros(beta.size)),
    }
    return AeroDatabase(
        "drag only",
        f"constant drag coefficient {cd}",
        reference_area,
        reference_length,
        None,
        (0.0, 50.0),
        tables,
        {"clp": (cmq,), "cmq": (cmq,), "cnr": (cmq,)} if cmq else {},
    )
