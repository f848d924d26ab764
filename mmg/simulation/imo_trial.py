"""The IMO MSC.137(76) trial of a ship: every run its criteria need, to both sides, and the verdict on the worse side.

The runs come from the manoeuvre registry (:mod:`mmg.manoeuvres.registry`): each class names its own
(:meth:`~mmg.manoeuvres.base.Manoeuvre.imo_runs`: the 35 deg turn to each side, the 10/10 and 20/20 zig-zags with
the first rudder to each side) and the criteria their indices fill (:meth:`~mmg.manoeuvres.base.Manoeuvre.imo_tests`),
so a registered manoeuvre class with IMO tests joins the trial without an edit here. The criteria are assessed for
the runs to each side and combined on the worse side (:func:`mmg.indices.imo.worse_side`); a run without a side
(attribute ``first_rudder``) counts for both.
"""

from __future__ import annotations

from dataclasses import dataclass

import pandas as pd
import xarray as xr

from mmg.indices.imo import imo_criteria, imo_verdict_json, worse_side
from mmg.manoeuvres.base import SIDES
from mmg.manoeuvres.dispatch import indices as run_indices
from mmg.manoeuvres.registry import registry
from mmg.ship import Ship
from mmg.simulation.simulate import simulate


def run_name(attrs) -> str:
    """A trial run's name from its attributes: ``turning_35_starboard``, ``zigzag_10_port``, ``stopping``."""
    parts = [str(attrs["manoeuvre"])]
    if "rudder_angle_deg" in attrs:
        parts.append(f"{float(attrs['rudder_angle_deg']):g}")
    if attrs.get("first_rudder") in SIDES:
        parts.append(attrs["first_rudder"])
    return "_".join(parts)


@dataclass
class ImoTrial:
    """A ship's IMO trial: its runs (name -> trajectory over the coefficient samples), their indices and the side
    each counts for (None: both)."""

    runs: dict[str, xr.Dataset]
    indices: dict[str, xr.Dataset]
    sides: dict[str, str | None]
    kinds: dict[str, type]

    def by_side(self, sample: int = 0) -> dict[str, pd.DataFrame]:
        """The criteria of the runs to each side (:func:`mmg.indices.imo.imo_criteria`), for one coefficient sample."""
        first = next(iter(self.runs.values())).attrs
        lpp, speed, scale = float(first["Lpp"]), float(first["U0"]), float(first.get("scale", 1.0))
        out = {}
        for side in SIDES:
            tests = {}
            for name, ix in self.indices.items():
                if self.sides[name] in (None, side):
                    tests.update(self.kinds[name].imo_tests(ix))
            out[side] = imo_criteria(lpp, speed, sample=sample, scale=scale, **tests)
        return out

    def criteria(self, sample: int = 0) -> pd.DataFrame:
        """The criteria on the worse side (:func:`mmg.indices.imo.worse_side`), for one coefficient sample."""
        return worse_side(self.by_side(sample))

    def verdict(self, sample: int = 0) -> dict:
        """The JSON-ready verdict on the worse side (:func:`mmg.indices.imo.imo_verdict_json`), with each side's."""
        sides = self.by_side(sample)
        return {**imo_verdict_json(worse_side(sides)), "sides": {s: imo_verdict_json(c) for s, c in sides.items()}}


def imo_runs() -> list:
    """Every registered manoeuvre class's IMO runs, in registry order."""
    return [m for cls in registry().values() for m in cls.imo_runs()]


def imo_trial(ship: Ship, coefficients=None, by_manoeuvre=None, **options) -> ImoTrial:
    """Simulate every run of :func:`imo_runs` for ``ship`` (``coefficients``: a batch, default the ship's set;
    ``by_manoeuvre``: ``{manoeuvre key: coefficients}`` that a manoeuvre takes instead, a calibrated file's turning
    set for example; ``options``: of :func:`mmg.simulation.simulate.simulate`) and take their indices."""
    runs, found, sides, kinds = {}, {}, {}, {}
    for manoeuvre in imo_runs():
        traj = simulate(ship, (by_manoeuvre or {}).get(manoeuvre.key, coefficients), manoeuvre, **options)
        name = run_name(traj.attrs)
        runs[name], found[name], kinds[name] = traj, run_indices(traj), type(manoeuvre)
        sides[name] = traj.attrs.get("first_rudder") if traj.attrs.get("first_rudder") in SIDES else None
    if not runs:
        raise ValueError("no registered manoeuvre names IMO runs (Manoeuvre.imo_runs)")
    return ImoTrial(runs, found, sides, kinds)
