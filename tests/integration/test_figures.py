"""What the figures show: legends, commands beside actual values, units; no empty figures.

The figures are captured before they are saved (the save helper is replaced), so the tests read
their axes, lines and labels as a reader of the PNG would see them.
"""

from __future__ import annotations

import json
import shutil

import numpy as np
import pytest

import r2m2_pin.campaign.report as report_module
import r2m2_pin.plots as plots
from r2m2_pin.cli import main
from r2m2_pin.run import prepare


@pytest.fixture
def captured(monkeypatch):
    figures = {}

    def keep(fig, path):
        figures[path.name] = fig
        return path

    monkeypatch.setattr(plots, "_save", keep)
    monkeypatch.setattr(report_module, "_save", keep)
    return figures


@pytest.fixture(scope="module")
def benchmark():
    return prepare("benchmark-ascent", {"end.time": 20.0, "events": []}).run()


def _labels(ax) -> list[str]:
    legend = ax.get_legend()
    return [t.get_text() for t in legend.get_texts()] if legend else []


def test_actuator_figure_shows_commands_fin_incidence_and_named_traces(
    benchmark, captured, tmp_path
):
    plots.plot_result(benchmark, tmp_path)
    pitch, yaw, fins, alpha, rcs = captured["actuators.png"].axes
    names = benchmark.summary["parts"]
    gimballed = [n for n, g in zip(names["engines"], names["gimballed"]) if g]
    for k, a in enumerate((pitch, yaw)):  # every gimballed engine, command dashed under it
        assert _labels(a) == gimballed and "command" in a.get_ylabel()
        dashed = [ln for ln in a.lines if ln.get_linestyle() == "--"]
        solid = [ln for ln in a.lines if ln.get_linestyle() == "-"]
        assert len(dashed) == len(solid) == len(gimballed)
        assert all(d.get_linewidth() > s.get_linewidth() for d, s in zip(dashed, solid))
        e = names["engines"].index(gimballed[-1])
        np.testing.assert_allclose(
            solid[-1].get_ydata(), np.degrees(benchmark["tvc"][:, 2 * e + k])
        )
    assert _labels(fins) == names["fins"]
    assert sum(1 for line in fins.lines if line.get_linestyle() == "--") == len(names["fins"])
    assert "local AoA" in alpha.get_ylabel() and _labels(alpha) == names["fins"]
    airflow = benchmark["q_dyn"] > 100.0
    np.testing.assert_allclose(
        alpha.lines[0].get_ydata()[airflow], np.degrees(benchmark["fin_alpha"][airflow, 0])
    )
    assert _labels(rcs) == names["thrusters"] and "kN" in rcs.get_ylabel()
    for k, line in enumerate(rcs.lines):  # thrust values, not stacked offsets
        np.testing.assert_allclose(line.get_ydata(), benchmark["rcs_thrust"][:, k] / 1000.0)
    for a in (pitch, yaw, fins, alpha, rcs):  # legends beside the panels
        anchor = a.get_legend().get_bbox_to_anchor().transformed(a.transAxes.inverted())
        assert anchor.x0 >= 0.99
    throttle = captured["reference_profiles.png"].axes[0]
    assert _labels(throttle) == names["engines"]


def test_inertia_and_incidence_panels_are_readable(benchmark, captured, tmp_path):
    plots.plot_result(benchmark, tmp_path)
    moi = captured["mci.png"].axes[2]
    styles = {line.get_label(): (line.get_linestyle(), line.get_linewidth()) for line in moi.lines}
    assert styles["I_yy"] != styles["I_zz"], "I_yy must stay visible under I_zz"
    low, high = moi.get_ylim()
    labelled = [
        t for t in moi.get_yticklabels() if t.get_text() and low <= t.get_position()[1] <= high
    ]
    assert len(labelled) >= 3, "the log inertia axis labels more than its decades"
    ref = captured["reference_profiles.png"].axes
    for a in ref[1:]:  # no panel of a command that stays zero
        assert np.any(np.abs(a.lines[0].get_ydata()) > 0.0), a.get_ylabel()
    assert len(ref) - 1 == sum(np.any(benchmark["euler_cmd"][:, k] != 0.0) for k in range(3))
    incidence = captured["trajectory.png"].axes[4]
    assert "angle of attack" in incidence.get_ylabel() and "sideslip" in incidence.get_ylabel()


def test_a_vehicle_without_actuators_gets_no_empty_figures(tmp_path):
    sphere = prepare("dropped-sphere", {"end.time": 5.0}).run()
    written = {p.name for p in plots.plot_result(sphere, tmp_path)}
    assert written == {"trajectory.png", "mci.png"}
    assert sorted(p.name for p in tmp_path.iterdir()) == ["mci.png", "trajectory.png"]


def test_campaign_statistics_and_histograms_in_degrees(tmp_path, captured, capsys):
    spec = tmp_path / "c.toml"
    spec.write_text(
        'name = "deg"\nscenario = "benchmark-ascent"\nruns = 2\nseed = 5\n'
        'overrides = { "end.time" = 30.0, "events" = [], "integrator.output_dt" = 0.4 }\n'
        "[criterion]\nmax_pitch_error_deg = 1.0\n"
        '[[dispersions]]\npath = "aero.cn_scale"\ndistribution = "normal"\nmean = 1.0\n'
        "sigma = 0.1\n"
    )
    out = tmp_path / "out"
    assert main(["montecarlo", str(spec), "--out", str(out), "--serial", "--quiet"]) == 0
    capsys.readouterr()
    assert main(["montecarlo-report", str(out)]) == 0
    text = capsys.readouterr().out
    assert "max_pitch_error <= 1 deg" in text, text
    stored = json.loads((out / "report.json").read_text())["statistics"]["max_pitch_error"]
    row = next(line.split() for line in text.splitlines() if line.startswith("max_pitch_error"))
    assert row[1] == "deg"
    assert float(row[2]) == pytest.approx(np.degrees(stored["mean"]), rel=1e-4)
    for a in captured["histograms.png"].axes:  # runs are counted: whole-number ticks
        if not a.axison:
            continue  # (an unused panel)
        ticks = [v for v in a.get_yticks() if a.get_ylim()[0] <= v <= a.get_ylim()[1]]
        assert all(float(v).is_integer() for v in ticks), ticks
    titles = [a.get_title() for a in captured["histograms.png"].axes if a.get_title()]
    assert "max_pitch_error [deg]" in titles and "altitude [m]" in titles
    shutil.rmtree(out)
