"""Vehicle specification: the TOML schema a user writes, its loader and its validation.

A spec lists the vehicle's parts in SI units with positions in the assembly frame A (origin at the
first stage's lower end, x up the vehicle axis, y and z completing a right-handed frame; paper
section 2.5). Any field may instead be given with a unit suffix, converted on load:
``_deg`` (degrees -> rad), ``_deg_s`` (deg/s -> rad/s), ``_kN`` (kN -> N), ``_km`` (km -> m).

Errors name the file, the field path (``engines[2].isp_s``) and the value, as a
:class:`~r2m2_pin.errors.SpecError`.
"""

from __future__ import annotations

import difflib
import math
from pathlib import Path
from typing import Annotated, Any, Literal

import numpy as np
from pydantic import (
    AfterValidator,
    BaseModel,
    BeforeValidator,
    ConfigDict,
    Field,
    ValidationError,
)

from ..errors import MISSING, SpecError
from ..fileio import is_file, read_toml

# --------------------------------------------------------------------------- unit suffixes
UNIT_SUFFIXES: dict[str, float] = {
    "_deg_s2": math.pi / 180.0,
    "_deg_s": math.pi / 180.0,
    "_deg": math.pi / 180.0,
    "_kN": 1.0e3,
    "_km": 1.0e3,
}


def _scale(value: Any, factor: float) -> Any:
    if isinstance(value, bool):
        return value
    if isinstance(value, (int, float)):
        return value * factor
    if isinstance(value, list):
        return [_scale(v, factor) for v in value]
    if isinstance(value, dict) and "value" in value:  # a profile {time = [...], value = [...]}
        return dict(value, value=_scale(value["value"], factor))
    return value  # left for the schema to reject with its own message


def normalize_units(raw: Any, path: tuple = (), provenance: dict | None = None):
    """Convert suffixed keys to their SI names, recursively.

    Returns ``(converted, provenance)`` where ``provenance`` maps the SI field path (a tuple as
    pydantic reports it) to ``(user_key, user_value)`` so errors can quote what the user wrote.
    """
    if provenance is None:
        provenance = {}
    if isinstance(raw, dict):
        out: dict[str, Any] = {}
        for key, value in raw.items():
            si_key = key
            for suffix, factor in UNIT_SUFFIXES.items():
                if isinstance(key, str) and key.endswith(suffix):
                    si_key = key[: -len(suffix)]
                    provenance[path + (si_key,)] = (key, value)
                    if si_key in raw:
                        loc = _fmt_loc(path + (key,))
                        raise _RawValueError(loc, value, f"given twice, also as '{si_key}'")
                    value = _scale(value, factor)
                    break
            out[si_key] = normalize_units(value, path + (si_key,), provenance)[0]
        return out, provenance
    if isinstance(raw, list):
        return [
            normalize_units(v, path + (i,), provenance)[0] for i, v in enumerate(raw)
        ], provenance
    if isinstance(raw, (int, float)) and not isinstance(raw, bool) and abs(raw) > MAX_MAGNITUDE:
        raise _RawValueError(
            _fmt_loc(path), raw, f"magnitude above {MAX_MAGNITUDE:.0e} is not a physical value"
        )
    return raw, provenance


#: no number in a spec is larger (GM of the Earth is 4e14 m^3/s^2): products of a few of them
#: stay far from floating-point overflow
MAX_MAGNITUDE = 1.0e15


class _RawValueError(Exception):
    def __init__(self, loc: str, value: Any, message: str):
        self.loc, self.value, self.message = loc, value, message


def _fmt_loc(loc: tuple) -> str:
    text = ""
    for part in loc:
        if isinstance(part, int):
            text += f"[{part}]"
        else:
            text += ("." if text else "") + str(part)
    return text or "<root>"


# --------------------------------------------------------------------------- field validators
def _inertia(values: tuple[float, ...]) -> tuple[float, ...]:
    """[Ixx, Iyy, Izz] or [Ixx, Iyy, Izz, Ixy, Ixz, Iyz] about the part's CoM, kg m^2."""
    if len(values) not in (3, 6):
        raise ValueError(
            "inertia needs 3 values [Ixx, Iyy, Izz] or 6 [Ixx, Iyy, Izz, Ixy, Ixz, Iyz]"
        )
    full = tuple(values) + (0.0, 0.0, 0.0) if len(values) == 3 else tuple(values)
    matrix = inertia_matrix(full)
    principal = np.linalg.eigvalsh(matrix)
    if principal[0] <= 0.0:
        raise ValueError(
            f"inertia is not positive definite (principal moments {principal.tolist()})"
        )
    a, b, c = principal
    tol = 1e-9 * c
    if a + b < c - tol:
        raise ValueError(
            "inertia violates the triangle inequality (principal moments "
            f"{a:.6g} + {b:.6g} < {c:.6g}): no rigid body has it"
        )
    return full


def inertia_matrix(six: tuple[float, ...]) -> np.ndarray:
    """3x3 symmetric inertia from (Ixx, Iyy, Izz, Ixy, Ixz, Iyz) with the tensor's sign convention.

    The off-diagonal entries are the tensor elements (Ixy = -sum m x y), as in URDF.
    """
    ixx, iyy, izz, ixy, ixz, iyz = six
    return np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]], dtype=float)


def _as_tuple(value: Any) -> Any:
    """TOML arrays arrive as lists; fixed-length vectors are tuples (strict mode needs them)."""
    return tuple(value) if isinstance(value, list) else value


def Tuple(kind: Any) -> Any:  # noqa: N802 - a type factory
    """A fixed-length vector type that accepts a TOML array."""
    return Annotated[kind, BeforeValidator(_as_tuple)]


Pos = Annotated[float, Field(gt=0.0)]
NonNeg = Annotated[float, Field(ge=0.0)]
Vec3 = Tuple(tuple[float, float, float])
Vec2 = Tuple(tuple[float, float])
Inertia = Annotated[tuple[float, ...], BeforeValidator(_as_tuple), AfterValidator(_inertia)]
Name = Annotated[str, Field(min_length=1, max_length=64, pattern=r"^[A-Za-z][A-Za-z0-9_]*$")]

# Upper bounds on counts, checked before anything is built (a typo must not build 10^6 parts).
MAX_LIST = 64  # entries of one list of parts (stages, tanks, engines, rcs, fins, boosters)
MAX_PATTERN = 64  # engines of one pattern, RCS stations of one ring
MAX_FINS = 16  # fins of one fin set
MAX_COPIES = 16  # strap-on booster copies
MAX_ENGINES = 100  # engines of the whole vehicle, after patterns and boosters are expanded
MAX_THRUSTERS = 256  # RCS thrusters of the whole vehicle
MAX_FIN_TOTAL = 32  # fins of the whole vehicle
HOST_REACH = 1.5  # fins and RCS sit within 1.5 radii of their stage's axis


class _Spec(BaseModel):
    """Strict: numbers must be numbers (a quoted "2750" is an error, an int is a float),
    booleans booleans; unknown keys are errors."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False, strict=True)


# --------------------------------------------------------------------------- parts
class StructureSpec(_Spec):
    """Dry structure of a stage: a rigid part drawn as a cylinder from x_bottom upwards."""

    name: Name
    x_bottom: float = 0.0
    length: Pos
    radius: Pos
    dry_mass: Pos
    com: Vec3
    inertia: Inertia


class PayloadSpec(_Spec):
    """Everything above the first stage as one rigid part (the paper's 'Payload')."""

    name: Name = "payload"
    x_bottom: float
    length: Pos
    radius: Pos
    nose_length: NonNeg = 0.0
    mass: Pos
    com: Vec3
    inertia: Inertia


class SloshSpec(_Spec):
    """Equivalent mechanical model of the liquid's lateral sloshing (r2m2_pin.vehicle.slosh).

    ``model`` "pendulum": per mode a spherical pendulum (two revolute joints) whose mass, length
    and hinge height follow the fill level (upright cylinder, flat bottom); ``modes`` 1 or 2;
    ``damping_ratio`` of the viscous hinge damper: about 1e-3 or less for a smooth wall, 0.02 to
    0.05 with ring baffles (Abramson, NASA SP-106, 1966, ch. 4).
    """

    model: Literal["pendulum"] = "pendulum"
    modes: Annotated[int, Field(ge=1, le=2)] = 1
    damping_ratio: Annotated[float, Field(ge=0.0, le=1.0)] = 1.0e-3


class TankSpec(_Spec):
    """A cylindrical propellant tank or solid grain, axis along x, from x_bottom upwards;
    ``slosh`` adds a sloshing analog (liquid tanks draining to the aft end only)."""

    name: Name
    stage: Name | None = None
    contents: Literal["fuel", "oxidizer", "solid"]
    burn: Literal["uniform", "end", "inverse_end", "centripetal", "centrifugal"]
    density: Pos | None = None
    initial_mass: Pos | None = None
    radius: Pos
    length: Pos
    x_bottom: float
    axis_offset: Vec2 = (0.0, 0.0)
    residual_mass: NonNeg = 0.0
    slosh: SloshSpec | None = None


class EngineSpec(_Spec):
    """One engine, or a cluster generated from a pattern (names get a suffix _0, _1, ...)."""

    name: Name
    stage: Name | None = None
    pattern: Literal["single", "cross5", "ring", "ring_around_one"] = "single"
    count: Annotated[int, Field(ge=2, le=MAX_PATTERN)] | None = None
    pattern_radius: NonNeg = 0.0
    pattern_azimuth: float = 0.0
    axis_offset: Vec2 = (0.0, 0.0)
    pivot_x: float
    mass: Pos
    inertia: Inertia
    com_offset: float
    thrust_max: Pos
    isp_s: Pos
    of_ratio: Pos | None = None
    feeds: Annotated[list[Name], Field(min_length=1, max_length=MAX_LIST)]
    exit_radius: Pos
    exit_offset: float
    gimbal_max: NonNeg = 0.0
    gimbal_rate_max: Pos = 1.0
    visual_length: Pos
    visual_radius: Pos


class RcsSpec(_Spec):
    """RCS thrusters: one (position + exhaust direction) or a ring of stations (paper Fig. 11).

    Each thruster frame has its z-axis along the exhaust (pointing out of the vehicle); the thrust
    force acts along -z (paper section 2.6.2).
    """

    name: Name
    stage: Name | None = None
    pattern: Literal["single", "ring"] = "ring"
    thrust_max: Pos
    x: float | None = None
    radius: Pos | None = None
    stations: Annotated[int, Field(ge=1, le=MAX_PATTERN)] = 4
    station_azimuth: float = 0.0
    kind: Literal["tangential_pairs", "radial"] = "tangential_pairs"
    position: Vec3 | None = None
    direction: Vec3 | None = None
    visual_radius: Pos = 0.05
    visual_length: Pos = 0.25


class FinSpec(_Spec):
    """Aerodynamic control surfaces, ``count`` of them spaced evenly in azimuth.

    Fin frame F (paper section 2.6.3): y outward from the body, x up the vehicle when undeflected,
    z = x cross y. The hinge is the fin frame's y-axis at (x, radius) in the assembly frame.
    """

    name: Name
    stage: Name | None = None
    count: Annotated[int, Field(ge=1, le=MAX_FINS)] = 1
    azimuth: float = 0.0
    x: float
    radius: Pos
    area: Pos
    cn_max: Pos
    max_deflection: Pos
    rate_max: Pos
    mass: Pos
    chord: Pos
    span: Pos
    thickness: Pos
    inertia: Inertia | None = None
    com_offset: float = 0.0
    cp_offset: float = 0.0


class LegSpec(_Spec):
    """Landing legs, ``count`` of them spaced evenly in azimuth (like fins).

    Leg frame L: x up the vehicle, y outward, z = x cross y; the hinge is L's z-axis (tangential)
    at (x, radius) in the assembly frame. A leg is a rod of ``length`` from the hinge to its
    foot along (cos a, sin a, 0) in L, a its angle from stowed-up: ``stowed_angle`` (rad,
    ``_deg``) until deployed, ``deployed_angle`` after a smooth deployment of ``deploy_time``
    (s). The foot's shock absorber: a spring ``stiffness`` (N/m) and damper ``damping``
    (N s/m) in compression up to ``stroke`` (m; beyond it the strut bottoms out, 100 times
    stiffer), never pulling; Coulomb friction ``friction`` at the foot pad of radius
    ``foot_radius`` (m).
    """

    name: Name
    stage: Name | None = None
    count: Annotated[int, Field(ge=1, le=MAX_FINS)] = 4
    azimuth: float = 0.0
    x: float
    radius: Pos
    length: Pos
    mass: Pos
    stowed_angle: float = 0.0
    deployed_angle: float
    deploy_time: Pos
    stiffness: Pos
    damping: NonNeg
    stroke: Pos
    friction: NonNeg = 0.6
    foot_radius: Pos = 0.4


class BoosterSpec(_Spec):
    """Strap-on boosters: ``count`` copies of one structure with its tanks and engines.

    Parts are described in the booster frame (x up its axis from the booster's own lower end, y
    radially outward from the core); copy k sits at azimuth ``azimuth + k 360/count`` and distance
    ``radial_offset`` from the core axis, at height ``x_bottom``.
    """

    name: Name
    count: Annotated[int, Field(ge=1, le=MAX_COPIES)] = 2
    azimuth: float = 0.0
    radial_offset: Pos
    x_bottom: float = 0.0
    structure: StructureSpec
    tanks: Annotated[list[TankSpec], Field(max_length=MAX_LIST)] = []
    engines: Annotated[list[EngineSpec], Field(max_length=MAX_LIST)] = []


class AeroSpec(_Spec):
    """Aerodynamic reference values and the coefficient tables to use (files next to the spec)."""

    reference_area: Pos
    reference_length: Pos
    tables: dict[str, str] = {}


class BeamSpec(_Spec):
    """The flexible structure (r2m2_pin.vehicle.beam): the vehicle from its lowest to its highest
    structure point split into ``segments`` equal rigid segments joined by pairs of passive
    revolute joints (bending about y and z) with torsional springs EI(x_k) / segment length and
    stiffness-proportional dampers giving the first mode ``damping_ratio``. ``ei`` (N m^2) is a
    constant or a table {x = [...] m, value = [...]} interpolated linearly (held constant beyond
    its ends). The gyro sits at station ``gyro_x`` (m, default: the base frame's origin)."""

    segments: Annotated[int, Field(ge=2, le=32)]
    ei: Annotated[float, Field(gt=0.0)] | dict[str, list[float]]
    damping_ratio: Annotated[float, Field(ge=0.0, le=1.0)] = 0.01
    gyro_x: float | None = None


class VehicleSpec(_Spec):
    """A whole vehicle. ``stages`` are listed bottom to top."""

    name: Name
    description: str = ""
    stages: Annotated[list[StructureSpec], Field(min_length=1, max_length=MAX_LIST)]
    payload: PayloadSpec | None = None
    boosters: Annotated[list[BoosterSpec], Field(max_length=MAX_LIST)] = []
    tanks: Annotated[list[TankSpec], Field(max_length=MAX_LIST)] = []
    engines: Annotated[list[EngineSpec], Field(max_length=MAX_LIST)] = []
    rcs: Annotated[list[RcsSpec], Field(max_length=MAX_LIST)] = []
    fins: Annotated[list[FinSpec], Field(max_length=MAX_LIST)] = []
    legs: Annotated[list[LegSpec], Field(max_length=MAX_LIST)] = []
    aero: AeroSpec | None = None
    structure: BeamSpec | None = None


# --------------------------------------------------------------------------- loading
def load_toml(path: str | Path, what: str = "spec file") -> dict:
    """Read a TOML file; any fault (missing, folder, binary, syntax) is a SpecError naming it."""
    return read_toml(path, what)


def validation_error(source: str, exc: ValidationError, provenance: dict, model: type) -> SpecError:
    """Turn the first pydantic error into a SpecError with the user's field name and value.

    An unknown key is reported before anything else: a misspelt required field then names
    the misspelling and its close match, not only the field it leaves missing."""
    errors = exc.errors()
    err = next((e for e in errors if e["type"] == "extra_forbidden"), errors[0])
    loc = tuple(err["loc"])
    kind = err["type"]
    if loc in provenance:
        user_key, value = provenance[loc]
        loc = loc[:-1] + (user_key,)
    else:
        value = err.get("input", MISSING)
    message = err["msg"]
    if kind == "missing":
        value = MISSING
        message = "required field is missing"
    elif kind == "extra_forbidden":
        message = "unknown field" + _suggest(loc, model)
    if message.startswith("Value error, "):
        message = message[len("Value error, ") :]
    return SpecError(source, _fmt_loc(loc), value, message)


def _suggest(loc: tuple, model: type) -> str:
    """' (did you mean ...?)' for an unknown key, from the schema's field names."""
    fields = _fields_at(model, loc[:-1])
    close = difflib.get_close_matches(str(loc[-1]), fields, n=3) if fields else []
    return f" (did you mean {', '.join(close)}?)" if close else ""


def _fields_at(model: type, loc: tuple) -> list[str]:
    current: Any = model
    for part in loc:
        if isinstance(part, int):
            continue
        if not (isinstance(current, type) and issubclass(current, BaseModel)):
            return []
        info = current.model_fields.get(part)
        if info is None:
            return []
        current = _inner_model(info.annotation)
    if isinstance(current, type) and issubclass(current, BaseModel):
        return list(current.model_fields)
    return []


def _inner_model(annotation: Any) -> Any:
    args = getattr(annotation, "__args__", None)
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return annotation
    for arg in args or ():
        found = _inner_model(arg)
        if found is not None:
            return found
    return None


def parse_spec(raw: dict, source: str, model: type[BaseModel]) -> BaseModel:
    """Validate a raw TOML mapping against a schema, after unit-suffix conversion."""
    try:
        converted, provenance = normalize_units(raw)
    except _RawValueError as dup:
        raise SpecError(source, dup.loc, dup.value, dup.message) from None
    try:
        return model.model_validate(converted)
    except ValidationError as exc:
        raise validation_error(source, exc, provenance, model) from None


MAX_EXTENDS = 32  # files in one extends chain


def load_spec_raw(path: str | Path, what: str = "spec file", _seen: tuple = ()) -> dict:
    """The mapping of a spec file (vehicle or scenario) with ``extends = "<file>"`` resolved:
    the named spec
    (relative to this one) is read first and this file's keys replace its keys, tables merged
    key by key and lists of named parts (tanks, engines, ...) entry by entry on ``name`` (a new
    name is appended; an explicitly empty list replaces the parent's, so ``phases = []``
    removes them); a phase's ``when`` is replaced whole. A file may extend one that extends
    another, up to MAX_EXTENDS files; a cycle is an error."""
    path = Path(path)
    raw = load_toml(path, what)
    parent = raw.pop("extends", None)
    if parent is None:
        return raw
    if not isinstance(parent, str):
        raise SpecError(str(path), "extends", parent, "must be the name of a spec file")
    base_path = path.parent / parent
    if not is_file(base_path):
        raise SpecError(str(path), "extends", parent, f"no such file next to {path.name}")
    if base_path.resolve() in _seen + (path.resolve(),):
        raise SpecError(str(path), "extends", parent, "the specs extend each other in a cycle")
    if len(_seen) + 1 >= MAX_EXTENDS:
        raise SpecError(
            str(path), "extends", parent, f"the extends chain is deeper than {MAX_EXTENDS} files"
        )
    return _merged(load_spec_raw(base_path, what, _seen + (path.resolve(),)), raw)


WHOLE = ("when",)  # tables replaced whole, never merged: a phase's one entry condition


def _merged(base: Any, top: Any) -> Any:
    if isinstance(base, dict) and isinstance(top, dict):
        out = dict(base)
        for key, value in top.items():
            merge = key in base and key not in WHOLE
            out[key] = _merged(base[key], value) if merge else value
        return out

    def named(items) -> bool:  # a list of parts, each with its name
        return isinstance(items, list) and all(
            isinstance(i, dict) and isinstance(i.get("name"), str) for i in items
        )

    if isinstance(top, list) and not top:  # an explicit empty list: none of the parent's
        return top
    if named(base) and named(top):
        out = list(base)
        names = [i["name"] for i in base]
        for item in top:
            if item["name"] in names:
                k = names.index(item["name"])
                out[k] = _merged(out[k], item)
            else:
                out.append(item)
        return out
    return top


def load_vehicle_spec(path: str | Path) -> VehicleSpec:
    """Load and validate ``path``; cross-part consistency is checked by :func:`check_vehicle`."""
    path = Path(path)
    spec = parse_spec(load_spec_raw(path), str(path), VehicleSpec)
    check_vehicle(spec, str(path), path.parent)
    return spec


def vehicle_spec_from_dict(raw: dict, source: str = "<dict>", base_dir: Path | None = None):
    """Same as :func:`load_vehicle_spec` for an in-memory mapping (e.g. a Monte Carlo draw)."""
    spec = parse_spec(raw, source, VehicleSpec)
    check_vehicle(spec, source, base_dir or Path("."))
    return spec


# --------------------------------------------------------------------------- consistency
def tank_capacity(tank: TankSpec) -> float | None:
    """Propellant mass of a completely full tank, kg (None without a density)."""
    if tank.density is None:
        return None
    return tank.density * math.pi * tank.radius**2 * tank.length


def check_vehicle(spec: VehicleSpec, source: str, base_dir: Path) -> None:
    """Checks that need more than one field: references, fits, propellant loads."""

    def fail(field: str, value: Any, message: str) -> None:
        raise SpecError(source, field, value, message)

    names: dict[str, str] = {}

    def claim(name: str, field: str) -> None:
        if name == "body":  # the URDF's root link: the assembly frame
            fail(field, name, "'body' is reserved for the assembly frame's link: choose another")
        if name in names:
            fail(field, name, f"name already used by {names[name]}")
        names[name] = field

    stages = {s.name: s for s in spec.stages}
    for i, stage in enumerate(spec.stages):
        claim(stage.name, f"stages[{i}].name")
    if spec.payload is not None:
        claim(spec.payload.name, "payload.name")

    def check_tanks(tanks, where: str, hosts: dict[str, StructureSpec], default: str | None):
        for i, tank in enumerate(tanks):
            field = f"{where}[{i}]"
            claim(tank.name, f"{field}.name")
            host_name = tank.stage or default
            if host_name is None:
                fail(f"{field}.stage", MISSING, "required when the vehicle has several stages")
            if host_name not in hosts:
                fail(f"{field}.stage", tank.stage, f"no such stage (have {sorted(hosts)})")
            host = hosts[host_name]
            if tank.slosh is not None and (tank.contents == "solid" or tank.burn != "inverse_end"):
                fail(
                    f"{field}.slosh",
                    tank.slosh.model_dump(),
                    "sloshing needs a liquid tank draining to its aft end (contents fuel or "
                    f"oxidizer, burn inverse_end; this one is {tank.contents}, {tank.burn})",
                )
            reach = tank.radius + math.hypot(*tank.axis_offset)
            if reach > host.radius * (1 + 1e-12):
                fail(
                    f"{field}.radius",
                    tank.radius,
                    f"tank does not fit in stage '{host.name}' of radius {host.radius} m "
                    f"(tank radius + axis offset = {reach:.6g} m)",
                )
            lo, hi = host.x_bottom, host.x_bottom + host.length
            if tank.x_bottom < lo - 1e-9 or tank.x_bottom + tank.length > hi + 1e-9:
                fail(
                    f"{field}.x_bottom",
                    tank.x_bottom,
                    f"tank [{tank.x_bottom}, {tank.x_bottom + tank.length}] m lies outside "
                    f"stage '{host.name}' [{lo}, {hi}] m",
                )
            if tank.density is None and tank.initial_mass is None:
                fail(f"{field}.density", MISSING, "give density, initial_mass or both")
            capacity = tank_capacity(tank)
            load = tank.initial_mass if tank.initial_mass is not None else capacity
            if capacity is not None and load > capacity * (1 + 1e-9):
                fail(
                    f"{field}.initial_mass",
                    tank.initial_mass,
                    f"more than the tank holds ({capacity:.6g} kg = density x volume)",
                )
            if tank.residual_mass >= load:
                fail(
                    f"{field}.residual_mass",
                    tank.residual_mass,
                    f"residual must be smaller than the load ({load:.6g} kg)",
                )

    def check_engines(engines, where: str, tanks, hosts, default: str | None):
        by_name = {t.name: t for t in tanks}
        for i, eng in enumerate(engines):
            field = f"{where}[{i}]"
            claim(eng.name, f"{field}.name")
            host_name = eng.stage or default
            if host_name not in hosts:
                fail(f"{field}.stage", eng.stage, f"no such stage (have {sorted(hosts)})")
            host = hosts[host_name]
            lo, hi = host.x_bottom, host.x_bottom + host.length
            if not lo - 1e-9 <= eng.pivot_x <= hi + 1e-9:
                fail(
                    f"{field}.pivot_x",
                    eng.pivot_x,
                    f"gimbal pivot lies outside its structure '{host.name}' [{lo:.6g}, {hi:.6g}] m",
                )
            reach = eng.pattern_radius + math.hypot(*eng.axis_offset)
            if reach > host.radius * (1 + 1e-12):
                fail(
                    f"{field}.pattern_radius"
                    if eng.pattern != "single"
                    else f"{field}.axis_offset",
                    eng.pattern_radius if eng.pattern != "single" else list(eng.axis_offset),
                    f"engine axis {reach:.6g} m from the centre lies outside '{host.name}' "
                    f"(radius {host.radius:.6g} m)",
                )
            for j, feed in enumerate(eng.feeds):
                if feed not in by_name:
                    fail(
                        f"{field}.feeds[{j}]",
                        feed,
                        f"no such tank (have {sorted(by_name) or 'none'})",
                    )
            contents = {by_name[f].contents for f in eng.feeds}
            if contents == {"solid"}:
                if eng.of_ratio is not None:
                    fail(f"{field}.of_ratio", eng.of_ratio, "a solid motor has no O/F ratio")
            elif contents == {"fuel", "oxidizer"}:
                if eng.of_ratio is None:
                    fail(f"{field}.of_ratio", MISSING, "required for a liquid engine")
            else:
                fail(
                    f"{field}.feeds",
                    list(eng.feeds),
                    "feed either solid tanks, or at least one fuel and one oxidizer tank "
                    f"(got {sorted(contents)})",
                )
            if eng.pattern == "single":
                if eng.count is not None:
                    fail(f"{field}.count", eng.count, "only for pattern ring or ring_around_one")
            else:
                if eng.pattern in ("ring", "ring_around_one") and eng.count is None:
                    fail(f"{field}.count", MISSING, f"required for pattern '{eng.pattern}'")
                if eng.pattern == "cross5" and eng.count is not None:
                    fail(f"{field}.count", eng.count, "cross5 always has 5 engines")
                if eng.pattern_radius <= 0.0:
                    fail(
                        f"{field}.pattern_radius",
                        eng.pattern_radius,
                        f"must be > 0 for pattern '{eng.pattern}'",
                    )
            if eng.exit_offset >= 0.0:
                fail(
                    f"{field}.exit_offset",
                    eng.exit_offset,
                    "the nozzle exit must lie aft of the pivot (negative offset along the axis)",
                )

    default_stage = spec.stages[0].name if len(spec.stages) == 1 else None
    check_tanks(spec.tanks, "tanks", stages, default_stage)
    check_engines(spec.engines, "engines", spec.tanks, stages, default_stage)

    for b, booster in enumerate(spec.boosters):
        claim(booster.name, f"boosters[{b}].name")
        hosts = {booster.structure.name: booster.structure}
        where = f"boosters[{b}]"
        saved = dict(names)
        names.clear()  # booster part names are local to the booster (prefixed on assembly)
        check_tanks(booster.tanks, f"{where}.tanks", hosts, booster.structure.name)
        check_engines(
            booster.engines, f"{where}.engines", booster.tanks, hosts, booster.structure.name
        )
        names.clear()
        names.update(saved)

    thrusters = fins = 0
    for i, rcs in enumerate(spec.rcs):
        field = f"rcs[{i}]"
        claim(rcs.name, f"{field}.name")
        host = _check_host(fail, f"{field}.stage", rcs.stage, stages, default_stage)
        if rcs.pattern == "ring":
            for key in ("x", "radius"):
                if getattr(rcs, key) is None:
                    fail(f"{field}.{key}", MISSING, "required for pattern 'ring'")
            _check_within(
                fail, (f"{field}.x", f"{field}.radius"), rcs.x, rcs.radius, host, "RCS ring"
            )
            thrusters += rcs.stations * (2 if rcs.kind == "tangential_pairs" else 1)
        else:
            for key in ("position", "direction"):
                if getattr(rcs, key) is None:
                    fail(f"{field}.{key}", MISSING, "required for pattern 'single'")
            if np.linalg.norm(rcs.direction) < 1e-9:
                fail(f"{field}.direction", list(rcs.direction), "must be a non-zero vector")
            x, y, z = rcs.position
            where = (f"{field}.position",) * 2
            _check_within(fail, where, x, math.hypot(y, z), host, "RCS thruster")
            thrusters += 1

    for i, fin in enumerate(spec.fins):
        field = f"fins[{i}]"
        claim(fin.name, f"{field}.name")
        host = _check_host(fail, f"{field}.stage", fin.stage, stages, default_stage)
        if fin.max_deflection >= math.pi / 2:
            fail(f"{field}.max_deflection", fin.max_deflection, "must be below 90 deg")
        _check_within(fail, (f"{field}.x", f"{field}.radius"), fin.x, fin.radius, host, "fin hinge")
        fins += fin.count
    feet = 0
    nose = max(
        p.x_bottom + p.length for p in [*spec.stages, *([spec.payload] if spec.payload else [])]
    )
    for i, leg in enumerate(spec.legs):
        field = f"legs[{i}]"
        claim(leg.name, f"{field}.name")
        host = _check_host(fail, f"{field}.stage", leg.stage, stages, default_stage)
        _check_within(fail, (f"{field}.x", f"{field}.radius"), leg.x, leg.radius, host, "leg hinge")
        for key in ("stowed_angle", "deployed_angle"):
            angle = getattr(leg, key)
            if not 0.0 <= angle <= math.pi:
                fail(f"{field}.{key}", angle, "must be within [0, 180] deg (0: stowed up)")
        tip = leg.x + leg.length * math.cos(leg.stowed_angle)  # the stowed foot's station
        if tip > nose + 1e-9:
            fail(f"{field}.length", leg.length,
                 f"stowed, the leg reaches x = {tip:.3g} m, past the vehicle's nose at "
                 f"x = {nose:.3g} m")  # fmt: skip
        feet += leg.count
    if spec.legs and feet < 3:
        fail("legs", f"{feet} feet", "a vehicle stands on at least three feet (no support "
             "polygon with fewer)")  # fmt: skip
    for name, count, limit, where in (
        ("engines", _engine_count(spec), MAX_ENGINES, "engines"),
        ("RCS thrusters", thrusters, MAX_THRUSTERS, "rcs"),
        ("fins", fins, MAX_FIN_TOTAL, "fins"),
    ):
        if count > limit:
            fail(where, f"{count} {name}", f"at most {limit} {name} in one vehicle")

    if spec.structure is not None:
        _check_structure(fail, spec)

    if spec.aero is not None:
        for key, rel in spec.aero.tables.items():
            if not is_file(base_dir / rel):
                fail(f"aero.tables.{key}", rel, f"table file not found next to {source}")


def _check_structure(fail, spec: VehicleSpec) -> None:
    """The [structure] block: a stiffness table that can be interpolated, a gyro on the vehicle,
    no strap-on boosters (the beam is the core's axis)."""
    b = spec.structure
    if spec.boosters:
        fail("structure", "[structure]", "a flexible structure is modelled for a single core "
             "without strap-on boosters")  # fmt: skip
    if isinstance(b.ei, dict):
        keys = sorted(b.ei)
        if keys != ["value", "x"]:
            fail("structure.ei", b.ei, "a table needs exactly the keys x and value")
        x, ei = b.ei["x"], b.ei["value"]
        if len(x) != len(ei) or not x:
            fail("structure.ei", b.ei, "x and value need the same, non-zero number of points")
        if any(b2 <= a2 for a2, b2 in zip(x, x[1:])):
            fail("structure.ei.x", list(x), "must be strictly increasing")
        if min(ei) <= 0.0:
            fail("structure.ei.value", list(ei), "bending stiffness must be > 0 (N m^2)")
    parts = list(spec.stages) + ([spec.payload] if spec.payload is not None else [])
    lo = min(p.x_bottom for p in parts)
    hi = max(p.x_bottom + p.length for p in parts)
    from .beam import axial_spread

    for i, p in enumerate(parts):
        where = f"stages[{i}]" if i < len(spec.stages) else "payload"
        mass = p.dry_mass if i < len(spec.stages) else p.mass
        x0, x1, xc = p.x_bottom, p.x_bottom + p.length, p.com[0]
        if not x0 < xc < x1:
            fail(f"{where}.com", list(p.com), f"the CoM must lie inside the part [{x0:.6g}, "
                 f"{x1:.6g}] m to spread its mass along the flexible structure")  # fmt: skip
        need = mass * axial_spread(x0, x1, xc)
        if min(p.inertia[1], p.inertia[2]) < need:
            fail(f"{where}.inertia", list(p.inertia), f"transverse inertia below the {need:.6g} "
                 "kg m^2 its mass spread along its length needs (the flexible structure splits "
                 "the part along the axis)")  # fmt: skip
    if b.gyro_x is not None and not lo <= b.gyro_x <= hi:
        fail("structure.gyro_x", b.gyro_x, f"the gyro must sit on the vehicle [{lo:.6g}, "
             f"{hi:.6g}] m")  # fmt: skip


def _engine_count(spec: VehicleSpec) -> int:
    """Engines of the whole vehicle once patterns and booster copies are expanded."""

    def of(engines) -> int:
        per = {"single": 1, "cross5": 5, "ring": None, "ring_around_one": None}
        return sum(
            per[e.pattern] or ((e.count or 0) + (e.pattern == "ring_around_one")) for e in engines
        )

    return of(spec.engines) + sum(b.count * of(b.engines) for b in spec.boosters)


def _check_host(fail, field: str, given: str | None, stages: dict, default: str | None):
    """The structure a part belongs to (its ``stage``, or the only one)."""
    name = given or default
    if name is None:
        fail(field, MISSING, "required when the vehicle has several stages")
    if name not in stages:
        fail(field, given, f"no such stage (have {sorted(stages)})")
    return stages[name]


def _check_within(fail, fields: tuple[str, str], x: float, radial: float, host, what: str):
    """A part at height ``x`` (m) and distance ``radial`` (m) from the axis must lie on its
    structure: x within the structure's length, radial within HOST_REACH of its radius.
    ``fields`` names the two fields for the message."""
    lo, hi = host.x_bottom, host.x_bottom + host.length
    if not lo - 1e-9 <= x <= hi + 1e-9:
        fail(
            fields[0],
            x,
            f"{what} at x = {x:.6g} m lies outside its structure '{host.name}' "
            f"[{lo:.6g}, {hi:.6g}] m",
        )
    if radial > HOST_REACH * host.radius * (1 + 1e-12):
        fail(
            fields[1],
            radial,
            f"{what} {radial:.6g} m from the axis is not attached to '{host.name}' "
            f"(radius {host.radius:.6g} m; at most {HOST_REACH:g} radii)",
        )
