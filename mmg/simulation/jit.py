"""The small loops beside the simulation kernel, compiled by Numba where it is installed: the events' root
(:func:`mmg.simulation.integrate.hermite_root`) and the campaign series' interpolation (:mod:`uq.outputs`).

Importing this module imports no Numba; :func:`compiled` does, on its first call.
"""

from __future__ import annotations


def compiled(fn):
    """``fn`` compiled by Numba (nopython, without the GIL, numpy's error model: each term rounds as numpy's would) and
    cached with the simulation kernel (:data:`mmg.simulation.numba_kernels.CACHE_DIR`); None without Numba. For the
    small loops beside the kernel: the events' root, the campaign series' interpolation."""
    try:
        import numba

        from mmg.simulation.numba_kernels import CACHE_DIR, caching_in
    except ImportError:
        return None
    with caching_in(CACHE_DIR):
        return numba.njit(cache=CACHE_DIR is not None, nogil=True, error_model="numpy")(fn)
