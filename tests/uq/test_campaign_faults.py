"""Campaigns under faults: corrupted and swapped chunks, SIGTERM, the main process killed (no process left
behind), and a killed campaign resumed to bitwise the numbers of an uninterrupted one."""

import json
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import psutil
import pytest
import xarray as xr

import mmg
from mmg.coefficients import Coefficients
from mmg.manoeuvres.zigzag import ZigZag
from uq.analytic import Linear
from uq.campaign.campaign import Campaign, CampaignOptions
from uq.campaign.chunks import CampaignError, CampaignWarning
from uq.campaign.manifest import MANIFEST_NAME
from uq.montecarlo import montecarlo_campaign
from uq.outputs import manoeuvre_model
from uq.space.parameter_space import ParameterSpace

from test_campaign import Flaky  # the model that crashes midway (tests/uq/test_campaign.py)

ROOT = Path(__file__).resolve().parents[2]
LINEAR = Linear(("p", "q"), (2.0, -1.0), intercept=0.5, time=(0.0, 1.0, 2.0))


def _linear_space():
    return ParameterSpace.from_spread(Coefficients(("p", "q"), np.array([1.0, 2.0])), 0.2, kind="normal")


def assert_bitwise(a: xr.Dataset, b: xr.Dataset) -> None:
    """Every variable and coordinate of ``a`` and ``b`` the same, bit for bit, and the same attributes."""
    assert set(a.variables) == set(b.variables)
    for name in a.variables:
        x, y = a[name].values, b[name].values
        assert x.dtype == y.dtype and x.shape == y.shape, name
        if x.dtype.kind == "f":
            assert np.array_equal(x.view(np.uint64 if x.itemsize == 8 else np.uint32),
                                  y.view(np.uint64 if y.itemsize == 8 else np.uint32)), name
        else:
            assert np.array_equal(x, y), name
        assert a[name].attrs == b[name].attrs, name
    assert a.attrs == b.attrs


def _chunk_files(folder: Path) -> list[Path]:
    return sorted(folder.glob("*/chunk-*.nc"))


def test_a_swapped_corrupted_or_unrecorded_chunk_is_evaluated_again_with_a_warning_naming_it(tmp_path):
    space, options = _linear_space(), CampaignOptions(10, "serial", workdir=tmp_path / "work", progress=None)
    first = montecarlo_campaign(LINEAR, space, 60, seed=3, options=options)
    files = _chunk_files(tmp_path / "work")
    assert len(files) == 6
    # chunk 2 replaced by a copy of chunk 1
    files[2].write_bytes(files[1].read_bytes())
    # 64 bytes of chunk 3's per-sample output flipped: the file stays readable, its numbers change
    with xr.open_dataset(files[3]) as ds:
        y = ds["y"].values.copy()
    raw = bytearray(files[3].read_bytes())
    at = bytes(raw).find(y.tobytes())
    assert at > 0
    raw[at:at + 64] = bytes(b ^ 0xFF for b in raw[at:at + 64])
    files[3].write_bytes(bytes(raw))
    with xr.open_dataset(files[3]) as ds:
        assert not np.array_equal(ds["y"].values, y)  # the corruption would pass silently without the checksum
    # chunk 4's line gone from the manifest, chunk 5's cut short (as by a kill while it was written)
    manifest = files[0].parent / MANIFEST_NAME
    lines = manifest.read_text().splitlines()
    cut = next(line for line in lines if '"index": 5,' in line)[:30]
    kept = [line for line in lines if '"index": 4,' not in line and '"index": 5,' not in line]
    manifest.write_text("\n".join(kept + [cut]))

    with pytest.warns(CampaignWarning) as caught:
        again = montecarlo_campaign(LINEAR, space, 60, seed=3, options=options)
    messages = [str(w.message) for w in caught]
    assert len(messages) == 4, messages
    for index, why in ((2, "SHA-256"), (3, "SHA-256"), (4, "not recorded"), (5, "not recorded")):
        assert any(str(files[index]) in m and why in m for m in messages), (index, messages)
    assert_bitwise(again, first)
    assert len(_chunk_files(tmp_path / "work")) == 6


def _zigzag():
    ship = mmg.load_ship("kvlcc2-l7")
    space = ParameterSpace.from_spread(ship.coefficients, "10%", names=("Y_v", "N_r", "a_H"))
    return ship, space, manoeuvre_model(ship, ZigZag(20, 20), series=("psi_deg", "r_deg_s"), n_times=30)


def test_a_monte_carlo_resumed_after_a_crash_is_bitwise_the_uninterrupted_one_whatever_the_chunking(tmp_path):
    _, space, model = _zigzag()
    log, armed = tmp_path / "calls.log", tmp_path / "armed"
    armed.touch()
    flaky = Flaky(model, str(log), str(armed), fail_after=2)
    options = CampaignOptions(40, "serial", workdir=tmp_path / "work", progress=None)
    with pytest.raises(CampaignError, match="rerun to resume"):
        montecarlo_campaign(flaky, space, 300, seed=5, options=options)
    assert len(_chunk_files(tmp_path / "work")) == 2
    armed.unlink()
    resumed = montecarlo_campaign(flaky, space, 300, seed=5, options=options)
    reread = montecarlo_campaign(flaky, space, 300, seed=5, options=options)  # every chunk from its file
    whole = montecarlo_campaign(model, space, 300, seed=5, options=CampaignOptions(300, "serial", progress=None))
    pool = montecarlo_campaign(model, space, 300, seed=5, options=CampaignOptions(37, "local", workers=2, progress=None))
    for other in (resumed, reread, pool):
        assert_bitwise(other, whole)
    assert resumed["series_variance"].sizes["time"] == 30 and resumed.attrs["band_samples"] == 300


_CAMPAIGN_SCRIPT = textwrap.dedent("""
    import sys
    import mmg
    from mmg.manoeuvres.zigzag import ZigZag
    from uq.analytic import Slowed
    from uq.campaign.campaign import CampaignOptions
    from uq.montecarlo import montecarlo_campaign
    from uq.outputs import manoeuvre_model
    from uq.space.parameter_space import ParameterSpace

    def setup():
        ship = mmg.load_ship("kvlcc2-l7")
        space = ParameterSpace.from_spread(ship.coefficients, "10%", names=("Y_v", "N_r", "a_H"))
        model = Slowed(manoeuvre_model(ship, ZigZag(20, 20), series=("psi_deg", "r_deg_s"), n_times=30), delay_s=0.4)
        return space, model

    if __name__ == "__main__":
        space, model = setup()
        montecarlo_campaign(model, space, 320, seed=7, name="killed",
                            options=CampaignOptions(20, "local", workers=2, workdir=sys.argv[1], progress=None))
""")


def _start(tmp_path, argv, **kwargs):
    env = {**os.environ, "PYTHONFAULTHANDLER": "1"}  # a hung process shows where it hangs (SIGABRT)
    return subprocess.Popen(argv, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env, **kwargs)


def _finish(proc, timeout: float = 60.0) -> str:
    """The process's stderr once it has ended; a failure with its threads' tracebacks if it hangs."""
    try:
        return proc.communicate(timeout=timeout)[1]
    except subprocess.TimeoutExpired:
        proc.send_signal(signal.SIGABRT)
        pytest.fail(f"the process hung after the signal:\n{proc.communicate()[1][-8000:]}")


def _wait_for_chunks(proc, work: Path, count: int, timeout: float = 120.0) -> list:
    """Wait for ``count`` chunk files; the process's descendants by then (its pool)."""
    deadline = time.monotonic() + timeout
    while len(_chunk_files(work)) < count:
        if proc.poll() is not None:
            pytest.fail(f"the campaign ended early with status {proc.returncode}: {proc.stderr.read()}")
        if time.monotonic() > deadline:
            proc.kill()
            pytest.fail("the campaign wrote no chunks")
        time.sleep(0.05)
    return psutil.Process(proc.pid).children(recursive=True)


def _left_after(processes: list, seconds: float = 10.0) -> list:
    """The processes still running (not zombies) after up to ``seconds``."""
    deadline = time.monotonic() + seconds
    while True:
        alive = [p for p in processes if p.is_running() and p.status() != psutil.STATUS_ZOMBIE]
        if not alive or time.monotonic() > deadline:
            for p in alive:
                p.kill()
            return alive


@pytest.mark.slow
def test_sigkill_of_the_main_process_leaves_no_process_and_a_resume_is_bitwise_the_uninterrupted_run(tmp_path):
    work = tmp_path / "work"
    script = tmp_path / "campaign.py"
    script.write_text(_CAMPAIGN_SCRIPT)
    proc = _start(tmp_path, [sys.executable, str(script), str(work)])
    children = _wait_for_chunks(proc, work, 3)
    assert len(children) >= 3  # the forkserver, the resource tracker and the workers
    os.kill(proc.pid, signal.SIGKILL)
    proc.communicate()
    assert _left_after(children) == []
    done = len(_chunk_files(work))
    assert 3 <= done < 16, "the kill must land midway"

    sys.path.insert(0, str(tmp_path))
    try:
        import campaign as script_module
    finally:
        sys.path.remove(str(tmp_path))
    space, model = script_module.setup()
    resumed = montecarlo_campaign(model, space, 320, seed=7, name="killed",
                                  options=CampaignOptions(20, "serial", workdir=work, progress=None))
    assert len(_chunk_files(work)) == 16
    uninterrupted = montecarlo_campaign(model.model, space, 320, seed=7, name="killed",
                                        options=CampaignOptions(64, "serial", progress=None))
    assert_bitwise(resumed, uninterrupted)


@pytest.mark.slow
def test_sigterm_is_one_line_exit_143_with_the_chunks_kept_and_no_process_left(tmp_path):
    work, out = tmp_path / "work", tmp_path / "mc.nc"
    argv = [sys.executable, "-m", "reports.cli", "montecarlo", "--manoeuvre", "turning", "--spread", "5%",
            "--n", "30000", "--chunk-size", "500", "--workers", "2", "--no-progress", "--workdir", str(work),
            "--out", str(out)]
    proc = _start(tmp_path, argv)
    children = _wait_for_chunks(proc, work, 2)
    os.kill(proc.pid, signal.SIGTERM)
    err = _finish(proc)
    assert proc.returncode == 143
    assert err.splitlines() == ["mmguq: terminated (SIGTERM)"], err
    assert _left_after(children) == []
    assert len(_chunk_files(work)) >= 2 and not out.exists()
    records = [json.loads(line) for line in next(work.glob(f"*/{MANIFEST_NAME}")).read_text().splitlines()[1:]]
    assert {r["index"] for r in records} >= {int(p.name.split("-")[1]) for p in _chunk_files(work)}


@pytest.mark.slow
def test_a_dask_cluster_without_workers_is_an_error_after_the_stated_time():
    from distributed import LocalCluster

    with LocalCluster(n_workers=0, dashboard_address=None) as cluster:
        t0 = time.monotonic()
        with pytest.raises(CampaignError, match=r"has no workers \(none joined within 2 s\)"):
            Campaign(LINEAR, _linear_space().sample(20, 1),
                     CampaignOptions(10, scheduler=cluster.scheduler_address, worker_timeout=2, progress=None)).run()
        assert time.monotonic() - t0 < 30


def _busy(seconds: float) -> float:
    time.sleep(seconds)
    return seconds


def test_a_result_half_written_by_a_killed_worker_does_not_hang_the_pool_s_shutdown():
    """A worker killed while it wrote its result leaves a message's header and part of its body in the result pipe:
    the pool's manager thread reads the header and waits for the rest. After kill_workers (an error, an
    interruption, SIGTERM) shutdown returns, the read ended by the missing writers, instead of waiting for ever (the
    hang a SIGTERM test met in CI). The half message is written here by hand, as the killed worker leaves it."""
    import struct
    import threading
    from concurrent.futures import ProcessPoolExecutor

    from uq.campaign.workers import kill_workers, pool_context, process_identity, start_worker

    pool = ProcessPoolExecutor(1, mp_context=pool_context(), initializer=start_worker,
                               initargs=(process_identity(os.getpid()),))
    assert pool.submit(_busy, 0.0).result(timeout=120) == 0.0  # the worker and the manager thread are running
    pool.submit(_busy, 60.0)
    os.write(pool._result_queue._writer.fileno(), struct.pack("!i", 1 << 20) + b"\0" * 64)  # 64 of 1 MiB
    time.sleep(0.5)  # the manager thread has read the header and waits for the body
    kill_workers(pool)
    done = threading.Thread(target=pool.shutdown, kwargs={"wait": True, "cancel_futures": True}, daemon=True)
    done.start()
    done.join(30.0)
    assert not done.is_alive(), "the pool's shutdown hung on the half-written result"
