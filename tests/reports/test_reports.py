"""The main job end to end (quick budget): every report file, and the figures' content checked through their data."""

import re
import time

import numpy as np
import pandas as pd
import pytest
import xarray as xr

import mmg
from mmg.manoeuvres.studies import UQ_STUDIES
from reports.cli.main import main
from reports.job.config import QUICK_PARAMETERS, ReportConfig
from reports.markdown import number
from reports.sensitivity_findings import SAKAMOTO, sakamoto_check

REPORTS = ("sensitivity", "bands", "identification", "zigzag_growth", "validation", "design")
FIGURES = ("sensitivity_indices.png", "sensitivity_groups.png", "bands_tracks.png", "bands_heading.png",
           "bands_tactical_diameter.png", "identification_errors.png", "identification_indices.png",
           "zigzag_growth_20.png", "zigzag_growth_10.png", "validation_turning.png", "validation_zigzag.png",
           "design_plan.png")
TABLES = ("sensitivity_ranking.csv", "sensitivity_groups.csv", "sensitivity_sakamoto.csv", "bands_turning.csv",
          "bands_indices.csv", "bands_tactical_diameter_samples.csv", "identification_coefficients.csv",
          "identification_methods.csv", "identification_indices.csv", "zigzag_bands.csv", "zigzag_st_series.csv",
          "zigzag_events.csv", "validation_indices.csv", "validation_imo.csv", "design_plan.csv")
HAVE_MARIN = all(mmg.marin_run_path(r).is_file() for r in ("tc_-35", "tc_35", "zz_-20", "zz_20"))


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    out = tmp_path_factory.mktemp("quick") / "report"
    start = time.perf_counter()
    code = main(["report", "--quick", "--out", str(out), "--no-progress"])
    return out, code, time.perf_counter() - start


def test_quick_job_writes_every_report_file(quick):
    out, code, wall = quick
    assert code == 0  # its wall time is measured by benchmarks/report_time.py, not asserted here
    for name in REPORTS:
        assert (out / f"{name}.md").is_file(), name
    for name in FIGURES + TABLES + ("README.md", "run.json"):
        assert (out / name).is_file() and (out / name).stat().st_size > 0, name
    assert not [p for p in out.rglob("chunk-*")], "the job's campaigns keep their chunks in memory"
    saved = {p.name for p in (out / "data").glob("*.nc")}
    assert {"sobol_box_turning_35.nc", "sobol_box_zigzag_20.nc", "montecarlo_turning_35_lsq.nc",
            "montecarlo_zigzag_20_box.nc"} <= saved
    with xr.open_dataset(out / "data" / "sobol_box_turning_35.nc") as ds:
        ranking = pd.read_csv(out / "sensitivity_ranking.csv")
        td = ranking[(ranking.manoeuvre == "turning_35") & (ranking.output == "tactical_diameter_lpp")].iloc[0]
        assert float(ds["ST"].sel(output="tactical_diameter_lpp", parameter=td.parameter)) == pytest.approx(td.ST, rel=1e-8)
    # every link in every report resolves to a file beside it
    for md in out.glob("*.md"):
        for target in re.findall(r"\]\(([^)#]+)\)", md.read_text()):
            assert (out / target).is_file(), f"{md.name} links to missing {target}"


def test_index_states_seed_sample_sizes_versions_and_links(quick):
    out, _, _ = quick
    text = (out / "README.md").read_text()
    for name in REPORTS:
        assert f"]({name}.md)" in text
    assert "Seed 1" in text and "quick budget" in text
    for package in ("mmg-uq", "numpy", "SALib", "scikit-learn", "torch"):
        assert f"| {package} |" in text, package
    assert "N = 64 base points, D = 12 coefficients" in text and "128 samples per space" in text
    assert "| total |" in text
    for name in REPORTS:
        body = (out / f"{name}.md").read_text()
        assert "## Run" in body and "seed 1" in body and "SALib" in body, name


def test_band_contains_its_median_at_all_times(quick):
    out, _, _ = quick
    bands = pd.read_csv(out / "bands_turning.csv")
    assert set(bands["method"]) == {"lsq", "svm", "ann"}
    assert set(bands["series"]) == {"x_m", "y_m", "psi_deg", "r_deg_s"}
    for (method, series), b in bands.groupby(["method", "series"]):
        assert len(b) == 60 and np.all(np.isfinite(b[["p2.5", "p50", "p97.5"]].to_numpy())), (method, series)
        assert np.all(b["p2.5"] <= b["p50"]) and np.all(b["p50"] <= b["p97.5"]), (method, series)
        assert np.all(np.diff(b["time_s"]) > 0)
    psi = bands[(bands.method == "lsq") & (bands.series == "psi_deg")]
    assert psi["p50"].iloc[-1] == pytest.approx(360.0, abs=30.0)  # the turn runs to 360 deg
    zz = pd.read_csv(out / "zigzag_bands.csv")
    assert set(zz["space"]) == {"box", "lsq"} and set(zz["manoeuvre"]) == {"zigzag_10", "zigzag_20"}
    assert np.all(zz["p2.5"] <= zz["p50"]) and np.all(zz["p50"] <= zz["p97.5"])


def test_tactical_diameter_interval_is_the_samples_95_percent_and_the_report_says_so(quick):
    out, _, _ = quick
    intervals = pd.read_csv(out / "bands_indices.csv")
    samples = pd.read_csv(out / "bands_tactical_diameter_samples.csv")
    td = intervals[intervals.output == "tactical_diameter_lpp"].set_index("method")
    for method, s in samples.groupby("method"):
        x = s["tactical_diameter_lpp"].to_numpy()
        low, high = np.percentile(x, [2.5, 97.5])
        assert td.loc[method, "low_95"] == pytest.approx(low, rel=1e-5)
        assert td.loc[method, "high_95"] == pytest.approx(high, rel=1e-5)
        assert 0.9 <= np.mean((x >= low) & (x <= high)) <= 1.0
    text = (out / "bands.md").read_text()
    row = td.loc["lsq"]
    assert f"95 % interval [{row.low_95:.2f}, {row.high_95:.2f}] Lpp" in text
    if HAVE_MARIN:
        marin = float(mmg.turning_indices(mmg.read_marin("tc_-35")).tactical_diameter_lpp[0])
        assert row.marin == pytest.approx(marin, rel=1e-5)


@pytest.mark.skipif(not HAVE_MARIN, reason=f"MARIN free-running data not found in {mmg.marin_run_path('tc_35').parent}")
def test_the_job_bands_hold_the_sets_model_form(quick, l7):
    """bands.md's least-squares tactical-diameter band adds the set's model form beside its parameter part: the
    model form's std is the set's error on the two measured turns, sqrt((2 x 0.05^2 + e_35^2 + e_-35^2) / 4) (two
    pseudo-observations at the published +-0.1 Lpp read as 95 %) with e
    the measured tactical diameter less the set's own run at the run's approach speed (simulated here with mmg,
    independently of the job), and the band holds its parameter part."""
    from mmg.io.runs import read_run_for
    from mmg.manoeuvres.registry import from_attrs
    from surrogate import LeastSquares

    out, _, _ = quick
    row = pd.read_csv(out / "bands_indices.csv").set_index(["method", "output"]).loc[("lsq", "tactical_diameter_lpp")]
    config = ReportConfig.quick()
    est = LeastSquares().fit(mmg.virtual_captive_test(l7, measurement=config.measurement(), seed=config.seed,
                                                      negative=config.negative))
    errors = []
    for name in ("tc_35", "tc_-35"):
        run = read_run_for(name, l7.particulars.Lpp)
        turn = from_attrs({k: run.attrs[k] for k in ("manoeuvre", "rudder_angle_deg", "first_rudder")})
        sim = mmg.simulate(l7.with_particulars(U0=float(run.attrs["U0"])), est.to_coefficient_set(), turn)
        errors.append(float(mmg.turning_indices(run).tactical_diameter_lpp[0])
                      - float(mmg.turning_indices(sim).tactical_diameter_lpp[0]))
    assert row.model_form_std == pytest.approx(np.sqrt((2 * 0.05**2 + np.sum(np.square(errors))) / 4), rel=1e-6)
    assert row.model_form_dof == 4.0
    assert row.low_95 < row.parameter_low_95 and row.parameter_high_95 < row.high_95
    assert row.band_contents.startswith("parameter and model form (model form std")
    transfer = pd.read_csv(out / "bands_indices.csv").set_index(["method", "output"]).loc[("lsq", "transfer_lpp")]
    assert transfer.band_contents.startswith("parameter only: no model-form estimate for this index")
    assert "**What the bands hold.** Two parts" in (out / "bands.md").read_text()


def test_sensitivity_ranking_is_sorted_by_the_total_order_index(quick):
    out, _, _ = quick
    ranking = pd.read_csv(out / "sensitivity_ranking.csv")
    assert set(ranking["manoeuvre"]) == set(UQ_STUDIES)
    keys = ["study", "manoeuvre", "output"]
    for key, r in ranking.groupby(keys):
        st = r["ST"].to_numpy()
        finite = st[np.isfinite(st)]
        assert np.all(np.diff(finite) <= 0), key
        assert np.all(np.isfinite(st[: finite.size])), f"{key}: NaN indices come last"
        assert list(r["rank"]) == list(range(1, len(r) + 1))
        assert set(r["parameter"]) == set(QUICK_PARAMETERS)
    td = ranking[(ranking.manoeuvre == "turning_35") & (ranking.output == "tactical_diameter_lpp")]
    assert np.all(td["ST_conf"] >= 0) and td["ST"].iloc[0] > 0.1
    # the sentence names the coefficient the table ranks first
    text = (out / "sensitivity.md").read_text()
    section = text.split("### Tactical diameter")[1]
    assert f"`{td['parameter'].iloc[0]}` (S_T {td['ST'].iloc[0]:.2f}" in section.split("\n\n")[1]


def test_sakamoto_check_is_computed_from_the_zigzag_indices(quick):
    out, _, _ = quick
    sak = pd.read_csv(out / "sensitivity_sakamoto.csv")
    ranking = pd.read_csv(out / "sensitivity_ranking.csv")
    assert set(sak["coefficient"]) == set(SAKAMOTO)
    for r in sak.itertuples():
        ranked = ranking[(ranking.study == "box") & (ranking.manoeuvre == r.manoeuvre) & (ranking.output == r.output)]
        best = ranked[ranked.parameter.isin(SAKAMOTO[r.coefficient])].iloc[0]
        assert r.via == best.parameter and r.rank == best["rank"] and r.in_top_k == (best["rank"] <= 5)
    text = (out / "sensitivity.md").read_text()
    assert re.search(r"\*\*(Confirmed|Partly confirmed|Not confirmed)\.\*\*", text)


def test_identification_table_has_the_three_methods_and_errors_against_the_truth(quick, l7):
    out, _, _ = quick
    methods = pd.read_csv(out / "identification_methods.csv")
    assert list(methods["method"]) == ["lsq", "svm", "ann"]
    assert np.all(methods["fit_time_s"] > 0) and np.all(methods["n_identified"] == 24)
    coefficients = pd.read_csv(out / "identification_coefficients.csv")
    truth = l7.coefficients.to_dict()
    assert set(coefficients["method"]) == {"lsq", "svm", "ann"}
    np.testing.assert_allclose(coefficients["reference"], [truth[c] for c in coefficients["coefficient"]])
    np.testing.assert_allclose(coefficients["error"], coefficients["estimate"] - coefficients["reference"], atol=1e-9)
    indices = pd.read_csv(out / "identification_indices.csv").set_index("source")
    assert list(indices.index) == ["truth", "lsq", "svm", "ann"]
    expected = float(mmg.turning_indices(mmg.simulate(l7, manoeuvre=mmg.Turning(35, until_heading_deg=360))).tactical_diameter_lpp[0])
    assert indices.loc["truth", "tactical diameter [Lpp]"] == pytest.approx(expected, rel=1e-9)


def test_zigzag_growth_tables(quick):
    out, _, _ = quick
    st = pd.read_csv(out / "zigzag_st_series.csv")
    assert set(st["series"]) == {"psi_deg", "r_deg_s"} and set(st["parameter"]) == set(QUICK_PARAMETERS)
    assert st.groupby(["manoeuvre", "series", "parameter"]).size().eq(20).all()
    events = pd.read_csv(out / "zigzag_events.csv")
    rev = events[(events.manoeuvre == "zigzag_20") & (events.space == "box") & (events.event == "reversal")].sort_values("k")
    assert list(rev["k"]) == [1, 2, 3, 4] and rev["std"].iloc[-1] > rev["std"].iloc[0]
    text = (out / "zigzag_growth.md").read_text()
    assert f"{rev['std'].iloc[0]:.1f} s at the first reversal" in text


@pytest.mark.skipif(not HAVE_MARIN, reason=f"MARIN free-running data not found in {mmg.marin_run_path('tc_35').parent}")
def test_validation_measured_values_are_mmgs_indices_of_the_marin_files(quick):
    out, _, _ = quick
    table = pd.read_csv(out / "validation_indices.csv")
    assert set(table["run"]) == {"tc_-35", "tc_35", "zz_-20", "zz_20"}
    for run, rows in table.groupby("run"):
        idx = mmg.indices(mmg.read_marin(run))
        for r in rows.itertuples():
            if r.index.startswith("overshoot_"):
                expected = float(idx.overshoot_deg.sel(overshoot=int(r.index.split("_")[1]))[0])
            else:
                expected = float(idx[r.index][0])
            if np.isnan(expected):  # a steady turn the run never reaches (mmg.indices): not reached in both
                assert np.isnan(r.measured), (run, r.index)
                continue
            assert r.measured == pytest.approx(expected, rel=1e-9), (run, r.index)
    imo = pd.read_csv(out / "validation_imo.csv")
    assert set(imo["source"]) == {"truth", "lsq", "svm", "ann", "MARIN"}
    td = imo[(imo.source == "lsq") & (imo.criterion == "tactical_diameter")].iloc[0]
    assert td["limit"] == 5.0 and bool(td["passed"]) == (td["value"] <= 5.0)


@pytest.mark.skipif(not HAVE_MARIN, reason=f"MARIN free-running data not found in {mmg.marin_run_path('tc_35').parent}")
def test_quick_validation_compares_with_the_captive_prior_and_leaves_the_transfer_out(quick):
    out, _, _ = quick
    text = (out / "validation.md").read_text()
    assert "## Where calibration does worse than its captive prior" in text
    section = text.split("## Facility transfer: fitted to HSVA's zig-zags, predicting MARIN's runs")[1]
    assert section.lstrip().startswith("*Not computed*: the facility transfer is run by the full budget only")
    assert not (out / "validation_transfer.csv").exists()


def test_captive_data_failing_the_schema_stops_before_any_work(tmp_path, capsys, l7):
    good = tmp_path / "good.csv"
    mmg.write_captive(mmg.virtual_captive_test(l7), good)
    lines = good.read_text().splitlines()
    header = [line for line in lines if line.startswith("#")]
    body = pd.read_csv(good, comment="#")
    bad = tmp_path / "bad.csv"
    bad.write_text("\n".join(header) + "\n" + body.drop(columns=["N_prime"]).to_csv(index=False))
    with pytest.raises(mmg.CaptiveDataError) as info:
        mmg.read_captive(bad)
    out = tmp_path / "never"
    start = time.perf_counter()
    code = main(["report", "--captive", str(bad), "--out", str(out), "--no-progress"])
    err = capsys.readouterr().err
    assert code == 2
    assert err.strip() == f"mmguq: error: {info.value}"
    assert "missing column 'N_prime'" in err
    assert not out.exists(), "nothing is written when the input is refused"
    assert time.perf_counter() - start < 10


def test_a_missing_free_running_folder_is_refused_before_any_work(tmp_path, capsys):
    out = tmp_path / "never"
    code = main(["report", "--quick", "--free-running", str(tmp_path / "nowhere"), "--out", str(out)])
    assert code == 2 and "free-running folder" in capsys.readouterr().err and not out.exists()


def _sobol_result(st: dict[str, float]) -> xr.Dataset:
    names = list(st)
    values = np.array([st[n] for n in names])
    outputs = ["overshoot_1_deg", "overshoot_2_deg"]
    data = np.tile(values, (2, 1))
    return xr.Dataset({"ST": (("output", "parameter"), data), "ST_conf": (("output", "parameter"), 0.1 * data),
                       "S1": (("output", "parameter"), 0.9 * data), "S1_conf": (("output", "parameter"), 0.1 * data)},
                      coords={"output": outputs, "parameter": names, "parameter_group": ("parameter", ["g"] * len(names))})


@pytest.mark.parametrize("st, verdict", [
    ({"Y_v": 0.5, "a_H": 0.3, "gamma_R_plus": 0.2, "gamma_R_minus": 0.01, "N_r": 0.1, "N_v": 0.05, "x_R": 0.0}, "confirmed"),
    ({"N_v": 0.5, "N_r": 0.3, "Y_v": 0.2, "f_alpha": 0.1, "epsilon": 0.1, "x_R": 0.05, "a_H": 0.01, "gamma_R_plus": 0.0}, "partly confirmed"),
    ({"N_v": 0.5, "N_r": 0.3, "f_alpha": 0.2, "epsilon": 0.1, "x_R": 0.1, "Y_v": 0.05, "a_H": 0.01, "gamma_R_plus": 0.0}, "not confirmed"),
])
def test_sakamoto_verdict_rules(st, verdict):
    sobol = {"zigzag_10": _sobol_result(st), "zigzag_20": _sobol_result(st)}
    table, found, sentence = sakamoto_check(sobol, 5)
    assert found == verdict and sentence.startswith(f"**{verdict.capitalize()}.**")
    assert len(table) == 4 * 3


def test_budgets():
    quick, full = ReportConfig.quick(), ReportConfig.full()
    assert quick.sobol_n < full.sobol_n and quick.mc_n < full.mc_n and full.sobol_parameters is None
    assert {"Y_v", "a_H", "gamma_R_minus", "gamma_R_plus"} <= set(quick.sobol_parameters)
    assert full.sobol_n & (full.sobol_n - 1) == 0 and quick.sobol_n & (quick.sobol_n - 1) == 0
    assert ReportConfig.quick(seed=7).seed == 7


def test_design_report_plan_file_runs_and_its_bands_are_the_plans_own(quick):
    """The plan the design report recommends, read back from its file, evaluated again: the bands in the report."""
    from mmg.tank.virtual_tank import MeasurementModel, virtual_captive_test
    from mmg.tank.plans import read_plan
    from surrogate.design.evaluation import evaluate_plan
    from surrogate.design.gradients import plan_gradients

    out, _, _ = quick
    text = (out / "design.md").read_text()
    l7 = mmg.load_ship("kvlcc2-l7")
    lsq = pd.read_csv(out / "identification_coefficients.csv").query("method == 'lsq'")
    ship = l7.with_coefficients(l7.coefficients.replace(**dict(zip(lsq.coefficient, lsq.estimate))), "lsq")
    plan = read_plan(out / "design_plan.csv", ship)
    assert f"{len(plan)} conditions" in text
    assert len(virtual_captive_test(ship, plan, seed=1)) == len(plan)
    noise = MeasurementModel(relative=0.02, absolute=1e-4)
    targets = {"tactical_diameter_lpp": 1.0, "overshoot_20_1_deg": 1.0}
    again = evaluate_plan(ship, plan, targets, noise, gradients=plan_gradients(ship, list(targets), noise))
    for name in targets:
        assert f"| ±{number(again.bands.loc[name, 'half_width'])} |" in text, name
