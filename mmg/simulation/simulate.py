"""The batched simulator: ``simulate(ship, coefficients, manoeuvre, solver=RK4(), execution=Execution())``.

The composer checks the ship, the coefficient batch, the manoeuvre and the solver, builds the
:data:`~mmg.simulation.problem.Problem` and gives it to the solver (:class:`~mmg.simulation.rk4.RK4`, or the
reference :class:`~mmg.simulation.adaptive.Adaptive`), which returns the trajectory. :class:`Execution` says where
RK4's steps run (:mod:`mmg.simulation.backends`): numpy (the reference), Numba on all cores (the default when Numba
is installed) or torch (CPU or CUDA).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from mmg.coefficients import Coefficients
from mmg.environment import Environment
from mmg.manoeuvres.base import Manoeuvre
from mmg.manoeuvres.turning import Turning
from mmg.model.forces import mmg_forces, self_propulsion_rps, with_neutral_trim
from mmg.ship import Ship
from mmg.simulation.environment_terms import resolve, trajectory_terms
from mmg.simulation.numba_backend import KERNELS
from mmg.simulation.problem import Problem
from mmg.simulation.rk4 import RK4

# Default save interval in units of Lpp/U0 (the RK4 step is the manoeuvre's ``default_step``).
DEFAULT_SAVE_INTERVAL = 0.1


def _as_batch(ship: Ship, coefficients) -> Coefficients:
    if coefficients is None:
        return ship.coefficients
    if isinstance(coefficients, Coefficients):
        return coefficients
    raise TypeError(f"coefficients must be an mmg.Coefficients batch or None, got {type(coefficients).__name__}")


@dataclass(frozen=True)
class Execution:
    """Where the RK4 steps run (the trajectories do not depend on it, to rounding): ``backend`` of
    :mod:`mmg.simulation.backends` (``"auto"``, ``"numpy"``, ``"numba"``, ``"torch"``); ``threads``: shares of at least
    :data:`~mmg.simulation.rk4.MIN_SHARE` samples on their own threads (default: Numba
    :func:`mmg.simulation.backends.default_threads`, one for numpy and torch); ``device``: torch's (default CUDA when
    available, else CPU); ``numba_kernel``: the Numba backend's kernel, ``"block"`` (the samples in blocks LLVM
    vectorises, the default) or ``"scalar"`` (one sample per iteration, its baseline)."""

    backend: str = "auto"
    threads: int | None = None
    device: object = None
    numba_kernel: str = "block"

    def __post_init__(self):
        from mmg.simulation.backends import BACKENDS

        if self.backend not in ("auto",) + BACKENDS:
            raise ValueError(f"Execution: unknown backend {self.backend!r} (choose one of: auto, {', '.join(BACKENDS)})")
        if self.numba_kernel not in KERNELS:
            raise ValueError(f"Execution: numba_kernel must be one of {', '.join(KERNELS)}, got {self.numba_kernel!r}")
        if self.numba_kernel != KERNELS[0] and self.backend not in ("numba", "auto"):
            raise ValueError(f"Execution: numba_kernel={self.numba_kernel!r} applies to the numba backend, not to "
                             f"backend={self.backend!r}")
        if self.threads is not None and (isinstance(self.threads, bool) or not isinstance(self.threads, int)
                                         or self.threads < 1):
            raise ValueError(f"Execution: threads must be a whole number of threads, at least 1 (None: the default), "
                             f"got {self.threads!r}")
        if self.device is not None:
            if self.backend != "torch":
                raise ValueError(f"Execution: device={self.device!r} applies to the torch backend; give "
                                 f"backend='torch' with it (backend={self.backend!r} runs on the CPU)")
            from mmg.simulation.torch_backend import torch_available, torch_device

            if torch_available():
                torch_device(self.device)


def _sample_rps(p, coef: Coefficients, n_P, external_X=0.0) -> np.ndarray:
    """Each sample's propeller revolutions [1/s]: ``n_P`` where given, else its self-propulsion point at U0 (with the
    wind's surge force ``external_X`` [N] on the approach course)."""
    if n_P is None:
        # a sample without a self-propulsion point (NaN R0, t_P >= 1, ...) is flagged, not fatal
        n_P = self_propulsion_rps(p, coef.columns(), external_X=external_X)
        return np.where(np.isfinite(n_P) & (n_P > 0), n_P, np.nan)
    n_P = np.broadcast_to(np.asarray(n_P, dtype=float), (coef.n_samples,)).copy()
    bad = ~(np.isfinite(n_P) & (n_P > 0))
    if bad.any():
        raise ValueError(f"n_P (propeller revolutions) must be a positive number of 1/s, got {n_P[bad][0]!r}")
    return n_P


def _check_arguments(ship, manoeuvre, solver, execution) -> None:
    """One-line errors for arguments of the wrong kind, before any work."""
    if not isinstance(ship, Ship):
        raise TypeError(f"ship must be an mmg.Ship (mmg.load_ship('kvlcc2-l7')), got {type(ship).__name__}")
    if manoeuvre is not None and not isinstance(manoeuvre, Manoeuvre):
        raise TypeError(f"manoeuvre must be an mmg.manoeuvres.base.Manoeuvre (Turning(35), ZigZag(20, 20), ...), "
                        f"got {manoeuvre!r}")
    if not callable(getattr(solver, "solve", None)):
        raise TypeError(f"solver must be mmg.RK4(step) or mmg.Adaptive(rtol, atol), got {solver!r}")
    if not isinstance(execution, Execution):
        raise TypeError(f"execution must be an mmg.Execution(backend, threads, device), got {execution!r}")


def simulate(
    ship: Ship,
    coefficients: Coefficients | None = None,
    manoeuvre: Manoeuvre | None = None,
    *,
    solver=RK4(),
    save_interval: float | None = None,
    n_P: float | np.ndarray | None = None,
    rudder_rate_deg_s: float | None = None,
    force_model=mmg_forces,
    speed_floor: float | None = None,
    yaw_rate_limit: float = 3.0,
    time_limit: float | None = None,
    progress=None,
    execution: Execution = Execution(),
    environment: Environment = Environment(),
):
    """Simulate ``manoeuvre`` for every coefficient sample; returns an ``xarray.Dataset`` (sample, time).

    ``solver``: :class:`RK4` (the default, ``RK4()``: the manoeuvre's step) or the adaptive reference
    :class:`mmg.simulation.adaptive.Adaptive` (one sample). The trajectory is saved every ``save_interval`` [s]
    (default ``DEFAULT_SAVE_INTERVAL * Lpp / U0``; RK4 rounds it to whole steps). ``n_P`` [1/s]
    defaults to each sample's self-propulsion point at U0 (the ahead revolutions: a manoeuvre's engine order, the
    stopping test's, takes them astern, :meth:`Manoeuvre.engine_order`). A sample is flagged when its state stops
    being finite, its speed falls below ``speed_floor * U0`` (default: the manoeuvre's ``speed_floor``, 0.05; 0 for
    a stopping test, which brings the ship to rest), or its yaw rate exceeds ``yaw_rate_limit * U0 / Lpp``.
    ``progress`` is called as ``progress(fraction)``. ``execution``: where RK4 runs (:class:`Execution`; the
    result does not depend on it). ``environment``: wind, current and depth (:class:`mmg.environment.Environment`;
    default calm deep water, every result as without it); in it u, v are relative to the water, x, y earth-fixed,
    and the default ``n_P`` holds U0 through the water on the approach course against the wind's surge force.
    """
    _check_arguments(ship, manoeuvre, solver, execution)
    p = ship.particulars
    batch = _as_batch(ship, coefficients)
    if batch.n_samples == 0:
        raise ValueError("simulate: the coefficient batch holds no coefficient samples (a batch of 0); nothing to run")
    run = resolve(environment, ship, batch)
    coef = with_neutral_trim(p, run.coefficients)  # a derived delta_0, per sample (mmg.coefficients.NEUTRAL_TRIM)
    if force_model is not mmg_forces:  # both change the MMG coefficient set, which another model does not read
        name = getattr(force_model, "__name__", force_model)
        if run.coefficients is not batch:
            raise ValueError("the shallow-water corrections apply to the MMG coefficient set (mmg_forces), not to "
                             f"{name}: give that model deep water")
        if coef is not run.coefficients:
            raise ValueError("a neutral-angle trim (neutral_angle_trim = 1) is the MMG force model's (mmg_forces), "
                             f"not {name}'s: give that model delta_0 itself")
    manoeuvre = Turning() if manoeuvre is None else manoeuvre
    m = manoeuvre.prepared(p.Lpp, p.U0)  # for its duration and attributes
    for name, value, unit in (("save_interval", save_interval, "s"), ("time_limit", time_limit, "s"),
                              ("yaw_rate_limit", yaw_rate_limit, "U0 / Lpp"), ("speed_floor", speed_floor, "U0")):
        if value is not None and not (isinstance(value, (int, float)) and math.isfinite(value)
                                      and (value > 0 or (name == "speed_floor" and value == 0))):
            raise ValueError(f"simulate: {name} must be a positive number [{unit}], got {value!r}")
    save_interval = DEFAULT_SAVE_INTERVAL * p.Lpp / p.U0 if save_interval is None else float(save_interval)
    t_end = m.time_limit() if time_limit is None else float(time_limit)

    given_rps = n_P
    n_P = _sample_rps(p, coef, n_P, run.approach_surge_force(p.U0))
    engine = m.engine_order(ship, _nominal_rps(ship, given_rps))
    floor = m.speed_floor if speed_floor is None else float(speed_floor)
    rate = p.rudder_rate_deg_s if rudder_rate_deg_s is None else float(rudder_rate_deg_s)
    if not (rate > 0 and math.isfinite(rate)):
        raise ValueError(f"rudder rate must be a positive number of deg/s, got {rate}")
    # scale: full-scale length / this ship's (IMO limits use full-scale L/V)
    attrs = {"ship": ship.name, "coefficient_set": ship.coefficient_set if coefficients is None else "batch",
             "Lpp": p.Lpp, "U0": p.U0, "execute_time": 0.0, "scale": 1.0 / p.scale, "rudder_rate_deg_s": rate,
             **m.attrs(), **engine.attrs(), **({} if environment.calm else environment.attrs())}
    traj = solver.solve(Problem(p, coef, manoeuvre, n_P, rate, save_interval, t_end, force_model,
                                floor * p.U0, yaw_rate_limit * p.U0 / p.Lpp, progress,
                                execution, attrs, run.wind, engine))
    for name, (values, units, long_name) in trajectory_terms(run).items():
        traj[name] = ("sample", values, {"units": units, "long_name": long_name})
    return traj


def _nominal_rps(ship: Ship, n_P) -> float:
    """The engine's ahead revolutions [1/s]: the given ``n_P`` (its first value), else the ship's nominal set's
    self-propulsion point in calm water (an engine order's full astern is the one engine's, the same for every
    sample and in any wind)."""
    if n_P is not None:
        return float(np.ravel(np.asarray(n_P, dtype=float))[0])
    return float(self_propulsion_rps(ship.particulars, ship.coefficients.columns())[0])
