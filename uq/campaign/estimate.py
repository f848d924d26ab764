"""What a campaign will take, from a short probe before it starts: time, memory and disk, and a refusal above what
the machine has (unless forced).

The probe runs the model on the campaign's first rows where its chunks will run (in one worker of a pool while
the others load the model, or in a thread here, as a worker runs it: one thread): once to load it (a Numba
kernel, say: each worker pays that once), then at :data:`PROBE_SIZES` samples, timed, and once with
``tracemalloc`` (at the smaller size) for the memory a chunk takes. Time per chunk is the straight line through
the two timings (the sizes are whole blocks of the Numba kernel, 64 samples, so the line does not flatten);
memory is the result the main process holds (its accumulator's ``held_bytes``, twice while the result is
assembled), the inputs, and per worker :data:`WORKER_BYTES` plus a chunk's peak. Disk: the chunk files (about the
held result) in the workdir and the result (held result and inputs) beside the output. Figures within a factor
of two are the aim: enough to refuse ``n = 10^9`` before it starts, and to say how long a large run will take on
cores it does not share."""

from __future__ import annotations

import math
import os
import shutil
import time
import tracemalloc
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path

from uq.campaign.chunks import CampaignError
from uq.campaign.fingerprint import fingerprint

PROBE_SIZES = (64, 256)
"""Samples of the two timed probe runs (the memory probe runs the larger)."""

MIN_PROBED_SAMPLES = 8192
"""Campaigns with fewer samples to evaluate start without a probe (they take seconds)."""

WORKER_BYTES = 300 * 2**20
"""Resident memory of a pool worker with numpy, xarray and the simulator loaded, before its first chunk
(measured: 250-290 MiB on Linux, Python 3.11)."""


class ResourceError(CampaignError):
    """A campaign would need more memory or disk than the machine has; ``force`` runs it anyway."""


def size_text(n_bytes: float) -> str:
    for unit, scale in (("GiB", 2**30), ("MiB", 2**20), ("KiB", 2**10)):
        if n_bytes >= scale:
            return f"{n_bytes / scale:.1f} {unit}"
    return f"{n_bytes:.0f} B"


def duration_text(seconds: float) -> str:
    if seconds < 60:
        return f"{seconds:.0f} s"
    if seconds < 3600:
        return f"{seconds / 60:.1f} min"
    return f"{seconds / 3600:.1f} h"


def available_memory() -> float:
    """Memory [bytes] this process may still take: the system's available memory, or less under a cgroup limit."""
    import psutil

    free = float(psutil.virtual_memory().available)
    try:
        limit = Path("/sys/fs/cgroup/memory.max").read_text().strip()
        used = float(Path("/sys/fs/cgroup/memory.current").read_text())
        if limit.isdigit():
            free = min(free, float(limit) - used)
    except (OSError, ValueError):
        pass
    return free


def existing(folder: Path) -> Path:
    """``folder`` or its nearest existing parent (whose file system it will be on)."""
    folder = Path(folder).absolute()
    while not folder.exists() and folder != folder.parent:
        folder = folder.parent
    return folder


@dataclass(frozen=True)
class Estimate:
    """A campaign's expected wall time [s], memory [bytes] and disk [bytes per folder], from ``probe_samples``."""

    label: str
    n_samples: int
    workers: int
    seconds: float
    memory_bytes: float
    disk_bytes: dict = field(default_factory=dict)
    probe_samples: int = 0

    def describe(self) -> str:
        disk = ", ".join(f"{size_text(b)} in {f}" for f, b in self.disk_bytes.items() if b > 0)
        return (f"{self.label}: estimate from a probe of {self.probe_samples} samples: about "
                f"{duration_text(self.seconds)} for {self.n_samples} samples on {self.workers} worker"
                f"{'s' if self.workers != 1 else ''}, {size_text(self.memory_bytes)} of memory "
                f"({size_text(available_memory())} available)" + (f", {disk} on disk" if disk else ""))

    def check(self, force: bool = False) -> None:
        """Refuse (:class:`ResourceError`) above the available memory or a file system's free space."""
        problems = []
        memory = available_memory()
        if self.memory_bytes > memory:
            problems.append(f"about {size_text(self.memory_bytes)} of memory, more than the {size_text(memory)} available")
        for device, (folders, needed) in _by_device(self.disk_bytes).items():
            free = shutil.disk_usage(folders[0]).free
            if needed > free:
                problems.append(f"about {size_text(needed)} on disk in {', '.join(map(str, folders))}, more than the "
                                f"{size_text(free)} free there")
        if problems and not force:
            raise ResourceError(f"{self.label}: {self.n_samples} samples would need {' and '.join(problems)}; use "
                                "fewer samples, a smaller chunk size or fewer workers, or --force "
                                "(CampaignOptions(force=True)) to run it anyway")


def check_memory(needed: float, label: str, what: str, force: bool = False) -> None:
    """Refuse (:class:`ResourceError`) ``what`` when it needs more than the available memory, unless ``force``."""
    memory = available_memory()
    if needed > memory and not force:
        raise ResourceError(f"{label}: {what} would need about {size_text(needed)} of memory, more than the "
                            f"{size_text(memory)} available; use fewer samples, or --force (CampaignOptions(force=True)) "
                            "to run it anyway")


def _by_device(disk: dict) -> dict:
    out = {}
    for folder, needed in disk.items():
        root = existing(folder)
        folders, total = out.get(os.stat(root).st_dev, ([], 0.0))
        out[os.stat(root).st_dev] = (folders + [root], total + needed)
    return out


def timed_call(call, *args):
    """``(call(*args), its wall time [s])``."""
    t0 = time.perf_counter()
    out = call(*args)
    return out, time.perf_counter() - t0


def measure(model, small, large) -> dict:
    """The probe itself, where a chunk runs (a pool worker, or a thread here): ``model`` on the inputs ``small``
    and ``large`` (after loading it on their first two rows): its timings, its peak of traced memory on ``small``
    (per sample, an upper bound: the fixed part counts too) and its outputs on ``large``."""
    _, warm = timed_call(model, small.select(slice(0, 2)))
    _, t_small = timed_call(model, small)
    out, t_large = timed_call(model, large)
    tracemalloc.start()
    try:
        model(small)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    return {"warm_s": warm, "small_s": t_small, "large_s": t_large, "peak_per_sample": peak / small.n_samples,
            "outputs": out}


def _measured(campaign, executor, small: int, large: int) -> dict:
    """:func:`measure` of the campaign's model where its chunks run; once per model on an open executor (the
    campaigns of one study share their probe, its workers then warm)."""
    try:
        key = fingerprint(campaign.model, small, large)
    except TypeError:
        key = None
    cache = getattr(executor, "probes", None)
    if key is not None and cache is not None and key in cache:
        return {**cache[key], "warm_s": 0.0}
    args = (campaign.model, campaign.inputs_rows(0, small), campaign.inputs_rows(0, large))
    if executor is None or executor.kind == "serial":
        with ThreadPoolExecutor(1, thread_name_prefix="uq-probe") as thread:  # one thread, as in a worker
            m = thread.submit(measure, *args).result()
    else:
        m = executor.probe(measure, args, warm_up=(campaign.model, args[1].select(slice(0, 2))))
    if key is not None and cache is not None:
        cache[key] = m
    return m


def probe(campaign, executor=None, output=None) -> Estimate:
    """Probe ``campaign`` (a :class:`~uq.campaign.campaign.Campaign`) for its pending samples on ``executor``'s
    workers (an open :class:`~uq.campaign.executors.Executor`; None: one, here); on a local pool the probe runs in
    one worker while the others load the model. A Dask cluster's workers take no memory here."""
    small, large = (min(s, campaign.n_samples) for s in PROBE_SIZES)
    m = _measured(campaign, executor, small, large)
    workers = 1 if executor is None else executor.workers
    local = executor is None or executor.kind != "dask"
    chunk = min(campaign.options.chunk_size, campaign.n_samples)
    per_sample = max(m["large_s"] - m["small_s"], 0.0) / max(large - small, 1) if large > small else m["large_s"] / large
    per_chunk = max(m["small_s"] - per_sample * small, 0.0) + per_sample * chunk
    pending = campaign.pending_samples
    rounds = math.ceil(math.ceil(pending / chunk) / max(workers, 1))
    held = campaign.combination.held_bytes(m["outputs"], campaign.n_samples)
    inputs = campaign.inputs_rows(0, 1).values.nbytes * campaign.n_samples
    memory = 2 * held + inputs + local * workers * (WORKER_BYTES + m["peak_per_sample"] * chunk)
    disk = {}
    if campaign.folder is not None:
        disk[campaign.folder] = held * pending / campaign.n_samples
    if output is not None:
        disk[Path(output).parent] = disk.get(Path(output).parent, 0.0) + held + inputs
    return Estimate(campaign.name, pending, workers, m["warm_s"] + rounds * per_chunk, memory, disk, large)
