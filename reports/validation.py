"""Report 5, validation: simulated against measured indices (MARIN, SIMMAN 2008), overlaid runs, the IMO verdict.

Each identified coefficient set (and the truth, for virtual data) is simulated through the four
MARIN manoeuvres at its own self-propulsion point: ``tc_-35`` is the 35 deg turn to starboard,
``tc_35`` to port, ``zz_-20`` the 20/20 zig-zag with the first rudder to starboard, ``zz_20`` to
port (SIMMAN's rudder sign is the opposite of MMG's). Indices come from the same code for both
(:mod:`mmg.indices`); lengths in Lpp, so the model-scale simulation and the full-scale
measurement compare directly. The IMO verdict (MSC.137(76)) takes each criterion on the worse side of
the simulated 35 deg turns and 10/10 and 20/20 zig-zags to both sides (the job's IMO trial), with L/V at
full scale.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd

import mmg
from mmg.indices.columns import index_column
from mmg.indices.imo import worse_side
from mmg.manoeuvres.registry import manoeuvre_class
from mmg.manoeuvres.studies import study
from reports.band_parts import model_form_columns
from reports import transfer
from reports.figures import approach_frame, pyplot, rudder_trace, save_figure
from reports.holdout import validation_section
from reports.manoeuvre_plots import TRACK_POINTS, clip_to_turn
from reports.markdown import code, fixed, image, table, write_csv, write_text
from reports.vocabulary import COLORS, MEASURED_RUN, METHOD_NAMES, TURNING_35, VALIDATION_RUNS, ZIGZAG_20
from surrogate.calibration.index_targets import KIND_UNITS, PUBLISHED_UNCERTAINTY

NAME = "validation"
RUN_TEXT = {"tc_-35": "35 deg turn to starboard", "tc_35": "35 deg turn to port",
            "zz_-20": "20/20 zig-zag, first rudder to starboard", "zz_20": "20/20 zig-zag, first rudder to port"}
"""The MARIN runs in words, as the tables and figures name them."""
SOURCE_STYLE = {"truth": ("C3", ":", 2.4), "lsq": (COLORS["lsq"], "-", 1.3), "svm": (COLORS["svm"], "--", 1.3),
                "ann": (COLORS["ann"], "-.", 1.3)}
"""Colour, line style and width of each coefficient set's simulated run: sets that agree to a line width stay
told apart."""
MARIN_RESOLUTION = ("The MARIN files give 3 significant digits (positions to 1-10 m at full scale, up to 0.03 Lpp), "
                    "so their tracks are staircases; the indices read them on interpolants and are not biased by it.")
MARIN_IMO_RUNS = {"starboard": {"turning": "tc_-35", "zigzag_20": "zz_-20"}, "port": {"turning": "tc_35", "zigzag_20": "zz_20"}}
"""The MARIN runs the IMO criteria read, by side (SIMMAN's rudder sign is the opposite of MMG's)."""
DRAWN_TURN_DEG = 360.0
LIMITS = {KIND_UNITS[kind]: u for kind, u in PUBLISHED_UNCERTAINTY.items()}
"""Published experiment uncertainty (REFERENCE §3): about +-0.1 Lpp on advance and TD, +-1 deg on overshoots."""


def _compared(ds) -> tuple[str, ...]:
    """The indices compared for a run (its manoeuvre's :attr:`~mmg.manoeuvres.base.Manoeuvre.main_indices`)."""
    return manoeuvre_class(ds.attrs["manoeuvre"]).main_indices


def measured_indices(results) -> dict[str, pd.Series]:
    """The MARIN runs' indices (``mmg.indices`` of the files), by run."""
    out = {}
    for run in RUN_TEXT:
        traj = results.marin(run)
        if traj is None:
            continue
        ds = mmg.indices(traj)
        out[run] = pd.Series({name: float(index_column(ds, name)[0][0]) for name in _compared(ds)})
    return out


def index_table(results) -> pd.DataFrame:
    """Per run and index: measured, each source's simulated value, the least-squares Monte Carlo interval."""
    measured = measured_indices(results)
    rows = []
    intervals = {MEASURED_RUN[TURNING_35]: results.mc_turning.get("lsq"),
                 MEASURED_RUN[ZIGZAG_20]: results.mc_zigzag.get((ZIGZAG_20, "lsq"))}
    for run, key in VALIDATION_RUNS.items():
        sim = results.nominal_indices(key)
        for name in _compared(sim):
            unit = "Lpp" if name.endswith("_lpp") else "deg"
            row = {"run": run, "manoeuvre": RUN_TEXT[run], "index": name, "unit": unit,
                   "measured": float(measured[run][name]) if run in measured else np.nan}
            values = index_column(sim, name)[0]
            for source, value in zip(sim["source"].values, values):
                row[str(source)] = float(value)
                row[f"{source}_error"] = float(value) - row["measured"]
            mc = intervals.get(run)
            if mc is not None and name in mc["output"].values:
                row["lsq_low_95"] = float(mc["interval_95_low"].sel(output=name))
                row["lsq_high_95"] = float(mc["interval_95_high"].sel(output=name))
                row.update({f"lsq_{k}": v for k, v in model_form_columns(mc, name).items()})
            rows.append(row)
    return pd.DataFrame(rows)


def imo_table(results) -> pd.DataFrame:
    """The MSC.137(76) criteria on the worse side for every simulated source (its IMO trial: each run to both sides),
    and for the measured runs where they show them (MARIN: the turns and 20/20 zig-zags to both sides)."""
    frames = []
    for k, source in enumerate(results.sources):
        c = results.imo.criteria(sample=k)
        c.insert(0, "source", str(source))
        c["L_over_V_s"] = c.attrs["L_over_V_s"]
        frames.append(c)
    measured = {side: {test: results.marin(run) for test, run in runs.items()} for side, runs in MARIN_IMO_RUNS.items()}
    ref = next((t for runs in measured.values() for t in runs.values() if t is not None), None)
    if ref is not None:
        by_side = {side: mmg.imo_criteria(float(ref.attrs["Lpp"]), float(ref.attrs["U0"]), scale=1.0,
                                          **{test: mmg.indices(t) for test, t in runs.items() if t is not None})
                   for side, runs in measured.items()}
        c = worse_side(by_side)
        c.insert(0, "source", "MARIN")
        c["L_over_V_s"] = c.attrs["L_over_V_s"]
        frames.append(c)
    return pd.concat(frames, ignore_index=True)


def _measured_text(r, digits: int, results) -> str:
    """The measured value, or why there is none: a steady turn the run never reached (mmg.indices' rule)."""
    if np.isfinite(r.measured) or r["index"] != "steady_turning_diameter_lpp" or r.run not in results.inputs.marin:
        return fixed(r.measured, digits)
    return "not reached"


def _validation_runs(kind: str) -> list[tuple[str, str]]:
    """The MARIN runs of one kind of manoeuvre with their studies' keys, in :data:`VALIDATION_RUNS` order."""
    return [(run, key) for run, key in VALIDATION_RUNS.items() if study(key).kind == kind]


def _name(source) -> str:
    """A source's name in a legend: the truth is the virtual tank's set simulated, not a measurement."""
    return "virtual-tank truth" if str(source) == "truth" else METHOD_NAMES.get(str(source), str(source))


def _turn_figure(results, path: Path) -> None:
    plt = pyplot()
    fig, axes = plt.subplots(1, 2, figsize=(11, 5.2))
    for ax, (run, key) in zip(axes, _validation_runs("turning")):
        traj = results.nominal[key]
        for k, source in enumerate(traj["source"].values):
            color, ls, lw = SOURCE_STYLE.get(str(source), ("C4", "-", 1.2))
            # the runs go on to 720 deg for the steady turn: the first revolution is drawn
            sim = clip_to_turn(approach_frame(traj, k, dense=TRACK_POINTS), DRAWN_TURN_DEG)
            ax.plot(sim["y_lpp"], sim["x_lpp"], color=color, ls=ls, lw=lw, label=f"simulated, {_name(source)}")
        measured = results.marin(run)
        if measured is not None:
            # the measured run goes on into a pull-out: cut it where the drawn simulated turns end
            m = clip_to_turn(approach_frame(measured), DRAWN_TURN_DEG)
            ax.plot(m["y_lpp"], m["x_lpp"], "k--", lw=1.4, label=f"MARIN {run} (to {DRAWN_TURN_DEG:.0f} deg)")
        ax.set_title(RUN_TEXT[run])
        ax.set_xlabel("y / Lpp (to starboard) [-]")
        ax.set_ylabel("x / Lpp (approach course) [-]")
        ax.set_aspect("equal", adjustable="datalim")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7)
    fig.suptitle(f"Turning circles: {results.ship.name} simulated" + (" against MARIN (SIMMAN 2008), measured tracks cut at "
                 "the end of the simulated turn" if results.inputs.marin else " (no measured data)"))
    fig.tight_layout()
    save_figure(fig, path)


def _zigzag_figure(results, path: Path) -> None:
    plt = pyplot()
    fig, axes = plt.subplots(2, 1, figsize=(10, 7.5), sharex=True)
    for ax, (run, key) in zip(axes, _validation_runs("zigzag")):
        traj = results.nominal[key]
        for k, source in enumerate(traj["source"].values):
            color, ls, lw = SOURCE_STYLE.get(str(source), ("C4", "-", 1.2))
            sim = approach_frame(traj, k, dense=TRACK_POINTS)
            ax.plot(sim["time_s"], sim["psi_deg"], color=color, ls=ls, lw=lw, label=f"heading, {_name(source)}")
        lsq = list(traj["source"].values).index("lsq")
        rudder = rudder_trace(traj, lsq)
        ax.plot(rudder["time_s"], rudder["rudder_deg"], color="0.55", lw=0.9, label="rudder, least squares (rudder law)")
        measured = results.marin(run, model_scale=True)
        if measured is not None:
            m = approach_frame(measured)
            ax.plot(m["time_s"], m["psi_deg"], "k--", lw=1.4, label="MARIN heading (the panel's run)")
            mr = rudder_trace(measured)
            ax.plot(mr["time_s"], mr["rudder_deg"], color="k", ls=":", lw=0.9, label="MARIN rudder (measured)")
        ax.set_title(RUN_TEXT[run])
        ax.set_ylabel("heading change, rudder [deg]")
        ax.grid(True, alpha=0.3)
    scale = f"{results.ship.name} scale" + ("; MARIN Froude-scaled to it" if results.inputs.marin else "")
    axes[-1].set_xlabel(f"time since execute [s] ({scale})")
    fig.suptitle("20/20 zig-zags: simulated" + (" against MARIN" if results.inputs.marin else " (no measured data)"))
    # one legend below both panels: inside, it covered the heading peaks
    handles, labels = axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=4, fontsize=8, frameon=False)
    fig.tight_layout(rect=(0, 0.07, 1, 1))
    save_figure(fig, path)


def introduction(results, sources: list[str], have: bool) -> list[str]:
    """What is simulated and measured, and in which units."""
    lines = ["# Validation against the MARIN free-running tests" if results.inputs.marin else
             "# Validation: simulated indices and the IMO verdict (no measured data)", "",
             f"Simulated: {results.ship.name}, each identified coefficient set"
             + (" and the truth of the virtual tank" if "truth" in sources else "")
             + ", at its own self-propulsion point. "
             + ("Measured: MARIN, SIMMAN 2008 (full scale, model 1:45.7, a different propeller from the one the coefficients "
                "describe). " if have else "")
             + "Indices from execute, in ship lengths; overshoots in deg."
             + (" Published experiment uncertainty: about ±0.1 Lpp on advance and tactical diameter, ±1 deg on overshoots."
                if have else ""), ""]
    if not have:
        lines += [f"*MARIN data not found*: {results.inputs.marin_note}. Only the simulated indices and their IMO verdict "
                  "are shown.", ""]
    return lines


def summary_section(indices: pd.DataFrame, sources: list[str], display: dict) -> tuple[list[str], str]:
    """The starboard turn's tactical diameter and the 20/20's first overshoot per source, against MARIN; how many
    measured indices the least-squares set meets within the experiment uncertainty and its Monte Carlo interval."""
    turn_run, zigzag_run = MEASURED_RUN[TURNING_35], MEASURED_RUN[ZIGZAG_20]
    lsq = indices.dropna(subset=["measured"])
    td = lsq[(lsq.run == turn_run) & (lsq["index"] == "tactical_diameter_lpp")]
    o1 = lsq[(lsq.run == zigzag_run) & (lsq["index"] == "overshoot_1_deg")]
    parts = []
    for s in sources:
        bits = []
        if not td.empty:
            r = td.iloc[0]
            bits.append(f"tactical diameter (starboard) {fixed(r[s], 2)} vs {fixed(r.measured, 2)} Lpp "
                        f"({100 * r[s + '_error'] / r.measured:+.1f} %)")
        if not o1.empty:
            r = o1.iloc[0]
            bits.append(f"first 20/20 overshoot {fixed(r[s], 1)} vs {fixed(r.measured, 1)} deg ({r[s + '_error']:+.1f} deg)")
        parts.append(f"{display[s]}: " + ", ".join(bits))
    within = [abs(r["lsq_error"]) <= LIMITS[r.unit] if np.isfinite(r["lsq_error"]) else False
              for _, r in lsq.iterrows()]
    lines = ["## Summary", "", "; ".join(parts) + ".", "",
             f"The least-squares set is within the experiment uncertainty on {sum(within)} of {len(within)} measured indices.", ""]
    if "lsq_low_95" in lsq:
        lines += [band_coverage_sentence(lsq), ""]
    headline = ""
    if not td.empty:
        r = td.iloc[0]
        headline = f"LSQ tactical diameter error {100 * r['lsq_error'] / r.measured:+.1f} % ({turn_run})"
    if not o1.empty:
        r = o1.iloc[0]
        headline += f", first 20/20 overshoot error {r['lsq_error']:+.1f} deg ({zigzag_run})"
    return lines, headline


def band_coverage_sentence(measured: pd.DataFrame) -> str:
    """How many measured indices lie inside the least-squares Monte Carlo band, and inside its parameter part alone."""
    def inside(low, high):
        return [(r.run, r["index"]) for _, r in measured.iterrows()
                if np.isfinite(r.get(low, np.nan)) and r[low] <= r.measured <= r[high]]

    band, parameter = inside("lsq_low_95", "lsq_high_95"), inside("lsq_parameter_low_95", "lsq_parameter_high_95")
    assessed = int(measured["lsq_low_95"].notna().sum())
    with_form = int(measured.get("lsq_model_form_std", pd.Series(dtype=float)).notna().sum())
    return (f"The measured value lies inside the least-squares Monte Carlo 95 % band for {len(band)} of the {assessed} "
            "indices that have one" + (f" ({', '.join(f'{a} ({RUN_TEXT.get(a, a)}) {b}' for a, b in band)})" if band else "")
            + f". {with_form} of the {assessed} bands add the model form (the set's error on the measured runs, "
            "`reports.job.model_form`), the others are parameter only. Inside the parameter part alone (the captive "
            f"data's uncertainty): {len(parameter)} of {assessed}.")


def indices_section(results, indices: pd.DataFrame, sources: list[str], display: dict, have: bool) -> list[str]:
    """Every compared index per run: measured, each source's, the least-squares error and Monte Carlo interval."""
    rows = []
    for _, r in indices.iterrows():
        unit = r.unit
        digits = 3 if unit == "Lpp" else 2
        row = [f"{code(r.run)} ({RUN_TEXT[r.run]})" if have else r.manoeuvre, r["index"].replace("_lpp", "").replace("_deg", "").replace("_", " ")
               + f" [{unit}]"] + ([_measured_text(r, digits, results)] if have else [])
        row += [fixed(r[s], digits) for s in sources]
        row += [fixed(r["lsq_error"], digits, True)] if have else []
        if np.isfinite(r.get("lsq_low_95", np.nan)):
            row += [f"[{fixed(r.lsq_low_95, digits)}, {fixed(r.lsq_high_95, digits)}]",
                    f"[{fixed(r.lsq_parameter_low_95, digits)}, {fixed(r.lsq_parameter_high_95, digits)}]"]
        else:
            row += ["-", "-"]
        rows.append(row)
    return ["## Indices", "",
            table(rows, (["run", "index", "measured"] if have else ["manoeuvre", "index"]) + [display[s] for s in sources]
                  + (["LSQ - measured"] if have else []) + ["LSQ 95 % band (MC)", "its parameter part"]), "",
            "LSQ 95 % band: the least-squares Monte Carlo with the set's model form where the index has one (the first "
            "and second overshoots, the advance and the tactical diameter, from the set's residuals on the measured "
            "runs, these among them), parameter only elsewhere; its parameter part is the captive data's uncertainty "
            "alone.", ""]


def _criterion_cell(e) -> str:
    """One source's value of one IMO criterion on the worse side, with the side, PASS or FAIL; or "not assessed"."""
    if e is None or e.passed is None or (isinstance(e.passed, float) and math.isnan(e.passed)):
        return "not assessed"
    side = "" if e.side == "both" else f" ({e.side})"
    return f"{fixed(e.value, 2)}{side} {'PASS' if bool(e.passed) else 'FAIL'}"


def _source_verdict(rows: pd.DataFrame) -> str:
    """``passes``, ``fails`` or ``no verdict`` (:func:`mmg.indices.imo.imo_verdict_json`'s rule), with the counts."""
    assessed = rows["passed"].dropna().astype(bool)
    if not assessed.all():
        return f"fails ({', '.join(rows.index[rows['passed'].eq(False)])})"
    if len(assessed) < len(rows):
        return f"no verdict: passes the {len(assessed)} of {len(rows)} criteria it can be assessed on"
    return f"passes all {len(rows)} criteria"


def imo_section(imo: pd.DataFrame, sources: list[str], display: dict) -> tuple[list[str], bool]:
    """The MSC.137(76) criteria per source (and MARIN's) on the worse side, each source's verdict; whether the
    least-squares set passes every criterion it can be assessed on."""
    order = [s for s in sources] + (["MARIN"] if "MARIN" in set(imo["source"]) else [])
    by = {s: imo[imo.source == s].set_index("criterion") for s in order}
    rows = []
    for c in dict.fromkeys(imo["criterion"]):
        first = by[order[0]].loc[c]
        rows.append([c.replace("_", " "), (f"<= {fixed(first.limit, 2)} {first.unit}" if math.isfinite(first.limit) else "-")]
                    + [_criterion_cell(by[s].loc[c] if c in by[s].index else None) for s in order])
    verdicts = [f"{display.get(s, s)}: {_source_verdict(by[s])}" for s in order]
    l_over_v = float(by[order[0]]["L_over_V_s"].iloc[0])
    lines = ["## IMO MSC.137(76) verdict", "",
             "Each criterion on the worse side: the simulated 35 deg turns to starboard and to port, the 10/10 and "
             "20/20 zig-zags with the first rudder to each side and the crash stop with the rudder amidships (one run "
             "for both sides; `mmguq imo` runs the same); the side in brackets is the one whose value is shown.", "",
             table(rows, ["criterion", "limit"] + [display.get(s, s) for s in order]), "",
             "; ".join(verdicts) + f". L/V = {l_over_v:.1f} s at full scale for the simulated ship"
             + ("; the measured runs hold no stopping test and no 10/10 zig-zag." if "MARIN" in order else "."), ""]
    return lines, bool(by["lsq"]["passed"].dropna().astype(bool).all())


def write(results, out: Path) -> tuple[list[Path], str]:
    """Write ``validation.md`` with its figures and CSV tables; returns (files, headline)."""
    indices = index_table(results)
    imo = imo_table(results)
    files = [write_csv(indices, out / "validation_indices.csv"), write_csv(imo, out / "validation_imo.csv")]
    turn_png, zz_png = out / "validation_turning.png", out / "validation_zigzag.png"
    _turn_figure(results, turn_png)
    _zigzag_figure(results, zz_png)
    files += [turn_png, zz_png]
    sources = list(results.sources)
    have = indices["measured"].notna().any()
    # the truth is the virtual tank's coefficient set simulated, not a measurement: said so beside the measured column
    display = {s: ("virtual-tank truth (simulated)" if s == "truth" else METHOD_NAMES[s]) for s in sources}
    lines = introduction(results, sources, have)
    headline = ""
    if have:
        summary, headline = summary_section(indices, sources, display)
        lines += summary
    lines += indices_section(results, indices, sources, display, have)
    rate = float(results.nominal[ZIGZAG_20].attrs["rudder_rate_deg_s"])
    lines += [image(turn_png, "turning circles"), "",
              "*Tracks of midship from the execute position, in ship lengths: each simulated set's first revolution "
              "(Hermite curves through the saved points), line styles telling the sets apart"
              + (f"; MARIN's runs cut where the simulated turns end. {MARIN_RESOLUTION}*" if have else ".*"), "",
              image(zz_png, "zig-zags"), "",
              f"*Heading change and rudder against time since execute at {results.ship.name} scale"
              + (" (MARIN Froude-scaled to it)" if have else "") + ". The simulated rudder is the least-squares set's "
              f"rudder law: ramps at the steering gear's {rate:.1f} deg/s, each reversal where the heading change reaches "
              "±20 deg" + ("; the measured rudder as recorded." if have else ".") + "*", ""]
    lines += validation_section(results.holdout, out, files)
    lines += transfer.worse_section(results.captive_comparison, results.holdout)
    lines += transfer.transfer_section(results.captive_comparison, out, files)
    imo_lines, lsq_passes = imo_section(imo, sources, display)
    lines += imo_lines
    lines += ["Tables: [`validation_indices.csv`](validation_indices.csv), [`validation_imo.csv`](validation_imo.csv).", ""]
    lines.append(results.provenance.footer(("captive conditions", "Monte Carlo")))
    files.insert(0, write_text(out / f"{NAME}.md", "\n".join(lines)))
    verdict = "passes every criterion it can be assessed on" if lsq_passes else "fails"
    headline = (headline + "; " if headline else "no MARIN data; ") + f"IMO (worse side): the LSQ set {verdict}."
    return files, headline
