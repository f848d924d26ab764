"""Manoeuvre indices from a trajectory Dataset (ITTC 7.5-04-02-01), vectorised over ``sample``.

:func:`turning_indices` and :func:`zigzag_indices` return Datasets over ``sample`` with CF
``units``/``long_name``; each manoeuvre class (:mod:`mmg.manoeuvres`) names its own, and
:func:`mmg.indices.indices` picks them by the trajectory's ``attrs["manoeuvre"]``.
The same code serves simulated runs (often saved coarsely) and measured runs
(:mod:`mmg.freerunning`).

Definitions (ITTC 7.5-04-02-01, REFERENCE §5):

- *execute*: the moment the rudder starts to move: attribute ``execute_time`` [s]; without it,
  the first time the rudder has moved more than 0.5 deg from its angle at the first sample
  (linear interpolation between samples).
- *approach course* and *approach speed*: heading at execute; mean speed U = sqrt(u^2 + v^2)
  over the last ship length travelled before execute (the value at execute where no sample lies
  in that window). Averaging damps the noise of measured runs; a simulated run is steady there.
- *advance* / *transfer*: distance along / across the approach course from the execute position
  to the position at 90 deg heading change; *tactical diameter*: across the approach course at
  180 deg. Turns to port give the same positive magnitudes.
- *steady turning diameter* D = 2 U / |r| and *speed ratio* U / U_approach, with U and r averaged
  over the steady turn: the last full revolution (360 deg of heading change) before the run ends
  or the rudder leaves its turning angle by more than 1 deg (a pull-out), counted only where the
  turn is steady over it: the yaw rate changes by less than ``STEADY_YAW_RATE_CHANGE`` (1 %) of
  its mean over the revolution (least-squares slope of r times the revolution's duration, so
  measurement noise averages out). Otherwise D and the speed ratio are NaN: not reached. For
  KVLCC2 at 35 deg the yaw rate still falls 3 % over the revolution from 180 to 540 deg and
  0.2 % from 360 to 720 deg: a run needs about 720 deg. A whole revolution averages out errors
  that are fixed in the earth frame (a current, an offset in measured velocities).
- *zig-zag a/b*: reversals are found from the heading itself, when the heading change relative
  to the approach course reaches +b and -b in turn (first to whichever side is reached first),
  so measured runs need no rudder log. *Overshoot*: the heading extreme beyond b after each
  reversal; *initial turning time*: execute to the first reversal; *time to check*: first
  reversal to the first heading extreme; *initial turning distance*: track distance travelled
  from execute to the first reversal (IMO MSC.137(76) uses it with a = b = 10 deg); *period*:
  first to third reversal.

Crossing times and extremes are found on cubic Hermite interpolants, using dpsi/dt = r and
dx/dt, dy/dt from :func:`mmg.trajectory.earth_velocities` (linear interpolation wherever a
derivative is not finite), so indices stay within 1e-4 Lpp of the exact value when a run is
saved every 0.5 % of the turning period. A sample that never reaches a heading change, or that
diverged (``traj.diverged``), gets NaN for the indices concerned; samples are never dropped.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:  # imported where a Dataset is built: `mmguq --help` needs no xarray (a third of a second)
    import xarray as xr

from mmg.trajectory import earth_velocities

EXECUTE_THRESHOLD_DEG = 0.5
RUDDER_RELEASE_DEG = 1.0
STEADY_REVOLUTION_DEG = 360.0
STEADY_YAW_RATE_CHANGE = 0.01
STEADY_RUN_DEG = 720.0  # heading change a turning run needs to reach the steady turn (module docstring)
RUDDER_READ_AT_DEG = 90.0

_BISECTIONS = 60
_REQUIRED = ("u", "v", "r", "x", "y", "psi", "delta")


# --- interpolation -----------------------------------------------------------------------


def hermite(t0, t1, f0, f1, d0, d1, t):
    """Cubic Hermite interpolant through (t0, f0, d0) and (t1, f1, d1) at t; linear where a slope is not finite."""
    h = t1 - t0
    s = (t - t0) / h
    s2, s3 = s * s, s * s * s
    cubic = (2 * s3 - 3 * s2 + 1) * f0 + (s3 - 2 * s2 + s) * h * d0 + (3 * s2 - 2 * s3) * f1 + (s3 - s2) * h * d1
    return np.where(np.isfinite(d0) & np.isfinite(d1), cubic, f0 + s * (f1 - f0))


def _hermite_slope_zeros(h, f0, f1, d0, d1):
    """The two roots s in [0, 1] of the Hermite interpolant's derivative (NaN where none)."""
    # d/ds of the cubic in hermite: A s^2 + B s + C
    a = 6 * (f0 - f1) + 3 * h * (d0 + d1)
    b = 6 * (f1 - f0) - h * (4 * d0 + 2 * d1)
    c = h * d0
    with np.errstate(all="ignore"):
        root = np.sqrt(b * b - 4 * a * c)
        q = -0.5 * (b + np.copysign(root, b))
        quadratic = np.abs(a) > 1e-12 * (np.abs(b) + np.abs(c))
        s1 = np.where(quadratic, q / a, -c / b)
        s2 = np.where(quadratic, c / q, np.nan)
    return [np.where((s >= 0) & (s <= 1), s, np.nan) for s in (s1, s2)]


@dataclass(frozen=True)
class _Signal:
    """Samples ``value[sample, time]`` with their time derivative ``slope`` (NaN where unknown)."""

    time: np.ndarray
    value: np.ndarray
    slope: np.ndarray

    @property
    def _rows(self) -> np.ndarray:
        return np.arange(self.value.shape[0])

    def flipped(self, sign: np.ndarray) -> "_Signal":
        """The signal times ``sign`` (per sample), so that a port turn reads like a starboard one."""
        return _Signal(self.time, sign[:, None] * self.value, sign[:, None] * self.slope)

    def _on_interval(self, i: np.ndarray, t: np.ndarray) -> np.ndarray:
        rows = self._rows
        return hermite(
            self.time[i], self.time[i + 1], self.value[rows, i], self.value[rows, i + 1],
            self.slope[rows, i], self.slope[rows, i + 1], t,
        )

    def at(self, t: np.ndarray) -> np.ndarray:
        """Interpolated value at per-sample times ``t`` (NaN outside the run or where t is NaN)."""
        t = np.broadcast_to(np.asarray(t, dtype=float), self._rows.shape)
        inside = (t >= self.time[0]) & (t <= self.time[-1])
        safe = np.where(inside, t, self.time[0])
        i = np.clip(np.searchsorted(self.time, safe, side="right") - 1, 0, self.time.size - 2)
        return np.where(inside, self._on_interval(i, safe), np.nan)

    def first_crossing(self, level, after: np.ndarray) -> np.ndarray:
        """First time later than ``after`` at which the signal rises to ``level`` (per sample; NaN if never)."""
        level = np.broadcast_to(np.asarray(level, dtype=float), self._rows.shape)
        after = np.broadcast_to(np.asarray(after, dtype=float), self._rows.shape)
        reached = (self.value >= level[:, None]) & (self.time > after[:, None])
        found = reached.any(axis=1)
        j = reached.argmax(axis=1)
        at_first_sample = j == 0
        i = np.maximum(j, 1) - 1
        lo = np.maximum(self.time[i], np.where(np.isnan(after), -np.inf, after))
        hi = self.time[i + 1]
        already = self._on_interval(i, lo) >= level
        for _ in range(_BISECTIONS):
            mid = 0.5 * (lo + hi)
            up = self._on_interval(i, mid) >= level
            hi, lo = np.where(up, mid, hi), np.where(up, lo, mid)
        t = np.where(at_first_sample, self.time[0], np.where(already, lo, hi))
        return np.where(found, t, np.nan)

    def maximum(self, start: np.ndarray, stop: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Time and value of the largest value in ``start <= t <= stop`` (per sample).

        NaN where the largest sample is the last one of the window (the extreme is not yet reached).
        The extreme is refined to the stationary point of the Hermite interpolant beside that sample;
        where several samples share the largest value (a quantised measurement), it is their middle.
        """
        rows, n = self._rows, self.time.size
        window = (self.time >= start[:, None]) & (self.time <= stop[:, None]) & np.isfinite(self.value)
        windowed = np.where(window, self.value, -np.inf)
        j = windowed.argmax(axis=1)
        last = n - 1 - window[:, ::-1].argmax(axis=1)
        interior = window.any(axis=1) & (j < last)
        best_f = self.value[rows, j]
        tied = windowed == best_f[:, None]
        plateau_end = n - 1 - tied[:, ::-1].argmax(axis=1)
        plateau = plateau_end > j
        best_t = 0.5 * (self.time[j] + self.time[plateau_end])
        for i in (j - 1, j):
            i = np.clip(i, 0, n - 2)
            h = self.time[i + 1] - self.time[i]
            f0, f1 = self.value[rows, i], self.value[rows, i + 1]
            d0, d1 = self.slope[rows, i], self.slope[rows, i + 1]
            for s in _hermite_slope_zeros(h, f0, f1, d0, d1):
                t = self.time[i] + s * h
                f = hermite(self.time[i], self.time[i + 1], f0, f1, d0, d1, t)
                better = ~plateau & np.isfinite(f) & (f > best_f) & (t >= start) & (t <= stop)
                best_t, best_f = np.where(better, t, best_t), np.where(better, f, best_f)
        return np.where(interior, best_t, np.nan), np.where(interior, best_f, np.nan)


# --- the run, prepared once ------------------------------------------------------------------


def _row_sum(values: np.ndarray) -> np.ndarray:
    """Sum over time, added in order: the points after a sample's window (zeros) leave it unchanged to the
    last bit, however many a batch has (numpy's pairwise ``sum`` groups by the row's length)."""
    return np.cumsum(values, axis=1)[:, -1] if values.shape[1] else np.zeros(values.shape[0])


def _array(values: xr.DataArray, own: np.ndarray | None = None) -> np.ndarray:
    """(sample, time) values; NaN outside ``own`` (the points of each sample's own run)."""
    out = np.asarray(values.transpose("sample", "time").values, dtype=float)
    return out if own is None else np.where(own, out, np.nan)


def own_points(traj: xr.Dataset) -> np.ndarray | None:
    """(sample, time) mask of each sample's own run: up to its ``end_time`` (a simulated batch runs on
    until its last sample ends; those later points must not change a sample's indices). None: all points."""
    if "end_time" not in traj:
        return None
    end = np.asarray(traj["end_time"].values, dtype=float)
    time = np.asarray(traj["time"].values, dtype=float)
    return np.isnan(end)[:, None] | (time[None, :] <= end[:, None])


@dataclass(frozen=True)
class _Run:
    """A trajectory's arrays over (sample, time), with the interpolants the indices need."""

    time: np.ndarray
    psi: _Signal
    x: _Signal
    y: _Signal
    delta: _Signal
    speed: np.ndarray
    yaw_rate: np.ndarray
    diverged: np.ndarray
    lpp: float

    @classmethod
    def of(cls, traj: xr.Dataset) -> "_Run":
        missing = [name for name in _REQUIRED if name not in traj]
        if missing:
            raise ValueError(f"trajectory is missing variable(s) {', '.join(map(repr, missing))} (expected {', '.join(_REQUIRED)})")
        if "Lpp" not in traj.attrs or not float(traj.attrs["Lpp"]) > 0:
            raise ValueError(f"trajectory needs a positive attribute 'Lpp' [m], got {traj.attrs.get('Lpp')!r}")
        time = np.asarray(traj["time"].values, dtype=float)
        if time.size < 2 or not np.all(np.diff(time) > 0):
            raise ValueError(f"trajectory time must hold at least 2 strictly increasing values, got {time.size} values")
        own = own_points(traj)
        dxdt, dydt = (_array(velocity, own) for velocity in earth_velocities(traj))
        r, u, v = _array(traj["r"], own), _array(traj["u"], own), _array(traj["v"], own)
        no_slope = np.full_like(u, np.nan)
        diverged = np.asarray(traj["diverged"].values, dtype=bool) if "diverged" in traj else np.zeros(u.shape[0], bool)
        return cls(
            time=time,
            psi=_Signal(time, _array(traj["psi"], own), r),
            x=_Signal(time, _array(traj["x"], own), dxdt),
            y=_Signal(time, _array(traj["y"], own), dydt),
            delta=_Signal(time, _array(traj["delta"], own), no_slope),
            speed=np.hypot(u, v),
            yaw_rate=r,
            diverged=diverged,
            lpp=float(traj.attrs["Lpp"]),
        )

    @property
    def n_samples(self) -> int:
        return self.speed.shape[0]

    def heading_change(self, execute: np.ndarray, approach_heading: float | None = None) -> _Signal:
        """psi - psi(execute) (or - approach_heading) [rad], slope r."""
        psi0 = self.psi.at(execute) if approach_heading is None else np.full(self.n_samples, approach_heading)
        return _Signal(self.time, self.psi.value - psi0[:, None], self.psi.slope)

    def track_distance(self, start: np.ndarray, end: np.ndarray) -> np.ndarray:
        """Distance travelled along the track between two per-sample times [m]."""
        steps = 0.5 * (self.speed[:, 1:] + self.speed[:, :-1]) * np.diff(self.time)
        travelled = _Signal(self.time, np.concatenate([np.zeros((self.n_samples, 1)), np.cumsum(steps, axis=1)], axis=1), self.speed)
        return travelled.at(end) - travelled.at(start)


def execute_time(traj: xr.Dataset, threshold_deg: float = EXECUTE_THRESHOLD_DEG) -> np.ndarray:
    """Execute time per sample [s]: attribute ``execute_time``, else when the rudder first moves ``threshold_deg``."""
    n = traj.sizes["sample"]
    if "execute_time" in traj.attrs:
        return np.full(n, float(traj.attrs["execute_time"]))
    delta = _array(traj["delta"])
    moved = _Signal(np.asarray(traj["time"].values, dtype=float), np.abs(delta - delta[:, :1]), np.full_like(delta, np.nan))
    found = moved.first_crossing(math.radians(threshold_deg), np.full(n, -np.inf))
    if np.all(np.isnan(found)):
        raise ValueError(
            f"trajectory has no 'execute_time' attribute and its rudder never moves more than {threshold_deg} deg "
            "from its first value: cannot find the execute (set attrs['execute_time'] [s])"
        )
    return found


def approach_speed(traj: xr.Dataset, execute: np.ndarray | None = None) -> np.ndarray:
    """Approach speed per sample [m/s]: mean U over the last ship length before execute (see module docstring)."""
    run = _Run.of(traj)
    return _approach_speed(run, execute_time(traj) if execute is None else np.asarray(execute, dtype=float))


def _approach_speed(run: _Run, execute: np.ndarray) -> np.ndarray:
    speed = _Signal(run.time, run.speed, np.full_like(run.speed, np.nan))
    at_execute = speed.at(execute)
    with np.errstate(divide="ignore", invalid="ignore"):
        window = (run.time <= execute[:, None]) & (run.time >= (execute - run.lpp / at_execute)[:, None])
    window &= np.isfinite(run.speed)
    count = window.sum(axis=1)
    with np.errstate(invalid="ignore"):
        mean = _row_sum(np.where(window, run.speed, 0.0)) / count
    return np.where(count > 0, mean, at_execute)


def _turn_direction(change: _Signal, level: float, after: np.ndarray) -> np.ndarray:
    """+1 where the heading change first reaches +level (to starboard), -1 where -level comes first; NaN if neither."""
    ones = np.ones(change.value.shape[0])
    to_starboard = change.first_crossing(level, after)
    to_port = change.flipped(-ones).first_crossing(level, after)
    starboard_first = np.isfinite(to_starboard) & ~(to_port < to_starboard)
    port_first = np.isfinite(to_port) & ~starboard_first
    return np.select([starboard_first, port_first], [1.0, -1.0], np.nan)


def _approach_frame(run: _Run, execute: np.ndarray, t: np.ndarray, direction: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Position at ``t`` relative to the execute position: along the approach course, and across it towards the turn [m]."""
    psi0 = run.psi.at(execute)
    dx, dy = run.x.at(t) - run.x.at(execute), run.y.at(t) - run.y.at(execute)
    along = dx * np.cos(psi0) + dy * np.sin(psi0)
    to_starboard = -dx * np.sin(psi0) + dy * np.cos(psi0)
    return along, direction * to_starboard


def _steady_turn(run: _Run, turned: _Signal, execute: np.ndarray, direction: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Mean speed [m/s] and yaw rate towards the turn [rad/s] over the steady turn (module docstring); NaN where
    the run has no full revolution after execute, or the yaw rate still changes over its last one."""
    rows = np.arange(run.n_samples)
    # the turning rudder angle, read where the ramp is long over (90 deg of heading change); a pull-out releases it
    settled = turned.first_crossing(math.radians(RUDDER_READ_AT_DEG), execute)
    held_rudder = run.delta.at(settled)
    released = (run.time > settled[:, None]) & (np.abs(run.delta.value - held_rudder[:, None]) > math.radians(RUDDER_RELEASE_DEG))
    release = np.where(released.any(axis=1), released.argmax(axis=1), run.time.size)
    turning = (run.time >= execute[:, None]) & (np.arange(run.time.size) < release[:, None])
    turning &= np.isfinite(turned.value) & np.isfinite(run.speed) & np.isfinite(run.yaw_rate)
    last = run.time.size - 1 - turning[:, ::-1].argmax(axis=1)
    end = np.where(turning.any(axis=1), turned.value[rows, last], np.nan)
    start = end - math.radians(STEADY_REVOLUTION_DEG)
    full = start >= 0.0
    window = turning & (run.time >= turned.first_crossing(np.where(full, start, np.nan), execute)[:, None]) & full[:, None]
    count = window.sum(axis=1)
    r = np.where(window, direction[:, None] * run.yaw_rate, 0.0)
    t = np.where(window, run.time, 0.0)
    with np.errstate(invalid="ignore", divide="ignore"):
        speed = _row_sum(np.where(window, run.speed, 0.0)) / count
        yaw_rate = _row_sum(r) / count
        # least-squares slope of r over the revolution, times its duration, relative to the mean
        t_mean = _row_sum(t) / count
        dt = np.where(window, run.time - t_mean[:, None], 0.0)
        slope = _row_sum(dt * r) / _row_sum(dt * dt)
        duration = np.where(window, run.time, -np.inf).max(axis=1) - np.where(window, run.time, np.inf).min(axis=1)
        change = np.abs(slope) * duration / np.abs(yaw_rate)
    steady = (count > 2) & (change < STEADY_YAW_RATE_CHANGE)
    return np.where(steady, speed, np.nan), np.where(steady, yaw_rate, np.nan)


# --- the indices -------------------------------------------------------------------------------


def _dataset(traj: xr.Dataset, run: _Run, variables: dict, coords: dict | None = None, **attrs) -> xr.Dataset:
    """Indices Dataset over ``sample``; diverged samples get NaN. ``variables``: name -> (dims, values, units, long_name)."""
    data = {}
    for name, (dims, values, units, long_name) in variables.items():
        values = np.asarray(values, dtype=float)
        mask = run.diverged.reshape((-1,) + (1,) * (values.ndim - 1))
        data[name] = (dims, np.where(mask, np.nan, values), {"units": units, "long_name": long_name})
    keep = ("ship", "Lpp", "U0", "manoeuvre", "rudder_angle_deg", "heading_angle_deg", "first_rudder", "source")
    import xarray as xr

    ds = xr.Dataset(data, coords={"sample": traj["sample"], **(coords or {})})
    ds.attrs = {"Conventions": "CF-1.8", **{k: traj.attrs[k] for k in keep if k in traj.attrs}, **attrs}
    ds["diverged"] = ("sample", run.diverged, {"long_name": "sample diverged (its indices are NaN)"})
    return ds


def turning_indices(traj: xr.Dataset) -> xr.Dataset:
    """ITTC turning-circle indices over ``sample``: advance, transfer, tactical and steady diameters [Lpp, m], speed ratio, times [s]."""
    run = _Run.of(traj)
    execute = execute_time(traj)
    change = run.heading_change(execute)
    direction = _turn_direction(change, math.pi / 2, execute)
    turned = change.flipped(direction)
    t90 = turned.first_crossing(math.pi / 2, execute)
    t180 = turned.first_crossing(math.pi, execute)
    advance, transfer = _approach_frame(run, execute, t90, direction)
    _, tactical = _approach_frame(run, execute, t180, direction)
    approach = _approach_speed(run, execute)
    steady_speed, steady_yaw_rate = _steady_turn(run, turned, execute, direction)
    with np.errstate(divide="ignore", invalid="ignore"):
        steady_diameter = 2 * steady_speed / np.abs(steady_yaw_rate)
    L = run.lpp
    s = ("sample",)
    return _dataset(traj, run, {
        "advance_lpp": (s, advance / L, "1", "advance at 90 deg heading change, from execute, along the approach course / Lpp"),
        "transfer_lpp": (s, transfer / L, "1", "transfer at 90 deg heading change, from execute, across the approach course / Lpp"),
        "tactical_diameter_lpp": (s, tactical / L, "1", "tactical diameter (transfer at 180 deg heading change) / Lpp"),
        "steady_turning_diameter_lpp": (s, steady_diameter / L, "1", "steady turning diameter 2U/|r| / Lpp"),
        "advance_m": (s, advance, "m", "advance at 90 deg heading change"),
        "transfer_m": (s, transfer, "m", "transfer at 90 deg heading change"),
        "tactical_diameter_m": (s, tactical, "m", "tactical diameter"),
        "steady_turning_diameter_m": (s, steady_diameter, "m", "steady turning diameter 2U/|r|"),
        "speed_ratio": (s, steady_speed / approach, "1", "steady turning speed / approach speed"),
        "time_to_90_s": (s, t90 - execute, "s", "time from execute to 90 deg heading change"),
        "time_to_180_s": (s, t180 - execute, "s", "time from execute to 180 deg heading change"),
        "approach_speed_m_s": (s, approach, "m s-1", "approach speed (mean over the last ship length before execute)"),
        "steady_speed_m_s": (s, steady_speed, "m s-1", "mean speed in the steady turn"),
        "steady_yaw_rate_deg_s": (s, np.degrees(np.abs(steady_yaw_rate)), "degree s-1", "mean |yaw rate| in the steady turn"),
        "turn_direction": (s, direction, "1", "+1 turn to starboard, -1 to port"),
        "execute_time_s": (s, execute, "s", "execute time (rudder starts to move), since the start of the run"),
    }, indices="turning (ITTC 7.5-04-02-01)")


def zigzag_indices(
    traj: xr.Dataset,
    rudder_angle_deg: float | None = None,
    heading_angle_deg: float | None = None,
    approach_heading_deg: float | None = None,
) -> xr.Dataset:
    """ITTC zig-zag a/b indices over ``sample``: overshoots [deg] and their times, reversal times, initial turning [s, Lpp].

    ``a`` and ``b`` default to the attributes ``rudder_angle_deg`` and ``heading_angle_deg``;
    ``b`` is required (``a`` is only recorded). Heading changes are measured from the heading
    at execute, or from ``approach_heading_deg`` where a measured run was steered relative to a
    nominal course.
    """
    b_deg = heading_angle_deg if heading_angle_deg is not None else traj.attrs.get("heading_angle_deg")
    if b_deg is None:
        raise ValueError("zigzag_indices needs the heading angle b: pass heading_angle_deg=... or set the trajectory attribute 'heading_angle_deg'")
    if not (np.isfinite(float(b_deg)) and float(b_deg) != 0):
        raise ValueError(f"zig-zag heading angle b must be a non-zero number of degrees, got {b_deg!r}")
    a_deg = rudder_angle_deg if rudder_angle_deg is not None else traj.attrs.get("rudder_angle_deg", np.nan)
    b = math.radians(abs(float(b_deg)))

    run = _Run.of(traj)
    execute = execute_time(traj)
    change = run.heading_change(execute, None if approach_heading_deg is None else math.radians(approach_heading_deg))
    first_side = _turn_direction(change, b, execute)

    reversals, sides, after = [], [], execute
    for k in range(run.time.size):
        side = first_side * (-1) ** k
        t = change.flipped(side).first_crossing(b, after)
        if np.all(np.isnan(t)):
            break
        reversals.append(t)
        sides.append(side)
        after = t
    no_more = np.full(run.n_samples, np.inf)
    overshoots, overshoot_times = [], []
    for k, (t_k, side) in enumerate(zip(reversals, sides)):
        stop = reversals[k + 1] if k + 1 < len(reversals) else no_more
        t_extreme, extreme = change.flipped(side).maximum(t_k, np.where(np.isnan(stop), np.inf, stop))
        overshoots.append(np.degrees(extreme - b))
        overshoot_times.append(t_extreme - execute)
    while overshoots and np.all(np.isnan(overshoots[-1])):
        overshoots.pop()
        overshoot_times.pop()

    def table(columns):
        return np.stack(columns, axis=1) if columns else np.full((run.n_samples, 1), np.nan)

    reversal_times = table([t - execute for t in reversals])
    overshoot_deg, overshoot_time = table(overshoots), table(overshoot_times)
    first_reversal = reversal_times[:, 0] + execute
    period = reversal_times[:, 2] - reversal_times[:, 0] if reversal_times.shape[1] > 2 else np.full(run.n_samples, np.nan)
    distance = run.track_distance(execute, first_reversal)
    so, sr, s = ("sample", "overshoot"), ("sample", "reversal"), ("sample",)
    return _dataset(traj, run, {
        "overshoot_deg": (so, overshoot_deg, "degree", "heading overshoot beyond b after each reversal"),
        "overshoot_time_s": (so, overshoot_time, "s", "time of the heading extreme, from execute"),
        "reversal_time_s": (sr, reversal_times, "s", "time of each rudder reversal (heading change reaches b), from execute"),
        "initial_turning_time_s": (s, reversal_times[:, 0], "s", "initial turning time: execute to first reaching b"),
        "time_to_check_s": (s, overshoot_time[:, 0] - reversal_times[:, 0], "s", "time to check: first reversal to the first heading extreme"),
        "initial_turning_distance_lpp": (s, distance / run.lpp, "1", "track distance from execute to heading change b / Lpp"),
        "initial_turning_distance_m": (s, distance, "m", "track distance from execute to heading change b"),
        "period_s": (s, period, "s", "zig-zag period: first to third reversal"),
        "first_turn_direction": (s, first_side, "1", "+1 first turn to starboard, -1 to port"),
        "approach_speed_m_s": (s, _approach_speed(run, execute), "m s-1", "approach speed (mean over the last ship length before execute)"),
        "execute_time_s": (s, execute, "s", "execute time (rudder starts to move), since the start of the run"),
    }, coords={
        "overshoot": ("overshoot", np.arange(1, overshoot_deg.shape[1] + 1), {"long_name": "overshoot number"}),
        "reversal": ("reversal", np.arange(1, reversal_times.shape[1] + 1), {"long_name": "rudder reversal number"}),
    }, indices="zigzag (ITTC 7.5-04-02-01)", rudder_angle_deg=float(a_deg), heading_angle_deg=abs(float(b_deg)),
        approach_heading="heading at execute" if approach_heading_deg is None else f"{approach_heading_deg:g} deg")


# --- spiral and pull-out -------------------------------------------------------------------------


def _window_mean(traj: xr.Dataset, values: np.ndarray, t_start: float, t_end: float) -> np.ndarray:
    """Mean over ``t_start <= time <= t_end`` for every sample (NaN where the window is empty)."""
    time = traj["time"].values
    inside = (time >= t_start) & (time <= t_end)
    if not inside.any():
        return np.full(values.shape[0], np.nan)
    return values[:, inside].mean(axis=1)


def spiral_indices(traj: xr.Dataset, settle_fraction: float = 0.8) -> xr.Dataset:
    """Direct spiral: steady r' = r Lpp / U at the end of each rudder step, over ``(sample, step)``.

    The steady value is the mean over the last ``1 - settle_fraction`` of each hold. Where the
    branch stepping down and the branch stepping up give r' of opposite sign at the same rudder
    angle, the ship is directionally unstable; ``loop_width_deg`` is the width of that
    hysteresis loop in rudder angle (0 for a stable ship).
    """
    if traj.attrs.get("manoeuvre") != "spiral":
        raise ValueError(f"spiral_indices needs a spiral run, got manoeuvre {traj.attrs.get('manoeuvre')!r}")
    rudders = np.atleast_1d(np.asarray(traj.attrs["spiral_rudders_deg"], dtype=float))
    hold = float(traj.attrs["hold_time_s"])
    L = float(traj.attrs["Lpp"])
    speed = np.hypot(traj["u"].values, traj["v"].values)
    r_prime = traj["r"].values * L / speed
    steady = np.stack([_window_mean(traj, r_prime, (k + settle_fraction) * hold, (k + 1) * hold) for k in range(rudders.size)], axis=1)
    # hysteresis: on the way down and on the way up, the rudder angle where r' changes sign
    turn = int(np.argmin(rudders))
    width = np.full(steady.shape[0], 0.0)
    for branch_sign, branch in ((-1.0, slice(0, turn + 1)), (1.0, slice(turn, None))):
        a, s = rudders[branch], steady[:, branch]
        flips = np.diff(np.sign(s), axis=1) != 0
        k = np.argmax(flips, axis=1)
        rows = np.arange(s.shape[0])
        a0, a1, s0, s1 = a[k], a[k + 1], s[rows, k], s[rows, k + 1]
        zero = np.where(flips.any(axis=1), a0 + (a1 - a0) * s0 / np.where(s0 != s1, s0 - s1, 1.0), np.nan)
        width = width + branch_sign * zero
    width = np.abs(np.nan_to_num(width))
    import xarray as xr

    return xr.Dataset(
        {
            "rudder_deg": ("step", rudders, {"units": "deg", "long_name": "rudder angle of the step"}),
            "steady_r_prime": (("sample", "step"), steady, {"units": "1", "long_name": "steady non-dimensional yaw rate r Lpp/U"}),
            "loop_width_deg": ("sample", width, {"units": "deg", "long_name": "width of the spiral's hysteresis loop (0: stable)"}),
        },
        coords={"sample": traj["sample"], "step": np.arange(rudders.size)},
        attrs={"manoeuvre": "spiral", "ship": traj.attrs.get("ship", ""), "hold_time_s": hold},
    )


def pullout_indices(traj: xr.Dataset, tail_fraction: float = 0.1) -> xr.Dataset:
    """Pull-out: yaw rate when the rudder returns amidships and the residual yaw rate at the end.

    A stable ship's yaw rate decays to zero; an unstable one keeps a residual rate (ITTC).
    The residual is the mean over the last ``tail_fraction`` of each sample's own run (to its ``end_time``).
    """
    if traj.attrs.get("manoeuvre") != "pullout":
        raise ValueError(f"pullout_indices needs a pull-out run, got manoeuvre {traj.attrs.get('manoeuvre')!r}")
    L = float(traj.attrs["Lpp"])
    time = traj["time"].values
    own = own_points(traj)
    delta = _array(traj["delta"], own)
    r_prime = _array(traj["r"], own) * L / np.hypot(_array(traj["u"], own), _array(traj["v"], own))
    peak = np.nanmax(np.abs(delta), axis=1)
    returned = np.abs(delta) < np.abs(delta[:, :1]).clip(min=0) + 1e-12  # amidships again
    returned &= np.cumsum(np.abs(delta) >= 0.999 * peak[:, None], axis=1) > 0
    k = np.argmax(returned, axis=1)
    rows = np.arange(time.size and r_prime.shape[0])
    at_release = np.where(returned.any(axis=1), r_prime[rows, k], np.nan)
    end = np.full(r_prime.shape[0], time[-1])
    if own is not None:
        end = np.where(np.isnan(traj["end_time"].values), time[-1], traj["end_time"].values)
    start = end - tail_fraction * (end - time[0])
    tail = (time[None, :] >= start[:, None]) & (time[None, :] <= end[:, None])
    count = tail.sum(axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        residual = np.where(count > 0, _row_sum(np.where(tail, r_prime, 0.0)) / count, np.nan)
    import xarray as xr

    return xr.Dataset(
        {
            "r_prime_at_release": ("sample", at_release, {"units": "1", "long_name": "r Lpp/U when the rudder is back amidships"}),
            "residual_r_prime": ("sample", residual, {"units": "1", "long_name": "residual r Lpp/U at the end of the pull-out"}),
        },
        coords={"sample": traj["sample"]},
        attrs={"manoeuvre": "pullout", "ship": traj.attrs.get("ship", "")},
    )
