"""Fixed-step classical Runge-Kutta (RK4) for batched states, and the time of an event inside a step; knows nothing
about ships. The event's root iteration is compiled by Numba where it is installed (cached with the simulation
kernel: one call per event step instead of a dozen array operations per iteration, the same bits)."""

from __future__ import annotations

import functools

import numpy as np


def rk4_step(f, t: float, y: np.ndarray, dt: float) -> np.ndarray:
    """One RK4 step of dy/dt = f(t, y) for a state array ``y`` (any shape f accepts).

    ``t`` and ``dt`` may be per-sample arrays (broadcasting against the state's last axis).
    """
    k1 = f(t, y)
    k2 = f(t + 0.5 * dt, y + (0.5 * dt) * k1)
    k3 = f(t + 0.5 * dt, y + (0.5 * dt) * k2)
    k4 = f(t + dt, y + dt * k3)
    return y + (dt / 6.0) * (k1 + 2.0 * (k2 + k3) + k4)


def rk4_step_split(f, t: float, y: np.ndarray, dt: float, split_at: np.ndarray) -> np.ndarray:
    """One RK4 step from t to t + dt, taken as two (t to ``split_at``, then on to t + dt) for the
    samples whose ``split_at`` is finite.

    A kink of the forcing inside a step (the corner where a rudder ramp reaches its command)
    costs RK4 its order; a step boundary on the kink keeps it.
    """
    inside = np.isfinite(split_at)
    h1 = np.where(inside, split_at - t, dt)
    first = rk4_step(f, t, y, h1)
    second = rk4_step(f, t + h1, first, np.where(inside, dt - h1, 0.0))
    return np.where(inside, second, first)


def crossing_time(t0, dt, g0: np.ndarray, g1: np.ndarray, slope0=None, slope1=None) -> np.ndarray:
    """Time where g crosses zero upwards on [t0, t0 + dt] (g0 < 0 <= g1), per sample.

    With the slopes dg/dt at both ends, the root of g's cubic Hermite interpolant (error
    O(dt^4)), found by Newton's method kept inside the bracket by bisection; without them, the
    root of the straight line through the end values (exact for an event linear in time).
    """
    with np.errstate(divide="ignore", invalid="ignore"):
        frac = np.clip(np.where(g1 != g0, g0 / (g0 - g1), 1.0), 0.0, 1.0)
        if slope0 is not None and slope1 is not None:
            frac = hermite_root(g0, g1, dt * slope0, dt * slope1, frac)
    return t0 + dt * frac


ROOT_ITERATIONS = 12
"""Newton-in-a-bracket iterations of :func:`hermite_root`, from the straight line's root: the simulator's count since
it located events on the cubic (tests/mmg/test_convergence.py finds a cubic's root with it to 1e-14)."""


def hermite_root(g0, g1, d0, d1, s) -> np.ndarray:
    """Root in [0, 1] of the cubic Hermite through (0, g0, d0) and (1, g1, d1), g0 < 0 <= g1, from ``s``, per
    sample: :func:`_hermite_root_loop` compiled by Numba (:func:`compiled_root`), else :func:`_hermite_root`; the
    same bits either way (each term is rounded as numpy rounds it)."""
    g0, g1, d0, d1, s = (np.ascontiguousarray(a, dtype=float) for a in np.broadcast_arrays(g0, g1, d0, d1, s))
    root = compiled_root()
    if root is None or s.ndim != 1:
        return _hermite_root(g0, g1, d0, d1, s)
    out = np.empty(s.shape)
    root(g0, g1, d0, d1, s, ROOT_ITERATIONS, out)
    return out


def _hermite_root(g0, g1, d0, d1, s, iterations: int = ROOT_ITERATIONS):
    """:func:`hermite_root` as numpy array operations (without Numba; the loop's reference)."""
    # H(s) = g0 + d0 s + a s^2 + b s^3
    a = 3.0 * (g1 - g0) - 2.0 * d0 - d1
    b = 2.0 * (g0 - g1) + d0 + d1
    lo, hi = np.zeros_like(s), np.ones_like(s)
    for _ in range(iterations):
        h = g0 + s * (d0 + s * (a + s * b))
        lo, hi = np.where(h < 0.0, s, lo), np.where(h < 0.0, hi, s)
        step = s - h / (d0 + s * (2.0 * a + 3.0 * s * b))
        s = np.where((step >= lo) & (step <= hi), step, 0.5 * (lo + hi))
    return s


def _hermite_root_loop(g0, g1, d0, d1, s0, iterations, out):
    """``out[i]``: :func:`_hermite_root` for sample i, each term as it rounds there (one call per event step instead
    of a dozen array operations per iteration)."""
    for i in range(s0.size):
        a = 3.0 * (g1[i] - g0[i]) - 2.0 * d0[i] - d1[i]
        b = 2.0 * (g0[i] - g1[i]) + d0[i] + d1[i]
        s, lo, hi = s0[i], 0.0, 1.0
        for _ in range(iterations):
            h = g0[i] + s * (d0[i] + s * (a + s * b))
            if h < 0.0:
                lo = s
            else:
                hi = s
            step = s - h / (d0[i] + s * (2.0 * a + 3.0 * s * b))
            s = step if step >= lo and step <= hi else 0.5 * (lo + hi)
        out[i] = s


@functools.cache
def compiled_root():
    """:func:`_hermite_root_loop` compiled by Numba and cached with the simulation kernel (None without Numba)."""
    from mmg.simulation.jit import compiled

    return compiled(_hermite_root_loop)
