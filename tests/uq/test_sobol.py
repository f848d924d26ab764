"""Sobol indices through the campaign machinery against answers known without it."""

import math
from dataclasses import dataclass

import numpy as np
import pytest

from mmg.coefficients import Coefficients
from uq.analytic import Ishigami, Linear
from uq.campaign.campaign import CampaignOptions
from uq.sobol.failures import TooManyFailures
from uq.sobol.sampling import sobol_design
from uq.sobol.study import sobol_campaign
from uq.space.parameter_space import ParameterSpace

SERIAL = CampaignOptions(executor="serial", progress=None)


@pytest.fixture(scope="module")
def ishigami_result():
    f = Ishigami()
    space = ParameterSpace.from_bounds(f.base(), f.bounds())
    return sobol_campaign(f, space, 2048, seed=1, options=CampaignOptions(2048, "local", workers=2, progress=None))


def test_ishigami_analytic_values_are_the_published_ones():
    truth = Ishigami(7.0, 0.1).indices()
    np.testing.assert_allclose(truth["S1"], (0.3139, 0.4424, 0.0), atol=1e-4)
    np.testing.assert_allclose(truth["ST"], (0.5576, 0.4424, 0.2437), atol=1e-4)


def test_ishigami_indices_inside_their_95_percent_intervals(ishigami_result):
    ds = ishigami_result.sel(output="y")
    truth = Ishigami().indices()
    assert ds.attrs["N"] == 2048 and ds.attrs["conf_level"] == 0.95
    for key in ("S1", "ST"):
        estimate, half_width = ds[key].values, ds[f"{key}_conf"].values
        assert np.all(np.abs(estimate - np.array(truth[key])) <= half_width), (key, estimate, half_width, truth[key])
        # the intervals are informative, not vacuous
        assert np.all(half_width < 0.1)
    assert int(ds["n_used"]) == 2048 and ishigami_result.attrs["n_failed"] == 0


def test_design_is_salib_sobol_with_n_d_plus_2_rows_and_reproducible():
    f = Ishigami()
    space = ParameterSpace.from_bounds(f.base(), f.bounds())
    u1, c1 = sobol_design(space, 64, seed=3)
    u2, c2 = sobol_design(space, 64, seed=3)
    u3, _ = sobol_design(space, 64, seed=4)
    assert c1.values.shape == (64 * 5, 3)
    np.testing.assert_array_equal(c1.values, c2.values)
    assert not np.array_equal(u1, u3)
    assert np.all(np.abs(c1.values) <= math.pi)
    with pytest.raises(ValueError, match="power of 2"):
        sobol_design(space, 1000, seed=1)


def _correlated_linear():
    """Four inputs in two independent, internally correlated groups; y = w.x."""
    names = ("a1", "a2", "b1", "b2")
    cov = np.array([[1.0, 0.6, 0, 0], [0.6, 1.0, 0, 0], [0, 0, 0.5, -0.3], [0, 0, -0.3, 0.8]])
    mean = np.array([1.0, -2.0, 0.5, 3.0])
    weights = np.array([2.0, 1.0, -1.5, 0.5])
    space = ParameterSpace.from_normal(dict(zip(names, mean)), cov)
    return space, Linear(names, tuple(weights)), cov, weights


def test_decorrelated_coordinates_and_groups_of_a_correlated_linear_model():
    space, model, cov, w = _correlated_linear()
    groups = {"A": ("a1", "a2"), "B": ("b1", "b2")}
    ds = sobol_campaign(model, space, 1024, seed=2, groups=groups,
                        options=CampaignOptions(4096, "serial", progress=None))
    ds = ds.sel(output="y")
    var = w @ cov @ w
    # coordinate z_i contributes (L' w)_i^2 of the variance: additive, so S1 = ST
    contrib = (np.linalg.cholesky(cov).T @ w) ** 2 / var
    for key in ("S1", "ST"):
        assert np.all(np.abs(ds[key].values - contrib) <= ds[f"{key}_conf"].values), key
    # independent groups: the group index is the group's own share w_G' C_GG w_G / Var
    truth = {g: w[i] @ cov[np.ix_(i, i)] @ w[i] / var for g, i in (("A", [0, 1]), ("B", [2, 3]))}
    for g, value in truth.items():
        for key in ("S1_group", "ST_group"):
            est, conf = float(ds[key].sel(group=g)), float(ds[f"{key.replace('_group', '')}_group_conf"].sel(group=g))
            assert abs(est - value) <= conf, (g, key, est, value)
    assert "cholesky" in ds.attrs["input_coordinates"]
    assert "groups independent" in ds.attrs["interpretation"]
    assert ds["correlation"].sel(parameter="a1", parameter_2="a2") == pytest.approx(0.6)


def _failing_linear_space():
    base = Coefficients(("x1", "x2"), np.zeros(2))
    return ParameterSpace.from_bounds(base, {"x1": (0.0, 1.0), "x2": (0.0, 1.0)})


@dataclass(frozen=True)
class _FailsAtHighX1:
    """y = x1 + x2, NaN (a failed run) where x1 > threshold."""

    threshold: float

    def __call__(self, coefficients):
        out = Linear(("x1", "x2"), (1.0, 1.0))(coefficients)
        out["y"] = out["y"].where(coefficients.column("x1") <= self.threshold)
        return out


def test_sobol_refuses_when_too_many_runs_fail_and_says_how_to_narrow():
    model = _FailsAtHighX1(0.97)
    with pytest.raises(TooManyFailures) as info:
        sobol_campaign(model, _failing_linear_space(), 256, seed=1, options=SERIAL)
    message = str(info.value)
    assert "samples" in message and "failed" in message and "narrow the space" in message
    assert "high x1" in message and "--max-failed" in message


def test_sobol_below_the_threshold_drops_failed_blocks_and_reports_them():
    model = _FailsAtHighX1(0.995)
    ds = sobol_campaign(model, _failing_linear_space(), 256, seed=1, max_failed=0.05, options=SERIAL)
    assert 0 < ds.attrs["n_failed"] and ds.attrs["failed_share"] <= 0.05
    n_used = int(ds["n_used"].sel(output="y"))
    assert 0 < n_used < 256
    assert np.all(np.isfinite(ds["S1"].values))


def test_second_order_on_request_finds_the_ishigami_x1_x3_interaction():
    f = Ishigami()
    space = ParameterSpace.from_bounds(f.base(), f.bounds())
    ds = sobol_campaign(f, space, 1024, seed=1, second_order=True, options=SERIAL).sel(output="y")
    assert ds.attrs["n_runs"] == 1024 * (2 * 3 + 2)
    s13 = ds["S2"].sel(parameter="x1", parameter_2="x3")
    truth = Ishigami().indices()["ST"][2]  # x3 acts only through its interaction with x1
    assert abs(float(s13) - truth) <= float(ds["S2_conf"].sel(parameter="x1", parameter_2="x3"))
    assert abs(float(ds["S2"].sel(parameter="x1", parameter_2="x2"))) <= float(ds["S2_conf"].sel(parameter="x1", parameter_2="x2"))


def test_time_resolved_indices_come_over_series_parameter_time():
    base = Coefficients(("a", "b"), np.zeros(2))
    space = ParameterSpace.from_bounds(base, {"a": (0.0, 1.0), "b": (0.0, 2.0)})
    model = Linear(("a", "b"), (1.0, 1.0), time=(0.0, 1.0, 2.0))
    ds = sobol_campaign(model, space, 256, seed=1, second_order=True, options=SERIAL)
    assert ds["S1_series"].dims == ("series", "parameter", "time")
    assert ds["S2_series"].dims == ("series", "parameter", "time", "parameter_2")
    # y_t = y t: at t = 0 the output is constant (no indices), later the same shares as y: 1/5 and 4/5
    assert np.all(np.isnan(ds["S1_series"].sel(series="y_t", time=0.0)))
    np.testing.assert_allclose(ds["S1_series"].sel(series="y_t", time=2.0), ds["S1"].sel(output="y"), rtol=1e-9)
    np.testing.assert_allclose(ds["S1"].sel(output="y"), [0.2, 0.8], atol=0.03)


@pytest.mark.parametrize("d,n", [(3, 64), (12, 256)])
def test_first_and_total_order_are_salibs_numbers(d, n):
    """The analysis's own first/total-order estimator gives SALib's analyze.sobol results, grouped or not: the
    indices bit for bit (same arithmetic), the bootstrap half-widths from the same draws to rounding (each
    resample's means a product with its draw counts, so the sums run in another order: 1e-12 relative)."""
    from SALib.analyze import sobol as salib_sobol

    from uq.sobol.estimators import first_and_total_order

    y = np.random.default_rng(d).standard_normal(n * (d + 2)) ** 3 + 2.0
    names = [f"x{i}" for i in range(d)]
    problems = [{"num_vars": d, "names": names, "bounds": [[0, 1]] * d},
                {"num_vars": 2 * d, "names": names + [f"z{i}" for i in range(d)], "bounds": [[0, 1]] * (2 * d),
                 "groups": [f"g{i}" for i in range(d)] * 2}]
    for problem in problems:
        ref = salib_sobol.analyze(problem, y, calc_second_order=False, num_resamples=100, conf_level=0.95, seed=77)
        ours = first_and_total_order(y, d, 100, 0.95, 77)
        for key in ("S1", "ST"):
            np.testing.assert_array_equal(ours[key], np.asarray(ref[key]), err_msg=key)
        for key in ("S1_conf", "ST_conf"):
            np.testing.assert_allclose(ours[key], np.asarray(ref[key]), rtol=1e-12, atol=0, err_msg=key)
