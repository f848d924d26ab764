"""The Numba backend: the MMG model compiled, its RK4 step run without the GIL (Numba is a default dependency).

Two kernels: :func:`mmg.simulation.numba_block.rk4_blocks`, the samples in blocks that LLVM vectorises (the
default), and :func:`mmg.simulation.numba_kernels.rk4_batch`, one sample per iteration (its baseline); they agree
to 2.3e-13 of each variable's scale. Importing this module imports no Numba: the kernels are loaded by the first
:class:`NumbaStepper`.

A kernel is compiled once per machine and version of the model, and cached on disk
(:data:`mmg.simulation.numba_kernels.CACHE_DIR`); later processes load it in about a second. The first
:class:`NumbaStepper` of a process whose kernel is not cached says so, in one line on stderr
(:func:`compile_notice`). :func:`prepare_kernel` compiles it now, and :func:`prepare_kernel_in_background` in
another process while this one does other work (the main job identifies the coefficients meanwhile), so that
campaign workers load it rather than each compiling it.
"""

from __future__ import annotations

import copy
import os
import subprocess
import sys
from contextlib import contextmanager
from pathlib import Path

import numpy as np

from mmg.model.dynamics import RigidBody, ship_constants
from mmg.model.engine import STEADY
from mmg.model.wind import calm_terms

KERNELS = ("block", "scalar")
"""The Numba kernels by name (:class:`NumbaStepper`'s ``kernel``, :class:`mmg.simulation.simulate.Execution`'s
``numba_kernel``)."""


COMPILE_TIME_S = 90
"""About how long compiling the block kernel takes on one idle core of the 2-core machine the README's figures come
from [s]: :func:`load_kernel` in an empty cache folder (the standard and the extended model's step and yaw
accelerations, one after the other) took 89 s (79 s in another run); longer under load."""
COMPILE_TIME_SIDE_BY_SIDE_S = 55
"""The same with its two halves compiled side by side on the two cores (:func:`prepare_kernel_in_background`):
54 s in an empty cache folder, in the same session as the 79 s above [s]."""

_ANNOUNCED: set[str] = set()


def numba_available() -> bool:
    try:
        import numba  # noqa: F401
    except ImportError:
        return False
    return True


def _dispatchers(kernel: str):
    from mmg.simulation import numba_block, numba_kernels

    return (numba_block.rk4_blocks, numba_block.yaw_rate_blocks) if kernel == "block" else (numba_kernels.rk4_batch,)


def kernel_ready(kernel: str = "block") -> bool:
    """Whether ``kernel`` (the block kernel: its step and its yaw accelerations) is compiled in this process, or
    cached on disk for this model's source (its first call loads it). The small loops beside it
    (:func:`mmg.simulation.jit.compiled`: the events' root) are not asked: compiled with the kernel's standard half
    (:func:`load_kernel`), and where their own file changed since, again on their first call, in a second."""
    return all(_ready(dispatcher) for dispatcher in _dispatchers(kernel))


def _ready(dispatcher) -> bool:
    if dispatcher.signatures:
        return True
    try:  # Numba's cache index: empty when missing or made from other source
        return bool(dispatcher._cache._cache_file._load_index())
    except (AttributeError, OSError, EOFError, ValueError):
        return False


def compile_notice(kernel: str = "block", stream=None, seconds: float = COMPILE_TIME_S, on: str = "an idle core"
                   ) -> None:
    """One line on stderr (``stream``) when ``kernel`` is about to be compiled: what, that it happens once, about
    how long (``seconds`` on ``on``), where it is cached. Once per process and kernel; nothing when it is ready
    (:func:`kernel_ready`)."""
    if kernel in _ANNOUNCED or kernel_ready(kernel):
        return
    _ANNOUNCED.add(kernel)
    from mmg.simulation.numba_kernels import CACHE_DIR

    where = f"cached in {CACHE_DIR}" if CACHE_DIR else "not cached (no writable cache folder): every process compiles it"
    print(f"mmg: compiling the simulation kernel (Numba, {kernel} kernel), once per machine and model version: about "
          f"{seconds:g} s on {on}, longer under load; {where}", file=stream or sys.stderr, flush=True)


def prepare_kernel(kernel: str = "block") -> bool:
    """Compile ``kernel`` now unless it is ready (:func:`kernel_ready`), with :func:`compile_notice`: where it is
    cached on disk, in the processes of :func:`prepare_kernel_in_background` (the block kernel's two halves side by
    side), then loaded here; else here (:func:`load_kernel`, which also compiles whatever those processes left).
    Whether it compiled (False also without Numba)."""
    if not numba_available() or kernel_ready(kernel):
        return False
    from mmg.simulation.numba_kernels import CACHE_DIR

    if CACHE_DIR is not None:
        prepare_kernel_in_background(kernel).wait()
    load_kernel(kernel)
    return True


PARTS = ("standard", "extended")
"""The block kernel's two halves, which compile apart (:func:`load_kernel`'s ``part``): the MMG standard's model's
step and yaw accelerations, and the extended model's."""


def load_kernel(kernel: str = "block", part: str | None = None) -> None:
    """Have ``kernel`` in this process: loaded from its cache, or compiled (:func:`compile_notice`) where there is
    none; the block kernel's yaw accelerations at saved states (:meth:`NumbaStepper.yaw_accelerations`) too, the
    standard's and the extended model's, and the events' root (:func:`mmg.simulation.integrate.hermite_root`, with
    the standard half). One step of one sample whose particulars and coefficients are all 1 (the
    kernels' one signature depends on the types only). ``part`` (:data:`PARTS`): only that half of the block kernel,
    called with the same argument types (:func:`prepare_kernel_in_background` compiles the two side by side)."""
    from mmg.coefficients import PARAMETERS, Coefficients
    from mmg.model.rudder import RudderState
    from mmg.ship import Particulars
    from mmg.simulation.integrate import hermite_root

    if part is not None and (kernel != "block" or part not in PARTS):
        raise ValueError(f"part applies to the block kernel: one of {', '.join(PARTS)}, got {part!r} ({kernel!r})")
    unit = Particulars(*([1.0] * 9))
    stepper = NumbaStepper(unit, Coefficients(PARAMETERS, np.ones((1, len(PARAMETERS)))), np.ones(1), kernel=kernel)
    with np.errstate(all="ignore"), _half(stepper, part):
        stepper.step(0.0, np.ones((6, 1)), 0.1, RudderState.at_rest(1, 0.5, 1.0))
        if part != "extended":  # the events' root (mmg.simulation.integrate.hermite_root): with the standard half
            hermite_root(-np.ones(1), *np.ones((4, 1)))
        if kernel == "block":  # a state outside the standard's regime: the extended model's kernel too (a zig-zag
            # Sobol meets such states; compiled there, each worker would compile it again)
            stepper.yaw_accelerations(*np.ones((6, 1, 1)))


@contextmanager
def _half(stepper: "NumbaStepper", part: str | None):
    """``stepper`` and the yaw kernels calling only the ``part`` half of the block kernel (None: both)."""
    from mmg.simulation import numba_block

    saved = numba_block.yaw_rate_blocks, numba_block.yaw_rate_blocks_extended
    if part == "standard":  # the extended model's calls do nothing
        stepper.extended = numba_block.yaw_rate_blocks_extended = _nothing
    elif part == "extended":  # the extended model's kernels where the standard's are called (the same arguments)
        stepper.compiled, numba_block.yaw_rate_blocks = stepper.extended, numba_block.yaw_rate_blocks_extended
    try:
        yield
    finally:
        numba_block.yaw_rate_blocks, numba_block.yaw_rate_blocks_extended = saved


def _nothing(*args) -> None:
    return None


class Compiling:
    """The processes :func:`prepare_kernel_in_background` started: ``wait()`` for them all (the largest exit status)."""

    def __init__(self, processes: list[subprocess.Popen]):
        self.processes = processes

    def wait(self) -> int:
        return max(p.wait() for p in self.processes)


def prepare_kernel_in_background(kernel: str = "block") -> Compiling | None:
    """Start compiling ``kernel`` in other processes when it is not ready (:func:`compile_notice` here, once): the
    block kernel's two halves (:data:`PARTS`) side by side, each in a process of its own; ``wait()`` for them before
    the first simulation. None when it is ready or Numba is missing."""
    if not numba_available() or kernel_ready(kernel):
        return None
    if kernel == "block":
        compile_notice(kernel, seconds=COMPILE_TIME_SIDE_BY_SIDE_S, on="two idle cores")
    else:
        compile_notice(kernel)
    env = dict(os.environ)
    root = str(Path(__file__).resolve().parents[2])  # the folder holding the mmg package
    env["PYTHONPATH"] = os.pathsep.join(p for p in (root, env.get("PYTHONPATH")) if p)
    parts = PARTS if kernel == "block" else (None,)
    codes = [f"from mmg.simulation import numba_backend as b; b._ANNOUNCED.add({kernel!r}); "  # said here already
             f"b.load_kernel({kernel!r}, {part!r})" for part in parts]
    return Compiling([subprocess.Popen([sys.executable, "-c", code], env=env, stdin=subprocess.DEVNULL)
                      for code in codes])


class NumbaStepper:
    """The compiled step, without the GIL, so that threads integrating shares of a batch run side by side:
    :func:`mmg.simulation.numba_block.rk4_blocks`, the samples in blocks that LLVM vectorises (``kernel="block"``,
    the default), or :func:`mmg.simulation.numba_kernels.rk4_batch`, one sample per iteration
    (``kernel="scalar"``)."""

    name = "numba"

    def __init__(self, particulars, coefficients, n_P, kernel: str = "block", engine=STEADY, wind=None):
        if kernel not in KERNELS:
            raise ValueError(f"unknown Numba kernel {kernel!r} (choose one of: {', '.join(KERNELS)})")
        from mmg.simulation import numba_block, numba_kernels as kernels

        compile_notice(kernel)
        columns = coefficients.columns()
        n = coefficients.n_samples
        body = kernels.body_terms(RigidBody.of(particulars, columns), n)
        self.kernel = kernel
        if kernel == "block":
            self.constants = (numba_block.block_constants(columns, body, n),)
            self.compiled, self.extended = numba_block.rk4_blocks, numba_block.rk4_blocks_extended
        else:
            self.constants = (kernels.coefficient_records(columns, n), body)
            self.compiled, self.extended = kernels.rk4_batch, kernels.rk4_batch_extended
        self.ship = ship_constants(particulars)
        self.wind = calm_terms() if wind is None else wind  # one compiled signature: calm air is a WindTerms too
        self.n_P = np.ascontiguousarray(n_P, dtype=float)
        self.engine = (float(engine.astern_rps), float(engine.start_time), float(engine.duration))
        self.rows = _ALL

    def subset(self, rows):
        """The same constants, the kernel told which of the batch's samples it steps (nothing is laid out again)."""
        part = copy.copy(self)
        rows = np.ascontiguousarray(rows, dtype=np.int64)
        part.rows = rows if self.rows is _ALL else self.rows[rows]
        return part

    def step(self, t, state, dt, rudder):
        """One RK4 step with the MMG standard's model, then again with the extended one (the low-speed hull, the
        four-quadrant propeller; compiled on its first use) for the samples whose stages left the standard's regime:
        :func:`mmg.model.forces.force_terms`'s numbers either way."""
        n = state.shape[1]
        out, outside = np.empty(state.shape), np.zeros(n, dtype=np.bool_)  # C order, as the kernels take them
        args = [np.ascontiguousarray(state), _per_sample(t, n), _per_sample(dt, n),
                *(np.ascontiguousarray(a, dtype=float) for a in (rudder.command, rudder.start_time, rudder.start_angle))]
        fixed = (self.n_P, self.engine, self.ship, self.wind, *self.constants)
        self.compiled(*args, float(rudder.rate), self.rows, *fixed, out, outside)
        if outside.any():
            left = np.flatnonzero(outside)
            part = [np.ascontiguousarray(args[0][:, left])] + [a[left] for a in args[1:]]
            rows = left if self.rows is _ALL else self.rows[left]
            again = np.empty((6, left.size))
            self.extended(*part, float(rudder.rate), rows, *fixed, again, np.zeros(left.size, dtype=np.bool_))
            out[:, left] = again
        return out


    def yaw_accelerations(self, u, v, r, psi, delta, n_P) -> np.ndarray:
        """dr/dt [rad/s^2] at saved states ``(sample, time)`` of this stepper's batch (rudder angle ``delta`` and
        revolutions ``n_P`` as saved with them): the step's first stage, the MMG standard's model where the state lies
        in its regime and the extended one elsewhere, as the step takes them (``kernel="block"``;
        :func:`mmg.model.dynamics.yaw_accelerations`'s numbers to rounding). NaN where a state is not finite (a
        diverged sample's saved points), which is not evaluated."""
        if self.kernel != "block":
            raise ValueError("compiled yaw accelerations are the block kernel's (kernel='block'), "
                             f"not the {self.kernel!r} kernel's")
        from mmg.simulation import numba_block

        # (6, time, sample) in C order: the kernel's one compiled layout (np.stack keeps the transposes' order)
        saved = np.ascontiguousarray(np.stack([np.asarray(a, dtype=float).T for a in (u, v, r, psi, delta, n_P)]))
        finite = np.isfinite(saved).all(axis=0)
        if not finite.all():  # an approach state in their place, its rate discarded
            saved = np.where(finite, saved, np.array([1.0, 0.0, 0.0, 0.0, 0.0, 1.0])[:, None, None])
        out, outside = np.empty(saved.shape[1:]), np.zeros(saved.shape[1:], dtype=np.bool_)
        fixed = (self.ship, self.wind, self.constants[0])
        numba_block.yaw_rate_blocks(saved, self.rows, *fixed, out, outside)
        if outside.any():
            times, samples = np.nonzero(outside)
            rows = samples if self.rows is _ALL else self.rows[samples]
            again = np.empty((1, samples.size))
            numba_block.yaw_rate_blocks_extended(np.ascontiguousarray(saved[:, times, samples][:, None, :]),
                                                 np.ascontiguousarray(rows, dtype=np.int64), *fixed, again,
                                                 np.zeros(again.shape, dtype=np.bool_))
            out[times, samples] = again[0]
        return np.where(finite, out, np.nan).T


_ALL = np.empty(0, dtype=np.int64)  # a stepper's rows: the whole batch


def _per_sample(value, n: int) -> np.ndarray:
    """A scalar or per-sample time as a float array of n (C order: the kernel's one compiled signature)."""
    return np.full(n, value, dtype=float) if np.ndim(value) == 0 else np.ascontiguousarray(value, dtype=float)
