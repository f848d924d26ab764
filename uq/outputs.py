"""From a coefficient batch to the outputs a UQ study asks about: one picklable model per manoeuvre.

:class:`ManoeuvreModel` simulates a batch (:func:`mmg.simulation.simulate.simulate`) and extracts

- the manoeuvre's ``outputs`` (:class:`mmg.manoeuvres.base.Manoeuvre`) from its indices, one output per
  event for indices over an event dimension: a turn's advance, transfer, tactical and steady turning
  diameter [Lpp], speed ratio, times to 90 and 180 deg [s]; a zig-zag's overshoots 1..K [deg]
  (``overshoot_1_deg`` ...) and their times [s], reversal times 1..K+1 [s], time to check and period [s];
- optionally time series on a fixed grid: heading ``psi_deg``, yaw rate ``r_deg_s``, position
  ``x_m``, ``y_m`` (cubic Hermite interpolation of the saved trajectory, :func:`series_on_grid`).

Each sample's outputs depend on that sample alone, not on the batch it ran in: a turning sample's
indices use its trajectory up to its own stopping heading (the batch runs on until its slowest
sample stops), and with time series every run lasts at least to the grid's end. Diverged samples
and indices a run never reached (e.g. no third overshoot) are NaN; ``diverged`` flags the former.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np
import xarray as xr

from mmg.coefficients import Coefficients
from mmg.environment import Environment
from mmg.indices.columns import index_column
from mmg.manoeuvres.base import Manoeuvre, RunAtLeast
from mmg.manoeuvres.turning import TURNING_OUTPUTS  # noqa: F401 (TURNING_OUTPUTS: for users)
from mmg.ship import Ship
from mmg.simulation.backends import yaw_accelerations
from mmg.simulation.environment_terms import resolve
from mmg.simulation.rk4 import RK4
from mmg.simulation.simulate import DEFAULT_SAVE_INTERVAL, Execution, simulate
from mmg.trajectory import earth_velocity_components

# name: (trajectory variable, factor to the output unit, units, long name)
SERIES = {
    "psi_deg": ("psi", 180.0 / math.pi, "degree", "heading"),
    "r_deg_s": ("r", 180.0 / math.pi, "degree s-1", "yaw rate"),
    "x_m": ("x", 1.0, "m", "earth-fixed x position (approach course direction)"),
    "y_m": ("y", 1.0, "m", "earth-fixed y position (to starboard)"),
}
MONTECARLO_SERIES = ("x_m", "y_m", "psi_deg", "r_deg_s")


def available_outputs(manoeuvre: Manoeuvre) -> tuple[str, ...]:
    """Every scalar output a manoeuvre offers (its ``outputs``)."""
    if not manoeuvre.outputs:
        raise ValueError(f"UQ outputs are defined for a manoeuvre with indices, got {type(manoeuvre).__name__}: "
                         "use mmg.manoeuvres.turning.Turning(...) or ZigZag(...)")
    return tuple(manoeuvre.outputs)


def _rates(traj: xr.Dataset, names, t: np.ndarray, raw: dict) -> dict:
    """d(variable)/dt at the saved times, ``(sample, time)``, of each trajectory variable of the series ``names``:
    psi, x, y from the state (dpsi/dt = r; dx/dt, dy/dt by Y&Y eq. 1 kinematics, once for both), r from
    ``traj["r_rate"]`` where present (:func:`mmg.simulation.backends.yaw_accelerations`); otherwise second-order
    finite differences on the saved grid."""
    variables = list(dict.fromkeys(SERIES[name][0] for name in names))  # in the series' order, one process as the next
    out = {}
    if "x" in variables or "y" in variables:
        u, v, psi = (traj[k].transpose("sample", "time").values for k in ("u", "v", "psi"))
        dx, dy = earth_velocity_components(u, v, psi)
        if "current_x" in traj:  # u, v are then relative to the water
            dx, dy = dx + traj["current_x"].values[:, None], dy + traj["current_y"].values[:, None]
        out["x"], out["y"] = dx, dy
    for variable in variables:
        if variable in ("x", "y"):
            continue  # both from the kinematics above
        if variable == "r" and "r_rate" in traj:
            out[variable] = traj["r_rate"].transpose("sample", "time").values
        elif variable == "psi":
            out[variable] = traj["r"].transpose("sample", "time").values
        else:
            out[variable] = np.gradient(raw[variable], t, axis=1)
    return out


def series_on_grid(traj: xr.Dataset, names, time: np.ndarray) -> dict[str, np.ndarray]:
    """``SERIES[name]`` of every sample at ``time`` [s] for each of ``names``, ``(sample, time)``; NaN beyond a run's end.

    Cubic Hermite (:func:`mmg.indices.signal.hermite`'s sums, its basis taken once for every series) between saved
    points, with the rates of :func:`_rates` (so the RK4 step's coarse saving costs the series little: at 0.3 Lpp/U0
    the 20/20 heading is within 0.016 deg of a fine solution where a straight line between the points is 0.27 deg
    off); a straight line where a rate is not finite.
    """
    t = np.asarray(traj["time"].values, dtype=float)
    time = np.asarray(time, dtype=float)
    raw = {SERIES[name][0]: traj[SERIES[name][0]].transpose("sample", "time").values for name in names}
    i = np.clip(np.searchsorted(t, time, side="right") - 1, 0, t.size - 2)
    t0, h = t[i], t[i + 1] - t[i]
    s = (time - t0) / h
    s2, s3 = s * s, s * s * s
    basis = np.ascontiguousarray([2 * s3 - 3 * s2 + 1, (s3 - 2 * s2 + s) * h, 3 * s2 - 2 * s3, (s3 - s2) * h])
    inside = (time >= t[0]) & (time <= t[-1])
    index = np.ascontiguousarray(i, dtype=np.int64)
    out = {}
    with np.errstate(invalid="ignore"):
        rates = _rates(traj, names, t, raw)
        for name in names:
            variable, factor, _, _ = SERIES[name]
            series = np.empty((raw[variable].shape[0], time.size))
            _hermite_rows()(np.ascontiguousarray(raw[variable], dtype=float), np.ascontiguousarray(rates[variable], dtype=float),
                            index, basis, np.ascontiguousarray(s), float(factor), series)
            out[name] = series if inside.all() else np.where(inside, series, np.nan)
    return out


def _hermite_loop(values, rates, index, basis, s, factor, out):
    """``out[j, g]``: :func:`mmg.indices.signal.hermite`'s sums for sample j at grid time g, between saved points
    ``index[g]`` and the next, with the basis of ``s`` taken once (``basis[0..3, g]``); the values and rates times
    ``factor``; a straight line where a rate is not finite. One pass over the grid, each term as numpy rounds it."""
    n, n_grid = out.shape
    for j in range(n):
        for g in range(n_grid):
            k = index[g]
            f0, f1 = values[j, k] * factor, values[j, k + 1] * factor
            d0, d1 = rates[j, k] * factor, rates[j, k + 1] * factor
            if math.isfinite(d0) and math.isfinite(d1):
                out[j, g] = basis[0, g] * f0 + basis[1, g] * d0 + basis[2, g] * f1 + basis[3, g] * d1
            else:
                out[j, g] = f0 + s[g] * (f1 - f0)


def load_series_kernel() -> None:
    """Have the series' compiled interpolation (:func:`_hermite_rows`) in this process: loaded from its cache, or
    compiled where there is none (a second)."""
    one = np.zeros((1, 2))
    _hermite_rows()(one, one, np.zeros(1, dtype=np.int64), np.zeros((4, 1)), np.zeros(1), 1.0, np.empty((1, 1)))


@functools.cache
def _hermite_rows():
    """:func:`_hermite_loop` compiled by Numba (cached with the simulation kernel), or as it is without Numba."""
    from mmg.simulation.jit import compiled

    return compiled(_hermite_loop) or _hermite_loop


def interpolate_series(traj: xr.Dataset, name: str, time: np.ndarray) -> np.ndarray:
    """``SERIES[name]`` of every sample at ``time`` [s], ``(sample, time)``: :func:`series_on_grid` of one series."""
    return series_on_grid(traj, (name,), time)[name]


@dataclass(frozen=True, eq=False)
class ManoeuvreModel:
    """``model(coefficients) -> Dataset`` over ``sample``: the manoeuvre's outputs for each sample.

    ``time`` [s] is the grid of the ``series`` outputs; ``solver`` and ``save_interval`` [s] go to
    :func:`mmg.simulation.simulate.simulate` (default: the simulator's, shown converged by its tests), and so does
    ``environment`` (a batch's environment columns, :data:`mmg.environment.ENVIRONMENT_PARAMETERS`, vary it per sample).
    """

    ship: Ship
    manoeuvre: Manoeuvre
    outputs: tuple[str, ...]
    series: tuple[str, ...] = ()
    time: tuple[float, ...] = ()
    solver: RK4 = RK4()
    save_interval: float | None = None
    environment: Environment = Environment()

    def __post_init__(self):
        object.__setattr__(self, "outputs", tuple(self.outputs))
        object.__setattr__(self, "series", tuple(self.series))
        object.__setattr__(self, "time", tuple(float(t) for t in self.time))
        allowed = available_outputs(self.manoeuvre)
        unknown = [o for o in self.outputs if o not in allowed]
        if unknown:
            raise ValueError(f"unknown outputs {', '.join(unknown)} for a {self.manoeuvre.key} (available: {', '.join(allowed)})")
        unknown = [s for s in self.series if s not in SERIES]
        if unknown:
            raise ValueError(f"unknown time series {', '.join(unknown)} (available: {', '.join(SERIES)})")
        if self.series and not self.time:
            raise ValueError("time series outputs need a time grid (time=...)")
        if not self.outputs and not self.series:
            raise ValueError("a manoeuvre model needs at least one output")

    def simulate(self, coefficients: Coefficients) -> xr.Dataset:
        manoeuvre = self.manoeuvre.simulated_for(self.outputs)
        if self.series:
            # run two save intervals past the grid, so the last grid time lies between regular
            # saved points whatever the batch (the run's final, off-grid point comes later)
            p = self.ship.particulars
            unit = p.Lpp / p.U0
            save = self.save_interval if self.save_interval is not None else DEFAULT_SAVE_INTERVAL * unit
            step = self.solver.seconds(self.manoeuvre, unit)
            manoeuvre = RunAtLeast(manoeuvre, self.time[-1] + 2.0 * max(save, step))
        return simulate(self.ship, coefficients, manoeuvre, solver=self.solver, save_interval=self.save_interval,
                        environment=self.environment)

    def __call__(self, coefficients: Coefficients) -> xr.Dataset:
        traj = self.simulate(coefficients)
        data = {}
        if self.outputs:
            idx = self.manoeuvre.output_indices(traj, self.outputs)
            for name in self.outputs:
                values, units, long_name = index_column(idx, name)
                data[name] = ("sample", values, {"units": units, "long_name": long_name})
        grid = np.asarray(self.time, dtype=float)
        if "r_deg_s" in self.series:
            run = resolve(self.environment, self.ship, coefficients)
            traj["r_rate"] = (("sample", "time"), yaw_accelerations(traj, self.ship, run.coefficients, run.wind))
        for name, values in series_on_grid(traj, self.series, grid).items():
            _, _, units, long_name = SERIES[name]
            data[name] = (("sample", "time"), values, {"units": units, "long_name": long_name})
        coords = {"sample": np.arange(coefficients.n_samples)}
        if self.series:
            coords["time"] = ("time", grid, {"units": "s", "long_name": "time since the start of the run"})
        ds = xr.Dataset(data, coords=coords)
        ds["diverged"] = ("sample", traj["diverged"].values.astype(bool), {"long_name": "simulation diverged"})
        ds["diverged_reason"] = ("sample", traj["diverged_reason"].values.astype(str))
        return ds

    def describe(self) -> dict:
        """Attributes for result files: ship, manoeuvre and its parameters."""
        attrs = {"ship": self.ship.name, "coefficient_set": self.ship.coefficient_set, "Lpp": self.ship.particulars.Lpp,
                 "U0": self.ship.particulars.U0, "environment": self.environment.describe()}
        return {**attrs, **self.manoeuvre.attrs()}


def time_grid(ship: Ship, manoeuvre: Manoeuvre, n_times: int, environment: Environment = Environment()) -> np.ndarray:
    """``n_times`` equal steps from 0 (excluded) to the end of the nominal ship's run [s] (in ``environment``)."""
    if n_times < 1:
        raise ValueError(f"a time grid needs at least one point, got n_times={n_times}")
    nominal = simulate(ship, None, manoeuvre, environment=environment, execution=Execution("numpy"))  # one run
    if bool(nominal["diverged"].values[0]):
        raise ValueError(f"the nominal {manoeuvre.key} of {ship.name} diverges: no time grid")
    end = float(nominal["time"].values[-1])
    return np.linspace(0.0, end, n_times + 1)[1:]


def manoeuvre_model(
    ship: Ship,
    manoeuvre: Manoeuvre,
    outputs: tuple[str, ...] | None = None,
    series: tuple[str, ...] | None = None,
    n_times: int = 40,
    solver: RK4 = RK4(),
    save_interval: float | None = None,
    environment: Environment = Environment(),
) -> ManoeuvreModel:
    """A :class:`ManoeuvreModel` with default outputs, its series on ``n_times`` points over the
    nominal run (found by simulating the nominal ship once, in ``environment``)."""
    available_outputs(manoeuvre)  # a manoeuvre without outputs is refused before its nominal run
    if outputs is None:
        outputs = manoeuvre.default_outputs()
        if environment.wind_speed is not None:  # no steady turn in a wind: its force turns with the heading
            outputs = tuple(o for o in outputs if o not in manoeuvre.steady_outputs)
    outputs = tuple(outputs)
    series = () if series is None else tuple(series)
    grid = time_grid(ship, manoeuvre, n_times, environment) if series else ()
    return ManoeuvreModel(ship, manoeuvre, outputs, series, tuple(grid), solver, save_interval, environment)
