"""The trajectory Dataset: dims ``(sample, time)``, CF-style units, shared by simulated and measured runs.

Variables (all float64, SI, MMG sign convention: x north / along the approach course, y to
starboard, psi and r positive clockwise seen from above, delta > 0 turns the ship to starboard):

=========  =======  ===================================================
u          m s-1    surge velocity
v          m s-1    sway velocity at midship (v_m)
r          rad s-1  yaw rate
x, y       m        earth-fixed position of midship
psi        rad      heading (unwrapped: it keeps growing through a turn)
delta      rad      actual rudder angle
n_P        s-1      propeller revolutions
=========  =======  ===================================================

In a current (:class:`mmg.environment.Environment`) u and v are relative to the water and x, y earth-fixed; the
run then has ``current_x``, ``current_y`` [m/s] per sample (and ``wind_speed``, ``wind_direction`` in a wind).
Per sample: ``diverged`` (bool), ``diverged_time`` (s, NaN where the run did not diverge) and
``diverged_reason`` (``""``, ``"non-finite"``, ``"speed-collapse"``, ``"yaw-runaway"``,
``"no-self-propulsion"``); a simulated run also has ``end_time`` (s, the end of the sample's own run).
Attributes: ``ship``, ``Lpp`` [m], ``U0`` [m/s] (approach speed), ``manoeuvre`` (``turning``,
``zigzag``, ``spiral``, ``pullout``, ``straight``), manoeuvre parameters (``rudder_angle_deg``,
``heading_angle_deg``, ``first_rudder``), ``execute_time`` [s] (when the rudder starts to move),
``source`` (``simulation`` or the measured file).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:  # imported where a Dataset is built: `mmguq --help` needs no xarray (a third of a second)
    import xarray as xr

VARIABLES = {
    "u": ("m s-1", "surge velocity"),
    "v": ("m s-1", "sway velocity at midship"),
    "r": ("rad s-1", "yaw rate"),
    "x": ("m", "earth-fixed x position of midship (approach course direction)"),
    "y": ("m", "earth-fixed y position of midship (to starboard of the approach course)"),
    "psi": ("rad", "heading angle (unwrapped)"),
    "delta": ("rad", "rudder angle (positive turns to starboard)"),
    "n_P": ("s-1", "propeller revolutions"),
}

def make_trajectory(
    time: np.ndarray,
    data: dict[str, np.ndarray],
    attrs: dict | None = None,
    diverged: np.ndarray | None = None,
    diverged_time: np.ndarray | None = None,
    diverged_reason: np.ndarray | None = None,
    per_sample: dict | None = None,
) -> xr.Dataset:
    """Build a trajectory Dataset from arrays of shape ``(sample, time)`` (or ``(time,)`` for one run);
    ``per_sample``: more variables over ``sample`` (name -> (values, attrs)), after the divergence flags."""
    time = np.asarray(time, dtype=float)
    arrays = {}
    for name, (units, long_name) in VARIABLES.items():
        if name not in data:
            raise KeyError(f"trajectory needs variable {name!r} (units {units})")
        values = np.asarray(data[name], dtype=float)
        if values.ndim == 1:
            values = values[None, :]
        if values.shape[-1] != time.size:
            raise ValueError(f"trajectory variable {name!r} has {values.shape[-1]} time points, time has {time.size}")
        arrays[name] = (("sample", "time"), values, {"units": units, "long_name": long_name})
    n = arrays["u"][1].shape[0]
    if diverged is None:
        diverged = np.zeros(n, dtype=bool)
    if diverged_time is None:
        diverged_time = np.full(n, np.nan)
    if diverged_reason is None:
        diverged_reason = np.full(n, "", dtype=object)
    import xarray as xr

    arrays["diverged"] = ("sample", np.asarray(diverged, dtype=bool), {"long_name": "sample diverged (non-finite state, speed collapse or yaw runaway)"})
    arrays["diverged_time"] = ("sample", np.asarray(diverged_time, dtype=float), {"units": "s", "long_name": "time at which the sample was flagged"})
    arrays["diverged_reason"] = ("sample", np.asarray(diverged_reason, dtype=str), {"long_name": "why the sample was flagged"})
    for name, (values, meta) in (per_sample or {}).items():
        arrays[name] = ("sample", values, meta)
    return xr.Dataset(  # one constructor: each Dataset.__setitem__ would merge and align again (about 1 ms each)
        arrays,
        coords={
            "sample": ("sample", np.arange(n), {"long_name": "realization (coefficient sample)", "standard_name": "realization"}),
            "time": ("time", time, {"units": "s", "long_name": "time since the start of the run", "standard_name": "time"}),
        },
        attrs={"Conventions": "CF-1.8", **(attrs or {})},
    )


def earth_velocities(traj: xr.Dataset) -> tuple[xr.DataArray, xr.DataArray]:
    """dx/dt, dy/dt [m/s] from u, v, psi (Y&Y 2015 eq. 1 kinematics), plus the current where the run had one
    (``current_x``, ``current_y``: u, v are then relative to the water)."""
    dx, dy = earth_velocity_components(traj["u"], traj["v"], traj["psi"])
    if "current_x" in traj:
        dx, dy = dx + traj["current_x"], dy + traj["current_y"]
    return dx, dy


def earth_velocity_components(u, v, psi):
    """dx/dt, dy/dt [m/s] from u, v [m/s] and psi [rad] (Y&Y 2015 eq. 1 kinematics): arrays or DataArrays."""
    c, s = np.cos(psi), np.sin(psi)
    return u * c - v * s, u * s + v * c
