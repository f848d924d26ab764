"""Monte Carlo propagation: N random samples of a space through a model, and what their spread says.

The samples are drawn (seeded) and run as a campaign whose chunks are reduced in the workers as they stream
(:class:`uq.campaign.streaming.StreamSeries`): every sample's scalar outputs are kept, the time series only as
running moments and their first samples, so memory stays flat in N. :mod:`uq.statistics` says what the result
holds: distributions, 95 % intervals by the one rule (:mod:`mmg.intervals`), trajectory bands and their
convergence, zig-zag error growth.

Failed samples (diverged, or an index not reached) are counted and reported (``n_failed``, ``failed_share``,
``n_valid`` per output); above ``max_failed`` (a share, default 1 % as for Sobol) the campaign refuses
(:class:`~uq.sobol.failures.TooManyFailures`): statistics of the samples that ran would describe the space
restricted to where the model runs, not the space asked for. The statistics of an output use the samples where
it is finite, never imputed values.
"""

from __future__ import annotations

import json

import numpy as np
import xarray as xr

from mmg.io.datasets import load_ship
from mmg.environment import Environment
from mmg.manoeuvres.base import Manoeuvre
from mmg.ship import Ship
from uq.campaign.campaign import Campaign, CampaignOptions
from uq.campaign.fingerprint import fingerprint
from uq.campaign.results import netcdf_attrs
from uq.campaign.streaming import KEEP_SERIES, StreamSeries
from uq.outputs import MONTECARLO_SERIES, manoeuvre_model
from uq.seeds import check_seed
from uq.sobol.failures import DEFAULT_MAX_FAILED, TooManyFailures, where_failures_lie
from uq.space.model_form import ModelForm, describe_bands, model_form_model
from uq.space.parameter_space import ParameterSpace
from uq.statistics import PERCENTILES, subset_sizes, summarize  # noqa: F401 (subset_sizes, summarize: for users)


def montecarlo_campaign(
    model,
    space: ParameterSpace,
    n: int,
    seed: int,
    *,
    percentiles=PERCENTILES,
    keep_samples: bool = True,
    convergence: bool = True,
    max_failed: float = DEFAULT_MAX_FAILED,
    keep_series: int = KEEP_SERIES,
    options: CampaignOptions = CampaignOptions(),
    name: str = "montecarlo",
    attrs: dict | None = None,
) -> xr.Dataset:
    """``n`` random samples of ``space`` (seeded) through ``model``; the statistics of :func:`uq.statistics.summarize`.

    With ``keep_samples`` the result also holds every sample's outputs (over ``sample``), the time series of the
    first ``keep_series`` samples (over ``series_sample, time``) and the varied coefficients (``coefficients`` over
    ``sample, parameter``). Above ``max_failed`` (a share of the samples) failed samples are refused
    (:class:`~uq.sobol.failures.TooManyFailures`). ``options``: how the campaign runs
    (:class:`uq.campaign.campaign.CampaignOptions`).
    """
    n, seed = int(n), check_seed(seed)
    if n < 2:
        raise ValueError(f"a Monte Carlo needs at least 2 samples, got {n}")
    if not 0 <= max_failed <= 1:
        raise ValueError(f"max_failed is a share of the samples in [0, 1], got {max_failed}")
    inputs = lambda start, stop: space.sample_rows(start, stop, seed)  # noqa: E731 (runs in this process only)
    campaign = Campaign(model, inputs, options, name, n_samples=n, key=fingerprint(model, space.describe(), seed, n),
                        reduce=StreamSeries(n, keep=int(keep_series)))
    samples = campaign.run(manifest={"space": space.describe(), "n": n, "seed": seed})
    counts = _check_failures(samples, space, seed, max_failed, campaign.folder)
    ds = summarize(samples, percentiles, convergence)
    if keep_samples:
        kept = [v for v in samples.data_vars if v != "failed" and samples[v].dims in (("sample",), ("series_sample", "time"))]
        ds = ds.merge(samples[kept])
        values = space.sample_rows(0, n, seed)
        ds["coefficients"] = (("sample", "parameter"), np.stack([values.column(p) for p in space.names], axis=1),
                              {"long_name": "varied coefficients of each sample"})
        ds = ds.assign_coords(parameter=list(space.names))
    ds.attrs = netcdf_attrs({
        "Conventions": "CF-1.8",
        "title": "Monte Carlo propagation",
        "N": n,
        "seed": seed,
        **counts,
        "max_failed": max_failed,
        "failure_handling": "failed samples are counted; each output's statistics use the samples where it is finite (n_valid)",
        "sampling": "independent random draws (numpy PCG64, seeded); ensembles: members drawn with replacement",
        "space_kind": space.kind,
        "space_description": space.description,
        "space": space.describe(),
        **{k: v for k, v in ds.attrs.items() if k == "band_samples"},
        **(attrs or {}),
    })
    return ds


def _check_failures(samples: xr.Dataset, space: ParameterSpace, seed: int, max_failed: float, folder) -> dict:
    """The failure counts; :class:`TooManyFailures` above ``max_failed``, saying where the failures lie."""
    failed = samples["failed"].values
    n, k = failed.size, int(failed.sum())
    diverged = int(samples["diverged"].values.sum()) if "diverged" in samples else 0
    reasons = json.loads(samples.attrs.get("diverged_reasons", "{}"))
    if k > max_failed * n:
        values = space.sample_rows(0, n, seed)
        ranks = np.argsort(np.argsort(values.values[:, [values.names.index(p) for p in space.names]], axis=0), axis=0)
        where = where_failures_lie((ranks + 0.5) / n, failed, list(space.names))
        why = ": " + ", ".join(f"{r} {c}" for r, c in reasons.items()) if reasons else ""
        raise TooManyFailures(
            f"{k} of {n} samples failed ({100 * k / n:.3g} %: {diverged} diverged{why}; "
            f"{k - diverged} did not reach an index), more than the {100 * max_failed:.3g} % a Monte Carlo accepts{where}: "
            f"its statistics would describe only where the model runs. Narrow the space (a smaller --spread, or fix the "
            f"coefficients that drive the failures) or accept more failed samples (--max-failed)", folder)
    return {"n_failed": k, "n_diverged": diverged, "failed_share": k / n, "diverged_reasons": reasons}


def run_montecarlo(
    ship: Ship | str,
    manoeuvre: Manoeuvre,
    space: ParameterSpace,
    n: int,
    seed: int,
    *,
    outputs: tuple[str, ...] | None = None,
    series: tuple[str, ...] | None = MONTECARLO_SERIES,
    n_times: int = 200,
    percentiles=PERCENTILES,
    keep_samples: bool = True,
    max_failed: float = DEFAULT_MAX_FAILED,
    options: CampaignOptions = CampaignOptions(),
    environment: Environment = Environment(),
    model_form: ModelForm | None = None,
) -> xr.Dataset:
    """Monte Carlo of a manoeuvre's outputs (:mod:`uq.outputs`) over ``space``, for ``ship`` in ``environment``:
    index distributions, trajectory bands of x, y, psi, r on ``n_times`` points, their convergence with N,
    and (zig-zag) the growth of the spread along the run; ``max_failed`` as in :func:`montecarlo_campaign`. A space
    with model-form terms (:mod:`uq.space.model_form`) adds them to their outputs (``<output>_parameter`` keeps the
    simulated value); ``band_contents`` says what each output's band holds (``model_form``: the model form the space
    was built with)."""
    ship = load_ship(ship) if isinstance(ship, str) else ship
    options.start_early()  # the pool's forkserver imports while the nominal run sets the time grid
    model = model_form_model(manoeuvre_model(ship, manoeuvre, outputs, series, n_times, environment=environment), space)
    ds = montecarlo_campaign(model, space, n, seed, percentiles=percentiles, keep_samples=keep_samples,
                             max_failed=max_failed, options=options, name=f"montecarlo-{manoeuvre.key}",
                             attrs=model.describe())
    return describe_bands(ds, space, model_form)
