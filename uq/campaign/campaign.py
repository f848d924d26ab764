"""Campaigns: a model evaluated over a large batch of coefficient samples, in chunks.

A *model* is a picklable callable (a top-level function or a dataclass with ``__call__``) that
maps a :class:`mmg.Coefficients` chunk to an ``xarray.Dataset`` over ``sample`` (its outputs,
optionally over ``time`` too, and optionally a boolean ``diverged``). A :class:`Campaign` cuts
its inputs into chunks of ``chunk_size`` samples, evaluates them on an executor
(:mod:`uq.campaign.executors`: serial, a local process pool, a Dask cluster) and combines the outputs in
sample order (:mod:`uq.campaign.streaming`: concatenated, or reduced in the workers as they stream), so the
numbers do not depend on which worker ran what, or when, or on the chunk size.

With a ``workdir``, each finished chunk is written there as it arrives (NetCDF, atomically: a
temporary file renamed into place), in a folder named by a hash of the campaign's arguments
(:mod:`uq.campaign.fingerprint`: the model's fields, the inputs, the chunk size, the reduction), and its
checksum and key recorded in the folder's manifest (:mod:`uq.campaign.manifest`). A campaign killed midway and
started again with the same arguments reuses the finished chunks that match their manifest (a corrupted or
swapped one is evaluated again, with a warning naming it) and evaluates only the rest; the result is bitwise
the one of an uninterrupted run. The hash covers the arguments, not the code: delete the folder after changing
the simulator. While it runs, a campaign holds its folder's lock (:mod:`uq.campaign.folder_lock`).

Before a campaign of :data:`~uq.campaign.estimate.MIN_PROBED_SAMPLES` samples or more starts, a short probe
estimates its time, memory and disk (:mod:`uq.campaign.estimate`); the estimate is printed with the progress,
and above what the machine has the campaign is refused unless ``force``. A caller whose campaigns are of sizes
fixed in advance and known to fit (the main job's budgets) may leave the probe out (``probe=False``): about 0.1-0.4 s
per campaign of serial work, one worker's, before its chunks start.
"""

from __future__ import annotations

import dataclasses
import math
import warnings
from contextlib import nullcontext
from pathlib import Path
from typing import Callable

import numpy as np
import xarray as xr

from mmg.coefficients import Coefficients
from mmg.io.fileio import DiskFullError, atomic_write, disk_full
from uq.campaign.chunks import CampaignError, CampaignWarning, c_order
from uq.campaign.estimate import MIN_PROBED_SAMPLES, probe
from uq.campaign.executors import DEFAULT_WORKER_TIMEOUT, Executor
from uq.campaign.fingerprint import fingerprint
from uq.campaign.folder_lock import folder_lock, remove_dead_temporaries
from uq.campaign.manifest import Manifest, chunk_key, file_sha256
from uq.campaign.progress import resolve_progress
from uq.campaign.streaming import Concatenate
from uq.campaign.workers import start_forkserver

FORMAT_VERSION = 2
DEFAULT_CHUNK_SIZE = 2048


def _whole(value, name: str, low: int, none_ok: bool = False):
    """``value`` as an int of at least ``low`` (None where allowed), or a one-line ValueError naming ``name``."""
    if value is None and none_ok:
        return None
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < low:
        raise ValueError(f"{name} must be a whole number of at least {low}" + (" or None" if none_ok else "")
                         + f", got {value!r}")
    return int(value)


@dataclasses.dataclass(frozen=True)
class CampaignOptions:
    """How a campaign runs (its numbers do not depend on it): ``chunk_size`` and ``workdir`` as in the module
    docstring; ``executor``, ``scheduler``, ``workers`` as in :mod:`uq.campaign.executors` (``executor`` may be
    an open :class:`~uq.campaign.executors.Executor`; local ``workers`` above the cores are capped, with a
    warning); ``lock_timeout``: :func:`~uq.campaign.folder_lock.folder_lock`'s ``timeout``; ``progress``:
    :func:`~uq.campaign.progress.resolve_progress`; ``force``: run even where the estimate exceeds the memory or
    disk there is; ``probe``: False leaves the probe, its estimate and its refusal out (``force`` still overrides the
    check made without a probe: a Sobol design's memory); ``output``: where the result will be written (its
    folder's free space is checked before the start); ``worker_timeout``: seconds a Dask campaign waits for a
    worker. Sobol and Monte Carlo take it as ``options``."""

    chunk_size: int = DEFAULT_CHUNK_SIZE
    executor: str | Executor = "local"
    scheduler: object = None
    workers: int | None = None
    workdir: str | Path | None = None
    progress: object = "auto"
    lock_timeout: float | None = None
    force: bool = False
    probe: bool = True
    output: str | Path | None = None
    worker_timeout: float = DEFAULT_WORKER_TIMEOUT

    def __post_init__(self):
        object.__setattr__(self, "chunk_size", _whole(self.chunk_size, "chunk size (samples per chunk)", 1))
        object.__setattr__(self, "workers", _whole(self.workers, "workers", 1, none_ok=True))
        if self.lock_timeout is not None and not (isinstance(self.lock_timeout, (int, float))
                                                  and math.isfinite(self.lock_timeout) and self.lock_timeout >= 0):
            raise ValueError(f"CampaignOptions: lock_timeout must be a number of seconds >= 0 (None: wait), "
                             f"got {self.lock_timeout!r}")
        if not isinstance(self.executor, Executor) and self.executor not in ("serial", "local"):
            raise ValueError(f"executor must be 'serial', 'local' or an open uq.campaign.executors.Executor, "
                             f"got {self.executor!r}")
        if not isinstance(self.probe, bool):
            raise ValueError(f"CampaignOptions: probe must be True or False, got {self.probe!r}")
        if not (isinstance(self.worker_timeout, (int, float)) and self.worker_timeout > 0):
            raise ValueError(f"worker_timeout must be a positive number of seconds, got {self.worker_timeout!r}")

    def start_early(self) -> None:
        """Start what a local pool will fork its workers from (:func:`uq.campaign.workers.start_forkserver`) while the
        caller prepares the campaign; nothing for another executor or one given open."""
        if self.executor == "local" and self.scheduler is None:
            start_forkserver()

    def open(self):
        """Context: the :class:`Executor` given (left open), or a new one (closed after)."""
        if isinstance(self.executor, Executor):
            return nullcontext(self.executor)
        return Executor(self.executor, self.scheduler, self.workers, self.worker_timeout)


@dataclasses.dataclass
class Campaign:
    """Evaluate ``model`` over ``inputs`` in chunks, as ``options`` say; see the module docstring.

    ``inputs`` is a :class:`Coefficients` batch, or a function ``inputs(start, stop)`` giving rows
    ``start:stop`` (with ``n_samples`` and ``key`` then required: the function must be
    deterministic and ``key`` must identify it). ``reduce``: how the chunks combine
    (:class:`~uq.campaign.streaming.StreamSeries`; default: concatenated).
    """

    model: Callable
    inputs: Coefficients | Callable[[int, int], Coefficients]
    options: CampaignOptions = CampaignOptions()
    name: str = "campaign"
    n_samples: int | None = None
    key: str | None = None
    reduce: object = None
    evaluated: list = dataclasses.field(default_factory=list, init=False, repr=False)
    estimate: object = dataclasses.field(default=None, init=False, repr=False)

    def __post_init__(self):
        if isinstance(self.inputs, Coefficients):
            self.n_samples = self.inputs.n_samples
        elif callable(self.inputs):
            if self.n_samples is None or self.key is None:
                raise ValueError("a campaign with an inputs function needs n_samples and key")
        else:
            raise TypeError(f"inputs must be Coefficients or a function (start, stop) -> Coefficients, got {type(self.inputs).__name__}")
        if self.key is not None:
            self.key = fingerprint(FORMAT_VERSION, self.name, self.key, self.options.chunk_size, self.reduce)
        elif self.options.workdir is not None:
            self.key = fingerprint(FORMAT_VERSION, self.name, self.model, self.inputs, self.options.chunk_size, self.reduce)
        self._on_disk: set[int] = set()

    @property
    def combination(self):
        return Concatenate() if self.reduce is None else self.reduce

    @property
    def n_chunks(self) -> int:
        return max(1, math.ceil(self.n_samples / self.options.chunk_size))

    @property
    def pending_samples(self) -> int:
        """Samples this run evaluates: all but those of the chunks reused from the workdir."""
        return self.n_samples - sum(self.chunk_rows(i)[1] - self.chunk_rows(i)[0] for i in self._on_disk)

    def _pending(self):
        return (i for i in range(self.n_chunks) if i not in self._on_disk)

    def chunk_rows(self, index: int) -> tuple[int, int]:
        start = index * self.options.chunk_size
        return start, min(start + self.options.chunk_size, self.n_samples)

    def inputs_rows(self, start: int, stop: int) -> Coefficients:
        """Rows ``start:stop`` of the inputs."""
        if isinstance(self.inputs, Coefficients):
            return self.inputs.select(slice(start, stop))
        chunk = self.inputs(start, stop)
        if chunk.n_samples != stop - start:
            raise ValueError(f"inputs({start}, {stop}) returned {chunk.n_samples} samples, expected {stop - start}")
        return chunk

    def chunk_inputs(self, index: int) -> Coefficients:
        return self.inputs_rows(*self.chunk_rows(index))

    @property
    def folder(self) -> Path | None:
        if self.options.workdir is None:
            return None
        return Path(self.options.workdir) / f"{self.name}-{self.key[:16]}"

    def chunk_path(self, index: int) -> Path:
        return self.folder / f"chunk-{index:06d}-of-{self.n_chunks:06d}.nc"

    def chunk_key(self, index: int) -> str:
        return chunk_key(self.key, index, *self.chunk_rows(index))

    def finished_chunks(self) -> list[int]:
        """Indices of the chunks on disk that match the manifest (each one checked; the others are warned of)."""
        if self.folder is None or not self.folder.is_dir():
            return []
        manifest = Manifest(self.folder)
        records = manifest.records()
        good = []
        found = sorted(int(p.name.split("-")[1]) for p in self.folder.glob(f"chunk-*-of-{self.n_chunks:06d}.nc"))
        for index in found:
            path = self.chunk_path(index)
            why = manifest.mismatch(index, path, self.chunk_key(index), records)
            if why is None:
                good.append(index)
            else:
                warnings.warn(f"{self.name}: the chunk {path} does not match the campaign's manifest ({why}); "
                              "evaluating it again", CampaignWarning, stacklevel=3)
                path.unlink(missing_ok=True)
        return good

    def _load(self, index: int) -> xr.Dataset:
        path, (start, stop) = self.chunk_path(index), self.chunk_rows(index)
        try:
            with xr.open_dataset(path) as ds:
                ds = ds.load()
        except (OSError, ValueError) as exc:
            raise CampaignError(f"{self.name}: the chunk {path} became unreadable during the campaign ({exc}); "
                                "rerun to evaluate it again") from None
        if ds.sizes.get("sample") != stop - start or ds.attrs.pop("chunk_key", None) != self.chunk_key(index):
            raise CampaignError(f"{self.name}: the chunk {path} changed during the campaign; rerun to evaluate it again")
        return ds

    def _save(self, manifest: Manifest, index: int, ds: xr.Dataset) -> None:
        path = self.chunk_path(index)
        ds = ds.assign_attrs(chunk_key=self.chunk_key(index))
        with atomic_write(path) as tmp:
            ds.to_netcdf(tmp)
            manifest.record(index, self.chunk_rows(index), self.chunk_key(index), file_sha256(tmp))

    def _header(self, extra: dict | None) -> dict:
        return {"name": self.name, "key": self.key, "n_samples": self.n_samples, "chunk_size": self.options.chunk_size,
                "n_chunks": self.n_chunks, "format": FORMAT_VERSION, **(extra or {})}

    def run(self, executor=None, manifest: dict | None = None) -> xr.Dataset:
        """Evaluate the pending chunks and return the combined outputs over ``sample`` (0..n-1).

        ``executor`` (a kind or an open :class:`Executor`) replaces the options' executor and scheduler.
        ``self.evaluated`` lists the chunks this call evaluated (the others came from the workdir);
        ``self.estimate`` is the probe's :class:`~uq.campaign.estimate.Estimate` (None: no probe).
        """
        if self.folder is None:
            return self._run(executor, manifest)
        try:
            self.folder.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            if disk_full(exc, self.folder / "x"):
                raise DiskFullError(self.folder) from None
            raise CampaignError(f"{self.name}: cannot create the campaign folder {self.folder} "
                                f"({exc.strerror})") from None
        with folder_lock(self.folder, self.name, self.options.lock_timeout):
            return self._run(executor, manifest)

    def _run(self, executor, manifest_extra) -> xr.Dataset:
        o, progress = self.options, resolve_progress(self.options.progress, self.name)
        manifest = None
        on_disk = []
        if self.folder is not None:
            remove_dead_temporaries(self.folder)
            manifest = Manifest(self.folder)
            manifest.start(self._header(manifest_extra))
            on_disk = self.finished_chunks()
        self._on_disk = set(on_disk)
        self.evaluated = []
        options = o if executor is None else dataclasses.replace(o, executor=executor, scheduler=None)
        feed = _InOrder(self, self.combination.accumulator(self.n_samples), on_disk)
        done = self.n_samples - self.pending_samples
        if progress is not None:
            progress(done, self.n_samples)

        def on_result(index, ds):
            nonlocal done
            if manifest is not None:
                self._save(manifest, index, ds)
            feed.ready(index, ds)
            self.evaluated.append(index)
            done += ds.sizes["sample"]
            if progress is not None:
                progress(done, self.n_samples)

        if self.pending_samples:
            with options.open() as ex:
                self._check_resources(ex, progress)
                try:
                    tasks = ((i, self.chunk_rows(i)[0], self.chunk_inputs(i)) for i in self._pending())
                    ex.run(self.model, tasks, on_result, self.reduce)
                except DiskFullError:
                    raise
                except Exception as exc:
                    saved = len(on_disk) + len(self.evaluated)
                    kept = f"; {saved} of {self.n_chunks} chunks are saved in {self.folder}, rerun to resume" if self.folder else ""
                    raise CampaignError(f"{self.name}: {exc}{kept}") from exc
        return feed.finish()

    def _check_resources(self, ex, progress) -> None:
        """Probe and estimate a large campaign (:mod:`uq.campaign.estimate`); refuse it above the machine's means."""
        self.estimate = None
        if not self.options.probe or self.pending_samples < MIN_PROBED_SAMPLES:
            return
        self.estimate = probe(self, ex, self.options.output)
        note = getattr(progress, "note", None)
        if note is not None:
            note(self.estimate.describe())
        self.estimate.check(self.options.force)


class _InOrder:
    """Feeds a campaign's chunks to its accumulator in sample order: a chunk that finishes early waits for the
    ones before it; a chunk on disk is read when its turn comes."""

    def __init__(self, campaign: Campaign, accumulator, on_disk: list[int]):
        self.campaign, self.accumulator = campaign, accumulator
        self.waiting: dict[int, xr.Dataset | None] = {i: None for i in on_disk}
        self.next = 0
        self._drain()

    def ready(self, index: int, ds: xr.Dataset) -> None:
        self.waiting[index] = c_order(ds)
        self._drain()

    def _drain(self) -> None:
        while self.next in self.waiting:
            ds = self.waiting.pop(self.next)
            ds = self.campaign._load(self.next) if ds is None else ds
            self.accumulator.add(self.campaign.chunk_rows(self.next)[0], ds)
            self.next += 1

    def finish(self) -> xr.Dataset:
        if self.next != self.campaign.n_chunks:
            raise CampaignError(f"{self.campaign.name}: chunk {self.next} of {self.campaign.n_chunks} is missing")
        return self.accumulator.result()
