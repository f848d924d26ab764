"""The Williamson turn, the man-overboard return (IAMSAR Manual vol. III): rudder hard over until the heading
has changed ``switch_heading_deg`` (typically 60 deg), hard over to the other side until it is within
``return_within_deg`` (typically 20 deg) of the reciprocal course, then amidships. Done well, the ship
ends on the reciprocal course on the track it came along.

Indices (:func:`williamson_indices`; heading changes from the heading at execute, positions from the
execute position in the approach-course frame, as :mod:`mmg.ittc`): ``lateral_offset_lpp``, the distance
from the original track on reaching the reciprocal course (180 deg heading change), positive on the side of
the first turn (0: a perfect return); ``reciprocal_advance_lpp`` and ``reciprocal_time_s``, where along the
original course and when; ``switch_time_s`` and ``midships_time_s``, the two rudder orders, read from the
heading (a measured run needs no rudder log).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    import xarray as xr

from mmg.ittc import _approach_frame, _approach_speed, _dataset, _Run, _turn_direction, execute_time
from mmg.manoeuvres import Manoeuvre, Option, _check_angle


def williamson_indices(traj: xr.Dataset) -> xr.Dataset:
    """The Williamson turn's indices over ``sample`` (module docstring); the trigger angles are the
    trajectory's attributes ``switch_heading_deg`` and ``return_within_deg`` (60 and 20 deg where absent)."""
    switch_deg, within_deg = (float(traj.attrs.get(k, d)) for k, d in (("switch_heading_deg", 60.0), ("return_within_deg", 20.0)))
    switch, midships = math.radians(switch_deg), math.pi - math.radians(within_deg)
    run = _Run.of(traj)
    execute = execute_time(traj)
    change = run.heading_change(execute)
    side = _turn_direction(change, switch, execute)
    t_switch = change.flipped(side).first_crossing(switch, execute)
    returning = change.flipped(-side)
    t_midships = returning.first_crossing(midships, t_switch)
    t_reciprocal = returning.first_crossing(math.pi, t_midships)
    advance, offset = _approach_frame(run, execute, t_reciprocal, side)
    L, s = run.lpp, ("sample",)
    return _dataset(traj, run, {
        "lateral_offset_lpp": (s, offset / L, "1", "distance from the original track at the reciprocal course, "
                               "positive on the side of the first turn / Lpp"),
        "reciprocal_advance_lpp": (s, advance / L, "1", "position along the original course, from execute, at the "
                                   "reciprocal course / Lpp"),
        "reciprocal_time_s": (s, t_reciprocal - execute, "s", "time from execute to the reciprocal course"),
        "switch_time_s": (s, t_switch - execute, "s", "time from execute to the rudder's reversal"),
        "midships_time_s": (s, t_midships - execute, "s", "time from execute to the rudder amidships"),
        "turn_direction": (s, side, "1", "+1 first turn to starboard, -1 to port"),
        "approach_speed_m_s": (s, _approach_speed(run, execute), "m s-1", "approach speed (mean over the last "
                               "ship length before execute)"),
        "execute_time_s": (s, execute, "s", "execute time (rudder starts to move), since the start of the run"),
    }, indices="Williamson turn", switch_heading_deg=switch_deg, return_within_deg=within_deg)


@dataclass
class Williamson(Manoeuvre):
    """Williamson turn: ``rudder_deg`` (negative: to port first) until the heading has changed
    ``switch_heading_deg``, then ``-rudder_deg`` until it is within ``return_within_deg`` of the
    reciprocal course, then amidships for ``lengths_after`` ship lengths."""

    rudder_deg: float = 35.0
    switch_heading_deg: float = 60.0
    return_within_deg: float = 20.0
    lengths_after: float = 10.0
    max_lengths: float = 60.0
    key = "williamson"
    summary = "Williamson turn (man overboard): hard over, the other side at 60 deg, amidships 20 deg off the reciprocal"
    options = (Option("rudder", 35.0, "rudder angle [deg] of the first side, positive to starboard", "rudder_deg",
                      nonzero=True),
               Option("switch_heading", 60.0, "heading change [deg] at which the rudder goes over to the other side",
                      "switch_heading_deg"),
               Option("return_within", 20.0, "rudder amidships this far [deg] from the reciprocal course",
                      "return_within_deg"),
               Option("lengths_after", 10.0, "ship lengths run after the rudder returns amidships", "lengths_after"))
    indices = staticmethod(williamson_indices)
    outputs = ("lateral_offset_lpp", "reciprocal_advance_lpp", "reciprocal_time_s", "switch_time_s", "midships_time_s")
    # both rudder orders located inside the step: at 0.2 Lpp/U0 the KVLCC2 L7 indices are within 1.6e-4 Lpp and
    # 1.3e-3 s of the adaptive solution (0.3: 4.2e-4 Lpp, 4.2e-3 s), against 1e-3 Lpp (tests/test_williamson.py)
    default_step = 0.2

    def __post_init__(self):
        self.rudder_deg = _check_angle("rudder angle", self.rudder_deg)
        if self.rudder_deg == 0.0:
            raise ValueError("a Williamson turn needs a non-zero rudder angle")
        for label, value in (("switch heading", self.switch_heading_deg), ("return within", self.return_within_deg)):
            _check_angle(label, value, 0.0, 180.0)

    def initial_command_deg(self):
        return self.rudder_deg

    def _sides(self, rudder):
        # heading change towards the side that counts in each phase: the first turn, then the return
        return np.where(rudder.phase == 0, 1.0, -1.0) * np.sign(self.rudder_deg)

    def event(self, t, state, rudder):
        level = np.where(rudder.phase == 0, math.radians(self.switch_heading_deg),
                         math.pi - math.radians(self.return_within_deg))
        return np.where(rudder.phase < 2, self._sides(rudder) * state[5] - level, -1.0)

    def event_slope(self, t, state, rudder):
        return np.where(rudder.phase < 2, self._sides(rudder) * state[2], 0.0)  # dpsi/dt = r

    def on_event(self, t_event, state, rudder, hit):
        rudder.steer(t_event, np.where(rudder.phase == 0, -rudder.command, 0.0), hit)

    def finished(self, t, state, rudder):
        # after the second event, start_time is the moment the rudder was put back amidships
        return (rudder.phase >= 2) & (t - rudder.start_time >= self.lengths_after * self.length_time)

    def time_limit(self):
        return (self.max_lengths + self.lengths_after) * self.length_time
