"""validation.md's facility transfer and its comment on each index calibration makes worse than the captive prior."""

import pandas as pd
import pytest

import mmg
from reports import transfer
from reports.holdout import Holdout
from reports.transfer import CaptiveComparison

HAVE_RUNS = all(mmg.marin_run_path(r).is_file() for r in ("tc_-35", "tc_35", "zz_-20", "zz_20"))
MARIN_TURNS = {("tc_35", "advance"): 3.02, ("tc_35", "tactical_diameter"): 3.07,  # REFERENCE §3a, to 0.01 Lpp
               ("tc_-35", "advance"): 3.10, ("tc_-35", "tactical_diameter"): 3.33}


def _comparison() -> tuple[CaptiveComparison, Holdout]:
    """One turn per side, as the measured runs (tc_35 to port, tc_-35 to starboard), and one zig-zag: the calibrated
    ship turns wider to port (fitted 3.28 against 3.22 Lpp), the measured one tighter (3.07 against 3.33)."""
    captive = pd.DataFrame({"run": ["zz_20", "tc_35", "tc_-35"], "kind": ["os1", "tactical_diameter", "tactical_diameter"],
                            "side": ["port", "port", "starboard"], "predicted": [17.0, 3.04, 3.08]})
    rows = pd.DataFrame({"run": ["zz_20", "tc_35", "tc_-35"], "kind": ["os1", "tactical_diameter", "tactical_diameter"],
                         "units": ["deg", "Lpp", "Lpp"], "measured": [15.66, 3.07, 3.33],
                         "fitted": [15.8, 3.28, 3.22], "predicted": [15.9, 3.31, 3.05]})
    holdout = Holdout(rows, {}, {}, "test prior", 3, 2)
    shifts = {"gamma_R_minus": (0.395, 0.55, 0.0775)}
    return CaptiveComparison(captive, "test prior", shifts=shifts), holdout


def test_an_index_calibration_makes_worse_is_named_with_its_reason():
    """Captive TD errors 0.03 and 0.25 (mean 0.14 Lpp) against held-out 0.24 and 0.28 (mean 0.26): worse; the first
    overshoot 1.34 deg against 0.24: not worse. The reason: one turn per side, turning asymmetries of opposite sign."""
    comparison, holdout = _comparison()
    text = "\n".join(transfer.worse_section(comparison, holdout))
    assert "| tactical diameter | Lpp | 0.140 | 0.260 | yes |" in text
    assert "| os1 | deg | 1.340 | 0.240 | no |" in text
    assert "**tactical diameter**: 0.260 Lpp calibrated against the captive prior's 0.140" in text
    assert "one turn per side (tc_35 to port, tc_-35 to starboard)" in text
    assert "turns wider to port than to starboard (tactical diameter 3.28 against 3.22 Lpp)" in text
    assert "the measured ship turned tighter to port (3.07 against 3.33 Lpp)" in text
    assert "The fit, 1 of whose 3 runs are zig-zags, gives the turns the opposite asymmetry" in text
    assert "moves from 0.395 to 0.550 (+2.0 prior std), which widens the port turn" in text
    assert "**os1**" not in text and text.count("Why the turns: ") == 1
    small = CaptiveComparison(comparison.captive, "p", shifts={"gamma_R_minus": (0.395, 0.40, 0.0775)})
    text = "\n".join(transfer.worse_section(small, holdout))
    assert "moves from 0.395 to 0.400 (+0.1 prior std). No candidate" in text  # too small a move to name its effect


def test_no_index_worse_and_no_turn_pair_say_so():
    comparison, holdout = _comparison()
    better = holdout.rows.assign(predicted=holdout.rows["measured"] + 0.01)
    text = "\n".join(transfer.worse_section(comparison, Holdout(better, {}, {}, "p", 3, 2)))
    assert "No index is predicted worse calibrated than by the captive prior." in text
    one_side = comparison.captive.assign(side="port")
    text = "\n".join(transfer.worse_section(CaptiveComparison(one_side, "p"), holdout))
    assert "do not hold exactly one turn per side; no physical reason is established" in text


def test_a_transfer_not_run_says_why(tmp_path):
    comparison, _ = _comparison()
    comparison.note = "the facility transfer is run by the full budget only (one more fit of 9 runs)"
    files = []
    lines = transfer.transfer_section(comparison, tmp_path, files)
    assert lines[2] == "*Not computed*: the facility transfer is run by the full budget only (one more fit of 9 runs)."
    assert files == [] and not (tmp_path / "validation_transfer.csv").exists()


@pytest.mark.slow
@pytest.mark.skipif(not HAVE_RUNS, reason="MARIN and HSVA free-running data not found (set MMGUQ_DATA)")
def test_transfer_rows_are_marins_measured_runs_predicted_from_hsvas(tmp_path, l7):
    """Fitted to HSVA's nine zig-zags with the HMRI least-squares prior: MARIN's four runs, their turns measured as
    REFERENCE §3a gives them, each error 100 (predicted - measured) / measured; the turns' model form the published
    ±0.1 Lpp read as 95 %, 0.05 Lpp (no HSVA run is a turn); validation.md's table and CSV are those rows."""
    from mmg.io.hmri import read_hmri
    from surrogate.identification.least_squares import LeastSquares

    estimator = LeastSquares(rudder_force="rudder_axes").fit(read_hmri())
    comparison = transfer.compute(l7, estimator, n_samples=40, seed=1)
    rows = comparison.transfer
    assert comparison.fitted == tuple(f"hsva_{a:02d}_{b:02d}" for a, b in ((5, 1), (10, 1), (10, 5), (15, 1), (15, 5),
                                                                          (20, 5), (25, 5), (30, 5), (35, 5)))
    assert list(dict.fromkeys(rows["run"])) == ["tc_35", "tc_-35", "zz_20", "zz_-20"]
    for r in rows.itertuples():
        assert r.error_pct == pytest.approx(100.0 * (r.predicted - r.measured) / r.measured, rel=1e-12)
        if (r.run, r.kind) in MARIN_TURNS:
            assert r.measured == pytest.approx(MARIN_TURNS[(r.run, r.kind)], abs=0.005)
            assert r.discrepancy_std == pytest.approx(0.05, rel=1e-15)
            assert "no fitted run measured" in r.discrepancy_source
    assert set(zip(rows["run"], rows["kind"])) >= set(MARIN_TURNS)
    assert comparison.wall_s > 0 and comparison.delays["HSVA"] > 0
    from mmg.io.runs import read_run_for
    from mmg.manoeuvres.procedure import measure_procedure

    for run, other in (("zz_20", "zz_-20"), ("zz_-20", "zz_20")):  # each steered as MARIN steers, from the other
        delay, source = comparison.delays["MARIN"][run]
        assert delay == pytest.approx(measure_procedure(read_run_for(other, l7.particulars.Lpp), other)
                                      .reversal_delay_s, rel=1e-12)
        assert f"measured on {other}" in source
    files = []
    text = "\n".join(transfer.transfer_section(comparison, tmp_path, files))
    saved = pd.read_csv(tmp_path / "validation_transfer.csv")
    pd.testing.assert_series_equal(saved["error_pct"], rows["error_pct"], rtol=1e-9)
    for r in rows.itertuples():
        assert f"{r.error_pct:+.1f} %" in text
