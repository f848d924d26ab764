"""Steering procedures and the index fit (mmg.procedure, surrogate.calibration.index_fit) on synthetic trials whose
truth is known: a coefficient set the prior does not hold, and a known reversal delay and heading offset."""

import json
import math

import numpy as np
import pytest

import mmg
from mmg.manoeuvres.turning import Turning
from mmg.manoeuvres.zigzag import ZigZag
from mmg.manoeuvres.procedure import Procedure, TrialZigZag, measure_procedure
from surrogate.calibration.captive_prior import CaptivePrior
from surrogate.calibration.held_out import leave_one_out, summarise
from surrogate.calibration.index_fit import fit_indices
from surrogate.calibration.index_prediction import predict_targets
from surrogate.calibration.index_targets import STANDARD_UNCERTAINTY, facility_procedures, target_of

FINE = 0.01  # s: step and save interval of the synthetic trials, so the rudder's reversal start is resolved


def trial(ship, coefficients, manoeuvre, facility="synthetic"):
    run = mmg.simulate(ship, coefficients, manoeuvre, solver=mmg.RK4(FINE), save_interval=FINE)
    run.attrs.update({"U0": ship.particulars.U0, "facility": facility, "execute_time": 0.0,
                      "source": f"synthetic {manoeuvre.key}"})
    return run


def test_standard_procedure_is_the_standard_zigzag(l7):
    a = mmg.simulate(l7, None, ZigZag(20, 5, first="port"))
    b = mmg.simulate(l7, None, Procedure().zigzag(20, 5, first="port"))
    np.testing.assert_array_equal(a["psi"].values, b["psi"].values)


@pytest.mark.parametrize("offset, delay", [(0.4, 0.25), (-0.8, 0.14)])
def test_a_known_procedure_is_measured_back(l7, offset, delay):
    """The reversals of TrialZigZag happen where its event says; measure_procedure solves the same
    relation from the rudder and heading samples. The reversal start is detected at the last sample
    within 0.5 deg of the plateau, i.e. up to 0.5/15.8 = 0.03 s late: at 2-4 deg/s that is <= 0.13 deg
    of heading, hence the tolerances."""
    run = trial(l7, None, TrialZigZag(20, 5, first="starboard", overshoots=4, heading_offset_deg=offset,
                                      reversal_delay_s=delay))
    measured = measure_procedure(run)
    assert measured.n_reversals >= 4
    assert measured.heading_offset_deg == pytest.approx(offset, abs=0.1)
    assert measured.reversal_delay_s == pytest.approx(delay, abs=0.04)


def test_delay_adds_the_heading_run_during_it_to_the_first_overshoot(l7):
    """A delay tau lets the heading run |r| tau past b before the rudder moves: the first overshoot grows
    by at least that (the yaw rate at the check is the least it keeps while the rudder comes over)."""
    plain = mmg.simulate(l7, None, ZigZag(20, 5), solver=mmg.RK4(FINE), save_interval=FINE)
    late = mmg.simulate(l7, None, TrialZigZag(20, 5, reversal_delay_s=0.3), solver=mmg.RK4(FINE), save_interval=FINE)
    ix = mmg.zigzag_indices(plain)
    t_check = float(ix["reversal_time_s"].values[0, 0])
    r_check = abs(float(plain["r"].interp(time=t_check).values[0]))
    gain = float(mmg.zigzag_indices(late)["overshoot_deg"].values[0, 0] - ix["overshoot_deg"].values[0, 0])
    assert gain >= math.degrees(r_check) * 0.3 * 0.95


def test_facility_procedures_are_means_per_facility():
    from surrogate.calibration.index_targets import Target

    def t(f, off, delay):
        return Target("r", f, "zigzag", 20, 5, "starboard", 1.0, (1.0, 2.0), Procedure(off, delay, 4))

    procs = facility_procedures([t("A", 0.2, 0.2), t("A", 0.4, 0.3), t("B", -1.0, 0.1)])
    assert procs["A"].heading_offset_deg == pytest.approx(0.3) and procs["A"].reversal_delay_s == pytest.approx(0.25)
    assert procs["*"].reversal_delay_s == pytest.approx((0.25 + 0.1) / 2)  # mean of the facility means
    assert procs["*"].heading_offset_deg == 0.0  # another facility's heading reference does not carry over


@pytest.fixture(scope="module")
def synthetic(l7):
    """Trials of a 'true' ship whose N_r and Y_r lie 2 and 1.5 prior std from the prior, steered with a delay."""
    base = l7.coefficients
    names = ("Y_v", "Y_r", "N_v", "N_r")
    std = np.array([0.02, 0.01, 0.01, 0.005])
    truth = base.replace(Y_r=base.column("Y_r")[0] - 1.5 * 0.01, N_r=base.column("N_r")[0] - 2.0 * 0.005)
    proc = Procedure(0.0, 0.2, 6)
    plans = [(10, 10, "starboard"), (20, 20, "port"), (20, 5, "starboard"), (15, 5, "starboard"),
             (35, 5, "starboard"), (10, 5, "port")]
    runs = [trial(l7, truth, proc.zigzag(a, b, first=side, overshoots=4)) for a, b, side in plans]
    runs.append(trial(l7, truth, Turning(35, until_heading_deg=200)))
    targets = [target_of(r, f"zz{i}") for i, r in enumerate(runs[:-1])] + [target_of(runs[-1], "tc")]
    prior = CaptivePrior(base, names, np.diag(std ** 2), "test prior")
    return truth, prior, targets


def test_fit_recovers_the_indices_of_the_true_ship(l7, synthetic):
    truth, prior, targets = synthetic
    fit = fit_indices(l7, targets, prior, passes=2)
    assert fit.procedures["synthetic"].reversal_delay_s == pytest.approx(0.2, abs=0.03)
    before = predict_targets(l7, None, targets, prior=prior, n_samples=20, seed=1).rows
    after = predict_targets(l7, fit, targets, n_samples=20, seed=1).rows
    err_before = np.array([abs(r["predicted"] - r["measured"]) for r in before if r["units"] == "deg"])
    err_after = np.array([abs(r["predicted"] - r["measured"]) for r in after if r["units"] == "deg"])
    assert err_after.mean() < 0.25 * err_before.mean()
    # no model-form error in these trials: the discrepancy shrinks from its prior toward the residuals
    assert fit.discrepancy["os1"] < 0.6 * STANDARD_UNCERTAINTY["os1"]
    # the truth lies inside the posterior's 99 % ellipsoid in the fitted directions
    j = [fit.names.index(n) for n in ("Y_r", "N_r")]
    d = np.array([truth.column(n)[0] for n in ("Y_r", "N_r")]) - fit.mean[j]
    assert d @ np.linalg.solve(fit.covariance[np.ix_(j, j)], d) < 9.21


def test_leave_one_out_predicts_held_out_runs_within_their_bands(l7, synthetic):
    _, prior, targets = synthetic
    rows = leave_one_out(l7, targets[:5], prior, n_samples=40, seed=2, passes=1)
    summary = summarise(rows)
    assert summary["n_indices"] == 10 and summary["coverage_95"] >= 0.8
    assert summary["mae_deg"]["os1"] < 0.5
    # same seed, same numbers; another seed, other draws
    one = predict_targets(l7, None, targets[:1], prior=prior, n_samples=40, seed=2).rows
    assert one == predict_targets(l7, None, targets[:1], prior=prior, n_samples=40, seed=2).rows
    assert one[0]["upper"] != predict_targets(l7, None, targets[:1], prior=prior, n_samples=40, seed=3).rows[0]["upper"]


def test_index_calibration_command_writes_a_set_montecarlo_reads(tmp_path, l7, synthetic, capsys):
    from mmg.io import coeffile
    from mmg.io.csv_run import write_csv_run
    from reports.cli.main import main

    _, prior, targets = synthetic
    folder = tmp_path / "runs"
    folder.mkdir()
    # a CSV run per synthetic trial (the command reads runs from files like any user's)
    truth, _, _ = synthetic
    names = []
    for i, (a, b, side) in enumerate([(20, 5, "starboard"), (10, 10, "port"), (20, 20, "starboard")]):
        run = trial(l7, truth, Procedure(0.0, 0.2, 6).zigzag(a, b, first=side, overshoots=3))
        write_csv_run(run, folder / f"run{i}.csv")
        names.append(f"run{i}")
    prior_file = coeffile.write(tmp_path / "prior.toml", coeffile.CoefficientFile(
        prior.base, name="prior", ship="kvlcc2-l7", covariance=(prior.names, prior.covariance)))
    out = tmp_path / "cal.toml"
    code = main(["calibrate", "--free-running", str(folder), "--fit", "run0,run1", "--predict", "run2",
                 "--prior", str(prior_file), "--prior-scale", "1", "--samples", "20", "--residual-dof", "8",
                 "--out", str(out)])
    text = capsys.readouterr()
    assert code == 0, text.err
    assert "Predicted runs" in text.out and "run2" in text.out
    # each fitted index with its Student-t weight (nu = 8: at most 9/8), the predicted ones without
    fitted_table, predicted_table = text.out.split("## Fitted runs")[1].split("## Predicted runs")
    weights = [float(line.rsplit("|", 2)[1]) for line in fitted_table.splitlines() if line.startswith(("| run0 ", "| run1 "))]
    assert len(weights) == 4 and all(0.0 < w <= 9 / 8 + 5e-3 for w in weights)
    assert "(nu + 1) / (nu + t^2) with nu = 8" in fitted_table and "residual weight" not in predicted_table
    cf = coeffile.read(out)
    assert cf.ship == "kvlcc2-l7" and cf.covariance is not None and set(cf.discrepancy) == {"os1", "os2"}
    assert cf.tables["calibration"]["residuals"] == "student-t, 8 degrees of freedom"
    # what the discrepancy was pooled with: the published +-1 deg read as 95 %, two pseudo-observations
    pooled = cf.tables["calibration"]["discrepancy_prior"]
    assert pooled["std"] == {"os1": 0.5, "os2": 0.5} and pooled["pseudo_observations"] == 2.0
    assert "+-1 deg, +-0.1 Lpp read as expanded uncertainties at 95 %, coverage factor 2" in pooled["rule"]
    assert main(["montecarlo", "--from", str(out), "--manoeuvre", "zigzag", "--n", "8", "--chunk-size", "8",
                 "--workers", "1", "--no-progress", "--out", str(tmp_path / "mc.nc")]) == 0
    # without --samples a band takes calibrate's 1000 draws (BAND_SAMPLES), each row says how many it had
    capsys.readouterr()
    assert main(["calibrate", "--free-running", str(folder), "--fit", "run0,run1", "--predict", "run2", "--prior",
                 str(prior_file), "--prior-scale", "1", "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    rows = report["predicted"]
    assert [r["band_samples"] for r in rows] == [1000, 1000] and all(r["band_kind"] == "interval" for r in rows)
    assert "residual_dof" not in report["options"]  # Gaussian residuals by default (RESIDUAL_DOF None), and said
    assert report["residuals"] == "gaussian"
    assert main(["calibrate", "--fit", "nonexistent_run"]) == 2
    assert "not found" in capsys.readouterr().err


def test_a_kind_no_fitted_run_measured_gets_a_stated_discrepancy():
    """The estimator's own prior (the published +-0.1 Lpp read as 95 %: 0.05 Lpp, NU0 dof), the measured kinds' ratio
    (the same whichever reading: 2 and 1 deg are 4 and 2 standard uncertainties, rms sqrt(10), times 0.05 Lpp), or
    none if asked."""
    from surrogate.calibration.index_fit import NU0
    from surrogate.calibration.index_prediction import unmeasured_discrepancy

    disc, dof = {"os1": 2.0, "os2": 1.0}, {"os1": 12.0, "os2": 12.0}
    assert unmeasured_discrepancy("tactical_diameter", disc, dof) == (pytest.approx(0.05, rel=1e-15), NU0)
    s, nu = unmeasured_discrepancy("advance", disc, dof, "ratio")
    assert s == pytest.approx(math.sqrt(10.0) * 0.05, rel=1e-12) and nu == 24.0
    assert unmeasured_discrepancy("advance", disc, dof, "zero") == (0.0, math.inf)
    with pytest.raises(ValueError, match="published, ratio, zero"):
        unmeasured_discrepancy("advance", disc, dof, "guess")


def test_a_turn_predicted_from_zigzags_alone_says_where_its_discrepancy_comes_from(l7, synthetic):
    _, prior, targets = synthetic
    fit = fit_indices(l7, targets[:3], prior, passes=1)
    rows = predict_targets(l7, fit, targets[-1:], n_samples=20, seed=1).rows
    assert {r["kind"] for r in rows} == {"advance", "tactical_diameter"}
    for r in rows:
        # the published +-0.1 Lpp read as an expanded uncertainty at 95 % (k = 2)
        assert r["discrepancy_std"] == pytest.approx(0.05, rel=1e-15) and "no fitted run measured" in r["discrepancy_source"]
        assert r["halfwidth"] > 2 * 0.05  # Student-t with 2 dof: 4.3 sigma


def test_neutral_options_leave_the_fit_as_it_is(l7, synthetic):
    """Kind weights of 1, no discrepancy scaling, the discrepancy prior unscaled: the same fit to the last bit."""
    _, prior, targets = synthetic
    a = fit_indices(l7, targets[:4], prior, passes=1)
    b = fit_indices(l7, targets[:4], prior, passes=1, kind_weights={"os1": 1.0, "os2": 1.0}, discrepancy_scaling=0.0,
                    discrepancy_prior_scale=1.0)
    np.testing.assert_array_equal(a.mean, b.mean)
    assert a.discrepancy == b.discrepancy


def test_a_zigzag_checked_about_its_approach_course_is_predicted_steered_about_it(l7):
    """A trial checks +-b about its course, 0.8 deg off the heading at execute; the record's zero heading is that
    course. Steered about the run's course (heading_reference='course'), the truth set gives its overshoots back;
    about the facility's offset (none here) it misses them by about the offset."""
    from surrogate.calibration.index_targets import simulate_indices

    offset, delay = 0.8, 0.2
    run = trial(l7, None, TrialZigZag(20, 5, first="starboard", overshoots=3, heading_offset_deg=offset,
                                      reversal_delay_s=delay))
    run["psi"] = run["psi"] - math.radians(offset)  # the record's frame: zero heading along the course
    target = target_of(run, "zz")
    assert target.course_offset_deg == pytest.approx(offset, abs=1e-9) and target.approach_rudder_deg is None
    procedures = {"synthetic": Procedure(0.0, delay, 4)}
    course, _ = simulate_indices(l7, l7.coefficients, [target], procedures, heading_reference="course")
    facility, _ = simulate_indices(l7, l7.coefficients, [target], procedures, heading_reference="facility")
    np.testing.assert_allclose(course[0], target.measured, atol=0.05)
    assert np.all(np.abs(facility[0] - np.array(target.measured)) > 0.4)


def test_neutral_helm_cannot_be_fitted_as_delta_0_too(l7, synthetic):
    _, prior, targets = synthetic
    with_delta_0 = prior.with_normals({"delta_0": (0.0, 0.01)}, "test")
    with pytest.raises(ValueError, match="neutral_helm"):
        fit_indices(l7, targets[:2], with_delta_0)


def test_a_balanced_neutral_helm_trims_each_sample_at_the_runs_approach_helm(l7, synthetic):
    """neutral_helm='balanced': without propeller terms the approach helm itself, bit for bit; with N'_P0, each run
    simulated with the neutral angle that trims that sample straight at the run's helm and approach speed."""
    from dataclasses import replace

    from mmg.model.forces import balancing_neutral_angle
    from surrogate.calibration.index_targets import simulate_indices

    _, prior, targets = synthetic
    turn = replace(targets[-1], approach_rudder_deg=1.0, approach_speed=0.9 * l7.particulars.U0)
    base = prior.base.repeat(2)
    assert np.array_equal(simulate_indices(l7, base, [turn], neutral_helm="balanced")[0],
                          simulate_indices(l7, base, [turn], neutral_helm=True)[0])
    moment = base.replace(N_P0=np.array([-0.0174, 0.008]))
    at_speed = l7.with_particulars(U0=turn.approach_speed).particulars
    d0 = balancing_neutral_angle(at_speed, moment.columns(), math.radians(1.0))
    balanced = simulate_indices(l7, moment, [turn], neutral_helm="balanced")[0]
    assert np.array_equal(balanced, simulate_indices(l7, moment.replace(delta_0=d0), [turn])[0])
    assert not np.allclose(balanced, simulate_indices(l7, moment, [turn], neutral_helm=True)[0], rtol=1e-3)
    with pytest.raises(ValueError, match="neutral_helm"):
        simulate_indices(l7, base, [turn], neutral_helm="sideways")


def test_turn_asymmetry_needs_a_turning_set_and_the_balanced_helm():
    from surrogate.calibration.index_calibration import TURN_ASYMMETRY, check_turn_asymmetry

    check_turn_asymmetry(TURN_ASYMMETRY, "turn-neutral", {})  # calibrate's defaults
    check_turn_asymmetry((), "calibrated", {"neutral_helm": False})
    with pytest.raises(ValueError, match="turning set"):
        check_turn_asymmetry(TURN_ASYMMETRY, "calibrated", {})
    with pytest.raises(ValueError, match="balanced"):
        check_turn_asymmetry(TURN_ASYMMETRY, "turn-neutral", {"neutral_helm": True})
    with pytest.raises(ValueError, match="Y_P0, N_P0"):
        check_turn_asymmetry(("delta_0",), "turn-neutral", {})


def test_facility_transfer_is_one_facility_fitted_predicting_the_other(l7, synthetic):
    """The transfer's rows are a direct fit of facility A's runs alone predicting facility B's runs, each row with its
    error in per cent of B's measured value; a facility with no run is refused, naming the facilities there are."""
    from dataclasses import replace

    from surrogate.calibration.held_out import facility_transfer

    _, prior, targets = synthetic
    a = [replace(t, facility="A") for t in targets[:3]]
    b = [replace(t, facility="B") for t in targets[3:]]
    fit, rows = facility_transfer(l7, b + a, prior, fit_facility="A", predict_facility="B", n_samples=20, seed=1,
                                  passes=1, steering="fitted")  # B's zig-zags steered as A's (own-facility: below)
    assert [t.name for t in fit.targets] == [t.name for t in a]
    direct = predict_targets(l7, fit_indices(l7, a, prior, passes=1), b, n_samples=20, seed=1).rows
    assert [{k: v for k, v in r.items() if k != "error_pct"} for r in rows] == direct
    measured = [m for t in b for m in t.measured]  # B's zig-zags' overshoots, then the turn's advance and TD
    assert [r["measured"] for r in rows] == measured
    for r, m in zip(rows, measured):
        assert r["error_pct"] == pytest.approx(100.0 * (r["predicted"] - m) / m, rel=1e-12)
    with pytest.raises(ValueError, match="runs of A and C; the runs are of A, B"):
        facility_transfer(l7, a + b, prior, fit_facility="A", predict_facility="C")


def test_turns_from_the_turn_neutral_fit_are_the_priors_turns(l7, synthetic):
    """turns='turn-neutral': the zig-zags come from the calibrated fit itself, the turn from a fit that moves only
    directions leaving the 35 deg turn unchanged. Every one of this prior's four coefficients moves the turn, so that
    fit keeps the prior whole and the turn is predicted exactly as the prior predicts it, while the calibrated fit
    moves it by more than 0.1 Lpp; both treatments give the same zig-zag rows; an unknown treatment, or one given
    twice, is refused."""
    from dataclasses import replace

    from surrogate.calibration.held_out import facility_transfer

    _, prior, targets = synthetic
    a = [replace(t, facility="A") for t in targets[:3]]
    b = [replace(t, facility="B") for t in targets[3:]]  # two zig-zags and the turn
    _, calibrated = facility_transfer(l7, a + b, prior, fit_facility="A", predict_facility="B", n_samples=20, seed=1,
                                      passes=1)
    _, per_kind = facility_transfer(l7, a + b, prior, fit_facility="A", predict_facility="B", n_samples=20, seed=1,
                                    passes=1, turns="turn-neutral")
    assert [r["run"] for r in per_kind] == [r["run"] for r in calibrated]
    zigzags = [r for r in calibrated if r["units"] == "deg"]
    assert [r for r in per_kind if r["units"] == "deg"] == zigzags
    priors = {r["kind"]: r["predicted"] for r in predict_targets(l7, None, b[-1:], prior=prior, n_samples=20, seed=1).rows}
    moved = max(abs(r["predicted"] - priors[r["kind"]]) for r in calibrated if r["units"] == "Lpp")
    kept = max(abs(r["predicted"] - priors[r["kind"]]) for r in per_kind if r["units"] == "Lpp")
    assert kept == 0.0 and moved > 0.1
    with pytest.raises(ValueError, match="turns must be one of calibrated, turn-neutral"):
        facility_transfer(l7, a + b, prior, fit_facility="A", predict_facility="B", turns="neutral")
    with pytest.raises(ValueError, match="give one of them"):
        facility_transfer(l7, a + b, prior, fit_facility="A", predict_facility="B", turns="turn-neutral", turn_neutral=True)


def test_a_turn_prior_is_the_turning_fits_alone(l7, synthetic):
    """turn_prior (calibrate's turning set with the propeller's yaw moment): the turn-neutral fit starts from it, so the
    turn is predicted exactly as that prior predicts it (every coefficient of it moves the turn), the zig-zags as
    without it; refused where the turns take the calibrated fit."""
    from dataclasses import replace

    from surrogate.calibration.held_out import facility_transfer

    _, prior, targets = synthetic
    a = [replace(t, facility="A") for t in targets[:3]]
    b = [replace(t, facility="B") for t in targets[3:]]
    turn_prior = prior.with_normals({"N_P0": (-0.0174, 0.0035)}, "N_P0: a test value")
    options = dict(fit_facility="A", predict_facility="B", n_samples=20, seed=1, passes=1, turns="turn-neutral")
    _, plain = facility_transfer(l7, a + b, prior, **options)
    _, asymmetric = facility_transfer(l7, a + b, prior, turn_prior=turn_prior, **options)
    assert [r for r in asymmetric if r["units"] == "deg"] == [r for r in plain if r["units"] == "deg"]
    own = {r["kind"]: r["predicted"] for r in predict_targets(l7, None, b[-1:], prior=turn_prior, n_samples=20, seed=1).rows}
    without = {r["kind"]: r["predicted"] for r in plain if r["units"] == "Lpp"}
    turns = {r["kind"]: r["predicted"] for r in asymmetric if r["units"] == "Lpp"}
    assert turns == own and turns != without
    with pytest.raises(ValueError, match="it needs turns='turn-neutral'"):
        facility_transfer(l7, a + b, prior, fit_facility="A", predict_facility="B", turn_prior=turn_prior)


@pytest.mark.slow
def test_measured_heading_offset_is_the_course_from_the_approach():
    """Both tanks check +-b about the course they approached on: each zig-zag's heading offset measured from its
    reversals (measure_procedure) is minus its heading at execute (Target.course_offset_deg) within 0.05 deg
    (MARIN and HSVA, 11 runs)."""
    from mmg.io.data_paths import HSVA_RUNS, MARIN_RUNS
    from mmg.io.runs import read_run

    checked = 0
    for name in MARIN_RUNS + HSVA_RUNS:
        try:
            run = read_run(name)
        except FileNotFoundError:
            continue
        t = target_of(run, name)
        if t.procedure is not None:
            assert t.course_offset_deg == pytest.approx(t.procedure.heading_offset_deg, abs=0.05), name
            checked += 1
    if not checked:
        pytest.skip("measured zig-zags not found (set MMGUQ_DATA)")


def test_own_facility_steering_takes_the_predicted_facility_s_other_zigzags(l7, synthetic):
    """steering='own-facility': each predicted zig-zag is steered with its facility's procedure measured on that
    facility's other predicted zig-zags (never on itself), the turn as before; a zig-zag whose facility has no other
    keeps the fitted facility's; an unknown steering is refused."""
    from dataclasses import replace

    from surrogate.calibration.held_out import facility_transfer
    from surrogate.calibration.index_targets import facility_procedures

    _, prior, targets = synthetic
    a = [replace(t, facility="A") for t in targets[:3]]
    b = [replace(t, facility="B") for t in targets[3:]]  # three zig-zags and the turn
    fit, rows = facility_transfer(l7, a + b, prior, fit_facility="A", predict_facility="B", n_samples=20, seed=1,
                                  passes=1, steering="own-facility")
    for t in b:
        others = [u for u in b if u is not t and u.procedure is not None]
        procedures = {**fit.procedures, "B": facility_procedures(others)["B"]} if t.procedure is not None else None
        expected = predict_targets(l7, fit, [t], procedures=procedures, n_samples=20, seed=1).rows
        got = [r for r in rows if r["run"] == t.name]
        assert [(r["kind"], r["predicted"], r["lower"], r["upper"]) for r in got] == [
            (r["kind"], r["predicted"], r["lower"], r["upper"]) for r in expected]
    _, alone = facility_transfer(l7, a + b[:1] + b[-1:], prior, fit_facility="A", predict_facility="B", n_samples=20,
                                 seed=1, passes=1, steering="own-facility")  # one B zig-zag: the fitted steering
    single = predict_targets(l7, fit, b[:1], n_samples=20, seed=1).rows
    assert [r["predicted"] for r in alone if r["run"] == b[0].name] == [r["predicted"] for r in single]
    with pytest.raises(ValueError, match="steering must be one of own-facility, fitted"):
        facility_transfer(l7, a + b, prior, fit_facility="A", predict_facility="B", steering="own")


def test_student_t_residuals_let_a_run_the_model_cannot_follow_pull_less(l7, synthetic):
    """One trial's second overshoot put 6 deg off (six times the published +-1 deg: a run no coefficient set
    follows). The Gaussian fit's second-overshoot discrepancy swells with it, so every second overshoot weighs less and
    the clean trials, which the true ship made, are fitted worse; Student-t residuals give the bad one a small weight,
    keep the discrepancy near the clean fit's and fit the clean trials about as the clean fit does."""
    import dataclasses

    _, prior, targets = synthetic
    bad = targets[2]
    corrupted = [dataclasses.replace(bad, measured=(bad.measured[0], bad.measured[1] + 6.0))] + [
        t for t in targets if t is not bad]
    clean = fit_indices(l7, [bad] + corrupted[1:], prior, residual_dof=None)  # the same trials, uncorrupted
    gaussian = fit_indices(l7, corrupted, prior, residual_dof=None)
    student = fit_indices(l7, corrupted, prior, residual_dof=2.0)
    assert gaussian.options["residual_dof"] is None and student.options["residual_dof"] == 2.0

    def clean_error(fit):  # mean |residual| of the five clean zig-zags' overshoots (the first target is the bad one)
        return np.mean(np.abs(fit.residuals[2:12]))

    assert clean_error(gaussian) > 1.5 * clean_error(clean)  # 0.24 against 0.05 deg
    assert clean_error(student) < 1.25 * clean_error(clean)  # 0.06
    assert student.discrepancy["os2"] < 0.5 * gaussian.discrepancy["os2"]  # 0.42 against 2.16 deg (clean 0.28)
    assert student.residuals[1] == pytest.approx(6.0, abs=0.5)  # the bad residual stays whole
    # the band's draw has the residuals' tails: at most nu degrees of freedom
    assert student.dof["os2"] == 2.0 and gaussian.dof["os2"] > 2.0
    # the weights the report shows: the bad second overshoot counted at a fraction of an ordinary index, the clean ones
    # near 1 or above (at most (nu + 1) / nu, a zero residual), every Gaussian weight exactly 1
    assert student.residual_weight(bad.name, "os2") < 0.2
    others = [student.residual_weight(t.name, k) for t in corrupted for k in t.kinds if (t.name, k) != (bad.name, "os2")]
    assert min(others) > 0.5 and max(others) <= 1.5
    assert np.all(gaussian.residual_weights == 1.0) and gaussian.residual_weight("no such run", "os1") is None


def test_residual_dof_and_the_discrepancy_prior_scale_must_be_positive_numbers(l7, synthetic):
    _, prior, targets = synthetic
    for option in ("residual_dof", "discrepancy_prior_scale"):
        for bad in (0.0, -2.0, float("nan"), "eight"):
            with pytest.raises(ValueError, match=f"{option} must be a positive number"):
                fit_indices(l7, targets[:2], prior, **{option: bad})


def test_nested_leave_one_out_with_one_candidate_is_leave_one_out(l7, synthetic):
    """With a single candidate there is nothing to choose: the nested rows are leave-one-out's, bit for bit, each
    naming the candidate; every fold's inner score is that candidate's leave-one-out over the fold's other runs."""
    from surrogate.calibration.held_out import nested_leave_one_out

    _, prior, targets = synthetic
    options = dict(prior=prior, passes=1, residual_dof=None)
    rows, choices = nested_leave_one_out(l7, targets[:3], {"only": options}, n_samples=20, seed=2)
    plain = leave_one_out(l7, targets[:3], n_samples=20, seed=2, **options)
    assert [{k: v for k, v in r.items() if k != "chosen"} for r in rows] == plain
    assert {r["chosen"] for r in rows} == {"only"} and list(choices) == [t.name for t in targets[:3]]
    inner = summarise(leave_one_out(l7, targets[1:3], n_samples=20, seed=2, **options))["interval_score"]
    assert choices[targets[0].name]["inner_interval_score"] == {"only": inner}
    with pytest.raises(ValueError, match="at least one candidate"):
        nested_leave_one_out(l7, targets[:3], {})


def test_a_held_out_zigzag_steered_as_its_own_facility_steers_is_predicted_best(l7, synthetic):
    """Two tanks steer the same true ship, A with a 0.10 s reversal delay and B with 0.35 s. Held out in turn, each
    zig-zag is predicted from the same fit steered three ways: with its own facility's procedure from the other runs
    (its delay measured back within 0.03 s), with the facilities' mean, with the other facility's. The trials were made
    with the own facility's delay, so that steering predicts them best and the other facility's worst; one facility's
    runs alone are refused."""
    from surrogate.calibration.held_out import STEERING_RULES, steering_leave_one_out

    truth, prior, _ = synthetic
    delays = {"A": 0.10, "B": 0.35}
    plans = [("A", 20, 20, "port"), ("A", 20, 5, "starboard"), ("B", 20, 20, "starboard"), ("B", 15, 5, "port")]
    targets = [target_of(trial(l7, truth, Procedure(0.0, delays[f], 6).zigzag(a, b, first=side, overshoots=3),
                               facility=f), f"{f}{i}") for i, (f, a, b, side) in enumerate(plans)]
    rows = steering_leave_one_out(l7, targets, prior, n_samples=20, seed=1, passes=1)
    assert tuple(rows) == STEERING_RULES and all(len(r) == 8 for r in rows.values())
    for own, pooled, other in zip(rows["own-facility"], rows["pooled"], rows["other-facility"]):
        facility, across = own["facility"], "B" if own["facility"] == "A" else "A"
        assert own["reversal_delay_s"] == pytest.approx(delays[facility], abs=0.03)
        assert other["reversal_delay_s"] == pytest.approx(delays[across], abs=0.03)
        assert pooled["reversal_delay_s"] == pytest.approx(np.mean(list(delays.values())), abs=0.03)
    mae = {rule: np.mean([abs(r["predicted"] - r["measured"]) for r in rs]) for rule, rs in rows.items()}
    assert mae["own-facility"] < mae["pooled"] < mae["other-facility"]
    with pytest.raises(ValueError, match="needs zig-zags of two facilities"):
        steering_leave_one_out(l7, targets[:2], prior, n_samples=20, seed=1, passes=1)
