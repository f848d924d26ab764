"""Predicted indices of measured runs with their bands: parameter uncertainty plus the model-form discrepancy.

A band draws coefficient samples from the fit's posterior in the fitted directions (the others
held at the prior mean, as in the fit, so that what they get wrong is counted once, in the
discrepancy; :mod:`surrogate.calibration.index_fit`), simulates them, and adds the Student-t discrepancy
with the kind's degrees of freedom, not by drawing it but exactly: the band's ends are the quantiles of the mixture
of the draws' discrepancy distributions (:func:`mmg.intervals.mixture_interval`); the two parts are reported apart
(``parameter_halfwidth``, ``discrepancy_std``). An index kind no fitted run measured (a turn predicted from
zig-zags) gets a stated discrepancy, never none (:func:`unmeasured_discrepancy`); each row says where its
discrepancy came from (``discrepancy_source``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np
from scipy import stats

from mmg.coefficients import Coefficients
from mmg.intervals import mixture_interval, percentile_interval
from mmg.ship import Ship
from surrogate.calibration.captive_prior import CaptivePrior
from surrogate.calibration.index_fit import NU0, IndexFit
from surrogate.calibration.index_targets import (
    KIND_UNITS, STANDARD_UNCERTAINTY, Target, measured_vector, observation_kinds, simulate_indices, steering_procedure,
)

@dataclass
class IndexPrediction:
    """Predicted indices of some runs: one row per index (run, kind, measured, point, band, parts)."""

    rows: list

    def frame(self):
        import pandas as pd

        return pd.DataFrame(self.rows)


BAND_SAMPLES = 1000
"""Posterior draws per predicted run for its band (``predict_targets``, calibrate's ``--samples``). The band's ends
are the 2.5 % and 97.5 % quantiles of the draws' simulated indices plus the Student-t discrepancy, the latter computed
exactly (:func:`mmg.intervals.mixture_interval`), so what the draws leave uncertain is the parameter part's share:
with 1000 the held-out interval score of calibrate's default (leave-one-run-out over the 13 MARIN and HSVA runs,
benchmarks/holdout_cv.py) is 2.93 / 2.88 / 2.90 at band seeds 1 / 2 / 3, coverage 0.96 at each. With the discrepancy
drawn as well, 1000 draws moved the coverage of the default then (Student-t residuals) 0.92 / 1.00 / 0.96 with the
seed alone (MARIN's two first overshoots lie 0.03-0.08 deg below their bands' lower ends) and 4000 were needed for
0.92 at each (2.88 / 2.87 / 2.90; a calibrate of 12 runs 24-25 s against 18-20 s); 200 drawn, an earlier default,
scored 3.29 / 2.82 / 2.93."""
UNMEASURED_RULES = ("published", "ratio", "zero")
"""What discrepancy an index kind gets that no fitted run measured (:func:`unmeasured_discrepancy`)."""


def unmeasured_discrepancy(kind: str, discrepancy: dict, dof: dict, rule: str = "published") -> tuple[float, float]:
    """(std, degrees of freedom) of the model-form discrepancy of an index ``kind`` no fitted run measured.

    ``"published"`` (the default): the discrepancy estimator of :func:`~surrogate.calibration.index_fit.fit_indices`
    with no residual of that kind, i.e. its prior: the standard uncertainty of the published experiments (REFERENCE
    §3: +-1 deg, +-0.1 Lpp at 95 %, so 0.5 deg, 0.05 Lpp; :data:`~surrogate.calibration.index_targets.STANDARD_UNCERTAINTY`)
    with ``NU0`` degrees of freedom. ``"ratio"``: the measured kinds' discrepancies in units of their standard
    uncertainty, pooled (root mean square weighted by their degrees of freedom), times the kind's standard
    uncertainty, with the pooled degrees of freedom. ``"zero"``: none (the parameter band alone)."""
    if rule not in UNMEASURED_RULES:
        raise ValueError(f"unknown rule {rule!r} for an index kind no fitted run measured "
                         f"(choose one of {', '.join(UNMEASURED_RULES)})")
    if rule == "zero":
        return 0.0, math.inf
    if rule == "ratio" and discrepancy:
        nu = {k: dof.get(k, NU0) for k in discrepancy}
        total = sum(nu.values())
        ratio = math.sqrt(sum(nu[k] * (discrepancy[k] / STANDARD_UNCERTAINTY[k]) ** 2 for k in discrepancy) / total)
        return ratio * STANDARD_UNCERTAINTY[kind], total
    return STANDARD_UNCERTAINTY[kind], NU0


def _fit_discrepancy(fit: IndexFit, kinds, discrepancy, dof, unmeasured: str):
    """The discrepancy std and dof per kind of a fit's prediction, and where each came from (every kind gets one:
    a kind no fitted run measured by :func:`unmeasured_discrepancy`)."""
    discrepancy = dict(fit.discrepancy if discrepancy is None else discrepancy)
    dof = dict(fit.dof if dof is None else dof)
    source = {k: "fitted runs" for k in discrepancy}
    for kind in sorted(set(kinds) - set(discrepancy)):
        discrepancy[kind], dof[kind] = unmeasured_discrepancy(kind, fit.discrepancy, fit.dof, unmeasured)
        source[kind] = f"no fitted run measured it: rule {unmeasured!r}"
    return discrepancy, dof, source


def predict_targets(ship: Ship, fit: IndexFit | None, targets: Sequence[Target], *, prior: CaptivePrior | None = None,
                    procedures: dict | None = None, n_samples: int = BAND_SAMPLES, seed: int = 1, level: float = 0.95,
                    discrepancy: dict | None = None, dof: dict | None = None,
                    unmeasured: str = "published") -> IndexPrediction:
    """Predict ``targets`` with a fit's posterior (or, with ``fit=None``, a ``prior`` as it is), its
    facilities' procedures, its steering and its discrepancy; bands at ``level`` from ``n_samples`` seeded draws
    by the one rule (:mod:`mmg.intervals`: with too few valid draws, their range, ``band_kind`` "range").
    With a fit, an index kind no fitted run measured gets the discrepancy of :func:`unmeasured_discrepancy`
    (``unmeasured``), never none unless asked (``"zero"``); each row says where its discrepancy came from
    (``discrepancy_source``), and each zig-zag's row the procedure that steered it (``steering``, its
    ``reversal_delay_s``). A prior as it is steers as a user would: the standard zig-zag, no neutral helm."""
    targets = tuple(targets)
    kinds = observation_kinds(targets)
    source, steering = {}, {}
    if fit is not None:
        point, draws = fit.coefficients(), fit.sample(n_samples, seed, fitted_only=True)
        procedures = fit.procedures if procedures is None else procedures
        discrepancy, dof, source = _fit_discrepancy(fit, kinds, discrepancy, dof, unmeasured)
        steering = fit.steering
    else:
        point, draws = prior.base, prior.sample(n_samples, seed)
    batch = Coefficients.concat([point, draws])
    values, diverged = simulate_indices(ship, batch, targets, procedures, **steering)
    names = [t.name for t in targets for _ in t.kinds]
    facilities = [t.facility for t in targets for _ in t.kinds]
    steered = [steering_procedure(t, procedures, steering.get("heading_reference", "facility")) for t in targets
               for _ in t.kinds]
    y = measured_vector(targets)
    rng = np.random.default_rng(np.random.SeedSequence(int(seed), spawn_key=(1,)))
    q = (1.0 - level) / 2.0
    rows = []
    for j, kind in enumerate(kinds):
        sims = values[1:, j]
        ok = np.isfinite(sims)
        s = (discrepancy or {}).get(kind, 0.0)
        if fit is not None:
            s *= fit.discrepancy_factor(kind, float(values[0, j]))
        nu = (dof or {}).get(kind, np.inf)
        noise = s * (rng.standard_t(nu, size=sims.size) if np.isfinite(nu) else rng.standard_normal(sims.size))
        # the discrepancy's part exactly (the draws' noise only where too few draws make a range, not an interval)
        band = mixture_interval(sims[ok], s, nu, level, draws=sims[ok] + noise[ok])
        parameter = percentile_interval(sims[ok], level)
        (lo, hi), (plo, phi) = (band.lower, band.upper), (parameter.lower, parameter.upper)
        t_q = stats.t.ppf(1 - q, nu) if np.isfinite(nu) else stats.norm.ppf(1 - q)
        rows.append({"run": names[j], "facility": facilities[j], "kind": kind, "units": KIND_UNITS[kind],
                     "measured": float(y[j]), "predicted": float(values[0, j]), "lower": float(lo),
                     "upper": float(hi), "inside": bool(lo <= y[j] <= hi), "band_kind": band.kind,
                     "band_samples": band.n,
                     "halfwidth": float((hi - lo) / 2), "parameter_halfwidth": float((phi - plo) / 2),
                     "discrepancy_std": float(s), "discrepancy_halfwidth": float(s * t_q),
                     "discrepancy_source": source.get(kind, "none (a captive source as it is)"),
                     "reversal_delay_s": math.nan if steered[j] is None else float(steered[j].reversal_delay_s),
                     "steering": "turn: the rudder put over at execute" if steered[j] is None else steered[j].source,
                     "diverged_samples": int((~ok).sum())})
    return IndexPrediction(rows)
