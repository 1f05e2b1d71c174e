"""r2m2: simulate VTVL reusable launch vehicles as articulated multibody systems on Pinocchio.

Every error prints one line on stderr, without a traceback, and exits with a status that says its
kind: 0 ok, 1 a run ended abnormally (diverged, aborted, error), 2 bad input, 3 an I/O or system
fault (results not written, scheduler unreachable), 4 an internal error (set R2M2_DEBUG=1 for the
traceback), 130 interrupted.
"""

from __future__ import annotations

import argparse
import math
import os
import sys

from .errors import OutputError, R2M2Error

EXIT_RUN_ABNORMAL = 1
EXIT_INTERNAL = 4


def _cmd_build(args: argparse.Namespace) -> int:
    from .api import build_urdf
    from .model import VehicleModel
    from .vehicle.massprops import mass_table
    from .vehicle.urdf import layout_to_urdf

    path, layout = build_urdf(args.spec, args.out, args.shipped)
    model = VehicleModel(layout, layout_to_urdf(layout))
    print(mass_table(layout))
    print(
        f"\nwrote {path}  (Pinocchio: nq = {model.model.nq}, nv = {model.model.nv}, "
        f"{len(layout.engines)} engines, {len(layout.fins)} fins, "
        f"{len(layout.thrusters)} RCS thrusters, {len(layout.tanks)} tanks"
        + (f", {len(layout.legs)} legs)" if layout.legs else ")")
    )
    return 0


def _cmd_aero(args: argparse.Namespace) -> int:
    from pathlib import Path

    from .aero.database import database_to_toml
    from .aero.generator import body_geometry, generate_database
    from .api import load_vehicle, output_file
    from .fileio import write_text_atomic

    layout = load_vehicle(args.spec)
    try:
        geometry = body_geometry(layout, args.regime, args.stage)
    except ValueError as exc:
        raise _usage(f"--stage: {exc}") from None
    name = f"{layout.name} {args.regime}" + (f" ({args.stage})" if args.stage else "")
    ref = layout.aero
    db = generate_database(
        geometry,
        args.regime,
        name,
        ref.reference_area if ref else None,
        ref.reference_length if ref else None,
    )
    from .paths import VEHICLES_DIR

    name = f"{layout.name}_{args.regime}.toml"
    if args.shipped:
        out = output_file(None, name, VEHICLES_DIR / "aero" / name)
    else:
        out = output_file(args.out, name, Path(name))
    write_text_atomic(out, database_to_toml(db))
    c0 = db.lookup(0.5, 0.0, 0.0, 0.0)
    print(
        f"wrote {out}: {len(db.mach)} Mach x {len(db.tables['cz'].angles)} alpha points; "
        f"c_x(Ma 0.5, 0 deg) = {c0.cx:.3f}, moment reference x = {db.moment_reference[0]:.3f} m"
    )
    return 0


def _overrides(items: list[str] | None) -> dict:
    from .scenario import parse_override

    return dict(parse_override(item) for item in (items or []))


def _cmd_simulate(args: argparse.Namespace) -> int:
    from pathlib import Path

    from .paths import resolve_spec

    resolve_spec(args.scenario, "scenario")  # a bad name is said before anything loads
    from .fileio import ensure_folder
    from .run import prepare

    build_time = _native_extension()
    prepared = prepare(args.scenario, _overrides(args.set))
    out = ensure_folder(Path(args.out) if args.out else Path("results") / prepared.scenario.name)
    compile_time = _compile_kernels(prepared) + build_time
    t_end = prepared.config.t_end
    bar = None
    if not args.quiet and sys.stderr.isatty() or args.progress:
        from tqdm import tqdm

        bar = tqdm(  # created after the kernels are compiled: its estimate is the flight's
            total=round(t_end, 3),
            unit="s sim",
            desc=prepared.scenario.name,
            bar_format="{l_bar}{bar}| {n:.1f}/{total:.1f} s [{elapsed}<{remaining}]",
        )

    def progress(t: float) -> None:
        if bar is not None:
            bar.n = round(min(t, t_end), 3)
            bar.refresh() if int(t * 10) % 10 == 0 else None

    result = prepared.run(progress)
    if bar is not None:
        bar.n = round(result.summary["t_final"], 3)
        bar.close()
    opts = prepared.scenario.output
    result.save(out, csv_export=opts.csv, mat_export=opts.mat)
    figures = []
    if opts.plots and not args.no_plots:
        from .plots import plot_result

        figures = plot_result(result, out, prepared)
    result.summary["startup_time"] = max(result.summary.get("startup_time", 0.0), compile_time)
    _print_summary(result, out, figures)
    if result.status not in ("ok", "impact", "landed"):
        print(f"r2m2: run {result.status}: {result.message}", file=sys.stderr)
        return EXIT_RUN_ABNORMAL
    return 0


NATIVE_BUILD_NOTE = (
    "r2m2: building the native extension (once per installation: about 40 s on two cores, "
    "up to 1.4 GB of memory)"
)
KERNELS_NOTE = "r2m2: compiling the kernels (once per installation: about 30 s on two cores)"


def _native_extension() -> float:
    """Build (first run on a machine) or load the native extension before anything is
    prepared, saying so first when building, and saying once on stderr when the runs will fly
    without it; seconds taken."""
    import time

    from . import native

    t0 = time.perf_counter()
    native.check_environment()
    if not native.cached():
        print(NATIVE_BUILD_NOTE, file=sys.stderr, flush=True)
    if native.load() is None and os.environ.get("R2M2_NATIVE", "1") != "0":
        print(
            f"r2m2: no native extension ({native.why_not()}): flying on the Python path, about "
            "3.4x slower",
            file=sys.stderr,
            flush=True,
        )
    return time.perf_counter() - t0


def _compile_kernels(prepared) -> float:
    """Compile (first run on a machine) or load the kernels before the clock and the progress
    bar start, saying so first when compiling; seconds taken."""
    from .jit import kernels_cached
    from .simulation import warm_up

    if not kernels_cached():
        print(KERNELS_NOTE, file=sys.stderr, flush=True)
    return warm_up(prepared.plant, prepared.initial)


def event_text(e: dict) -> str:
    """One event of a result's log as a line: "t = 12.345 s: burnout lox" (what it names
    after the event's kind, nothing when it names nothing)."""
    what = "" if e["event"] == "liftoff" else (e.get("tank") or e.get("target") or e.get("name"))
    return f"t = {e['time']:.3f} s: {e['event']}" + (f" {what}" if what else "")


def _print_summary(result, out, figures) -> None:
    s = result.summary
    rows = [
        ("status", f"{result.status}: {result.message}"),
        ("final time", f"{s['t_final']:.3f} s"),
        ("altitude", f"{s['altitude'] / 1000:.3f} km"),
        ("speed inertial / relative", f"{s['speed_inertial']:.1f} / {s['speed_relative']:.1f} m/s"),
        ("mass", f"{s['mass']:.1f} kg"),
        (
            "propellant left",
            ", ".join(f"{k} {v:.1f} kg" for k, v in s["propellant"].items()) or "-",
        ),
        ("max dynamic pressure", f"{s['max_q_dyn'] / 1000:.2f} kPa"),
        ("max Mach", f"{s['max_mach']:.2f}"),
        ("wall time", f"{s['wall_time']:.2f} s (real-time factor {s['real_time_factor']:.1f})"),
    ]
    if s.get("startup_time", 0.0) > 0.5:  # the first run on a machine compiles the kernels
        rows.append(
            (
                "first-run builds",
                f"{s['startup_time']:.1f} s (native extension and kernels; cached for later runs)",
            )
        )
    path = s.get("native")
    if path:
        rows.append((
            "dynamics path",
            f"{path['path']} ({path['one_call_steps']} of {path['steps']} steps in one native call)"
            + (f"; {path['reason']}" if path["reason"] else ""),
        ))  # fmt: skip
    rows.append(("RHS evaluations", f"{s['rhs_evaluations']}"))
    nav = s.get("navigation")
    if nav and "rms_position_N" in nav:  # flown on a navigation filter
        rms = ", ".join(f"{x:.2f}" for x in nav["rms_position_N"])
        rows.append((
            "navigation",
            f"{' + '.join(nav['sensors'])}; RMS position error (N, E, D) {rms} m; NEES inside "
            f"its 95 % bounds {100 * nav['nees_inside_95']:.1f} % of the samples",
        ))  # fmt: skip
    for e in result.events:
        rows.append(("event", event_text(e)))
    width = max(len(k) for k, _ in rows)
    for key, value in rows:
        print(f"{key:<{width}}  {value}")
    print(f"{'results':<{width}}  {out}" + (f" ({len(figures)} figures)" if figures else ""))


def _cmd_linearize(args: argparse.Namespace) -> int:
    from pathlib import Path

    from .errors import SpecError

    try:
        text = ",".join(args.times) if isinstance(args.times, list) else str(args.times)
        args.times = text
        times = [float(t) for t in text.replace(" ", ",").split(",") if t.strip()]
    except ValueError:
        raise SpecError("--times", "times", args.times, "expected seconds, e.g. 10,30,60") from None
    if not times or any(not (0.0 <= t < math.inf) for t in times):
        raise SpecError("--times", "times", args.times, "expected times >= 0 s, e.g. 10,30,60")
    from .paths import resolve_spec

    resolve_spec(args.scenario, "scenario")
    import numpy as np

    from .fileio import ensure_folder
    from .linear import linearize, save_models
    from .run import prepare

    _native_extension()
    prepared = prepare(args.scenario, _overrides(args.set))
    late = [t for t in times if t > prepared.config.t_end]
    if late:
        raise SpecError(
            "--times", "times", args.times,
            f"{late[0]:g} s is after the run's end ({prepared.config.t_end:g} s, end.time)",
        )  # fmt: skip
    if args.analysis and prepared.scenario.controller.type != "pd":
        raise SpecError(
            str(prepared.source),
            "controller.type",
            prepared.scenario.controller.type,
            "--analysis closes the attitude loops: it needs the pd controller",
        )
    out = Path(args.out) if args.out else Path("results") / prepared.scenario.name
    ensure_folder(out, create=False)  # checked now, created once there is something to write
    _compile_kernels(prepared)
    try:
        if args.analysis:
            from .linear.analysis import analyse, write_margins_csv

            laws: list = []
            models, margins = analyse(prepared, times, args.delay, laws)
        else:
            models = linearize(prepared, times)
    except ValueError as exc:
        raise SpecError("--times", "times", args.times, str(exc)) from None
    ensure_folder(out)
    files = save_models(models, out)
    if args.analysis:
        from .linear.analysis import loop_response
        from .plots import stability_figures

        write_margins_csv(margins, out / "margins.csv")
        files.append(out / "margins.csv")
        loops = []  # the Nichols chart: the pitch and yaw loops at every frozen time
        for m, law in zip(models, laws):
            for axis in ("pitch", "yaw"):
                w, resp = loop_response(m, *law, prepared.config.controller_dt, axis, args.delay)
                loops.append((f"{axis}, t = {m.time:.1f} s", w, resp))
        if not args.no_plots:
            files += stability_figures(margins, out, loops)
        # gain margins as the figure draws them: the reduction and the increase that
        # destabilise, both positive dB ("-": none, or an axis without a linear actuator)
        print(
            f"{'t [s]':>8} {'axis':<6}{'GM red dB':>10}{'GM inc dB':>10}{'PM deg':>8}"
            f"{'DM s':>8}{'wc rad/s':>9}{'M_alpha':>9}{'SM cal':>8}"
        )

        def cell(value: float, width: int, digits: int) -> str:
            return f"{value:{width}.{digits}f}" if math.isfinite(value) else f"{'-':>{width}}"

        for r in margins:
            print(
                f"{r.time:8.2f} {r.axis:<6}{cell(-r.gain_margin_low_db, 10, 2)}"
                f"{cell(r.gain_margin_high_db, 10, 2)}{cell(r.phase_margin_deg, 8, 1)}"
                f"{cell(r.delay_margin_s, 8, 3)}{cell(r.crossover_rad_s, 9, 2)}"
                f"{cell(r.m_alpha, 9, 3)}{cell(r.static_margin_cal, 8, 2)}"
            )
        print("GM red / inc: the gain reduction / increase that destabilises the loop (dB); -: "
              "no such crossing, or an axis without a linear actuator (roll on the on-off RCS "
              "alone, any axis after cut-off: not analysed)")  # fmt: skip
    print(
        f"{'t [s]':>8}{'Mach':>7}{'q [kPa]':>9}{'mass [t]':>10}  "
        "fastest unstable / slowest poles [1/s]"
    )
    for m in models:
        poles = np.linalg.eigvals(m.A)
        unstable = poles[poles.real > 1e-9]
        worst = max(unstable.real) if unstable.size else 0.0
        c = m.condition
        print(
            f"{m.time:8.2f}{c['mach']:7.2f}{c['q_dyn'] / 1e3:9.2f}{c['mass'] / 1e3:10.2f}  "
            f"{worst:.4g} / {min(abs(poles)):.3g}  ({len(m.states)} states, {len(m.inputs)} inputs)"
        )
    print(f"wrote {', '.join(str(f) for f in files)}")
    return 0


def _cmd_bench(args: argparse.Namespace) -> int:
    import json

    from .bench import real_time_factor, rhs_breakdown, step_breakdown
    from .run import prepare

    overrides = _overrides(args.set)
    _native_extension()
    prepared = prepare(args.scenario, overrides)
    path = prepared.plant.native_path()
    parts = rhs_breakdown(prepared)
    print(f"dynamics path: {path['path']}" + (f" ({path['reason']})" if path["reason"] else ""))
    print(
        f"right-hand side of '{prepared.scenario.name}' ({prepared.layout.name}, "
        f"nv = {prepared.plant.nv}), microseconds per call:"
    )
    for key, value in parts.items():
        unit = "x" if key.startswith("ratio") else "us"
        print(f"  {key:<26}{value:9.2f} {unit}")
    steps = step_breakdown(prepare(args.scenario, overrides))
    print(f"one step of dt = {prepared.config.dt} s, microseconds (one timed flight):")
    for key, value in steps.items():
        print(f"  {key:<26}{value:9.1f} us")
    flight = real_time_factor(lambda: prepare(args.scenario, overrides), args.flights)
    low, high = flight["real_time_factor_range"]
    print(
        f"flight: {flight['flight_time_s']:.1f} s simulated in {flight['wall_time_s']:.2f} s "
        f"wall (dt = {flight['dt']} s, median of {flight['flights']}): real-time factor "
        f"{flight['real_time_factor']:.1f} (range {low:.1f}-{high:.1f}), "
        f"{flight['rhs_evaluations']} RHS evaluations, "
        f"{flight['us_per_rhs_in_flight']:.1f} us per RHS including the integrator, "
        f"events, controller and outputs"
    )
    cv = flight.get("convex")
    if cv:
        print(
            f"convex planner: {cv['solves']} solves for {cv['plans']} plans at N = {cv['nodes']}"
            f" nodes, per solve median {cv['median_s'] * 1e3:.1f} ms, p95 "
            f"{cv['p95_s'] * 1e3:.1f} ms (cvxpy with Clarabel, as flown)"
        )
    report = {"path": path, "rhs_us": parts, "step_us": steps, "flight": flight}
    if args.convergence:
        from .bench import convergence_study

        rows = convergence_study(args.scenario, overrides)
        report["convergence"] = rows
        print("convergence (differences to the finest step):")
        for row in rows:
            print(
                f"  dt {row['dt']:.4f} s: position {row['d_position_m']:.3g} m, velocity "
                f"{row['d_velocity_m_s']:.3g} m/s, attitude {row['d_attitude_deg']:.3g} deg "
                f"(max along the flight {row['d_attitude_max_deg']:.3g}), propellant "
                f"{row['d_propellant_kg']:.3g} kg, wall {row['wall_s']:.2f} s"
            )
    if args.json:
        print(json.dumps(report, indent=2))
    return 0


def _cmd_montecarlo(args: argparse.Namespace) -> int:
    from pathlib import Path

    from .campaign.report import campaign_report
    from .campaign.runner import check_resume, run_campaign
    from .campaign.spec import load_campaign
    from .fileio import ensure_folder
    from .jit import kernels_cached

    campaign = load_campaign(args.campaign, args.runs, _overrides(args.set))  # (says bad names)
    out = Path(args.out) if args.out else Path("results") / campaign.spec.name
    check_resume(campaign, out)  # before anything is created or changed
    ensure_folder(out, "campaign folder", create=False)  # created once the cluster answers
    if args.scheduler is None:  # the workers of this installation use what is built here
        _native_extension()
        if not kernels_cached():
            print(KERNELS_NOTE.replace("kernels", "kernels here before the workers start"),
                  file=sys.stderr, flush=True)  # fmt: skip
    bar = None
    if not args.quiet:
        from tqdm import tqdm

        bar = tqdm(total=campaign.spec.runs, unit="run", desc=campaign.spec.name)

    def progress(done, failed, total, rate):
        if bar is not None:
            bar.n = done
            bar.set_postfix(failed=failed, per_min=f"{rate:.1f}")
            bar.refresh()

    try:
        outcome = run_campaign(
            campaign,
            out,
            args.workers,
            args.scheduler,
            progress,
            args.connect_timeout,
            args.serial,
            outputs=args.outputs,
        )
    finally:
        if bar is not None:
            bar.close()
    report = campaign_report(out, figures=not args.no_plots)
    ok = report["finished_normally"]
    print(
        f"{campaign.spec.name}: {len(outcome.rows)} of {campaign.spec.runs} runs in {out} "
        f"({ok} finished normally, failure rate against the criterion "
        f"{_rate(report['failure_rate'])}) in {outcome.wall_time:.1f} s"
    )
    _print_landing(report)
    if outcome.unstored:
        from .errors import OutputError

        raise OutputError(
            str(out),
            f"{len(outcome.unstored)} runs could not be stored ({outcome.unstored_reason}); "
            "run the same command again to resume",
        )
    return 0


def _cmd_report(args: argparse.Namespace) -> int:
    from pathlib import Path

    from .campaign.report import campaign_report, display
    from .errors import MISSING, SpecError

    folder = Path(args.folder)
    if not (folder / "runs").is_dir():
        raise SpecError(str(folder), "<folder>", MISSING, "not a campaign folder (no runs/)")
    criterion = None
    if args.criterion:
        criterion = {}
        import math

        for item in args.criterion:
            key, _, value = item.partition("=")
            try:
                limit = float(value)
            except ValueError:
                raise SpecError("--criterion", key, value, "expected NAME=NUMBER") from None
            if key.endswith("_deg"):  # degrees at the edge, radians inside
                key, limit = key[:-4], math.radians(limit)
            criterion[key] = limit
    report = campaign_report(
        folder, tuple(args.output) if args.output else None, criterion, not args.no_plots
    )
    planned = report.get("planned_runs")
    missing = report.get("missing_runs", [])
    damaged = report.get("damaged_runs", [])
    print(
        f"{report['runs']} runs"
        + (f" of {planned} planned" if planned is not None else "")
        + f", {report['finished_normally']} finished normally, failure "
        f"rate {_rate(report['failure_rate'])} against {_criterion_text(report['criterion'])}"
    )
    if missing:
        print(f"missing runs ({len(missing)}): {_run_list(missing)}")
    for run, reason in damaged:
        print(f"damaged: {run}: {reason}")
    _print_landing(report)
    print(
        f"{'output':<30}{'unit':<6}{'mean':>13}{'std':>12}{'p5':>13}{'p50':>13}{'p95':>13}"
        f"{'min':>13}{'max':>13}"
    )
    for name, s in report["statistics"].items():
        if s.get("n"):
            unit, k = display(name)
            print(
                f"{name:<30}{unit:<6}{s['mean'] * k:>13.5g}{s['std'] * k:>12.4g}"
                f"{s['p5'] * k:>13.5g}{s['p50'] * k:>13.5g}{s['p95'] * k:>13.5g}"
                f"{s['min'] * k:>13.5g}{s['max'] * k:>13.5g}"
            )
    if args.compare:
        import json

        from .campaign.compare import compare_campaigns, comparison_lines
        from .fileio import write_text_atomic

        cmp = compare_campaigns(folder, Path(args.compare))
        print()
        print("\n".join(comparison_lines(cmp)))
        write_text_atomic(folder / "comparison.json", json.dumps(cmp, indent=2) + "\n")
    return 0


def _print_landing(report: dict) -> None:
    """The touchdown outcome of a mission campaign, if its runs touch down."""
    landing = report.get("landing")
    if not landing:
        return
    import math

    runs = report["runs"]
    text = (
        f"landed {landing['landed']} of {runs} ({_rate(landing['success_rate'])}), "
        f"crashed {landing['crashed']}, tipped over {landing.get('tipped_over', 0)}, "
        f"no touchdown {landing['no_touchdown']}"
    )
    ell = landing["footprint_3sigma"]
    if "semi_axes" in ell:
        (a, b), angle = ell["semi_axes"], math.degrees(ell["angle"])
        north, east = ell["mean"]
        text += (
            f"; footprint mean {north:.2f} m north, {east:.2f} m east of the target, 3-sigma "
            f"ellipse {a:.2f} m x {b:.2f} m (major axis {angle:.0f} deg from north to east)"
        )
    print(text)


def _rate(rate: float) -> str:
    return "n/a (no runs)" if rate != rate else f"{rate:.1%}"


def _criterion_text(criterion: dict) -> str:
    """``max_pitch_error <= 1 deg, ...`` (limits in degrees where they are angles)."""
    import math

    if not criterion:
        return "status only"
    return ", ".join(
        f"{k} <= {math.degrees(v):.4g} deg" if k.endswith("_error") else f"{k} <= {v:.4g}"
        for k, v in criterion.items()
    )


def _run_list(runs: list[int], limit: int = 12) -> str:
    text = ", ".join(str(r) for r in runs[:limit])
    return text + (f", ... ({len(runs)} in all)" if len(runs) > limit else "")


def _cmd_animate(args: argparse.Namespace) -> int:
    from pathlib import Path

    from .errors import MISSING, SpecError
    from .results import Result
    from .viz import animate

    folder = Path(args.result)
    if not (folder / "summary.json").is_file() or not (folder / "vehicle.urdf").is_file():
        raise SpecError(
            str(folder),
            "<folder>",
            MISSING,
            "not a results folder with vehicle.urdf (write one with r2m2 simulate)",
        )
    if not args.html and not args.serve:
        args.html = str(folder / "animation.html")
    if args.html:
        from .api import output_file

        args.html = str(output_file(args.html, "animation.html"))
    vis = animate(
        Result.load(folder),
        html=args.html,
        serve=args.serve,
        fps=args.fps,
        max_frames=args.max_frames,
        exaggeration=args.exaggeration,
    )
    if args.html:
        print(f"wrote {args.html} (self-contained, plays offline)")
    if args.serve:
        print(f"meshcat server: {vis.url()}  (Ctrl-C to stop)")
        try:
            import time

            while True:
                time.sleep(1.0)
        except KeyboardInterrupt:
            pass
    return 0


def _usage(message: str):
    from .errors import R2M2Error

    return R2M2Error(message)


class _Parser(argparse.ArgumentParser):
    """argparse with its usage errors on one line (exit 2), like every other error."""

    def error(self, message: str):
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def _positive(kind):
    def parse(text: str):
        try:
            value = kind(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not a {kind.__name__}") from None
        if not value > 0 or not math.isfinite(value):
            raise argparse.ArgumentTypeError(f"must be a finite number > 0 (got {text})")
        return value

    parse.__name__ = f"positive {kind.__name__}"
    return parse


positive_int, positive_float = _positive(int), _positive(float)


def nonnegative_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None
    if value < 0:
        raise argparse.ArgumentTypeError(f"must be >= 0 (got {text})")
    return value


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="r2m2",
        description=__doc__.split("\n\n")[0],
        epilog="exit status: 0 ok, 1 run ended abnormally, 2 bad input, 3 I/O or system "
        "fault, 4 internal error, 130 interrupted",
    )
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    p = sub.add_parser("build", help="write a vehicle's URDF and print its mass properties")
    p.add_argument("spec", help="vehicle spec file, or a shipped name such as 'benchmark'")
    p.add_argument("--out", help="URDF file, or a folder for <name>.urdf (default ./<name>.urdf)")
    p.add_argument(
        "--shipped",
        action="store_true",
        help="regenerate the shipped urdf/<name>.urdf instead (maintainers)",
    )
    p.set_defaults(func=_cmd_build)
    p = sub.add_parser("aero", help="generate a vehicle's aerodynamic database (semi-empirical)")
    p.add_argument("spec", help="vehicle spec file or shipped name")
    p.add_argument(
        "--regime",
        choices=("ascent", "descent"),
        default="ascent",
        help="nose first (ascent) or tail first (descent) for the beta tables",
    )
    p.add_argument("--stage", help="use this stage alone (e.g. the first stage in descent)")
    p.add_argument(
        "--out", help="file, or a folder for <name>_<regime>.toml (default ./<name>_<regime>.toml)"
    )
    p.add_argument(
        "--shipped",
        action="store_true",
        help="regenerate the shipped vehicles/aero/<name>_<regime>.toml instead (maintainers)",
    )
    p.set_defaults(func=_cmd_aero)
    p = sub.add_parser("simulate", help="fly a scenario and write results and figures")
    p.add_argument("scenario", help="scenario file, or a shipped name such as 'benchmark-ascent'")
    p.add_argument("--out", help="results folder (default results/<scenario>)")
    p.add_argument(
        "--set",
        action="append",
        metavar="PATH=VALUE",
        help="override a scenario field, e.g. --set controller.kp=[2,2,2]",
    )
    p.add_argument("--no-plots", action="store_true", help="skip the figures")
    p.add_argument("--progress", action="store_true", help="progress bar even when not a tty")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=_cmd_simulate)
    p = sub.add_parser("animate", help="animate a flight in Meshcat (HTML export or server)")
    p.add_argument("result", help="results folder of r2m2 simulate")
    p.add_argument(
        "--html", help="write a self-contained HTML file (default RESULT/animation.html)"
    )
    p.add_argument("--serve", action="store_true", help="start a meshcat server on localhost")
    p.add_argument("--fps", type=positive_int, default=30, help="frames per second (> 0)")
    p.add_argument("--max-frames", type=positive_int, default=450, help="subsample long flights")
    p.add_argument(
        "--exaggeration", type=positive_float, default=20.0,
        help="draw bending angles this many times their size (default 20)",
    )  # fmt: skip
    p.set_defaults(func=_cmd_animate)
    p = sub.add_parser("montecarlo", help="run a Monte Carlo campaign on Dask (resumable)")
    p.add_argument("campaign", help="campaign file or shipped name")
    p.add_argument("--out", help="campaign folder (default results/<campaign>)")
    p.add_argument("--workers", type=positive_int, default=2, help="local Dask worker processes")
    p.add_argument("--scheduler", help="address of an existing Dask scheduler")
    p.add_argument(
        "--connect-timeout",
        type=positive_float,
        default=10.0,
        help="seconds to wait for the scheduler before giving up (default 10)",
    )
    p.add_argument(
        "--serial", action="store_true", help="fly the runs one by one in this process (no Dask)"
    )
    p.add_argument("--runs", type=positive_int, help="override the number of runs")
    p.add_argument(
        "--set",
        action="append",
        metavar="PATH=VALUE",
        help="override a campaign field, e.g. --set overrides.end.time=30",
    )
    p.add_argument(
        "--outputs", choices=("all", "summary"), default="all",
        help="store each run's time series (all, default) or only its summary and table row",
    )  # fmt: skip
    p.add_argument("--no-plots", action="store_true", help="skip the campaign figures")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=_cmd_montecarlo)
    p = sub.add_parser("montecarlo-report", help="statistics and figures of a campaign folder")
    p.add_argument("folder", help="campaign folder of r2m2 montecarlo")
    p.add_argument("--output", action="append", help="summary field to analyse (repeatable)")
    p.add_argument(
        "--criterion",
        action="append",
        metavar="NAME=LIMIT",
        help="failure criterion, e.g. max_pitch_error_deg=1 (or _error in rad)",
    )
    p.add_argument("--no-plots", action="store_true", help="skip the figures")
    p.add_argument("--compare", metavar="FOLDER",
                   help="a second campaign folder to compare with, run for run when both "
                        "have the same seed (writes comparison.json)")  # fmt: skip
    p.set_defaults(func=_cmd_report)
    p = sub.add_parser("linearize", help="frozen-time linear models along the nominal flight")
    p.add_argument("scenario", help="scenario file or shipped name")
    p.add_argument("--times", required=True, nargs="+",
                   help="frozen times in s: 10,30,60,90 or 10 30 60 90")  # fmt: skip
    p.add_argument("--out", help="folder for linear_models.npz/.mat (default results/<scenario>)")
    p.add_argument("--set", action="append", metavar="PATH=VALUE", help="override a field")
    p.add_argument(
        "--analysis",
        action="store_true",
        help="also tabulate M_alpha, M_delta, static margin and loop margins (margins.csv)",
    )
    p.add_argument(
        "--delay",
        type=nonnegative_int,
        default=0,
        help="computation delay of the controller in samples for the margins (default 0)",
    )
    p.add_argument("--no-plots", action="store_true", help="skip margins.png and nichols.png")
    p.set_defaults(func=_cmd_linearize)
    p = sub.add_parser("bench", help="cost of the dynamics and real-time factor of a scenario")
    p.add_argument(
        "scenario",
        nargs="?",
        default="benchmark-ascent",
        help="scenario (default benchmark-ascent)",
    )
    p.add_argument("--set", action="append", metavar="PATH=VALUE", help="override a scenario field")
    p.add_argument("--json", action="store_true", help="also print the figures as JSON")
    p.add_argument(
        "--flights", type=positive_int, default=3, help="flights for the real-time factor"
    )
    p.add_argument(
        "--convergence",
        action="store_true",
        help="also fly with dt/2 and dt/4 and report the differences",
    )
    p.set_defaults(func=_cmd_bench)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except R2M2Error as exc:
        print(f"r2m2: error: {_one_line(str(exc))}", file=sys.stderr)
        return exc.exit_code
    except KeyboardInterrupt:
        print("r2m2: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # the reader went away (``r2m2 build x | head``): not an error
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0
    except OSError as exc:  # the machine, e.g. a full disk while caching compiled kernels
        where = f": {exc.filename}" if exc.filename else ""
        print(f"r2m2: error: I/O error{where}: {exc.strerror or exc}", file=sys.stderr)
        return OutputError.exit_code
    except Exception as exc:  # noqa: BLE001 - a bug: still one line, the traceback on request
        if os.environ.get("R2M2_DEBUG"):
            raise
        print(
            f"r2m2: internal error: {type(exc).__name__}: {_one_line(str(exc))} "
            "(a bug; R2M2_DEBUG=1 shows the traceback)",
            file=sys.stderr,
        )
        return EXIT_INTERNAL


def _one_line(text: str, limit: int = 300) -> str:
    text = " ".join(text.split())
    return text if len(text) <= limit else text[: limit - 3] + "..."


if __name__ == "__main__":
    sys.exit(main())
