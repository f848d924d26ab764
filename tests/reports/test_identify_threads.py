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
    for method, (est, caught, cpu) in zip(("svm", "ann"), results):
        assert est == method and cpu >= 0.0
        assert caught == [f"{method} note"] + [f"RuntimeWarning: {method} warning {k}" for k in range(3)]
    with warnings.catch_warnings(record=True) as after:  # the filters and the display are the caller's again
        warnings.simplefilter("always")
        warnings.warn("outside", UserWarning)
    assert [str(w.message) for w in after] == ["outside"]
