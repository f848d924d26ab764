"""Imported by the local pool's forkserver (:func:`uq.campaign.workers.pool_context`): the simulation kernel loaded
there once (from Numba's cache, or compiled where there is none), so that every worker forked from it has it
instead of loading it, or compiling it, on its own. Nothing without Numba; a failure here only leaves each worker
to load the kernel itself, as it would anyway."""

try:
    from mmg.simulation.numba_backend import load_kernel, numba_available

    if numba_available():
        load_kernel("block")
except Exception:  # noqa: BLE001 (a forkserver that dies on a preload starts no pool: the workers load it instead)
    pass
