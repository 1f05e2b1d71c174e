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
    run = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True)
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
        vis.window.server_proc.wait()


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
