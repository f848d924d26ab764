"""Standard manoeuvres as rudder laws with stopping rules (ITTC 7.5-04-02-01).

A manoeuvre owns per-sample rudder state (:class:`RudderState`): the commanded angle, and when
and from where the steering gear started moving towards it. The actual rudder angle is then an
exact function of time, the ramp at the steering gear's rate, so the integrator can evaluate
it at any stage of a step. Events (a zig-zag's heading reaching b, a spiral's next step) are sign
changes of :meth:`Manoeuvre.event` from negative to positive; :meth:`Manoeuvre.on_event` updates
the rudder state of the samples that had one. The simulator locates each sample's event inside
its step (on a cubic Hermite interpolant of the event function when :meth:`Manoeuvre.event_slope`
gives its rate, else on a straight line) and finishes the step from there under the new law.

A manoeuvre owns its identity: its :attr:`~Manoeuvre.key` (``attrs["manoeuvre"]`` of its trajectories), its
attributes and their round trip (:meth:`~Manoeuvre.attrs`, :meth:`~Manoeuvre.from_attrs`), its command-line
:attr:`~Manoeuvre.options` (:func:`mmg.registry.build`, the one builder from options), its indices and its UQ outputs. A
class with a key registers itself when defined; :mod:`mmg.registry`, above every manoeuvre module, imports
those of the package's manoeuvre exports (``mmg._MANOEUVRES``), so adding a manoeuvre is a file of its own,
its tests and its export line.

Angles at this interface are degrees (``rudder_deg``), radians inside; positive rudder turns the
ship to starboard.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields, replace

import numpy as np

from mmg.ittc import STEADY_RUN_DEG, turning_indices, zigzag_indices
from mmg.rudder import RudderState
from mmg.trajectory import VARIABLES

SIDES = ("starboard", "port")
TURNING_OUTPUTS = (
    "advance_lpp", "transfer_lpp", "tactical_diameter_lpp", "steady_turning_diameter_lpp",
    "speed_ratio", "time_to_90_s", "time_to_180_s",
)
STEADY_OUTPUTS = ("steady_turning_diameter_lpp", "speed_ratio")
"""Turning outputs of the steady turn: computed from a run to :data:`mmg.ittc.STEADY_RUN_DEG` whatever the turn's end."""
_REGISTRY: dict[str, type] = {}
"""The manoeuvre classes defined so far, by key (:func:`mmg.registry.registry` has them all)."""


@dataclass(frozen=True)
class Option:
    """A manoeuvre's command-line option ``--name`` (underscores as dashes), the value of its ``field`` (default:
    the class builds it in ``from_options``); ``nonzero``: 0 is refused."""

    name: str
    default: object
    help: str
    field: str | None = None
    type: type = float
    choices: tuple | None = None
    nonzero: bool = False

    @property
    def flag(self) -> str:
        return "--" + self.name.replace("_", "-")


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
    """Base: a rudder law (initial command, events) plus a stopping rule and a time limit.

    Class attributes: ``key`` (None: not registered), ``summary`` (one line of help), ``options`` (None: not
    on the command line), ``indices`` (``indices(traj, **options) -> Dataset``, None: no indices; it reads the
    trajectory alone, so measured runs get them too), ``outputs`` (the scalar UQ outputs: names of index
    variables, ``{dim}_{k}_{rest}`` for number k of ``{dim}_{rest}``) and ``sobol_series``.
    """

    key: str | None = None
    summary = ""
    options: tuple | None = None
    indices = None
    outputs: tuple = ()
    sobol_series: tuple = ()
    # Default RK4 step in Lpp/U0: the turning circle's and the zig-zag's are the largest shown by
    # tests/test_convergence.py to reproduce a tight-tolerance solve_ivp within 1e-3 Lpp (turning
    # indices) and 0.05 deg (zig-zag overshoots) with a margin for coefficient spreads.
    default_step = 0.02
    # The RK4 step [Lpp/U0] of a measured run's replay (:func:`replay_of`): its knots lie at least one step
    # apart, so the step must resolve the steering gear's ramps (a 40 deg reversal lasts 2.5 s on the L7
    # model); the coarse default_step of a turn or a zig-zag (0.4, 0.3: 2.4 s, 1.8 s) does not.
    replay_step = 0.02
    main_indices: tuple = ()
    """The indices a run of the manoeuvre is compared on with measured runs (validation, calibration)."""

    def __init_subclass__(cls, **kwargs):
        super().__init_subclass__(**kwargs)
        key = cls.__dict__.get("key")
        if key is not None:
            if key in _REGISTRY and _REGISTRY[key].__qualname__ != cls.__qualname__:
                raise TypeError(f"manoeuvre key {key!r} of {cls.__qualname__} is taken by {_REGISTRY[key].__qualname__}")
            _REGISTRY[key] = cls

    @property
    def name(self) -> str:
        """The key (the attribute's earlier name)."""
        return self.key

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
        """Trajectory attributes: the key and every field (read back by :meth:`from_attrs`)."""
        return {"manoeuvre": self.key, **{f.name: getattr(self, f.name) for f in fields(self)}}

    @classmethod
    def from_attrs(cls, attrs) -> "Manoeuvre":
        """The manoeuvre a trajectory's attributes record (:func:`mmg.registry.from_attrs`: of the class they name)."""
        return cls(**{f.name: attrs[f.name] for f in fields(cls) if f.name in attrs})

    @classmethod
    def _option_values(cls, values: dict) -> dict:
        """``values`` with the defaults of the options not given, checked."""
        known = {o.name: o for o in cls.options or ()}
        unknown = sorted(set(values) - set(known))
        if unknown:
            raise ValueError(f"unknown option(s) {', '.join(unknown)} for a {cls.key} (known: {', '.join(known)})")
        given = {name: values.get(name, o.default) for name, o in known.items()}
        for name, o in known.items():
            if o.nonzero and given[name] == 0:
                raise ValueError(f"{o.flag} must be a non-zero angle in deg ({cls.key}: {o.help})")
        return given

    @classmethod
    def from_options(cls, **values) -> "Manoeuvre":
        """The manoeuvre from its command-line option values (:attr:`options`), each its ``field``."""
        if cls.options is None:
            raise ValueError(f"the {cls.key or cls.__name__} manoeuvre takes no command-line options")
        return cls(**{o.field: value for o, value in zip(cls.options, cls._option_values(values).values())})

    def default_outputs(self) -> tuple:
        """The outputs a UQ study takes when it names none."""
        return self.outputs

    def simulated_for(self, outputs) -> "Manoeuvre":
        """The manoeuvre to simulate for the UQ ``outputs`` (a longer run where they need one)."""
        return self

    def output_indices(self, traj, outputs):
        """The indices the UQ ``outputs`` are read from, of a batch simulated with :meth:`simulated_for`."""
        return self.indices(traj)

    @classmethod
    def imo_tests(cls, indices) -> dict:
        """The arguments of :func:`mmg.imo.imo_criteria` that ``indices`` of this run fill."""
        return {}


@dataclass
class Straight(Manoeuvre):
    """Straight run with the rudder amidships for ``duration_s`` seconds."""

    duration_s: float = 100.0
    key = "straight"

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
    key = "turning"
    summary = "turning circle (positive rudder: starboard turn)"
    options = (Option("rudder", 35.0, "rudder angle [deg], positive to starboard", "rudder_deg", nonzero=True),
               Option("until_heading", 720.0, "stop at this heading change [deg]; the steady diameter needs about 720",
                      "until_heading_deg"))
    indices = staticmethod(turning_indices)
    outputs = TURNING_OUTPUTS
    main_indices = TURNING_OUTPUTS[:4]
    replay_step = 0.08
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
            "manoeuvre": "pullout" if self.pullout else self.key,
            "rudder_angle_deg": abs(self.rudder_deg),
            "first_rudder": SIDES[0] if self.rudder_deg > 0 else SIDES[1],
            "until_heading_deg": float(self.until_heading_deg),
            "pullout_lengths": float(self.pullout_lengths),
            "max_lengths": float(self.max_lengths),
        }

    @classmethod
    def from_attrs(cls, attrs):
        rudder = _side_sign(attrs.get("first_rudder", SIDES[0])) * float(attrs.get("rudder_angle_deg", 35.0))
        kept = {k: float(attrs[k]) for k in ("until_heading_deg", "pullout_lengths", "max_lengths") if k in attrs}
        return cls(rudder, **kept)

    def default_outputs(self):
        """A turn stopped before 360 deg has no steady diameter."""
        return tuple(n for n in self.outputs if abs(self.until_heading_deg) >= 360.0 or n not in STEADY_OUTPUTS)

    def simulated_for(self, outputs):
        if any(n in STEADY_OUTPUTS for n in outputs) and self.until_heading_deg < STEADY_RUN_DEG:
            # the steady turn needs about two revolutions (mmg.ittc): the run goes on to 720 deg, the other
            # indices are taken from it cut at the manoeuvre's own heading (output_indices)
            return replace(self, until_heading_deg=STEADY_RUN_DEG)
        return self

    def _own_turn(self, traj):
        """The trajectory with each sample cut (NaN) after it first reached its stopping heading."""
        change = math.copysign(1.0, self.rudder_deg) * traj["psi"].transpose("sample", "time").values
        with np.errstate(invalid="ignore"):
            reached = change >= math.radians(self.until_heading_deg)
        first = np.where(reached.any(axis=1), reached.argmax(axis=1), change.shape[1])
        after = np.arange(change.shape[1])[None, :] > first[:, None]
        cut = traj.copy()
        for name in VARIABLES:
            da = traj[name].transpose("sample", "time")
            cut[name] = da.copy(data=np.where(after, np.nan, da.values))
        return cut

    def output_indices(self, traj, outputs):
        """Each sample's indices from its own turn (the batch runs on until its slowest sample stops)."""
        idx = turning_indices(self._own_turn(traj))
        steady = [n for n in outputs if n in STEADY_OUTPUTS]
        if steady and self.until_heading_deg < STEADY_RUN_DEG:
            # each sample cut at its own 720 deg, so that its revolution does not depend on the batch
            longer = turning_indices(replace(self, until_heading_deg=STEADY_RUN_DEG)._own_turn(traj))
            idx = idx.assign({n: longer[n] for n in steady})
        return idx

    @classmethod
    def imo_tests(cls, indices):
        return {"turning": indices}


@dataclass
class PullOut(Turning):
    """Pull-out test (ITTC): steady turn, then rudder amidships; the yaw rate decays to zero (stable ship)
    or to a residual rate (unstable)."""

    until_heading_deg: float = 360.0
    pullout: bool = True
    key = "pullout"
    summary = "pull-out: steady turn, then rudder amidships"
    options = (Option("rudder", 35.0, "rudder angle [deg] of the turn", "rudder_deg", nonzero=True),
               Option("until_heading", 360.0, "heading change [deg] at which the rudder returns", "until_heading_deg"),
               Option("lengths_after", 40.0, "ship lengths run after the rudder returns", "pullout_lengths"))
    indices = None
    outputs = ()


def pull_out(rudder_deg: float = 35.0, steady_heading_deg: float = 360.0, lengths_after: float = 15.0) -> PullOut:
    """The :class:`PullOut` after a turn to ``steady_heading_deg``, run on for ``lengths_after`` ship lengths."""
    return PullOut(rudder_deg=rudder_deg, until_heading_deg=steady_heading_deg, pullout_lengths=lengths_after)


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
    key = "zigzag"
    summary = "zig-zag a/b"
    options = (Option("angle", 20.0, "rudder angle a [deg]; negative: first rudder to port", nonzero=True),
               Option("heading", None, "heading change b [deg] (default: a)", nonzero=True),
               Option("first", None, "side of the first rudder (default: starboard, or port for a negative --angle)",
                      type=str, choices=SIDES),
               Option("overshoots", 3, "overshoots to complete", type=int))
    indices = staticmethod(zigzag_indices)
    sobol_series = ("psi_deg", "r_deg_s")
    main_indices = ("overshoot_1_deg", "overshoot_2_deg", "overshoot_3_deg")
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
            "manoeuvre": self.key,
            "rudder_angle_deg": self.rudder_deg,
            "heading_angle_deg": self.heading_deg,
            "first_rudder": self.first,
            "overshoots": int(self.overshoots),
            "max_lengths": float(self.max_lengths),
        }

    @classmethod
    def from_attrs(cls, attrs):
        kept = {k: attrs[k] for k in ("overshoots", "max_lengths") if k in attrs}
        return cls(float(attrs.get("rudder_angle_deg", 20.0)), attrs.get("heading_angle_deg"),
                   str(attrs.get("first_rudder", SIDES[0])), **kept)

    @classmethod
    def from_options(cls, **values):
        """A negative ``angle`` is a first rudder to port (``first`` may say so too, not the contrary)."""
        o = cls._option_values(values)
        first = o["first"] or "starboard"
        if o["angle"] < 0:
            if o["first"] == "starboard":
                raise ValueError(f"--angle {o['angle']:g} means first rudder to port, but --first starboard was given: "
                                 "give a positive angle with --first, or a negative angle alone")
            first = "port"
        return cls(abs(o["angle"]), o["heading"], first=first, overshoots=o["overshoots"])

    @property
    def outputs(self):
        """Overshoots 1..K and their times, reversal times 1..K+1, time to check and period (K >= 2)."""
        names = [f"overshoot_{k}_{what}" for k in range(1, self.overshoots + 1) for what in ("deg", "time_s")]
        names += [f"reversal_{k}_time_s" for k in range(1, self.overshoots + 2)]
        return tuple(names + ["time_to_check_s"] + (["period_s"] if self.overshoots >= 2 else []))

    @classmethod
    def imo_tests(cls, indices):
        """The 10/10 or the 20/20 zig-zag of MSC.137(76)."""
        angles = {abs(float(indices.attrs.get(name, np.nan))) for name in ("rudder_angle_deg", "heading_angle_deg")}
        angles = {angle for angle in angles if np.isfinite(angle)}
        return {f"zigzag_{int(angles.pop())}": indices} if angles in ({10.0}, {20.0}) else {}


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
    key = "spiral"
    summary = "direct spiral, rudder stepped down and back up"
    options = (Option("max_rudder", 20.0, "largest rudder angle [deg]", nonzero=True),
               Option("hold_lengths", 25.0, "ship lengths each step is held"))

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

    def event(self, t, state, rudder):
        return np.full(state.shape[1], t) - self.hold_time() * (rudder.phase + 1)

    def on_event(self, t_event, state, rudder, hit):
        steps = np.deg2rad(np.asarray(self.rudders_deg))
        rudder.steer(t_event, steps[np.minimum(rudder.phase + 1, len(steps) - 1)], hit)

    def attrs(self):
        return {
            "manoeuvre": self.key,
            "spiral_rudders_deg": np.asarray(self.rudders_deg, dtype=float),
            "hold_time_s": self.hold_time(),
            "hold_lengths": float(self.hold_lengths),
        }

    @classmethod
    def from_attrs(cls, attrs):
        rudders = tuple(float(a) for a in np.atleast_1d(attrs["spiral_rudders_deg"]))
        return cls(rudders, **({"hold_lengths": float(attrs["hold_lengths"])} if "hold_lengths" in attrs else {}))

    @classmethod
    def from_options(cls, **values):
        o = cls._option_values(values)
        return cls(spiral_steps(o["max_rudder"]), hold_lengths=o["hold_lengths"])

# --- a measured rudder history replayed ------------------------------------------------------

RUDDER_TOLERANCE_DEG = 0.25
"""Largest deviation [deg] of a replay's piecewise-linear rudder from the measured samples."""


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


def replay_step(run_attrs: dict) -> float:
    """The :attr:`Manoeuvre.replay_step` of the manoeuvre a measured run's attributes name."""
    return _REGISTRY.get(run_attrs.get("manoeuvre"), Manoeuvre).replay_step


def replay_of(run, dt: float, tolerance_deg: float = RUDDER_TOLERANCE_DEG) -> RudderReplay:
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
    return RudderReplay(tuple(knots_t), tuple(np.degrees(knots_d)), float(t[-1]), replay_step(run.attrs), attrs)

