"""The indices of a trajectory's manoeuvre: :func:`indices` asks the manoeuvre class that
``traj.attrs["manoeuvre"]`` names (:mod:`mmg.manoeuvres`) for them. The ITTC turning and zig-zag
indices themselves, and their definitions, are in :mod:`mmg.ittc` (re-exported here)."""

from __future__ import annotations

import numpy as np
import xarray as xr

from mmg.ittc import (  # noqa: F401 (the names users import from here)
    STEADY_RUN_DEG, STEADY_YAW_RATE_CHANGE, approach_speed, execute_time, own_points, pullout_indices, spiral_indices,
    turning_indices, zigzag_indices,
)
from mmg.registry import registry


def indices(traj: xr.Dataset, **options) -> xr.Dataset:
    """The indices of a trajectory's manoeuvre (``attrs['manoeuvre']``), from its class's ``indices``."""
    manoeuvre = traj.attrs.get("manoeuvre")
    accepted = {key: cls for key, cls in registry().items() if cls.indices is not None}
    if manoeuvre not in accepted:
        raise ValueError(
            f"no indices for manoeuvre {manoeuvre!r} (attrs['manoeuvre']); accepted: {', '.join(map(repr, accepted))}"
        )
    return accepted[manoeuvre].indices(traj, **options)


def index_column(ix: xr.Dataset, name: str) -> tuple[np.ndarray, str, str]:
    """One index over ``sample`` (values, units, long name): a variable of the indices Dataset, or number k of a
    variable ``{dim}_{rest}`` over ``(sample, dim)`` for ``{dim}_{k}_{rest}`` (``overshoot_2_deg`` from
    ``overshoot_deg``; NaN for a run with fewer)."""
    if name in ix:
        da = ix[name]
        return np.asarray(da.values, dtype=float), da.attrs.get("units", ""), da.attrs.get("long_name", name)
    dim, k, rest = name.split("_", 2)
    da = ix[f"{dim}_{rest}"]
    values = da.sel({dim: int(k)}).values if int(k) in da[dim].values else np.full(ix.sizes["sample"], np.nan)
    return np.asarray(values, dtype=float), da.attrs.get("units", ""), f"{da.attrs.get('long_name', da.name)} (number {k})"


def index_columns(ix: xr.Dataset, names) -> np.ndarray:
    """``(sample, name)`` values of the named indices (:func:`index_column`)."""
    return np.stack([index_column(ix, n)[0] for n in names], axis=1)

