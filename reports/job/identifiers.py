"""The job's identification stage: every method of :data:`surrogate.identify.METHODS` on the same captive frame."""

from __future__ import annotations

import os
import sys
import threading
import time
import warnings
from concurrent.futures import ThreadPoolExecutor
from contextlib import contextmanager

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
    """Every warning, whichever thread issues it, recorded into the list of the fit running in that thread
    (``_CURRENT.log``; catch_warnings(record=True) holds one list for all threads)."""
    with warnings.catch_warnings():
        warnings.simplefilter("always")

        def record(message, category, filename, lineno, file=None, line=None):
            getattr(_CURRENT, "log", []).append(f"{category.__name__}: {message}")

        warnings.showwarning = record
        yield


def _fit(method: str, frame: pd.DataFrame, config: ReportConfig) -> tuple[object, list[str], float]:
    """:func:`identify_method` in this thread: the estimator, its notes and warnings, and the thread's CPU time."""
    _CURRENT.log = []
    start = time.thread_time()
    est, notes = identify_method(method, frame, config)
    cpu = time.thread_time() - start
    return est, notes + list(dict.fromkeys(_CURRENT.log)), cpu


def identify_all(inputs: Inputs, config: ReportConfig, stage: Stages, progress: bool) -> dict[str, Identified]:
    """Every identifier on the same frame, side by side on two threads (each seeded on its own: the same
    estimators as one after the other; the fits release the GIL in libsvm and torch), each with its fit's CPU time
    and its uncertainty space."""
    from surrogate import METHODS

    identified = {}
    names = ", ".join(METHOD_NAMES[m] for m in METHODS)
    threads = max(1, min(2, os.cpu_count() or 1))
    with stage(f"identification: {names} on the same captive frame", "identification"), _warnings_by_fit(), \
            ThreadPoolExecutor(threads) as pool:
        # the slowest first (the ANN, then the SVM): least squares, a fraction of a second, follows on the first
        # thread free, so the ANN does not wait for it
        fits = {method: pool.submit(_fit, method, inputs.frame, config) for method in reversed(METHODS)}
        for method in METHODS:
            est, caught, cpu = fits[method].result()
            space, note = uncertainty_space(est)
            identified[method] = Identified(method, est, cpu, est.to_ship(), space, note, caught)
            if progress:
                print(f"      {METHOD_NAMES[method]}: {len(est.coefficients_)} coefficients in {cpu:.1f} s of CPU; "
                      f"{note}", file=sys.stderr, flush=True)
    return identified
