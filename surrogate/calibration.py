"""Coefficients from free-running trials: fit simulated to measured runs, predict runs not fitted.

``calibrate(ship, prior, prior_std, runs, parameters)`` estimates a chosen subset of MMG
coefficients by minimising the misfit between simulated and measured heading, yaw rate and speed
over whole runs, regularised toward the captive-test estimate (the prior), and returns the
posterior by the Laplace approximation. ``predict`` propagates that posterior into runs the fit
never saw; ``run_calibration`` does both on the MARIN files and writes the calibrated set.

The simulation of a measured run replays its measured rudder (:class:`RudderReplay`: the
measured delta(t) simplified to a piecewise-linear law, replayed through the simulator's own
:class:`~mmg.manoeuvres.RudderState`), starting in straight motion at the run's approach speed
(its ``U0`` attribute) with the propeller at the model's self-propulsion point at that speed,
recomputed for every parameter sample. The measured rpm is not used: the MARIN model had its
own propeller (REFERENCE §3), not the KP458 whose K_T curve and wake the Y&Y set describe, so the
measured rpm would not hold the measured speed in the model.

Objective (parameters theta, prior mean theta_0, prior covariance P = L L^T, z = L^-1 (theta - theta_0)):

    S(z) = sum_runs sum_channels sum_i [(sim_ci(theta) - meas_ci) / s_c]^2 + |z|^2

with channels heading change (from the mean heading of the approach, :func:`approach_heading`, plus
a per-run offset estimated with the coefficients: the error of that reference, with a prior of its
standard error, marginalised out of the posterior), yaw rate r and speed U at the measured times, every
``residual_interval`` seconds. Residual scales: ``s_c^2 = sigma_c^2 tau_c``, sigma_c the channel's
residual RMS (pooled over the runs) and tau_c its integrated autocorrelation time in samples (per
run), estimated at the start and re-estimated at the optimum ``REWEIGHT_PASSES`` times, the fit
repeated each time (``reweight``; a known noise can be given instead, ``sigma``): residuals of a trajectory fit are
mostly model error, correlated over tens of seconds, and counting each as an independent
observation would make the posterior far narrower than the data can support. The minimum is
found by Levenberg-Marquardt with central finite-difference Jacobians; every perturbed parameter
set of one Jacobian, and the candidate steps of one iteration, run as one batched simulate call.

Posterior (Laplace): ``Cov(theta) = L [(J^T J + I)^-1]_zz L^T`` at the minimum, J the Jacobian of
the scaled residuals with respect to (z, heading offsets), the zz block marginalising the offsets.
The prior is the captive estimate; without a covariance from the identification, 10 % of each
value (at least 0.005) stands for it (:func:`default_prior_std`), an assumption to replace by
the identifier's ``covariance_`` where there is one. Conditioning (the known problems of identification from
trials: multicollinearity, parameter drift): ``condition_number`` of J with unit-norm columns
(data alone) and of J^T J + I (what the prior leaves), ``data_information`` (the eigenvalues of
J^T J in prior units: below 1 the prior, not the runs, decides that combination), the posterior
correlations, and ``drift`` = (posterior - prior) / prior std per parameter.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np
import pandas as pd
import xarray as xr

from mmg import coeffile
from mmg.coefficients import Coefficients
from mmg.indices import turning_indices, zigzag_indices
from mmg.manoeuvres import Manoeuvre, Turning, ZigZag
from mmg.ship import Ship
from mmg.simulate import DEFAULT_SAVE_INTERVAL, RK4, simulate

CHANNELS = ("psi", "r", "U")
CHANNEL_UNITS = {"psi": "deg", "r": "deg/s", "U": "m/s"}
DEFAULT_PARAMETERS = ("Y_v", "Y_r", "N_v", "N_r", "gamma_R_minus", "gamma_R_plus")
"""Calibrated by default: the linear hull derivatives and the flow-straightening factor on each side
(Sakamoto et al. 2019 name Y'_v and gamma_R among the key coefficients of KVLCC2's zig-zags)."""
PRIOR_RELATIVE_STD = 0.10
PRIOR_ABSOLUTE_STD = 0.005
"""Default prior standard deviation of a coefficient: 10 % of its captive value, at least 0.005 (Prime II)."""
RUDDER_TOLERANCE_DEG = 0.25
DIVERGED_PENALTY = 1e12
REWEIGHT_PASSES = 2
"""Times the residual scales are re-estimated at the current optimum and the fit repeated."""


# --- replaying a measured rudder -------------------------------------------------------------


def rudder_knots(time, delta, tolerance_deg: float = RUDDER_TOLERANCE_DEG, min_spacing: float = 0.0):
    """Knots ``(t, delta)`` of a piecewise-linear law within ``tolerance_deg`` of the samples (Ramer-Douglas-Peucker).

    ``delta`` in rad. Knots closer than ``min_spacing`` [s] are thinned (the simulator handles one
    rudder event per time step), keeping the first and last sample.
    """
    t = np.asarray(time, dtype=float)
    d = np.asarray(delta, dtype=float)
    ok = np.isfinite(t) & np.isfinite(d)
    t, d = t[ok], d[ok]
    if t.size < 2:
        raise ValueError("a rudder history needs at least two finite samples")
    tol = math.radians(tolerance_deg)
    keep = np.zeros(t.size, dtype=bool)
    keep[[0, -1]] = True
    stack = [(0, t.size - 1)]
    while stack:
        i, j = stack.pop()
        if j <= i + 1:
            continue
        seg = slice(i + 1, j)
        line = d[i] + (d[j] - d[i]) * (t[seg] - t[i]) / (t[j] - t[i])
        err = np.abs(d[seg] - line)
        k = int(np.argmax(err))
        if err[k] > tol:
            m = i + 1 + k
            keep[m] = True
            stack.extend([(i, m), (m, j)])
    idx = list(np.flatnonzero(keep))
    if min_spacing > 0:
        # thin knots closer than min_spacing: drop the one whose removal adds the least |error| x time
        def cost_without(pos):
            i, j = idx[pos - 1], idx[pos + 1]
            seg = slice(i, j + 1)
            line = d[i] + (d[j] - d[i]) * (t[seg] - t[i]) / (t[j] - t[i])
            return float(np.trapezoid(np.abs(d[seg] - line), t[seg]))

        while len(idx) > 2:
            gaps = np.diff(t[idx])
            close = np.flatnonzero(gaps < min_spacing)
            if not close.size:
                break
            g = int(close[0])
            candidates = [pos for pos in (g, g + 1) if 0 < pos < len(idx) - 1]
            if not candidates:
                break
            idx.pop(min(candidates, key=cost_without))
    idx = np.asarray(idx)
    return t[idx], d[idx]


@dataclass
class RudderReplay(Manoeuvre):
    """A measured rudder history replayed: piecewise linear through ``knot_times`` [s], ``knot_angles_deg``.

    Segment k runs from (t_k, delta_k) to (t_k+1, delta_k+1): at each knot an event points the
    simulator's :class:`~mmg.manoeuvres.RudderState` at the next knot, with its ramp rate set to
    the segment's slope (all samples share the history, so the one rate of the state serves all).
    The first segment is held at delta_0 (the state starts from rest; run the simulation with a
    large ``rudder_rate_deg_s`` so that it reaches delta_0 at once): measured runs start with the
    approach, where the rudder is steady. Knots must lie at least one time step apart
    (:func:`rudder_knots` with ``min_spacing``). ``run_attrs`` (the measured run's manoeuvre
    attributes and execute time) go into the trajectory, so its indices are computed as the
    measured run's are.
    """

    knot_times: tuple = ()
    knot_angles_deg: tuple = ()
    duration_s: float = 0.0
    default_step: float = 0.02
    run_attrs: dict = field(default_factory=dict)
    name = "replay"

    def __post_init__(self):
        t = np.asarray(self.knot_times, dtype=float)
        a = np.asarray(self.knot_angles_deg, dtype=float)
        if t.size < 1 or t.size != a.size or not np.all(np.isfinite(t)) or not np.all(np.isfinite(a)):
            raise ValueError("a rudder replay needs matching, finite knot_times and knot_angles_deg")
        if np.any(np.diff(t) <= 0):
            raise ValueError("rudder replay knot times must be strictly increasing")
        if not self.duration_s > 0:
            self.duration_s = float(t[-1])
        self._t = t
        self._a = np.radians(a)

    def initial_command_deg(self):
        return float(self.knot_angles_deg[0])

    def time_limit(self):
        return float(self.duration_s)

    def _next_knot(self, rudder):
        k = rudder.phase + 1
        return np.where(k < self._t.size, self._t[np.minimum(k, self._t.size - 1)], np.inf)

    def event(self, t, state, rudder):
        # the first segment is a hold; from knot 1 on, each knot starts the segment to the next
        return np.full(state.shape[1], t) - self._next_knot(rudder)

    def on_event(self, t_event, state, rudder, hit):
        last = self._t.size - 1
        k = np.minimum(rudder.phase + 1, last)  # the knot just reached, before steer counts it
        nxt = np.minimum(k + 1, last)
        span = self._t[nxt] - self._t[k]
        slope = np.abs(self._a[nxt] - self._a[k]) / np.where(span > 0, span, 1.0)
        rudder.steer(t_event, self._a[nxt], hit)
        # one history for every sample: the state's single rate is the segment's slope
        if hit.any() and np.max(slope[hit]) > 0:
            rudder.rate = float(np.max(slope[hit]))

    def attrs(self):
        return {**self.run_attrs, "rudder_law": "replay of a measured rudder history",
                "replay_knots": int(self._t.size)}


# The replays' RK4 steps [Lpp/U0]. A measured rudder history is followed through knots at least one
# step apart, so the step must resolve the steering gear's ramps (a 40 deg reversal lasts 2.5 s on
# the L7 model); the manoeuvres' coarse defaults (0.4, 0.3: 2.4 s, 1.8 s) do not.
REPLAY_STEP_LPP_U0 = {"turning": 0.08, "zigzag": 0.02}


def _standard_step(run_attrs: dict) -> float:
    return REPLAY_STEP_LPP_U0["turning" if run_attrs.get("manoeuvre") == "turning" else "zigzag"]


def replay_of(run: xr.Dataset, dt: float, tolerance_deg: float = RUDDER_TOLERANCE_DEG) -> RudderReplay:
    """The :class:`RudderReplay` of a measured run (sample 0), on a simulation with time step ``dt`` [s]."""
    one = run.isel(sample=0)
    t = np.asarray(one["time"].values, dtype=float)
    t = t - t[0]
    spacing = 1.01 * dt
    knots_t, knots_d = rudder_knots(t, one["delta"].values, tolerance_deg, min_spacing=spacing)
    if knots_t.size > 1 and knots_d[1] != knots_d[0]:
        # the replay holds its first segment (RudderReplay): hold one step, then ramp to the first knot
        if knots_t[1] >= 2 * spacing:
            knots_t = np.insert(knots_t, 1, spacing)
            knots_d = np.insert(knots_d, 1, knots_d[0])
        else:
            knots_d[1] = knots_d[0]
    attrs = {k: run.attrs[k] for k in ("manoeuvre", "rudder_angle_deg", "heading_angle_deg", "first_rudder")
             if k in run.attrs}
    if "execute_time" in run.attrs:
        attrs["execute_time"] = float(run.attrs["execute_time"]) - float(one["time"].values[0])
    attrs["measured_source"] = str(run.attrs.get("source", ""))
    return RudderReplay(tuple(knots_t), tuple(np.degrees(knots_d)), float(t[-1]), _standard_step(run.attrs), attrs)


# --- measured runs prepared for the fit --------------------------------------------------------


@dataclass
class PreparedRun:
    """A measured run reduced to what the fit compares: the channels at the residual times, its replay."""

    name: str
    run: xr.Dataset
    times: np.ndarray
    observed: dict
    approach_speed: float
    replay: RudderReplay
    dt: float
    heading_offset_std: float

    def standard_manoeuvre(self) -> Manoeuvre:
        """The closed-loop manoeuvre the run is an instance of (for its indices): a turn or a zig-zag."""
        a = self.run.attrs
        kind = a.get("manoeuvre")
        side = a.get("first_rudder", "starboard")
        if kind == "turning":
            angle = float(a.get("rudder_angle_deg", 35.0))
            return Turning(angle if side == "starboard" else -angle)
        if kind == "zigzag":
            return ZigZag(float(a.get("rudder_angle_deg", 20.0)), float(a.get("heading_angle_deg", 20.0)), first=side)
        raise ValueError(f"run {self.name}: no standard manoeuvre for {kind!r} (expected turning or zigzag)")


def _speed(run) -> np.ndarray:
    return np.hypot(run["u"].values, run["v"].values)


def _channels(run: xr.Dataset, heading_reference=None) -> dict:
    """heading change [deg] from ``heading_reference`` [rad] (default the first heading), yaw rate [deg/s],
    speed [m/s], over (sample, time)."""
    psi = np.asarray(run["psi"].values, dtype=float)
    ref = psi[:, :1] if heading_reference is None else np.asarray(heading_reference, dtype=float).reshape(-1, 1)
    return {"psi": np.degrees(psi - ref), "r": np.degrees(np.asarray(run["r"].values, dtype=float)),
            "U": _speed(run)}


HEADING_OFFSET_STD_DEG = 0.1
"""Prior std of a run's approach heading [deg] where the approach has fewer than 3 samples."""


def _approach_samples(run: xr.Dataset) -> np.ndarray:
    one = run.isel(sample=0)
    t = np.asarray(one["time"].values, dtype=float)
    psi = np.asarray(one["psi"].values, dtype=float)
    execute = float(run.attrs.get("execute_time", t[0]))
    before = (t <= execute) & np.isfinite(psi)
    return psi[before] if before.any() else psi[:1]


def heading_offset_std(run: xr.Dataset) -> float:
    """Standard error [deg] of :func:`approach_heading`: scatter / sqrt(n), at least 0.001 deg."""
    psi = np.degrees(_approach_samples(run))
    if psi.size < 3:
        return HEADING_OFFSET_STD_DEG
    return max(float(np.std(psi, ddof=1) / np.sqrt(psi.size)), 1e-3)


def approach_heading(run: xr.Dataset) -> float:
    """Mean measured heading [rad] from the start of the run to the execute (the first sample if no execute is known).

    The simulation starts on heading 0; measuring heading changes from one noisy sample would put
    that sample's error into every heading residual of the run.
    """
    return float(_approach_samples(run).mean())


def prepare_run(run: xr.Dataset, ship: Ship, name: str | None = None, residual_interval: float | None = None,
                tolerance_deg: float = RUDDER_TOLERANCE_DEG, max_time: float | None = None) -> PreparedRun:
    """A measured run (a trajectory Dataset, e.g. :func:`mmg.freerunning.read_marin`) prepared for :func:`calibrate`.

    ``residual_interval`` [s]: spacing of the compared samples (default 0.1 Lpp/U0, the
    simulator's save interval); ``max_time`` [s]: compare only the first part of the run.
    """
    for var in ("u", "v", "r", "psi", "delta"):
        if var not in run:
            raise ValueError(f"measured run {name or run.attrs.get('source', '')!r} lacks variable {var!r}")
    p = ship.particulars
    U_a = float(run.attrs.get("U0", np.nan))
    if not (np.isfinite(U_a) and U_a > 0):
        raise ValueError(f"measured run {name!r} needs a positive approach speed attribute 'U0' [m/s]")
    lpp = float(run.attrs.get("Lpp", p.Lpp))
    if abs(lpp / p.Lpp - 1) > 0.02:
        raise ValueError(
            f"measured run {name!r} is for Lpp {lpp:g} m but the ship has Lpp {p.Lpp:g} m: read the run at the ship's "
            "scale (MARIN files: read_marin(..., model_scale=True) for the L7 model)")
    one = run.isel(sample=[0])
    t_all = np.asarray(one["time"].values, dtype=float) - float(one["time"].values[0])
    interval = DEFAULT_SAVE_INTERVAL * p.Lpp / U_a if residual_interval is None else float(residual_interval)
    end = t_all[-1] if max_time is None else min(t_all[-1], float(max_time))
    times = np.arange(interval, end + 1e-9, interval)
    observed = {c: np.interp(times, t_all, v[0]) for c, v in _channels(one, approach_heading(run)).items()}
    dt_unit = p.Lpp / U_a
    replay = replay_of(one, _standard_step(run.attrs) * dt_unit, tolerance_deg)
    if max_time is not None:
        replay = replace(replay, duration_s=float(end))
    return PreparedRun(name or str(run.attrs.get("source", "run")), run, times, observed, U_a, replay,
                       replay.default_step * dt_unit, heading_offset_std(run))


def simulate_prepared(ship: Ship, coefficients: Coefficients, prepared: PreparedRun, **options) -> xr.Dataset:
    """The replay of ``prepared`` for every sample of ``coefficients``, from its approach speed."""
    at_speed = ship.with_particulars(U0=prepared.approach_speed)
    return simulate(at_speed, coefficients, prepared.replay, solver=RK4(prepared.dt), rudder_rate_deg_s=1e6, **options)


def simulated_channels(traj: xr.Dataset, times: np.ndarray) -> dict:
    """The compared channels of a simulated trajectory at ``times`` [s], ``{channel: (sample, time)}`` (NaN if diverged)."""
    t = np.asarray(traj["time"].values, dtype=float)
    chans = _channels(traj)
    i = np.clip(np.searchsorted(t, times, side="right") - 1, 0, t.size - 2)
    w = (times - t[i]) / (t[i + 1] - t[i])
    out = {}
    for c, v in chans.items():
        out[c] = v[:, i] * (1 - w) + v[:, i + 1] * w
        out[c][:, times > t[-1]] = np.nan
    return out


# --- the fit ----------------------------------------------------------------------------------


def integrated_autocorrelation(x: np.ndarray) -> float:
    """Integrated autocorrelation time of a residual series, in samples (1 for white noise).

    tau = 1 + 2 sum_k rho_k over the lags before the autocorrelation first drops below zero.
    """
    x = np.asarray(x, dtype=float)
    x = x[np.isfinite(x)]
    if x.size < 4:
        return 1.0
    x = x - x.mean()
    var = float(x @ x)
    if var <= 0:
        return 1.0
    f = np.fft.rfft(x, 2 * x.size)
    acf = np.fft.irfft(f * np.conj(f))[: x.size] / var
    below = np.flatnonzero(acf[1:] < 0)
    stop = below[0] + 1 if below.size else x.size
    return float(max(1.0, 1.0 + 2.0 * np.sum(acf[1:stop])))


def default_prior_std(coefficients: Coefficients, parameters, relative: float = PRIOR_RELATIVE_STD,
                      absolute: float = PRIOR_ABSOLUTE_STD) -> np.ndarray:
    """Prior standard deviations: ``relative`` x |captive value|, at least ``absolute``."""
    values = np.array([coefficients.column(n)[0] for n in parameters])
    return np.maximum(relative * np.abs(values), absolute)


@dataclass
class CalibrationResult:
    """The outcome of :func:`calibrate` (module docstring for the definitions)."""

    parameters: tuple
    prior_mean: np.ndarray
    prior_covariance: np.ndarray
    start: np.ndarray
    mean: np.ndarray
    covariance: np.ndarray
    base: Coefficients
    condition_number: float
    condition_number_regularised: float
    data_information: np.ndarray
    residuals: pd.DataFrame
    scales: dict
    cost_history: list
    iterations: int
    converged: bool
    run_names: tuple
    heading_offsets: dict = field(default_factory=dict)
    notes: list = field(default_factory=list)

    @property
    def std(self) -> pd.Series:
        return pd.Series(np.sqrt(np.diag(self.covariance)), index=list(self.parameters), name="posterior std")

    @property
    def prior_std(self) -> pd.Series:
        return pd.Series(np.sqrt(np.diag(self.prior_covariance)), index=list(self.parameters), name="prior std")

    @property
    def correlation(self) -> pd.DataFrame:
        s = np.sqrt(np.diag(self.covariance))
        return pd.DataFrame(self.covariance / np.outer(s, s), index=list(self.parameters), columns=list(self.parameters))

    @property
    def drift(self) -> pd.Series:
        """(posterior - prior) / prior std: how far the runs pulled each coefficient from the captive estimate."""
        return pd.Series((self.mean - self.prior_mean) / np.sqrt(np.diag(self.prior_covariance)),
                         index=list(self.parameters), name="drift [prior std]")

    def interval(self, level: float = 0.95) -> pd.DataFrame:
        from scipy import stats

        half = stats.norm.ppf(0.5 + level / 2) * self.std.to_numpy()
        return pd.DataFrame({"prior": self.prior_mean, "estimate": self.mean, "lower": self.mean - half,
                             "upper": self.mean + half, "std": self.std.to_numpy(),
                             "prior_std": self.prior_std.to_numpy(), "drift": self.drift.to_numpy()},
                            index=list(self.parameters))

    def coefficients(self, values: np.ndarray | None = None) -> Coefficients:
        """The full set with the calibrated parameters at their posterior mean (or at ``values``, (sample, parameter))."""
        values = self.mean[None] if values is None else np.atleast_2d(values)
        batch = self.base.repeat(values.shape[0])
        return batch.replace(**{n: values[:, i] for i, n in enumerate(self.parameters)})

    def sample(self, n: int, seed: int | None = 1) -> Coefficients:
        """``n`` posterior samples (Laplace: normal), drawn from ``numpy.random.default_rng(seed)``."""
        rng = np.random.default_rng(seed)
        return self.coefficients(rng.multivariate_normal(self.mean, self.covariance, size=n, method="cholesky"))

    def summary(self) -> dict:
        return {
            "parameters": list(self.parameters),
            "runs": list(self.run_names),
            "estimate": self.interval().round(6).to_dict(orient="index"),
            "condition_number": self.condition_number,
            "condition_number_regularised": self.condition_number_regularised,
            "data_information": [float(x) for x in self.data_information],
            "max_abs_correlation": float(np.max(np.abs(self.correlation.to_numpy() - np.eye(len(self.parameters))))
                                         if len(self.parameters) > 1 else 0.0),
            "iterations": self.iterations,
            "converged": self.converged,
            "residual_scales": self.scales,
            "heading_offsets_deg": self.heading_offsets,
            "notes": list(self.notes),
        }


class _Problem:
    """Scaled residuals of all runs as a function of the whitened unknowns, batched over them.

    A row of Z holds z (the coefficients, theta = theta_0 + L z) and then one w per run: the
    run's heading offset c = w x ``offset_std``, the error of its approach heading (nuisance
    parameters with a N(0, offset_std^2) prior, estimated with the coefficients and marginalised
    out of the posterior).
    """

    def __init__(self, ship, base, parameters, prior_mean, chol, runs, scales):
        self.ship, self.base, self.parameters = ship, base, tuple(parameters)
        self.prior_mean, self.chol, self.runs = prior_mean, chol, runs
        self.scales = scales  # {(run, channel): s}
        self.offset_std = np.array([run.heading_offset_std for run in runs])

    @property
    def n_coefficients(self) -> int:
        return len(self.parameters)

    @property
    def size(self) -> int:
        return len(self.parameters) + len(self.runs)

    def theta(self, Z: np.ndarray) -> np.ndarray:
        return self.prior_mean[None] + np.atleast_2d(Z)[:, :self.n_coefficients] @ self.chol.T

    def offsets(self, Z: np.ndarray) -> np.ndarray:
        """Heading offsets [deg] of the runs, (sample, run)."""
        return np.atleast_2d(Z)[:, self.n_coefficients:] * self.offset_std[None]

    def raw(self, Z: np.ndarray) -> list[dict]:
        """Per run, ``{channel: (sample, time) simulated - measured}`` for every row of Z."""
        Z = np.atleast_2d(Z)
        theta, offsets = self.theta(Z), self.offsets(Z)
        batch = self.base.repeat(theta.shape[0]).replace(**{n: theta[:, i] for i, n in enumerate(self.parameters)})
        out = []
        for j, run in enumerate(self.runs):
            traj = simulate_prepared(self.ship, batch, run)
            sim = simulated_channels(traj, run.times)
            bad = np.asarray(traj["diverged"].values, dtype=bool)
            res = {}
            for c in CHANNELS:
                r = sim[c] - run.observed[c][None]
                if c == "psi":
                    r = r + offsets[:, j:j + 1]
                r[bad] = np.nan
                res[c] = r
            out.append(res)
        return out

    def scaled(self, raw: list[dict]) -> np.ndarray:
        """(sample, residual) scaled data residuals, NaN where a sample diverged."""
        parts = [raw_run[c] / self.scales[(run.name, c)] for run, raw_run in zip(self.runs, raw) for c in CHANNELS]
        return np.concatenate(parts, axis=1)

    def cost(self, Z: np.ndarray, scaled: np.ndarray) -> np.ndarray:
        data = np.sum(scaled**2, axis=1)
        data = np.where(np.all(np.isfinite(scaled), axis=1), data, DIVERGED_PENALTY)
        return data + np.sum(np.atleast_2d(Z) ** 2, axis=1)

    def jacobian(self, z: np.ndarray, step: float) -> tuple[np.ndarray, np.ndarray]:
        """Scaled residuals at z and their Jacobian: central differences in the coefficients (one
        batched simulation per measured run), exact in the heading offsets."""
        p = self.n_coefficients
        Z = np.vstack([z, z + step * np.eye(self.size)[:p], z - step * np.eye(self.size)[:p]])
        e = self.scaled(self.raw(Z))
        J = np.zeros((e.shape[1], self.size))
        J[:, :p] = ((e[1:p + 1] - e[p + 1:]) / (2 * step)).T
        start = 0
        for j, run in enumerate(self.runs):
            for c in CHANNELS:
                n = run.times.size
                if c == "psi":
                    J[start:start + n, p + j] = self.offset_std[j] / self.scales[(run.name, c)]
                start += n
        return e[0], J


def _residual_scales(problem: _Problem, z: np.ndarray) -> dict:
    """s_c = sigma_c sqrt(tau_c): channel RMS pooled over the runs, autocorrelation time per run (module docstring)."""
    raw = problem.raw(z[None])
    scales = {}
    for c in CHANNELS:
        parts = [res[c][0] for res in raw]
        pooled = np.concatenate(parts)
        if not np.all(np.isfinite(pooled)):
            raise ValueError("the simulation diverged at the calibration's current point; start nearer the prior")
        rms = max(float(np.sqrt(np.mean(pooled**2))), 1e-9)
        for run, part in zip(problem.runs, parts):
            scales[(run.name, c)] = rms * math.sqrt(integrated_autocorrelation(part))
    return scales


def _condition(M: np.ndarray) -> float:
    s = np.linalg.svd(M, compute_uv=False)
    return float(s[0] / s[-1]) if s.size and s[-1] > 0 else float("inf")


def calibrate(
    ship: Ship,
    prior: Coefficients | None,
    prior_uncertainty,
    runs,
    parameters=DEFAULT_PARAMETERS,
    *,
    start: dict | None = None,
    residual_interval: float | None = None,
    max_time: float | None = None,
    sigma: dict | None = None,
    reweight: bool = True,
    max_iterations: int = 25,
    fd_step: float = 1e-3,
    tolerance: float = 1e-3,
    names=None,
) -> CalibrationResult:
    """Estimate ``parameters`` from measured ``runs`` (trajectory Datasets), regularised toward ``prior``.

    ``prior``: the captive-test set (None: the ship's); ``prior_uncertainty``: standard deviations
    (a number: relative to the prior values, see :func:`default_prior_std`; an array over
    ``parameters``; or a ``{name: std}`` mapping) or a covariance matrix (parameter x parameter);
    ``start``: where the search starts (``{name: value}``; default the prior mean); ``sigma``:
    known residual scales ``{channel: value}`` (deg, deg/s, m/s), e.g. a known measurement noise,
    held fixed; default: estimated from the residuals at the start and re-estimated at the optimum
    ``REWEIGHT_PASSES`` times with ``reweight`` (module docstring). ``tolerance``: stop when the
    Gauss-Newton decrement (the cost still to gain; a change of 1 is the posterior's scale) is
    below it. ``max_time`` [s] compares only the first part of each run. Runs must be at the ship's
    scale (:mod:`mmg.freerunning`); ``names`` label them. Returns a :class:`CalibrationResult`.
    """
    base = ship.coefficients if prior is None else prior
    if base.n_samples != 1:
        raise ValueError("the prior must be one coefficient set (a batch of one)")
    parameters = tuple(parameters)
    if not parameters:
        raise ValueError("calibrate needs at least one parameter to estimate")
    missing = [n for n in parameters if n not in base]
    if missing:
        raise ValueError(f"parameters {missing} are not in the prior set (it has: {', '.join(base.names)})")
    prior_mean = np.array([base.column(n)[0] for n in parameters])
    cov = _prior_covariance(base, parameters, prior_uncertainty)
    chol = np.linalg.cholesky(cov)
    runs = list(runs)
    if not runs:
        raise ValueError("calibrate needs at least one measured run")
    names = list(names) if names is not None else [str(r.attrs.get("source", f"run {i}")) for i, r in enumerate(runs)]
    prepared = [prepare_run(r, ship, n, residual_interval, max_time=max_time) for r, n in zip(runs, names)]
    scales = {(run.name, c): 1.0 for run in prepared for c in CHANNELS}
    problem = _Problem(ship, base, parameters, prior_mean, chol, prepared, scales)

    z = np.zeros(problem.size)
    if start is not None:
        theta0 = prior_mean.copy()
        for n, v in start.items():
            theta0[parameters.index(n)] = float(v)
        z[:len(parameters)] = np.linalg.solve(chol, theta0 - prior_mean)
    start_z = z.copy()
    start_theta = problem.theta(z)[0]
    if sigma is not None:
        problem.scales = {(run.name, c): float(sigma[c]) for run in prepared for c in CHANNELS}
    else:
        problem.scales = _residual_scales(problem, z)
    history, notes = [], []
    iterations, converged = 0, False
    passes = 1 + (REWEIGHT_PASSES if reweight and sigma is None else 0)
    for pass_ in range(passes):
        if pass_ > 0:
            problem.scales = _residual_scales(problem, z)
        z, e, J, it, converged, hist = _levenberg_marquardt(problem, z, max_iterations, fd_step, tolerance)
        iterations += it
        history.extend(hist)
    scales = problem.scales
    theta = problem.theta(z)[0]
    p = len(parameters)
    full = np.linalg.inv(J.T @ J + np.eye(problem.size))
    # marginal over the heading offsets: the coefficient block of the full inverse
    post = chol @ full[:p, :p] @ chol.T
    Jc = J[:, :p]
    norms = np.linalg.norm(Jc, axis=0)
    cond = _condition(Jc / np.where(norms > 0, norms, 1.0)) if Jc.size else float("inf")
    # data information on the coefficients once the offsets are accounted for (Schur complement)
    H = np.linalg.inv(full[:p, :p]) - np.eye(p)
    info = np.sort(np.linalg.eigvalsh(0.5 * (H + H.T)))[::-1]
    if not converged:
        notes.append(f"Levenberg-Marquardt stopped after {iterations} iterations without meeting the tolerance {tolerance}")
    residuals = _residual_table(problem, prepared, start_z, z)
    offsets = {run.name: float(c) for run, c in zip(prepared, problem.offsets(z)[0])}
    scale_table = {f"{run.name}:{c}": float(scales[(run.name, c)]) for run in prepared for c in CHANNELS}
    return CalibrationResult(
        parameters=parameters, prior_mean=prior_mean, prior_covariance=cov, start=start_theta, mean=theta,
        covariance=post, base=base, condition_number=cond, condition_number_regularised=_condition(H + np.eye(p)),
        data_information=info, residuals=residuals, scales=scale_table, cost_history=history,
        iterations=iterations, converged=converged, run_names=tuple(run.name for run in prepared),
        heading_offsets=offsets, notes=notes)


def _prior_covariance(base: Coefficients, parameters, uncertainty) -> np.ndarray:
    p = len(parameters)
    if uncertainty is None:
        return np.diag(default_prior_std(base, parameters) ** 2)
    if isinstance(uncertainty, dict):
        missing = [n for n in parameters if n not in uncertainty]
        if missing:
            raise ValueError(f"prior uncertainty missing for {missing}")
        std = np.array([float(uncertainty[n]) for n in parameters])
        cov = np.diag(std**2)
    elif isinstance(uncertainty, pd.DataFrame):
        cov = uncertainty.loc[list(parameters), list(parameters)].to_numpy(dtype=float)
    else:
        arr = np.asarray(uncertainty, dtype=float)
        if arr.ndim == 0:
            cov = np.diag(default_prior_std(base, parameters, relative=float(arr)) ** 2)
        elif arr.shape == (p,):
            cov = np.diag(arr**2)
        elif arr.shape == (p, p):
            cov = arr
        else:
            raise ValueError(f"prior uncertainty must be a number, {p} standard deviations or a {p}x{p} covariance, "
                             f"got shape {arr.shape}")
    if not np.all(np.isfinite(cov)) or np.any(np.linalg.eigvalsh(0.5 * (cov + cov.T)) <= 0):
        raise ValueError("the prior covariance must be finite and positive definite (every prior std > 0)")
    return 0.5 * (cov + cov.T)


def _levenberg_marquardt(problem: _Problem, z, max_iterations, fd_step, tolerance):
    lam = 1e-3
    e, J = problem.jacobian(z, fd_step)
    if not np.all(np.isfinite(e)):
        raise ValueError("the simulation diverged at the starting point of the calibration; start nearer the prior")
    cost = float(e @ e + z @ z)
    history = [cost]
    converged = False
    it = 0
    steps = np.array([1.0, 0.5, 0.25, 0.1])
    for it in range(1, max_iterations + 1):
        g = J.T @ e + z
        H = J.T @ J + np.eye(z.size)
        improved = False
        for _ in range(6):
            dz = -np.linalg.solve(H + lam * np.diag(np.diag(H)), g)
            trial = z[None] + steps[:, None] * dz[None]
            costs = problem.cost(trial, problem.scaled(problem.raw(trial)))
            k = int(np.argmin(costs))
            if costs[k] < cost:
                improved = True
                break
            lam *= 10.0
        if not improved:
            converged = True  # no descent direction left at this damping: a (local) minimum
            break
        z_new, new_cost = trial[k], float(costs[k])
        lam = max(lam / (10.0 if k == 0 else 3.0), 1e-7)
        z, cost = z_new, new_cost
        e, J = problem.jacobian(z, fd_step)
        cost = float(e @ e + z @ z)
        history.append(cost)
        g = J.T @ e + z
        # Gauss-Newton decrement: the cost still to gain; the posterior's own scale is a change of 1
        if float(g @ np.linalg.solve(J.T @ J + np.eye(z.size), g)) < tolerance:
            converged = True
            break
    return z, e, J, it, converged, history


def _residual_table(problem: _Problem, runs, start: np.ndarray, z: np.ndarray) -> pd.DataFrame:
    raw = problem.raw(np.vstack([start, z]))
    rows = []
    for run, res in zip(runs, raw):
        for c in CHANNELS:
            rows.append({"run": run.name, "channel": c, "units": CHANNEL_UNITS[c],
                         "rms_start": float(np.sqrt(np.nanmean(res[c][0] ** 2))),
                         "rms_calibrated": float(np.sqrt(np.nanmean(res[c][1] ** 2))),
                         "scale": float(problem.scales[(run.name, c)]),
                         "n": int(run.times.size)})
    return pd.DataFrame(rows)


# --- prediction of runs the fit never saw -----------------------------------------------------

INDEX_NAMES = {
    "turning": ("advance_lpp", "transfer_lpp", "tactical_diameter_lpp", "steady_turning_diameter_lpp"),
    "zigzag": ("overshoot_1_deg", "overshoot_2_deg", "overshoot_3_deg"),
}


def _index_values(ix: xr.Dataset, kind: str) -> dict[str, np.ndarray]:
    if kind == "turning":
        return {n: np.asarray(ix[n].values, dtype=float) for n in INDEX_NAMES["turning"]}
    over = np.asarray(ix["overshoot_deg"].values, dtype=float)
    return {n: (over[:, k] if over.shape[1] > k else np.full(over.shape[0], np.nan))
            for k, n in enumerate(INDEX_NAMES["zigzag"])}


def _indices_of(traj: xr.Dataset, kind: str) -> dict[str, np.ndarray]:
    ix = turning_indices(traj) if kind == "turning" else zigzag_indices(traj)
    return _index_values(ix, kind)


@dataclass
class Prediction:
    """One measured run predicted with the prior set, the calibrated set and posterior samples.

    ``channels``: per channel (``psi``, ``r``, ``U``) the measured values, the replays with the
    prior and the calibrated set and the ``level`` band of the posterior samples, at ``times``
    [s]; ``coverage``: the fraction of times at which the measured value lies in the band;
    ``indices``: one row per index of the closed-loop manoeuvre (measured, prior, calibrated,
    band, errors, inside, ``worse``: calibration moved it away from the measured value), with
    the same index of the replays (``replay_prior``, ``replay_calibrated``: the ship's answer to
    the measured rudder, free of how the trial's helmsman or autopilot timed the reversals).
    """

    name: str
    kind: str
    times: np.ndarray
    channels: dict
    coverage: dict
    indices: pd.DataFrame
    n_samples: int
    n_diverged: int

    def to_dict(self) -> dict:
        return {
            "run": self.name, "manoeuvre": self.kind, "n_samples": self.n_samples, "n_diverged": self.n_diverged,
            "band_coverage": {c: float(v) for c, v in self.coverage.items()},
            "replay_rms": {c: {"prior": float(np.sqrt(np.nanmean((ch["prior"] - ch["measured"]) ** 2))),
                               "calibrated": float(np.sqrt(np.nanmean((ch["calibrated"] - ch["measured"]) ** 2)))}
                           for c, ch in self.channels.items()},
            "indices": self.indices.reset_index().to_dict(orient="records"),
        }


def predict(ship: Ship, result: CalibrationResult, runs, names=None, n_samples: int = 200, seed: int | None = 1,
            level: float = 0.95) -> list[Prediction]:
    """Predict measured ``runs`` with the prior set, the calibrated set and ``n_samples`` posterior samples.

    Two predictions of each run: the replay of its measured rudder (heading, yaw rate and speed
    over time, compared sample by sample) and its closed-loop manoeuvre (a 35 deg turn or a zig-zag
    as the standard defines it, at the run's approach speed) for the indices.
    """
    runs = list(runs)
    names = list(names) if names is not None else [str(r.attrs.get("source", f"run {i}")) for i, r in enumerate(runs)]
    batch = Coefficients.concat([result.base, result.coefficients(), result.sample(n_samples, seed)])
    q = (1.0 - level) / 2.0
    out = []
    for run, name in zip(runs, names):
        prepared = prepare_run(run, ship, name)
        kind = str(run.attrs.get("manoeuvre"))
        traj = simulate_prepared(ship, batch, prepared)
        sim = simulated_channels(traj, prepared.times)
        channels, coverage = {}, {}
        for c in CHANNELS:
            s = sim[c][2:]
            lo, hi = np.nanquantile(s, q, axis=0), np.nanquantile(s, 1 - q, axis=0)
            meas = prepared.observed[c]
            channels[c] = {"measured": meas, "prior": sim[c][0], "calibrated": sim[c][1], "lower": lo, "upper": hi}
            coverage[c] = float(np.mean((meas >= lo) & (meas <= hi)))
        at_speed = ship.with_particulars(U0=prepared.approach_speed)
        closed = simulate(at_speed, batch, prepared.standard_manoeuvre())
        predicted = _indices_of(closed, kind)
        measured = _index_values(turning_indices(run) if kind == "turning" else zigzag_indices(run), kind)
        replayed = _indices_of(traj.isel(sample=[0, 1]), kind)
        rows = []
        for n in INDEX_NAMES[kind]:
            v = predicted[n]
            m = float(measured[n][0])
            with np.errstate(all="ignore"):
                lo, hi = float(np.nanquantile(v[2:], q)), float(np.nanquantile(v[2:], 1 - q))
            rows.append({"index": n, "measured": m, "prior": float(v[0]), "calibrated": float(v[1]),
                         "lower": lo, "upper": hi, "error_prior": float(v[0] - m), "error_calibrated": float(v[1] - m),
                         "inside": bool(lo <= m <= hi) if np.isfinite(m) else False,
                         "worse": bool(abs(v[1] - m) > abs(v[0] - m)),
                         "replay_prior": float(replayed[n][0]), "replay_calibrated": float(replayed[n][1])})
        diverged = int(np.sum(np.asarray(traj["diverged"].values[2:])) + np.sum(np.asarray(closed["diverged"].values[2:])))
        out.append(Prediction(name, kind, prepared.times, channels, coverage, pd.DataFrame(rows).set_index("index"),
                              n_samples, diverged))
    return out


# --- the calibrated set on disk, and the report the command line prints ------------------------


def write_calibrated_set(path, result: CalibrationResult, *, name: str, description: str, prior_set: str,
                         fit_runs, seed: int | None, ship: str | None = None) -> Path:
    """Write the calibrated set as a coefficient file (:mod:`mmg.coeffile`), atomically.

    The Laplace posterior over the calibrated parameters is the file's ``[covariance]`` (so
    ``mmguq montecarlo --from`` samples it); ``[calibration]`` records the runs, the prior and the
    conditioning.
    """
    std = result.std
    calibrated = set(result.parameters)
    runs = ", ".join(fit_runs)
    sources = {}
    for n in result.coefficients().names:
        if n in calibrated:
            sources[n] = (f"calibrated on free-running runs {runs} (Laplace posterior std {std[n]:.4g}); prior "
                          f"{prior_set} {result.prior_mean[result.parameters.index(n)]:.6g} +- {result.prior_std[n]:.4g}")
        else:
            sources[n] = f"prior: {prior_set}"
    corr = result.correlation
    calibration = {
        "fit_runs": list(fit_runs), "parameters": list(result.parameters), "prior_set": prior_set,
        "seed": -1 if seed is None else int(seed), "condition_number": float(result.condition_number),
        "condition_number_regularised": float(result.condition_number_regularised), "converged": bool(result.converged),
        "posterior_std": {n: float(std[n]) for n in result.parameters},
        "prior_std": {n: float(result.prior_std[n]) for n in result.parameters},
        "correlation": {n: [float(x) for x in corr.loc[n]] for n in result.parameters},
    }
    cf = coeffile.CoefficientFile(
        coefficients=result.coefficients(), name=name, description=description, ship=ship, sources=sources,
        status={n: "calibrated" if n in calibrated else "prior" for n in sources},
        std={n: float(std[n]) for n in result.parameters},
        covariance=(tuple(result.parameters), np.asarray(result.covariance)), tables={"calibration": calibration})
    return coeffile.write(path, cf)


def read_runs(directory, names, ship: Ship) -> list[xr.Dataset]:
    """Measured runs by name or file from ``directory``, at the ship's scale (:func:`mmg.freerunning.read_run_for`)."""
    from mmg.freerunning import read_run_for

    return [read_run_for(name, ship.particulars.Lpp, [directory]) for name in names]


def run_calibration(free_running_dir, fit_runs, predict_runs, parameters=None, out=None, seed: int | None = 1, *,
                    ship: str | Ship = "kvlcc2-l7", prior_std=None, n_samples: int = 200, verbose: bool = False) -> dict:
    """Calibrate on ``fit_runs``, predict ``predict_runs``; write the calibrated set to ``out`` (TOML); return the report.

    The MARIN runs are model tests (model 1:45.714, Lpp 7.0 m) Froude-scaled to full scale in the
    files; they are read back at model scale and simulated with the KVLCC2 L7 model and the Y&Y set,
    whose coefficients were measured on a model of the same size (``ship``: another ship name or
    :class:`~mmg.Ship`). The prior is the ship's captive set with ``prior_std`` (default
    :func:`default_prior_std`); the report holds the estimate and its conditioning, the fit's
    residuals, and for every run (fitted and predicted) the indices before (captive set) and after
    calibration against the measured ones, whether the measured values lie inside the predicted
    95 % bands, and ``worse``: the indices calibration made worse.
    """
    from mmg.datasets import load_ship

    ship = load_ship(ship) if isinstance(ship, str) else ship
    parameters = tuple(DEFAULT_PARAMETERS if parameters is None else parameters)
    fit_runs, predict_runs = list(fit_runs), list(predict_runs)
    fitted = read_runs(free_running_dir, fit_runs, ship)
    result = calibrate(ship, None, prior_std, fitted, parameters, names=fit_runs)
    predicted = read_runs(free_running_dir, predict_runs, ship) if predict_runs else []
    preds = predict(ship, result, fitted + predicted, fit_runs + predict_runs, n_samples=n_samples, seed=seed)
    report = {
        "ship": ship.name, "prior_set": ship.coefficient_set, "fit_runs": fit_runs, "predict_runs": predict_runs,
        "seed": seed, "calibration": result.summary(),
        "residuals": result.residuals.to_dict(orient="records"),
        "fitted": [p.to_dict() for p in preds[:len(fit_runs)]],
        "predicted": [p.to_dict() for p in preds[len(fit_runs):]],
    }
    worse = [f"{p.name}: {i}" for p in preds[len(fit_runs):] for i, row in p.indices.iterrows() if row["worse"]]
    report["worse"] = worse
    report["notes"] = list(result.notes) + [
        "replays start in straight motion at each run's approach speed with the model's self-propulsion rps there; "
        "the MARIN model had another propeller than the KP458 of the Y&Y set (REFERENCE §3)",
        "bands: posterior parameter uncertainty only (Laplace), no model-form or measurement error added",
    ]
    if worse:
        report["notes"].append("calibration made these predicted indices worse than the captive set: " + "; ".join(worse))
    if out is not None:
        path = write_calibrated_set(
            out, result, name=f"{ship.name}-calibrated", prior_set=ship.coefficient_set, fit_runs=fit_runs, seed=seed,
            ship=ship.name,
            description=(f"{ship.coefficient_set} with {', '.join(parameters)} calibrated on free-running runs "
                         f"{', '.join(fit_runs)} ({free_running_dir})"))
        report["out"] = str(path)
    report = _json_safe(report)
    if verbose:
        print(format_report(report))
    return report


def _json_safe(obj):
    """``obj`` with numpy scalars made Python numbers and non-finite floats made None (strict JSON)."""
    if isinstance(obj, dict):
        return {str(k): _json_safe(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_json_safe(v) for v in obj]
    if isinstance(obj, (bool, np.bool_)):
        return bool(obj)
    if isinstance(obj, (int, np.integer)):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        return float(obj) if math.isfinite(obj) else None
    return obj


def _fmt(value, spec: str = ".3f") -> str:
    return "-" if value is None or (isinstance(value, float) and not math.isfinite(value)) else format(value, spec)


def format_report(report: dict) -> str:
    """The report of :func:`run_calibration` as Markdown-ish text (tables of estimates and indices)."""
    cal = report["calibration"]
    lines = [f"# Calibration of {report['ship']} ({report['prior_set']}) on {', '.join(report['fit_runs'])}", "",
             "| parameter | prior | estimate | 95 % interval | posterior std / prior std | drift [prior std] |",
             "|---|---|---|---|---|---|"]
    for n, row in cal["estimate"].items():
        lines.append(f"| {n} | {_fmt(row['prior'], '.4g')} | {_fmt(row['estimate'], '.4g')} | "
                     f"[{_fmt(row['lower'], '.4g')}, {_fmt(row['upper'], '.4g')}] | "
                     f"{_fmt(row['std'] / row['prior_std'], '.2f')} | {_fmt(row['drift'], '+.2f')} |")
    lines += ["", f"condition number (data, unit columns) {_fmt(cal['condition_number'], '.3g')}; regularised Hessian "
                  f"{_fmt(cal['condition_number_regularised'], '.3g')}; data information eigenvalues "
                  + ", ".join(_fmt(x, ".3g") for x in cal["data_information"])
              + f"; largest |correlation| {_fmt(cal['max_abs_correlation'], '.2f')}; converged: {cal['converged']}"]
    for title, preds in (("Fitted runs", report["fitted"]), ("Predicted runs", report["predicted"])):
        if not preds:
            continue
        lines += ["", f"## {title}", "",
                  "Closed loop: the standard manoeuvre simulated with its own rudder law (a zig-zag reverses when the "
                  "simulated heading reaches b). Open-loop replay: the measured rudder history played back, so the "
                  "reversals come when the measured ship's did; the two disagree wherever the simulated heading drifts "
                  "from the measured one, and only the closed-loop column compares with the measured index as a "
                  "prediction would.", "",
                  "| run | index | measured | captive (closed loop) | calibrated | 95 % band | inside | worse "
                  "| open-loop replay: captive -> calibrated |",
                  "|---|---|---|---|---|---|---|---|---|"]
        for p in preds:
            for row in p["indices"]:
                lines.append(f"| {p['run']} | {row['index']} | {_fmt(row['measured'])} | {_fmt(row['prior'])} | "
                             f"{_fmt(row['calibrated'])} | [{_fmt(row['lower'])}, {_fmt(row['upper'])}] | "
                             f"{'yes' if row['inside'] else 'no'} | {'WORSE' if row['worse'] else ''} | "
                             f"{_fmt(row['replay_prior'])} -> {_fmt(row['replay_calibrated'])} |")
        lines += ["", "| run | band coverage psi / r / U | replay RMS psi [deg] captive -> calibrated |", "|---|---|---|"]
        for p in preds:
            cov = p["band_coverage"]
            rms = p["replay_rms"]["psi"]
            lines.append(f"| {p['run']} | {_fmt(cov['psi'], '.2f')} / {_fmt(cov['r'], '.2f')} / {_fmt(cov['U'], '.2f')} | "
                         f"{_fmt(rms['prior'], '.2f')} -> {_fmt(rms['calibrated'], '.2f')} |")
    if report.get("notes"):
        lines += ["", "Notes:"] + [f"- {n}" for n in report["notes"]]
    return "\n".join(lines)
