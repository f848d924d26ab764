"""Held-out prediction of every measured free-running run, for validation.md, bands.md and zigzag_growth.md.

The main job fits the index calibration (:mod:`surrogate.calibration.index_fit`) once, on every MARIN and
HSVA run found, with the job's least-squares identification as the prior (its covariance times
:data:`~surrogate.calibration.index_calibration.DEFAULT_PRIOR_SCALE`). Each run's held-out prediction is the
linearised leave-one-out one of that fit (the prediction minus the exact leave-one-out residual of
the linearised, regularised fit, e_i / (1 - h_ii)); its band is the fit's band (posterior
parameter draws plus the model-form discrepancy) moved onto it. The turning runs are predicted as calibrate predicts
them (:data:`~surrogate.calibration.index_calibration.DEFAULT_TURNS`): from a second, turn-neutral fit of the same
runs, whose leave-one-out residuals they take. ``benchmarks/holdout_cv.py``
refits for every held-out run instead, and compares every coefficient source; the README gives its
figures.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from reports.figures import pyplot, save_figure
from reports.index_text import label
from reports.markdown import fixed, image, table, write_csv
from reports.vocabulary import MARIN_SIDES


def kind_text(kind: str) -> str:
    """An index kind of the calibration (``os1``, ``advance``, ...) in words: the label of the index it is
    (:data:`surrogate.index_fit.INDEX_KINDS`)."""
    from surrogate.calibration.index_targets import INDEX_KINDS

    return label({k: index for kinds in INDEX_KINDS.values() for k, index in kinds.items()}[kind])


@dataclass
class Holdout:
    """The job's held-out predictions (``rows``: one per run and index) and what the fit found."""

    rows: pd.DataFrame
    discrepancy: dict
    procedures: dict
    prior: str
    n_runs: int
    fitted_directions: int
    note: str = ""
    turn_directions: int | None = None
    """The directions the turn-neutral fit that predicts the turns fitted (None: the turns from the main fit)."""


def available_runs(ship, folders=None) -> tuple[list, list[str]]:
    """Every MARIN and HSVA run found (as :class:`~surrogate.calibration.index_targets.Target`), and the names missing.

    The job asks for them in several stages: each file is read once per process while it is unchanged (its path,
    size and modification time; the targets are frozen)."""
    from mmg.io.data_paths import HSVA_RUNS, MARIN_RUNS
    from mmg.io.runs import find_run

    found, missing = [], []
    for name in MARIN_RUNS + HSVA_RUNS:
        try:
            path = find_run(name, folders).resolve()
        except FileNotFoundError:
            missing.append(name)
            continue
        stat = path.stat()
        found.append((name, str(path), stat.st_size, stat.st_mtime_ns))
    where = None if folders is None else tuple(str(f) for f in folders)
    return [_target(entry, float(ship.particulars.Lpp), where) for entry in found], missing


@functools.lru_cache(maxsize=64)
def _target(entry: tuple, Lpp: float, folders: tuple | None):
    """The :class:`~surrogate.calibration.index_targets.Target` of the run ``(name, path, size, mtime)`` found in
    ``folders``."""
    from mmg.io.runs import read_run_for
    from surrogate.calibration.index_targets import target_of

    return target_of(read_run_for(entry[0], Lpp, folders), entry[0])


def compute(ship, estimator, folders=None, n_samples: int = 100, seed: int = 1) -> Holdout | None:
    """The held-out predictions of every run found, with ``estimator`` (a fitted identifier) as the prior."""
    from surrogate.calibration.captive_prior import CaptivePrior
    from surrogate.calibration.index_calibration import calibration_prior, turn_calibration_prior
    from surrogate.calibration.index_fit import fit_indices
    from surrogate.calibration.index_prediction import predict_targets
    from surrogate.calibration.index_targets import observation_kinds

    targets, missing = available_runs(ship, folders)
    if len(targets) < 3:
        return None
    captive = CaptivePrior.from_estimator(estimator, ship, "the job's least-squares identification")
    prior = calibration_prior(captive, ship)
    fit = fit_indices(ship, targets, prior)  # calibrate's steering: each run's course and approach helm
    rows = pd.DataFrame(predict_targets(ship, fit, targets, n_samples=n_samples, seed=seed).rows).assign(set="main")
    kinds = observation_kinds(targets)
    assert list(rows["kind"]) == kinds
    loo = fit.loo_residuals.copy()
    turning = [t for t in targets if t.manoeuvre == "turning"]
    turn_fit = (fit_indices(ship, targets, turn_calibration_prior(captive, ship), turn_neutral=True) if turning
                else None)  # calibrate's per-kind turns, with its turning set's prior
    if turn_fit is not None:
        turn = np.array([t.manoeuvre == "turning" for t in targets for _ in t.kinds])
        turn_rows = pd.DataFrame(predict_targets(ship, turn_fit, turning, n_samples=n_samples, seed=seed).rows)
        for column in turn_rows.columns:
            rows.loc[turn, column] = turn_rows[column].to_numpy()
        rows.loc[turn, "set"] = "turning"
        loo[turn] = turn_fit.loo_residuals[turn]
    held = rows["measured"].to_numpy() - loo
    shift = held - rows["predicted"].to_numpy()
    rows = rows.assign(fitted=rows["predicted"], predicted=held, lower=rows["lower"] + shift,
                       upper=rows["upper"] + shift)
    rows["inside"] = (rows["lower"] <= rows["measured"]) & (rows["measured"] <= rows["upper"])
    note = f"runs not found: {', '.join(missing)}" if missing else ""
    return Holdout(rows, dict(fit.discrepancy), {f: vars(p) for f, p in fit.procedures.items()}, prior.label,
                   len(targets), int(fit.directions.shape[1]), note,
                   None if turn_fit is None else int(turn_fit.directions.shape[1]))


def figure(holdout: Holdout, path: Path) -> None:
    """Every held-out index: the measured value against the predicted band (parameter part darker)."""
    plt = pyplot()
    rows = holdout.rows
    units = [u for u in ("deg", "Lpp") if (rows["units"] == u).any()]
    fig, axes = plt.subplots(1, len(units), figsize=(11, 4.2), squeeze=False,
                             gridspec_kw={"width_ratios": [max((rows["units"] == u).sum(), 1) for u in units]})
    for ax, unit in zip(axes[0], units):
        sub = rows[rows["units"] == unit].reset_index(drop=True)
        x = np.arange(len(sub))
        ax.vlines(x, sub["lower"], sub["upper"], color="0.7", lw=6, label="95 % band (parameter + model form)")
        ax.vlines(x, sub["predicted"] - sub["parameter_halfwidth"], sub["predicted"] + sub["parameter_halfwidth"],
                  color="C0", lw=6, label="parameter part")
        ax.plot(x, sub["predicted"], "_", color="k", ms=12, label="held-out prediction")
        ax.scatter(x, sub["measured"], c=np.where(sub["inside"], "C2", "C3").tolist(), s=18, zorder=3,
                   label="measured (green: inside the band, red: outside)")
        ax.set_xticks(x, [f"{r.run} {r.kind}" for r in sub.itertuples()], rotation=70, fontsize=7)
        ax.set_ylabel(f"index [{unit}]")
        if unit == "deg":  # overshoots are >= 0 by definition; lengths take the range of their data
            ax.set_ylim(bottom=0)
        ax.grid(axis="y", alpha=0.3)
    handles, labels = axes[0][0].get_legend_handles_labels()
    fig.legend(handles, labels, fontsize=7, loc="upper center", ncol=4, bbox_to_anchor=(0.5, 0.95))
    fig.suptitle(f"Held-out predictions of {holdout.n_runs} free-running runs (linearised leave-one-out)", fontsize=10,
                 y=1.02)
    save_figure(fig, path)


def summary(holdout: Holdout) -> dict:
    rows = holdout.rows
    err = (rows["predicted"] - rows["measured"]).abs()
    deg = rows["units"] == "deg"
    return {"mae": {k: float(err[rows["kind"] == k].mean()) for k in dict.fromkeys(rows["kind"])},
            "coverage": float(rows["inside"].mean()), "n": int(len(rows)),
            "median_halfwidth_deg": float(rows.loc[deg, "halfwidth"].median()) if deg.any() else math.nan}


def validation_section(holdout: Holdout | None, out: Path, files: list) -> list[str]:
    """The held-out section of validation.md (its CSV table and figure are added to ``files``)."""
    if holdout is None:
        return ["## Held-out prediction of the free-running runs", "",
                "*Not computed*: fewer than three measured free-running runs were found (set `MMGUQ_DATA`).", ""]
    s = summary(holdout)
    csv = write_csv(holdout.rows, out / "validation_holdout.csv")
    png = out / "validation_holdout.png"
    figure(holdout, png)
    files += [csv, png]
    lines = ["## Held-out prediction of the free-running runs", "",
             f"Each of the {holdout.n_runs} MARIN and HSVA runs predicted by the index calibration fitted to the others "
             f"(prior: {holdout.prior}; {holdout.fitted_directions} coefficient directions fitted; zig-zags steered with "
             "their facility's measured reversal delay, each checked about its own approach course; each run's rudder "
             "neutral angle the helm it held on its approach)"
             + ("" if holdout.turn_directions is None else
                f"; the turns, as `mmguq calibrate` predicts them, from a second fit of the same runs in which only the "
                f"directions that leave the 35 deg turns unchanged are fitted ({holdout.turn_directions} fitted; the "
                "set a calibrated file holds for turning circles)")
             + ". Linearised leave-one-out from each fit; "
             "`python benchmarks/holdout_cv.py` refits for every run and compares every coefficient source. "
             "Mean absolute error: " + ", ".join(f"{kind_text(k)} {fixed(v, 2)}" for k, v in s["mae"].items())
             + f" (overshoots in deg, advance and tactical diameter in Lpp). The measured value lies inside its 95 % band "
             f"for {int(holdout.rows['inside'].sum())} of {s['n']} held-out indices ({100 * s['coverage']:.0f} %); "
             f"median overshoot band ±{fixed(s['median_halfwidth_deg'], 2)} deg.", ""]
    if holdout.note:
        lines += [holdout.note + ".", ""]
    rows = [[f"{r.run} ({MARIN_SIDES[r.run]})" if r.run in MARIN_SIDES else r.run, f"{kind_text(r.kind)} [{r.units}]",
             fixed(r.measured, 2), fixed(r.predicted, 2),
             f"[{fixed(r.lower, 2)}, {fixed(r.upper, 2)}]", "yes" if r.inside else "no",
             fixed(r.parameter_halfwidth, 2), fixed(r.discrepancy_halfwidth, 2)] for r in holdout.rows.itertuples()]
    lines += [table(rows, ["run", "index", "measured", "held-out prediction", "95 % band", "inside",
                           "± parameter", "± model form"]), "", image(png, "held-out predictions"), "",
              "*Each held-out index of each run: the prediction (black), its 95 % band (grey: parameter and model form; "
              "blue: the parameter part alone) and the measured value; overshoots in deg from 0, lengths in Lpp over the "
              "range of their values.*", "",
              "Table: [`validation_holdout.csv`](validation_holdout.csv).", ""]
    return lines


def model_form_lines(holdout: Holdout | None, kinds=("os1", "os2")) -> list[str]:
    """A paragraph for bands.md and zigzag_growth.md: the model-form part of the band beside the parameter part."""
    if holdout is None:
        return ["*Model-form part of the band*: not estimated (no measured free-running runs found; set `MMGUQ_DATA`).",
                ""]
    rows = holdout.rows
    parts = []
    for k in kinds:
        sub = rows[rows["kind"] == k]
        if sub.empty:
            continue
        parts.append([kind_text(k), sub["units"].iloc[0], fixed(float(sub["parameter_halfwidth"].median()), 2),
                      fixed(float(sub["discrepancy_halfwidth"].median()), 2)])
    return ["**Parameter against model-form uncertainty.** Estimated on the measured free-running runs "
            "(validation.md, held-out section): the ± half-widths of the 95 % band from the calibrated coefficients' "
            "posterior (parameter) and from the model-form discrepancy, each the median over the runs. Where the "
            "second dominates, better coefficients cannot narrow the band: the model form (terms the MMG polynomials "
            "lack, the facility's steering) explains the drift from the measurement.", "",
            table(parts, ["index", "unit", "± parameter", "± model form"]), ""]
