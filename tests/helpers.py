"""Builders of small test vehicles and runs (specs as dicts, validated like files)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from r2m2_pin.dynamics import Plant, PlantOptions
from r2m2_pin.environment import EARTH, initial_state
from r2m2_pin.vehicle.layout import build_layout
from r2m2_pin.vehicle.spec import vehicle_spec_from_dict

TINY = 1e-6  # kg: a massless shell/engine as far as the physics can tell


def cylinder_spec(
    burn: str,
    radius=0.5,
    length=4.0,
    density=1000.0,
    initial_fraction=1.0,
    residual=100.0,
    thrust=30000.0,
    isp=250.0,
    exit_radius=None,
) -> dict:
    """A propellant cylinder with a weightless case and a weightless fixed engine whose exit
    plane is the cylinder's aft face (x = 0)."""
    capacity = density * math.pi * radius**2 * length
    return {
        "name": "cylinder",
        "stages": [
            {
                "name": "case",
                "x_bottom": 0.0,
                "length": length,
                "radius": radius,
                "dry_mass": TINY,
                "com": [length / 2, 0, 0],
                "inertia": [1e-9, 1e-9, 1e-9],
            }
        ],
        "tanks": [
            {
                "name": "grain",
                "contents": "solid",
                "burn": burn,
                "density": density,
                "initial_mass": capacity * initial_fraction,
                "radius": radius,
                "length": length,
                "x_bottom": 0.0,
                "residual_mass": residual,
            }
        ],
        "engines": [
            {
                "name": "motor",
                "pivot_x": 1e-6,
                "mass": TINY,
                "inertia": [1e-9, 1e-9, 1e-9],
                "com_offset": -1e-7,
                "thrust_max": thrust,
                "isp_s": isp,
                "feeds": ["grain"],
                "exit_radius": exit_radius or radius,
                "exit_offset": -1e-6,
                "gimbal_max": 0.0,
                "visual_length": 0.1,
                "visual_radius": 0.1,
            }
        ],
    }


def layout_from(raw: dict):
    return build_layout(vehicle_spec_from_dict(raw, "test.toml"), "test.toml")


SPACE = EARTH.with_options(gm=0.0, rotating=False)  # no gravity, no rotation


def space_plant(layout, **options) -> Plant:
    return Plant(layout, PlantOptions(planet=SPACE, atmosphere="vacuum", **options))


def space_state(omega=(0.0, 0.0, 0.0), velocity=(0.0, 0.0, 0.0), euler=(0.0, 0.0, 0.0)):
    return initial_state(SPACE, 0.0, 0.0, 0.0, 5.0e5, velocity, euler, omega, "I")


def rel(a, b):
    return float(np.max(np.abs(np.asarray(a) - np.asarray(b))) / np.max(np.abs(np.asarray(b))))


def stand_in_compiler(tmp: Path, real: Path | None, fail: bool = False, delay: float = 0.0) -> Path:
    """A compiler stand-in: --version answers, a build appends a line to calls.txt, then
    fails or copies ``real`` to its -o target after ``delay`` seconds."""
    script = tmp / "fakecc"
    action = "echo 'error: stand-in failure' >&2; exit 1" if fail else f'cp "{real}" "$out"'
    script.write_text(
        "#!/bin/sh\n"
        'if [ "$1" = "--version" ]; then echo "fakecc 1.0"; exit 0; fi\n'
        f'echo build >> "{tmp / "calls.txt"}"\n'
        f"sleep {delay}\n"
        'out=""; prev=""; for a in "$@"; do [ "$prev" = "-o" ] && out="$a"; prev="$a"; done\n'
        f"{action}\n"
    )
    script.chmod(0o755)
    return script
