"""calibrate's per-kind turns (surrogate.calibration.index_calibration.DEFAULT_TURNS) on the measured runs: the turns
predicted by the turn-neutral fit of the same runs, the zig-zags by the calibrated one, and the file's turning set
that fit's, which a turning circle simulated from the file takes."""

import numpy as np
import pytest

from mmg.io import coeffile
from mmg.io.data_paths import data_dir
from surrogate.calibration.captive_prior import CaptivePrior
from surrogate.calibration.index_calibration import calibration_prior, run_index_calibration, turn_calibration_prior
from surrogate.calibration.index_fit import fit_indices
from surrogate.calibration.index_prediction import predict_targets
from surrogate.calibration.index_targets import target_of

FIT, PREDICT = ["tc_35", "zz_20", "hsva_10_05"], ["tc_-35", "zz_-20"]
QUICK = {"passes": 1, "max_iterations": 2}


@pytest.fixture(scope="module")
def measured(l7):
    if not (data_dir() / "kvlcc2" / "free_running").exists():
        pytest.skip(f"measured free-running runs not found under {data_dir()} (set MMGUQ_DATA)")
    from mmg.io.runs import read_run_for

    names = ("Y_v", "Y_r", "N_v", "N_r", "gamma_R_minus", "gamma_R_plus")
    std = np.array([0.02, 0.01, 0.01, 0.005, 0.05, 0.05])
    prior = CaptivePrior(l7.coefficients, names, np.diag(std ** 2), "test prior")
    targets = {n: target_of(read_run_for(n, l7.particulars.Lpp), n) for n in FIT + PREDICT}
    return prior, targets


def test_turns_come_from_the_turn_neutral_fit_and_the_file_holds_it(l7, measured, tmp_path):
    prior, targets = measured
    out = tmp_path / "cal.toml"
    report = run_index_calibration(FIT, PREDICT, ship=l7, prior=prior, out=out, n_samples=20, seed=2,
                                   fit_options=QUICK)
    base = calibration_prior(prior, l7)
    fitted = [targets[n] for n in FIT]
    plain = fit_indices(l7, fitted, base, **QUICK)
    # the turning set's prior adds the HMRI N'_P0 (TURN_ASYMMETRY), balanced at each run's approach helm
    neutral = fit_indices(l7, fitted, turn_calibration_prior(prior, l7), turn_neutral=True, **QUICK)
    assert "N_P0" in neutral.names and "N_P0" not in plain.names
    for fit, runs, which in ((plain, ["zz_-20"], "main"), (neutral, ["tc_-35"], "turning")):
        expected = predict_targets(l7, fit, [targets[n] for n in runs], n_samples=20, seed=2).rows
        got = [r for r in report["predicted"] if r["run"] in runs]
        assert [r["set"] for r in got] == [which] * len(expected)
        for r, e in zip(got, expected):
            assert (r["kind"], r["predicted"], r["lower"], r["upper"]) == (e["kind"], e["predicted"], e["lower"],
                                                                             e["upper"])
    assert [r["run"] for r in report["predicted"]] == ["tc_-35", "tc_-35", "zz_-20", "zz_-20"]  # the runs' order
    cf = coeffile.read(out)
    np.testing.assert_array_equal([cf.values[n] for n in plain.names], plain.mean)
    turn = cf.for_manoeuvre("turning", str(out))
    np.testing.assert_array_equal([turn.values[n] for n in neutral.names], neutral.mean)
    # a simulation from the file derives each sample's delta_0 (neutral_angle_trim); delta_0 is its mean's value
    from mmg.model.forces import balancing_neutral_angle

    assert turn.values["neutral_angle_trim"] == 1.0 and "neutral_angle_trim" not in cf.values
    assert turn.values["delta_0"] == balancing_neutral_angle(l7.particulars, neutral.coefficients().columns(), 0.0)[0]
    # the reader gives the symmetric part of a [covariance] (the fit's is symmetric to rounding only)
    np.testing.assert_allclose(turn.covariance[1], 0.5 * (neutral.covariance + neutral.covariance.T), rtol=1e-15, atol=0)
    assert dict(turn.discrepancy) == pytest.approx(neutral.discrepancy, rel=1e-15)
    assert cf.for_manoeuvre("zigzag") is cf and report["turns"]["treatment"] == "turn-neutral"


def test_calibrated_turns_are_one_fit_and_no_turning_set(l7, measured, tmp_path):
    prior, _ = measured
    out = tmp_path / "cal.toml"
    report = run_index_calibration(FIT, PREDICT, ship=l7, prior=prior, out=out, n_samples=20, seed=2,
                                   fit_options=QUICK, turns="calibrated")
    assert {r["set"] for r in report["predicted"]} == {"main"}
    assert coeffile.read(out).manoeuvre_set("turning") is None
    with pytest.raises(ValueError, match="turns must be one of calibrated, turn-neutral"):
        run_index_calibration(FIT, PREDICT, ship=l7, prior=prior, turns="neutral")
    with pytest.raises(ValueError, match="give turns='calibrated' with it"):
        run_index_calibration(FIT, PREDICT, ship=l7, prior=prior, fit_options={"turn_neutral": True})


def test_a_new_facility_s_zigzags_are_steered_with_its_other_predicted_zigzag(l7, measured):
    """Fitted to HSVA's runs alone, MARIN's two zig-zags are each steered with MARIN's reversal delay measured on the
    other one (never on itself), which is not HSVA's (MARIN's runs 0.13-0.15 s, HSVA's 0.26-0.29 s); the rows say so;
    with transfer_steering="fitted" both take the fitted facility's; an unknown rule is refused."""
    from mmg.io.runs import read_run_for
    from mmg.manoeuvres.procedure import measure_procedure

    prior, _ = measured
    fit_runs, predict = ["hsva_10_05", "hsva_20_05"], ["zz_20", "zz_-20"]
    own = run_index_calibration(fit_runs, predict, ship=l7, prior=prior, n_samples=20, seed=2, fit_options=QUICK,
                                turns="calibrated")
    pooled = run_index_calibration(fit_runs, predict, ship=l7, prior=prior, n_samples=20, seed=2, fit_options=QUICK,
                                   turns="calibrated", transfer_steering="fitted")
    fitted = [measure_procedure(read_run_for(n, l7.particulars.Lpp), n) for n in fit_runs]
    hsva = np.average([p.reversal_delay_s for p in fitted], weights=[p.n_reversals for p in fitted])  # per reversal
    for run, other in zip(predict, predict[::-1]):
        delay = measure_procedure(read_run_for(other, l7.particulars.Lpp), other).reversal_delay_s
        rows = [r for r in own["predicted"] if r["run"] == run]
        assert [r["reversal_delay_s"] for r in rows] == pytest.approx([delay] * 2, rel=1e-12)
        assert all(f"measured on {other}" in r["steering"] for r in rows)
        assert abs(delay - hsva) > 0.08
        assert [r["reversal_delay_s"] for r in pooled["predicted"] if r["run"] == run] == pytest.approx([hsva] * 2,
                                                                                                        rel=1e-12)
    # a shorter delay lets the heading run on less before each reversal: smaller overshoots than HSVA's steering
    for a, b in zip(own["predicted"], pooled["predicted"]):
        assert a["predicted"] < b["predicted"]
    assert own["transfer_steering"] == "own-facility" and pooled["transfer_steering"] == "fitted"
    with pytest.raises(ValueError, match="steering must be one of own-facility, fitted"):
        run_index_calibration(fit_runs, predict, ship=l7, prior=prior, transfer_steering="own")
