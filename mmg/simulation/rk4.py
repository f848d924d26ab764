"""Classical fixed-step RK4 over a batch: the :class:`RK4` solver and the time loop of one share of it (:class:`RunState`).

One RK4 call runs one coefficient sample or a hundred thousand: the state is ``(6, sample)`` and every force function
works on the whole batch; the only Python loop is over time steps. The batch is split into shares on threads
(:data:`MIN_SHARE`), each stepped by the backend :class:`~mmg.simulation.simulate.Execution` names
(:mod:`mmg.simulation.backends`). Each sample's events are located inside its step and the step is finished under
the new rudder law from there. A sample that diverges (non-finite state, speed collapse, yaw runaway) is flagged,
frozen and its later trajectory set to NaN; it never disturbs the others.
"""

from __future__ import annotations

import math
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass

import numpy as np

from mmg.manoeuvres.base import Manoeuvre
from mmg.model.rudder import RudderState
from mmg.simulation.backends import default_threads, resolve_backend, stepper
from mmg.simulation.integrate import crossing_time
from mmg.simulation.problem import Problem
from mmg.trajectory import make_trajectory


@dataclass(frozen=True)
class RK4:
    """Classical fixed-step RK4, batched, each event and rudder-ramp corner located inside its step. ``step`` [s]
    defaults to the manoeuvre's ``default_step * Lpp / U0`` (justified by tests/mmg/test_convergence.py)."""

    step: float | None = None

    def __post_init__(self):
        if self.step is None:
            return
        try:
            ok = not isinstance(self.step, bool) and float(self.step) > 0 and math.isfinite(float(self.step))
        except (TypeError, ValueError):
            ok = False
        if not ok:
            raise ValueError(f"RK4: the time step dt must be a positive number of seconds, got {self.step!r}")

    def seconds(self, manoeuvre: Manoeuvre, unit_time: float) -> float:
        """The step [s] for ``manoeuvre`` on a ship of time unit Lpp/U0 = ``unit_time`` [s]."""
        return manoeuvre.default_step * unit_time if self.step is None else float(self.step)
    def solve(self, pb: Problem):
        """The batch's shares on threads, each stepped at ``dt`` [s], then the trajectory Dataset."""
        dt = self.seconds(pb.manoeuvre, pb.particulars.Lpp / pb.particulars.U0)
        longest = pb.manoeuvre.prepared(pb.particulars.Lpp, pb.particulars.U0).max_step()
        if dt > longest * (1 + 1e-9):
            raise ValueError(f"RK4: step {dt:.4g} s is longer than the {pb.manoeuvre.key or 'manoeuvre'}'s events "
                             f"allow ({longest:.4g} s, e.g. a helmsman's order period): give a shorter step")
        runs = _share_runs(pb, dt)
        _run_shares(runs, pb.progress)
        return _trajectory(runs, pb, dt)


def _share_runs(pb: Problem, dt: float) -> list[RunState]:
    """One :class:`RunState` per thread's share of the batch, each with its own manoeuvre copy, rudder state and
    backend step."""
    p, coef, manoeuvre, no_point = pb.particulars, pb.coefficients, pb.manoeuvre, np.isnan(pb.n_P)
    n_P = np.where(no_point, 1.0, pb.n_P)  # a placeholder: those samples are never stepped
    ex = pb.execution
    save_every = max(1, int(round(pb.save_interval / dt)))
    n_steps = int(math.ceil(pb.t_end / dt - 1e-9))
    command = math.radians(manoeuvre.prepared(p.Lpp, p.U0).initial_command_deg())

    def share(rows: slice) -> RunState:
        part = coef.select(rows)
        rk4 = stepper(ex.backend, p, part, n_P[rows], pb.force_model, device=ex.device, numba_kernel=ex.numba_kernel,
                      wind=pb.wind, engine=pb.engine)
        rudder = RudderState.at_rest(part.n_samples, command, math.radians(pb.rudder_rate_deg_s))
        return RunState(manoeuvre.prepared(p.Lpp, p.U0), rk4, rudder, p.U0, dt, save_every, n_steps, pb.u_floor,
                        pb.r_limit, no_point[rows])

    threads = ex.threads
    if threads is None:
        # numpy's many short loops per step contend for the GIL; the compiled step runs without it
        threads = default_threads() if resolve_backend(ex.backend, pb.force_model) == "numba" else 1
    return [share(rows) for rows in _shares(coef.n_samples, int(threads))]


def _run_shares(runs: list[RunState], progress) -> None:
    """Every share run to its end, the first on this thread and the others each on a thread of its own."""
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


def _trajectory(runs: list[RunState], pb: Problem, dt: float):
    """The trajectory Dataset of the shares' saved states and flags, in the batch's sample order."""
    n = pb.coefficients.n_samples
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
    arrays["n_P"] = np.array(pb.engine.revolutions(np.asarray(saved_t)[None, :], pb.n_P[:, None]))
    attrs = {**pb.attrs, "source": "simulation", "time_step_s": dt, "backend": runs[0].rk4.name}
    return make_trajectory(np.asarray(saved_t), arrays, attrs, ~alive, diverged_time, reason.astype(str), per_sample={
        "finished": (done, {"long_name": "the manoeuvre's stopping rule was met"}),
        "end_time": (end_time, {"units": "s", "long_name": "end of the sample's own run: the saved point at which its "
                                "stopping rule was met (NaN: it ran to the end); later points are there only because "
                                "other samples of the batch ran on"})})


# Fewest samples a thread's share gets: below this the per-step Python work outweighs the share's.
MIN_SHARE = 256


def _shares(n: int, workers: int) -> list[slice]:
    """Contiguous row ranges of a batch of ``n``, one per thread, none under :data:`MIN_SHARE` samples."""
    k = max(1, min(workers, n // MIN_SHARE))
    bounds = np.linspace(0, n, k + 1).round().astype(int)
    return [slice(int(a), int(b)) for a, b in zip(bounds[:-1], bounds[1:])]


SAVED_CHUNK = 32  # saved points per chunk of a run's saved states (fewer gave a slower transposition)


class RunState:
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
        event (:func:`mmg.simulation.integrate.crossing_time`), step to it, switch the rudder law there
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
