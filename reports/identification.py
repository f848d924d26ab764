"""Report 3, identification comparison: least squares, SVM and ANN on the same captive frame.

The coefficients with their uncertainty, their errors against the truth (virtual tank) or against
Yasukawa & Yoshimura 2015 (real data: a different model and propeller, so "error" is a difference,
not a mistake), the indices each identified set predicts, and the fit times.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from mmg.indices.columns import index_column
from reports.band_parts import MIN_MEMBERS_95, distinct_members
from reports.figures import pyplot, save_figure
from reports.index_text import label, unit
from reports.markdown import code, fixed, image, number, percent, table, write_csv, write_text
from reports.vocabulary import COLORS, METHOD_NAMES, SHORT_LABELS, TURNING_35, ZIGZAG_10, ZIGZAG_20
from surrogate.identification.identification_file import uncertainty_estimated
from mmg.intervals import MIN_SAMPLES_95, percentile_interval

NAME = "identification"


def index_label(key: str, name: str) -> str:
    """An index of a study as a column: "advance [Lpp]" for the turn, "20/20 first overshoot [deg]" for a zig-zag."""
    where = "" if key == TURNING_35 else f"{SHORT_LABELS[key]} "
    return f"{where}{label(name)} [{unit(name)}]"


INDICES = tuple((key, name, index_label(key, name)) for key, name in (
    (TURNING_35, "advance_lpp"), (TURNING_35, "tactical_diameter_lpp"), (ZIGZAG_20, "overshoot_1_deg"),
    (ZIGZAG_20, "overshoot_2_deg"), (ZIGZAG_10, "overshoot_1_deg")))
"""The indices compared (study key, index as :func:`mmg.indices.columns.index_column` names it, label)."""
SYMLOG_LINEAR_PERCENT = 10.0  # the error axis is linear within +-10 % and logarithmic beyond
NOT_ESTIMATED = "not estimated"


def _interval(est, iv, name: str) -> tuple[float, float, str]:
    """A coefficient's 95 % interval by the one rule (:func:`mmg.intervals.percentile_interval`): Student's t for least
    squares, the members' percentiles for an ensemble of at least 40, else the members' range (kind ``range``)."""
    if est.samples_ is None or len(est.samples_) < 2:
        return float(iv.loc[name, "lower"]), float(iv.loc[name, "upper"]), "interval"
    found = percentile_interval(est.samples_[name].to_numpy())
    return found.lower, found.upper, found.kind


def coefficient_table(results) -> pd.DataFrame:
    ref = results.inputs.reference
    rows = []
    for method, item in results.identified.items():
        est = item.estimator
        iv = est.interval(0.95)
        for name, value in est.coefficients_.items():
            r = float(ref.get(name, np.nan))
            std = float(est.std_.get(name, np.nan))
            lo, hi, kind = _interval(est, iv, name)
            if not uncertainty_estimated(std, float(value)):
                # the method's ensemble does not vary this stage: it has no uncertainty of its own (not zero)
                std, lo, hi, kind = np.nan, np.nan, np.nan, "not estimated"
            inside = bool(lo <= r <= hi) if np.isfinite(lo + hi + r) else None
            rows.append({"method": method, "coefficient": name, "estimate": float(value), "std": std,
                         "interval_kind": kind, "lower_95": lo if kind == "interval" else np.nan,
                         "upper_95": hi if kind == "interval" else np.nan, "reference": r, "error": float(value) - r,
                         "relative_error": (float(value) - r) / abs(r) if r else np.nan,
                         "reference_inside_95": inside if kind == "interval" else None,
                         "reference_inside_range": inside if kind == "range" else None})
    return pd.DataFrame(rows)


def index_values(results) -> pd.DataFrame:
    """Indices simulated with each source's coefficient set (truth first for virtual data)."""
    cache, rows = {}, {}
    for key, name, text in INDICES:
        if key not in cache:
            cache[key] = results.nominal_indices(key)
        for source, value in zip(cache[key]["source"].values, index_column(cache[key], name)[0]):
            rows.setdefault(str(source), {})[text] = float(value)
    return pd.DataFrame(rows).T


def method_table(results, coefficients: pd.DataFrame, indices: pd.DataFrame) -> pd.DataFrame:
    rows = []
    for method, item in results.identified.items():
        est = item.estimator
        c = coefficients[coefficients.method == method]
        samples = est.samples_
        try:
            r2 = float(est.score(results.inputs.frame))
        except Exception:  # noqa: BLE001 - a score the frame cannot give is reported as missing
            r2 = np.nan
        row = {"method": method, "fit_time_s": item.fit_time_s, "n_identified": len(c),
               "uncertainty": "covariance" if samples is None else f"{len(samples)} samples",
               "n_members": 0 if samples is None else len(samples),
               "median_abs_relative_error": float(np.nanmedian(np.abs(c["relative_error"]))),
               "max_abs_relative_error": float(np.nanmax(np.abs(c["relative_error"]))),
               "worst_coefficient": str(c.loc[c["relative_error"].abs().idxmax(), "coefficient"]) if c["relative_error"].notna().any() else "",
               "reference_coverage_95": (float(np.mean([bool(v) for v in c["reference_inside_95"] if v is not None and v == v]))
                                         if c["reference_inside_95"].notna().any() else np.nan),
               "R2": r2}
        for col in indices.columns:
            row[col] = float(indices.loc[method, col]) if method in indices.index else np.nan
            if "truth" in indices.index:
                row[f"error {col}"] = row[col] - float(indices.loc["truth", col])
        rows.append(row)
    return pd.DataFrame(rows)


def _error_figure(results, coefficients: pd.DataFrame, path: Path) -> None:
    plt = pyplot()
    names_ = list(dict.fromkeys(coefficients["coefficient"]))
    methods = list(results.identified)
    fig, ax = plt.subplots(figsize=(8.5, max(5.0, 0.34 * len(names_) + 1.5)))
    height = 0.8 / len(methods)
    y = np.arange(len(names_))[::-1]
    for i, method in enumerate(methods):
        c = coefficients[coefficients.method == method].set_index("coefficient").reindex(names_)
        ref = c["reference"].abs().replace(0, np.nan)
        err = 100 * c["relative_error"].to_numpy()
        bar = 100 * 1.96 * c["std"].to_numpy() / ref.to_numpy()
        pos = y + ((len(methods) - 1) / 2 - i) * height
        ax.barh(pos, err, height, xerr=np.nan_to_num(bar), capsize=1.5, color=COLORS.get(method, "C0"),
                label=f"{method.upper()} (bars: ±1.96 std where estimated)")
    ax.axvline(0, color="k", lw=0.8)
    ax.set_xscale("symlog", linthresh=SYMLOG_LINEAR_PERCENT)
    ax.set_yticks(y, names_, fontsize=9)
    ax.set_xlabel(f"(estimate - {results.inputs.reference_label}) / |{results.inputs.reference_label}| [%] "
                  f"(linear within ±{SYMLOG_LINEAR_PERCENT:g} %, logarithmic beyond)")
    ax.set_title(f"Identified coefficients against {'the truth' if results.inputs.virtual else results.inputs.reference_label}: "
                 "relative error per method", fontsize=10)
    ax.grid(True, axis="x", alpha=0.3, which="both")
    ax.legend(fontsize=8, loc="upper center", bbox_to_anchor=(0.5, -0.09), ncol=len(methods), frameon=False)
    fig.tight_layout()
    save_figure(fig, path)


def index_intervals(results) -> dict[tuple[str, str], tuple[float, float, str]]:
    """(source, index column) -> the Monte Carlo interval of that source's prediction where one was run: each
    method's own turn; the least-squares posterior's zig-zags. 95 % percentiles, or the members' range."""
    out = {}
    for key, output, text in INDICES:
        runs = ({m: ds for m, ds in results.mc_turning.items()} if key == TURNING_35
                else {"lsq": results.mc_zigzag[(key, "lsq")]} if (key, "lsq") in results.mc_zigzag else {})
        for method, ds in runs.items():
            if output not in ds["output"].values:
                continue
            members = distinct_members(results.identified[method].space)
            if members is not None and members < MIN_MEMBERS_95:
                values = ds[output].values[np.isfinite(ds[output].values)] if output in ds else np.array([])
                if values.size:
                    out[(method, text)] = (float(values.min()), float(values.max()), f"range of {members} members")
                continue
            s = ds.sel(output=output)
            out[(method, text)] = (float(s["interval_95_low"]), float(s["interval_95_high"]), "95 %")
    return out


def _index_figure(results, indices: pd.DataFrame, path: Path) -> None:
    plt = pyplot()
    cols = list(indices.columns)
    intervals = index_intervals(results)
    fig, axes = plt.subplots(1, len(cols), figsize=(2.8 * len(cols), 3.9), squeeze=False)
    for ax, col in zip(axes.flat, cols):
        values = indices[col]
        sources = [s for s in values.index if s != "truth"]
        for i, source in enumerate(sources):
            v = float(values[source])
            iv = intervals.get((source, col))
            err = None if iv is None else [[v - iv[0]], [iv[1] - v]]
            ax.errorbar(i, v, yerr=err, fmt="o", color=COLORS.get(source, "C3"), capsize=4, ms=6)
            ax.annotate(f"{v:.3g}", (i, v), textcoords="offset points", xytext=(7, -3), fontsize=7)
        if "truth" in values.index and np.isfinite(values["truth"]):
            ax.axhline(float(values["truth"]), color="C3", ls=":", lw=1.2, label="truth")
        ax.set_xticks(range(len(sources)), [s.upper() for s in sources], fontsize=8)
        ax.set_xlim(-0.6, len(sources) - 0.4)
        finite = values[np.isfinite(values)]
        if len(finite):
            # at least +-3 % of the value around the middle: small differences are not blown up
            lows = [iv[0] for (s, c), iv in intervals.items() if c == col] + list(finite)
            highs = [iv[1] for (s, c), iv in intervals.items() if c == col] + list(finite)
            mid, half = 0.5 * (min(lows) + max(highs)), 0.5 * (max(highs) - min(lows))
            half = max(1.15 * half, 0.03 * abs(mid))
            ax.set_ylim(mid - half, mid + half)
        ax.set_title(col, fontsize=9)
        ax.grid(True, axis="y", alpha=0.3)
    axes.flat[0].set_ylabel("index value (unit in the title)")
    if "truth" in indices.index:
        axes.flat[0].legend(fontsize=7, loc="lower left")
    fig.suptitle("Indices simulated with each identified set; bars: Monte Carlo 95 % interval (or the ensemble's range) "
                 "where one was run", fontsize=9)
    fig.tight_layout()
    save_figure(fig, path)


def coverage_sentence(methods: pd.DataFrame, coefficients: pd.DataFrame) -> str:
    """How often each method's 95 % intervals hold the truth, against what honest intervals would give."""
    from scipy.stats import binom

    parts = []
    for r in methods.itertuples():
        ranges = coefficients[(coefficients.method == r.method) & coefficients["reference_inside_range"].notna()]
        if len(ranges):
            parts.append(f"{METHOD_NAMES[r.method]}: no 95 % intervals ({r.n_members} members, fewer than {MIN_SAMPLES_95}: "
                         f"the members' range holds the truth for {int(ranges['reference_inside_range'].astype(bool).sum())} "
                         f"of {len(ranges)}, which says nothing of a 95 % coverage)")
        c = coefficients[(coefficients.method == r.method) & coefficients["reference_inside_95"].notna()]
        n, k = len(c), int(c["reference_inside_95"].astype(bool).sum())
        if not n:
            continue
        low = int(binom.ppf(0.025, n, 0.95))  # fewer than this, by chance, in 2.5 % of repetitions
        verdict = "consistent with calibrated intervals" if k >= low else "too few: its intervals are too narrow"
        parts.append(f"{METHOD_NAMES[r.method]} {k} of {n} ({verdict}, which hold {low} or more in 97.5 % of repetitions)")
    if not parts:
        return ""
    return ("A calibrated 95 % interval holds the truth for 95 % of the coefficients on average. The intervals hold "
            "the truth for: " + "; ".join(parts) + ".")


def introduction(results) -> list[str]:
    """The captive data, how the three identifiers differ, and what their errors are against."""
    return ["# Identification comparison: least squares, SVM, ANN", "",
            f"Captive data: {results.inputs.source}. The three identifiers run the same regression sequence "
            "(the paper's Eqs. 26, 47-55: open water, resistance, rudder, hull) and differ in how they solve it: "
            "ordinary least squares with a covariance propagated through the sequence; linear-kernel SVR with a "
            "stratified bootstrap; an MLP ensemble that learns the forces, then least squares on its predictions inside "
            "the tested range. "
            + ("Errors are against the truth the virtual tank used." if results.inputs.virtual else
               "The data are real: the comparison is against Yasukawa & Yoshimura (2015), a different model and propeller, "
               "so a difference is not an error."), ""]


def index_error_sentence(methods: pd.DataFrame) -> str:
    """The simulated tactical diameter's and 20/20 first overshoot's errors against the truth's, per method."""
    td = f"error {index_label(TURNING_35, 'tactical_diameter_lpp')}"
    o1 = f"error {index_label(ZIGZAG_20, 'overshoot_1_deg')}"
    parts = [f"{METHOD_NAMES[r['method']]} {fixed(r[td], 3, True)} Lpp / {fixed(r[o1], 2, True)} deg"
             for _, r in methods.iterrows() if td in methods and o1 in methods]
    if not parts:
        return ""
    return "Error of the simulated tactical diameter / 20/20 first overshoot against the truth's: " + ", ".join(parts) + ". "


def summary(results, methods: pd.DataFrame, coefficients: pd.DataFrame) -> list[str]:
    """The closest method, the intervals' coverage and the index errors (virtual data), the fastest; the table."""
    ref_label = results.inputs.reference_label
    ref_phrase = "the truth" if results.inputs.virtual else ref_label
    best = methods.loc[methods["median_abs_relative_error"].idxmin()]
    fastest = methods.loc[methods["fit_time_s"].idxmin()]
    text = (f"Closest to {ref_phrase} by the median relative error over the {int(best.n_identified)} identified "
            f"coefficients: **{METHOD_NAMES[best.method]}** ({percent(best.median_abs_relative_error, 1, False)}; "
            + ", ".join(f"{METHOD_NAMES[r.method]} {percent(r.median_abs_relative_error, 1, False)}" for r in methods.itertuples()
                        if r.method != best.method) + "). ")
    if results.inputs.virtual:
        text += coverage_sentence(methods, coefficients) + " "
        if any(c.startswith("error ") for c in methods.columns):
            text += index_error_sentence(methods)
    text += (f"Fastest: {METHOD_NAMES[fastest.method]} ({fastest.fit_time_s:.2f} s of CPU; "
             + ", ".join(f"{METHOD_NAMES[r.method]} {r.fit_time_s:.1f} s" for r in methods.itertuples() if r.method != fastest.method)
             + "; each fit's own thread, the methods fitted side by side on two).")
    return ["## Summary", "", text, "",
            table([(METHOD_NAMES[r.method], f"{r.fit_time_s:.2f}", r.n_identified, r.uncertainty,
                    percent(r.median_abs_relative_error, 1, False),
                    f"{percent(r.max_abs_relative_error, 0, False)} ({code(r.worst_coefficient)})",
                    percent(r.reference_coverage_95, 0, False), fixed(r.R2, 4)) for r in methods.itertuples()],
                  ["method", "fit time [CPU s]", "coefficients", "uncertainty from", f"median abs. error vs {ref_label}",
                   "largest", f"{ref_label} inside 95 %", "R² (X', Y', N')"]), ""]


def indices_section(indices: pd.DataFrame, figure: Path) -> list[str]:
    """The indices each identified set predicts, as a table and a figure."""
    return ["## Indices predicted with each identified set", "",
            table([(s if s == "truth" else METHOD_NAMES.get(s, s),) + tuple(fixed(v, 3) for v in row)
                   for s, row in indices.iterrows()], ["coefficients"] + list(indices.columns)), "",
            image(figure, "indices per method"), ""]


def coefficients_section(results, coefficients: pd.DataFrame, figure: Path) -> list[str]:
    """Every coefficient per method: estimate, spread and error; the ones no method identifies."""
    ref_phrase = "the truth" if results.inputs.virtual else results.inputs.reference_label
    lines = ["## Coefficients", "", image(figure, "relative errors"), "",
             f"Estimate ± one standard deviation, and the relative error against {ref_phrase}:", ""]
    by = {m: coefficients[coefficients.method == m].set_index("coefficient") for m in results.identified}
    rows = []
    for n in dict.fromkeys(coefficients["coefficient"]):
        row = [code(n), number(results.inputs.reference.get(n, np.nan), 4)]
        for m in results.identified:
            c = by[m].loc[n] if n in by[m].index else None
            if c is None:
                row.append("-")
                continue
            spread = NOT_ESTIMATED if not np.isfinite(c["std"]) else number(c["std"], 2)
            row.append(f"{number(c.estimate, 4)} ± {spread} ({percent(c.relative_error, 1)})")
        rows.append(row)
    lines += [table(rows, ["coefficient", results.inputs.reference_label] + [METHOD_NAMES[m] for m in results.identified]), ""]
    if any(NOT_ESTIMATED in cell for row in rows for cell in row):
        lines += [f"\"± {NOT_ESTIMATED}\": the method gives no uncertainty for that coefficient (its bootstrap or ensemble "
                  "does not vary the stage that identifies it, so every member carries the same value); the uncertainty "
                  "exists all the same: the least-squares column gives it. These coefficients are left out of the "
                  "interval coverage above.", ""]
    prior = [p for p in results.identified["lsq"].estimator.sources_.items() if not str(p[1]).startswith("identified")]
    if prior:
        lines += ["Not identified by these captive tests (taken from the prior set, the same for every method): "
                  + ", ".join(code(n) for n, _ in prior) + ".", ""]
    return lines


def shared_stage_lines(results, coefficients: pd.DataFrame) -> list[str]:
    """Coefficients every method estimates alike and far from the reference: the stage they share, and for the open-water
    curve what its error amounts to over the tested J_P (the coefficients of a narrow range trade off)."""
    by = coefficients.pivot(index="coefficient", columns="method", values="estimate")
    error = coefficients.groupby("coefficient")["relative_error"].first()
    same = [n for n in by.index if np.allclose(by.loc[n], by.loc[n].iloc[0], rtol=1e-12, atol=0)
            and abs(error.get(n, 0.0)) > 0.05]
    if not same:
        return []
    text = (f"{', '.join(code(n) for n in same)}: the same value in every method, since the three share the stage that "
            "identifies them (only the hull and rudder regressions differ between the methods).")
    frame, ref = results.inputs.frame, results.inputs.reference
    if {"k1", "k2"} & set(same) and (frame["test"] == "open_water").any():
        J = frame.loc[frame["test"] == "open_water", "J_P"].to_numpy(dtype=float)
        j = np.linspace(np.nanmin(J), np.nanmax(J), 50)
        est = by["lsq"] if "lsq" in by else by.iloc[:, 0]
        kt = est["k0"] + est["k1"] * j + est["k2"] * j**2
        kt_ref = ref["k0"] + ref["k1"] * j + ref["k2"] * j**2
        cov = results.identified["lsq"].estimator.covariance_
        rho = float(cov.loc["k1", "k2"] / np.sqrt(cov.loc["k1", "k1"] * cov.loc["k2", "k2"]))
        text += (f" The open-water test spans J_P {np.nanmin(J):.2f}-{np.nanmax(J):.2f}: over it the fitted K_T is within "
                 f"{100 * float(np.max(np.abs(kt / kt_ref - 1))):.1f} % of the reference's, while k1 and k2 (correlation "
                 f"{rho:.3f} in the least-squares covariance) trade off against each other: the simulation uses K_T(J_P), "
                 "whose error is that, not the coefficients' own.")
    return [text, ""]


def notes_section(results) -> list[str]:
    """What each identifier noted and warned about."""
    lines = ["## Notes from the identifiers", ""]
    for m, item in results.identified.items():
        notes = list(item.estimator.notes_) + item.warnings
        lines += [f"- **{METHOD_NAMES[m]}**: " + " ".join(f"{n.rstrip('.')}." for n in notes)]
        if m == "svm" and hasattr(item.estimator, "cv_best_params_"):
            lines[-1] += f" C and epsilon chosen by cross-validation: {item.estimator.cv_best_params_}."
    return lines


def write(results, out: Path) -> tuple[list[Path], str]:
    """Write ``identification.md`` with its figures and CSV tables; returns (files, headline)."""
    coefficients = coefficient_table(results)
    indices = index_values(results)
    methods = method_table(results, coefficients, indices)
    files = [write_csv(coefficients, out / "identification_coefficients.csv"),
             write_csv(methods, out / "identification_methods.csv"),
             write_csv(indices.rename_axis("source").reset_index(), out / "identification_indices.csv")]
    err_png, idx_png = out / "identification_errors.png", out / "identification_indices.png"
    _error_figure(results, coefficients, err_png)
    _index_figure(results, indices, idx_png)
    files += [err_png, idx_png]
    lines = (introduction(results) + summary(results, methods, coefficients) + indices_section(indices, idx_png)
             + coefficients_section(results, coefficients, err_png) + shared_stage_lines(results, coefficients)
             + notes_section(results))
    lines += ["", "Tables: [`identification_coefficients.csv`](identification_coefficients.csv), "
              "[`identification_methods.csv`](identification_methods.csv), "
              "[`identification_indices.csv`](identification_indices.csv).", ""]
    lines.append(results.provenance.footer(("captive conditions", "SVM bootstrap refits", "ANN ensemble")))
    files.insert(0, write_text(out / f"{NAME}.md", "\n".join(lines)))
    headline = (f"median coefficient error vs {results.inputs.reference_label}: "
                + ", ".join(f"{r.method.upper()} {percent(r.median_abs_relative_error, 1, False)}" for r in methods.itertuples())
                + "; fit times " + ", ".join(f"{r.method.upper()} {r.fit_time_s:.1f} s" for r in methods.itertuples())
                + " of CPU.")
    return files, headline
