"""The job's identification stage: every method of :data:`surrogate.identify.METHODS` on the same captive frame."""

from __future__ import annotations

import os
import sys
import threading
import time
import warnings
from concurrent.futures import ThreadPoolExecutor
from contextlib import ExitStack, contextmanager

import pandas as pd

from reports.job.config import ReportConfig
from reports.job.inputs import Inputs
from reports.job.results import Identified
from reports.job.stages import Stages
from reports.job.uncertainty import uncertainty_space
from reports.vocabulary import METHOD_NAMES


def identification_options(frame: pd.DataFrame) -> tuple[dict, list[str]]:
    """Estimator options the frame calls for, with a note for each: without a measured rudder normal
    force, F'_N = -Y'_R from the rudder force in rudder axes (as ``surrogate``'s command line does for HMRI)."""
    rudder = frame["test"].isin(("rudder", "drift_rudder"))
    has_fn = "F_N_prime" in frame.columns and frame.loc[rudder, "F_N_prime"].notna().any()
    if rudder.any() and not has_fn and "Y_R_prime" in frame.columns:
        return {"rudder_force": "rudder_axes"}, [
            "the captive data have no rudder normal force F'_N: taken as -Y'_R (rudder forces read as rudder axes)"]
    return {}, []


def identify_method(method: str, frame: pd.DataFrame, config: ReportConfig) -> tuple[object, list[str]]:
    """One method's fitted estimator and the notes of its options (its warnings go to the caller's filters). The
    SVM's C and epsilon are chosen by cross-validation first where the config says so (:func:`surrogate.identify`)."""
    from surrogate import METHODS, identify

    options, notes = identification_options(frame)
    params = {**config.method_options()[method], **options}
    if method == "svm" and config.tune_svm:
        return identify(frame, method, **params), notes
    return METHODS[method](**params).fit(frame), notes


_CURRENT = threading.local()
"""The warnings list of the fit running in this thread (:func:`_warnings_by_fit`)."""


@contextmanager
def _warnings_by_fit():
    """Every warning a fit's thread issues recorded into that fit's list (``_CURRENT.log``; catch_warnings(record=True)
    holds one list for all threads); a warning from any other thread (the job's campaigns, which run beside the fits)
    is shown as it would be without this, except that the fits' filter ("always") shows a repeat again."""
    with warnings.catch_warnings():
        shown = warnings.showwarning
        warnings.simplefilter("always")

        def record(message, category, filename, lineno, file=None, line=None):
            log = getattr(_CURRENT, "log", None)
            if log is None:
                shown(message, category, filename, lineno, file, line)
            else:
                log.append(f"{category.__name__}: {message}")

        warnings.showwarning = record
        yield


def _fit(method: str, frame: pd.DataFrame, config: ReportConfig) -> tuple[object, list[str], float, float]:
    """:func:`identify_method` in this thread: the estimator, its notes and warnings, the thread's CPU time, and when
    it ended (``time.perf_counter``)."""
    _CURRENT.log = []
    start = time.thread_time()
    try:
        est, notes = identify_method(method, frame, config)
        return est, notes + list(dict.fromkeys(_CURRENT.log)), time.thread_time() - start, time.perf_counter()
    finally:
        del _CURRENT.log


class Identification:
    """Every identifier of :data:`surrogate.identify.METHODS` on the same frame, fitting side by side on two threads
    (each seeded on its own: the same estimators as one after the other; the fits release the GIL in libsvm and
    torch) while the caller goes on: :meth:`identified` waits for one method, :meth:`all` for every one. Least squares,
    a fraction of a second, goes first on the second thread, the SVM after it, the ANN (the slowest) on the first, so
    whatever needs only the least-squares set (the job's Sobol studies and held-out predictions) starts at once.

    A context manager: leaving it waits for the fits still running. Each method's line (its CPU time, its
    uncertainty) is printed once it is collected, in :data:`METHODS`' order."""

    ORDER = ("ann", "lsq", "svm")
    """Submission order: the ANN on the first thread, least squares then the SVM on the second."""

    def __init__(self, inputs: Inputs, config: ReportConfig, stage: Stages, progress: bool):
        from surrogate import METHODS

        self.methods, self.progress, self.provenance = tuple(METHODS), progress, stage.provenance
        names = ", ".join(METHOD_NAMES[m] for m in self.methods)
        stage.announce(f"identification: {names} on the same captive frame")
        self._stack = ExitStack()
        self._stack.enter_context(_warnings_by_fit())
        pool = self._stack.enter_context(ThreadPoolExecutor(max(1, min(2, os.cpu_count() or 1))))
        self.start = time.perf_counter()
        order = [m for m in self.ORDER if m in self.methods] + [m for m in self.methods if m not in self.ORDER]
        self._fits = {method: pool.submit(_fit, method, inputs.frame, config) for method in order}
        self._done: dict[str, Identified] = {}
        self._ended: dict[str, float] = {}

    def identified(self, method: str) -> Identified:
        """One method's outcome, waiting for its fit (and printing the lines of the methods before it)."""
        for m in self.methods[:self.methods.index(method) + 1]:
            if m not in self._done:
                est, caught, cpu, self._ended[m] = self._fits[m].result()
                space, note = uncertainty_space(est)
                self._done[m] = Identified(m, est, cpu, est.to_ship(), space, note, caught)
                if self.progress:
                    print(f"      {METHOD_NAMES[m]}: {len(est.coefficients_)} coefficients in {cpu:.1f} s of CPU; "
                          f"{note}", file=sys.stderr, flush=True)
        return self._done[method]

    def all(self) -> dict[str, Identified]:
        """Every method's outcome, in :data:`METHODS`' order; the stage's wall time (its start to the last fit's
        end) is recorded as ``identification``."""
        self.identified(self.methods[-1])
        self.close()
        self.provenance.wall_times["identification"] = max(self._ended.values()) - self.start
        return dict(self._done)

    def close(self) -> None:
        self._stack.close()

    def __enter__(self) -> "Identification":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def identify_all(inputs: Inputs, config: ReportConfig, stage: Stages, progress: bool) -> dict[str, Identified]:
    """Every identifier on the same frame, side by side (:class:`Identification`), each with its fit's CPU time and its
    uncertainty space."""
    with Identification(inputs, config, stage, progress) as identification:
        return identification.all()
