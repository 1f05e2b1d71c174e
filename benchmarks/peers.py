"""Like-for-like speed against the tools users would otherwise pick: RocketPy and JSBSim.

All three fly the same uncontrolled vertical ascent of a 138 t launcher to 112 s: 43 000 kg fixed
upper part, 2 750 kg first-stage dry mass, 25 913 kg fuel and 66 337 kg oxidizer, five engines
of 561.15 kN at a constant Isp of 282 s (no back-pressure correction), C_D = 0.4 along the axis
on pi 1.85^2 m^2, no lift and no moments; vertical from Kourou (5.24 deg N, 52.78 deg W, 0 m),
US 1976 atmosphere, J2 gravity, rotating Earth. r2m2-pin flies the shipped benchmark vehicle
(the same masses, engines and loads) with its aerodynamic table and fins off and the exact
drag force, with its variable-step integrator (scipy's DOP853 at rtol 1e-6, the depletion
located as an event), as RocketPy (1.13.0) takes its default variable-step LSODA; JSBSim
(1.3.3) steps at 120 Hz. r2m2-pin's fixed-step RKMK4 at 40 ms (what its controlled flights
use) is timed in the same rounds, for information.

Timing covers the integration alone (model building and set-up excluded), interleaved in one
process (RocketPy, r2m2-pin, JSBSim, r2m2-pin, ... for ``--rounds`` rounds). Each tool reports
the altitude gained at 112 s by a structure-fixed point: r2m2-pin its base (the assembly
frame's origin); the peers the point they integrate, whose offset to the structure is constant
because their propellant is placed at the dry CoM (r2m2-pin's CoM moves a few metres along
the axis as its tanks drain, well inside the 50 m agreement asked for). r2m2-pin's engines and
fins are counted in the 2 750 kg of first-stage dry mass (the stage's own mass is reduced by
theirs), so all three lift off at 138 t.

Run: pip install -e ".[peers]"; python benchmarks/peers.py [--rounds 5]
"""

from __future__ import annotations

import argparse
import math
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np

T_END = 112.0
LAT, LON = 5.24, -52.78
DRY = 43000.0 + 2750.0  # kg: upper part + first-stage dry structure
FUEL, OXIDIZER = 25913.0, 66337.0  # kg
ENGINES, THRUST, ISP = 5, 561150.0, 282.0  # -, N, s
G0 = 9.80665
CD, RADIUS = 0.4, 1.85
AREA = math.pi * RADIUS**2
MDOT = ENGINES * THRUST / (ISP * G0)  # kg/s, all engines
BURN = (FUEL + OXIDIZER) / MDOT  # s

LB, FT, SLUG_FT2 = 0.45359237, 0.3048, 1.3558179483  # kg, m, kg m^2


# ----------------------------------------------------------------------------- r2m2-pin
def r2m2_case(method: str = "adaptive"):
    """(prepared run, function of a result giving the altitude gained at T_END); ``method``
    "adaptive" (DOP853, rtol 1e-6) or "rk4" (RKMK4, 40 ms)."""
    from r2m2_pin.api import resolve_spec
    from r2m2_pin.run import prepare
    from r2m2_pin.vehicle.spec import load_spec_raw

    raw = load_spec_raw(resolve_spec("benchmark"))
    for tank in raw["tanks"]:
        tank["residual_mass"] = 0.0  # every kilogram burns, as in the peers
    # the benchmark's engines (5 x 470 kg) and fins (4 x 30 kg) are part of the 2 750 kg
    # first-stage dry mass here: 138 t at lift-off, as in the peers
    parts = sum(e.get("mass", 0.0) * 5 for e in raw["engines"]) + sum(
        f.get("mass", 0.0) * f.get("count", 1) for f in raw["fins"]
    )
    raw["stages"][0]["dry_mass"] = 2750.0 - parts
    overrides = {
        "controller.type": "open_loop",
        "controller.throttle": 1.0,
        "aero.table": "none",
        "aero.fins": False,
        "aero.drag_coefficient": CD,
        "aero.drag_area": AREA,
        "planet.gravity": "j2",
        "propulsion.dynamics": "none",
        "events": [],
        "abort": {},  # no abort limits: an uncontrolled flight to 112 s
        "integrator.output_dt": 1.0,
        "end.time": T_END,
        "initial.on_pad": False,  # thrust exceeds weight 2.1 times: it climbs from t = 0
    }
    if method == "adaptive":
        overrides.update({"integrator.method": "adaptive", "integrator.rtol": 1e-6})

    def build():
        return prepare("benchmark-ascent", overrides, vehicle_raw=raw,
                       vehicle_dir=resolve_spec("benchmark").parent)  # fmt: skip

    def gained(result):
        from r2m2_pin.environment.frames import pci_to_geodetic

        planet = build().plant.options.planet
        a, e2 = planet.radius_equatorial, planet.e2
        t, r = result["t"], result["r_base_I"]
        alt = [pci_to_geodetic(a, e2, planet.rate, planet.rotation_angle0, tk, *rk)[2]
               for tk, rk in ((t[0], r[0]), (t[-1], r[-1]))]  # fmt: skip
        return alt[1] - alt[0]

    return build, gained


def run_r2m2(build, gained) -> tuple[float, float]:
    prepared = build()
    from r2m2_pin.simulation import warm_up

    warm_up(prepared.plant, prepared.initial)  # compiled code loaded before the clock starts
    t0 = time.perf_counter()
    result = prepared.run()
    wall = time.perf_counter() - t0 - result.summary["startup_time"]
    assert result.status == "ok", result.message
    return wall, gained(result)


# ----------------------------------------------------------------------------- RocketPy
def _effective_gravity(heights: np.ndarray) -> np.ndarray:
    """Magnitude of J2 gravitation plus centrifugal acceleration at the launch site's
    latitude and longitude against height (m): RocketPy's gravity is g(h), and its equations of
    motion add the Coriolis term only (they live in the Earth-fixed launch frame)."""
    from r2m2_pin.environment.frames import geodetic_to_pcpf
    from r2m2_pin.environment.gravity import gravity
    from r2m2_pin.environment.planet import EARTH

    planet = EARTH.with_options(gravity_terms="j2")
    w = np.array([0.0, 0.0, planet.rate])
    out = []
    for h in heights:
        r = geodetic_to_pcpf(planet, math.radians(LAT), math.radians(LON), float(h))
        g = gravity(planet, r) - np.cross(w, np.cross(w, r))
        out.append(float(np.linalg.norm(g)))
    return np.array(out)


def rocketpy_case():
    from rocketpy import Environment, Flight, GenericMotor, Rocket

    heights = np.linspace(0.0, 150e3, 301)
    env = Environment(latitude=LAT, longitude=LON, elevation=0.0,
                      gravity=np.column_stack([heights, _effective_gravity(heights)]),
                      max_expected_height=150e3)  # fmt: skip
    env.set_atmospheric_model(type="standard_atmosphere")
    motor = GenericMotor(
        thrust_source=ENGINES * THRUST, burn_time=BURN, chamber_radius=1.8, chamber_height=9.0,
        chamber_position=0.0, propellant_initial_mass=FUEL + OXIDIZER, nozzle_radius=0.0,
        dry_mass=0.0, nozzle_position=0.0,
    )  # fmt: skip
    rocket = Rocket(radius=RADIUS, mass=DRY, inertia=(3.0e6, 3.0e6, 5.0e4),
                    power_off_drag=CD, power_on_drag=CD, center_of_mass_without_motor=0.0,
                    coordinate_system_orientation="tail_to_nose")  # fmt: skip
    rocket.add_motor(motor, position=0.0)  # the propellant at the dry CoM: the CoM stays put

    def fly():
        t0 = time.perf_counter()
        flight = Flight(rocket=rocket, environment=env, rail_length=1.0, inclination=90.0,
                        heading=0.0, max_time=T_END, terminate_on_apogee=False)  # fmt: skip
        wall = time.perf_counter() - t0
        return wall, float(flight.z(T_END) - flight.z(0.0))

    return fly


# ----------------------------------------------------------------------------- JSBSim
AIRCRAFT = """<?xml version="1.0"?>
<fdm_config name="peer" version="2.0" release="ALPHA">
  <fileheader><author>r2m2-pin benchmarks</author><description>138 t vertical ascent
  </description></fileheader>
  <metrics>
    <wingarea unit="M2"> {area} </wingarea>
    <wingspan unit="M"> {diameter} </wingspan>
    <chord unit="M"> {diameter} </chord>
    <location name="AERORP" unit="M"><x>0</x><y>0</y><z>0</z></location>
    <location name="EYEPOINT" unit="M"><x>0</x><y>0</y><z>0</z></location>
    <location name="VRP" unit="M"><x>0</x><y>0</y><z>0</z></location>
  </metrics>
  <mass_balance>
    <ixx unit="KG*M2"> 5.0e4 </ixx><iyy unit="KG*M2"> 3.0e6 </iyy><izz unit="KG*M2"> 3.0e6 </izz>
    <emptywt unit="KG"> {dry} </emptywt>
    <location name="CG" unit="M"><x>0</x><y>0</y><z>0</z></location>
  </mass_balance>
  <ground_reactions/>
  <propulsion>
{engines}
    <tank type="FUEL"><location unit="M"><x>0</x><y>0</y><z>0</z></location>
      <capacity unit="KG"> {fuel} </capacity><contents unit="KG"> {fuel} </contents></tank>
    <tank type="OXIDIZER"><location unit="M"><x>0</x><y>0</y><z>0</z></location>
      <capacity unit="KG"> {oxidizer} </capacity><contents unit="KG"> {oxidizer} </contents></tank>
  </propulsion>
  <aerodynamics>
    <axis name="AXIAL">
      <function name="aero/force/axial">
        <description>C_D = 0.4 along the axis</description>
        <product><property>aero/qbar-psf</property><property>metrics/Sw-sqft</property>
        <value> {cd} </value></product>
      </function>
    </axis>
  </aerodynamics>
</fdm_config>
"""

ENGINE = """<?xml version="1.0"?>
<rocket_engine name="peer_engine">
  <isp> {isp} </isp>
  <maxthrottle> 1.0 </maxthrottle>
  <minthrottle> 1.0 </minthrottle>
  <slfuelflowmax unit="LBS/SEC"> {fuel_flow} </slfuelflowmax>
  <sloxiflowmax unit="LBS/SEC"> {ox_flow} </sloxiflowmax>
</rocket_engine>
"""

NOZZLE = """<?xml version="1.0"?>
<nozzle name="peer_nozzle"><area unit="FT2"> 0.0 </area></nozzle>
"""


def jsbsim_case(root: Path):
    import jsbsim

    (root / "aircraft" / "peer").mkdir(parents=True)
    (root / "engine").mkdir()
    flow = MDOT / ENGINES / LB  # lbs/s per engine
    fuel_flow, ox_flow = (
        flow / (1.0 + OXIDIZER / FUEL),
        flow * (OXIDIZER / FUEL) / (1.0 + OXIDIZER / FUEL),
    )
    (root / "engine" / "peer_engine.xml").write_text(
        ENGINE.format(isp=ISP, fuel_flow=fuel_flow, ox_flow=ox_flow)
    )
    (root / "engine" / "peer_nozzle.xml").write_text(NOZZLE)
    engines = "\n".join(
        '    <engine file="peer_engine"><feed>0</feed><feed>1</feed>'  # the tanks below
        '<thruster file="peer_nozzle"><location unit="M"><x>0</x><y>0</y><z>0</z></location>'
        '<orient unit="DEG"><roll>0</roll><pitch>0</pitch><yaw>0</yaw></orient>'
        "</thruster></engine>"
        for _ in range(ENGINES)
    )
    (root / "aircraft" / "peer" / "peer.xml").write_text(
        AIRCRAFT.format(
            area=AREA,
            diameter=2 * RADIUS,
            dry=DRY,
            fuel=FUEL,
            oxidizer=OXIDIZER,
            cd=CD,
            engines=engines,
        )  # fmt: skip
    )

    def fly():
        fdm = jsbsim.FGFDMExec(str(root), None)
        fdm.set_debug_level(0)
        fdm.load_model("peer")
        fdm.set_dt(1.0 / 120.0)
        for key, value in {
            "ic/lat-geod-deg": LAT, "ic/long-gc-deg": LON, "ic/h-sl-ft": 0.0,
            "ic/theta-deg": 90.0, "ic/psi-true-deg": 0.0, "ic/phi-deg": 0.0,
            "ic/u-fps": 0.0, "ic/v-fps": 0.0, "ic/w-fps": 0.0,
        }.items():  # fmt: skip
            fdm[key] = value
        fdm.run_ic()
        for k in range(ENGINES):
            fdm[f"fcs/throttle-cmd-norm[{k}]"] = 1.0
        fdm["propulsion/set-running"] = -1
        h0 = fdm["position/geod-alt-ft"] * FT
        t0 = time.perf_counter()
        while fdm.get_sim_time() < T_END - 1e-9:
            fdm.run()
        wall = time.perf_counter() - t0
        return wall, fdm["position/geod-alt-ft"] * FT - h0, fdm.get_sim_time()

    return fly


# ----------------------------------------------------------------------------- the run
def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=5)
    args = parser.parse_args(argv)
    build, gained = r2m2_case()
    fixed_step = r2m2_case("rk4")
    fly_rocketpy = rocketpy_case()
    with tempfile.TemporaryDirectory() as tmp:
        fly_jsbsim = jsbsim_case(Path(tmp))
        times = {"RocketPy": [], "r2m2-pin": [], "JSBSim": [], "r2m2 RKMK4": []}
        heights = {}
        for _ in range(args.rounds):
            for name in ("RocketPy", "r2m2-pin", "JSBSim", "r2m2-pin", "r2m2 RKMK4"):
                if name == "RocketPy":
                    wall, h = fly_rocketpy()
                elif name == "JSBSim":
                    wall, h, _ = fly_jsbsim()
                elif name == "r2m2 RKMK4":
                    wall, h = run_r2m2(*fixed_step)
                else:
                    wall, h = run_r2m2(build, gained)
                times[name].append(wall)
                heights[name] = h
    print(f"uncontrolled vertical ascent to {T_END:g} s, {args.rounds} interleaved rounds")
    rtf = {}
    for name, walls in times.items():
        wall = statistics.median(walls)
        rtf[name] = T_END / wall
        print(f"  {name:<10} median wall {wall:7.3f} s  real-time factor {rtf[name]:8.1f}  "
              f"altitude gained {heights[name] / 1000:9.3f} km")  # fmt: skip
    faster = max(rtf["RocketPy"], rtf["JSBSim"])
    print(f"  r2m2-pin / faster peer: {rtf['r2m2-pin'] / faster:.2f} x; altitude differences: "
          f"RocketPy {heights['r2m2-pin'] - heights['RocketPy']:+.1f} m, JSBSim "
          f"{heights['r2m2-pin'] - heights['JSBSim']:+.1f} m, between the peers "
          f"{heights['RocketPy'] - heights['JSBSim']:+.1f} m")  # fmt: skip
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
