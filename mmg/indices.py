"""The indices of a trajectory's manoeuvre: :func:`indices` asks the manoeuvre class that
``traj.attrs["manoeuvre"]`` names (:mod:`mmg.manoeuvres`) for them. The ITTC turning and zig-zag
indices themselves, and their definitions, are in :mod:`mmg.ittc` (re-exported here)."""

from __future__ import annotations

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
