"""validation.md's facility transfer, and where calibration does worse than its captive prior, with the reason.

**Facility transfer** (:func:`surrogate.calibration.held_out.facility_transfer`): the index calibration fitted to
HSVA's nine zig-zags only, with the job's least-squares prior, predicts MARIN's four runs (every index: measured,
predicted, error, 95 % band with its parameter and model-form parts); the turns, as ``mmguq calibrate`` predicts
them, from the turn-neutral fit of the same runs with the turning set's prior (the HMRI propeller moment N'_P0,
:data:`~surrogate.calibration.index_calibration.TURN_ASYMMETRY`, balanced at each run's approach helm). HSVA ran no turn, so the turns' model form is
the stated discrepancy of an index kind no fitted run measured (the standard uncertainty of the published experiments,
2 degrees of freedom), and each of MARIN's zig-zags is steered with MARIN's reversal delay measured on its other zig-zag
(:data:`~surrogate.calibration.held_out.TRANSFER_STEERING`: the tank's autopilot is an input of the trial, not of the
hull). One more fit of 9 runs: the full budget runs it, the quick one does not (and says so).

**Worse than the captive prior**: each index kind whose held-out error (validation.md's held-out section) is larger
calibrated than with the captive prior as it is, with the physical reason where the cross-validation of issue 21
found one: for the turns, one turn per side (each held-out turn is predicted from the other side's) and zig-zags that
ask for the opposite asymmetry to the turns'.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np
import pandas as pd

from reports.markdown import fixed, table, write_csv

PUBLISHED_TRANSFER = {"tc_35": {"advance": -1.8, "tactical_diameter": 6.2}, "tc_-35": {"advance": -2.0,
                                                                                       "tactical_diameter": 3.1}}
"""The same transfer published (Alexandersson et al. 2022, Ocean Eng. 266:112940: a VMM fitted to HSVA's zig-zags,
MARIN's turns predicted): error [%] of advance and tactical diameter."""
TURN_KINDS = ("advance", "tactical_diameter")
MATERIAL_SHIFT = 1.0
"""A fitted move of gamma_R- [prior std] from which the text names its effect on the port turn (a smaller one is only
stated)."""


@dataclass
class CaptiveComparison:
    """The captive prior as it is on every run (``captive``: run, kind, predicted), and the facility transfer
    (``transfer``: rows of :func:`~surrogate.calibration.held_out.facility_transfer`, None where not run)."""

    captive: pd.DataFrame
    prior: str
    transfer: pd.DataFrame | None = None
    fitted: tuple = ()
    shifts: dict | None = None
    """The transfer fit's move of gamma_R+- from the prior: ``{name: (prior, fitted, prior std)}``."""
    delays: dict | None = None
    """Reversal delays [s]: the fitted facility's (``"HSVA"``) and, per predicted zig-zag (``"MARIN"``), the one it was
    steered with and where that came from."""
    wall_s: float | None = None
    note: str = ""


def compute(ship, estimator, folders=None, n_samples: int = 100, seed: int = 1,
            transfer: bool = True) -> CaptiveComparison | None:
    """The captive prior's predictions of every run found, and (``transfer``) the HSVA-to-MARIN transfer."""
    from reports.holdout import available_runs
    from surrogate.calibration.captive_prior import CaptivePrior
    from surrogate.calibration.held_out import facility_transfer
    from surrogate.calibration.index_calibration import DEFAULT_TURNS, calibration_prior, turn_calibration_prior
    from surrogate.calibration.index_targets import observation_kinds, simulate_indices

    targets, _ = available_runs(ship, folders)
    if len(targets) < 3:
        return None
    identified = CaptivePrior.from_estimator(estimator, ship, "the job's least-squares identification")
    prior = calibration_prior(identified, ship)
    values, _ = simulate_indices(ship, prior.base, targets)  # as a user would run it: the standard manoeuvres
    captive = pd.DataFrame({"run": [t.name for t in targets for _ in t.kinds], "kind": observation_kinds(targets),
                            "side": [t.first for t in targets for _ in t.kinds], "predicted": values[0]})
    out = CaptiveComparison(captive, prior.label)
    if not transfer:
        out.note = "the facility transfer is run by the full budget only (one more fit of 9 runs)"
        return out
    if not {"HSVA", "MARIN"} <= {t.facility for t in targets}:
        out.note = "the facility transfer needs the HSVA and the MARIN runs; not all were found"
        return out
    t0 = time.perf_counter()
    fit, rows = facility_transfer(ship, targets, prior, n_samples=n_samples, seed=seed, turns=DEFAULT_TURNS,
                                  turn_prior=turn_calibration_prior(identified, ship))  # calibrate's turning set
    out.wall_s = time.perf_counter() - t0
    out.transfer, out.fitted = pd.DataFrame(rows), tuple(t.name for t in fit.targets)
    std = np.sqrt(np.diag(prior.covariance))
    out.shifts = {n: (float(prior.mean[j]), float(fit.mean[j]), float(std[j])) for j, n in enumerate(fit.names)
                  if n in ("gamma_R_minus", "gamma_R_plus")}
    steered = out.transfer.dropna(subset=["reversal_delay_s"]).drop_duplicates("run")
    out.delays = {"HSVA": fit.procedures["HSVA"].reversal_delay_s,
                  "MARIN": {r.run: (float(r.reversal_delay_s), r.steering) for r in steered.itertuples()}}
    return out


def _captive_error(comparison: CaptiveComparison, rows: pd.DataFrame) -> pd.Series:
    """|captive prior - measured| for each of ``rows`` (by run and kind)."""
    point = comparison.captive.set_index(["run", "kind"])["predicted"]
    keys = list(zip(rows["run"], rows["kind"]))
    return pd.Series([abs(point.get(k, np.nan) - m) for k, m in zip(keys, rows["measured"])], index=rows.index)


def transfer_section(comparison: CaptiveComparison | None, out, files: list) -> list[str]:
    """validation.md's facility transfer (its CSV table is added to ``files``)."""
    title = "## Facility transfer: fitted to HSVA's zig-zags, predicting MARIN's runs"
    if comparison is None or comparison.transfer is None:
        why = comparison.note if comparison is not None else "fewer than three measured free-running runs were found"
        return [title, "", f"*Not computed*: {why}.", ""]
    rows = comparison.transfer.assign(captive_error=lambda f: _captive_error(comparison, f))
    files.append(write_csv(rows, out / "validation_transfer.csv"))
    turns = rows[rows["kind"].isin(TURN_KINDS)]
    zigzags = rows[~rows["kind"].isin(TURN_KINDS)]
    cells = [[r.run, f"{r.kind.replace('_', ' ')} [{r.units}]", fixed(r.measured, 2), fixed(r.captive_error, 2),
              fixed(r.predicted, 2), f"{r.error_pct:+.1f} %", f"[{fixed(r.lower, 2)}, {fixed(r.upper, 2)}]",
              "yes" if r.inside else "no", fixed(r.parameter_halfwidth, 2),
              fixed(r.discrepancy_halfwidth, 2) + (" *" if r.discrepancy_source != "fitted runs" else ""),
              "yes" if abs(r.predicted - r.measured) > r.captive_error else "no"] for r in rows.itertuples()]
    worse = [f"{r.run} {r.kind.replace('_', ' ')}" for r in rows.itertuples()
             if abs(r.predicted - r.measured) > r.captive_error]
    anchor = "; ".join(f"{run} advance {v['advance']:+.1f} %, TD {v['tactical_diameter']:+.1f} %"
                       for run, v in PUBLISHED_TRANSFER.items())
    return [title, "",
            f"The index calibration fitted to the {len(comparison.fitted)} HSVA zig-zags alone "
            f"({', '.join(comparison.fitted)}; prior: {comparison.prior}) predicts the MARIN runs, a facility it "
            f"never saw ({comparison.wall_s:.1f} s; the turns, as `mmguq calibrate` predicts them, from the second fit "
            "of the same runs in which only the directions that leave the 35 deg turns unchanged are fitted). "
            "Turns: advance and tactical diameter within "
            f"{turns['error_pct'].abs().max():.1f} % (largest error), {int(turns['inside'].sum())} of {len(turns)} "
            f"inside their 95 % bands; 20/20 overshoots off by at most {(zigzags['predicted'] - zigzags['measured']).abs().max():.2f}"
            f" deg, {int(zigzags['inside'].sum())} of {len(zigzags)} inside. The published figure for the same "
            f"transfer (Alexandersson et al. 2022, a VMM fitted to HSVA's zig-zags): {anchor}.", "",
            table(cells, ["run", "index", "measured", "|captive prior - measured|", "predicted", "error", "95 % band",
                          "inside", "± parameter", "± model form", "worse than the captive prior"]), "",
            "\\* No HSVA run is a turn: the turns' model form is the stated discrepancy of an index kind no fitted run "
            "measured (the standard uncertainty of the published ±0.1 Lpp, read as 95 %: 0.05 Lpp, with 2 degrees of "
            "freedom: ±4.3 × 0.05 Lpp). "
            + _steering_text(comparison) + " Overshoots in deg, advance and tactical diameter in Lpp. "
            "Table: [`validation_transfer.csv`](validation_transfer.csv).", ""] + _transfer_worse(
                comparison, worse, bool(turns.eval("abs(predicted - measured) > captive_error").any()),
                bool(zigzags.eval("abs(predicted - measured) > captive_error").any()))


def _transfer_worse(comparison: CaptiveComparison, worse: list[str], turns_worse: bool,
                    zigzags_worse: bool) -> list[str]:
    """What the transfer predicts worse than the captive prior, and the reasons the data give."""
    if not worse:
        return ["No index of the transfer is predicted worse than by the captive prior.", ""]
    text = f"Worse than the captive prior: {', '.join(worse)}."
    if turns_worse:
        text += (" The turns: no HSVA run is a turn, and the turn-neutral fit that predicts them leaves them at the "
                 "captive prior's to first order; what differs from the prior's standard turn is the run's own "
                 "approach speed and helm, the propeller moment N'_P0 the turning set takes (balanced at that helm), "
                 "and the fit's second-order effect on the turns")
        shift = (comparison.shifts or {}).get("gamma_R_minus")
        if shift is not None:
            moved = (shift[1] - shift[0]) / shift[2]
            text += (f" (the zig-zags' own fit moves gamma_R- from {fixed(shift[0], 3)} to {fixed(shift[1], 3)}, "
                     f"{moved:+.1f} prior std" + (f", which would {'widen' if moved > 0 else 'tighten'} the port turn"
                                                   if abs(moved) >= MATERIAL_SHIFT else "") + ")")
    text += "."
    if zigzags_worse:
        text += (" The zig-zags: each is steered as MARIN steers (its reversal delay measured on MARIN's other "
                 "zig-zag); what is left is the facilities' own difference, 0.3-2.7 deg on the same manoeuvre between "
                 "the MARIN and HSVA SIMMAN 2008 runs, which HSVA's zig-zags alone cannot hold.")
    return [text, ""]


def _steering_text(comparison: CaptiveComparison) -> str:
    """How the transfer's predicted zig-zags were steered, with the delays."""
    delays = comparison.delays or {}
    each = "; ".join(f"{run} {fixed(d, 2)} s ({source.split(';')[0]})"
                     for run, (d, source) in (delays.get("MARIN") or {}).items())
    return ("MARIN's zig-zags are steered as MARIN steers where MARIN's other zig-zag measures it, never from the run "
            f"itself: reversal delay {each}, against HSVA's {fixed(delays.get('HSVA', math.nan), 2)} s (the tank's "
            "autopilot is an input of the trial, as its speed and rudder are: "
            "`surrogate.calibration.held_out.TRANSFER_STEERING`); each checked about its own approach course.")


def worse_section(comparison: CaptiveComparison | None, holdout) -> list[str]:
    """Each index kind whose held-out error is larger calibrated than with the captive prior as it is, and why."""
    if comparison is None or holdout is None:
        return []
    rows = holdout.rows
    calibrated = (rows["predicted"] - rows["measured"]).abs().groupby(rows["kind"], sort=False).mean()
    captive = _captive_error(comparison, rows).groupby(rows["kind"], sort=False).mean()
    units = rows.groupby("kind", sort=False)["units"].first()
    cells = [[k.replace("_", " "), units[k], fixed(captive[k], 3), fixed(calibrated[k], 3),
              "yes" if calibrated[k] > captive[k] else "no"] for k in calibrated.index]
    lines = ["## Where calibration does worse than its captive prior", "",
             "Mean absolute held-out error per index (the held-out section above) against that of the captive prior "
             "as it is (the job's least-squares set, the standard manoeuvres on every run).", "",
             table(cells, ["index", "unit", "captive prior", "calibrated (held out)", "worse"]), ""]
    worse = [k for k in calibrated.index if calibrated[k] > captive[k]]
    if not worse:
        return lines + ["No index is predicted worse calibrated than by the captive prior.", ""]
    for kind in worse:
        lines += [f"**{kind.replace('_', ' ')}**: {fixed(calibrated[kind], 3)} {units[kind]} calibrated against the "
                  f"captive prior's {fixed(captive[kind], 3)}." + ("" if kind in TURN_KINDS else
                  " No physical reason is established; the runs' errors are in `validation_holdout.csv`."), ""]
    if set(worse) & set(TURN_KINDS):
        lines += ["Why the turns: " + _turn_reason(comparison, rows), ""]
    return lines


def _turn_reason(comparison: CaptiveComparison, rows: pd.DataFrame) -> str:
    """Why calibration moves the turns away: one turn per side, and zig-zags that ask for the other asymmetry."""
    side = comparison.captive.drop_duplicates("run").set_index("run")["side"]
    turns = rows[rows["kind"] == "tactical_diameter"].assign(side=lambda f: f["run"].map(side))
    by = turns.groupby("side")
    if set(by.groups) != {"port", "starboard"} or by.size().max() != 1:
        return "The runs do not hold exactly one turn per side; no physical reason is established."
    t = by.first()
    fitted_port, measured_port = t.loc["port", "fitted"] < t.loc["starboard", "fitted"], \
        t.loc["port", "measured"] < t.loc["starboard", "measured"]
    text = (f"The runs hold one turn per side ({t.loc['port', 'run']} to port, {t.loc['starboard', 'run']} to "
            "starboard), so leave-one-run-out predicts each held-out turn from the other side's turn alone. Fitted to "
            f"every run, the calibrated ship turns {'tighter' if fitted_port else 'wider'} to port than to starboard "
            f"(tactical diameter {fixed(t.loc['port', 'fitted'], 2)} against {fixed(t.loc['starboard', 'fitted'], 2)} "
            f"Lpp); the measured ship turned {'tighter' if measured_port else 'wider'} to port "
            f"({fixed(t.loc['port', 'measured'], 2)} against {fixed(t.loc['starboard', 'measured'], 2)} Lpp). ")
    if fitted_port == measured_port:
        return text + "Both turn the same way round; no further reason is established."
    n_runs, n_turns = rows["run"].nunique(), turns["run"].nunique()
    text += (f"The fit, {n_runs - n_turns} of whose {n_runs} runs are zig-zags, gives the turns the opposite "
             "asymmetry to the measured one")
    shift = (comparison.shifts or {}).get("gamma_R_minus")
    if shift is not None:
        prior, fitted, std = shift
        moved = (fitted - prior) / std
        text += (f"; fitted to HSVA's zig-zags alone, gamma_R- (the flow straightening at the rudder where beta_R < 0) "
                 f"moves from {fixed(prior, 3)} to {fixed(fitted, 3)} ({moved:+.1f} prior std)")
        if abs(moved) >= MATERIAL_SHIFT:
            text += f", which {'widens' if moved > 0 else 'tightens'} the port turn"
    return text + (". No candidate asymmetry term (the rudder's neutral angle, the propeller's side force and yaw "
                   "moment) gives both signs under cross-validation (benchmarks/holdout_cv.py); more turning runs, a "
                   "second pair or 25 deg turns, would tell the model's error from the split's.")
