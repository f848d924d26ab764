"""Report 1, sensitivity: the coefficients ranked by total-order Sobol index for each manoeuvre index.

Two studies, two questions. The *box* (independent uniforms, +-spread around the least-squares
set, every coefficient the simulator takes, or the budget's subset) asks which coefficients
dominate an index if each is uncertain by that much: the literature's question, and the one the
Sakamoto et al. (2019) check is about. The *least-squares posterior* (the identified coefficients'
multivariate normal, sampled in decorrelated coordinates) asks which groups of coefficients carry
the uncertainty that is left given the captive data; its group indices are reported, since a
single coordinate's index depends on the Cholesky ordering (:mod:`uq.space`).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from reports.config import MANOEUVRES
from reports.figures import pyplot, save_figure
from reports.markdown import code, fixed, image, labelled, names, number, table, with_interval, write_csv, write_text

NAME = "sensitivity"

OUTPUT_LABELS = {
    "advance_lpp": "advance",
    "transfer_lpp": "transfer",
    "tactical_diameter_lpp": "tactical diameter",
    "steady_turning_diameter_lpp": "steady turning diameter",
    "overshoot_1_deg": "first overshoot",
    "overshoot_2_deg": "second overshoot",
    "overshoot_3_deg": "third overshoot",
}
KEY_OUTPUTS = {
    "turning_35": ("advance_lpp", "tactical_diameter_lpp"),
    "zigzag_10": ("overshoot_1_deg", "overshoot_2_deg"),
    "zigzag_20": ("overshoot_1_deg", "overshoot_2_deg"),
}
UNITS = {"advance_lpp": "Lpp", "transfer_lpp": "Lpp", "tactical_diameter_lpp": "Lpp", "steady_turning_diameter_lpp": "Lpp"}
SAKAMOTO = {"Y_v": ("Y_v",), "a_H": ("a_H",), "gamma_R": ("gamma_R_minus", "gamma_R_plus")}
"""Sakamoto et al. 2019 (Ocean Eng. 188:106257): accurate Y'v, a_H and gamma_R are the key to the KVLCC2 zig-zag."""
SAKAMOTO_OUTPUTS = (("zigzag_10", "overshoot_1_deg"), ("zigzag_10", "overshoot_2_deg"),
                    ("zigzag_20", "overshoot_1_deg"), ("zigzag_20", "overshoot_2_deg"))
SHOWN = 12
MANOEUVRE_SHORT = {"turning_35": "turn", "zigzag_10": "10/10", "zigzag_20": "20/20"}
DOMINANT_SHARE = 0.8
DOMINANT_MAX = 5


def label(output: str) -> str:
    return OUTPUT_LABELS.get(output, output.replace("_", " "))


def ranking(ds, output: str) -> pd.DataFrame:
    """Coefficients of one output by total-order index, largest first (NaN last), with first order beside."""
    sel = ds.sel(output=output)
    frame = pd.DataFrame({
        "parameter": [str(p) for p in ds["parameter"].values],
        "group": [str(g) for g in ds["parameter_group"].values],
        "ST": sel["ST"].values, "ST_conf": sel["ST_conf"].values,
        "S1": sel["S1"].values, "S1_conf": sel["S1_conf"].values,
    })
    frame = frame.sort_values("ST", ascending=False, na_position="last", kind="stable").reset_index(drop=True)
    frame.insert(0, "rank", np.arange(1, len(frame) + 1))
    return frame


def group_table(ds, output: str) -> pd.DataFrame:
    if "ST_group" not in ds:
        return pd.DataFrame(columns=["group", "ST", "ST_conf", "S1", "S1_conf"])
    sel = ds.sel(output=output)
    frame = pd.DataFrame({"group": [str(g) for g in ds["group"].values], "ST": sel["ST_group"].values,
                          "ST_conf": sel["ST_group_conf"].values, "S1": sel["S1_group"].values,
                          "S1_conf": sel["S1_group_conf"].values})
    return frame.sort_values("ST", ascending=False, na_position="last", kind="stable").reset_index(drop=True)


def dominant(rank: pd.DataFrame) -> pd.DataFrame:
    """The fewest coefficients (at most 5) whose total-order indices make up 80 % of the sum of all."""
    st = rank["ST"].clip(lower=0).fillna(0.0)
    total = float(st.sum())
    if total <= 0:
        return rank.iloc[:0]
    share = st.cumsum() / total
    n = int(np.searchsorted(share.to_numpy(), DOMINANT_SHARE) + 1)
    return rank.iloc[:min(n, DOMINANT_MAX)]


def dominance_sentence(rank: pd.DataFrame, groups: pd.DataFrame, what: str) -> str:
    """A sentence computed from the indices: which coefficients dominate, how much interactions matter."""
    top = dominant(rank)
    if top.empty:
        return f"The {what} does not vary over this space (all indices are zero or undefined)."
    st = rank["ST"].clip(lower=0).fillna(0.0)
    share = float(top["ST"].clip(lower=0).sum() / st.sum())
    items = [f"{code(r.parameter)} (S_T {with_interval(r.ST, r.ST_conf, 2)})" for r in top.itertuples()]
    s1 = float(rank["S1"].clip(lower=0).fillna(0).sum())
    verb = "is dominated by" if len(top) <= 3 else "depends mostly on"
    text = f"The {what} {verb} {names(items)}: {share:.0%} of the summed total-order indices. "
    if s1 >= 0.95:
        text += f"The first-order indices sum to {s1:.2f}: the {what} is close to additive in the coefficients, interactions matter little."
    else:
        text += f"The first-order indices sum to {s1:.2f}, so interactions carry about {1 - s1:.0%} of its variance."
    if not groups.empty and np.isfinite(groups["ST"].iloc[0]):
        g = groups.iloc[0]
        text += f" By group, {code(g.group)} leads (S_T {with_interval(g.ST, g.ST_conf, 2)})."
    return text


def sakamoto_check(sobol: dict, k: int) -> tuple[pd.DataFrame, str, str]:
    """Are Y'v, a_H and gamma_R among the top ``k`` coefficients by total-order index for the zig-zag overshoots?

    gamma_R counts by the larger of gamma_R_minus, gamma_R_plus. Per output the ranks, and over the
    four overshoots the ranking by mean S_T; the verdict is on the latter: all three in the top k:
    confirmed; one or two: partly confirmed; none: not confirmed.
    """
    rows, means = [], {}
    varied = None
    outputs = [(m, o) for m, o in SAKAMOTO_OUTPUTS if m in sobol and o in sobol[m]["output"].values]
    for m, o in outputs:
        rank = ranking(sobol[m], o)
        varied = set(rank["parameter"])
        for name, members in SAKAMOTO.items():
            present = rank[rank["parameter"].isin(members)]
            row = {"manoeuvre": m, "output": o, "coefficient": name, "via": "", "rank": np.nan, "ST": np.nan,
                   "ST_conf": np.nan, "in_top_k": False, "k": k, "n_parameters": len(rank)}
            if not present.empty:
                best = present.iloc[0]
                row.update(via=best.parameter, rank=int(best["rank"]), ST=best.ST, ST_conf=best.ST_conf,
                           in_top_k=bool(best["rank"] <= k))
            rows.append(row)
        for r in rank.itertuples():
            means.setdefault(r.parameter, []).append(r.ST)
    frame = pd.DataFrame(rows)
    if not outputs:
        return frame, "not assessed", "No zig-zag overshoot indices were computed: the check cannot be made."
    mean = pd.Series({p: float(np.nanmean(v)) for p, v in means.items()}).sort_values(ascending=False)
    mean_rank = pd.Series(np.arange(1, len(mean) + 1), index=mean.index)

    def position(name):
        members = [m for m in SAKAMOTO[name] if m in mean_rank.index]
        if not members:
            return None
        best = min(members, key=lambda m: mean_rank[m])
        return best, int(mean_rank[best]), float(mean[best])

    found = {name: position(name) for name in SAKAMOTO}
    in_top = [n for n, f in found.items() if f is not None and f[1] <= k]
    not_varied = [n for n, f in found.items() if f is None]
    verdict = "confirmed" if len(in_top) == len(SAKAMOTO) else "partly confirmed" if in_top else "not confirmed"
    per_output = frame.groupby("coefficient")["in_top_k"].sum() if not frame.empty else pd.Series(dtype=int)
    parts = []
    for n, f in found.items():
        if f is None:
            parts.append(f"{n} was not varied")
        else:
            via = f" (as {code(f[0])})" if f[0] != n else ""
            parts.append(f"{code(n)}{via} ranks {f[1]} (mean S_T {f[2]:.3f}; in the top {k} for "
                         f"{int(per_output.get(n, 0))} of the {len(outputs)} overshoots)")
    top = ", ".join(f"{code(p)} {v:.3f}" for p, v in mean.head(k).items())
    sentence = (f"**{verdict.capitalize()}.** Over the {len(outputs)} zig-zag overshoots "
                f"({', '.join(MANOEUVRE_SHORT[m] + ' ' + label(o) for m, o in outputs)}), "
                f"ranked by mean total-order index among the {len(mean)} varied coefficients, "
                f"{'; '.join(parts)}. The top {k}: {top}.")
    if in_top and len(in_top) < len(SAKAMOTO):
        sentence += f" In the top {k}: {names([code(n) for n in in_top])}; not: {names([code(n) for n in SAKAMOTO if n not in in_top])}."
    if not_varied:
        sentence += " This budget varies a subset of the coefficients, so the check is incomplete."
    if varied is not None and len(varied) < 30:
        sentence += (f" Only {len(varied)} coefficients are varied in this run: a top-{k} among them says less than "
                     "among all of them.")
    return frame, verdict, sentence


def order_sentence(forward: pd.DataFrame, reverse: pd.DataFrame | None, order: list[str]) -> str:
    """Which group leads, in both Cholesky orders where the reversed study ran, and how far the order moves S_T."""
    lead = forward.iloc[0] if not forward.empty and np.isfinite(forward["ST"].iloc[0]) else None
    if lead is None:
        return "."
    text = f"; in the order with {code(order[0])} first, {code(lead.group)} leads (S_T {with_interval(lead.ST, lead.ST_conf, 2)})"
    if reverse is None or reverse.empty:
        return text + "."
    rev = reverse.sort_values("ST", ascending=False)
    other = rev.index[0]
    effect = (reverse["ST"] - forward.set_index("group")["ST"].reindex(reverse.index)).abs()
    worst = effect.idxmax()
    text += (f", with {code(order[-1])} first {code(other)} leads (S_T {fixed(rev['ST'].iloc[0], 2)}); the order moves "
             f"{code(worst)}'s S_T most, by {fixed(effect[worst], 2)}")
    if other == lead.group:
        text += f". {code(lead.group)} leads in both orders: that finding does not depend on the order."
    else:
        text += ". The leading group depends on the order: read the two columns as bounds, not as a ranking."
    return text


def _bar_figure(sobol: dict, manoeuvres: dict, path: Path) -> None:
    plt = pyplot()
    panels = [(m, o) for m in manoeuvres if m in sobol for o in KEY_OUTPUTS.get(m, ()) if o in sobol[m]["output"].values]
    cols = 2
    rows = int(np.ceil(len(panels) / cols))
    fig, axes = plt.subplots(rows, cols, figsize=(12, 3.6 * rows), squeeze=False)
    for ax, (m, o) in zip(axes.flat, panels):
        rank = ranking(sobol[m], o).head(SHOWN).iloc[::-1]
        y = np.arange(len(rank))
        ax.barh(y + 0.2, rank["ST"], 0.4, xerr=rank["ST_conf"], color="C0", label="total order S_T", capsize=2)
        ax.barh(y - 0.2, rank["S1"], 0.4, xerr=rank["S1_conf"], color="C1", label="first order S_1", capsize=2)
        ax.set_yticks(y, rank["parameter"])
        ax.set_xlabel("Sobol index [-] (error bars: 95 % bootstrap interval)")
        ax.set_title(f"{manoeuvres[m]}: {label(o)}", fontsize=10)
        ax.grid(True, axis="x", alpha=0.3)
        ax.set_xlim(left=min(0.0, float(np.nanmin(rank[["ST", "S1"]].to_numpy() - rank[["ST_conf", "S1_conf"]].to_numpy()))))
    for ax in list(axes.flat)[len(panels):]:
        ax.set_visible(False)
    axes.flat[0].legend(loc="lower right", fontsize=8)
    fig.suptitle("Sobol indices over the box: the 12 coefficients with the largest total-order index")
    fig.tight_layout()
    save_figure(fig, path)


def _group_figure(results, path: Path) -> None:
    """Small multiples, one panel per study, manoeuvre and index: few bars each, so nothing needs ten colours."""
    plt = pyplot()
    panels = [(study, m, o) for study, runs in (("box", results.sobol), ("posterior", results.posterior_sobol))
              for m, ds in runs.items()
              for o in KEY_OUTPUTS.get(m, ()) if "ST_group" in ds and o in ds["output"].values]
    if not panels:
        return
    cols = min(4, len(panels))
    rows = int(np.ceil(len(panels) / cols))
    fig, axes = plt.subplots(rows, cols, figsize=(3.4 * cols, 2.9 * rows + 0.6), squeeze=False)
    order = None
    for ax, (study, m, o) in zip(axes.flat, panels):
        ds = (results.sobol if study == "box" else results.posterior_sobol)[m]
        groups = [str(g) for g in ds["group"].values]
        y = np.arange(len(groups))[::-1]
        st = ds["ST_group"].sel(output=o).to_pandas().reindex(groups)
        conf = ds["ST_group_conf"].sel(output=o).to_pandas().reindex(groups)
        if study == "box":
            ax.barh(y, st.fillna(0), 0.6, xerr=conf.fillna(0), color="C0", capsize=2)
            title = f"box: {MANOEUVRE_SHORT.get(m, m)} {label(o)}"
        else:
            order = list(dict.fromkeys(str(g) for g in ds["parameter_group"].values))
            ax.barh(y + 0.18, st.fillna(0), 0.36, xerr=conf.fillna(0), color="C1", capsize=2)
            rev = results.posterior_sobol_reversed.get(m)
            if rev is not None:
                rst = rev["ST_group"].sel(output=o).to_pandas().reindex(groups)
                rconf = rev["ST_group_conf"].sel(output=o).to_pandas().reindex(groups)
                ax.barh(y - 0.18, rst.fillna(0), 0.36, xerr=rconf.fillna(0), color="C2", hatch="//", capsize=2)
            title = f"posterior: {MANOEUVRE_SHORT.get(m, m)} {label(o)}"
        ax.set_yticks(y, groups, fontsize=8)
        ax.set_title(title, fontsize=9)
        ax.set_xlim(left=0.0)
        ax.grid(True, axis="x", alpha=0.3)
        ax.set_xlabel("total-order group index S_T [-]", fontsize=8)
    for ax in list(axes.flat)[len(panels):]:
        ax.set_visible(False)
    from matplotlib.patches import Patch

    handles = [Patch(color="C0", label="box (independent uniforms)")]
    if results.posterior_sobol:
        handles.append(Patch(color="C1", label=f"least-squares posterior, Cholesky order {order[0] if order else ''} first"))
    if results.posterior_sobol_reversed:
        handles.append(Patch(facecolor="C2", hatch="//", label=f"posterior, order reversed ({order[-1] if order else ''} first)"))
    fig.legend(handles=handles, loc="lower center", ncol=len(handles), fontsize=8, frameon=False)
    fig.suptitle("Group indices (error bars: 95 % bootstrap interval)", fontsize=10)
    fig.tight_layout(rect=(0, 0.05, 1, 1))
    save_figure(fig, path)


def write(results, out: Path) -> tuple[list[Path], str]:
    """Write ``sensitivity.md`` with its figures and CSV tables; returns (files, headline)."""
    cfg = results.config
    sobol = results.sobol
    files = []
    ranking_rows, group_rows = [], []
    for m, ds in sobol.items():
        for o in ds["output"].values:
            ranking_rows.append(labelled(ranking(ds, str(o)), study="box", manoeuvre=m, output=str(o)))
    for study, sob in (("box", sobol), ("lsq-posterior", results.posterior_sobol),
                       ("lsq-posterior-reversed-order", results.posterior_sobol_reversed)):
        for m, ds in sob.items():
            for o in ds["output"].values:
                g = labelled(group_table(ds, str(o)), study=study, manoeuvre=m, output=str(o))
                g["output_variance"] = float(ds["output_variance"].sel(output=o))
                group_rows.append(g)
    files.append(write_csv(pd.concat(ranking_rows, ignore_index=True), out / "sensitivity_ranking.csv"))
    files.append(write_csv(pd.concat(group_rows, ignore_index=True), out / "sensitivity_groups.csv"))
    sak, verdict, sak_sentence = sakamoto_check(sobol, cfg.top_k)
    files.append(write_csv(sak, out / "sensitivity_sakamoto.csv"))
    bars = out / "sensitivity_indices.png"
    _bar_figure(sobol, MANOEUVRES, bars)
    files.append(bars)
    groups_png = out / "sensitivity_groups.png"
    _group_figure(results, groups_png)
    if groups_png.exists():
        files.append(groups_png)

    box = results.box_space
    any_ds = next(iter(sobol.values()))
    lines = ["# Sensitivity: which coefficients dominate each index", "",
             f"Ship {results.ship.name}, coefficients identified by least squares from the captive data. "
             "Sobol indices (SALib: Saltelli's design on a scrambled Sobol' sequence, Saltelli 2010 estimators, "
             f"bootstrap 95 % intervals) of the {names(list(MANOEUVRES.values()))}.", "",
             "## What the indices mean", "",
             f"The inputs are **independent uniforms over a box**: {box.description} around the least-squares values, "
             f"for {box.dimension} coefficients ({'all the simulator takes' if cfg.sobol_parameters is None else 'a subset: ' + ', '.join(box.names)}). "
             "A total-order index S_T is the share of an index's variance that goes away if that coefficient were known "
             "exactly (with all its interactions); the first-order index S_1 is its share alone. So the ranking answers: "
             f"*if every coefficient were uncertain by {100 * cfg.spread:g} % of its value, which ones would decide the "
             "prediction?* It does not say which coefficients are uncertain given the captive data: that is the "
             "posterior study at the end.", "",
             f"N = {any_ds.attrs['N']} base points, {any_ds.attrs['n_runs']} simulations per manoeuvre "
             f"(with the group design), failed runs per manoeuvre: "
             + ", ".join(f"{MANOEUVRE_SHORT[m]} {ds.attrs['n_failed']}" for m, ds in sobol.items())
             + f" (at most {100 * cfg.max_failed:g} % accepted; failed blocks are left out, never imputed).", "",
             image(bars, "Sobol indices"), ""]
    headline_parts = []
    for m, ds in sobol.items():
        lines += [f"## {MANOEUVRES[m]}", ""]
        for o in KEY_OUTPUTS.get(m, ()):
            if o not in ds["output"].values:
                continue
            r = ranking(ds, o)
            g = group_table(ds, o)
            mean = float(ds["output_mean"].sel(output=o))
            sd = float(np.sqrt(ds["output_variance"].sel(output=o)))
            unit = UNITS.get(o, "deg")
            lines += [f"### {label(o).capitalize()}", "",
                      f"Over the box: mean {number(mean)} {unit}, standard deviation {number(sd)} {unit}. "
                      + dominance_sentence(r, g, label(o)), ""]
            lines += [table([(i.rank, code(i.parameter), i.group, with_interval(i.ST, i.ST_conf), with_interval(i.S1, i.S1_conf))
                             for i in r.head(8).itertuples()], ["rank", "coefficient", "group", "S_T ± 95 %", "S_1 ± 95 %"],
                            ["r", "l", "l", "r", "r"]), ""]
            if m in ("turning_35", "zigzag_20") and o in ("tactical_diameter_lpp", "overshoot_1_deg"):
                top = dominant(r)
                headline_parts.append(f"{MANOEUVRE_SHORT[m]} {label(o)}: {names([code(p) for p in top['parameter']])}")
        if "ST_group" in ds:
            outs = [o for o in KEY_OUTPUTS.get(m, ()) if o in ds["output"].values]
            gl = [str(x) for x in ds["group"].values]
            lines += ["Group indices (S_T ± 95 %):", "",
                      table([(code(gr),) + tuple(with_interval(float(ds["ST_group"].sel(output=o, group=gr)),
                                                               float(ds["ST_group_conf"].sel(output=o, group=gr)), 2) for o in outs)
                             for gr in gl], ["group"] + [label(o) for o in outs]), ""]
    lines += ["## Sakamoto et al. (2019): are Y'v, a_H and gamma_R the key to the zig-zag?", "",
              "Sakamoto et al. (Ocean Eng. 188:106257) found that an accurate Y'v, a_H and gamma_R decide the KVLCC2 "
              f"zig-zag predictions. The check here: are they among the top {cfg.top_k} coefficients by total-order index "
              "for the overshoots (gamma_R by the larger of gamma_R_minus and gamma_R_plus)? The verdict is on the ranking by "
              "mean S_T over the overshoots: all three in its top "
              f"{cfg.top_k}: confirmed; one or two: partly confirmed; none: not confirmed. The box gives every coefficient the "
              f"same relative spread ({100 * cfg.spread:g} %); a coefficient known better than that (a_H is identified to a few "
              "per cent by rudder tests) matters less than its index here suggests, one known worse matters more.", "",
              sak_sentence, ""]
    if not sak.empty:
        lines += [table([(MANOEUVRE_SHORT[r.manoeuvre] + " " + label(r.output),
                          code(r.coefficient), code(r.via) if r.via else "not varied",
                          "-" if not np.isfinite(r.rank) else f"{int(r.rank)} of {r.n_parameters}",
                          with_interval(r.ST, r.ST_conf), "yes" if r.in_top_k else "no") for r in sak.itertuples()],
                        ["overshoot", "coefficient", "as", "rank", "S_T ± 95 %", f"top {cfg.top_k}"],
                        ["l", "l", "l", "r", "r", "l"]), ""]
    lines += ["## Given our captive data: the least-squares posterior", ""]
    if results.posterior_sobol:
        ds0 = next(iter(results.posterior_sobol.values()))
        across = float(ds0.attrs.get("cross_group_correlation", np.nan))
        lines += ["Here the inputs are the least-squares estimate and its covariance (a multivariate normal over the "
                  f"{ds0.attrs['dimension']} identified coefficients; the others stay at their prior values), sampled in "
                  "decorrelated (Cholesky) coordinates. A single coordinate's index depends on the order of the "
                  "decomposition, so only the group indices are shown; the largest correlation between coefficients of "
                  f"different groups is {fixed(across, 2)}"
                  + (" (the groups are independent: the indices have their usual meaning)." if across < 1e-9 else
                     ", so a group's index is the part of the variance it adds beyond the groups before it, in the order "
                     + ", ".join(dict.fromkeys(str(g) for g in ds0['parameter_group'].values)) + "."), ""]
        reversed_ = results.posterior_sobol_reversed
        order = list(dict.fromkeys(str(g) for g in ds0["parameter_group"].values))
        if reversed_ and across >= 1e-9:
            lines += ["**The order effect, quantified.** Each posterior study was run twice: with the groups in the order "
                      f"above ({code(order[0])} first) and reversed ({code(order[-1])} first). A group first in the order "
                      "gets its full index (its own effect and what its correlated partners carry along), last only what "
                      f"it adds beyond all the others (Mara & Tarantola 2012): for {code(order[0])} and {code(order[-1])}, "
                      "first in one order and last in the other, the two columns are those two bounds of their share; the "
                      "middle groups' values are partial indices between them. Where the columns differ much, the "
                      "group's importance cannot be told apart from its correlated partners' by these data.", ""]
        for m, ds in results.posterior_sobol.items():
            for o in KEY_OUTPUTS.get(m, ()):
                if o not in ds["output"].values:
                    continue
                g = group_table(ds, o)
                sd_post = float(np.sqrt(ds["output_variance"].sel(output=o)))
                sd_box = float(np.sqrt(sobol[m]["output_variance"].sel(output=o))) if m in sobol else np.nan
                unit = UNITS.get(o, "deg")
                rev = group_table(reversed_[m], o).set_index("group") if m in reversed_ else None
                sentence = (f"**{MANOEUVRES[m]}, {label(o)}**: standard deviation {number(sd_post)} {unit} given the captive "
                            f"data, against {number(sd_box)} {unit} over the box")
                sentence += order_sentence(g, rev, order)
                header = ["group", f"S_T ± 95 % ({order[0]} first)", f"S_1 ± 95 % ({order[0]} first)"]
                rows = []
                for r in g.itertuples():
                    row = [code(r.group), with_interval(r.ST, r.ST_conf), with_interval(r.S1, r.S1_conf)]
                    if rev is not None and r.group in rev.index:
                        b = rev.loc[r.group]
                        row += [with_interval(b.ST, b.ST_conf), fixed(abs(b.ST - r.ST), 2)]
                    rows.append(row)
                if rev is not None:
                    header += [f"S_T ± 95 % ({order[-1]} first)", "order effect on S_T"]
                lines += [sentence, "", table(rows, header), ""]
        if groups_png.exists():
            lines += [image(groups_png, "group indices"), ""]
    else:
        lines += [f"Not computed: {results.posterior_note or 'no posterior study in this budget'}.", ""]
    lines += ["Tables: [`sensitivity_ranking.csv`](sensitivity_ranking.csv) (every output, coefficients by S_T), "
              "[`sensitivity_groups.csv`](sensitivity_groups.csv), [`sensitivity_sakamoto.csv`](sensitivity_sakamoto.csv).", ""]
    keys = ("Sobol, box", "Sobol, least-squares posterior", "captive conditions")
    lines.append(results.provenance.footer(keys))
    md = write_text(out / f"{NAME}.md", "\n".join(lines))
    files.insert(0, md)
    headline = "; ".join(headline_parts) + f". Sakamoto et al. finding (Y'v, a_H, gamma_R): {verdict}."
    return files, headline
