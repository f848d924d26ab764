"""What a Monte Carlo's samples say: the statistics of :func:`summarize`, from a campaign's streamed samples
(:class:`uq.campaign.streaming.StreamSeries`) or from a plain Dataset of per-sample outputs.

For each scalar output: mean, standard deviation and variance with their standard errors, the percentiles of its
distribution, and its 95 % interval by the one rule (:mod:`mmg.intervals`: the 2.5 to 97.5 percentiles from 40
valid samples on; below that NaN, with ``interval_95_kind`` "range" and the samples' range in ``sample_min`` and
``sample_max``), and how the interval's width converges with N. For each time series (heading, yaw rate,
position): percentile bands over samples at every time (from its first ``kept_series_samples`` samples: all of
them up to :data:`~uq.campaign.streaming.KEEP_SERIES`), mean and variance against time (over every sample), and
the 95 % band's mean width against N. For a zig-zag, the spread of each overshoot and reversal time in turn.

The statistics of an output use the samples where it is finite (``n_valid``), never imputed values.
"""

from __future__ import annotations

import json
import math
import re
import warnings
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import xarray as xr

from uq.campaign.streaming import StreamSeries
from uq.campaign.workers import available_cores
from mmg.intervals import MIN_SAMPLES_95, percentile_interval

PERCENTILES = (2.5, 5.0, 25.0, 50.0, 75.0, 95.0, 97.5)
_EVENT = re.compile(r"^(overshoot|reversal)_(\d+)_(deg|time_s)$")
_BOOKKEEPING = ("diverged", "failed")


def subset_sizes(n: int, smallest: int = 64) -> np.ndarray:
    """Powers of 2 from ``smallest`` (the first at or above the 40 samples of a 95 % interval) up to ``n``, and
    ``n`` itself: the N of the convergence study."""
    sizes = [m for m in (2**k for k in range(int(math.log2(smallest)), int(math.log2(max(n, 1))) + 1)) if m < n]
    return np.array(sizes + [n], dtype=int)


def row_percentiles(x: np.ndarray, q) -> np.ndarray:
    """``np.nanpercentile(x, q, axis=1)`` (linear), vectorised over the rows: ``(len(q), rows)``. Rows without NaN
    go through ``np.percentile`` (a partition), the others through a sort."""
    x = np.asarray(x, dtype=float)
    q = np.asarray(q, dtype=float)
    out = np.full((q.size, x.shape[0]), np.nan)
    gaps = np.isnan(x).any(axis=1)
    if x.shape[1] and not gaps.all():
        out[:, ~gaps] = np.percentile(x[~gaps] if gaps.any() else x, q, axis=1)
    if gaps.any():
        s = np.sort(x[gaps], axis=1)  # NaN last
        n = (~np.isnan(s)).sum(axis=1)
        pos = np.maximum(n - 1, 0)[:, None] * (q[None, :] / 100.0)
        low = np.floor(pos).astype(int)
        frac = pos - low
        a = np.take_along_axis(s, low, axis=1)
        b = np.take_along_axis(s, np.minimum(low + 1, np.maximum(n - 1, 0)[:, None]), axis=1)
        with np.errstate(invalid="ignore"):
            values = np.where(frac >= 0.5, b - (b - a) * (1 - frac), a + (b - a) * frac)  # numpy's lerp
        out[:, gaps] = np.where(n[:, None] > 0, values, np.nan).T
    return out


def _variance_se(x: np.ndarray) -> float:
    """Standard error of the sample variance, sqrt((m4 - (n-3)/(n-1) s^4) / n) (any distribution)."""
    n = x.size
    if n < 4:
        return math.nan
    s2 = x.var(ddof=1)
    m4 = np.mean((x - x.mean()) ** 4)
    return math.sqrt(max(m4 - (n - 3) / (n - 1) * s2**2, 0.0) / n)


def _streamed(samples: xr.Dataset) -> xr.Dataset:
    """``samples`` as a streamed campaign gives them (plain per-sample outputs are reduced here, as one chunk)."""
    if "series" in samples.attrs:
        return samples
    reduction = StreamSeries(samples.sizes["sample"])
    accumulator = reduction.accumulator(samples.sizes["sample"])
    accumulator.add(0, reduction(samples.transpose("sample", ...), 0))
    return accumulator.result()


def summarize(samples: xr.Dataset, percentiles=PERCENTILES, convergence: bool = True) -> xr.Dataset:
    """Statistics of a Monte Carlo's per-sample outputs (see the module docstring)."""
    samples = _streamed(samples)
    percentiles = np.asarray(percentiles, dtype=float)
    scalar = [v for v in samples.data_vars if v not in _BOOKKEEPING and samples[v].dims == ("sample",)]
    series = json.loads(samples.attrs["series"])
    sizes = subset_sizes(samples.sizes["sample"]) if convergence else None
    ds = xr.Dataset(coords={"percentile": ("percentile", percentiles, {"units": "%"})})
    if convergence:
        ds = ds.assign_coords(n_subset=("n_subset", sizes, {"long_name": "first n samples used"}))
    if scalar:
        ds = _scalar_statistics(ds, samples, scalar, percentiles, sizes)
        ds = ds.merge(_event_spread(samples, scalar))
    if series:
        ds = _series_statistics(ds, samples, series, percentiles, sizes)
        ds.attrs["band_samples"] = int(samples.attrs["kept_series_samples"])
    return ds


def _width_95(x: np.ndarray) -> float:
    iv = percentile_interval(x)
    return iv.upper - iv.lower if iv.is_interval else np.nan


def _scalar_statistics(ds: xr.Dataset, samples: xr.Dataset, scalar: list[str], percentiles: np.ndarray,
                       sizes: np.ndarray | None) -> xr.Dataset:
    """Per scalar output over its finite samples: moments and their standard errors, percentiles, the 95 %
    interval by the one rule and (``sizes``: the convergence study's N) its width from the first N samples."""
    stats = {k: [] for k in ("mean", "std", "variance", "mean_se", "variance_se", "n_valid", "low", "high", "kind",
                             "min", "max")}
    quantiles, widths = [], []
    for v in scalar:
        x = samples[v].values.astype(float)
        x_ok = x[np.isfinite(x)]
        m = x_ok.size
        iv = percentile_interval(x_ok)
        for key, value in (("n_valid", m), ("mean", x_ok.mean() if m else np.nan),
                           ("std", x_ok.std(ddof=1) if m > 1 else np.nan), ("variance", x_ok.var(ddof=1) if m > 1 else np.nan),
                           ("mean_se", x_ok.std(ddof=1) / math.sqrt(m) if m > 1 else np.nan),
                           ("variance_se", _variance_se(x_ok)), ("kind", iv.kind),
                           ("low", iv.lower if iv.is_interval else np.nan), ("high", iv.upper if iv.is_interval else np.nan),
                           ("min", x_ok.min() if m else np.nan), ("max", x_ok.max() if m else np.nan)):
            stats[key].append(value)
        quantiles.append(np.percentile(x_ok, percentiles) if m else np.full(percentiles.size, np.nan))
        if sizes is not None:
            widths.append([_width_95(x[:k]) for k in sizes])
    ds = ds.assign_coords(output=scalar)
    ds["output_units"] = ("output", [samples[v].attrs.get("units", "") for v in scalar])
    over = {"long_name": "over the valid samples"}
    for key in ("mean", "std", "variance"):
        ds[key] = ("output", np.array(stats[key]), over)
    ds["mean_se"] = ("output", np.array(stats["mean_se"]), {"long_name": "standard error of the mean, std / sqrt(n_valid)"})
    ds["variance_se"] = ("output", np.array(stats["variance_se"]), {"long_name": "standard error of the variance"})
    ds["n_valid"] = ("output", np.array(stats["n_valid"]), {"long_name": "samples where the output is finite"})
    ds["quantile"] = (("output", "percentile"), np.array(quantiles), {"long_name": "percentiles of the output's distribution"})
    rule = f"NaN with fewer than {MIN_SAMPLES_95} valid samples (interval_95_kind 'range': see sample_min, sample_max)"
    ds["interval_95_low"] = ("output", np.array(stats["low"]), {"long_name": f"2.5 percentile; {rule}"})
    ds["interval_95_high"] = ("output", np.array(stats["high"]), {"long_name": f"97.5 percentile; {rule}"})
    ds["interval_95_kind"] = ("output", np.array(stats["kind"], dtype=object),
                              {"long_name": "'interval' (95 %), 'range' (too few samples for one) or 'none' (no valid sample)"})
    ds["sample_min"] = ("output", np.array(stats["min"]), {"long_name": "smallest valid sample"})
    ds["sample_max"] = ("output", np.array(stats["max"]), {"long_name": "largest valid sample"})
    if sizes is not None:
        ds["interval_width_95"] = (("output", "n_subset"), np.array(widths),
                                   {"long_name": f"width of the 95 % interval from the first n samples (NaN below {MIN_SAMPLES_95} valid)"})
    return ds


def _series_statistics(ds: xr.Dataset, samples: xr.Dataset, series: list[str], percentiles: np.ndarray,
                       sizes: np.ndarray | None) -> xr.Dataset:
    """Per time series: percentile bands over the kept samples at each time, mean and variance against time over
    every sample, and (``sizes``) the 95 % band's mean width from the first N kept samples."""
    def percentiles_of(v):  # numpy's partitions release the GIL: the series side by side on threads
        kept = np.ascontiguousarray(samples[v].values.T)  # (time, sample): each time's samples contiguous
        band = row_percentiles(kept, percentiles)
        q = [float(p) for p in percentiles]
        whole = (band[q.index(2.5)], band[q.index(97.5)]) if 2.5 in q and 97.5 in q else None  # the same numbers
        if sizes is None:
            return band, None
        return band, [_band_width(kept[:, :k], whole if k == kept.shape[1] else None) if k <= kept.shape[1] else np.nan
                      for k in sizes]

    with ThreadPoolExecutor(max(1, min(len(series), available_cores()))) as threads:
        results = list(threads.map(percentiles_of, series))
    bands = [band for band, _ in results]
    widths = [width for _, width in results]
    means, variances, valid = [], [], []
    for v in series:
        count, m2 = samples[f"{v}_count"].values, samples[f"{v}_m2"].values
        valid.append(count.astype(int))
        means.append(samples[f"{v}_mean"].values)
        with np.errstate(invalid="ignore", divide="ignore"):
            variances.append(np.where(count > 1, m2 / (count - 1), np.nan))
    ds = ds.assign_coords(series=series, time=samples["time"])
    ds["series_units"] = ("series", [samples[v].attrs.get("units", "") for v in series])
    n_band = samples[series[0]].shape[0]
    ds["band"] = (("series", "percentile", "time"), np.array(bands),
                  {"long_name": f"percentiles over samples at each time (the first {n_band} samples)"})
    ds["series_mean"] = (("series", "time"), np.array(means), {"long_name": "mean over the valid samples at each time"})
    ds["series_variance"] = (("series", "time"), np.array(variances), {"long_name": "variance over samples at each time"})
    ds["n_valid_series"] = (("series", "time"), np.array(valid), {"long_name": "samples with a finite value"})
    if sizes is not None:
        ds["band_width_95"] = (("series", "n_subset"), np.array(widths),
                               {"long_name": f"mean over time of the 95 % band's width, from the first n samples (NaN "
                                             f"beyond the {n_band} kept, or below {MIN_SAMPLES_95} valid)"})
    return ds


def _band_width(x: np.ndarray, band=None) -> float:
    """Mean over time of the 95 % band's width of ``x`` (time, sample); NaN at times with fewer than 40 valid.
    ``band``: its 2.5 and 97.5 percentiles where they are known."""
    low, high = row_percentiles(x, [2.5, 97.5]) if band is None else band
    enough = (~np.isnan(x)).sum(axis=1) >= MIN_SAMPLES_95
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # a time where every sample diverged
        return float(np.nanmean(np.where(enough, high - low, np.nan)))


def _event_spread(samples: xr.Dataset, scalar: list[str]) -> xr.Dataset:
    """Standard deviation of each zig-zag event output in turn: over ``overshoot`` and ``reversal``."""
    found: dict[tuple[str, str], dict[int, float]] = {}
    for v in scalar:
        match = _EVENT.match(v)
        if match:
            x = samples[v].values.astype(float)
            x = x[np.isfinite(x)]
            found.setdefault((match[1], match[3]), {})[int(match[2])] = x.std(ddof=1) if x.size > 1 else np.nan
    out = xr.Dataset()
    names = {("overshoot", "deg"): ("overshoot_std_deg", "degree", "std of the overshoot angle"),
             ("overshoot", "time_s"): ("overshoot_time_std_s", "s", "std of the time of the heading extreme"),
             ("reversal", "time_s"): ("reversal_time_std_s", "s", "std of the rudder reversal time")}
    for (event, unit), values in found.items():
        name, units, long_name = names[(event, unit)]
        ks = sorted(values)
        out = out.assign_coords({event: ks}) if event not in out.coords else out
        out[name] = (event, [values[k] for k in ks], {"units": units, "long_name": long_name})
    return out
