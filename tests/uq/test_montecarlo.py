"""Monte Carlo propagation: known moments of a linear model, bands and reproducibility of the MMG one."""

import numpy as np
import pytest
import xarray as xr

import mmg
from mmg.coefficients import Coefficients
from mmg.manoeuvres.zigzag import ZigZag
from uq.analytic import Linear
from uq.campaign.campaign import CampaignOptions
from uq.montecarlo import montecarlo_campaign, run_montecarlo
from uq.space.parameter_space import ParameterSpace


def _linear_case():
    names = ("p", "q", "s")
    mean = np.array([1.0, -0.5, 2.0])
    cov = np.array([[0.04, 0.01, 0.0], [0.01, 0.09, -0.02], [0.0, -0.02, 0.25]])
    space = ParameterSpace.from_normal(dict(zip(names, mean)), cov)
    model = Linear(names, (3.0, -2.0, 0.5), intercept=1.0, time=(0.0, 1.0, 2.0))
    return space, model, mean, cov


def test_linear_model_mean_and_variance_within_their_sampling_error():
    space, model, mean, cov = _linear_case()
    n = 4096
    ds = montecarlo_campaign(model, space, n, seed=11, options=CampaignOptions(1000, "serial", progress=None))
    true_mean, true_var = model.moments(mean, cov)
    y = ds.sel(output="y")
    # the reported standard errors agree with the theoretical ones of a normal output ...
    assert float(y["mean_se"]) == pytest.approx(np.sqrt(true_var / n), rel=0.1)
    assert float(y["variance_se"]) == pytest.approx(true_var * np.sqrt(2 / (n - 1)), rel=0.15)
    # ... and the estimates lie within 3 of them of the truth
    assert abs(float(y["mean"]) - true_mean) < 3 * float(y["mean_se"])
    assert abs(float(y["variance"]) - true_var) < 3 * float(y["variance_se"])
    # 95 % interval of a normal output: mean +- 1.96 sd, within the percentiles' sampling error
    sd = np.sqrt(true_var)
    assert float(y["interval_95_low"]) == pytest.approx(true_mean - 1.96 * sd, abs=0.1 * sd)
    assert float(y["interval_95_high"]) == pytest.approx(true_mean + 1.96 * sd, abs=0.1 * sd)
    assert int(y["n_valid"]) == n and ds.attrs["n_failed"] == 0
    # the series y_t = y t: variance grows as t^2
    np.testing.assert_allclose(ds["series_variance"].sel(series="y_t").values, float(y["variance"]) * np.array([0, 1, 4]), rtol=1e-9)
    assert ds["interval_width_95"].sizes["n_subset"] == ds["n_subset"].size and int(ds["n_subset"][-1]) == n


def test_monte_carlo_rows_do_not_depend_on_chunking():
    space, model, _, _ = _linear_case()
    a = montecarlo_campaign(model, space, 300, seed=5, options=CampaignOptions(300, "serial", progress=None))
    b = montecarlo_campaign(model, space, 300, seed=5, options=CampaignOptions(7, "serial", progress=None))
    xr.testing.assert_equal(a, b)
    whole = space.sample(5000, seed=5)
    np.testing.assert_array_equal(whole.values[4090:4200], space.sample_rows(4090, 4200, seed=5).values)


def test_ensemble_space_draws_only_its_members():
    members = Coefficients(("p", "q"), np.array([[1.0, 2.0], [1.5, 2.5], [0.5, 1.0]]))
    space = ParameterSpace.from_ensemble(members)
    draws = space.sample(200, seed=1)
    rows = {tuple(r) for r in draws.values}
    assert rows <= {tuple(r) for r in members.values} and len(rows) == 3


@pytest.fixture(scope="module")
def tiny_zigzag():
    ship = mmg.load_ship("kvlcc2-l7")
    space = ParameterSpace.from_spread(ship.coefficients, "10%", names=("Y_v", "N_r", "a_H"))
    kwargs = dict(options=CampaignOptions(16, "serial", progress=None), n_times=30)
    return ship, space, kwargs, run_montecarlo(ship, ZigZag(20, 20), space, 16, seed=3, **kwargs)


def test_mmg_monte_carlo_bands_contain_their_median(tiny_zigzag):
    _, _, _, ds = tiny_zigzag
    band = ds["band"]
    low, mid, high = (band.sel(percentile=p) for p in (2.5, 50.0, 97.5))
    assert bool((low <= mid).all()) and bool((mid <= high).all())
    assert set(ds["series"].values) == {"x_m", "y_m", "psi_deg", "r_deg_s"}
    # the spread of the heading grows along the zig-zag
    var = ds["series_variance"].sel(series="psi_deg").values
    assert var[-1] > 10 * var[2] > 0
    assert ds["overshoot_std_deg"].sizes["overshoot"] == 3 and ds["reversal_time_std_s"].sizes["reversal"] == 4
    assert ds.attrs["n_failed"] == 0 and ds.attrs["manoeuvre"] == "zigzag"
    q = ds["quantile"].sel(output="overshoot_1_deg")
    assert float(q.sel(percentile=2.5)) <= float(ds["mean"].sel(output="overshoot_1_deg")) <= float(q.sel(percentile=97.5))


def test_mmg_monte_carlo_same_seed_same_numbers(tiny_zigzag):
    ship, space, kwargs, first = tiny_zigzag
    again = run_montecarlo(ship, ZigZag(20, 20), space, 16, seed=3, **kwargs)
    xr.testing.assert_identical(first, again)
    other = run_montecarlo(ship, ZigZag(20, 20), space, 16, seed=4, **kwargs)
    assert not np.array_equal(first["coefficients"].values, other["coefficients"].values)


def test_mmg_monte_carlo_saves_to_netcdf(tiny_zigzag, tmp_path):
    *_, ds = tiny_zigzag
    path = tmp_path / "mc.nc"
    ds.to_netcdf(path)
    with xr.open_dataset(path) as back:
        xr.testing.assert_allclose(back["band"], ds["band"])
        assert back.attrs["N"] == 16


def test_time_series_runs_keep_the_manoeuvres_own_step():
    from mmg.manoeuvres.turning import Turning
    from mmg.manoeuvres.base import RunAtLeast

    ship = mmg.load_ship("kvlcc2-l7")
    turn = Turning(35, until_heading_deg=360)
    from mmg.simulation.simulate import simulate

    plain = simulate(ship, None, turn)
    longer = simulate(ship, None, RunAtLeast(turn, 1.5 * float(plain.time[-1])))
    assert longer.attrs["time_step_s"] == plain.attrs["time_step_s"]
    assert float(longer.time[-1]) >= 1.5 * float(plain.time[-1]) - 1e-9
    n = plain.sizes["time"]
    np.testing.assert_allclose(longer.psi.values[:, :n], plain.psi.values, rtol=0, atol=1e-12)


def test_a_samples_outputs_do_not_depend_on_its_batch():
    from mmg.manoeuvres.turning import Turning
    from uq.outputs import TURNING_OUTPUTS, manoeuvre_model

    ship = mmg.load_ship("kvlcc2-l7")
    space = ParameterSpace.from_spread(ship.coefficients, "10%")
    batch = space.sample(6, seed=2)
    for manoeuvre, series in ((Turning(35, until_heading_deg=360), ()), (ZigZag(20, 20), ("psi_deg",))):
        model = manoeuvre_model(ship, manoeuvre, series=series, n_times=8)
        together = model(batch)
        for i in (0, 4):
            alone = model(batch.select([i]))
            for name in model.outputs + model.series:
                np.testing.assert_allclose(alone[name].values[0], together[name].values[i], rtol=1e-9, atol=1e-9)
    assert model.outputs[:2] == ("overshoot_1_deg", "overshoot_1_time_s")
    assert set(manoeuvre_model(ship, Turning(35, until_heading_deg=360)).outputs) == set(TURNING_OUTPUTS)


def test_series_on_the_grid_are_the_hermite_interpolants_of_the_saved_points():
    """The campaigns' series (one compiled pass over the grid) are mmg.indices.signal.hermite's sums between the
    saved points, bit for bit, with dpsi/dt = r, the earth-fixed rates and dr/dt at the saved states; a straight line
    where a rate is not finite; NaN beyond the run."""
    from mmg.indices.signal import hermite
    from mmg.trajectory import earth_velocities
    from uq.outputs import SERIES, series_on_grid

    ship = mmg.load_ship("kvlcc2-l7")
    traj = mmg.simulate(ship, ship.coefficients.repeat(3), ZigZag(20.0, 20.0))
    traj["r_rate"] = traj["r"] * 0.0 + np.gradient(traj["r"].values, traj["time"].values, axis=1)  # any finite rates
    traj["r_rate"][2, 10] = np.nan  # the straight line on the two intervals beside it
    t = traj["time"].values
    grid = np.linspace(0.5 * t[1], t[-1] + 5.0, 157)
    got = series_on_grid(traj, tuple(SERIES), grid)
    dx, dy = earth_velocities(traj)
    rates = {"psi": traj["r"].values, "r": traj["r_rate"].values, "x": dx.values, "y": dy.values}
    i = np.clip(np.searchsorted(t, grid, side="right") - 1, 0, t.size - 2)
    for name, (variable, factor, _, _) in SERIES.items():
        f, d = traj[variable].values * factor, rates[variable] * factor
        expected = hermite(t[i], t[i + 1], f[:, i], f[:, i + 1], d[:, i], d[:, i + 1], grid)
        expected = np.where(grid <= t[-1], expected, np.nan)
        assert np.array_equal(got[name], expected, equal_nan=True), name
    assert np.isnan(got["x_m"][:, grid > t[-1]]).all() and np.isfinite(got["x_m"][:, grid <= t[-1]]).all()
