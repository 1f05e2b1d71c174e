"""Meshcat animation in a real headless Chromium: every shipped vehicle renders, the exported
HTML loads without JavaScript errors, draws the vehicle, and plays; the live server too."""

from __future__ import annotations

import io
import os
import shutil
import subprocess
import sys

import numpy as np
import pytest

from ..conftest import ROOT

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
ARGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--use-angle=swiftshader",
    "--enable-unsafe-swiftshader",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
    "--disable-quic",
]

if CHROMIUM is None:
    if os.environ.get("CI"):
        raise RuntimeError("CI needs Debian's chromium for the browser tests (.ci/run installs it)")
    pytest.skip("chromium is not installed", allow_module_level=True)

RUNS = {  # scenario and overrides giving a short flight of each shipped vehicle
    "benchmark": ("benchmark-ascent", ["end.time=12", "events=[]"]),
    "ring9_booster": ("benchmark-ascent", ['vehicle="ring9_booster"', "end.time=4", "events=[]"]),
    "strapon": ("benchmark-ascent", ['vehicle="strapon"', "end.time=4", "events=[]"]),
    "sphere": ("dropped-sphere", ["end.time=5"]),
    "brick": ("tumbling-brick", ["end.time=2"]),
    "booster-return": ("booster-return", []),  # the whole mission, lift-off to touchdown
}


def _simulate(name, out):
    scenario, sets = RUNS[name]
    cmd = [
        sys.executable,
        "-m",
        "r2m2_pin.cli",
        "simulate",
        scenario,
        "--out",
        str(out),
        "--quiet",
        "--no-plots",
    ]
    for s in sets:
        cmd += ["--set", s]
    run = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert run.returncode == 0, run.stderr[-2000:]


def _browser(url: str, times=(2500, 2500), min_pixels: int = 50):
    """Errors and screenshots (as arrays) at the given waits (ms) after the first frame that
    shows the vehicle (software WebGL can take seconds on a loaded machine: up to 30 s)."""
    from PIL import Image
    from playwright.sync_api import sync_playwright

    errors, shots = [], []
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, args=ARGS)
        page = browser.new_page(viewport={"width": 640, "height": 480})
        page.on("pageerror", lambda e: errors.append(str(e)))
        # resource failures are judged by their response below (a missing favicon is fine)
        page.on(
            "console",
            lambda m: (
                errors.append(m.text)
                if m.type == "error" and not m.text.startswith("Failed to load resource")
                else None
            ),
        )
        page.on(
            "response",
            lambda r: (
                errors.append(f"HTTP {r.status} {r.url}")
                if r.status >= 400 and not r.url.endswith("favicon.ico")
                else None
            ),
        )
        page.goto(url)
        page.wait_for_selector("canvas", timeout=30_000)

        def shot():
            return np.asarray(Image.open(io.BytesIO(page.screenshot())).convert("RGB"), dtype=int)

        for _ in range(60):  # until the scene is drawn
            if _vehicle_pixels(shot()) > min_pixels:
                break
            page.wait_for_timeout(500)
        for wait in times:
            page.wait_for_timeout(wait)
            shots.append(shot())
        browser.close()
    return errors, shots


def _vehicle_pixels(img: np.ndarray) -> int:
    """Whitish-grey pixels (the vehicle's shell) in the central third: the sky is blue."""
    h, w, _ = img.shape
    c = img[h // 6 : 5 * h // 6, w // 4 : 3 * w // 4]
    r, g, b = c[..., 0], c[..., 1], c[..., 2]
    return int(np.sum((r > 150) & (g > 150) & (np.abs(r - b) < 45) & (np.abs(r - g) < 30)))


@pytest.fixture(scope="module")
def benchmark_html(tmp_path_factory):
    out = tmp_path_factory.mktemp("anim")
    _simulate("benchmark", out)
    html = out / "flight.html"
    run = subprocess.run(
        [sys.executable, "-m", "r2m2_pin.cli", "animate", str(out), "--html", str(html)],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert run.returncode == 0, run.stderr[-2000:]
    return html


def test_exported_html_is_self_contained(benchmark_html):
    text = benchmark_html.read_text()
    assert "MeshCat.Viewer" in text and "http://" not in text.split("<script>", 2)[-1][:2000]
    assert 'src="http' not in text and "src='http" not in text


def test_html_loads_draws_the_vehicle_and_plays(benchmark_html):
    errors, (first, second) = _browser(benchmark_html.as_uri())
    assert not errors, errors
    assert _vehicle_pixels(first) > 300, "the vehicle should be drawn near the centre"
    changed = np.mean(np.any(np.abs(first - second) > 30, axis=2))
    assert changed > 0.002, "two frames of the animation should differ"


@pytest.mark.parametrize("name", ["ring9_booster", "strapon", "sphere", "brick"])
def test_every_shipped_vehicle_renders(name, tmp_path):
    _simulate(name, tmp_path)
    from r2m2_pin.viz import load_and_animate

    html = tmp_path / "a.html"
    load_and_animate(tmp_path, html=html, max_frames=60)
    errors, (shot,) = _browser(html.as_uri(), times=(2000,))
    assert not errors, errors
    assert _vehicle_pixels(shot) > 50, name


def test_live_server_on_loopback(tmp_path):
    _simulate("sphere", tmp_path)
    from r2m2_pin.viz import load_and_animate

    vis = load_and_animate(tmp_path, serve=True, max_frames=30)
    try:
        url = vis.url()
        assert url.startswith("http://127.0.0.1:")
        errors, (shot,) = _browser(url, times=(3000,))
        assert not errors, errors
        assert _vehicle_pixels(shot) > 50
    finally:
        vis.window.server_proc.kill()
        vis.window.server_proc.wait(timeout=30)


def test_the_plume_starts_at_the_nozzle_exit_with_its_radius():
    """The cone's wide end (meshcat cylinder top, +y) lies on the nozzle exit and has the exit's
    radius; its tail is downstream along -x of the engine frame (1e-12)."""
    import pinocchio as pin

    from r2m2_pin.viz import PLUME_RADIUS_NOZZLE, PLUME_RADIUS_TAIL, _plume

    M = pin.SE3(pin.rpy.rpyToMatrix(0.1, -0.2, 0.3), np.array([1.0, 2.0, 3.0]))
    exit_x, exit_radius, fraction = -2.3, 0.6, 0.5
    T = _plume(M, fraction, exit_x, exit_radius)
    exit_point = M.translation + M.rotation @ np.array([exit_x, 0.0, 0.0])
    top = T[:3, :3] @ np.array([0.0, 0.5, 0.0]) + T[:3, 3]  # cylinder's +y end
    tail = T[:3, :3] @ np.array([0.0, -0.5, 0.0]) + T[:3, 3]
    np.testing.assert_allclose(top, exit_point, atol=1e-12)
    np.testing.assert_allclose((tail - exit_point) @ M.rotation[:, 0], -20.0 * fraction)
    radial = T[:3, :3] @ np.array([1.0, 0.0, 0.0])
    assert np.linalg.norm(radial) * PLUME_RADIUS_NOZZLE == pytest.approx(exit_radius)
    assert PLUME_RADIUS_TAIL < PLUME_RADIUS_NOZZLE


@pytest.fixture(scope="module")
def mission_folder(tmp_path_factory):
    out = tmp_path_factory.mktemp("mission")
    _simulate("booster-return", out)
    return out


def test_the_whole_return_mission_animates(mission_folder, tmp_path):
    """Lift-off to touchdown in one animation: it loads without errors, draws the stage and
    plays; the separated upper stage leaves on its own track."""
    from r2m2_pin.viz import load_and_animate

    html = tmp_path / "mission.html"
    load_and_animate(mission_folder, html=html, max_frames=150)
    errors, (first, second) = _browser(html.as_uri(), times=(1500, 3000))
    assert not errors, errors
    assert _vehicle_pixels(first) > 50
    changed = np.mean(np.any(np.abs(first - second) > 30, axis=2))
    assert changed > 0.002, "two frames of the animation should differ"


def test_a_dropped_stage_flies_on_ballistically(mission_folder):
    """The upper stage's visuals sit where they were at separation, then move by v tau -
    g tau^2 / 2 with the CoM velocity at separation (1e-9 m)."""
    import pinocchio as pin

    from r2m2_pin.environment.planet import EARTH
    from r2m2_pin.results import Result
    from r2m2_pin.viz import _display_track, _dropped_parts, _dropped_track

    r = Result.load(mission_folder)
    model = pin.buildModelFromXML(r.vehicle_urdf, pin.JointModelFreeFlyer())
    visual = pin.buildGeomFromUrdfString(model, r.vehicle_urdf, pin.GeometryType.VISUAL)
    t = r["t"]
    [(k_sep, geoms)] = _dropped_parts(r, model, visual, t)
    assert {model.frames[g.parentFrame].name for g in geoms} == {"upper"}
    sep = next(e for e in r.events if e["event"] == "separate")
    assert t[k_sep - 1] < sep["time"] <= t[k_sep]
    pos, rot, _ = _display_track(r, EARTH)
    trail = pos + np.einsum("kij,kj->ki", rot, r["com_B"])
    data = model.createData()
    q = pin.neutral(model)
    q[:3], q[3:7] = pos[k_sep], pin.Quaternion(rot[k_sep]).coeffs()
    pin.forwardKinematics(model, data, q)
    track = _dropped_track(model, data, visual, geoms, k_sep, t, trail)
    gdata = pin.GeometryData(visual)
    pin.updateGeometryPlacements(model, data, visual, gdata)
    at = gdata.oMg[visual.getGeometryId(geoms[0].name)].homogeneous
    np.testing.assert_allclose(track(k_sep)[0], at, atol=1e-9)
    k = k_sep + 50
    tau = t[k] - t[k_sep]
    v = (trail[k_sep] - trail[k_sep - 1]) / (t[k_sep] - t[k_sep - 1])
    expected = at[:3, 3] + v * tau + np.array([0.0, 0.0, -0.5 * 9.81 * tau**2])
    np.testing.assert_allclose(track(k)[0][:3, 3], expected, atol=1e-9)
    np.testing.assert_allclose(track(k)[0][:3, :3], at[:3, :3], atol=1e-12)


def test_the_animation_has_a_readout_of_time_altitude_speed_and_phase(mission_folder):
    """One readout panel shows at a time (the frames split evenly among them), each with the
    time, phase, altitude and speed of its first frame; the recorded scene holds them all."""
    from r2m2_pin.results import Result
    from r2m2_pin.viz import (
        READOUTS,
        animate,
        readout_keyframes,
        readout_schedule,
        readout_text,
    )

    r = Result.load(mission_folder)
    k = int(np.searchsorted(r["t"], 320.0))
    text = readout_text(r, k)
    assert f"t = {r['t'][k]:.1f} s" in text and "landing burn" in text
    assert f"altitude {r['altitude'][k] / 1000.0:.2f} km" in text
    assert f"speed {np.linalg.norm(r['v_rel_N'][k]):.0f} m/s" in text
    schedule = readout_schedule(150)
    covered = [f for a, b in schedule for f in range(a, b + 1)]
    assert covered == list(range(150)) and len(schedule) == READOUTS
    keys = readout_keyframes(schedule, 150)
    for frame in range(150):  # exactly one panel shown at every frame, none fading
        shown = []
        for panel in keys:
            before = [on for f, on in panel if f <= frame]
            after = [on for f, on in panel if f >= frame]
            assert before and after and before[-1] == after[0], (frame, panel)
            shown.append(before[-1])
        assert sum(shown) == 1, frame
    vis = animate(r, max_frames=150)
    hud = vis.window.tree["meshcat"]["r2m2"]["hud"]["readout"]
    assert sorted(int(name) for name in hud) == list(range(READOUTS))
    assert all(hud[name].object is not None for name in hud)
