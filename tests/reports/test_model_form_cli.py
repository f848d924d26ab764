"""``mmguq montecarlo`` and ``mmguq sobol --from cal.toml``: the calibrated file's model form in every band, shown
beside the parameter part, left out only when asked, and calibrate's own band reproduced on the measured runs."""

from __future__ import annotations

import numpy as np
import pytest
import xarray as xr

from mmg.coefficients import Coefficients
from mmg.io import coeffile
from mmg.io.data_paths import data_dir
from reports.cli.main import main

CAMPAIGN = ["--chunk-size", "64", "--workers", "1", "--no-progress"]


@pytest.fixture()
def cal_file(tmp_path):
    """A calibrated file with a discrepancy for the overshoots (os1, os2) and none for the turn's indices."""
    base = Coefficients.from_mapping({"Y_v": -0.315, "N_r": -0.049})
    cov = np.diag([1e-4, 4e-6])
    calibration = {"discrepancy_dof": {"os1": 6.0, "os2": 6.0},
                   "band_covariance": {"names": ["Y_v", "N_r"], "matrix": (0.25 * cov).tolist()}}
    cf = coeffile.CoefficientFile(base, name="cal", ship="kvlcc2-l7", covariance=(("Y_v", "N_r"), cov),
                                  discrepancy={"os1": 1.0, "os2": 1.5}, tables={"calibration": calibration})
    return coeffile.write(tmp_path / "cal.toml", cf)


def test_each_band_line_says_what_it_holds(cal_file, l7):
    """The lines montecarlo prints, from a serial run of the calibrated file's space: the overshoots with their
    parameter part and model form side by side, the other outputs parameter only, and why."""
    from mmg.manoeuvres.zigzag import ZigZag
    from reports.cli.campaign_commands import _band_lines
    from uq import CampaignOptions, run_montecarlo
    from uq.space.options import space_and_model_form

    manoeuvre = ZigZag(20, 20)
    space, form = space_and_model_form(l7.coefficients, manoeuvre.default_outputs(), path=cal_file)
    ds = run_montecarlo(l7, manoeuvre, space, 16, 2, options=CampaignOptions(64, "serial", progress=None),
                        model_form=form)
    lines = {line.split(" [")[0].strip(): line for line in _band_lines(ds)}
    assert "overshoot_1_deg_parameter" not in lines  # shown beside its prediction
    assert lines["overshoot_1_deg"].startswith("  overshoot_1_deg [deg]: mean ") and " = parameter part [" in lines["overshoot_1_deg"]
    assert "+ model form (std 1 deg, Student-t 6 dof, from cal.toml [discrepancy] os1)" in lines["overshoot_1_deg"]
    assert lines["reversal_1_time_s"].startswith("  reversal_1_time_s [s]: mean ")
    assert lines["reversal_1_time_s"].endswith("; parameter only: no model-form estimate for this index "
                                               "(cal.toml [discrepancy] has none for it)")


@pytest.mark.slow
def test_montecarlo_from_a_calibrated_file_shows_both_parts(tmp_path, cal_file, capsys):
    out = tmp_path / "mc.nc"
    argv = ["montecarlo", "--from", str(cal_file), "--manoeuvre", "zigzag", "--angle", "20", "--n", "16",
            "--seed", "2", "--out", str(out)] + CAMPAIGN
    assert main(argv) == 0, capsys.readouterr().err
    text = capsys.readouterr().out
    first = next(line for line in text.splitlines() if line.strip().startswith("overshoot_1_deg [deg]:"))
    assert " = parameter part [" in first and "+ model form (std 1 deg, Student-t 6 dof" in first
    assert "overshoot_3_deg" not in text or "parameter only: no model-form estimate for this index" in text
    ds = xr.open_dataset(out)
    # the prediction is the simulated value plus the term's draw, sample by sample
    draws = ds["coefficients"].sel(parameter="model_form:overshoot_1_deg").values
    np.testing.assert_allclose(ds["overshoot_1_deg"].values - ds["overshoot_1_deg_parameter"].values, draws,
                               atol=1e-9)
    assert str(ds["band_contents"].sel(output="reversal_1_time_s").values).startswith("parameter only")
    ds.close()
    # asked to leave it out: the posterior [covariance] alone, and each band says so
    assert main(argv[:-len(CAMPAIGN)] + CAMPAIGN + ["--no-model-form", "--workdir", str(tmp_path / "w")]) == 0
    text = capsys.readouterr().out
    assert "parameter part" not in text and "the model form was left out (--no-model-form" in text


def test_no_model_form_where_there_is_none_is_refused(tmp_path, capsys):
    argv = ["montecarlo", "--spread", "10%", "--n", "8", "--out", str(tmp_path / "mc.nc"), "--no-model-form"]
    assert main(argv + CAMPAIGN) == 2
    assert "applies to a coefficient file with a [discrepancy]" in capsys.readouterr().err


@pytest.mark.slow
def test_montecarlo_from_calibrate_reproduces_calibrates_band(tmp_path, capsys):
    """On the measured runs: ``mmguq calibrate --fit tc_35,tc_-35,zz_20,zz_-20,hsva_10_05,hsva_20_05 --predict tc_-35
    --out cal.toml``, then ``mmguq montecarlo --from cal.toml --rudder 35``: the tactical diameter's 95 % band
    within +-15 % of calibrate's half-width for tc_-35 (issue 21; before, montecarlo ignored [discrepancy]). The two
    simulate the turn at slightly different speeds (calibrate at the run's approach speed). Both take the file's
    turning set (calibrate's per-kind turns): calibrate's tc_-35 rows say so, and montecarlo's bands name it."""
    import json

    if not (data_dir() / "kvlcc2" / "free_running").exists():
        pytest.skip(f"measured data not found under {data_dir()} (set MMGUQ_DATA)")
    cal = tmp_path / "cal.toml"
    # zz_-20 predicted too: with turns alone, --json meets the summary's NaN overshoot medians and fails
    assert main(["calibrate", "--fit", "tc_35,tc_-35,zz_20,zz_-20,hsva_10_05,hsva_20_05", "--predict", "tc_-35,zz_-20",
                 "--out", str(cal), "--json"]) == 0
    printed = capsys.readouterr()
    report = json.loads(printed.out)
    # the calibrated set's x'_H lies aft of the stern: warned, reported and recorded in the file (issue 21, item 5)
    x_h = next(e["estimate"] for e in report["estimate"] if e["name"] == "x_H")
    assert x_h < -0.5 and f"calibrated set: coefficient x_H = {x_h:.4g} is outside the range" in printed.err
    assert any(line.startswith("coefficient x_H") for line in report["plausibility"])
    assert coeffile.read(cal).tables["plausibility"]["outside"] == ["x_H"]
    row = next(r for r in report["predicted"] if r["run"] == "tc_-35" and r["kind"] == "tactical_diameter")
    assert row["set"] == "turning" and coeffile.read(cal).manoeuvre_set("turning") == "turning"
    out = tmp_path / "mc.nc"
    assert main(["montecarlo", "--from", str(cal), "--rudder", "35", "--n", "2000", "--out", str(out),
                 "--chunk-size", "1000", "--no-progress"]) == 0
    s = xr.open_dataset(out).sel(output="tactical_diameter_lpp")
    assert "cal.toml [manoeuvre_sets.turning] [discrepancy] tactical_diameter" in str(s["band_contents"].values)
    halfwidth = (float(s["interval_95_high"]) - float(s["interval_95_low"])) / 2
    assert halfwidth == pytest.approx(row["halfwidth"], rel=0.15), (halfwidth, row["halfwidth"])


def test_the_job_leaves_the_model_form_out_only_when_asked():
    """``mmguq report --no-model-form``: the job's sets get no model-form term, and its reports say it was left out."""
    from types import SimpleNamespace

    from reports.band_parts import band_parts_text
    from reports.cli.parser import build_parser
    from reports.job.config import ReportConfig
    from reports.job.run import _model_forms
    from reports.job.stages import Stages
    from reports.provenance import Provenance

    assert build_parser().parse_args(["report", "--no-model-form"]).no_model_form
    assert ReportConfig.quick().model_form and not ReportConfig.quick(model_form=False).model_form
    stage = Stages(1, Provenance(seed=1, budget="quick", captive_source="test"), enabled=False)
    forms = _model_forms({"lsq": None, "svm": None}, None, stage, include=False)
    assert all(f.left_out and f.term("tactical_diameter_lpp") is None for f in forms.values())
    text = band_parts_text(SimpleNamespace(model_forms=forms), ("lsq",), "turning")
    assert text.startswith("**What the bands hold.** Parameter only: the model form was left out (mmguq report "
                           "--no-model-form)")
