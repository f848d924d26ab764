"""Runs nobody fitted: leave-one-run-out cross-validation of the index fit, the transfer from one facility's runs to
another's, and the scores of their predictions (mean absolute errors, coverage of the 95 % bands, their half-widths,
the interval score)."""

from __future__ import annotations

import math
from dataclasses import replace
from typing import Sequence

import numpy as np

from mmg.ship import Ship
from surrogate.calibration.captive_prior import CaptivePrior
from surrogate.calibration.index_fit import fit_indices
from surrogate.calibration.index_prediction import BAND_SAMPLES, predict_targets
from surrogate.calibration.index_targets import PUBLISHED_UNCERTAINTY, UNNAMED_FACILITY, Target, facility_procedures


TRANSFER_STEERING = ("own-facility", "fitted")
"""How a predicted zig-zag of a facility no fitted zig-zag came from is steered (a facility transfer's, and calibrate's
predicted runs of a new facility): ``"own-facility"`` (the default), each with its own facility's procedure measured on
that facility's other predicted zig-zags (cross-fitted: never its own run), as leave-one-run-out steers a held-out
zig-zag with its facility's procedure from the other runs; the fitted facilities' pooled one (``"*"`` of
:func:`~surrogate.calibration.index_targets.facility_procedures`) where the facility has no other or is not named
(:data:`~surrogate.calibration.index_targets.UNNAMED_FACILITY`: such runs may come from different tanks, so none
steers another); ``"fitted"``, always the fitted facilities' pooled one (the earlier default).

The reversal delay is the tank's autopilot (HSVA's nine runs 0.26-0.29 s each, MARIN's two 0.13-0.15 s), an input of
the trial as its approach speed and rudder are, not a property of the hull: a prediction of a tank's zig-zag steers as
that tank steers wherever the tank's runs say how. Only the other runs' rudder and heading timing enter
(:func:`mmg.manoeuvres.procedure.measure_procedure`), never an index of theirs. HSVA's nine zig-zags fitted, MARIN's
20/20 overshoots come out +0.82 / +1.72 / +1.91 / +0.58 deg against +1.43 / +2.11 / +2.48 / +0.92 with HSVA's delay
(zz_20 os1, os2, zz_-20 os1, os2; benchmarks/holdout_cv.py ``--transfer``), the turns unchanged. Cross-validated over
the 11 MARIN and HSVA zig-zags (each held out, the same fit to the other 12 runs steered each way of
:data:`STEERING_RULES`; ``--steering-cv``, band seeds 1 / 2 / 3): first / second overshoots 0.39 / 0.485 deg off with
the own facility's procedure, 0.62 / 0.446 with the facilities' mean delay, 0.84 / 0.59 with the other facility's;
coverage 0.955 / 0.909 / 0.773; interval score 2.78 / 3.57 / 5.19 (benchmarks/results/holdout_cv_steering.json)."""
TRANSFER_STEERING_TEXT = {"own-facility": "its facility's procedure measured on that facility's other predicted "
                                          "zig-zags, where there are any (else the fitted facilities' mean)",
                          "fitted": "the fitted facilities' mean procedure"}
"""What each of :data:`TRANSFER_STEERING` steers a zig-zag of a facility no fitted zig-zag came from with."""
TURN_TREATMENTS = ("calibrated", "turn-neutral")
"""How the turning indices are predicted: from the calibrated set itself, or from a fit of the same runs in which only
the directions that leave the 35 deg turns unchanged are fitted (``turn_neutral``) while the zig-zags still come from
the calibrated set (a per-kind treatment, chosen by leave-one-run-out: benchmarks/holdout_cv.py ``@per-kind``)."""


def check_turns(turns: str, fit_options: dict, turn_prior=None) -> None:
    """Refuse a ``turns`` that is not one of :data:`TURN_TREATMENTS`, per-kind turns with a turn-neutral main
    fit (``fit_options``' ``turn_neutral``), and a ``turn_prior`` (the turning fit's own prior) without per-kind
    turns."""
    if turns not in TURN_TREATMENTS:
        raise ValueError(f"turns must be one of {', '.join(TURN_TREATMENTS)}, got {turns!r}")
    if turn_prior is not None and turns != "turn-neutral":
        raise ValueError("a turn prior is the prior of the turn-neutral fit that predicts the turns: it needs "
                         f"turns='turn-neutral', got turns={turns!r}")
    if turns == "turn-neutral" and fit_options.get("turn_neutral"):
        raise ValueError("turns='turn-neutral' predicts the turns from a turn-neutral fit beside the calibrated one; "
                         "turn_neutral=True already makes the calibrated fit turn-neutral: give one of them, or "
                         "give turns='calibrated' with it")


def predict_in_order(ship: Ship, groups, names: Sequence[str], **options) -> list[dict]:
    """The rows of :func:`predict_targets` for each ``(fit, targets, procedures)`` of ``groups`` (``options``: its
    other arguments), the runs in the order of ``names``, whichever fit predicted them."""
    rows = [r for fit, some, procedures in groups if some
            for r in predict_targets(ship, fit, some, procedures=procedures, **options).rows]
    order = {name: k for k, name in enumerate(names)}
    return sorted(rows, key=lambda r: order[r["run"]])  # stable: each run's indices in their order


def _fits(ship: Ship, fitted: Sequence[Target], prior: CaptivePrior, predicted: Sequence[Target], turns: str,
          fit_options: dict, turn_prior: CaptivePrior | None = None) -> list[tuple]:
    """``(fit, targets)`` pairs that predict ``predicted`` as ``turns`` says (:data:`TURN_TREATMENTS`): one fit for
    all, or the turning runs from the turn-neutral fit (from ``turn_prior`` where given, else ``prior``); the
    calibrated fit first."""
    check_turns(turns, fit_options, turn_prior)
    turning = [t for t in predicted if t.manoeuvre == "turning"] if turns == "turn-neutral" else []
    others = [t for t in predicted if t not in turning]
    pairs = [(fit_indices(ship, fitted, prior, **fit_options), others)] if others or not turning else []
    if turning:
        pairs.append((fit_indices(ship, fitted, prior if turn_prior is None else turn_prior,
                                  **{**fit_options, "turn_neutral": True}), turning))
    return pairs


def held_out_rows(ship: Ship, fitted: Sequence[Target], held: Target, prior: CaptivePrior, *, n_samples: int = BAND_SAMPLES,
                  seed: int = 1, turns: str = "calibrated", turn_prior: CaptivePrior | None = None,
                  **fit_options) -> list[dict]:
    """``held`` predicted by a fit to ``fitted`` (:func:`predict_targets`'s rows; ``turns``: :data:`TURN_TREATMENTS`;
    ``turn_prior``: the turn-neutral fit's own prior)."""
    return [r for fit, predicted in _fits(ship, fitted, prior, [held], turns, fit_options, turn_prior)
            for r in predict_targets(ship, fit, predicted, n_samples=n_samples, seed=seed).rows]


def leave_one_out(ship: Ship, targets: Sequence[Target], prior: CaptivePrior, *, n_samples: int = BAND_SAMPLES,
                  seed: int = 1, progress=None, turns: str = "calibrated", turn_prior: CaptivePrior | None = None,
                  **fit_options) -> list[dict]:
    """Each run predicted by a fit to all the others (its facility's procedure and the discrepancy
    from those others too); one row per held-out index (:func:`predict_targets`'s rows). ``turns``: how a held-out
    turn is predicted (:data:`TURN_TREATMENTS`; ``turn_prior``: the turn-neutral fit's own prior)."""
    targets = tuple(targets)
    rows = []
    for i, held in enumerate(targets):
        rows += held_out_rows(ship, targets[:i] + targets[i + 1:], held, prior, n_samples=n_samples, seed=seed,
                              turns=turns, turn_prior=turn_prior, **fit_options)
        if progress is not None:
            progress(i + 1, len(targets))
    return rows


STEERING_RULES = ("own-facility", "pooled", "other-facility")
"""How :func:`steering_leave_one_out` steers a held-out zig-zag: with its own facility's procedure from the other runs
(leave-one-run-out's, and :data:`TRANSFER_STEERING`'s default for a facility no fitted zig-zag came from), with the
fitted facilities' mean reversal delay and no heading offset (what ``"fitted"`` gives such a facility), or with the
other facility's procedure alone (a transfer's ``"fitted"`` with one fitted facility)."""


def steering_leave_one_out(ship: Ship, targets: Sequence[Target], prior: CaptivePrior, *,
                           n_samples: int = BAND_SAMPLES, seed: int = 1, turns: str = "calibrated",
                           turn_prior: CaptivePrior | None = None, **fit_options) -> dict[str, list[dict]]:
    """Leave-one-run-out of each zig-zag, the same fit to the other runs predicting it steered each way of
    :data:`STEERING_RULES` (``{rule: rows}``; the turns are not predicted): how much a facility's own steering is
    worth to a prediction of its runs. Needs zig-zags of at least two facilities."""
    targets = tuple(targets)
    if len({t.facility for t in targets if t.procedure is not None}) < 2:
        raise ValueError("steering_leave_one_out compares facilities' steering: it needs zig-zags of two facilities")
    out = {rule: [] for rule in STEERING_RULES}
    for i, held in enumerate(targets):
        if held.procedure is None:
            continue
        fit = _fits(ship, targets[:i] + targets[i + 1:], prior, [held], turns, fit_options, turn_prior)[0][0]
        own = fit.procedures  # its "*": the facilities' mean delay, what a facility not in it is steered with
        others = [f for f in own if f not in ("*", held.facility)]
        steer = {"own-facility": own, "pooled": {**own, held.facility: own["*"]},
                 "other-facility": {**own, held.facility: own[others[0]]} if len(others) == 1 else None}
        for rule, procedures in steer.items():
            if procedures is not None:
                out[rule] += predict_targets(ship, fit, [held], procedures=procedures, n_samples=n_samples,
                                             seed=seed).rows
    return out


def nested_leave_one_out(ship: Ship, targets: Sequence[Target], candidates: dict, *, n_samples: int = BAND_SAMPLES,
                         seed: int = 1, progress=None) -> tuple[list[dict], dict]:
    """Leave-one-run-out with the choice among ``candidates`` (``{name: options}``, each :func:`leave_one_out`'s
    keyword arguments, ``prior`` included) made inside each fold: the candidate with the lowest mean interval score
    of leave-one-run-out over the other runs (the first in ``candidates``' order on a tie) predicts the held-out run.
    Returns the held-out rows and, per run, the candidate chosen and every candidate's inner score. How far these
    rows' scores are from the chosen candidate's plain leave-one-out is how optimistic choosing on the same runs
    was."""
    if not candidates:
        raise ValueError("nested leave-one-out needs at least one candidate")
    targets = tuple(targets)
    rows, choices = [], {}
    for i, held in enumerate(targets):
        rest = targets[:i] + targets[i + 1:]
        inner = {name: summarise(leave_one_out(ship, rest, n_samples=n_samples, seed=seed, **options))
                 ["interval_score"] for name, options in candidates.items()}
        best = min(inner, key=inner.get)  # dicts keep their order: the first of equal scores
        choices[held.name] = {"chosen": best, "inner_interval_score": inner}
        rows += [{**r, "chosen": best} for r in held_out_rows(ship, rest, held, n_samples=n_samples, seed=seed,
                                                                 **candidates[best])]
        if progress is not None:
            progress(i + 1, len(targets))
    return rows, choices


def facility_transfer(ship: Ship, targets: Sequence[Target], prior: CaptivePrior, *, fit_facility: str = "HSVA",
                      predict_facility: str = "MARIN", n_samples: int = BAND_SAMPLES, seed: int = 1,
                      unmeasured: str = "published", turns: str = "calibrated", steering: str = "own-facility",
                      turn_prior: CaptivePrior | None = None, **fit_options):
    """Fit one facility's runs and predict another's, every index: ``(fit, rows)``, the rows of
    :func:`predict_targets` with ``error_pct`` (100 (predicted - measured) / measured), ``fit`` the first of
    :func:`_fits` (the calibrated one, unless only turns are predicted from the turn-neutral fit). An
    index kind the fitted facility never measured (HSVA ran no turns) gets the stated discrepancy of ``unmeasured``; each
    of the other facility's zig-zags is steered with that facility's procedure measured on its other zig-zags
    (``steering``, :data:`TRANSFER_STEERING`).
    ``turns``: how the turns are predicted (:data:`TURN_TREATMENTS`; ``turn_prior``: the turn-neutral fit's own prior);
    ``steering``: whose procedure steers the predicted zig-zags."""
    check_steering(steering)
    fitted = [t for t in targets if t.facility == fit_facility]
    predicted = [t for t in targets if t.facility == predict_facility]
    if not fitted or not predicted:
        raise ValueError(f"a facility transfer needs runs of {fit_facility} and {predict_facility}; the runs are of "
                         f"{', '.join(sorted({t.facility for t in targets}))}")
    pairs = _fits(ship, fitted, prior, predicted, turns, fit_options, turn_prior)
    groups = steer_groups([(fit, some, None) for fit, some in pairs], predicted, steering)
    rows = predict_in_order(ship, groups, [t.name for t in predicted], n_samples=n_samples, seed=seed,
                            unmeasured=unmeasured)
    for r in rows:
        r["error_pct"] = 100.0 * (r["predicted"] - r["measured"]) / r["measured"]
    return pairs[0][0], rows


def check_steering(steering: str) -> None:
    """Refuse a ``steering`` that is not one of :data:`TRANSFER_STEERING`."""
    if steering not in TRANSFER_STEERING:
        raise ValueError(f"steering must be one of {', '.join(TRANSFER_STEERING)}, got {steering!r}")


def steer_groups(groups, predicted: Sequence[Target], steering: str = "own-facility") -> list[tuple]:
    """``groups`` (``(fit, targets, procedures)`` of :func:`predict_in_order`) with each zig-zag of a facility its fit
    has no procedure of taken out to a group of its own, steered with its facility's procedure measured on the other
    zig-zags of ``predicted`` (:data:`TRANSFER_STEERING`; ``"fitted"``: the groups as they are)."""
    check_steering(steering)
    if steering == "fitted":
        return list(groups)
    out = []
    for fit, some, procedures in groups:
        if not some:
            continue
        known = fit.procedures if procedures is None else procedures
        rest = []
        for t in some:
            own = (_own_procedures(known, t, predicted)
                   if t.procedure is not None and t.facility not in known and t.facility != UNNAMED_FACILITY else None)
            if own is None:
                rest.append(t)
            else:
                out.append((fit, [t], own))
        if rest:
            out.append((fit, rest, procedures))
    return out


def _own_procedures(procedures: dict, target: Target, predicted: Sequence[Target]) -> dict | None:
    """``procedures`` with ``target``'s facility's measured on its other ``predicted`` zig-zags (None: it has
    no other, and the fitted facilities' pooled procedure steers it)."""
    others = [t for t in predicted if t.facility == target.facility and t is not target and t.procedure is not None]
    if not others:
        return None
    own = facility_procedures(others)[target.facility]
    names = ", ".join(t.name for t in others)
    return {**procedures, target.facility: replace(own, source=f"{target.facility}'s measured on {names} (not fitted)")}


def interval_score(row: dict, level: float = 0.95) -> float:
    """The interval score of a row's band (Gneiting & Raftery 2007, eq. 43), in units of the kind's
    published experimental uncertainty: width plus 2/alpha times the miss; lower is better. It
    rewards narrow bands and punishes misses, so a method cannot win it by covering with huge bands."""
    alpha = 1.0 - level
    lo, hi, y = row["lower"], row["upper"], row["measured"]
    score = (hi - lo) + 2.0 / alpha * (max(lo - y, 0.0) + max(y - hi, 0.0))
    return float(score / PUBLISHED_UNCERTAINTY[row["kind"]])


def has_band(row: dict) -> bool:
    """Whether a prediction row's band is a 95 % interval (not the range of too few draws, :mod:`mmg.intervals`)."""
    return row.get("band_kind", "interval") == "interval"


def summarise(rows: Sequence[dict]) -> dict:
    """Held-out metrics of prediction rows: MAE per kind, coverage of the bands, median half-widths,
    the mean interval score (:func:`interval_score`)."""
    missing = [r for r in rows if not math.isfinite(r["predicted"])]
    rows = [r for r in rows if math.isfinite(r["predicted"])]
    by = {}
    for r in rows:
        by.setdefault(r["kind"], []).append(r)
    mae = {k: float(np.mean([abs(r["predicted"] - r["measured"]) for r in rs])) for k, rs in by.items()}
    bias = {k: float(np.mean([r["predicted"] - r["measured"] for r in rs])) for k, rs in by.items()}
    deg = [r for r in rows if r["units"] == "deg"]
    banded = [r for r in rows if has_band(r)]  # a range of too few draws is no 95 % band: no coverage from it
    return {
        "mae_deg": {k: mae[k] for k in ("os1", "os2") if k in mae},
        "mae_lpp": {k: mae[k] for k in ("advance", "tactical_diameter") if k in mae},
        "bias": bias,
        "coverage_95": float(np.sum([r["inside"] for r in banded]) / (len(banded) + len(missing)))
        if banded or missing else float("nan"),
        "coverage_95_by_kind": {k: float(np.mean([r["inside"] for r in rs if has_band(r)])) if any(map(has_band, rs))
                                else float("nan") for k, rs in by.items()},
        "median_band_width_deg": float(np.median([r["halfwidth"] for r in deg])) if deg else float("nan"),
        "median_parameter_halfwidth_deg": float(np.median([r["parameter_halfwidth"] for r in deg])) if deg else float("nan"),
        "median_discrepancy_halfwidth_deg": float(np.median([r["discrepancy_halfwidth"] for r in deg])) if deg else float("nan"),
        "median_band_width_lpp": float(np.median([r["halfwidth"] for r in rows if r["units"] == "Lpp"]))
        if any(r["units"] == "Lpp" for r in rows) else float("nan"),
        "interval_score": float(np.mean([interval_score(r) for r in rows])) if rows else float("nan"),
        "n_indices": len(rows),
        "not_predicted": [f"{r['run']} {r['kind']}" for r in missing],
        "diverged_samples": int(sum(r["diverged_samples"] for r in rows)),
    }
