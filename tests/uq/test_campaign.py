"""Campaigns: resume after a failure or a real kill, and the same numbers on every executor."""

import os
import signal
import subprocess
import sys
import textwrap
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

import mmg
from mmg.coefficients import Coefficients
from mmg.manoeuvres.zigzag import ZigZag
from uq.analytic import Linear, Slowed
from uq.campaign.campaign import Campaign, CampaignOptions
from uq.campaign.chunks import CampaignError
from uq.campaign.fingerprint import fingerprint
from uq.montecarlo import montecarlo_campaign
from uq.sobol.study import run_sobol
from uq.space.parameter_space import ParameterSpace

ROOT = Path(__file__).resolve().parents[2]


def _linear_space():
    base = Coefficients(("p", "q"), np.array([1.0, 2.0]))
    return ParameterSpace.from_spread(base, 0.2, kind="normal")


LINEAR = Linear(("p", "q"), (2.0, -1.0), intercept=0.5, time=(0.0, 1.0))


@dataclass(frozen=True)
class Flaky:
    """The model, logging each call to ``log``; while the file ``armed`` exists, calls after the
    ``fail_after``-th raise (a campaign dying midway)."""

    model: object
    log: str
    armed: str
    fail_after: int

    def __call__(self, coefficients):
        with open(self.log, "a") as fh:
            fh.write("call\n")
        calls = len(Path(self.log).read_text().split())
        if os.path.exists(self.armed) and calls > self.fail_after:
            raise RuntimeError("simulated crash")
        return self.model(coefficients)


@pytest.mark.parametrize("executor", ["serial", "local"])
def test_resume_after_a_failure_skips_finished_chunks_and_gives_the_same_numbers(tmp_path, executor):
    inputs = _linear_space().sample(90, seed=2)
    log, armed = tmp_path / "calls.log", tmp_path / "armed"
    armed.touch()
    model = Flaky(LINEAR, str(log), str(armed), fail_after=3)
    options = CampaignOptions(10, executor, workers=2, workdir=tmp_path / "work", progress=None)
    campaign = Campaign(model, inputs, options, name="resume")
    with pytest.raises(CampaignError, match="rerun to resume"):
        campaign.run()
    finished = campaign.finished_chunks()
    assert 1 <= len(finished) < campaign.n_chunks
    if executor == "serial":
        assert finished == [0, 1, 2]

    armed.unlink()
    log.unlink()
    again = Campaign(model, inputs, options, name="resume")
    assert again.key == campaign.key
    resumed = again.run()
    assert sorted(again.evaluated) == [i for i in range(again.n_chunks) if i not in finished]
    assert len(log.read_text().split()) == again.n_chunks - len(finished)

    uninterrupted = Campaign(LINEAR, inputs, CampaignOptions(10, progress=None)).run("serial")
    xr.testing.assert_identical(resumed, uninterrupted)
    # a third run evaluates nothing
    third = Campaign(model, inputs, CampaignOptions(10, workdir=tmp_path / "work", progress=None), name="resume")
    xr.testing.assert_identical(third.run(executor), uninterrupted)
    assert third.evaluated == []


_KILLED_SCRIPT = textwrap.dedent("""
    import sys
    import numpy as np
    from mmg.coefficients import Coefficients
    from uq.analytic import Linear, Slowed
    from uq.campaign.campaign import CampaignOptions
    from uq.montecarlo import montecarlo_campaign
    from uq.space.parameter_space import ParameterSpace

    if __name__ == "__main__":
        space = ParameterSpace.from_spread(Coefficients(("p", "q"), np.array([1.0, 2.0])), 0.2, kind="normal")
        model = Slowed(Linear(("p", "q"), (2.0, -1.0), intercept=0.5, time=(0.0, 1.0)), delay_s=0.15)
        montecarlo_campaign(model, space, 80, seed=9, name="killed",
                            options=CampaignOptions(10, "serial", workdir=sys.argv[1], progress=None))
""")


def test_a_campaign_killed_midway_resumes_to_the_uninterrupted_numbers(tmp_path):
    work = tmp_path / "work"
    script = tmp_path / "campaign.py"
    script.write_text(_KILLED_SCRIPT)
    proc = subprocess.Popen([sys.executable, str(script), str(work)], cwd=ROOT)
    try:
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline and len(list(work.glob("*/chunk-*.nc"))) < 2:
            if proc.poll() is not None:
                pytest.fail(f"the campaign process ended early with status {proc.returncode}")
            time.sleep(0.02)
        os.kill(proc.pid, signal.SIGKILL)
    finally:
        proc.wait()
    done_before = len(list(work.glob("*/chunk-*.nc")))
    assert 2 <= done_before < 8, "the kill must land midway"

    space = ParameterSpace.from_spread(Coefficients(("p", "q"), np.array([1.0, 2.0])), 0.2, kind="normal")
    slowed = Slowed(LINEAR, delay_s=0.15)
    resumed = montecarlo_campaign(slowed, space, 80, seed=9, name="killed",
                                  options=CampaignOptions(10, "serial", workdir=work, progress=None))
    assert len(list(work.glob("*/chunk-*.nc"))) == 8
    uninterrupted = montecarlo_campaign(LINEAR, space, 80, seed=9, name="killed",
                                        options=CampaignOptions(10, "serial", progress=None))
    xr.testing.assert_identical(resumed, uninterrupted)


def test_campaign_key_follows_the_arguments():
    space = _linear_space()
    a = Campaign(LINEAR, space.sample(20, seed=1), CampaignOptions(5, workdir="w"))
    b = Campaign(LINEAR, space.sample(20, seed=1), CampaignOptions(5, workdir="w"))
    c = Campaign(LINEAR, space.sample(20, seed=2), CampaignOptions(5, workdir="w"))
    d = Campaign(LINEAR, space.sample(20, seed=1), CampaignOptions(4, workdir="w"))
    assert a.key == b.key and len({a.key, c.key, d.key}) == 3
    ship = mmg.load_ship("kvlcc2-l7")
    assert fingerprint(ship, ZigZag(20, 20)) == fingerprint(mmg.load_ship("kvlcc2-l7"), ZigZag(20, 20))
    assert fingerprint(ship, ZigZag(20, 20)) != fingerprint(ship, ZigZag(10, 10))


@pytest.fixture(scope="module")
def dask_cluster():
    from distributed import LocalCluster

    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        yield cluster


@pytest.mark.parametrize("kind", ["serial", "local", "dask"])
def test_an_executor_hands_one_task_over_as_a_future(kind, request):
    """``Executor.submit``: the task's result from ``result()`` (the sum of ten 0.1, exactly 1.0 by math.fsum), and its
    error raised there, as each kind's own future does."""
    import math

    from uq.campaign.executors import Executor

    scheduler = request.getfixturevalue("dask_cluster").scheduler_address if kind == "dask" else None
    with Executor("local" if kind == "dask" else kind, scheduler, workers=1) as ex:
        assert ex.submit(math.fsum, [0.1] * 10).result() == 1.0
        failing = ex.submit(math.sqrt, -1.0)
        with pytest.raises(ValueError, match="math domain error"):
            failing.result()


@dataclass(frozen=True)
class KillsItsWorker:
    """A model whose call ends its own process with SIGKILL, as the out-of-memory killer would."""

    def __call__(self, coefficients):
        os.kill(os.getpid(), signal.SIGKILL)


def test_a_worker_killed_from_outside_is_an_error_that_says_so():
    """The pool's own error ("A process in the process pool was terminated abruptly") names neither the campaign nor
    a cause: the campaign's, and a task's handed over with submit, do."""
    from uq.campaign.executors import Executor

    with pytest.raises(CampaignError, match="a worker process of the local pool ended abruptly while the campaign's "
                                            r"chunks \(chunk \d+ among them\) ran \(killed from outside"):
        montecarlo_campaign(KillsItsWorker(), _linear_space(), 64, seed=1,
                            options=CampaignOptions(16, "local", progress=None))
    with Executor("local", workers=1) as ex:
        with pytest.raises(CampaignError, match="ended abruptly while the job's held-out predictions ran"):
            ex.submit(KillsItsWorker(), None, what="the job's held-out predictions").result()


def _without_executor(ds):
    ds = ds.copy()
    ds.attrs.pop("executor", None)
    return ds


def test_dask_gives_the_same_sobol_indices_as_the_local_pool(dask_cluster):
    ship = mmg.load_ship("kvlcc2-l7")
    space = ParameterSpace.from_spread(ship.coefficients, 0.1, names=("Y_v", "N_r"))
    args = (ship, ZigZag(20, 20), space, 8, 1)
    local = run_sobol(*args, n_times=10, options=CampaignOptions(16, "local", workers=2, progress=None))
    dask = run_sobol(*args, n_times=10,
                     options=CampaignOptions(16, scheduler=dask_cluster.scheduler_address, progress=None))
    assert dask.attrs["executor"].startswith("dask")
    xr.testing.assert_identical(_without_executor(local), _without_executor(dask))
    assert {"S1", "ST", "S1_series", "ST_group"} <= set(dask.data_vars)


def test_dask_gives_the_same_monte_carlo_as_serial(dask_cluster):
    from distributed import Client

    space = _linear_space()
    serial = montecarlo_campaign(LINEAR, space, 100, seed=4, options=CampaignOptions(16, "serial", progress=None))
    with Client(dask_cluster) as client:
        dask = montecarlo_campaign(LINEAR, space, 100, seed=4,
                                   options=CampaignOptions(16, scheduler=client, progress=None))
    xr.testing.assert_identical(serial, dask)
