"""The job's identifiers fitted side by side on threads (reports.job.identifiers): each fit keeps its own warnings,
whichever thread issues the others' meanwhile."""

import threading
import warnings
from concurrent.futures import ThreadPoolExecutor

from reports.job import identifiers


def test_each_fit_keeps_its_own_warnings(monkeypatch):
    barrier = threading.Barrier(2)

    def fake(method, frame, config):
        for k in range(3):  # the two fits warn in turn, each waiting for the other
            barrier.wait(timeout=10)
            warnings.warn(f"{method} warning {k}", RuntimeWarning)
        warnings.warn(f"{method} warning 0", RuntimeWarning)  # a repeat: kept once
        return method, [f"{method} note"]

    monkeypatch.setattr(identifiers, "identify_method", fake)
    with identifiers._warnings_by_fit(), ThreadPoolExecutor(2) as pool:
        fits = [pool.submit(identifiers._fit, m, None, None) for m in ("svm", "ann")]
        results = [f.result() for f in fits]
    for method, (est, caught, cpu, ended) in zip(("svm", "ann"), results):
        assert est == method and cpu >= 0.0 and ended > 0.0
        assert caught == [f"{method} note"] + [f"RuntimeWarning: {method} warning {k}" for k in range(3)]
    with warnings.catch_warnings(record=True) as after:  # the filters and the display are the caller's again
        warnings.simplefilter("always")
        warnings.warn("outside", UserWarning)
    assert [str(w.message) for w in after] == ["outside"]


def test_a_warning_from_outside_the_fits_is_shown_while_they_run(monkeypatch):
    # the job's campaigns run on the main thread beside the fits: their warnings reach the display, not a fit's list
    shown = []
    monkeypatch.setattr(warnings, "showwarning", lambda message, category, *args, **kw: shown.append(str(message)))
    started, release = threading.Event(), threading.Event()

    def fake(method, frame, config):
        started.set()
        release.wait(timeout=10)
        warnings.warn(f"{method} warning", RuntimeWarning)
        return method, []

    monkeypatch.setattr(identifiers, "identify_method", fake)
    with identifiers._warnings_by_fit(), ThreadPoolExecutor(1) as pool:
        fit = pool.submit(identifiers._fit, "ann", None, None)
        started.wait(timeout=10)
        warnings.warn("from a campaign", UserWarning)
        release.set()
        est, caught, cpu, ended = fit.result()
    assert shown == ["from a campaign"]
    assert caught == ["RuntimeWarning: ann warning"]
