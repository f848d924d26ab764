"""Coefficients from free-running trials by replaying their rudder: the fit and its posterior.

``calibrate(ship, prior, prior_std, runs, parameters)`` estimates a chosen subset of MMG
coefficients by minimising the misfit between simulated and measured heading, yaw rate and speed
over whole runs (:mod:`surrogate.replay_runs`), regularised toward the captive-test estimate (the
prior), and returns the posterior by the Laplace approximation.

Objective (parameters theta, prior mean theta_0, prior covariance P = L L^T, z = L^-1 (theta - theta_0)):

    S(z) = sum_runs sum_channels sum_i [(sim_ci(theta) - meas_ci) / s_c]^2 + |z|^2

with channels heading change (from the mean heading of the approach, :func:`~surrogate.replay_runs.approach_heading`, plus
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
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from mmg.coefficients import Coefficients
from mmg.ship import Ship
from surrogate.replay_runs import CHANNEL_UNITS, CHANNELS, prepare_run, simulate_prepared, simulated_channels

DEFAULT_PARAMETERS = ("Y_v", "Y_r", "N_v", "N_r", "gamma_R_minus", "gamma_R_plus")
"""Calibrated by default: the linear hull derivatives and the flow-straightening factor on each side
(Sakamoto et al. 2019 name Y'_v and gamma_R among the key coefficients of KVLCC2's zig-zags)."""
PRIOR_RELATIVE_STD = 0.10
PRIOR_ABSOLUTE_STD = 0.005
"""Default prior standard deviation of a coefficient: 10 % of its captive value, at least 0.005 (Prime II)."""
DIVERGED_PENALTY = 1e12
REWEIGHT_PASSES = 2
"""Times the residual scales are re-estimated at the current optimum and the fit repeated."""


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
    problem.scales = ({(run.name, c): float(sigma[c]) for run in prepared for c in CHANNELS} if sigma is not None
                      else _residual_scales(problem, z))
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
    return pd.DataFrame([{"run": run.name, "channel": c, "units": CHANNEL_UNITS[c],
                          "rms_start": float(np.sqrt(np.nanmean(res[c][0] ** 2))),
                          "rms_calibrated": float(np.sqrt(np.nanmean(res[c][1] ** 2))),
                          "scale": float(problem.scales[(run.name, c)]),
                          "n": int(run.times.size)} for run, res in zip(runs, raw) for c in CHANNELS])
