"""The library's entry points: load a vehicle by name or path, build its URDF and model, and
the command line's commands as functions (simulate, montecarlo, linearize, animate)."""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

from .errors import MISSING, SpecError
from .fileio import ensure_folder, write_text_atomic
from .model import VehicleModel
from .paths import URDF_DIR, resolve_spec
from .vehicle.layout import VehicleLayout, build_layout
from .vehicle.spec import load_vehicle_spec
from .vehicle.urdf import layout_to_urdf

if TYPE_CHECKING:  # pragma: no cover
    import meshcat

    from .linear import LinearModel
    from .linear.analysis import AxisMargins
    from .results import Result


def load_vehicle(name_or_path: str | Path) -> VehicleLayout:
    """Validated, expanded layout of a vehicle spec (``benchmark`` or a path to a TOML file)."""
    path = resolve_spec(name_or_path)
    spec = load_vehicle_spec(path)
    return build_layout(spec, source=str(path), base_dir=path.parent)


def build_urdf(
    name_or_path: str | Path, out: str | Path | None = None, shipped: bool = False
) -> tuple[Path, VehicleLayout]:
    """Write the vehicle's URDF to ``out`` (a file, or a folder for ``<name>.urdf``; default
    ``./<name>.urdf``), or regenerate the shipped ``urdf/<name>.urdf`` if ``shipped``;
    returns (path, layout)."""
    layout = load_vehicle(name_or_path)
    default = URDF_DIR / f"{layout.name}.urdf" if shipped else Path(f"{layout.name}.urdf")
    path = output_file(None if shipped else out, f"{layout.name}.urdf", default)
    text = layout_to_urdf(layout)
    VehicleModel(layout, text)  # the model must build (e.g. no massless beam segment) first
    write_text_atomic(path, text)
    return path, layout


def output_file(out: str | Path | None, name: str, default: Path | None = None) -> Path:
    """The file to write for ``--out``: ``out`` itself, or ``out/<name>`` when ``out`` is a
    folder (or ends with a slash); ``default`` without ``out``. Its folder is created and
    checked for writing before any work, so a bad location fails early with a clear message."""
    if out is None:
        path = default if default is not None else Path(name)
    else:
        text = str(out)
        path = Path(out)
        if path.is_dir() or text.endswith(("/", os.sep)):
            path = path / name
    ensure_folder(path.parent)
    if path.is_dir():
        raise SpecError(str(path), "<file>", MISSING, "is a folder: cannot write a file there")
    return path


def vehicle_model(name_or_path: str | Path) -> VehicleModel:
    """A fresh Pinocchio model of a vehicle for one run."""
    return VehicleModel(load_vehicle(name_or_path))


# ---------------------------------------------------------------------------- the commands
# One function per command of the CLI (r2m2 simulate, montecarlo, linearize, animate), with
# the same defaults; each imports what it flies on first use.


def simulate(
    scenario: str | Path,
    overrides: dict[str, Any] | None = None,
    *,
    out: str | Path | None = None,
    plots: bool = False,
    progress: Callable[[float], None] | None = None,
) -> Result:
    """Fly ``scenario`` (a shipped name or a TOML file) with ``overrides`` ({"end.time": 30,
    ...}, the CLI's ``--set``) and return its :class:`~r2m2_pin.results.Result`; with ``out``
    save it there as ``r2m2 simulate`` does (and draw its figures if ``plots``).
    ``progress(t)`` is called with the simulated time (s) as the run goes."""
    from .run import prepare

    prepared = prepare(resolve_spec(scenario, "scenario"), overrides)
    result = prepared.run(progress)
    if out is not None:
        opts = prepared.scenario.output
        result.save(out, csv_export=opts.csv, mat_export=opts.mat)
        if plots:
            from .plots import plot_result

            plot_result(result, out, prepared)
    return result


def montecarlo(
    campaign: str | Path,
    *,
    runs: int | None = None,
    overrides: dict[str, Any] | None = None,
    out: str | Path | None = None,
    workers: int = 2,
    scheduler: str | None = None,
    serial: bool = False,
    outputs: str = "all",
    plots: bool = True,
) -> dict:
    """Fly the campaign (``r2m2 montecarlo``) into ``out`` (default ``results/<name>``,
    resumed if it holds some of its runs) on ``workers`` local Dask processes, a running
    ``scheduler`` or ``serial``-ly here, and return its report (r2m2_pin.campaign.report:
    statistics, failure rate, landing footprint). ``overrides`` are campaign fields
    ({"overrides.end.time": 30}: the CLI's ``--set``)."""
    from .campaign.report import campaign_report
    from .campaign.runner import check_resume, run_campaign
    from .campaign.spec import load_campaign

    spec = load_campaign(campaign, runs, overrides)
    folder = Path(out) if out is not None else Path("results") / spec.spec.name
    check_resume(spec, folder)
    run_campaign(spec, folder, workers, scheduler, serial=serial, outputs=outputs)
    return campaign_report(folder, figures=plots)


def linearize(
    scenario: str | Path,
    times: Sequence[float],
    overrides: dict[str, Any] | None = None,
    *,
    analysis: bool = False,
    delay: int = 0,
    out: str | Path | None = None,
) -> list[LinearModel] | tuple[list[LinearModel], list[AxisMargins]]:
    """Frozen-time linear models (r2m2_pin.linear.LinearModel) along the nominal flight of
    ``scenario`` at ``times`` (s), as ``r2m2 linearize``; with ``analysis`` the closed attitude
    loops' margins too, returned as (models, margins), with ``delay`` controller samples of
    transport delay. ``out`` writes linear_models.npz/.mat (and margins.csv)."""
    from .linear import linearize as _linearize
    from .linear import save_models
    from .run import prepare

    prepared = prepare(resolve_spec(scenario, "scenario"), overrides)
    times = [float(t) for t in times]
    if analysis:
        from .linear.analysis import analyse, write_margins_csv

        models, margins = analyse(prepared, times, delay)
    else:
        models, margins = _linearize(prepared, times), None
    if out is not None:
        folder = ensure_folder(Path(out))
        save_models(models, folder)
        if margins is not None:
            write_margins_csv(margins, folder / "margins.csv")
    return (models, margins) if analysis else models


def animate(
    result: Result | str | Path,
    *,
    html: str | Path | None = None,
    serve: bool = False,
    fps: int = 30,
    max_frames: int = 450,
    exaggeration: float = 1.0,
) -> meshcat.Visualizer:
    """The meshcat animation of a :class:`~r2m2_pin.results.Result` (or a result folder of
    ``r2m2 simulate``), as ``r2m2 animate``: ``html`` writes a self-contained file, ``serve``
    keeps a meshcat server; returns the meshcat Visualizer."""
    from .results import Result as _Result
    from .viz import animate as _animate

    if not isinstance(result, _Result):
        result = _Result.load(result)
    return _animate(result, html=html, serve=serve, fps=fps, max_frames=max_frames,
                    exaggeration=exaggeration)  # fmt: skip
