"""Simulation results: named time series in SI units, a summary, and their on-disk forms.

``summary.json`` plus ``timeseries.npz`` (NumPy), with CSV and MATLAB ``.mat`` export. Every
channel is time-major: shape (n_samples,) or (n_samples, k). :data:`CHANNELS` documents unit and
frame of each; tests check that every recorded channel is documented.
"""

from __future__ import annotations

import csv
import json
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from .errors import MISSING, OutputError, SpecError
from .fileio import read_json, read_npz, read_text, write_atomic, write_text_atomic

if TYPE_CHECKING:  # pragma: no cover
    import pandas

    from .run import Prepared

#: name -> (unit, frame / meaning)
CHANNELS: dict[str, tuple[str, str]] = {
    "t": ("s", "time since the start of the run"),
    "latitude": ("rad", "geodetic latitude of the CoM"),
    "longitude": ("rad", "longitude of the CoM"),
    "altitude": ("m", "geodetic altitude of the CoM above the planet's shape"),
    "r_I": ("m", "CoM position, PCI"),
    "v_I": ("m/s", "CoM inertial velocity, PCI"),
    "v_rel_N": ("m/s", "CoM velocity relative to the rotating planet, local north-east-down"),
    "r_base_I": ("m", "assembly-frame origin position, PCI"),
    "quat_IB": ("-", "attitude quaternion body -> PCI, (x, y, z, w)"),
    "euler_NB": ("rad", "yaw, pitch, roll (3-2-1) of the body relative to north-east-down"),
    "omega_B": ("rad/s", "body angular velocity relative to PCI, body axes"),
    "mass": ("kg", "total mass"),
    "com_B": ("m", "CoM in the assembly (body) frame"),
    "inertia_C_B": ("kg m^2", "inertia about the CoM, body axes (n, 3, 3)"),
    "density": ("kg/m^3", "air density at the CoM"),
    "pressure": ("Pa", "static pressure at the CoM"),
    "mach": ("-", "Mach number of the CoM relative to the air"),
    "q_dyn": ("Pa", "dynamic pressure"),
    "alpha": ("rad", "angle of attack atan2(w, u), body axes (paper eq. 2a)"),
    "beta": ("rad", "sideslip asin(v / V) (paper eq. 2b)"),
    "alpha_tot": ("rad", "total angle of attack (paper eq. 2c)"),
    "thrust": ("N", "applied thrust per engine"),
    "throttle": ("-", "commanded throttle per engine"),
    "tvc": ("rad", "gimbal angles per engine (pitch, yaw); 0 for fixed engines"),
    "tvc_cmd": ("rad", "commanded gimbal angles per engine (pitch, yaw)"),
    "fins": ("rad", "fin deflections"),
    "fins_cmd": ("rad", "commanded fin deflections"),
    "rcs": ("-", "RCS thrust applied per thruster, fraction of full (valve state; 0 if stuck)"),
    "rcs_cmd": ("-", "RCS thruster command (1 on) per thruster"),
    "rcs_thrust": ("N", "RCS thrust applied per thruster"),
    "hinge_torque": ("N m", "torque each actuated joint needs (gimbals pitch, yaw; then fins)"),
    "propellant": ("kg", "propellant mass per tank"),
    "F_aero_B": ("N", "body aerodynamic force, body axes (paper eq. 6a)"),
    "v_air_B": ("m/s", "air-relative CoM velocity, body axes (u, v, w)"),
    "aero_clamped": ("-", "1 where the aerodynamic table lookup was clamped at a table edge"),
    "M_aero_B": ("N m", "body aerodynamic moment about the CoM, body axes (eq. 6b, damping)"),
    "fin_force": ("N", "fin normal force along each fin's z-axis (paper eq. 15)"),
    "fin_hinge_moment": ("N m", "aerodynamic moment of each fin's normal force about its hinge"),
    "fin_alpha": ("rad", "local angle of attack of each fin, atan2(w_F, u_F) (paper eq. 14b)"),
    "F_thrust_B": ("N", "total thrust force, body axes"),
    "M_jet_B": ("N m", "jet-damping couple, body axes (paper eq. 10c)"),
    "M_Idot_B": ("N m", "inertia-rate couple -dI/dt w, body axes (paper eq. 10b)"),
    "h_G_I": ("kg m^2/s", "angular momentum about the CoM, PCI axes"),
    "f_sensed_B": ("m/s^2", "specific force at the CoM (acceleration less gravity), body axes"),
    "load_factor": ("-", "load factor: norm of f_sensed_B over g0"),
    "euler_cmd": ("rad", "commanded roll, pitch (elevation), yaw in the launch frame G (guidance)"),
    "euler_G": ("rad", "roll, pitch (elevation above the launch horizontal), yaw in G"),
    "attitude_error": ("rad", "attitude error rotation vector commanded vs actual, body axes"),
    "M_cmd_B": ("N m", "commanded control moment, body axes (controller)"),
}


class ChannelError(KeyError):
    """An unknown channel name; says which recorded channels are close to it."""

    def __init__(self, name: str, channels: Mapping[str, np.ndarray]):
        import difflib

        names = sorted(channels)
        near = difflib.get_close_matches(name, names, n=5, cutoff=0.5)
        hint = f"close: {', '.join(near)}" if near else f"recorded: {', '.join(names[:12])}, ..."
        self.name, self.message = name, f"no channel {name!r} in this result ({hint})"
        super().__init__(self.message)

    def __str__(self) -> str:
        return self.message


@dataclass
class Result:
    """A finished (or stopped) run: ``status`` "ok", "impact", "diverged", "aborted" or
    "error", with ``message`` saying why."""

    status: str
    message: str
    channels: dict[str, np.ndarray]
    summary: dict
    events: list[dict] = field(default_factory=list)
    vehicle_urdf: str | None = None  # the flown vehicle (saved as vehicle.urdf for animation)

    @property
    def success(self) -> bool:
        return self.status == "ok"

    def __getitem__(self, name: str) -> np.ndarray:
        """The recorded channel ``name`` (SI units, one row per output sample; see
        :func:`channel_table`); an unknown name is a :class:`ChannelError` listing close ones."""
        try:
            return self.channels[name]
        except KeyError:
            raise ChannelError(name, self.channels) from None

    def __contains__(self, name: object) -> bool:
        return name in self.channels

    @property
    def t(self) -> np.ndarray:
        """The output times (s)."""
        return self.channels["t"]

    def plot(self, folder: str | Path, prepared: Prepared | None = None) -> list[Path]:
        """Write every figure the recorded channels allow into ``folder``; the files."""
        from .plots import plot_result

        return plot_result(self, folder, prepared)

    def to_dataframe(self) -> pandas.DataFrame:
        """The channels as a pandas DataFrame indexed by time (s): one column per scalar
        channel, ``name[i]`` (``name[i,j]``) per component of a vector (matrix) channel.
        Needs pandas (``pip install r2m2-pin[pandas]``)."""
        try:
            import pandas as pd
        except ImportError:
            raise ImportError(
                "Result.to_dataframe needs pandas: pip install 'r2m2-pin[pandas]'"
            ) from None
        t = self.channels["t"]
        columns = {}
        for name, values in self.channels.items():
            if name == "t":
                continue
            v = np.asarray(values)
            if v.ndim == 1:
                columns[name] = v
            else:
                flat = v.reshape(len(t), -1)
                shape = v.shape[1:]
                for k in range(flat.shape[1]):
                    idx = ",".join(str(i) for i in np.unravel_index(k, shape))
                    columns[f"{name}[{idx}]"] = flat[:, k]
        return pd.DataFrame(columns, index=pd.Index(t, name="t"))

    # ------------------------------------------------------------------ files
    def save(self, folder: str | Path, csv_export: bool = True, mat_export: bool = True) -> Path:
        """Write timeseries.npz, vehicle.urdf, (optionally) timeseries.csv / .mat, and
        summary.json last, each atomically: a folder with a summary.json holds a whole result.
        An I/O failure raises :class:`~r2m2_pin.errors.OutputError` (no partial file is left)."""
        folder = Path(folder)
        try:
            folder.mkdir(parents=True, exist_ok=True)
            (folder / "summary.json").unlink(missing_ok=True)  # an older result is now stale
        except OSError as exc:
            raise OutputError(str(folder), exc.strerror or str(exc)) from None
        summary = dict(self.summary, status=self.status, message=self.message, events=self.events)
        write_atomic(folder / "timeseries.npz", lambda tmp: _savez(tmp, self.channels))
        if self.vehicle_urdf is not None:
            write_text_atomic(folder / "vehicle.urdf", self.vehicle_urdf)
        if csv_export:
            write_atomic(folder / "timeseries.csv", lambda tmp: export_csv(self.channels, tmp))
        if mat_export:
            from scipy.io import savemat

            def mat(tmp: Path) -> None:
                with tmp.open("wb") as handle:  # a handle: scipy would append .mat to the name
                    savemat(handle, self.channels, do_compression=True)

            write_atomic(folder / "timeseries.mat", mat)
        write_text_atomic(folder / "summary.json", json.dumps(_jsonable(summary), indent=2) + "\n")
        return folder

    def save_summary(self, folder: str | Path) -> Path:
        """Write summary.json alone (a campaign run stored with ``--outputs summary``)."""
        folder = Path(folder)
        summary = dict(self.summary, status=self.status, message=self.message, events=self.events)
        write_text_atomic(folder / "summary.json", json.dumps(_jsonable(summary), indent=2) + "\n")
        return folder

    @classmethod
    def load(cls, folder: str | Path) -> Result:
        """Read a result folder; a missing or damaged file is a SpecError naming it."""
        folder = Path(folder)
        summary = read_json(folder / "summary.json", "result summary")
        if not isinstance(summary, dict) or not {"status", "message"} <= set(summary):
            raise SpecError(
                str(folder / "summary.json"),
                "<file>",
                MISSING,
                "damaged result summary (no status and message)",
            )
        channels = read_npz(folder / "timeseries.npz")
        if "t" not in channels:
            raise SpecError(
                str(folder / "timeseries.npz"), "<file>", MISSING, "damaged: no time channel 't'"
            )
        urdf = folder / "vehicle.urdf"
        return cls(
            summary.pop("status"),
            summary.pop("message"),
            channels,
            summary,
            summary.pop("events", []),
            read_text(urdf, "URDF file") if urdf.is_file() else None,
        )


def _savez(path: Path, channels: dict) -> None:
    with path.open("wb") as handle:  # a handle: numpy would append .npz to a bare name
        np.savez_compressed(handle, **channels)


def export_csv(channels: dict[str, np.ndarray], path: Path) -> None:
    """One column per scalar: vector channels become name[0], name[1], ..."""
    columns, names = [], []
    n = len(channels["t"])
    for name, values in channels.items():
        arr = np.asarray(values).reshape(n, -1)
        if arr.shape[1] == 1:
            names.append(name)
        else:
            names += [f"{name}[{k}]" for k in range(arr.shape[1])]
        columns.append(arr)
    table = np.hstack(columns) if columns else np.zeros((n, 0))
    with path.open("w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(names)
        writer.writerows(table.tolist())


def _jsonable(value):
    if isinstance(value, dict):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return _jsonable(value.tolist())
    if isinstance(value, (np.floating, float)):
        v = float(value)
        return v if math.isfinite(v) else None
    if isinstance(value, (np.integer,)):
        return int(value)
    if isinstance(value, np.bool_):
        return bool(value)
    return value


def channel_table() -> str:
    """Markdown table of every channel (for docs/scenarios.md)."""
    rows = ["| channel | unit | meaning (frame) |", "|---|---|---|"]
    rows += [f"| `{k}` | {u} | {m} |" for k, (u, m) in CHANNELS.items()]
    return "\n".join(rows)
