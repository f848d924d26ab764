"""Least-squares identification on the virtual towing tank: exactness, calibrated uncertainty, refusals."""

import tomllib
import warnings

import numpy as np
import pandas as pd
import pytest
from sklearn.base import clone

from mmg.coefficients import GROUPS, PARAMETERS
from mmg.io.datasets import read_coefficient_file
from mmg.tank.plans import paper_plan
from mmg.tank.virtual_tank import MeasurementModel, virtual_captive_test
from surrogate import (IDENTIFIED, AbsentTestWarning, CaptiveDataError, IdentifiabilityError, LeastSquares,
                       identify, read_identification, write_coefficients)
from reports.cli.main import main as cli_main

COVERAGE_GROUPS = {
    "hull-X": GROUPS["hull-X"],
    "hull-Y": GROUPS["hull-Y"],
    "hull-N": GROUPS["hull-N"],
    "rudder": ("t_R", "a_H", "x_H"),
    "propeller": ("k0", "k1", "k2", "t_P"),
}


@pytest.fixture(scope="module")
def truth(l7):
    return pd.Series(l7.coefficients.to_dict())


@pytest.fixture(scope="module")
def exact_frame(l7):
    return virtual_captive_test(l7, paper_plan(l7))


def test_zero_noise_paper_plan_recovers_the_truth(exact_frame, truth):
    est = LeastSquares().fit(exact_frame)
    assert list(est.coefficients_.index) == list(IDENTIFIED)
    err = (est.coefficients_ - truth[est.coefficients_.index]).abs()
    assert err.max() < 1e-8, err.sort_values().tail()
    assert est.score(exact_frame) == pytest.approx(1.0, abs=1e-12)
    # the full set the simulator takes: identified values, prior (Y&Y) for the rest
    full = est.to_coefficient_set()
    assert full.names == PARAMETERS
    np.testing.assert_allclose(full.values[0], truth[list(PARAMETERS)].to_numpy(), atol=1e-8)
    assert est.to_ship().coefficient_set == "identified-lsq"
    assert est.sources_["f_alpha"].startswith("prior")
    assert est.sources_["m_y"].startswith("given")
    assert est.sources_["Y_v"].startswith("identified (lsq): hull-Y")
    assert est.samples_ is None and est.covariance_.shape == (len(IDENTIFIED),) * 2


def test_paper_inertia_approximation_is_a_bias(exact_frame, truth):
    """The paper's u' = 1 (Eqs. 44-46) leaves a bias where the virtual tank measures u' = cos(beta)."""
    est = LeastSquares(inertia="paper").fit(exact_frame)
    err = (est.coefficients_ - truth[est.coefficients_.index]).abs()
    # (m' + m'_x)(1 - cos beta) r' ~ (m' + m'_x) v'^2 r' / 2 lands in Y'_vvr ...
    m = exact_frame.attrs["mass_prime"]
    assert err["Y_vvr"] == pytest.approx((m + truth["m_x"]) / 2, rel=0.1)
    assert err["Y_v"] < 0.01 * abs(truth["Y_v"])  # ... and little elsewhere


def _coverage(l7, truth, noise, known: bool, n: int = 200):
    plan = paper_plan(l7)
    hits = []
    for seed in range(n):
        frame = virtual_captive_test(l7, plan, measurement=MeasurementModel(absolute=noise), seed=seed)
        est = LeastSquares(noise=noise if known else None).fit(frame)
        iv = est.interval(0.95)
        t = truth[iv.index]
        hits.append(((iv["lower"] <= t) & (t <= iv["upper"])).astype(float))
    hits = pd.DataFrame(hits)
    return {g: float(hits[list(names)].to_numpy().mean()) for g, names in COVERAGE_GROUPS.items()}


@pytest.mark.parametrize("known", [False, True], ids=["ols-residuals", "wls-known-sigma"])
def test_95_percent_intervals_cover_the_truth(l7, truth, known):
    """200 seeded repetitions with absolute noise 1e-4 on every channel (X', Y', N', F'_N, T', K_T):
    pooled per group, the 95 % intervals cover the truth 95 +- 4 % of the time. OLS: covariance
    from the residuals, propagated through the sequence, Student-t intervals; WLS: the known sigma."""
    coverage = _coverage(l7, truth, 1e-4, known)
    for group, value in coverage.items():
        assert 0.91 <= value <= 0.99, (group, coverage)


def test_covariance_carries_the_sequence(l7):
    """Y'_v's variance includes what comes from a_H (rudder tests), not only the hull-Y residuals."""
    frame = virtual_captive_test(l7, measurement=MeasurementModel(absolute=1e-4), seed=3)
    est = LeastSquares().fit(frame)
    corr = est.covariance_.loc["a_H", "Y_v"] / (est.std_["a_H"] * est.std_["Y_v"])
    assert abs(corr) > 0.05
    assert np.all(np.linalg.eigvalsh(est.covariance_.to_numpy()) > -1e-18)
    assert set(est.stages_.index) == {"propeller", "resistance", "rudder-X", "rudder-Y", "rudder-N",
                                      "hull-X", "hull-Y", "hull-N"}
    assert est.stages_["condition_number"].max() < 100
    assert est.vif_["Y_vvr"] > 1.0


def test_plan_without_yaw_tests_names_what_it_cannot_identify(l7):
    plan = paper_plan(l7)
    plan = plan[~plan["test"].isin(["yaw", "yaw_drift"])]
    frame = virtual_captive_test(l7, plan)
    with pytest.raises(IdentifiabilityError) as info:
        LeastSquares().fit(frame)
    message = str(info.value)
    for name in ("Y_r", "Y_vvr", "Y_vrr", "Y_rrr", "N_r", "N_rrr", "X_vr", "X_rr"):
        assert name in message
    assert "Y_v," not in message.split(":")[0]  # Y'_v is identifiable from drift tests


def test_missing_column_is_named(exact_frame):
    with pytest.raises(CaptiveDataError, match="'F_N_prime'"):
        LeastSquares().fit(exact_frame.drop(columns=["F_N_prime"]))
    with pytest.raises(CaptiveDataError, match="'T_prime'"):
        LeastSquares().fit(exact_frame.drop(columns=["T_prime"]))


@pytest.mark.parametrize("bad", [np.nan, np.inf])
def test_non_finite_rows_are_refused(exact_frame, bad):
    frame = exact_frame.copy()
    row = frame.index[frame["test"] == "yaw_drift"][3]
    frame.loc[row, "Y_prime"] = bad
    with pytest.raises(CaptiveDataError, match=rf"rows {row}: column 'Y_prime' is not finite"):
        LeastSquares().fit(frame)


def test_absent_tests_use_the_prior_and_say_so(exact_frame, truth):
    frame = exact_frame[exact_frame["test"] != "resistance"]
    with pytest.warns(AbsentTestWarning, match="resistance"):
        est = LeastSquares().fit(frame)
    assert "R0" not in est.coefficients_.index
    assert "no resistance tests" in est.sources_["R0"]
    assert est.to_coefficient_set().to_dict()["R0"] == truth["R0"]  # the prior is the truth here
    with pytest.raises(IdentifiabilityError, match="no resistance tests"):
        LeastSquares(absent_tests="error").fit(frame)


def test_estimator_contract(exact_frame):
    est = LeastSquares(noise=1e-4, added_mass="zhou")
    twin = clone(est)
    assert twin.get_params() == est.get_params()
    twin.set_params(noise=None)
    assert twin.noise is None and est.noise == 1e-4
    with pytest.raises(ValueError, match="added_mass"):
        LeastSquares(added_mass="motora").fit(exact_frame)
    fitted = LeastSquares(added_mass="zhou").fit(exact_frame)
    assert fitted.sources_["m_y"].startswith("empirical: Zhou")
    pred = fitted.predict(exact_frame)
    assert list(pred.columns) == ["X_prime", "Y_prime", "N_prime", "K_T"]
    assert pred.loc[exact_frame["test"] == "open_water", "Y_prime"].isna().all()


def test_coefficient_file_round_trip(tmp_path, l7):
    frame = virtual_captive_test(l7, measurement=MeasurementModel(absolute=1e-4), seed=5)
    est = LeastSquares().fit(frame)
    path = write_coefficients(est, tmp_path / "identified.toml", data_source="virtual tank seed 5")
    assert [p.name for p in tmp_path.iterdir()] == ["identified.toml"]  # no temporary file left
    coef, meta = read_coefficient_file(path)  # the simulator's reader: every parameter present
    np.testing.assert_allclose([coef.to_dict()[n] for n in est.coefficients_.index], est.coefficients_.to_numpy())
    doc = tomllib.loads(path.read_text())
    assert doc["coefficients"]["Y_v"]["status"] == "identified"
    assert doc["coefficients"]["f_alpha"]["status"] == "prior"
    back = read_identification(path)
    np.testing.assert_allclose(back["covariance"].to_numpy(), est.covariance_.loc[back["covariance"].index,
                                                                                   back["covariance"].index].to_numpy())
    np.testing.assert_allclose(back["std"][est.std_.index].to_numpy(), est.std_.to_numpy())


def test_identify_and_command_line(tmp_path, l7):
    frame = virtual_captive_test(l7, measurement=MeasurementModel(absolute=1e-4), seed=2)
    est = identify(frame, "lsq")
    assert isinstance(est, LeastSquares) and est.coefficients_.size == len(IDENTIFIED)
    from mmg.io.captive import write_captive

    csv = write_captive(frame, tmp_path / "captive.csv")
    out = tmp_path / "coefficients.toml"
    assert cli_main(["identify", str(csv), "--method", "lsq", "--seed", "1", "--out", str(out)]) == 0
    coef, _ = read_coefficient_file(out)
    assert coef.to_dict()["Y_v"] == pytest.approx(est.coefficients_["Y_v"], rel=1e-9)
    assert cli_main(["identify", str(tmp_path / "missing.csv")]) == 2


# --- the covariance of one identification against the scatter of repeated tanks (issue 21, item 4) -------------

REPEATED_INDICES = ("tactical_diameter_lpp", "overshoot_10_1_deg", "overshoot_10_2_deg", "overshoot_20_1_deg",
                    "overshoot_20_2_deg")
PAPER_NOISE = MeasurementModel(relative=0.02, absolute=1e-4)


@pytest.fixture(scope="module", params=[None, "estimated"], ids=["ols", "fgls"])
def repeated_tanks(l7, request):
    """200 seeded virtual tanks (seeds 1-200; seed 1 is the main job's) of the main job's captive data: the paper's
    plan with the negative angles mirrored, 2 % + 1e-4 noise; each identified by LeastSquares() as identify does
    (ordinary least squares), and with the estimated noise as weights (noise="estimated")."""
    coefficients, covariances = [], []
    for seed in range(1, 201):
        frame = virtual_captive_test(l7, measurement=PAPER_NOISE, seed=seed, negative="mirrored")
        est = LeastSquares(noise=request.param).fit(frame)
        coefficients.append(est.coefficients_)
        covariances.append(est.covariance_.loc[est.coefficients_.index, est.coefficients_.index].to_numpy())
    return pd.DataFrame(coefficients).reset_index(drop=True), np.array(covariances)


@pytest.mark.slow
def test_one_identifications_covariance_matches_repeated_tanks(l7, repeated_tanks):
    """The std each identification writes, against the std of the 200 identified values: the median over the
    realisations within +-20 % for every coefficient (the pooled s^2 per regression gave R'_0 2.1x, t_P 1.9x,
    Y'_vvr 0.67x, a_H 0.72x, k0 0.69x), and for the index bands the reports show (TD, 10/10 and 20/20 overshoots:
    linearised with the design's gradients dI/dtheta at the truth), there also for seed 1 alone. A single
    realisation's coefficient std scatters with its degrees of freedom (5-95 %: 0.8-1.3x for the hull, 0.55-1.35x
    for k0-k2, whose 13 open-water rows leave 8): that is what its Student-t interval allows for. The cost is the
    regression sequence only (the bands linearised, not simulated): 200 identifications take 20-40 s (OLS) and
    40-80 s (FGLS) on a loaded 2-core machine, so it runs with the slow tests; 100 tanks would not be cheap either."""
    from surrogate.design.gradients import plan_gradients

    C, covs = repeated_tanks
    one = np.sqrt(np.einsum("rii->ri", covs))
    ratio = pd.DataFrame(one / C.std(ddof=1).to_numpy(), columns=C.columns)
    typical = ratio.median()
    off = typical[(typical < 0.8) | (typical > 1.2)]
    assert off.empty, f"one-realisation std / repeated std outside 0.8-1.2: {off.round(2).to_dict()}"

    G = plan_gradients(l7, list(REPEATED_INDICES), PAPER_NOISE).loc[:, list(C.columns)].to_numpy()
    repeated = (C.to_numpy() @ G.T).std(axis=0, ddof=1)
    bands = np.sqrt(np.einsum("ki,rij,kj->rk", G, covs, G)) / repeated
    for name, r_all, r_seed1 in zip(REPEATED_INDICES, np.median(bands, axis=0), bands[0]):
        assert 0.8 <= r_all <= 1.2 and 0.8 <= r_seed1 <= 1.2, (name, r_all, r_seed1)


def test_resistance_row_has_its_channels_noise_not_hull_x_s2(l7):
    """The single resistance row (no residual of its own) gets the X' levels at its own force, at the common scale."""
    frame = virtual_captive_test(l7, measurement=PAPER_NOISE, seed=4, negative="mirrored")
    est = LeastSquares().fit(frame)
    noise = est.noise_
    X = abs(float(frame.loc[frame["test"] == "resistance", "X_prime"].iloc[0]))
    sigma = noise.relative["X_prime"] * X + noise.absolute["X_prime"]
    assert est.std_["R0"] == pytest.approx(np.sqrt(noise.scale["resistance"]) * sigma, rel=1e-6)
    assert noise.relative["T_prime"] == noise.relative["X_prime"]  # T' cannot be told from X' at one loading
    assert any("T_prime: noise levels of X_prime" in n for n in est.notes_)


def test_a_worse_regression_keeps_its_own_scale(l7):
    """Five times the noise on the rudder tests' Y' alone: the rudder-Y regression's scale rises, the hull's stay
    near 1; a_H's std grows with it, the hull's Y'_v does not take it on."""
    frame = virtual_captive_test(l7, measurement=PAPER_NOISE, seed=4, negative="mirrored")
    worse = frame.copy()
    rudder = worse["test"] == "rudder"
    y = worse.loc[rudder, "Y_prime"].to_numpy()
    worse.loc[rudder, "Y_prime"] = y + 5.0 * PAPER_NOISE.sigma("Y_prime", y) * np.random.default_rng(0).standard_normal(y.size)
    base, est = LeastSquares().fit(frame), LeastSquares().fit(worse)
    assert np.isfinite(est.noise_.prior_dof)
    assert est.noise_.scale["rudder-Y"] > 2.0 * base.noise_.scale["rudder-Y"]
    assert all(0.7 < est.noise_.scale[r] < 1.5 for r in ("hull-X", "hull-Y", "hull-N"))
    assert est.std_["a_H"] > 2.0 * base.std_["a_H"]
    assert est.std_["Y_v"] == pytest.approx(base.std_["Y_v"], rel=0.2)


def test_mirrored_copies_of_noisy_rows_are_warned_about(l7):
    """The paper mirrors its measured positive angles: copies carry no noise of their own, which no residual can show
    (200 such tanks: every hull std 0.6-0.76x the scatter). The virtual tank's own mirroring draws new noise."""
    from mmg.tank.virtual_tank import _mirror

    from surrogate import CopiedRowsWarning

    copied = _mirror(virtual_captive_test(l7, paper_plan(l7), measurement=PAPER_NOISE, seed=3))
    with pytest.warns(CopiedRowsWarning, match=r"29 in hull-Y"):
        est = LeastSquares().fit(copied)
    assert any("mirrored copies" in n for n in est.notes_)
    with warnings.catch_warnings():
        warnings.simplefilter("error", CopiedRowsWarning)
        LeastSquares().fit(virtual_captive_test(l7, measurement=PAPER_NOISE, seed=3, negative="mirrored"))


def test_noise_option_names_what_it_takes(exact_frame):
    with pytest.raises(ValueError, match="noise must be None, 'estimated'"):
        LeastSquares(noise="measured").fit(exact_frame)


_COVARIANCE_BYTES = """
import hashlib, sys
import mmg
from mmg.tank.virtual_tank import MeasurementModel
from surrogate import METHODS
frame = mmg.virtual_captive_test(mmg.load_ship("kvlcc2-l7"), measurement=MeasurementModel(relative=0.02, absolute=1e-4),
                                 seed=1, negative="mirrored")
est = METHODS["lsq"]().fit(frame)
sys.stdout.write(hashlib.sha256(est.covariance_.to_numpy().tobytes()).hexdigest())
"""


def test_the_covariance_is_the_same_to_the_last_bit_whatever_the_string_hashes():
    """The propagated covariance summed each block's channels in a set's order, which follows the strings' hashes:
    the main job's least-squares covariance then differed from one process to the next in its last bits (hash seeds 0
    and 1 gave two sums). Two processes with those hash seeds: the same bytes."""
    import os
    import subprocess
    import sys

    digests = []
    for seed in ("0", "1"):
        run = subprocess.run([sys.executable, "-c", _COVARIANCE_BYTES], capture_output=True, text=True, check=True,
                             env={**os.environ, "PYTHONHASHSEED": seed})
        digests.append(run.stdout)
    assert len(digests[0]) == 64 and digests[0] == digests[1]
