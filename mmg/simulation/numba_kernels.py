"""The MMG right-hand side and its RK4 step compiled with Numba, one sample per iteration (optional).

Imported by :mod:`mmg.simulation.backends` only when Numba is installed, and importing nothing of it. Nothing here restates the model:
the force functions of :mod:`mmg.model.forces` and the equations of motion of :mod:`mmg.model.dynamics` are
compiled as they are written (``register_jitable``), with ``c`` a record of one sample's
coefficients and ``p`` a :class:`mmg.model.dynamics.ShipConstants` tuple; :func:`mmg.model.forces.select`
becomes a branch.

Compiled code is cached on disk. Numba checks a cache only against the file a kernel is defined
in, while the model lives in other files, so the cache folder is named by a hash of the source
of every file compiled here: editing the model can never run a stale kernel. The folder is
``$MMG_UQ_CACHE_DIR/numba/<hash>`` (default ``~/.cache/mmg-uq``); where it cannot be written, the
kernels are compiled afresh in each process (a few seconds).
"""

from __future__ import annotations

import hashlib
import inspect
import os
import tempfile
from contextlib import contextmanager

import numba
import numpy as np
from numba.extending import overload, register_jitable

from mmg import coefficients
from mmg.model import branch, dynamics, engine, forces, four_quadrant, low_speed, rudder, wind
from mmg.model.dynamics import KERNEL_COLUMNS, MODEL_FUNCTIONS, BodyTerms, kernel_columns
from mmg.model.engine import ENGINE_FUNCTIONS, stage_revolutions
from mmg.model.rudder import RUDDER_FUNCTIONS, stage_angles

# one sample's coefficients and environment terms as a record: field order fixed, so one compiled signature serves
# all sets
COEFFICIENT_DTYPE = np.dtype([(name, np.float64) for name in KERNEL_COLUMNS])


@overload(forces.select)
def _select_scalar(condition, if_true, if_false):
    def impl(condition, if_true, if_false):
        return if_true if condition else if_false

    return impl


for _fn in MODEL_FUNCTIONS + RUDDER_FUNCTIONS + ENGINE_FUNCTIONS:
    if _fn is not forces.select:
        register_jitable(_fn)


def _source_hash() -> str:
    modules = (forces, branch, four_quadrant, low_speed, dynamics, coefficients, rudder, engine, wind,
               inspect.getmodule(_source_hash))
    text = "".join(inspect.getsource(m) for m in modules)
    # and the block kernel's own source (it imports this module, so it is read, not imported): a changed kernel
    # gets a folder of its own rather than resting on Numba's check of each entry
    with open(os.path.join(os.path.dirname(os.path.abspath(__file__)), "numba_block.py"), encoding="utf-8") as f:
        text += f.read()
    return hashlib.sha256((text + numba.__version__ + np.__version__).encode()).hexdigest()[:16]


def _cache_root() -> str | None:
    base = os.environ.get("MMG_UQ_CACHE_DIR") or os.path.join(
        os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache"), "mmg-uq")
    path = os.path.join(base, "numba", _source_hash())
    try:
        os.makedirs(path, exist_ok=True)
        with tempfile.TemporaryFile(dir=path):
            pass
    except OSError:
        return None  # not writable: compile in every process instead of caching next to the source
    return path


@contextmanager
def caching_in(path):
    # Numba picks a cache's folder when a function is decorated, from numba.config.CACHE_DIR
    saved = numba.config.CACHE_DIR
    numba.config.CACHE_DIR = path or saved
    try:
        yield
    finally:
        numba.config.CACHE_DIR = saved


CACHE_DIR = _cache_root()
"""The folder the kernels are cached in (None: not writable, compiled in each process)."""

with caching_in(CACHE_DIR):
    jit = numba.njit(cache=CACHE_DIR is not None)

    @jit
    def sample_derivatives(u, v, r, psi, delta, n_P, p, w, c, body, extended):
        """d(u, v, r, x, y, psi)/dt of one sample (:func:`mmg.model.dynamics.state_derivatives` with the MMG forces;
        :func:`mmg.model.dynamics.environment_derivatives` where the environment acts, ``w.active``) and whether its
        state is in the MMG standard's regime (:func:`mmg.model.forces.force_terms`)."""
        X, Y, N, standard = forces.flagged_force_totals(u, v, r, delta, n_P, p, c, extended)
        if w.active > 0.0:
            return dynamics.environment_derivatives(u, v, r, psi, X, Y, N, body, w, c), standard
        return dynamics.state_derivatives(u, v, r, psi, X, Y, N, body), standard

    @jit
    def _advance(y, h, k):
        return (y[0] + h * k[0], y[1] + h * k[1], y[2] + h * k[2],
                y[3] + h * k[3], y[4] + h * k[4], y[5] + h * k[5])

    @jit
    def _rk4_sum(k1, k2, k3, k4):
        return (k1[0] + 2.0 * (k2[0] + k3[0]) + k4[0], k1[1] + 2.0 * (k2[1] + k3[1]) + k4[1],
                k1[2] + 2.0 * (k2[2] + k3[2]) + k4[2], k1[3] + 2.0 * (k2[3] + k3[3]) + k4[3],
                k1[4] + 2.0 * (k2[4] + k3[4]) + k4[4], k1[5] + 2.0 * (k2[5] + k3[5]) + k4[5])

    @jit
    def rk4_sample_step(y, dt, delta_start, delta_mid, delta_end, n_start, n_mid, n_end, p, w, c, body, extended):
        """One RK4 step of one sample, state ``y`` a 6-tuple, rudder angles and revolutions at the stage times;
        the same sums as :func:`mmg.simulation.integrate.rk4_step`; and whether every stage was in the MMG
        standard's regime."""
        k1, s1 = sample_derivatives(y[0], y[1], y[2], y[5], delta_start, n_start, p, w, c, body, extended)
        y2 = _advance(y, 0.5 * dt, k1)
        k2, s2 = sample_derivatives(y2[0], y2[1], y2[2], y2[5], delta_mid, n_mid, p, w, c, body, extended)
        y3 = _advance(y, 0.5 * dt, k2)
        k3, s3 = sample_derivatives(y3[0], y3[1], y3[2], y3[5], delta_mid, n_mid, p, w, c, body, extended)
        y4 = _advance(y, dt, k3)
        k4, s4 = sample_derivatives(y4[0], y4[1], y4[2], y4[5], delta_end, n_end, p, w, c, body, extended)
        return _advance(y, dt / 6.0, _rk4_sum(k1, k2, k3, k4)), s1 and s2 and s3 and s4

    @numba.njit(nogil=True)
    def _batch(state, t, h, command, start_time, start_angle, rate, rows, n_P, engine, p, w, coefficients, body,
               extended, out, outside):
        """RK4 step of every column of ``state`` (6, sample) into ``out``, the GIL released.

        Sample i steps from ``t[i]`` by ``h[i]``, in two steps where its rudder ramp (``command``, ``start_time``,
        ``start_angle``, ``rate``) reaches its command inside (:func:`mmg.model.rudder.stage_angles`: the two steps of
        :func:`mmg.simulation.integrate.rk4_step_split`). ``rows`` (empty: all): sample i is the batch's ``rows[i]``, whose
        ``n_P`` (ahead revolutions), ``coefficients`` and ``body`` it takes. ``engine``: (full-astern revolutions,
        order time, reversal time) of :class:`mmg.model.engine.EngineOrder` (:func:`mmg.model.engine.stage_revolutions`).
        ``extended``: the force model's (:func:`mmg.model.forces.force_terms`); ``outside[i]`` is set where a stage
        left the standard's regime. ``w``: the environment's :data:`mmg.model.wind.WindTerms`.
        """
        subset = rows.shape[0] > 0
        astern, order, duration = engine
        for i in range(state.shape[1]):
            g = rows[i] if subset else i
            y = (state[0, i], state[1, i], state[2, i], state[3, i], state[4, i], state[5, i])
            c = coefficients[g]
            b = BodyTerms(body[0, g], body[1, g], body[2, g], body[3, g], body[4, g])
            h1, h2, split, a0, a1, a2, a3, a4 = stage_angles(t[i], h[i], command[i], start_time[i], start_angle[i],
                                                             rate)
            n0, n1, n2, n3, n4 = stage_revolutions(t[i], h1, h2, n_P[g], astern, order, duration)
            z, standard = rk4_sample_step(y, h1, a0, a1, a2, n0, n1, n2, p, w, c, b, extended)
            if split:
                z, second = rk4_sample_step(z, h2, a2, a3, a4, n2, n3, n4, p, w, c, b, extended)
                standard = standard and second
            outside[i] = not standard
            out[0, i], out[1, i], out[2, i], out[3, i], out[4, i], out[5, i] = z

    @numba.njit(cache=CACHE_DIR is not None, nogil=True)
    def rk4_batch(state, t, h, command, start_time, start_angle, rate, rows, n_P, engine, p, w, coefficients, body,
                  out, outside):
        """:func:`_batch` with the MMG standard's model (``outside``: the samples to step again with the extended)."""
        _batch(state, t, h, command, start_time, start_angle, rate, rows, n_P, engine, p, w, coefficients, body, False,
               out, outside)

    @numba.njit(cache=CACHE_DIR is not None, nogil=True)
    def rk4_batch_extended(state, t, h, command, start_time, start_angle, rate, rows, n_P, engine, p, w, coefficients,
                           body, out, outside):
        """:func:`_batch` with the extended model (the low-speed hull, the four-quadrant propeller)."""
        _batch(state, t, h, command, start_time, start_angle, rate, rows, n_P, engine, p, w, coefficients, body, True,
               out, outside)


def coefficient_records(columns: dict, n: int) -> np.ndarray:
    """``(sample,)`` records of :data:`COEFFICIENT_DTYPE` from coefficient columns (KeyError names a missing one;
    the environment's terms and the extension coefficients take their defaults where absent,
    :func:`mmg.model.dynamics.kernel_columns`)."""
    records = np.empty(n, dtype=COEFFICIENT_DTYPE)
    for name, values in zip(KERNEL_COLUMNS, kernel_columns(columns, n)):
        records[name] = values
    return records


def body_terms(body, n: int) -> np.ndarray:
    """``(5, sample)`` array of a :class:`mmg.model.dynamics.RigidBody`'s terms, in :class:`BodyTerms` order."""
    return np.ascontiguousarray(np.stack([np.broadcast_to(np.asarray(getattr(body, f), dtype=float), (n,))
                                          for f in BodyTerms._fields]))
