"""Executors: where a campaign's chunks run. ``"serial"`` (this process), ``"local"`` (a process pool on
this machine's cores, the default; it starts workers with ``forkserver`` (:mod:`uq.campaign.workers`), so a script
that runs a campaign needs the usual ``if __name__ == "__main__":`` guard) or a Dask cluster (``scheduler``: an
address such as ``tcp://10.0.0.5:8786`` or a ``distributed.Client``). At most two chunks per worker are in
flight, so memory stays bounded by the chunk size, not the campaign size. A Dask cluster without workers is an
error after ``worker_timeout`` seconds, at the start or when all its workers are lost."""

from __future__ import annotations

import concurrent.futures as cf
import os
import time
import uuid
from typing import Callable, Iterable

import xarray as xr

from mmg.coefficients import Coefficients
from uq.campaign.chunks import CampaignError, run_chunk
from uq.campaign.workers import kill_workers, local_workers, pool_context, process_identity, start_worker

DEFAULT_WORKER_TIMEOUT = 60.0
"""How long [s] a Dask campaign waits for a worker before it says the cluster has none."""

_DASK_POLL_S = 1.0


def _worker_failure(exc: BaseException, what: str) -> BaseException:
    """The error to raise for a local worker's ``exc``: a pool broken by a worker that ended abruptly becomes a
    :class:`CampaignError` that says so and what was running (the pool's own message names neither)."""
    if not isinstance(exc, cf.BrokenExecutor):
        return exc
    error = CampaignError(f"a worker process of the local pool ended abruptly while {what} ran (killed from outside: "
                          "by the out-of-memory killer or a signal); run it again, with fewer workers or smaller "
                          "chunks if memory is short")
    error.__cause__ = exc
    return error


def _translated(future: cf.Future, what: str) -> cf.Future:
    """A future with ``future``'s result, or its error through :func:`_worker_failure`."""
    out = cf.Future()

    def done(f: cf.Future) -> None:
        if f.cancelled():
            out.cancel()
        elif f.exception() is not None:
            out.set_exception(_worker_failure(f.exception(), what))
        else:
            out.set_result(f.result())

    future.add_done_callback(done)
    return out


class Executor:
    """Runs ``model(chunk)`` tasks: serial, on a local process pool, or on a Dask cluster."""

    def __init__(self, kind: str = "local", scheduler=None, workers: int | None = None,
                 worker_timeout: float = DEFAULT_WORKER_TIMEOUT):
        self.kind = "dask" if scheduler is not None else kind
        if self.kind not in ("serial", "local", "dask"):
            raise ValueError(f"executor must be 'serial', 'local' or a Dask scheduler address, got {kind!r}")
        self.scheduler = scheduler
        self.workers = workers
        self.worker_timeout = float(worker_timeout)
        self.probes: dict = {}  # uq.campaign.estimate's probes of the models run here, by model
        self._pool = None
        self._client = None
        self._own_client = False

    def __enter__(self):
        if self.kind == "local":
            self.workers = local_workers(self.workers)
            self._pool = cf.ProcessPoolExecutor(max_workers=self.workers, mp_context=pool_context(),
                                                initializer=start_worker, initargs=(process_identity(os.getpid()),))
        elif self.kind == "dask":
            self._connect()
        else:
            self.workers = 1
        return self

    def _connect(self) -> None:
        from distributed import Client

        if isinstance(self.scheduler, Client):
            self._client = self.scheduler
        else:
            try:
                self._client = Client(self.scheduler, timeout="20s")
            except OSError as exc:
                raise CampaignError(
                    f"cannot reach the Dask scheduler at {self.scheduler!r} ({exc}); start one with "
                    "`dask scheduler` and workers with `dask worker ADDRESS`, or run without --scheduler"
                ) from None
            self._own_client = True
        try:
            self._client.wait_for_workers(1, timeout=self.worker_timeout)
        except TimeoutError:
            self.__exit__(None, None, None)
            raise CampaignError(f"the Dask scheduler at {self._address()} has no workers (none joined within "
                                f"{self.worker_timeout:g} s); start them with `dask worker {self._address()}`") from None
        self.workers = self.workers or max(1, sum(self._client.nthreads().values()))

    def _address(self) -> str:
        return self._client.scheduler.address if self._client is not None else str(self.scheduler)

    def __exit__(self, exc_type, *exc):
        if self._pool is not None:
            if exc_type is not None:  # an error, an interruption, SIGTERM: no waiting for running chunks
                kill_workers(self._pool)
            self._pool.shutdown(wait=True, cancel_futures=True)
            self._pool = None
        if self._own_client and self._client is not None:
            self._client.close()
            self._client = None
        return False

    def map(self, fn: Callable, items: list) -> list:
        """``[fn(item) for item in items]`` on the workers, in order (``fn`` picklable, top level)."""
        items = list(items)
        if self.kind == "serial" or len(items) < 2:
            return [fn(item) for item in items]
        if self.kind == "local":
            try:
                return list(self._pool.map(fn, items))
            except cf.BrokenExecutor as exc:
                raise _worker_failure(exc, f"{len(items)} mapped tasks") from exc
        futures = self._client.map(fn, items, key=[f"uq-map-{uuid.uuid4().hex[:8]}-{i}" for i in range(len(items))], pure=False)
        return self._client.gather(futures)

    def submit(self, fn: Callable, *args, what: str = "a task") -> cf.Future:
        """``fn(*args)`` on a worker, as a future, queued behind what was submitted before; serial: run now, its
        result (or its error, raised again by ``result()``, as a pool's future does) in the future. ``what``: the
        task in words, for the error if its worker ends abruptly (local)."""
        if self.kind == "local":
            return _translated(self._pool.submit(fn, *args), what)
        if self.kind == "dask":
            return self._client.submit(fn, *args, pure=False)
        future = cf.Future()
        try:
            future.set_result(fn(*args))
        except Exception as exc:  # noqa: BLE001 (raised again where the result is asked for)
            future.set_exception(exc)
        return future

    def probe(self, fn: Callable, args: tuple, warm_up: tuple | None = None):
        """``fn(*args)`` on one worker; on a local pool, ``warm_up = (model, chunk)`` runs ``model(chunk)`` on each
        of the others meanwhile (each loads the model once, in parallel; they do not wait for it)."""
        if self.kind == "serial":
            return fn(*args)
        if self.kind == "local":
            future = _translated(self._pool.submit(fn, *args), "the resource probe")
            for _ in range(self.workers - 1 if warm_up else 0):
                self._pool.submit(*warm_up)
            return future.result()
        return self._client.submit(fn, *args, pure=False).result()

    def describe(self) -> str:
        if self.kind == "dask":
            return f"dask ({self._address()}, {self.workers} threads)"
        return f"{self.kind} ({self.workers} worker{'s' if self.workers != 1 else ''})"

    def run(self, model: Callable, tasks: Iterable[tuple[int, int, Coefficients]],
            on_result: Callable[[int, xr.Dataset], None], reduce=None) -> None:
        """Evaluate ``model`` on each ``(index, start, chunk)`` (then ``reduce(outputs, start)`` in the worker);
        ``on_result(index, dataset)`` as each finishes."""
        run = {"serial": self._run_serial, "local": self._run_local, "dask": self._run_dask}[self.kind]
        run(model, iter(tasks), on_result, reduce)

    def _run_serial(self, model, tasks, on_result, reduce) -> None:
        for index, start, chunk in tasks:
            on_result(index, run_chunk(model, index, chunk, start, reduce))

    def _run_local(self, model, tasks, on_result, reduce) -> None:
        limit = 2 * self.workers
        pending = {}

        def submit():
            for index, start, chunk in tasks:
                pending[self._pool.submit(run_chunk, model, index, chunk, start, reduce)] = index
                if len(pending) >= limit:
                    return

        submit()
        try:
            while pending:
                finished, _ = cf.wait(pending, return_when=cf.FIRST_COMPLETED)
                failure = None
                for future in sorted(finished, key=pending.get):
                    index = pending.pop(future)
                    if future.exception() is not None:
                        failure = failure or _worker_failure(future.exception(), f"the campaign's chunks (chunk {index} "
                                                             "among them)")
                    else:
                        on_result(index, future.result())  # keep what finished beside a failure
                if failure is not None:
                    raise failure
                submit()
        except BaseException:
            for future in pending:
                future.cancel()
            raise

    def _run_dask(self, model, tasks, on_result, reduce) -> None:
        from distributed import wait

        token = uuid.uuid4().hex[:8]
        pending = {}  # future -> chunk index

        def submit_one():
            for index, start, chunk in tasks:
                future = self._client.submit(run_chunk, model, index, chunk, start, reduce, key=f"uq-chunk-{token}-{index}",
                                             pure=False)
                pending[future] = index
                return True
            return False

        for _ in range(2 * self.workers):
            if not submit_one():
                break
        alone_since = None
        try:
            while pending:
                try:
                    finished = wait(list(pending), timeout=_DASK_POLL_S, return_when="FIRST_COMPLETED").done
                except TimeoutError:
                    finished = set()
                for future in sorted(finished, key=pending.get):
                    index = pending.pop(future)
                    on_result(index, future.result())
                    future.release()
                    submit_one()
                alone_since = None if finished else self._check_workers(alone_since)
        except BaseException:
            for future in pending:
                future.cancel()
            raise

    def _check_workers(self, alone_since: float | None) -> float | None:
        """While nothing finishes: the time since the cluster was last seen with no worker; an error after
        ``worker_timeout`` seconds of that."""
        if self._client.nthreads():
            return None
        now = time.monotonic()
        alone_since = now if alone_since is None else alone_since
        if now - alone_since > self.worker_timeout:
            raise CampaignError(f"the Dask cluster at {self._address()} has no workers left (none for "
                                f"{self.worker_timeout:g} s); start workers with `dask worker {self._address()}`")
        return alone_since
