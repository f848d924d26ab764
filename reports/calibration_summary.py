"""What ``mmguq calibrate`` prints: the fitted coefficients and every run's indices with their bands."""

from __future__ import annotations

import math

from mmg.intervals import MIN_SAMPLES_95
from surrogate.calibration.held_out import has_band
from surrogate.calibration.index_targets import KIND_UNITS

POOLED = "other facilities"
"""The name shown for the procedure of a facility no fitted run comes from (``"*"`` in the report:
:func:`surrogate.calibration.index_targets.facility_procedures`)."""


def _f(value, spec: str = ".3f") -> str:
    return "-" if value is None or (isinstance(value, float) and not math.isfinite(value)) else format(value, spec)


def format_index_calibration(report: dict) -> str:
    """The report of :func:`surrogate.calibration.index_calibration.run_index_calibration` as Markdown tables."""
    lines = [f"# Index calibration of {report['ship']} on {', '.join(report['fit_runs'])}", "",
             f"Prior: {report['prior']}. Fitted directions: {report['fitted_directions']} (data information "
             "eigenvalues " + ", ".join(_f(x, ".3g") for x in report["information_eigenvalues"][:6]) + ").", "",
             "| coefficient | prior | estimate | posterior std / prior std | drift [prior std] |", "|---|---|---|---|---|"]
    for e in report["estimate"]:
        if abs(e["drift"]) >= 0.05 or e["std"] < 0.95 * e["prior_std"]:
            lines.append(f"| {e['name']} | {_f(e['prior'], '.4g')} | {_f(e['estimate'], '.4g')} | "
                         f"{_f(e['std'] / e['prior_std'], '.2f')} | {_f(e['drift'], '+.2f')} |")
    nu = report.get("options", {}).get("residual_dof")
    lines += ["", ("Model-form discrepancy (std, from the fitted runs' leverage-corrected residuals): " if nu is None
                   else f"Model-form discrepancy (scale of the fit's Student-t residuals, {nu:g} degrees of freedom, "
                        "from the fitted runs' weighted, leverage-corrected residuals): ")
              + ", ".join(f"{k} {_f(v, '.3g')} {KIND_UNITS[k]}" for k, v in sorted(report["discrepancy"].items())) + ".",
              "Steering procedures (zig-zag reversal delay, heading reference offset), per facility of the fitted runs "
              "and for any other facility (the facilities' mean reversal delay, no heading offset): "
              + "; ".join(f"{POOLED if f == '*' else f}: {_f(p['reversal_delay_s'], '.3f')} s, "
                          f"{_f(p['heading_offset_deg'], '+.2f')} deg" for f, p in report["procedures"].items()) + "."]
    turns = report.get("turns", {})
    if turns.get("treatment", "calibrated") != "calibrated":
        moved = [e for e in turns["estimate"] if abs(e["drift"]) >= 0.05]
        lines += ["", f"Turning set ({turns['rule']}): {turns['fitted_directions']} directions fitted; "
                  + (", ".join(f"{e['name']} {_f(e['estimate'], '.4g')} ({_f(e['drift'], '+.2f')} prior std)"
                               for e in moved) if moved else "every coefficient at its prior")
                  + "; model-form discrepancy " + ", ".join(f"{k} {_f(v, '.3g')} {KIND_UNITS[k]}" for k, v in
                                                         sorted(turns["discrepancy"].items())) + "."]
    for title, rows in (("Fitted runs", report["fitted"]), ("Predicted runs", report["predicted"])):
        if not rows:
            continue
        weighted = nu is not None and any(r.get("residual_weight") is not None for r in rows)
        lines += ["", f"## {title}", "",
                  "| run | index | set | measured | captive prior | calibrated | 95 % band | inside | half-width: "
                  "parameter / model form |" + (" residual weight |" if weighted else ""),
                  "|---|---|---|---|---|---|---|---|---|" + ("---|" if weighted else "")]
        stated = sorted({r["discrepancy_source"] for r in rows if r.get("discrepancy_source", "fitted runs")
                         != "fitted runs"})
        for r in rows:
            mark = " *" if r.get("discrepancy_source", "fitted runs") != "fitted runs" else ""
            ranged = not has_band(r)
            lines.append(f"| {r['run']} | {r['kind']} [{r['units']}] | {r.get('set', 'main')} | {_f(r['measured'])} | "
                         f"{_f(r['prior'])} | "
                         f"{_f(r['predicted'])} | {'range ' if ranged else ''}[{_f(r['lower'])}, {_f(r['upper'])}] | "
                         f"{'-' if ranged else 'yes' if r['inside'] else 'no'} | {_f(r['parameter_halfwidth'], '.2f')} / "
                         f"{_f(r['discrepancy_halfwidth'], '.2f')}{mark} |"
                         + (f" {_f(r.get('residual_weight'), '.2f')} |" if weighted else ""))
        if weighted:
            lines += ["", f"residual weight: the index's Student-t weight in the fit, (nu + 1) / (nu + t^2) with nu = "
                      f"{nu:g} and t its residual in units of its kind's discrepancy: {1 + 1 / nu:.3g} at t = 0, 1 at "
                      f"t = 1, below 0.5 (t > {math.sqrt(nu + 2):.2f}) the fit counted it at less than half an "
                      "ordinary index (a run the model cannot follow)."]
        few = sorted({r["band_samples"] for r in rows if r.get("band_kind", "interval") == "range"})
        if few:
            lines += ["", f"range: the range of the valid draws ({', '.join(map(str, few))}), fewer than {MIN_SAMPLES_95}: no "
                      f"95 % band (mmg.intervals; --samples {MIN_SAMPLES_95} or more gives one)."]
        if stated:
            lines += ["", "\\* model form: " + "; ".join(stated) + " (surrogate.calibration.index_prediction."
                      "unmeasured_discrepancy)."]
    lines += ["", "Notes:"] + [f"- {n}" for n in report["notes"]]
    if report.get("out"):
        lines.append(f"\nwrote {report['out']}")
    return "\n".join(lines)


def format_report(report: dict) -> str:
    """The report of :func:`run_calibration` as Markdown-ish text (tables of estimates and indices)."""
    cal = report["calibration"]
    lines = [f"# Calibration of {report['ship']} ({report['prior_set']}) on {', '.join(report['fit_runs'])}", "",
             "| parameter | prior | estimate | 95 % interval | posterior std / prior std | drift [prior std] |",
             "|---|---|---|---|---|---|"]
    for n, row in cal["estimate"].items():
        lines.append(f"| {n} | {_f(row['prior'], '.4g')} | {_f(row['estimate'], '.4g')} | "
                     f"[{_f(row['lower'], '.4g')}, {_f(row['upper'], '.4g')}] | "
                     f"{_f(row['std'] / row['prior_std'], '.2f')} | {_f(row['drift'], '+.2f')} |")
    lines += ["", f"condition number (data, unit columns) {_f(cal['condition_number'], '.3g')}; regularised Hessian "
                  f"{_f(cal['condition_number_regularised'], '.3g')}; data information eigenvalues "
                  + ", ".join(_f(x, ".3g") for x in cal["data_information"])
              + f"; largest |correlation| {_f(cal['max_abs_correlation'], '.2f')}; converged: {cal['converged']}"]
    for title, preds in (("Fitted runs", report["fitted"]), ("Predicted runs", report["predicted"])):
        if not preds:
            continue
        lines += ["", f"## {title}", "",
                  "Closed loop: the standard manoeuvre simulated with its own rudder law (a zig-zag reverses when the "
                  "simulated heading reaches b). Open-loop replay: the measured rudder history played back, so the "
                  "reversals come when the measured ship's did; the two disagree wherever the simulated heading drifts "
                  "from the measured one, and only the closed-loop column compares with the measured index as a "
                  "prediction would.", "",
                  "| run | index | measured | captive (closed loop) | calibrated | 95 % band | inside | worse "
                  "| open-loop replay: captive -> calibrated |",
                  "|---|---|---|---|---|---|---|---|---|"]
        for p in preds:
            for row in p["indices"]:
                lines.append(f"| {p['run']} | {row['index']} | {_f(row['measured'])} | {_f(row['prior'])} | "
                             f"{_f(row['calibrated'])} | [{_f(row['lower'])}, {_f(row['upper'])}] | "
                             f"{'yes' if row['inside'] else 'no'} | {'WORSE' if row['worse'] else ''} | "
                             f"{_f(row['replay_prior'])} -> {_f(row['replay_calibrated'])} |")
        lines += ["", "| run | band coverage psi / r / U | replay RMS psi [deg] captive -> calibrated |", "|---|---|---|"]
        for p in preds:
            cov = p["band_coverage"]
            rms = p["replay_rms"]["psi"]
            lines.append(f"| {p['run']} | {_f(cov['psi'], '.2f')} / {_f(cov['r'], '.2f')} / {_f(cov['U'], '.2f')} | "
                         f"{_f(rms['prior'], '.2f')} -> {_f(rms['calibrated'], '.2f')} |")
    if report.get("notes"):
        lines += ["", "Notes:"] + [f"- {n}" for n in report["notes"]]
    return "\n".join(lines)
