"""Build a vehicle from its spec, write its URDF and inspect its live mass properties.

Run: python examples/build_vehicle.py [NAME_OR_SPEC [OUT_DIR]]   (default: a temporary folder)
"""

import sys
import tempfile

import numpy as np

import r2m2_pin as r2
from r2m2_pin.vehicle.massprops import mass_table


def main(name: str = "benchmark", out: str | None = None) -> None:
    out = out or tempfile.mkdtemp(prefix="r2m2-example-")
    path, layout = r2.build_urdf(name, out=out)  # a folder: <out>/<name>.urdf
    print(mass_table(layout))
    model = r2.VehicleModel(layout)  # one run's own Pinocchio model
    q = model.neutral()
    q[model.gimbal_q[0]] = np.deg2rad(3.0)  # pitch the first engine by 3 deg
    for fraction in (1.0, 0.5, 0.0):  # burn the tanks down to the residuals
        masses = [
            t.residual_mass + fraction * (t.initial_mass - t.residual_mass) for t in layout.tanks
        ]
        model.set_tank_masses(masses)
        c = model.centroidal(q)
        print(
            f"load {fraction:4.0%}: mass {c.mass:10.1f} kg, CoM x {c.com_A[0]:7.3f} m, "
            f"Ixx {c.inertia_G_A[0, 0]:.4g}, Iyy {c.inertia_G_A[1, 1]:.4g} kg m^2"
        )
    print(f"URDF: {path}")


if __name__ == "__main__":
    main(*sys.argv[1:])
