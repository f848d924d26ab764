"""The local pool's worker processes: how they start, how many, and how they end on every exit path.

Workers fork from a ``forkserver`` with the simulator preloaded. They ignore SIGINT and SIGTERM (the main
process handles both, once, and kills its workers), and each watches the main process: when it is gone, a
SIGKILL included, the worker exits within :data:`WATCH_S` seconds, and with the last worker the forkserver and
the resource tracker go too. No more workers than cores: more only share them and add memory.
"""

from __future__ import annotations

import multiprocessing
import os
import signal
import sys
import threading
import time
import warnings

WATCH_S = 0.5
"""How often a worker checks that the main process is still there [s]."""


PRELOAD = ("uq.campaign.chunks", "uq.campaign.workers", "uq.outputs", "mmg.simulation.simulate", "mmg.manoeuvres.dispatch",
           "uq.campaign.worker_preload")
"""What the forkserver imports before it forks a worker: numpy, xarray, mmg, and what a first chunk would do
(:mod:`uq.campaign.worker_preload`: the simulation kernel loaded, xarray's duck-array check). SALib
is left to the second-order Sobol analyses that need it in a worker (a second to import; a Monte Carlo never does)."""


def pool_context():
    # forkserver: workers fork from a clean server (no threads of ours, e.g. a Dask client's),
    # with PRELOAD imported so a pool starts in a fraction of a second. Like
    # spawn, it imports the main script in the workers (scripts need the __main__ guard); a
    # main read from stdin cannot be imported, so that case forks directly.
    main_file = getattr(sys.modules.get("__main__"), "__file__", None)
    if main_file and not os.path.exists(main_file) and "fork" in multiprocessing.get_all_start_methods():
        return multiprocessing.get_context("fork")
    if "forkserver" in multiprocessing.get_all_start_methods():
        ctx = multiprocessing.get_context("forkserver")
        ctx.set_forkserver_preload(list(PRELOAD))
        return ctx
    return multiprocessing.get_context("spawn")


def start_forkserver() -> None:
    """Start the local pool's forkserver now, if that is how its workers start (:func:`pool_context`), and return
    while it imports :data:`PRELOAD`: a caller with work of its own before its pool opens (a Monte Carlo's nominal
    run, its samples) does it meanwhile. Starting it again is a no-op."""
    if pool_context().get_start_method() == "forkserver":
        from multiprocessing import forkserver

        forkserver.ensure_running()


def available_cores() -> int:
    """The cores this process may run on (its CPU affinity where the system says, else the CPU count)."""
    if hasattr(os, "sched_getaffinity"):
        return max(1, len(os.sched_getaffinity(0)))
    return os.cpu_count() or 1


def local_workers(requested: int | None) -> int:
    """The local pool's size: ``requested`` (default: every core), at most the cores, with a warning above them."""
    cores = available_cores()
    if requested is None:
        return cores
    if requested > cores:
        warnings.warn(f"workers={requested} is more than the {cores} cores of this machine: running {cores} "
                      "(more workers would only share the cores and add memory)", stacklevel=3)
        return cores
    return requested


def one_blas_thread():
    """BLAS on one thread in this process from now on (and the limit, which restores the previous threads as a
    context manager). The pool has a worker per core already and its matrices are small (a Sobol bootstrap's, a
    least-squares fit's): a BLAS thread of its own only takes a core from another process, and OpenBLAS's threads
    spin while they wait for the next call. In the main job that spin was about 7 core-seconds of 75 (a Sobol
    analysis 7x slower under load); the job's files are byte-identical without it."""
    from threadpoolctl import threadpool_limits

    return threadpool_limits(limits=1, user_api="blas")


def process_identity(pid: int) -> tuple[int, float]:
    """``(pid, start time)``: a process told apart from a later one given the same pid."""
    import psutil

    return pid, psutil.Process(pid).create_time()


def _main_alive(identity: tuple[int, float]) -> bool:
    import psutil

    try:
        p = psutil.Process(identity[0])
        return p.create_time() == identity[1] and p.status() != psutil.STATUS_ZOMBIE
    except psutil.Error:
        return False


def _watch_main(identity: tuple[int, float]) -> None:
    while _main_alive(identity):
        time.sleep(WATCH_S)
    os._exit(1)


def start_worker(main: tuple[int, float]) -> None:
    """A pool worker's initializer: leave SIGINT and SIGTERM to the main process ``main`` (its identity), exit
    when it is gone, and keep BLAS to one thread (:func:`one_blas_thread`)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_IGN)
    one_blas_thread()
    threading.Thread(target=_watch_main, args=(main,), name="uq-watch-main", daemon=True).start()


def kill_workers(pool) -> None:
    """End a process pool's workers now (they ignore SIGTERM): on an error, an interruption or SIGTERM.

    The pool's queue of chunks then has no reader: a chunk half written into its pipe would block the pool's
    shutdown for ever (the race of CPython gh-94777, which its own clean-up of a broken pool avoids the same way),
    so the queue is told not to wait for it; and a result half written by a killed worker is not waited for either
    (below)."""
    kill = getattr(pool, "kill_workers", None)  # Python 3.14
    if kill is not None:
        kill()
    else:
        for process in list((getattr(pool, "_processes", None) or {}).values()):
            try:
                process.kill()
                process.join(5.0)
            except (OSError, ValueError, AssertionError):  # already gone
                pass
    queue = getattr(pool, "_call_queue", None)
    if queue is not None:
        queue.cancel_join_thread()
        try:
            queue._reader.close()
        except OSError:
            pass
    # A worker killed while it wrote its result leaves part of it in the result pipe, and the pool's manager thread
    # would wait for the rest for ever (and shutdown() for the thread): with this process's write end closed too, no
    # writer is left and that read ends (EOF), which the pool takes for a broken pool.
    results = getattr(pool, "_result_queue", None)
    if results is not None:
        try:
            results._writer.close()
        except OSError:
            pass
