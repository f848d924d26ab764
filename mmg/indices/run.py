"""A trajectory prepared for its indices, and what every manoeuvre's indices share (ITTC 7.5-04-02-01, REFERENCE §5).

Definitions:

- *execute*: the moment the rudder starts to move: attribute ``execute_time`` [s]; without it,
  the first time the rudder has moved more than 0.5 deg from its angle at the first sample
  (linear interpolation between samples).
- *approach course* and *approach speed*: heading at execute; mean speed U = sqrt(u^2 + v^2)
  over the last ship length travelled before execute (the value at execute where no sample lies
  in that window). Averaging damps the noise of measured runs; a simulated run is steady there.
- positions are measured from the execute position along and across the approach course
  (:func:`approach_frame`), heading changes from the heading at execute.

The same code serves simulated runs (often saved coarsely) and measured runs (:mod:`mmg.io.runs`). A sample
that never reaches a heading change, or that diverged (``traj.diverged``), gets NaN for the indices concerned
(:func:`indices_dataset`); samples are never dropped. Each sample's indices use its own run only, up to its
``end_time`` (:func:`own_points`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:  # imported where a Dataset is built: `mmguq --help` needs no xarray (a third of a second)
    import xarray as xr

from mmg.indices.signal import Signal
from mmg.trajectory import earth_velocity_components

EXECUTE_THRESHOLD_DEG = 0.5
_REQUIRED = ("u", "v", "r", "x", "y", "psi", "delta")


def row_sum(values: np.ndarray) -> np.ndarray:
    """Sum over time, added in order: the points after a sample's window (zeros) leave it unchanged to the
    last bit, however many a batch has (numpy's pairwise ``sum`` groups by the row's length)."""
    if not values.shape[1]:
        return np.zeros(values.shape[0])
    total = values[:, 0].copy()
    for k in range(1, values.shape[1]):  # what cumsum's last column holds, without writing the others
        total += values[:, k]
    return total


def sample_values(values: xr.DataArray, own: np.ndarray | None = None) -> np.ndarray:
    """(sample, time) values; NaN outside each sample's own run (``own``: :func:`own_points`)."""
    out = np.asarray(values.transpose("sample", "time").values, dtype=float)
    return out if own is None else out * own


def own_points(traj: xr.Dataset) -> np.ndarray | None:
    """(sample, time) factor of each sample's own run: 1 up to its ``end_time``, NaN after (a simulated batch
    runs on until its last sample ends; those later points must not change a sample's indices). A product
    with it is the value itself (x * 1 is x to the bit) or NaN. None: every point is the sample's own."""
    if "end_time" not in traj:
        return None
    end = np.asarray(traj["end_time"].values, dtype=float)
    time = np.asarray(traj["time"].values, dtype=float)
    if np.all(np.isnan(end) | (end >= time[-1])):
        return None
    return np.where(np.isnan(end)[:, None] | (time[None, :] <= end[:, None]), 1.0, np.nan)


@dataclass(frozen=True)
class EarthRate:
    """dx/dt (``axis`` 0) or dy/dt (1) [m/s] of a run, computed from u, v and psi only where it is indexed (a
    :class:`Signal`'s slope: crossings and values between samples read it at a few points per sample)."""

    u: np.ndarray
    v: np.ndarray
    psi: np.ndarray
    axis: int
    current: np.ndarray | None = None
    """The current's earth-fixed component along ``axis`` [m/s], (sample, time) (a broadcast view), or None."""

    def __getitem__(self, index) -> np.ndarray:
        rate = earth_velocity_components(self.u[index], self.v[index], self.psi[index])[self.axis]
        return rate if self.current is None else rate + self.current[index]


@dataclass(frozen=True)
class PreparedRun:
    """A trajectory's arrays over (sample, time), with the interpolants the indices need."""

    time: np.ndarray
    psi: Signal
    x: Signal
    y: Signal
    delta: Signal
    speed: np.ndarray
    yaw_rate: np.ndarray
    diverged: np.ndarray
    lpp: float

    @classmethod
    def of(cls, traj: xr.Dataset) -> "PreparedRun":
        """The run of ``traj`` (a trajectory Dataset), checked: the variables, ``Lpp`` and increasing times."""
        missing = [name for name in _REQUIRED if name not in traj]
        if missing:
            raise ValueError(f"trajectory is missing variable(s) {', '.join(map(repr, missing))} (expected {', '.join(_REQUIRED)})")
        if "Lpp" not in traj.attrs or not float(traj.attrs["Lpp"]) > 0:
            raise ValueError(f"trajectory needs a positive attribute 'Lpp' [m], got {traj.attrs.get('Lpp')!r}")
        time = np.asarray(traj["time"].values, dtype=float)
        where = traj.attrs.get("source", "trajectory")
        if time.size < 2:
            raise ValueError(f"{where}: a trajectory needs at least 2 time points, got {time.size}")
        if not np.all(np.diff(time) > 0):
            i = int(np.argmax(~(np.diff(time) > 0)))
            raise ValueError(f"{where}: time must increase from point to point, but point {i + 1} (t = {time[i + 1]:g} s) "
                             f"does not increase from point {i} (t = {time[i]:g} s)")
        own = own_points(traj)
        r, u, v, psi = (sample_values(traj[name], own) for name in ("r", "u", "v", "psi"))
        diverged = np.asarray(traj["diverged"].values, dtype=bool) if "diverged" in traj else np.zeros(u.shape[0], bool)
        current = [None, None] if "current_x" not in traj else [  # mmg.trajectory.earth_velocities: u, v through water
            np.broadcast_to(np.asarray(traj[name].values, dtype=float).reshape(-1, 1), u.shape)
            for name in ("current_x", "current_y")]
        return cls(
            time=time,
            psi=Signal(time, psi, r),
            x=Signal(time, sample_values(traj["x"], own), EarthRate(u, v, psi, 0, current[0])),
            y=Signal(time, sample_values(traj["y"], own), EarthRate(u, v, psi, 1, current[1])),
            delta=Signal(time, sample_values(traj["delta"], own), no_slope(u.shape)),
            speed=np.hypot(u, v),
            yaw_rate=r,
            diverged=diverged,
            lpp=float(traj.attrs["Lpp"]),
        )

    @property
    def n_samples(self) -> int:
        return self.speed.shape[0]

    def heading_change(self, execute: np.ndarray, approach_heading: float | None = None) -> Signal:
        """psi - psi(execute) (or - approach_heading) [rad], slope r."""
        psi0 = self.psi.at(execute) if approach_heading is None else np.full(self.n_samples, approach_heading)
        return Signal(self.time, self.psi.value - psi0[:, None], self.psi.slope)

    def track_distance(self, start: np.ndarray, end: np.ndarray) -> np.ndarray:
        """Distance travelled along the track between two per-sample times [m]."""
        steps = 0.5 * (self.speed[:, 1:] + self.speed[:, :-1]) * np.diff(self.time)
        travelled = Signal(self.time, np.concatenate([np.zeros((self.n_samples, 1)), np.cumsum(steps, axis=1)], axis=1), self.speed)
        return travelled.at(end) - travelled.at(start)


def no_slope(shape) -> np.ndarray:
    """A Signal's slope where the rate is not known: NaN everywhere (a read-only view, nothing allocated)."""
    return np.broadcast_to(np.nan, shape)


def execute_time(traj: xr.Dataset, threshold_deg: float = EXECUTE_THRESHOLD_DEG) -> np.ndarray:
    """Execute time per sample [s]: attribute ``execute_time``, else when the rudder first moves ``threshold_deg``."""
    n = traj.sizes["sample"]
    if "execute_time" in traj.attrs:
        return np.full(n, float(traj.attrs["execute_time"]))
    delta = sample_values(traj["delta"])
    moved = Signal(np.asarray(traj["time"].values, dtype=float), np.abs(delta - delta[:, :1]), no_slope(delta.shape))
    found = moved.first_crossing(math.radians(threshold_deg), np.full(n, -np.inf))
    if np.all(np.isnan(found)):
        raise ValueError(
            f"trajectory has no 'execute_time' attribute and its rudder never moves more than {threshold_deg} deg "
            "from its first value: cannot find the execute (set attrs['execute_time'] [s])"
        )
    return found


def approach_speed(traj: xr.Dataset, execute: np.ndarray | None = None) -> np.ndarray:
    """Approach speed per sample [m/s]: mean U over the last ship length before execute (see module docstring)."""
    run = PreparedRun.of(traj)
    return approach_speed_of(run, execute_time(traj) if execute is None else np.asarray(execute, dtype=float))


def approach_speed_of(run: PreparedRun, execute: np.ndarray) -> np.ndarray:
    """:func:`approach_speed` of a run already prepared."""
    at_execute = Signal(run.time, run.speed, no_slope(run.speed.shape)).at(execute)
    # the points up to the last execute: those after it are outside every sample's window
    before = np.searchsorted(run.time, np.nanmax(execute, initial=run.time[0]), side="right")
    time, speed = run.time[:before], run.speed[:, :before]
    with np.errstate(divide="ignore", invalid="ignore"):
        window = (time <= execute[:, None]) & (time >= (execute - run.lpp / at_execute)[:, None])
    window &= np.isfinite(speed)
    count = window.sum(axis=1)
    with np.errstate(invalid="ignore"):
        mean = row_sum(np.where(window, speed, 0.0)) / count
    return np.where(count > 0, mean, at_execute)


def first_turn(change: Signal, level: float, after: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The side the heading change first reaches ``level`` on after ``after`` (+1 starboard, -1 port; NaN if
    neither), and when [s]."""
    ones = np.ones(change.value.shape[0])
    to_starboard = change.first_crossing(level, after)
    to_port = change.flipped(-ones).first_crossing(level, after)
    starboard_first = np.isfinite(to_starboard) & ~(to_port < to_starboard)
    port_first = np.isfinite(to_port) & ~starboard_first
    return (np.select([starboard_first, port_first], [1.0, -1.0], np.nan),
            np.select([starboard_first, port_first], [to_starboard, to_port], np.nan))


def approach_frame(run: PreparedRun, execute: np.ndarray, t: np.ndarray, direction: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Position at ``t`` relative to the execute position: along the approach course, and across it towards the turn [m]."""
    psi0 = run.psi.at(execute)
    dx, dy = run.x.at(t) - run.x.at(execute), run.y.at(t) - run.y.at(execute)
    along = dx * np.cos(psi0) + dy * np.sin(psi0)
    to_starboard = -dx * np.sin(psi0) + dy * np.cos(psi0)
    return along, direction * to_starboard


def indices_dataset(traj: xr.Dataset, run: PreparedRun, variables: dict, coords: dict | None = None, **attrs) -> xr.Dataset:
    """Indices Dataset over ``sample``; diverged samples get NaN. ``variables``: name -> (dims, values, units,
    long_name[, absent]), ``absent`` saying what a NaN of a sample that did not diverge means (attribute ``absent``)."""
    data = {}
    for name, (dims, values, units, long_name, *absent) in variables.items():
        values = np.asarray(values, dtype=float)
        mask = run.diverged.reshape((-1,) + (1,) * (values.ndim - 1))
        data[name] = (dims, np.where(mask, np.nan, values),
                      {"units": units, "long_name": long_name, **({"absent": absent[0]} if absent else {})})
    keep = ("ship", "Lpp", "U0", "manoeuvre", "rudder_angle_deg", "heading_angle_deg", "first_rudder", "source")
    import xarray as xr

    data["diverged"] = ("sample", run.diverged, {"long_name": "sample diverged (its indices are NaN)"})
    return xr.Dataset(data, coords={"sample": traj["sample"], **(coords or {})},
                      attrs={"Conventions": "CF-1.8", **{k: traj.attrs[k] for k in keep if k in traj.attrs}, **attrs})
