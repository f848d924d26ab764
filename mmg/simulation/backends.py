"""Where the batched simulator's RK4 step runs: one model, three backends.

:func:`mmg.simulation.simulate.simulate` keeps its Python loop over time steps (rudder law, events,
divergence flags, saving), one per thread's share of the batch (:func:`default_threads`); each
step's four right-hand sides over the share are a backend's, each in a file of its own; this module picks one
(:func:`resolve_backend`) and builds its stepper (:func:`stepper`):

``"numpy"``
    The reference (:mod:`mmg.simulation.numpy_backend`): :func:`mmg.simulation.integrate.rk4_step` on
    :class:`mmg.model.dynamics.VectorField`, any force
    model (Abkowitz included). One thread by default: numpy's many short loops per step contend
    for the GIL, so shares on threads gain little.
``"numba"``
    The same functions of :mod:`mmg.model.forces` and :mod:`mmg.model.dynamics`, compiled by Numba
    (:mod:`mmg.simulation.numba_backend`) into one loop over blocks of samples that LLVM vectorises
    (:mod:`mmg.simulation.numba_block`; within 2.3e-13 of the one-sample loop of
    :mod:`mmg.simulation.numba_kernels`, ``Execution(numba_kernel="scalar")``). Needs
    ``numba`` (``pip install numba``); the MMG force model only.
``"torch"``
    The same functions again, with ``np`` rebound to torch
    (:func:`mmg.simulation.torch_backend.torch_model`), on a CUDA GPU
    when one is present (``device=None``), else on the CPU. Float64 throughout. The MMG force
    model only.
``"auto"`` (the default)
    ``"numba"`` when Numba is installed and the force model is :func:`mmg.model.forces.mmg_forces`,
    else ``"numpy"``. Never a GPU: that is asked for by name.

Every backend gives the reference's trajectories to rounding (tests/mmg/test_performance_backends.py:
indices within 1e-9 Lpp); each sample's result never depends on the others in its batch.
"""

from __future__ import annotations

import multiprocessing
import os
import threading

import numpy as np

from mmg.model import forces
from mmg.model.engine import STEADY
from mmg.simulation.numba_backend import NumbaStepper, numba_available
from mmg.simulation.numpy_backend import NumpyStepper
from mmg.simulation.torch_backend import TorchStepper, torch_available

BACKENDS = ("numpy", "numba", "torch")


def available_backends() -> tuple[str, ...]:
    """The backends this installation can run."""
    have = {"numpy": True, "numba": numba_available(), "torch": torch_available()}
    return tuple(b for b in BACKENDS if have[b])


def compiles(force_model) -> bool:
    """Whether the compiled backends can run ``force_model`` (the MMG model of :mod:`mmg.model.forces`)."""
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
            f"the {backend} backend runs the MMG force model (mmg.model.forces.mmg_forces) only, not {name}: "
            "use backend='numpy' (or 'auto') for other force models"
        )
    if backend == "numba" and not numba_available():
        raise ValueError("the numba backend needs Numba: pip install numba (or use backend='numpy')")
    if backend == "torch" and not torch_available():
        raise ValueError("the torch backend needs PyTorch: pip install torch (or use backend='numpy')")
    return backend


def stepper(backend: str, particulars, coefficients, n_P: np.ndarray, force_model=forces.mmg_forces, *,
            device=None, numba_kernel: str = "block", engine=STEADY, wind=None):
    """An object whose ``step(t, state, dt, rudder)`` is one RK4 step of the ``(6, sample)`` state, split in two
    where a sample's rudder ramp reaches its command inside the step (:meth:`mmg.model.rudder.RudderState.corner`,
    :func:`mmg.simulation.integrate.rk4_step_split`); ``t`` and ``dt`` are scalars or per-sample arrays. ``subset(rows)`` is
    the same stepper for the samples ``rows`` only (an event's partial steps).

    ``rudder`` is the manoeuvre's :class:`mmg.model.rudder.RudderState` (the rudder angle is an exact
    function of time, evaluated at the stage times). ``device`` (torch): a torch device, default
    CUDA when available. ``numba_kernel`` (Numba): ``"block"`` or ``"scalar"`` (:class:`NumbaStepper`). ``engine``:
    the :class:`mmg.model.engine.EngineOrder` that takes ``n_P`` (each sample's ahead revolutions) astern. ``wind``:
    the environment's :data:`mmg.model.wind.WindTerms` (None: calm water; the coefficients then need no environment
    terms).
    """
    backend = resolve_backend(backend, force_model)
    if backend == "numpy":
        return NumpyStepper(particulars, coefficients, n_P, force_model, engine, wind)
    if backend == "numba":
        return NumbaStepper(particulars, coefficients, n_P, kernel=numba_kernel, engine=engine, wind=wind)
    return TorchStepper(particulars, coefficients, n_P, device=device, engine=engine, wind=wind)


def default_threads() -> int:
    """Threads :func:`mmg.simulation.simulate.simulate` shares a batch among when not told: every usable core
    from the main thread of the main process; one inside worker processes and threads (a campaign
    already runs one worker per core)."""
    if threading.current_thread() is not threading.main_thread() or multiprocessing.parent_process() is not None:
        return 1
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)


def yaw_accelerations(traj, ship, coefficients, wind=None, backend: str = "auto") -> np.ndarray:
    """dr/dt [rad/s^2] at a trajectory's saved states, ``(sample, time)``, on ``backend`` (:func:`resolve_backend`):
    Numba's compiled first stage (:meth:`NumbaStepper.yaw_accelerations`) or
    :func:`mmg.model.dynamics.yaw_accelerations` (numpy; torch's too: one evaluation over the saved states is not
    worth a device), the same numbers to rounding. ``coefficients`` and ``wind`` as the batch ran
    (:func:`mmg.simulation.environment_terms.resolve`)."""
    from mmg.model.dynamics import yaw_accelerations as numpy_yaw_accelerations

    if resolve_backend(backend) != "numba":
        return numpy_yaw_accelerations(traj, ship, coefficients, wind)
    n = coefficients.n_samples
    compiled = NumbaStepper(ship.particulars, coefficients, np.ones(n), wind=wind)
    return compiled.yaw_accelerations(*(traj[k].transpose("sample", "time").values
                                        for k in ("u", "v", "r", "psi", "delta", "n_P")))
