"""Landing legs and ground contact on a squat lander (20 t body, four legs of 100 kg, no
engines) dropped onto its pad over a spherical, non-rotating planet in vacuum: the closed
forms of a damped single-degree-of-freedom impact, static equilibrium, energy, friction on a
slope."""

from __future__ import annotations

import math

import numpy as np
import pytest

import r2m2_pin.simulation as simulation
from r2m2_pin.environment.planet import EARTH
from r2m2_pin.legs import contact_substeps
from r2m2_pin.run import prepare

K, C, MU = 2.0e5, 2.0e4, 0.6

VEHICLE = """
name = "lander"
[[stages]]
name = "hull"
x_bottom = 0.0
length = 4.0
radius = 1.0
dry_mass = 20000.0
com = [2.0, 0.0, 0.0]
inertia = [1.0e4, 3.0e4, 3.0e4]
[aero]
reference_area = 3.14
reference_length = 4.0
[[legs]]
name = "leg"
count = 4
x = 0.5
radius = 1.0
length = 3.0
mass = 100.0
stowed_angle_deg = {angle}
deployed_angle_deg = 120.0
deploy_time = 1.0
stiffness = {k}
damping = {c}
stroke = 0.5
friction = {mu}
"""

SCENARIO = """
name = "lander-drop"
vehicle = "lander.toml"
[planet]
shape = "sphere"
rotating = false
gravity = "point"
[atmosphere]
model = "vacuum"
[aero]
table = "none"
[initial]
latitude_deg = 0.0
longitude_deg = 0.0
altitude = {alt}
velocity_N = [{vh}, {ve}, {vz}]
euler_deg = [0.0, 90.0, 0.0]
[mission]
ground_slope_deg = {slope}
target_altitude = 0.0
[integrator]
dt = 0.002
controller_dt = 0.002
output_dt = 0.002
[end]
time = {end}
ground_detection = false
"""

FOOT_X = 0.5 + 3.0 * math.cos(math.radians(120.0))  # -1.0 m: the feet below the origin


def _fly(tmp_path, vz=2.0, vh=0.0, slope=0.0, end=4.0, k=K, c=C, mu=MU, gap=0.05, angle=120.0):
    (tmp_path / "lander.toml").write_text(VEHICLE.format(k=k, c=c, mu=mu, angle=angle))
    path = tmp_path / "drop.toml"
    path.write_text(SCENARIO.format(alt=gap - FOOT_X, vz=vz, vh=vh, ve=0.0, slope=slope, end=end))
    p = prepare(path)
    return p, p.run()


def _g(p, r):
    """Gravity (m/s^2) at the CoM: point gravity of the spherical planet."""
    return EARTH.gm / float(np.linalg.norm(r["r_I"][-1])) ** 2


def test_a_vertical_drop_matches_the_damped_oscillator(tmp_path):
    """Four identical legs under a body that only translates: M s'' = M g - 4 (k s + c s'),
    s(0) = 0, s'(0) = the touchdown speed. Peak stroke and peak leg force against the closed
    form (< 1 %; both sampled at 2 ms, RK4 at 2 ms: 1e-4 expected)."""
    p, r = _fly(tmp_path, end=2.5, gap=0.01)
    M = r["mass"][0]
    t0 = r.summary["touchdown"]["time"]
    v0 = r.summary["touchdown"]["vertical_speed"]
    g = _g(p, r)
    w = math.sqrt(4 * K / M)
    z = 4 * C / (2 * M * w)
    wd = w * math.sqrt(1 - z * z)
    A = -g / w**2
    B = (v0 + z * w * A) / wd
    tt = np.linspace(0.0, math.pi / wd, 200001)  # the compression half-wave
    env = np.exp(-z * w * tt)
    s = g / w**2 + env * (A * np.cos(wd * tt) + B * np.sin(wd * tt))
    sd = env * ((-z * w * A + wd * B) * np.cos(wd * tt) + (-z * w * B - wd * A) * np.sin(wd * tt))
    force = np.maximum(K * s + C * sd, 0.0)
    on = r["t"] >= t0
    stroke = r["leg_stroke"][on]
    normal = r["leg_force"][on][:, :, 0]
    assert stroke.max() == pytest.approx(s.max(), rel=0.01)
    assert normal.max() == pytest.approx(force.max(), rel=0.01)
    np.testing.assert_allclose(stroke.max(axis=0), stroke.max(), rtol=1e-9)  # symmetric
    # first contact: the free fall from 1 cm at 2 m/s, t = (sqrt(v^2 + 2 g gap) - v) / g; RK4
    # integrates a free fall exactly, the event is located to 1e-9 s
    assert t0 == pytest.approx((math.sqrt(4.0 + 2.0 * g * 0.01) - 2.0) / g, abs=1e-8)


def test_static_equilibrium_and_energy(tmp_path, monkeypatch):
    """Settled on level ground the four normal forces carry the weight (1e-6) equally (1e-9).
    From the first sample in contact to the end, the mechanical energy lost (translation,
    gravity and the struts' springs) equals the dampers' work sum c s_dot^2 (1e-3: s_dot by
    second-order differences and trapezoids at 2 ms)."""
    monkeypatch.setattr(simulation, "SETTLE_TIME", 1.0e9)  # fly on past the settling
    p, r = _fly(tmp_path, end=12.0)
    M = r["mass"][0]
    normal = r["leg_force"][-1][:, 0]
    assert normal.sum() == pytest.approx(M * _g(p, r), rel=1e-6)
    np.testing.assert_allclose(normal, normal.mean(), rtol=1e-9)
    on = r["t"] > r.summary["touchdown"]["time"]
    t, s = r["t"][on], r["leg_stroke"][on]
    assert np.all(s > 0.0)  # the feet stay on the ground
    sd = np.gradient(s, t, axis=0, edge_order=2)
    dissipated = np.trapezoid((C * sd**2).sum(axis=1), t)
    v, radius = r["v_I"][on], np.linalg.norm(r["r_I"][on], axis=1)
    energy = (0.5 * M * np.sum(v * v, axis=1) - EARTH.gm * M / radius
              + 0.5 * K * np.sum(s * s, axis=1))  # fmt: skip
    assert energy[0] - energy[-1] == pytest.approx(dissipated, rel=1e-3)


def test_the_run_ends_settled_on_its_legs(tmp_path):
    p, r = _fly(tmp_path, vz=1.0, end=20.0)
    assert r.status == "landed", r.message
    td = r.summary["touchdown"]
    assert len(td["max_leg_force"]) == 4 and min(td["max_leg_force"]) > 0.0
    assert td["time"] < td["settled_time"] < r["t"][-1] <= td["settled_time"] + 1.0 + 1e-6


@pytest.mark.parametrize("slope, slides", [(10.0, False), (25.0, True)])
def test_friction_holds_below_the_friction_angle_and_slides_above(tmp_path, monkeypatch,
                                                                  slope, slides):  # fmt: skip
    """On a pad tilted by theta (mu = 0.3, friction angle 16.7 deg) the lander, set down
    gently, stays when tan theta < mu: once on all four feet no foot slides (the friction force
    stays below mu N; it rocks on its springs) and its mean position over the last 3 s moves by
    less than its rocking; it slides otherwise (g (sin - mu cos) = 1.5 m/s^2: metres)."""
    monkeypatch.setattr(simulation, "SETTLE_TIME", 1.0e9)
    gap = 0.02 + 3.6 * math.tan(math.radians(slope))  # the uphill feet clear the pad
    p, r = _fly(tmp_path, slope=slope, end=8.0, gap=gap, vz=0.0, mu=0.3)
    assert r.status not in ("tipped_over", "error", "diverged"), r.message
    t = r["t"]
    late = t > 5.0
    travel = np.linalg.norm(r["r_I"][late][-1] - r["r_I"][late][0])
    sliding = r["leg_sliding"][late]
    if slides:
        assert travel > 1.0 and sliding.all()
    else:
        assert travel < 0.1 and not sliding.any()


TALL = """
name = "tall"
[[stages]]
name = "hull"
x_bottom = 0.0
length = 10.0
radius = 1.0
dry_mass = 10000.0
com = [5.0, 0.0, 0.0]
inertia = [5.0e3, 8.0e4, 8.0e4]
[aero]
reference_area = 3.14
reference_length = 10.0
[[legs]]
name = "leg"
count = 4
x = 0.5
radius = 1.0
length = 2.0
mass = 50.0
stowed_angle_deg = 150.0
deployed_angle_deg = 150.0
deploy_time = 1.0
stiffness = 5.0e6
damping = 2.0e4
stroke = 0.5
friction = 1.0
"""


@pytest.mark.parametrize("fraction, tips", [(0.6, False), (1.6, True)])
def test_tip_over_above_the_energy_threshold(tmp_path, fraction, tips):
    """Moving sideways at v towards the edge between two feet (distance d from the axis, CoM
    height h above the feet), the stage pivots about that edge once the leading feet stick:
    angular momentum about the edge M (h v - d v_z) = I_e w, I_e = I_G + M (h^2 + d^2); it tips
    over if the rotation's energy I_e w^2 / 2 lifts the CoM over the edge,
    M g (sqrt(h^2 + d^2) - h). Threshold v_c from that (rigid legs, no rebound); stiff struts
    with a little damping stay up at 0.6 v_c and tip over at 1.6 v_c."""
    (tmp_path / "lander.toml").write_text(TALL)
    probe = tmp_path / "probe.toml"
    vz = 0.3
    probe.write_text(SCENARIO.format(alt=5.0, vz=vz, vh=0.0, ve=0.0, slope=0.0, end=0.1))
    p = prepare(probe)
    from r2m2_pin.legs import deployed_feet_A

    feet = deployed_feet_A(p.layout)
    c = p.plant.vm.centroidal(p.plant.q_local)
    M, h = c.mass, float(c.com_A[0] - feet[:, 0].min())
    d = float(np.hypot(*feet[0, 1:])) * math.cos(math.pi / 4)
    g = EARTH.gm / EARTH.radius_equatorial**2
    I_e = float(c.inertia_G_A[1, 1]) + M * (h * h + d * d)
    lift = math.hypot(h, d) - h
    v_c = (math.sqrt(2.0 * g * lift * I_e / M) + d * vz) / h
    v = fraction * v_c
    foot_x = float(feet[:, 0].min())
    path = tmp_path / "tip.toml"
    v_ne = v / math.sqrt(2.0)  # towards the edge between the east and north feet
    path.write_text(SCENARIO.format(alt=0.02 - foot_x, vz=vz, vh=v_ne, ve=v_ne, slope=0.0, end=8.0))
    r = prepare(path).run()
    assert (r.status == "tipped_over") == tips, r.message


def _drop_at_step(tmp_path, dt: float, vz: float):
    """The lander dropped at ``vz`` from 5 cm, flown at step ``dt`` (outputs every step)."""
    (tmp_path / "lander.toml").write_text(VEHICLE.format(k=K, c=C, mu=MU, angle=120.0))
    text = SCENARIO.format(alt=0.05 - FOOT_X, vz=vz, vh=0.0, ve=0.0, slope=0.0, end=8.0)
    text = text.replace("dt = 0.002\ncontroller_dt = 0.002\noutput_dt = 0.002",
                        f"dt = {dt}\ncontroller_dt = {dt}\noutput_dt = {dt}")  # fmt: skip
    path = tmp_path / f"drop_{dt}.toml"
    path.write_text(text)
    p = prepare(path)
    return p, p.run()


def _strut_energy(s):
    """Spring energy (J) of struts at strokes ``s`` (m): k s^2 / 2 up to the stroke, then the
    bottomed spring BOTTOMING k beyond it (stroke 0.5 m)."""
    from r2m2_pin.contact import BOTTOMING

    stroke = 0.5
    s = np.maximum(s, 0.0)
    over = np.maximum(s - stroke, 0.0)
    inside = np.minimum(s, stroke)
    return 0.5 * K * inside**2 + K * stroke * over + 0.5 * BOTTOMING * K * over**2


def test_a_hard_drop_bottoms_the_struts_stably(tmp_path):
    """A 5 m/s vertical drop (255 kJ against the struts' 100 kJ over their stroke) bottoms the
    struts. At the flight's 40 ms step the substeps follow the bottomed strut (100 times
    stiffer): the mechanical energy (translation, gravity, the struts' springs) never grows
    from one step to the next, and the peak leg force equals a run at a quarter of the step
    within 2 % (measured: 1e-5)."""
    p, r = _drop_at_step(tmp_path, 0.04, 5.0)
    _, fine = _drop_at_step(tmp_path, 0.01, 5.0)
    on = r["t"] >= r.summary["touchdown"]["time"]
    s = r["leg_stroke"][on]
    assert s.max() > 0.5  # bottomed
    M = r["mass"][0]
    v, radius = r["v_I"][on], np.linalg.norm(r["r_I"][on], axis=1)
    energy = (0.5 * M * np.sum(v * v, axis=1) - EARTH.gm * M / radius
              + _strut_energy(s).sum(axis=1))  # fmt: skip
    rises = np.diff(energy)
    assert rises.max() <= 1e-6 * (energy.max() - energy.min()), rises.max()
    peak, peak_fine = (
        r.summary["touchdown"]["max_leg_force"],
        fine.summary["touchdown"]["max_leg_force"],
    )
    np.testing.assert_allclose(peak, peak_fine, rtol=0.02)
    within, bottomed = contact_substeps(p.plant, 0.04)
    assert bottomed > within  # the rule counts the bottomed strut


def test_a_fall_the_legs_cannot_take_ends_crashed_at_the_first_contact(tmp_path):
    """At 80 m/s (65 MJ against the struts' 3 MJ within 1.5 strokes) the first foot contact
    ends the run "crashed" there, with the touchdown record, instead of integrating the
    contact of a vehicle the struts cannot stop."""
    p, r = _fly(tmp_path, vz=80.0, end=2.0)
    assert r.status == "crashed", r.message
    assert "beyond what the struts absorb" in r.message
    td = r.summary["touchdown"]
    assert r.summary["t_final"] == pytest.approx(td["time"])
    assert td["vertical_speed"] == pytest.approx(80.0, rel=0.01)
    assert np.all(np.isfinite(r["v_I"])) and np.abs(r["v_I"]).max() < 100.0
