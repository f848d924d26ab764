"""Where the batched simulator's RK4 step runs: one model, three backends.

:func:`mmg.simulate.simulate` keeps its Python loop over time steps (rudder law, events,
divergence flags, saving), one per thread's share of the batch (:func:`default_threads`); each
step's four right-hand sides over the share are a backend's:

``"numpy"``
    The reference: :func:`mmg.integrate.rk4_step` on :class:`mmg.dynamics.VectorField`, any force
    model (Abkowitz included). One thread by default: numpy's many short loops per step contend
    for the GIL, so shares on threads gain little.
``"numba"``
    The same functions of :mod:`mmg.forces` and :mod:`mmg.dynamics`, compiled by Numba into
    one loop over blocks of samples that LLVM vectorises (:mod:`mmg.numba_block`; within 2.3e-13 of
    the one-sample loop of :mod:`mmg.numba_kernels`, ``NumbaStepper.form = "scalar"``). Needs
    ``numba`` (``pip install numba``); the MMG force model only.
``"torch"``
    The same functions again, with ``np`` rebound to torch (:func:`torch_model`), on a CUDA GPU
    when one is present (``device=None``), else on the CPU. Float64 throughout. The MMG force
    model only.
``"auto"`` (the default)
    ``"numba"`` when Numba is installed and the force model is :func:`mmg.forces.mmg_forces`,
    else ``"numpy"``. Never a GPU: that is asked for by name.

Every backend gives the reference's trajectories to rounding (tests/test_performance_backends.py:
indices within 1e-9 Lpp); each sample's result never depends on the others in its batch.
"""

from __future__ import annotations

import builtins
import copy
import functools
import math
import multiprocessing
import os
import threading
import types

import numpy as np

from mmg import forces
from mmg.dynamics import MODEL_FUNCTIONS, BodyTerms, RigidBody, VectorField, ship_constants
from mmg.integrate import rk4_step, rk4_step_split

BACKENDS = ("numpy", "numba", "torch")

def numba_available() -> bool:
    try:
        import numba  # noqa: F401
    except ImportError:
        return False
    return True


def torch_available() -> bool:
    try:
        import torch  # noqa: F401
    except ImportError:
        return False
    return True


def available_backends() -> tuple[str, ...]:
    """The backends this installation can run."""
    have = {"numpy": True, "numba": numba_available(), "torch": torch_available()}
    return tuple(b for b in BACKENDS if have[b])


def compiles(force_model) -> bool:
    """Whether the compiled backends can run ``force_model`` (the MMG model of :mod:`mmg.forces`)."""
    return force_model is forces.mmg_forces


def resolve_backend(backend: str, force_model=forces.mmg_forces) -> str:
    """The backend ``simulate(..., execution=Execution(backend))`` runs; errors say what to install or change."""
    if backend == "auto":
        return "numba" if compiles(force_model) and numba_available() else "numpy"
    if backend not in BACKENDS:
        raise ValueError(f"unknown backend {backend!r} (choose one of: auto, {', '.join(BACKENDS)})")
    if backend != "numpy" and not compiles(force_model):
        name = getattr(force_model, "__name__", type(force_model).__name__)
        raise ValueError(
            f"the {backend} backend runs the MMG force model (mmg.forces.mmg_forces) only, not {name}: "
            "use backend='numpy' (or 'auto') for other force models"
        )
    if backend == "numba" and not numba_available():
        raise ValueError("the numba backend needs Numba: pip install numba (or use backend='numpy')")
    if backend == "torch" and not torch_available():
        raise ValueError("the torch backend needs PyTorch: pip install torch (or use backend='numpy')")
    return backend


def stepper(backend: str, particulars, coefficients, n_P: np.ndarray, force_model=forces.mmg_forces, *,
            device=None):
    """An object whose ``step(t, state, dt, rudder)`` is one RK4 step of the ``(6, sample)`` state, split in two
    where a sample's rudder ramp reaches its command inside the step (:meth:`mmg.rudder.RudderState.corner`,
    :func:`mmg.integrate.rk4_step_split`); ``t`` and ``dt`` are scalars or per-sample arrays. ``subset(rows)`` is
    the same stepper for the samples ``rows`` only (an event's partial steps).

    ``rudder`` is the manoeuvre's :class:`mmg.rudder.RudderState` (the rudder angle is an exact
    function of time, evaluated at the stage times). ``device`` (torch): a torch device, default
    CUDA when available.
    """
    backend = resolve_backend(backend, force_model)
    if backend == "numpy":
        return NumpyStepper(particulars, coefficients, n_P, force_model)
    if backend == "numba":
        return NumbaStepper(particulars, coefficients, n_P)
    return TorchStepper(particulars, coefficients, n_P, device=device)


class NumpyStepper:
    """The reference step: :func:`mmg.integrate.rk4_step` on :class:`mmg.dynamics.VectorField`."""

    name = "numpy"

    def __init__(self, particulars, coefficients, n_P, force_model=forces.mmg_forces):
        self._args = (particulars, coefficients, force_model)
        self.field = VectorField(particulars, coefficients, force_model)
        self.n_P = n_P

    def subset(self, rows):
        p, c, model = self._args
        return NumpyStepper(p, c.select(rows), self.n_P[rows], model)

    def step(self, t, state, dt, rudder):
        def f(s, y):
            return self.field(y, rudder.angle(s), self.n_P)

        split_at = rudder.corner(t, dt)
        return rk4_step(f, t, state, dt) if split_at is None else rk4_step_split(f, t, state, dt, split_at)


def default_threads() -> int:
    """Threads :func:`mmg.simulate.simulate` shares a batch among when not told: every usable core
    from the main thread of the main process; one inside worker processes and threads (a campaign
    already runs one worker per core)."""
    if threading.current_thread() is not threading.main_thread() or multiprocessing.parent_process() is not None:
        return 1
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)


class NumbaStepper:
    """The compiled step, without the GIL, so that threads integrating shares of a batch run side by side:
    :func:`mmg.numba_block.rk4_blocks`, the samples in blocks that LLVM vectorises (``form = "block"``, the
    default), or :func:`mmg.numba_kernels.rk4_batch`, one sample per iteration (``form = "scalar"``)."""

    name = "numba"
    form = "block"

    def __init__(self, particulars, coefficients, n_P):
        from mmg import numba_block, numba_kernels as kernels

        columns = coefficients.columns()
        n = coefficients.n_samples
        body = kernels.body_terms(RigidBody.of(particulars, columns), n)
        if self.form == "block":
            self.constants = (numba_block.block_constants(columns, body, n),)
            self.kernel = numba_block.rk4_blocks
        else:
            self.constants = (kernels.coefficient_records(columns, n), body)
            self.kernel = kernels.rk4_batch
        self.ship = ship_constants(particulars)
        self.n_P = np.ascontiguousarray(n_P, dtype=float)
        self.rows = _ALL

    def subset(self, rows):
        """The same constants, the kernel told which of the batch's samples it steps (nothing is laid out again)."""
        part = copy.copy(self)
        rows = np.ascontiguousarray(rows, dtype=np.int64)
        part.rows = rows if self.rows is _ALL else self.rows[rows]
        return part

    def step(self, t, state, dt, rudder):
        n = state.shape[1]
        out = np.empty(state.shape)  # C order, as the kernel's one compiled signature takes it
        ramp = (np.ascontiguousarray(a, dtype=float) for a in (rudder.command, rudder.start_time, rudder.start_angle))
        self.kernel(np.ascontiguousarray(state), _per_sample(t, n), _per_sample(dt, n), *ramp, float(rudder.rate),
                    self.rows, self.n_P, self.ship, *self.constants, out)
        return out


_ALL = np.empty(0, dtype=np.int64)  # a stepper's rows: the whole batch


def _per_sample(value, n: int) -> np.ndarray:
    """A scalar or per-sample time as a float array of n (C order: the kernel's one compiled signature)."""
    return np.full(n, value, dtype=float) if np.ndim(value) == 0 else np.ascontiguousarray(value, dtype=float)


# --- torch -------------------------------------------------------------------------------------


class _TorchNumpy:
    """The numpy names the model's source uses, on torch tensors."""

    def __init__(self, torch):
        self.sqrt, self.exp, self.abs = torch.sqrt, torch.exp, torch.abs
        self.sin, self.cos, self.arctan2 = torch.sin, torch.cos, torch.atan2
        self.where = torch.where
        self.pi = math.pi


@functools.lru_cache(maxsize=1)
def torch_model() -> types.SimpleNamespace:
    """:data:`MODEL_FUNCTIONS` with ``np`` rebound to torch: the same source, run on tensors.

    Each function is a copy of the original's code object with new globals, in which ``np`` is
    :class:`_TorchNumpy` and the model's functions call each other's copies.
    """
    import torch

    scope = {"__builtins__": builtins, "np": _TorchNumpy(torch)}
    for fn in MODEL_FUNCTIONS:
        scope[fn.__name__] = types.FunctionType(fn.__code__, scope, fn.__name__, fn.__defaults__, fn.__closure__)
    return types.SimpleNamespace(**{fn.__name__: scope[fn.__name__] for fn in MODEL_FUNCTIONS})


class TorchStepper:
    """The step on torch tensors (float64), on ``device`` (default: CUDA when available, else CPU).

    The batch's coefficients stay on the device; each step sends the state and the stage rudder
    angles and brings the new state back, so the rest of the simulator is unchanged. Runs wherever
    ``torch.cuda.is_available()``; checked against numpy on the CPU (no GPU was at hand).
    """

    name = "torch"

    def __init__(self, particulars, coefficients, n_P, *, device=None):
        import torch

        self.torch = torch
        self.device = torch.device(device if device is not None else ("cuda" if torch.cuda.is_available() else "cpu"))
        self.model = torch_model()
        columns = coefficients.columns()
        body = RigidBody.of(particulars, columns)
        self.columns = {k: self._tensor(v) for k, v in columns.items()}
        self.body = BodyTerms(*(self._tensor(getattr(body, f)) if np.ndim(getattr(body, f)) else float(getattr(body, f))
                                for f in BodyTerms._fields))
        self.ship = ship_constants(particulars)
        self.n_P = self._tensor(n_P)
        self._args = (particulars, coefficients, np.asarray(n_P, dtype=float), device)

    def subset(self, rows):
        p, c, n_P, device = self._args
        return TorchStepper(p, c.select(rows), n_P[rows], device=self.device if device is None else device)

    def _tensor(self, a):
        return self.torch.as_tensor(np.ascontiguousarray(a, dtype=np.float64), device=self.device)

    def step(self, t, state, dt, rudder):
        model, torch = self.model, self.torch
        split_at = rudder.corner(t, dt)

        def f(s, y):
            u, v, r, _, _, psi = y
            # stage times are tensors where the steps are per sample (a split step)
            delta = self._tensor(rudder.angle(s.cpu().numpy() if torch.is_tensor(s) else s))
            X, Y, N = model.mmg_force_totals(u, v, r, delta, self.n_P, self.ship, self.columns)
            return torch.stack(model.state_derivatives(u, v, r, psi, X, Y, N, self.body))

        y = self._tensor(state)
        if np.ndim(t) or np.ndim(dt):  # per-sample times and steps (an event's partial steps)
            n = state.shape[1]
            t, dt = (self._tensor(np.broadcast_to(a, (n,))) for a in (t, dt))
            t_np = t.cpu().numpy()
        else:
            t_np = t
        with torch.no_grad():
            if split_at is None:
                new = rk4_step(f, t, y, dt)
            else:  # rk4_step_split, with the per-sample steps as tensors
                split = np.isfinite(split_at)
                dt_np = dt.cpu().numpy() if torch.is_tensor(dt) else dt
                h1 = np.where(split, split_at - t_np, dt_np)
                first = rk4_step(f, t, y, self._tensor(h1))
                second = rk4_step(f, self._tensor(t_np + h1), first, self._tensor(np.where(split, dt_np - h1, 0.0)))
                new = torch.where(self._tensor(split).bool(), second, first)
        return new.cpu().numpy()
