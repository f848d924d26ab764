"""What ``mmguq calibrate`` prints: the fitted coefficients and every run's indices with their bands."""

from __future__ import annotations

import math


def _f(value, spec: str = ".3f") -> str:
    return "-" if value is None or (isinstance(value, float) and not math.isfinite(value)) else format(value, spec)


def format_index_calibration(report: dict) -> str:
    """The report of :func:`surrogate.index_fit.run_index_calibration` as Markdown tables."""
    lines = [f"# Index calibration of {report['ship']} on {', '.join(report['fit_runs'])}", "",
             f"Prior: {report['prior']}. Fitted directions: {report['fitted_directions']} (data information "
             "eigenvalues " + ", ".join(_f(x, ".3g") for x in report["information_eigenvalues"][:6]) + ").", "",
             "| coefficient | prior | estimate | posterior std / prior std | drift [prior std] |", "|---|---|---|---|---|"]
    for e in report["estimate"]:
        if abs(e["drift"]) >= 0.05 or e["std"] < 0.95 * e["prior_std"]:
            lines.append(f"| {e['name']} | {_f(e['prior'], '.4g')} | {_f(e['estimate'], '.4g')} | "
                         f"{_f(e['std'] / e['prior_std'], '.2f')} | {_f(e['drift'], '+.2f')} |")
    lines += ["", "Model-form discrepancy (std, from the fitted runs' leave-one-out residuals): "
              + ", ".join(f"{k} {_f(v, '.3g')}" for k, v in sorted(report["discrepancy"].items())) + ".",
              "Steering procedures (zig-zag reversal delay, heading reference offset): "
              + "; ".join(f"{f}: {_f(p['reversal_delay_s'], '.3f')} s, {_f(p['heading_offset_deg'], '+.2f')} deg"
                          for f, p in report["procedures"].items()) + "."]
    for title, rows in (("Fitted runs", report["fitted"]), ("Predicted runs", report["predicted"])):
        if not rows:
            continue
        lines += ["", f"## {title}", "",
                  "| run | index | measured | captive prior | calibrated | 95 % band | inside | half-width: parameter / "
                  "model form |", "|---|---|---|---|---|---|---|---|"]
        for r in rows:
            lines.append(f"| {r['run']} | {r['kind']} [{r['units']}] | {_f(r['measured'])} | {_f(r['prior'])} | "
                         f"{_f(r['predicted'])} | [{_f(r['lower'])}, {_f(r['upper'])}] | "
                         f"{'yes' if r['inside'] else 'no'} | {_f(r['parameter_halfwidth'], '.2f')} / "
                         f"{_f(r['discrepancy_halfwidth'], '.2f')} |")
    lines += ["", "Notes:"] + [f"- {n}" for n in report["notes"]]
    if report.get("out"):
        lines.append(f"\nwrote {report['out']}")
    return "\n".join(lines)
