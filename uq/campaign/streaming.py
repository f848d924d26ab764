"""How a campaign's chunks become its result: concatenated over ``sample`` (:class:`Concatenate`, the default; a
Sobol analysis needs every row), or reduced as they stream (:class:`StreamSeries`, Monte Carlo), keeping only
what the result reports.

Streamed, a chunk is reduced in its worker (``reduce(outputs, start)``) and the main process adds the chunks in
sample order (one that finishes early waits for those before it), so every sum runs in the same order whatever
the chunk size, the number of workers or a resume: the result is bitwise the same. Of the outputs,

- the per-sample ones (over ``sample``) are all kept, so intervals and percentiles stay exact, with a per-sample
  ``failed`` flag (diverged, or any output not finite) and the count of each divergence reason;
- a time series (over ``sample, time``) keeps its first ``keep`` samples (for percentile bands and single tracks),
  and for all samples its count, mean and sum of squared deviations at each time. These are taken in blocks of
  ``block`` samples numbered from the campaign's first sample (each block's moments in two passes over its rows),
  the blocks combined in order (Chan, Golub & LeVeque 1979); a block cut by a chunk's edge travels as its rows
  and is completed in the main process by the same function.

Memory then grows with ``n`` only by the per-sample outputs (8 bytes each), not by the series.
"""

from __future__ import annotations

import json
from collections import Counter
from dataclasses import dataclass

import numpy as np
import xarray as xr

from uq.campaign.results import failed_samples

BLOCK = 256
"""Samples per block of the series moments, counted from the campaign's first sample."""

KEEP_SERIES = 16384
"""Samples whose time series a streamed campaign keeps whole (its first ones): bands and tracks come from them."""


def block_moments(x: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Count, mean and sum of squared deviations of the finite values of ``x`` (rows, time) at each time."""
    x = np.ascontiguousarray(x, dtype=float)
    ok = np.isfinite(x)
    count = ok.sum(axis=0).astype(float)
    with np.errstate(invalid="ignore", divide="ignore"):
        mean = np.where(ok, x, 0.0).sum(axis=0) / count
        deviation = np.where(ok, x - mean, 0.0)
    return count, np.where(count > 0, mean, np.nan), (deviation * deviation).sum(axis=0)


def combine_moments(a, b):
    """The moments of two disjoint sets from theirs (Chan, Golub & LeVeque 1979); ``a`` may be None."""
    if a is None:
        return b
    (na, ma, qa), (nb, mb, qb) = a, b
    n = na + nb
    with np.errstate(invalid="ignore", divide="ignore"):
        delta = mb - ma
        mean = np.where(na == 0, mb, np.where(nb == 0, ma, ma + delta * (nb / n)))
        m2 = np.where(na == 0, qb, np.where(nb == 0, qa, qa + qb + delta * delta * (na * nb / n)))
    return n, mean, m2


def _series_names(ds: xr.Dataset) -> list[str]:
    names = []
    for name, v in ds.data_vars.items():
        if v.dims == ("sample",) or name == "diverged_reason":
            continue
        if v.dims != ("sample", "time"):
            raise ValueError(f"a streamed campaign reduces outputs over (sample) or (sample, time); {name!r} is over {v.dims}")
        names.append(name)
    return names


class Concatenate:
    """The default combination: every chunk kept, concatenated over ``sample`` in order at the end."""

    reduce = None

    def accumulator(self, n_samples: int):
        return _Concatenation(n_samples)

    def held_bytes(self, outputs: xr.Dataset, n_samples: int) -> float:
        """Bytes the result holds for ``n_samples``, from one chunk's outputs."""
        return outputs.nbytes / max(outputs.sizes["sample"], 1) * n_samples


class _Concatenation:
    def __init__(self, n_samples: int):
        self.n_samples, self.chunks = n_samples, []

    def add(self, start: int, ds: xr.Dataset) -> None:
        self.chunks.append(ds)

    def result(self) -> xr.Dataset:
        out = xr.concat(self.chunks, dim="sample", data_vars="all", coords="minimal", compat="override", join="exact",
                        combine_attrs="override")
        return out.assign_coords(sample=np.arange(self.n_samples))


@dataclass(frozen=True)
class StreamSeries:
    """Reduce each chunk in its worker and stream the reductions (module docstring); ``n_samples``: the campaign's."""

    n_samples: int
    keep: int = KEEP_SERIES
    block: int = BLOCK

    def __post_init__(self):
        if self.keep < 0 or self.block < 1:
            raise ValueError(f"keep must be >= 0 and block >= 1, got keep={self.keep}, block={self.block}")

    def _block_end(self, b):
        return np.minimum((np.asarray(b) + 1) * self.block, self.n_samples)

    def __call__(self, ds: xr.Dataset, start: int) -> xr.Dataset:
        """A chunk's outputs (rows ``start`` ...) reduced: runs in the worker."""
        n = ds.sizes["sample"]
        rows = start + np.arange(n)
        block = rows // self.block
        whole = (block * self.block >= start) & (self._block_end(block) <= start + n)  # blocks inside the chunk
        full = np.unique(block[whole])
        series = _series_names(ds)
        data = {v: ds[v].variable for v in ds.data_vars if ds[v].dims == ("sample",) and v != "diverged_reason"}
        data["failed"] = xr.Variable("sample", failed_samples(ds), {"long_name": "diverged, or an output not finite"})
        reasons = Counter(str(r) for r in ds["diverged_reason"].values if str(r)) if "diverged_reason" in ds else {}
        attrs = {**ds.attrs, "series": json.dumps(series), "diverged_reasons": json.dumps(dict(sorted(reasons.items())))}
        kept = rows < self.keep
        for name in series:
            x, var_attrs = ds[name].transpose("sample", "time").values, ds[name].attrs
            if kept.any():
                data[f"{name}__kept"] = xr.Variable(("kept_sample", "time"), x[kept], var_attrs)
            if (~whole).any():
                data[f"{name}__edge"] = xr.Variable(("edge_sample", "time"), x[~whole], var_attrs)
            if full.size:
                moments = [block_moments(x[(b * self.block - start):(self._block_end(b) - start)]) for b in full]
                for k, part in enumerate(("count", "mean", "m2")):
                    data[f"{name}__{part}"] = xr.Variable(("block", "time"), np.array([m[k] for m in moments]), var_attrs)
        coords = {"kept_sample": rows[kept], "edge_sample": rows[~whole], "block": full}
        if "sample" in ds.coords:
            coords["sample"] = ds["sample"].variable
        if series:
            coords["time"] = ds["time"].variable
        dims = {d for v in data.values() for d in v.dims}
        return xr.Dataset(data, coords={k: v for k, v in coords.items() if k in dims}, attrs=attrs)

    def accumulator(self, n_samples: int):
        if n_samples != self.n_samples:
            raise ValueError(f"this reduction is for {self.n_samples} samples, not {n_samples}")
        return _Stream(self)

    def held_bytes(self, outputs: xr.Dataset, n_samples: int) -> float:
        """Bytes the result holds for ``n_samples``, from one chunk's unreduced outputs."""
        per_sample = sum(v.dtype.itemsize for v in outputs.data_vars.values() if v.dims == ("sample",)) + 1 + 8  # failed, sample
        times = sum(outputs[s].sizes["time"] for s in _series_names(outputs))
        return n_samples * per_sample + (min(n_samples, self.keep) + 3) * times * 8.0


class _Stream:
    """The main process's side of :class:`StreamSeries`: chunks added in sample order."""

    def __init__(self, reduction: StreamSeries):
        self.r = reduction
        self.per_sample: dict[str, list] = {}
        self.kept: dict[str, list] = {}
        self.moments: dict[str, tuple | None] = {}
        self.partial: dict[str, list] = {}  # rows of the block cut by the last chunk's edge
        self.reasons: Counter = Counter()
        self.attrs: dict = {}
        self.var_attrs: dict[str, dict] = {}
        self.series: list[str] = []
        self.time = None
        self.next_row = 0

    def add(self, start: int, ds: xr.Dataset) -> None:
        if start != self.next_row:
            raise RuntimeError(f"chunks must be added in sample order: expected row {self.next_row}, got {start}")
        self.next_row = start + ds.sizes["sample"]
        if start == 0:
            self.series = json.loads(ds.attrs.get("series", "[]"))
            self.attrs = {k: v for k, v in ds.attrs.items() if k not in ("series", "diverged_reasons", "chunk_key")}
            self.var_attrs = {name: dict(v.attrs) for name, v in ds.data_vars.items()}
            self.time = ds["time"] if self.series else None
        self.reasons.update(json.loads(ds.attrs.get("diverged_reasons", "{}")))
        for name, v in ds.data_vars.items():
            if v.dims == ("sample",):
                self.per_sample.setdefault(name, []).append(v.values)
        for name in self.series:
            self._add_series(name, ds)

    def _add_series(self, name: str, ds: xr.Dataset) -> None:
        if f"{name}__kept" in ds:
            self.kept.setdefault(name, []).append(ds[f"{name}__kept"].values)
        items = []  # (block, kind, payload) in block order
        if f"{name}__edge" in ds:
            edge, rows = ds[f"{name}__edge"].values, ds["edge_sample"].values
            for b in np.unique(rows // self.r.block):
                items.append((int(b), 0, (edge[rows // self.r.block == b], rows[rows // self.r.block == b])))
        if f"{name}__count" in ds:
            parts = [ds[f"{name}__{p}"].values for p in ("count", "mean", "m2")]
            for k, b in enumerate(ds["block"].values):
                items.append((int(b), 1, tuple(part[k] for part in parts)))
        for b, kind, payload in sorted(items, key=lambda item: item[:2]):
            if kind == 1:
                self.moments[name] = combine_moments(self.moments.get(name), payload)
                continue
            part = self.partial.setdefault(name, [])
            part.append(payload[0])
            if payload[1][-1] + 1 == self.r._block_end(b):
                self.moments[name] = combine_moments(self.moments.get(name), block_moments(np.concatenate(part)))
                self.partial[name] = []

    def result(self) -> xr.Dataset:
        """Per-sample outputs over ``sample``; each series' kept samples over ``series_sample, time`` and its
        moments as ``NAME_count``, ``NAME_mean``, ``NAME_m2`` over ``time``; ``diverged_reasons`` counted."""
        out = xr.Dataset({name: ("sample", np.concatenate(parts), self.var_attrs.get(name, {}))
                          for name, parts in self.per_sample.items()}, coords={"sample": np.arange(self.r.n_samples)})
        if self.series:
            kept = int(min(self.r.n_samples, self.r.keep))
            out = out.assign_coords(time=self.time, series_sample=("series_sample", np.arange(kept),
                                                                   {"long_name": "the first samples, whose time series are kept"}))
        for name in self.series:
            if self.partial.get(name):
                raise RuntimeError(f"the series {name} ended inside a block: the campaign's chunks were not all added")
            count, mean, m2 = self.moments[name]
            attrs = next((a for k, a in self.var_attrs.items() if k.startswith(f"{name}__")), {})
            kept = self.kept.get(name) or [np.empty((0, out.sizes["time"]))]
            out[name] = (("series_sample", "time"), np.concatenate(kept), attrs)
            out[f"{name}_count"], out[f"{name}_mean"], out[f"{name}_m2"] = ("time", count), ("time", mean), ("time", m2)
        out.attrs = {**self.attrs, "series": json.dumps(self.series), "diverged_reasons": json.dumps(dict(self.reasons)),
                     "kept_series_samples": int(min(self.r.n_samples, self.r.keep))}
        return out
