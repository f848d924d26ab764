"""Standard manoeuvres as rudder laws with stopping rules (ITTC 7.5-04-02-01).

A manoeuvre owns per-sample rudder state (:class:`RudderState`): the commanded angle, and when
and from where the steering gear started moving towards it. The actual rudder angle is then an
exact function of time, the ramp at the steering gear's rate, so the integrator can evaluate
it at any stage of a step. Events (a zig-zag's heading reaching b, a spiral's next step) are sign
changes of :meth:`Manoeuvre.event` from negative to positive; :meth:`Manoeuvre.on_event` updates
the rudder state of the samples that had one. The simulator locates each sample's event inside
its step (on a cubic Hermite interpolant of the event function when :meth:`Manoeuvre.event_slope`
gives its rate, else on a straight line) and finishes the step from there under the new law. Adding a manoeuvre touches this file only.

Angles at this interface are degrees (``rudder_deg``), radians inside; positive rudder turns the
ship to starboard.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

SIDES = ("starboard", "port")


@dataclass
class RudderState:
    """Per-sample steering state: ramp from ``start_angle`` at ``start_time`` towards ``command``."""

    command: np.ndarray
    start_time: np.ndarray
    start_angle: np.ndarray
    rate: float  # rad/s
    phase: np.ndarray  # events so far (reversals, steps)

    @classmethod
    def at_rest(cls, n: int, command: float, rate_rad_s: float) -> "RudderState":
        return cls(
            command=np.full(n, float(command)),
            start_time=np.zeros(n),
            start_angle=np.zeros(n),
            rate=float(rate_rad_s),
            phase=np.zeros(n, dtype=int),
        )

    def angle(self, t) -> np.ndarray:
        """Actual rudder angle [rad] at time t: the rate-limited ramp towards the command."""
        reach = self.rate * np.maximum(t - self.start_time, 0.0)
        return self.start_angle + np.clip(self.command - self.start_angle, -reach, reach)

    def take(self, rows: np.ndarray) -> RudderState:
        """The state of the samples ``rows`` (a copy)."""
        return RudderState(self.command[rows], self.start_time[rows], self.start_angle[rows], self.rate,
                           self.phase[rows])

    def steer(self, t_event: np.ndarray, command: np.ndarray, hit: np.ndarray) -> None:
        """From ``t_event`` on, move towards ``command``, for the samples in ``hit``."""
        current = self.angle(t_event)
        self.start_angle = np.where(hit, current, self.start_angle)
        self.start_time = np.where(hit, t_event, self.start_time)
        self.command = np.where(hit, command, self.command)
        self.phase = self.phase + hit


def _check_angle(name: str, value: float, low: float = -90.0, high: float = 90.0) -> float:
    value = float(value)
    if not np.isfinite(value) or not (low < value < high):
        raise ValueError(f"{name} must be in ({low:g}, {high:g}) deg, got {value:g}")
    return value


def _side_sign(first: str) -> float:
    if first not in SIDES:
        raise ValueError(f"first rudder side must be one of {SIDES}, got {first!r}")
    return 1.0 if first == "starboard" else -1.0


class Manoeuvre:
    """Base: a rudder law (initial command, events) plus a stopping rule and a time limit."""

    name = "manoeuvre"
    # Default RK4 step in Lpp/U0: the turning circle's and the zig-zag's are the largest shown by
    # tests/test_convergence.py to reproduce a tight-tolerance solve_ivp within 1e-3 Lpp (turning
    # indices) and 0.05 deg (zig-zag overshoots) with a margin for coefficient spreads.
    default_step = 0.02

    def initial_command_deg(self) -> float:
        raise NotImplementedError

    def event(self, t: float, state: np.ndarray, rudder: RudderState):
        """Event function ``(sample,)``; an event fires where it crosses zero upwards. None: no events."""
        return None

    def event_slope(self, t: float, state: np.ndarray, rudder: RudderState):
        """d(event)/dt ``(sample,)`` along the motion, for locating an event inside a step; None: the
        event is linear in time (or no rate is known) and is located on a straight line."""

    def on_event(self, t_event: np.ndarray, state: np.ndarray, rudder: RudderState, hit: np.ndarray) -> None:
        pass

    def finished(self, t: float, state: np.ndarray, rudder: RudderState) -> np.ndarray:
        return np.zeros(state.shape[1], dtype=bool)

    def prepared(self, Lpp: float, U0: float) -> "Manoeuvre":
        """A copy bound to a ship's time unit Lpp/U0 [s] (durations are given in ship lengths)."""
        bound = replace(self)
        bound.length_time = Lpp / U0
        return bound

    def time_limit(self) -> float:
        """Longest run [s] (of a :meth:`prepared` manoeuvre)."""
        return self.max_lengths * self.length_time

    def attrs(self) -> dict:
        return {"manoeuvre": self.name}


@dataclass
class Straight(Manoeuvre):
    """Straight run with the rudder amidships for ``duration_s`` seconds."""

    duration_s: float = 100.0
    name = "straight"

    def initial_command_deg(self):
        return 0.0

    def time_limit(self):
        return float(self.duration_s)


@dataclass
class Turning(Manoeuvre):
    """Turning circle: rudder to ``rudder_deg`` (negative: to port) until the heading has changed
    ``until_heading_deg``; with ``pullout`` the rudder then returns amidships and the run goes on
    for ``pullout_lengths`` ship lengths (the pull-out test after a turn)."""

    rudder_deg: float = 35.0
    until_heading_deg: float = 720.0  # two revolutions: the steady turn (mmg.indices) needs the second
    pullout: bool = False
    pullout_lengths: float = 15.0
    max_lengths: float = 60.0
    name = "turning"
    # advance, transfer, tactical diameter within 1.4e-4 Lpp of the adaptive solution at this step
    # (3.4e-4 over +-10 % coefficient spreads), steady diameter within 6.9e-4 (tests/test_convergence.py)
    default_step = 0.4

    def __post_init__(self):
        self.rudder_deg = _check_angle("rudder angle", self.rudder_deg)
        if self.rudder_deg == 0.0:
            raise ValueError("a turning circle needs a non-zero rudder angle")
        if not self.until_heading_deg > 0:
            raise ValueError(f"until_heading_deg must be positive, got {self.until_heading_deg}")

    def initial_command_deg(self):
        return self.rudder_deg

    def _heading_change(self, state):
        return np.sign(self.rudder_deg) * state[5]

    def event(self, t, state, rudder):
        if not self.pullout:
            return None
        # Only the first crossing counts: later phases push the threshold out of reach.
        return self._heading_change(state) - np.deg2rad(self.until_heading_deg) - 1e9 * rudder.phase

    def event_slope(self, t, state, rudder):
        return np.sign(self.rudder_deg) * state[2]  # dpsi/dt = r

    def on_event(self, t_event, state, rudder, hit):
        rudder.steer(t_event, np.zeros_like(rudder.command), hit)

    def finished(self, t, state, rudder):
        if not self.pullout:
            return self._heading_change(state) >= np.deg2rad(self.until_heading_deg)
        # after the event, start_time is the moment the rudder was put back amidships
        return (rudder.phase > 0) & (t - rudder.start_time >= self.pullout_lengths * self.length_time)

    def time_limit(self):
        return (self.max_lengths + (self.pullout_lengths if self.pullout else 0.0)) * self.length_time

    def attrs(self):
        return {
            "manoeuvre": "pullout" if self.pullout else self.name,
            "rudder_angle_deg": abs(self.rudder_deg),
            "first_rudder": SIDES[0] if self.rudder_deg > 0 else SIDES[1],
            "until_heading_deg": self.until_heading_deg,
        }


def pull_out(rudder_deg: float = 35.0, steady_heading_deg: float = 360.0, lengths_after: float = 15.0) -> Turning:
    """Pull-out test (ITTC): steady turn, then rudder amidships; the yaw rate decays to zero
    (stable ship) or to a residual rate (unstable)."""
    return Turning(rudder_deg=rudder_deg, until_heading_deg=steady_heading_deg, pullout=True, pullout_lengths=lengths_after)


@dataclass
class ZigZag(Manoeuvre):
    """Zig-zag a/b: rudder to a deg, reversed each time the heading change reaches b deg.

    ``first`` is the side of the first rudder; the run stops at the reversal after the
    ``overshoots``-th, so that many overshoot angles are complete.
    """

    rudder_deg: float = 20.0
    heading_deg: float | None = None
    first: str = "starboard"
    overshoots: int = 3
    max_lengths: float = 60.0
    name = "zigzag"
    # reversals located inside the step: overshoots within 0.008 deg of the adaptive solution at
    # this step, 0.015 deg over +-10 % coefficient spreads (tests/test_convergence.py)
    default_step = 0.3

    def __post_init__(self):
        self.rudder_deg = abs(_check_angle("rudder angle", self.rudder_deg))
        if self.rudder_deg == 0.0:
            raise ValueError("a zig-zag needs a non-zero rudder angle")
        self.heading_deg = self.rudder_deg if self.heading_deg is None else abs(
            _check_angle("heading angle", self.heading_deg, -180.0, 180.0))
        if self.heading_deg == 0.0:
            raise ValueError("a zig-zag needs a non-zero heading angle")
        self._sign = _side_sign(self.first)

    def initial_command_deg(self):
        return self._sign * self.rudder_deg

    def _direction(self, rudder):
        # +1 while the rudder is commanded to starboard, -1 to port
        return np.sign(rudder.command)

    def event(self, t, state, rudder):
        return self._direction(rudder) * state[5] - np.deg2rad(self.heading_deg)

    def event_slope(self, t, state, rudder):
        return self._direction(rudder) * state[2]  # dpsi/dt = r

    def on_event(self, t_event, state, rudder, hit):
        rudder.steer(t_event, -rudder.command, hit)

    def finished(self, t, state, rudder):
        return rudder.phase > self.overshoots

    def attrs(self):
        return {
            "manoeuvre": self.name,
            "rudder_angle_deg": self.rudder_deg,
            "heading_angle_deg": self.heading_deg,
            "first_rudder": self.first,
        }


def spiral_steps(max_rudder_deg: float = 20.0, steps_deg=(20, 15, 10, 5, 3, 1, 0)) -> tuple[float, ...]:
    """Dieudonné direct spiral: from +max down to -max and back up to +max."""
    magnitudes = [s for s in steps_deg if s <= max_rudder_deg]
    down = [float(s) for s in magnitudes] + [-float(s) for s in reversed(magnitudes) if s != 0]
    up = list(reversed(down))[1:]
    return tuple(down + up)


@dataclass
class Spiral(Manoeuvre):
    """Direct spiral: each rudder angle of ``rudders_deg`` held for ``hold_lengths`` ship lengths.

    Steady yaw rates at the end of each hold against the rudder angle; stepping down and back up
    shows a hysteresis loop when the ship is directionally unstable.
    """

    rudders_deg: tuple = field(default_factory=spiral_steps)
    hold_lengths: float = 25.0
    name = "spiral"

    def __post_init__(self):
        self.rudders_deg = tuple(_check_angle("spiral rudder angle", a) for a in self.rudders_deg)
        if len(self.rudders_deg) < 2:
            raise ValueError("a spiral needs at least two rudder angles")

    def initial_command_deg(self):
        return self.rudders_deg[0]

    def hold_time(self) -> float:
        return self.hold_lengths * self.length_time

    def time_limit(self):
        return self.hold_time() * len(self.rudders_deg)

    def step_times(self) -> np.ndarray:
        """End time [s] of each hold (of a :meth:`prepared` spiral)."""
        return self.hold_time() * np.arange(1, len(self.rudders_deg) + 1)

    def event(self, t, state, rudder):
        return np.full(state.shape[1], t) - self.hold_time() * (rudder.phase + 1)

    def on_event(self, t_event, state, rudder, hit):
        steps = np.deg2rad(np.asarray(self.rudders_deg))
        rudder.steer(t_event, steps[np.minimum(rudder.phase + 1, len(steps) - 1)], hit)

    def attrs(self):
        return {
            "manoeuvre": self.name,
            "spiral_rudders_deg": np.asarray(self.rudders_deg, dtype=float),
            "hold_time_s": self.hold_time(),
        }
