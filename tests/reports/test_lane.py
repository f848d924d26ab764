"""The job's second lane (reports.job.lane): a task in the second process gives what it gives in this one, and the
process goes with an error in the job (a task's error where its result is asked for: tests/uq/test_campaign.py)."""

import os
import time

import numpy as np
import pandas as pd
import psutil
import pytest

import mmg
from reports.job.config import ReportConfig
from reports.job.inputs import read_inputs
from reports.job.lane import design_and_environment, held_out
from reports.job.results import Identified
from reports.job.uncertainty import uncertainty_space
from surrogate import METHODS
from uq import ParameterSpace
from uq.campaign.executors import Executor

HAVE_RUNS = all(mmg.marin_run_path(r).is_file() for r in ("tc_-35", "tc_35", "zz_-20", "zz_20"))


def _pid_after(seconds: float) -> int:
    time.sleep(seconds)
    return os.getpid()


@pytest.fixture(scope="module")
def quick_lsq():
    """The quick budget's least-squares identification of the virtual tank, as the job holds it."""
    config = ReportConfig.quick(holdout_samples=20)
    est = METHODS["lsq"]().fit(read_inputs(config, None, None).frame)
    space, note = uncertainty_space(est)
    return config, Identified("lsq", est, 0.0, est.to_ship(), space, note)


@pytest.mark.slow
@pytest.mark.skipif(not HAVE_RUNS, reason="MARIN and HSVA free-running data not found (set MMGUQ_DATA)")
def test_the_lanes_studies_give_in_the_second_process_the_numbers_they_give_here(quick_lsq):
    """The held-out predictions, the design and the environment study, handed to the second process and run here:
    the same numbers to the last bit."""
    config, lsq = quick_lsq
    box = ParameterSpace.from_spread(lsq.ship.coefficients, config.spread, names=config.sobol_parameters)
    outcomes = {}
    for local in (False, True):
        with Executor("local" if local else "serial", workers=1) as lane:
            held = lane.submit(held_out, lsq, config, None)
            design = lane.submit(design_and_environment, lsq, box, config)
            outcomes[local] = held.result(), design.result()
    (here_held, here_cmp, here_s), (here_design, here_env, _) = outcomes[False]
    (lane_held, lane_cmp, lane_s), (lane_design, lane_env, _) = outcomes[True]
    assert set(here_s) == set(lane_s) == {"holdout"}
    pd.testing.assert_frame_equal(here_held.rows, lane_held.rows, check_exact=True)
    pd.testing.assert_frame_equal(here_cmp.captive, lane_cmp.captive, check_exact=True)
    assert here_held.note == lane_held.note and here_cmp.note == lane_cmp.note
    assert here_design.designed.n_conditions == lane_design.designed.n_conditions
    pd.testing.assert_frame_equal(here_design.designed.plan, lane_design.designed.plan, check_exact=True)
    np.testing.assert_array_equal(here_design.designed.covariance, lane_design.designed.covariance)
    assert here_env.td.keys() == lane_env.td.keys() and here_env.drift.keys() == lane_env.drift.keys()
    for depth, (mean, low, high, n, what) in here_env.td.items():
        assert lane_env.td[depth][:3] == (mean, low, high)
        assert lane_env.td[depth][3:] == (n, what)
    assert lane_env.drift == here_env.drift


def test_the_second_process_goes_with_an_error_in_the_job():
    with pytest.raises(RuntimeError, match="the job failed"):
        with Executor("local", workers=1) as lane:
            pid = lane.submit(_pid_after, 0.0).result()
            assert pid != os.getpid()
            lane.submit(_pid_after, 60.0)  # still running when the job fails
            raise RuntimeError("the job failed")
    assert not psutil.pid_exists(pid) or psutil.Process(pid).status() == psutil.STATUS_ZOMBIE
