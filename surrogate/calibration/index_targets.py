"""Measured free-running runs reduced to what the index fit needs, and their indices simulated for coefficient
samples.

A run (a turn or a zig-zag, as the readers of :mod:`mmg.io.runs` give it) becomes a
:class:`Target`: its measured indices (:data:`INDEX_KINDS`: the overshoots 1 and 2 of a zig-zag,
the advance and tactical diameter of a turn), its approach speed, and for a zig-zag the steering
procedure measured from it (:func:`mmg.manoeuvres.procedure.measure_procedure`). :func:`simulate_indices`
simulates every target at its approach speed, each zig-zag steered as its facility steers
(:func:`facility_procedures`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np
import xarray as xr

from mmg.coefficients import NEUTRAL_TRIM, Coefficients
from mmg.indices.columns import index_columns
from mmg.indices.run import execute_time
from mmg.manoeuvres.dispatch import indices
from mmg.manoeuvres.zigzag import ZigZag
from mmg.manoeuvres.procedure import Procedure, measure_procedure
from mmg.manoeuvres.registry import from_attrs
from mmg.model.forces import balancing_neutral_angle
from mmg.ship import Ship
from mmg.simulation.simulate import simulate

INDEX_KINDS = {"turning": {"advance": "advance_lpp", "tactical_diameter": "tactical_diameter_lpp"},
               "zigzag": {"os1": "overshoot_1_deg", "os2": "overshoot_2_deg"}}
"""The indices fitted and predicted per manoeuvre (the runs' ``manoeuvre`` attribute): kind -> the index of
:func:`mmg.manoeuvres.dispatch.indices`."""
KIND_UNITS = {"os1": "deg", "os2": "deg", "advance": "Lpp", "tactical_diameter": "Lpp"}
PUBLISHED_UNCERTAINTY = {"os1": 1.0, "os2": 1.0, "advance": 0.1, "tactical_diameter": 0.1}
"""Published free-running experiment uncertainty (REFERENCE §3), as published: the ± of an index (deg, Lpp). The
unit a held-out interval score is counted in, and the smallest size an index is given."""
COVERAGE_FACTOR = 2.0
"""What the published ± is read as: an expanded uncertainty U = k u at about 95 % with coverage factor k = 2, the
way towing-tank results are stated (ITTC 7.5-02-01-01, after the ISO GUM). Leave-one-run-out over the 13 MARIN and
HSVA runs supports it against the other reading (the ± a standard deviation, k = 1; benchmarks/holdout_cv.py
``@dprior2``): with calibrate's defaults, interval score 2.94 / 2.73 / 2.81 at band seeds 1 / 2 / 3 against 3.91 /
3.90 / 3.94 (200 draws a band: 3.29 / 2.82 / 2.93 against 3.70 / 3.97 / 3.94), overshoots 0.38 / 0.52 deg off against
0.39 / 0.61, bands 2.7-2.8x that against 3.3-3.4x, and a nested selection between the two chose it in 11 of 13 folds
(the README's cross-validation)."""
STANDARD_UNCERTAINTY = {kind: u / COVERAGE_FACTOR for kind, u in PUBLISHED_UNCERTAINTY.items()}
"""The standard uncertainty u = U / k of the published figures (deg, Lpp): the scale of the model-form discrepancy's
prior (:mod:`surrogate.calibration.index_fit`), of an index kind no fitted run measured
(:func:`surrogate.calibration.index_prediction.unmeasured_discrepancy`) and of the main job's model form."""

UNNAMED_FACILITY = "unknown"
"""The facility of a run whose file names none (:func:`target_of`)."""


@dataclass(frozen=True)
class Target:
    """A measured run reduced to what the index fit needs."""

    name: str
    facility: str
    manoeuvre: str
    rudder_deg: float
    heading_deg: float | None
    first: str
    approach_speed: float
    measured: tuple[float, ...]
    procedure: Procedure | None
    course_offset_deg: float | None = None
    """The run's course, the heading both facilities check +-b against (the record's zero heading), from the heading
    at execute [deg]: minus the heading at execute in the record's frame; known from the approach."""
    approach_rudder_deg: float | None = None
    """The rudder angle held on the approach, before execute [deg, MMG sign]: the run's neutral helm where the approach
    was steady (MARIN's turns +1.16 / +0.86, its zig-zags -0.14 / -0.19; HSVA's -0.01 to 0.07)."""

    @property
    def kinds(self) -> tuple[str, ...]:
        return tuple(INDEX_KINDS[self.manoeuvre])


def _measured(run: xr.Dataset, manoeuvre: str) -> np.ndarray:
    return index_columns(indices(run), tuple(INDEX_KINDS[manoeuvre].values()))


def target_of(run: xr.Dataset, name: str | None = None) -> Target:
    """The :class:`Target` of a measured run (a turn or a zig-zag with the attributes of the readers)."""
    a = run.attrs
    label = name or str(a.get("source", "run"))
    kind = a.get("manoeuvre")
    if kind not in INDEX_KINDS:
        raise ValueError(f"run {label}: index fits take turns and zig-zags, not {kind!r}")
    U = float(a.get("U0", np.nan))
    if not (math.isfinite(U) and U > 0):
        raise ValueError(f"run {label}: no approach speed (attribute U0 [m/s]): cannot simulate it at its speed")
    measured = _measured(run, kind)[0]
    if not np.all(np.isfinite(measured)):
        from mmg.io.run_checks import short_run_note

        why = short_run_note(run, f"run {label}") or f"run {label}: too short, or it never reaches the check heading"
        raise ValueError(f"{why}; the fit needs its {' and '.join(INDEX_KINDS[kind])}")
    procedure = measure_procedure(run, label) if kind == ZigZag.key else None
    return Target(label, str(a.get("facility", UNNAMED_FACILITY)), kind, float(a.get("rudder_angle_deg", 35.0)),
                  float(a["heading_angle_deg"]) if kind == ZigZag.key else None,
                  str(a.get("first_rudder", "starboard")), U, tuple(float(v) for v in measured), procedure,
                  *approach(run))


def approach(run: xr.Dataset) -> tuple[float | None, float | None]:
    """(minus the heading at execute, the mean rudder angle before execute) [deg], in the record's frame: the run's
    course offset and approach helm (:class:`Target`); None where a run does not give them (no record before
    execute, a non-finite value)."""
    one = run.isel(sample=0) if "sample" in run.dims else run
    t = np.asarray(one["time"].values, dtype=float)
    t_e = float(np.asarray(execute_time(run)).ravel()[0])
    if not math.isfinite(t_e):
        return None, None
    course = -math.degrees(float(np.interp(t_e, t, np.asarray(one["psi"].values, dtype=float))))
    before = t < t_e
    helm = math.degrees(float(np.mean(np.asarray(one["delta"].values, dtype=float)[before]))) if before.any() \
        else math.nan
    return (course if math.isfinite(course) else None), (helm if math.isfinite(helm) else None)


def facility_procedures(targets: Sequence[Target]) -> dict[str, Procedure]:
    """Mean measured procedure per facility, plus ``"*"`` for a facility with no fitted run: the mean of the
    facilities' reversal delays, with no heading offset."""
    by = {}
    for t in targets:
        if t.procedure is not None:
            by.setdefault(t.facility, []).append(t.procedure)
    means = {f: Procedure.mean(ps, source=f"mean of {len(ps)} {f} zig-zags") for f, ps in by.items()}
    if means:
        # another facility's heading reference says nothing of this one's: the pooled procedure keeps the
        # mean reversal delay (a helmsman or autopilot reacts late everywhere) and no heading offset
        pooled = Procedure(0.0, float(np.mean([p.reversal_delay_s for p in means.values()])),
                           sum(p.n_reversals for p in means.values()),
                           f"mean reversal delay of the facilities {', '.join(means)}, no heading offset")
    else:
        pooled = Procedure(source="standard (no zig-zag in the fitting runs)")
    means["*"] = pooled
    return means


def observation_kinds(targets: Sequence[Target]) -> list[str]:
    return [k for t in targets for k in t.kinds]


def measured_vector(targets: Sequence[Target]) -> np.ndarray:
    return np.array([v for t in targets for v in t.measured])


HEADING_REFERENCES = ("course", "facility")
"""About what a zig-zag's +-b checks are made (:func:`simulate_indices`): ``"course"``, the run's own course
(:attr:`Target.course_offset_deg`): in all 11 MARIN and HSVA zig-zags the measured heading offset of
:func:`mmg.manoeuvres.procedure.measure_procedure` is minus the heading at execute within 0.04 deg, i.e. both tanks
check the heading against the course they approached on; ``"facility"``, the facility's mean measured offset (issue
15's rule; an unseen facility gets none)."""


def steering_procedure(t: Target, procedures: dict[str, Procedure] | None,
                       heading_reference: str = "facility") -> Procedure | None:
    """The procedure a zig-zag target is steered with (None for a turn): its facility's from ``procedures``
    (``"*"`` for a facility not in it; None: the standard zig-zag), its heading checks about the run's own course
    (``heading_reference="course"``, where the run gives it) or that procedure's offset."""
    if t.manoeuvre != ZigZag.key:
        return None
    standard = Procedure(source="standard zig-zag")
    proc = standard if procedures is None else procedures.get(t.facility, procedures.get("*", standard))
    if procedures is not None and heading_reference == "course" and t.course_offset_deg is not None:
        proc = Procedure(t.course_offset_deg, proc.reversal_delay_s, proc.n_reversals,
                         f"{proc.source}; heading about the run's course")
    return proc


def _steered(t: Target, procedures, heading_reference: str):
    """The manoeuvre a target is simulated with: a zig-zag steered by :func:`steering_procedure`; a turn as it is."""
    proc = steering_procedure(t, procedures, heading_reference)
    if proc is None:
        return from_attrs({"manoeuvre": t.manoeuvre, "rudder_angle_deg": t.rudder_deg, "first_rudder": t.first})
    return proc.zigzag(t.rudder_deg, t.heading_deg, first=t.first, overshoots=2)


NEUTRAL_HELMS = (False, True, "balanced")
"""The runs' rudder neutral angle in an index fit: the set's (False), each run's approach helm (True), or the angle at
which each coefficient sample runs straight at that helm with its propeller moment (``"balanced"``)."""


def check_neutral_helm(neutral_helm) -> None:
    """Refuse a ``neutral_helm`` that is not one of :data:`NEUTRAL_HELMS`."""
    if not any(neutral_helm is h or (isinstance(h, str) and neutral_helm == h) for h in NEUTRAL_HELMS):
        raise ValueError(f"neutral_helm must be False, True or 'balanced', got {neutral_helm!r}")


def simulate_indices(ship: Ship, coefficients: Coefficients, targets: Sequence[Target],
                     procedures: dict[str, Procedure] | None = None, heading_reference: str = "facility",
                     neutral_helm: bool | str = False) -> tuple[np.ndarray, np.ndarray]:
    """Indices ``(sample, observation)`` of every target for every coefficient sample, and the
    ``(sample, target)`` divergence flags (a diverged sample's indices are NaN). One batched
    simulation per target, at its approach speed; zig-zags steered by ``procedures[facility]``
    (``"*"`` for an unknown facility; None: the standard zig-zag), about the run's own course or the facility's
    mean offset (``heading_reference``, :data:`HEADING_REFERENCES`). ``neutral_helm``: each run's rudder neutral
    angle delta_0 is the rudder it held on its approach (:attr:`Target.approach_rudder_deg`), replacing the set's;
    ``"balanced"``: the neutral angle at which each sample runs straight at that helm with its own propeller moment
    N'_P0 (:func:`mmg.model.forces.balancing_neutral_angle`; the approach helm where N'_P0 = 0), so that the moment
    is not counted on top of the helm that balanced it (:data:`NEUTRAL_HELMS`)."""
    if heading_reference not in HEADING_REFERENCES:
        raise ValueError(f"heading_reference must be one of {', '.join(HEADING_REFERENCES)}, got {heading_reference!r}")
    check_neutral_helm(neutral_helm)
    columns, flags = [], []
    for t in targets:
        at_speed = ship.with_particulars(U0=t.approach_speed)
        batch = coefficients
        if neutral_helm and t.approach_rudder_deg is not None:
            helm = math.radians(t.approach_rudder_deg)
            d0 = helm if neutral_helm is True else balancing_neutral_angle(at_speed.particulars, coefficients.columns(),
                                                                           helm)
            batch = coefficients.replace(delta_0=d0, **({NEUTRAL_TRIM: 0.0} if NEUTRAL_TRIM in coefficients else {}))
        traj = simulate(at_speed, batch, _steered(t, procedures, heading_reference))
        values = _measured(traj, t.manoeuvre)
        diverged = np.asarray(traj["diverged"].values, dtype=bool)
        values[diverged] = np.nan
        columns.append(values)
        flags.append(diverged)
    return np.concatenate(columns, axis=1), np.stack(flags, axis=1)
