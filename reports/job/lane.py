"""The job's second lane: the stages that read no campaign, and four of the reports, in a process of their own.

The identifiers fit on two threads, and after the SVM only the ANN's is busy; after the Sobol studies the Monte Carlo
stages are short and the reports are written one after another. On two cores the second one would idle meanwhile.
So the local job hands these to a second lane, in this order:

1. as soon as the least-squares set is there: the held-out predictions and the captive prior on the measured runs
   (:func:`held_out`), then the captive-test design and the environment study (:func:`design_and_environment`);
2. after the Sobol studies: sensitivity.md (:func:`write_report`), beside the Monte Carlo stages;
3. after the Monte Carlo stages: validation.md and identification.md (:func:`write_report`), design.md and
   environment.md (:func:`design_reports`), while the main process writes bands.md and zigzag_growth.md.

Each task is a function of its arguments alone (every random step seeded from the config), so a task gives the same
numbers wherever it runs. The lane is a forkserver worker like the campaign pool's (:mod:`uq.campaign.workers`): it
leaves SIGINT and SIGTERM to the main process, is killed with it on an error, and exits when it is gone. With one worker (``--workers 1``: this process
only) or a Dask scheduler, or on one core, the lane is this process: each task runs when it is handed over, in the same
order.
"""

from __future__ import annotations

from pathlib import Path

from reports.job.config import ReportConfig
from reports.job.results import Identified
from uq.campaign.estimate import timed_call
from uq.campaign.executors import Executor
from uq.campaign.workers import available_cores


LANE_NOTE = ("; the held-out predictions, the captive-test design and the environment study in a second process beside "
             "the SVM and ANN fits, and there too the sensitivity, validation, design, environment and identification "
             "reports beside the Monte Carlo stages and the other reports")
"""What the run's footer adds to the executor where the lane is a process of its own."""


def second_lane(workers: int | None, scheduler) -> Executor:
    """The lane: a local pool of one worker where the job has the local cores to itself and two or more of them
    (``workers`` not 1, no Dask scheduler), else this process (a serial executor)."""
    local = workers != 1 and scheduler is None and available_cores() > 1
    return Executor("local" if local else "serial", workers=1)


def held_out(lsq: Identified, config: ReportConfig, folders: list[Path] | None):
    """The held-out predictions of the measured free-running runs (:func:`reports.holdout.compute`; None where there
    are none) and the captive prior on them with the facility transfer (:func:`reports.transfer.compute`), with the
    stage's wall time [s]."""
    from reports import holdout, transfer

    def compute():
        held = holdout.compute(lsq.ship, lsq.estimator, folders, n_samples=config.holdout_samples, seed=config.seed)
        comparison = None if held is None else transfer.compute(
            lsq.ship, lsq.estimator, folders, n_samples=config.holdout_samples, seed=config.seed,
            transfer=config.facility_transfer)
        return held, comparison

    (held, comparison), seconds = timed_call(compute)
    return held, comparison, {"holdout": seconds}


def design_and_environment(lsq: Identified, box, config: ReportConfig):
    """The captive-test design (:func:`reports.captive_design.compute`) and the environment study over the
    least-squares posterior, the box where it has none (:func:`reports.environment.compute`), with their wall times
    [s]."""
    from reports import environment
    from reports.captive_design import compute as compute_design

    design, design_s = timed_call(compute_design, lsq.ship, config.measurement(), config.budget == "quick")
    space = lsq.space if lsq.space is not None else box
    env, env_s = timed_call(environment.compute, lsq.ship, space, config.environment_n, config.seed)
    return design, env, {"design": design_s, "environment": env_s}


def design_reports(results, out: Path):
    """design.md and environment.md into ``out`` (:func:`reports.captive_design.write`, :func:`reports.environment.write`)
    from ``results``' design and environment studies (:func:`design_and_environment`): they read those studies and the
    run's provenance alone, so ``results`` may be the job's before its campaigns. Returns ``{report: (files,
    headline)}``."""
    from reports import captive_design, environment

    return {"captive_design": captive_design.write(results, out), "environment": environment.write(results, out)}


def write_report(name: str, results, out: Path):
    """One report of :mod:`reports` (its module ``name``'s ``write``) into ``out``: ``(files, headline)``."""
    import importlib

    return importlib.import_module(f"reports.{name}").write(results, out)
