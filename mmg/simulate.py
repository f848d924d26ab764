"""The batched simulator: ``simulate(ship, coefficients, manoeuvre, solver=RK4(), execution=Execution())``.

The solver (:class:`RK4` here, or the reference :class:`mmg.adaptive.Adaptive`) is given a :data:`Problem` and
returns the trajectory. One RK4 call runs one coefficient sample or a hundred thousand: the state is ``(6, sample)``
and every force function works on the whole batch; the only Python loop is over time steps, each run where
:class:`Execution` says (:mod:`mmg.backends`): numpy (the reference), Numba on all cores (the default when Numba is
installed) or torch (CPU or CUDA). A sample that diverges (non-finite state, speed collapse, yaw runaway) is
flagged, frozen and its later trajectory set to NaN; it never disturbs the others.
"""

from __future__ import annotations

import math
from collections import namedtuple
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass

import numpy as np

from mmg.backends import default_threads, resolve_backend, stepper
from mmg.coefficients import Coefficients
from mmg.forces import mmg_forces, self_propulsion_rps
from mmg.integrate import crossing_time
from mmg.manoeuvres import Manoeuvre, RudderState, Turning
from mmg.ship import Ship
from mmg.trajectory import make_trajectory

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
    """Where the RK4 steps run (the trajectories do not depend on it, to rounding): ``backend`` of :mod:`mmg.backends`
    (``"auto"``, ``"numpy"``, ``"numba"``, ``"torch"``); ``threads``: shares of at least :data:`MIN_SHARE` samples on
    their own threads (default: Numba :func:`mmg.backends.default_threads`, one for numpy and torch); ``device``:
    torch's (default CUDA when available, else CPU)."""

    backend: str = "auto"
    threads: int | None = None
    device: object = None


# What simulate() gives a solver's ``solve``, checked, in SI units (n_P NaN: no self-propulsion point, flagged and
# never stepped; a solver runs its own ``prepared`` copies of the manoeuvre; attrs: the trajectory's, solver aside).
Problem = namedtuple("Problem", "particulars coefficients manoeuvre n_P rudder_rate_deg_s save_interval t_end "
                                "force_model u_floor r_limit progress execution attrs")


@dataclass(frozen=True)
class RK4:
    """Classical fixed-step RK4, batched, each event and rudder-ramp corner located inside its step. ``step`` [s]
    defaults to the manoeuvre's ``default_step * Lpp / U0`` (justified by tests/test_convergence.py)."""

    step: float | None = None

    def __post_init__(self):
        if self.step is not None and not (float(self.step) > 0 and math.isfinite(self.step)):
            raise ValueError(f"RK4: the time step dt must be a positive number of seconds, got {self.step}")

    def seconds(self, manoeuvre: Manoeuvre, unit_time: float) -> float:
        """The step [s] for ``manoeuvre`` on a ship of time unit Lpp/U0 = ``unit_time`` [s]."""
        return manoeuvre.default_step * unit_time if self.step is None else float(self.step)

    def solve(self, pb: Problem):
        """The batch's shares on threads, each stepped at ``dt`` [s], then the trajectory Dataset."""
        dt = self.seconds(pb.manoeuvre, pb.particulars.Lpp / pb.particulars.U0)
        p, coef, manoeuvre, no_point = pb.particulars, pb.coefficients, pb.manoeuvre, np.isnan(pb.n_P)
        n_P = np.where(no_point, 1.0, pb.n_P)  # a placeholder: those samples are never stepped
        n, progress, ex = coef.n_samples, pb.progress, pb.execution
        save_every = max(1, int(round(pb.save_interval / dt)))
        n_steps = int(math.ceil(pb.t_end / dt - 1e-9))
        command = math.radians(manoeuvre.prepared(p.Lpp, p.U0).initial_command_deg())

        def share(rows: slice) -> _Run:
            # each share has its own manoeuvre copy, rudder state and backend step
            part = coef.select(rows)
            rk4 = stepper(ex.backend, p, part, n_P[rows], pb.force_model, device=ex.device)
            rudder = RudderState.at_rest(part.n_samples, command, math.radians(pb.rudder_rate_deg_s))
            return _Run(manoeuvre.prepared(p.Lpp, p.U0), rk4, rudder, p.U0, dt, save_every, n_steps, pb.u_floor,
                        pb.r_limit, no_point[rows])

        threads = ex.threads
        if threads is None:
            # numpy's many short loops per step contend for the GIL; the compiled step runs without it
            threads = default_threads() if resolve_backend(ex.backend, pb.force_model) == "numba" else 1
        runs = [share(rows) for rows in _shares(n, int(threads))]
        if len(runs) == 1:
            runs[0].run(progress=progress)
        else:
            # each share runs on its own thread, unsynchronised, until its samples are done; the
            # batch ends where its last share does, so the others then go on to that step: what one
            # lock-step batch computes, since no sample depends on another
            with ThreadPoolExecutor(len(runs) - 1) as pool:
                others = [pool.submit(r.run) for r in runs[1:]]
                runs[0].run(progress=progress)
                for f in others:
                    f.result()
                end = max(r.k for r in runs)
                others = [pool.submit(r.run, until=end) for r in runs[1:] if r.k < end]
                if runs[0].k < end:
                    runs[0].run(until=end)
                for f in others:
                    f.result()
        if progress is not None:
            progress(1.0)

        saved_t = runs[0].saved_t
        data = np.empty((7, n, len(saved_t)))  # (variable, sample, time)
        starts = np.cumsum([0] + [r.n for r in runs])
        if len(runs) == 1:
            runs[0].collect(data)
        else:
            with ThreadPoolExecutor(len(runs)) as pool:
                for f in [pool.submit(r.collect, data[:, a:b]) for r, a, b in zip(runs, starts[:-1], starts[1:])]:
                    f.result()
        alive = np.concatenate([r.alive for r in runs])
        done = np.concatenate([r.done for r in runs])
        diverged_time = np.concatenate([r.diverged_time for r in runs])
        reason = np.concatenate([r.reason for r in runs])
        end_time = np.concatenate([r.end_time for r in runs])
        names = ("u", "v", "r", "x", "y", "psi", "delta")
        arrays = {name: data[i] for i, name in enumerate(names)}
        arrays["n_P"] = np.repeat(pb.n_P[:, None], data.shape[-1], axis=1)
        attrs = {**pb.attrs, "source": "simulation", "time_step_s": dt, "backend": runs[0].rk4.name}
        ds = make_trajectory(np.asarray(saved_t), arrays, attrs, ~alive, diverged_time, reason.astype(str))
        ds["finished"] = ("sample", done, {"long_name": "the manoeuvre's stopping rule was met"})
        ds["end_time"] = ("sample", end_time, {"units": "s", "long_name": "end of the sample's own run: the saved "
                                               "point at which its stopping rule was met (NaN: it ran to the end); "
                                               "later points are there only because other samples of the batch ran on"})
        return ds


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
    speed_floor: float = 0.05,
    yaw_rate_limit: float = 3.0,
    time_limit: float | None = None,
    progress=None,
    execution: Execution = Execution(),
):
    """Simulate ``manoeuvre`` for every coefficient sample; returns an ``xarray.Dataset`` (sample, time).

    ``solver``: :class:`RK4` (the default, ``RK4()``: the manoeuvre's step) or the adaptive reference
    :class:`mmg.adaptive.Adaptive` (one sample). The trajectory is saved every ``save_interval`` [s]
    (default ``DEFAULT_SAVE_INTERVAL * Lpp / U0``; RK4 rounds it to whole steps). ``n_P`` [1/s]
    defaults to each sample's self-propulsion point at U0. A sample is flagged when its state stops
    being finite, its speed falls below ``speed_floor * U0``, or its yaw rate exceeds
    ``yaw_rate_limit * U0 / Lpp``. ``progress`` is called as ``progress(fraction)``. ``execution``:
    where RK4 runs (:class:`Execution`; the result does not depend on it).
    """
    if not isinstance(ship, Ship):
        raise TypeError(f"ship must be an mmg.Ship (mmg.load_ship('kvlcc2-l7')), got {type(ship).__name__}")
    if manoeuvre is not None and not isinstance(manoeuvre, Manoeuvre):
        raise TypeError(f"manoeuvre must be an mmg.manoeuvres.Manoeuvre (Turning(35), ZigZag(20, 20), ...), "
                        f"got {manoeuvre!r}")
    if not callable(getattr(solver, "solve", None)):
        raise TypeError(f"solver must be mmg.RK4(step) or mmg.Adaptive(rtol, atol), got {solver!r}")
    if not isinstance(execution, Execution):
        raise TypeError(f"execution must be an mmg.Execution(backend, threads, device), got {execution!r}")
    p = ship.particulars
    coef = _as_batch(ship, coefficients)
    manoeuvre = Turning() if manoeuvre is None else manoeuvre
    m = manoeuvre.prepared(p.Lpp, p.U0)  # for its duration and attributes
    save_interval = DEFAULT_SAVE_INTERVAL * p.Lpp / p.U0 if save_interval is None else float(save_interval)
    t_end = m.time_limit() if time_limit is None else float(time_limit)

    if n_P is None:
        # a sample without a self-propulsion point (NaN R0, t_P >= 1, ...) is flagged, not fatal
        n_P = self_propulsion_rps(p, coef.columns())
        n_P = np.where(np.isfinite(n_P) & (n_P > 0), n_P, np.nan)
    else:
        n_P = np.broadcast_to(np.asarray(n_P, dtype=float), (coef.n_samples,)).copy()
        bad = ~(np.isfinite(n_P) & (n_P > 0))
        if bad.any():
            raise ValueError(f"n_P (propeller revolutions) must be a positive number of 1/s, got {n_P[bad][0]!r}")
    rate = p.rudder_rate_deg_s if rudder_rate_deg_s is None else float(rudder_rate_deg_s)
    if not (rate > 0 and math.isfinite(rate)):
        raise ValueError(f"rudder rate must be a positive number of deg/s, got {rate}")
    # scale: full-scale length / this ship's (IMO limits use full-scale L/V)
    attrs = {"ship": ship.name, "coefficient_set": ship.coefficient_set if coefficients is None else "batch",
             "Lpp": p.Lpp, "U0": p.U0, "execute_time": 0.0, "scale": 1.0 / p.scale, "rudder_rate_deg_s": rate,
             **m.attrs()}
    return solver.solve(Problem(p, coef, manoeuvre, n_P, rate, save_interval, t_end, force_model,
                                speed_floor * p.U0, yaw_rate_limit * p.U0 / p.Lpp, progress,
                                execution, attrs))


# Fewest samples a thread's share gets: below this the per-step Python work outweighs the share's.
MIN_SHARE = 256


def _shares(n: int, workers: int) -> list[slice]:
    """Contiguous row ranges of a batch of ``n``, one per thread, none under :data:`MIN_SHARE` samples."""
    k = max(1, min(workers, n // MIN_SHARE))
    bounds = np.linspace(0, n, k + 1).round().astype(int)
    return [slice(int(a), int(b)) for a, b in zip(bounds[:-1], bounds[1:])]


SAVED_CHUNK = 32  # saved points per chunk of a run's saved states (fewer gave a slower transposition)


class _Run:
    """The time loop over one batch (or one thread's share of it): state, rudder, flags, saved states."""

    def __init__(self, m: Manoeuvre, rk4, rudder: RudderState, U0: float, dt: float, save_every: int,
                 n_steps: int, u_floor: float, r_limit: float, no_point: np.ndarray | None = None):
        self.m, self.rk4, self.rudder = m, rk4, rudder
        self.dt, self.save_every, self.n_steps = dt, save_every, n_steps
        self.u_floor, self.r_limit = u_floor, r_limit
        n = self.n = rudder.command.shape[0]
        self.state = np.zeros((6, n))
        self.state[0] = U0
        self.alive = np.ones(n, dtype=bool)
        self.done = np.zeros(n, dtype=bool)
        self.diverged_time = np.full(n, np.nan)
        self.reason = np.full(n, "", dtype=object)
        self.end_time = np.full(n, np.nan)
        if no_point is not None and no_point.any():
            self.alive[no_point] = False
            self.reason[no_point] = "no-self-propulsion"
            self.diverged_time[no_point] = 0.0
        self.k, self.t = 0, 0.0
        self.saved_t = []
        self._chunks = []  # the saved states, SAVED_CHUNK points of (variable, sample) at a time
        self._save()
        self._closing = False  # the last snapshot is the end-of-run one, off the saving grid

    def collect(self, out: np.ndarray) -> None:
        """The saved states into ``out`` (variable, sample, time), then forgotten."""
        # chunk by chunk: each (time, variable, sample) chunk is transposed into place by one copy
        for i, chunk in enumerate(self._chunks):
            a = i * SAVED_CHUNK
            b = min(a + SAVED_CHUNK, len(self.saved_t))
            np.copyto(out[:, :, a:b], chunk[:b - a].transpose(1, 2, 0))
        self._chunks = None

    def _save(self) -> None:
        i = len(self.saved_t)
        if i == len(self._chunks) * SAVED_CHUNK:
            self._chunks.append(np.empty((SAVED_CHUNK, 7, self.n)))
        snap = self._chunks[-1][i % SAVED_CHUNK]
        snap[:6] = self.state
        snap[6] = self.rudder.angle(self.t)
        if not self.alive.all():
            snap[:, ~self.alive] = np.nan
        self.saved_t.append(self.t)

    def _through_event(self, rows: np.ndarray, t: float, t_new: float, g0, g1, new: np.ndarray) -> None:
        """Redo the step [t, t_new] of the samples ``rows``, whose event fired inside it: locate the
        event (:func:`mmg.integrate.crossing_time`), step to it, switch the rudder law there
        (:meth:`Manoeuvre.on_event`) and step on to t_new under the new law; ``new[:, rows]`` is
        replaced. Each sample's arithmetic is its own, so one sample alone and inside any batch
        gives the same bits. One event per sample per step: a zig-zag's next reversal needs a 2b
        swing, a spiral's holds and a replay's knots are steps apart."""
        m, rudder = self.m, self.rudder
        y0, y1 = self.state[:, rows], new[:, rows]
        before = rudder.take(rows)
        slope0 = m.event_slope(t, y0, before)
        slope1 = None if slope0 is None else m.event_slope(t_new, y1, before)
        t_event = crossing_time(t, t_new - t, g0[rows], g1[rows], slope0, slope1)
        part = self.rk4.subset(rows)
        h = t_event - t
        y_event = part.step(t, y0, h, before)
        if slope0 is not None:
            # one Newton step on the event of the partial step itself: the interpolant's error, and
            # that of a slope that leaves out a term (an event with a yaw-rate lead), drop out
            g_event, slope = m.event(t_event, y_event, before), m.event_slope(t_event, y_event, before)
            with np.errstate(all="ignore"):
                better = np.clip(t_event - g_event / slope, t, t_new)
            t_event = np.where(np.isfinite(better), better, t_event)
            h = t_event - t
            y_event = part.step(t, y0, h, before)
        hit = np.zeros(self.n, dtype=bool)
        hit[rows] = True
        times = np.full(self.n, t_new)
        times[rows] = t_event
        at_event = new.copy()
        at_event[:, rows] = y_event
        m.on_event(times, at_event, rudder, hit)
        after = rudder.take(rows)
        h = t_new - t_event
        new[:, rows] = part.step(t_event, y_event, h, after)

    def run(self, until: int | None = None, progress=None) -> None:
        """Step until every sample is done or diverged, or (``until``) to that step whatever they are."""
        if self._closing:
            self.saved_t.pop()
            self._closing = False
        m, rudder, dt = self.m, self.rudder, self.dt
        with np.errstate(all="ignore"):
            for k in range(self.k + 1, (self.n_steps if until is None else until) + 1):
                t = self.t
                g0 = m.event(t, self.state, rudder)
                new = self.rk4.step(t, self.state, dt, rudder)
                t_new = k * dt
                if g0 is not None:
                    g1 = m.event(t_new, new, rudder)
                    hit = self.alive & (g0 < 0.0) & (g1 >= 0.0)
                    if hit.any():
                        self._through_event(np.flatnonzero(hit), t, t_new, g0, g1, new)
                # flag divergence, freeze the flagged samples at their last good state
                finite = np.isfinite(new).all(axis=0)
                speed = np.hypot(new[0], new[1])
                alive = self.alive
                bad = alive & (~finite | (speed < self.u_floor) | (np.abs(new[2]) > self.r_limit))
                if bad.any():
                    self.reason[bad & ~finite] = "non-finite"
                    self.reason[bad & finite & (speed < self.u_floor)] = "speed-collapse"
                    self.reason[bad & finite & (speed >= self.u_floor)] = "yaw-runaway"
                    self.diverged_time[bad] = t_new
                    alive &= ~bad
                self.state = state = new if alive.all() else np.where(alive, new, self.state)
                self.k, self.t = k, t_new
                if k % self.save_every == 0 or k == self.n_steps:
                    self._save()
                    # a sample ends on a saved point, so its own run, alone or in any batch, has the same points
                    ended = m.finished(t_new, state, rudder) & ~self.done
                    self.end_time[ended] = t_new
                    self.done |= ended
                if progress is not None and k % 200 == 0:
                    progress(k / self.n_steps)
                if until is None and (self.done | ~alive).all():
                    break
        if self.saved_t[-1] != self.t:
            self._save()
            self._closing = True
