"""Imported by the local pool's forkserver (:data:`uq.campaign.workers.PRELOAD`): what every worker would otherwise
do on its first chunk, done there once, so that each worker forked from it starts with it done:

- the simulation kernel and the series' interpolation loaded (from Numba's cache, or compiled where there is none:
  once, not in every worker);
- xarray's check for duck arrays, which imports ``dask.array`` (a third of a second) on a process's first Variable.

A failure here only leaves each worker to do it itself, as it would anyway."""

try:
    import xarray

    xarray.Variable("sample", [0.0])
    from mmg.simulation.numba_backend import load_kernel, numba_available

    if numba_available():
        from uq.outputs import load_series_kernel

        load_kernel("block")
        load_series_kernel()
except Exception:  # noqa: BLE001 (a forkserver that dies on a preload starts no pool: the workers do it instead)
    pass
