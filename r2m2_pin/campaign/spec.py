"""Monte Carlo campaign specification and the per-run draws (paper section 4.3).

A campaign file (TOML) names a base scenario, the number of runs, a master seed, dispersions of
any numeric field of the vehicle spec (``vehicle.<path>``) or of the scenario (``<path>``), and
failure cases drawn with a probability. Run k draws from
``numpy.random.default_rng(SeedSequence(seed, spawn_key=(k,)))``, so its parameters, and so its
result, are the same whatever worker, order or cluster runs it.
"""

from __future__ import annotations

import copy
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any, Literal

import numpy as np
from pydantic import Field

from ..errors import SpecError
from ..paths import resolve_spec
from ..scenario import ScenarioSpec, apply_overrides
from ..vehicle.spec import (
    NonNeg,
    Pos,
    Tuple,
    VehicleSpec,
    _Spec,
    check_vehicle,
    load_spec_raw,
    load_toml,
    parse_spec,
)
from . import paths


class DispersionSpec(_Spec):
    """``normal``: mean (default: the nominal value) and sigma or sigma_rel (x nominal),
    truncated at ``truncate`` sigmas; ``uniform``: low/high or low_rel/high_rel (x nominal).
    ``per_element``: a path matching several fields draws each independently (else one draw)."""

    path: str
    distribution: Literal["normal", "uniform"]
    mean: float | None = None
    sigma: NonNeg | None = None
    sigma_rel: NonNeg | None = None
    truncate: Pos | None = 3.0
    low: float | None = None
    high: float | None = None
    low_rel: float | None = None
    high_rel: float | None = None
    per_element: bool = True


class FailureSpec(_Spec):
    """With ``probability``, one of ``targets`` (chosen uniformly) fails at a time drawn
    uniformly in ``time`` = [from, to] s; ``action`` and ``value`` as scenario events."""

    probability: Annotated[float, Field(ge=0.0, le=1.0)]
    action: Literal["engine_failure", "cutoff", "tvc_jam", "fin_jam", "rcs_stuck"]
    targets: Annotated[list[str], Field(min_length=1)]
    time: Tuple(tuple[float, float])
    value: float = 0.0


class CriterionSpec(_Spec):
    """A run fails the criterion if any given tracking-error limit is exceeded (rad;
    ``max_pitch_error_deg`` in files); pitch errors count after ``after_time`` s."""

    max_pitch_error: Pos | None = None
    max_roll_error: Pos | None = None
    max_yaw_error: Pos | None = None
    after_time: NonNeg = 25.0


MAX_RUNS = 100_000  # runs in one campaign: each is drawn and validated before any flies


class CampaignSpec(_Spec):
    name: str
    description: str = ""
    scenario: str
    runs: Annotated[int, Field(ge=1, le=MAX_RUNS)]
    seed: int
    overrides: dict[str, Any] = {}
    dispersions: list[DispersionSpec] = []
    failures: list[FailureSpec] = []
    criterion: CriterionSpec = CriterionSpec()


@dataclass
class Case:
    """One run of a campaign: its index, draws and the inputs a worker needs."""

    index: int
    draws: dict[str, Any]
    scenario_path: str
    scenario_overrides: dict[str, Any]
    vehicle_raw: dict
    vehicle_dir: str


@dataclass
class Campaign:
    spec: CampaignSpec
    source: Path
    scenario_path: Path
    scenario_raw: dict
    vehicle_raw: dict
    vehicle_path: Path


def load_campaign(
    path: str | Path, runs: int | None = None, overrides: dict[str, Any] | None = None
) -> Campaign:
    """Read and validate a campaign; ``runs`` and ``overrides`` come from the CLI."""
    path = resolve_spec(path, "campaign")
    raw = load_toml(path)
    if runs is not None:
        raw["runs"] = runs
    if overrides:
        apply_overrides(raw, overrides)
    spec = parse_spec(raw, str(path), CampaignSpec)
    scenario_path = (
        path.parent / spec.scenario
        if (path.parent / spec.scenario).is_file()
        else resolve_spec(spec.scenario, "scenario")
    )
    scenario_raw = load_spec_raw(scenario_path, "scenario file")
    vehicle_name = scenario_raw.get("vehicle", "")
    base = scenario_path.parent
    vehicle_path = next(
        (p for p in (base / vehicle_name, base / f"{vehicle_name}.toml") if p.is_file()), None
    ) or resolve_spec(vehicle_name)
    campaign = Campaign(
        spec, path, scenario_path, scenario_raw, load_spec_raw(vehicle_path), vehicle_path
    )
    _check_paths(campaign)
    return campaign


def _split(path: str) -> tuple[str, str]:
    if path.startswith("vehicle."):
        return "vehicle", path[len("vehicle.") :]
    if path.startswith("scenario."):
        return "scenario", path[len("scenario.") :]
    return "scenario", path


def _nominal(c: Campaign, path: str) -> list[float]:
    where, sub = _split(path)
    raw = c.vehicle_raw if where == "vehicle" else _scenario_with_defaults(c)
    return paths.get_values(raw, sub)


def _scenario_with_defaults(c: Campaign) -> dict:
    """The campaign's base scenario (the scenario file with the campaign's ``overrides``) as a
    raw mapping with every default filled in: the nominal values of the dispersions."""
    raw = apply_overrides(copy.deepcopy(c.scenario_raw), paths.flatten(c.spec.overrides))
    spec = parse_spec(raw, str(c.scenario_path), ScenarioSpec)
    return spec.model_dump()


def _check_paths(c: Campaign) -> None:
    for k, d in enumerate(c.spec.dispersions):
        field = f"dispersions[{k}]"
        try:
            nominal = _nominal(c, d.path)
        except KeyError as exc:
            raise SpecError(str(c.source), f"{field}.path", d.path, str(exc).strip('"')) from None
        if d.distribution == "normal":
            if (d.sigma is None) == (d.sigma_rel is None):
                raise SpecError(
                    str(c.source),
                    f"{field}.sigma",
                    d.sigma,
                    "give exactly one of sigma and sigma_rel",
                )
        else:
            absolute = d.low is not None and d.high is not None
            relative = d.low_rel is not None and d.high_rel is not None
            if absolute == relative:
                raise SpecError(
                    str(c.source),
                    f"{field}.low",
                    d.low,
                    "give low and high, or low_rel and high_rel",
                )
            lo, hi = (d.low, d.high) if absolute else (d.low_rel, d.high_rel)
            if not hi > lo:
                raise SpecError(str(c.source), f"{field}.high", hi, f"must exceed low ({lo})")
        if any(not math.isfinite(v) for v in nominal):
            raise SpecError(str(c.source), f"{field}.path", d.path, "nominal value not finite")
    for k, f in enumerate(c.spec.failures):
        if not f.time[1] >= f.time[0]:
            raise SpecError(
                str(c.source),
                f"failures[{k}].time",
                list(f.time),
                "must be [from, to] with to >= from",
            )


def _draw_one(d: DispersionSpec, nominal: float, rng: np.random.Generator) -> float:
    if d.distribution == "normal":
        mean = nominal if d.mean is None else d.mean
        sigma = d.sigma if d.sigma is not None else d.sigma_rel * abs(nominal)
        z = rng.standard_normal()
        if d.truncate is not None:
            while abs(z) > d.truncate:
                z = rng.standard_normal()
        return float(mean + sigma * z)
    if d.low is not None:
        return float(rng.uniform(d.low, d.high))
    return float(nominal * rng.uniform(d.low_rel, d.high_rel))


def draw_case(c: Campaign, k: int) -> Case:
    """The parameters of run k (deterministic in the master seed and k)."""
    rng = np.random.default_rng(np.random.SeedSequence(c.spec.seed, spawn_key=(k,)))
    vehicle = copy.deepcopy(c.vehicle_raw)
    overrides = paths.flatten(c.spec.overrides)
    draws: dict[str, Any] = {}
    for d in c.spec.dispersions:
        nominal = _nominal(c, d.path)
        if d.per_element:
            values = [_draw_one(d, v, rng) for v in nominal]
        else:
            one = _draw_one(d, nominal[0], rng)
            values = [one * (v / nominal[0]) if nominal[0] else one for v in nominal]
        where, sub = _split(d.path)
        if where == "vehicle":
            paths.set_values(vehicle, sub, values)
        else:
            overrides[sub] = values[0] if len(values) == 1 else values
        draws[d.path] = values[0] if len(values) == 1 else values
    events = list(c.scenario_raw.get("events", []))
    failures = []
    for f in c.spec.failures:
        if rng.uniform() < f.probability:
            target = f.targets[int(rng.integers(len(f.targets)))]
            when = float(rng.uniform(*f.time))
            events.append({"time": when, "action": f.action, "target": target, "value": f.value})
            failures.append(f"{f.action}:{target}@{when:.3f}")
    if failures:
        overrides["events"] = events
    draws["failures"] = ";".join(failures)
    seed = int(rng.integers(2**31 - 1))
    overrides["navigation.seed"] = seed
    if "turbulence" in c.scenario_raw.get("wind", {}):
        overrides["wind.turbulence.seed"] = seed
    return Case(
        k,
        draws,
        str(Path(c.scenario_path).absolute()),  # a worker's working directory is not ours
        overrides,
        vehicle,
        str(c.vehicle_path.parent.absolute()),
    )


def validate_cases(c: Campaign, cases: list[Case]) -> None:
    """Every draw must give a valid vehicle and scenario, before any run starts."""
    for case in cases:
        where = f"{c.source} (run {case.index})"
        try:
            spec = parse_spec(copy.deepcopy(case.vehicle_raw), where, VehicleSpec)
            check_vehicle(spec, where, Path(case.vehicle_dir))
            raw = copy.deepcopy(c.scenario_raw)
            apply_overrides(raw, case.scenario_overrides, where)
            parse_spec(raw, where, ScenarioSpec)
        except SpecError as exc:
            raise SpecError(
                where, exc.field, exc.value, f"{exc.message} (drawn: {case.draws})"
            ) from None
