"""The job's model form: how far each identified set's predictions lie from the measured free-running runs.

Each set (least squares, SVM, ANN) is simulated through every MARIN and HSVA run found, at the run's
approach speed, each zig-zag steered as its facility steers (the index fit's simulation,
:func:`surrogate.calibration.index_targets.simulate_indices`). Per index kind (first and second
overshoot, advance, tactical diameter) its residuals e_i = measured - predicted give the model-form
discrepancy with the index fit's estimator and nothing fitted (no leverage):
sigma^2 = (NU0 u^2 + sum e_i^2) / (NU0 + n), NU0 pseudo-observations at the standard uncertainty u of
the published experiments (±1 deg, ±0.1 Lpp read as 95 %: 0.5 deg, 0.05 Lpp;
:mod:`surrogate.calibration.index_fit`), and NU0 + n degrees of freedom. That is what
a band of that set's prediction needs beside its parameter part: the error of the set on free-running
runs that the captive data's noise does not explain. The runs a report compares with are among
those residuals (in-sample), which the band's description says.
"""

from __future__ import annotations

import math

import numpy as np

from mmg.coefficients import PARAMETERS, Coefficients
from uq.space.model_form import NO_ESTIMATE, ModelForm, ModelFormTerm


LEFT_OUT = "parameter only: the model form was left out (mmguq report --no-model-form)"


def _full_set(coefficients: Coefficients) -> Coefficients:
    return Coefficients.from_mapping(coefficients.to_dict(), PARAMETERS)


def residual_terms(errors: dict[str, np.ndarray], label: str, runs: dict[str, list[str]]) -> dict[str, ModelFormTerm]:
    """The model-form term of each index kind from a set's residuals ``errors`` ``{kind: measured - predicted}``
    (module docstring); ``runs`` names the runs of each kind."""
    from surrogate.calibration.index_fit import NU0
    from surrogate.calibration.index_targets import INDEX_KINDS, KIND_UNITS, PUBLISHED_UNCERTAINTY, STANDARD_UNCERTAINTY

    output = {kind: index for kinds in INDEX_KINDS.values() for kind, index in kinds.items()}
    terms = {}
    for kind, e in errors.items():
        e = e[np.isfinite(e)]
        u = STANDARD_UNCERTAINTY[kind]
        std = math.sqrt((NU0 * u**2 + float(np.sum(e**2))) / (NU0 + e.size))
        source = (f"the {label} set's residuals on {e.size} measured runs ({', '.join(runs[kind])}; the runs "
                  f"compared with among them) with {NU0:g} pseudo-observations at {u:g} {KIND_UNITS[kind]}, the standard "
                  f"uncertainty of the published ±{PUBLISHED_UNCERTAINTY[kind]:g} {KIND_UNITS[kind]} read as 95 %")
        terms[output[kind]] = ModelFormTerm(output[kind], std, NU0 + e.size, source, KIND_UNITS[kind])
    return terms


def set_model_forms(sets: dict, labels: dict[str, str], folders=None) -> tuple[dict[str, ModelForm], str]:
    """Each set's model form (``sets``: method -> :class:`mmg.Ship`) from the measured runs found, and a note;
    without measured runs, each band is parameter only and says why."""
    from reports.holdout import available_runs
    from surrogate.calibration.index_targets import facility_procedures, measured_vector, observation_kinds, simulate_indices

    ship = next(iter(sets.values()))
    targets, missing = available_runs(ship, folders)
    if not targets:
        reason = f"{NO_ESTIMATE} (no measured free-running runs found; set MMGUQ_DATA)"
        return {m: ModelForm(missing=reason) for m in sets}, "no measured free-running runs found"
    batch = Coefficients.concat([_full_set(s.coefficients) for s in sets.values()])
    values, _ = simulate_indices(ship, batch, targets, facility_procedures(targets))
    kinds = np.array(observation_kinds(targets))
    names = np.array([t.name for t in targets for _ in t.kinds])
    y = measured_vector(targets)
    runs = {k: list(names[kinds == k]) for k in dict.fromkeys(kinds)}
    forms = {}
    for i, method in enumerate(sets):
        errors = {k: y[kinds == k] - values[i, kinds == k] for k in runs}
        forms[method] = ModelForm(residual_terms(errors, labels[method], runs),
                                  missing=f"{NO_ESTIMATE} (the measured runs give none for it)")
    note = f"{len(targets)} measured runs" + (f"; not found: {', '.join(missing)}" if missing else "")
    return forms, note
