"""The ``mmguq calibrate`` job (``--method indices``, the default): fit runs, predict others with bands, write the set.

:func:`run_index_calibration` reads the runs, fits the index calibration
(:mod:`surrogate.calibration.index_fit`) with a captive prior scaled by ``prior_scale``, predicts
the fitted and held-out runs, and writes the calibrated set (:func:`calibration_file`) with its
posterior as ``[covariance]`` and the model-form discrepancy as ``[discrepancy]``; it warns about each
calibrated coefficient outside its plausibility range (:mod:`mmg.io.plausibility`), and the file records them
(``[plausibility]``).

The turns are predicted per kind by default (:data:`DEFAULT_TURNS`): from a second fit of the same runs in which only
the directions that leave the 35 deg turns unchanged are fitted, its prior with the propeller's yaw moment N'_P0
(:data:`TURN_ASYMMETRY`, balanced at each run's approach helm), the zig-zags from the calibrated set. The file holds
that second set as ``[manoeuvre_sets.turning]`` (:mod:`mmg.io.coeffile`), which every turning circle simulated from
the file takes (``mmguq simulate``, ``montecarlo`` and ``sobol --from``); every other manoeuvre takes the main set.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

from mmg.coefficients import ASYMMETRY, NEUTRAL_TRIM, PROPELLER_TERMS
from mmg.io.plausibility import check_identified, implausible_coefficients, plausibility_table
from mmg.ship import Ship
from surrogate.calibration.captive_prior import CaptivePrior, captive_prior
from surrogate.calibration.held_out import (
    TRANSFER_STEERING_TEXT, check_steering, check_turns, predict_in_order, steer_groups, summarise,
)
from surrogate.calibration.index_fit import FITTED, NU0, RUN_STEERING, IndexFit, fit_indices, residual_form
from surrogate.calibration.index_prediction import BAND_SAMPLES, predict_targets
from surrogate.calibration.index_targets import COVERAGE_FACTOR, PUBLISHED_UNCERTAINTY, target_of

DEFAULT_PRIOR_SCALE = 2.5
"""The captive prior's standard deviations are multiplied by this before the fit: the HMRI least-squares covariance
holds the regressions' noise only, not how far a free-running model is from the captive one. Chosen by the held-out
interval score of leave-one-run-out cross-validation over the 13 MARIN and HSVA runs (benchmarks/holdout_cv.py), mean
of band seeds 1 / 2 / 3, with calibrate's other defaults (each run's course and approach helm, per-kind turns, the
discrepancy prior at the published figures read as 95 %,
:data:`~surrogate.calibration.index_targets.COVERAGE_FACTOR`; 1000 draws a band,
:data:`~surrogate.calibration.index_prediction.BAND_SAMPLES`, the discrepancy drawn): 2.83 at 2.5 with Student-t
residuals (8 degrees of freedom, the default then), 3.03 at 3, 3.08 at 2; Gaussian residuals 2.89 at 2.5, 2.90
at 3, 3.14 at 2 (with 200 draws 3.01, 3.14, 3.19; 3.05, 3.06, 3.27). At 2.5 the held-out overshoots are 0.38 / 0.52
deg off (0.39 / 0.52 at 2, 0.37 / 0.53 at 3; Gaussian at 2.5 0.39 / 0.48), their bands' median half-width 2.7-2.8x
that. Before the 95 % reading (the ± a
standard deviation) it was chosen the same way: 3.87 at 2.5 with Student-t residuals, 4.12 at 3, 4.63 at 2. Issue 15
chose 2 among 1, 2, 3 and 10 with its steering (6.16 at 2, 6.58 at 3, 7.48 at 10, 7.91 at 1). With the turning set's
N'_P0 and the balanced neutral helm (:data:`TURN_ASYMMETRY`) and the bands' model-form part computed exactly
(:func:`mmg.intervals.mixture_interval`, 1000 draws), the mean over band seeds 1 / 2 / 3 is 2.90 at 2.5 with Gaussian
residuals (:data:`~surrogate.calibration.index_fit.RESIDUAL_DOF`), 2.91 at 3, 3.14 at 2; Student-t (8) 2.94 at 2.5,
3.08 at 3, 3.01 at 2 (benchmarks/results/holdout_cv_exact_bands.json)."""


DEFAULT_TURNS = "turn-neutral"
"""How calibrate predicts turning circles (:data:`~surrogate.calibration.held_out.TURN_TREATMENTS`): from the
turn-neutral fit of the same runs. Chosen by leave-one-run-out over the 13 MARIN and HSVA runs
(benchmarks/holdout_cv.py ``@per-kind`` against the calibrated set itself): with calibrate's other defaults,
advance and tactical diameter MAE 0.025 / 0.101 Lpp against 0.127 / 0.322 (the captive prior's 0.126 / 0.133), the
overshoots unchanged, interval score 3.29 against 5.94 at band seed 1 (before the 95 % reading of the published
uncertainty: 0.030 / 0.097 against 0.102 / 0.261, 3.70 against 3.83); at prior scale 2 with Gaussian residuals
0.059 / 0.088 against 0.105 / 0.271, 4.63 / 5.00 / 5.22 against 4.67 / 5.07 / 5.29 at band seeds 1 / 2 / 3. With one turn per
side, the held-out turn is predicted from the other side's, which the fitted asymmetry gets the wrong way round; the
zig-zags' information on the turns does not transfer, so the turns keep the captive prior's."""
TURN_ASYMMETRY = ("N_P0",)
"""The single screw's terms the turning set's prior adds (:func:`turn_calibration_prior`): the propeller's yaw moment
N'_P0 with the HMRI static rudder tests' estimate (-0.0174 +- 0.0035, times the prior scale), each run's rudder
neutral angle the one at which the set runs straight at the run's approach helm with that moment
(:data:`~surrogate.calibration.index_fit.RUN_STEERING`'s balanced neutral helm, so that the moment the approach helm
balanced is not applied on top of it). Chosen by leave-one-run-out over the 13 MARIN and HSVA runs
(benchmarks/holdout_cv.py ``+turns-NP0-hmri@helm-balanced``, band seeds 1 / 2 / 3, 1000 draws): advance and tactical
diameter MAE 0.014 / 0.057 Lpp against 0.025 / 0.101 without it (the captive prior's 0.126 / 0.133), the zig-zags
unchanged (the main fit does not take it), interval score 2.92 / 2.72 / 2.77 against 2.94 / 2.73 / 2.81; fitted to
HSVA's nine zig-zags, MARIN's turns come out within 5 % (advance -4.0 / -3.0 %, TD -2.2 / -4.6 %, tc_35 / tc_-35,
all four inside their bands) against -3.9 / -3.7 % and -1.7 / -5.7 %. The same moment in both fits (``+NP0-hmri``)
scores 2.99 / 2.91 / 2.79, the zig-zags' first overshoots 0.37 against 0.38 deg, the second 0.52 against 0.52; with
each run's approach helm as the neutral angle and the moment on top (the double count), TD 0.036 Lpp, 2.90 / 2.70 /
2.77; with a neutral angle that balances the moment alone (no drift), 0.079 Lpp."""
TURN_RULE = ("turning circles take the turn-neutral fit of the same runs (only the coefficient directions that leave "
             "the 35 deg turns unchanged fitted), its prior with the propeller's yaw moment N'_P0 of the HMRI static "
             "rudder tests and each sample's rudder neutral angle the one at which it runs straight at the approach "
             "helm (neutral_angle_trim): leave-one-run-out over the MARIN and HSVA runs predicts the turns better so "
             "(advance and TD MAE 0.014 / 0.057 Lpp against 0.127 / 0.322 from the main set, 0.025 / 0.101 without "
             "N'_P0)")
"""What ``[manoeuvre_sets.turning]`` says of itself."""

BAND_FLOOR = 1e-6
"""The share of the prior's variance :func:`band_covariance` keeps in the directions the runs did not determine, so
that it is positive definite (their std is 1e-3 of the prior's: they barely move a band)."""


def band_covariance(fit: IndexFit) -> np.ndarray:
    """The covariance of the coefficients that calibrate's index bands vary (:meth:`IndexFit.sample` with
    ``fitted_only``): the posterior in the fitted directions, and :data:`BAND_FLOOR` times the prior in the others,
    whose error the model-form discrepancy holds."""
    V, L = fit.directions, fit.whitening
    Ck = fit.fitted_covariance_z if V.shape[1] else np.zeros((0, 0))
    cov_z = V @ Ck @ V.T + BAND_FLOOR * (np.eye(len(fit.names)) - V @ V.T)
    return L @ cov_z @ L.T


def calibration_prior(prior, ship: Ship, *, seed: int = 1, prior_scale: float = DEFAULT_PRIOR_SCALE,
                      asymmetry: Sequence[str] = ()) -> CaptivePrior:
    """The prior the index fit starts from: ``prior`` (a :class:`CaptivePrior`, or a source of
    :func:`~surrogate.calibration.captive_prior.captive_prior`) on :data:`~surrogate.calibration.index_fit.FITTED`
    and the single screw's ``asymmetry`` terms asked for, every std times ``prior_scale``. An asymmetry term the
    prior does not carry (a file from ``mmguq identify --asymmetry`` does) gets the HMRI static rudder tests'
    estimate (:func:`surrogate.identification.asymmetry.hmri_asymmetry`; said in the label)."""
    unknown = [n for n in asymmetry if n not in ASYMMETRY]
    if unknown:
        raise ValueError(f"unknown asymmetry terms {', '.join(unknown)} (choose from {', '.join(ASYMMETRY)})")
    base = prior if isinstance(prior, CaptivePrior) else captive_prior(prior, ship, seed=seed)
    missing = [n for n in asymmetry if n not in base.names]
    if missing:
        from surrogate.identification.asymmetry import hmri_asymmetry

        base = base.with_normals(hmri_asymmetry().prior(missing),
                                 f"{', '.join(missing)}: the HMRI static rudder tests (surrogate.identification.asymmetry)")
    return base.extended(FITTED).subset(FITTED + tuple(asymmetry)).scaled(prior_scale)


def turn_calibration_prior(prior, ship: Ship, *, seed: int = 1, prior_scale: float = DEFAULT_PRIOR_SCALE,
                           asymmetry: Sequence[str] = (), turn_asymmetry: Sequence[str] = TURN_ASYMMETRY
                           ) -> CaptivePrior:
    """The prior of the turn-neutral fit that predicts the turns: :func:`calibration_prior` with the
    ``turn_asymmetry`` terms (:data:`TURN_ASYMMETRY`) added to ``asymmetry``."""
    terms = tuple(asymmetry) + tuple(t for t in turn_asymmetry if t not in asymmetry)
    return calibration_prior(prior, ship, seed=seed, prior_scale=prior_scale, asymmetry=terms)


def check_turn_asymmetry(turn_asymmetry: Sequence[str], turns: str, fit_options: dict) -> None:
    """Refuse turn asymmetry terms where no turning set takes them (``turns="calibrated"``) or where each run's neutral
    angle is not balanced against them (a neutral helm other than ``"balanced"``: the moment would act on top of the
    approach helm that balanced it, or, with no neutral helm, on a straight approach that never held it)."""
    unknown = [n for n in turn_asymmetry if n not in PROPELLER_TERMS]
    if unknown:
        raise ValueError(f"turn asymmetry terms are the single screw's {', '.join(PROPELLER_TERMS)}, got "
                         f"{', '.join(unknown)}")
    if not turn_asymmetry:
        return
    if turns == "calibrated":
        raise ValueError(f"turn asymmetry ({', '.join(turn_asymmetry)}) is the turning set's, and turns='calibrated' "
                         "has none: give turns='turn-neutral' or no turn asymmetry")
    helm = fit_options.get("neutral_helm", RUN_STEERING["neutral_helm"])
    if helm != "balanced":
        raise ValueError(f"turn asymmetry ({', '.join(turn_asymmetry)}) needs each run's neutral angle balanced "
                         f"against it (neutral_helm='balanced'), got neutral_helm={helm!r}: give no turn asymmetry")


def _band_table(fit: IndexFit) -> dict:
    return {"names": list(fit.names), "matrix": band_covariance(fit).tolist(),
            "meaning": "the coefficients' covariance calibrate's index bands vary with the "
                       "[discrepancy]: the posterior in the fitted directions, "
                       f"{BAND_FLOOR:g} x the prior in the others (mmguq montecarlo and sobol "
                       "--from use it with the model form, [covariance] without)"}


def turning_set(turn_fit: IndexFit, ship: Ship) -> dict:
    """``[manoeuvre_sets.turning]`` of a calibrated file: the turn-neutral fit's values, posterior, discrepancy and
    band covariance (:data:`TURN_RULE`). Where the fit took the single screw's Y'_P0 or N'_P0 (:data:`TURN_ASYMMETRY`)
    with the balanced neutral helm, the set derives each sample's delta_0 (:data:`mmg.coefficients.NEUTRAL_TRIM`: the
    angle at which it runs straight at zero helm, as each fitted run did at its approach helm); its delta_0 is that
    angle at the mean, for a reader that does not apply the rule."""
    values = {n: float(v) for n, v in zip(turn_fit.names, turn_fit.mean)}
    if turn_fit.steering.get("neutral_helm") == "balanced" and set(PROPELLER_TERMS) & set(turn_fit.names):
        from mmg.model.forces import balancing_neutral_angle

        mean = turn_fit.coefficients()
        values.update({"delta_0": float(balancing_neutral_angle(ship.particulars, mean.columns(), 0.0)[0]),
                       NEUTRAL_TRIM: 1.0})
    return {"manoeuvres": ["turning"], "description": TURN_RULE,
            "coefficients": values,
            "covariance": {"names": list(turn_fit.names), "matrix": turn_fit.covariance.tolist()},
            "discrepancy": {k: float(v) for k, v in turn_fit.discrepancy.items()},
            "calibration": {"fitted_directions": int(turn_fit.directions.shape[1]),
                            "discrepancy_dof": {k: float(v) for k, v in turn_fit.dof.items()},
                            "band_covariance": _band_table(turn_fit), "notes": list(turn_fit.notes),
                            "plausibility": plausibility_table(turn_fit.coefficients().to_dict())}}


def discrepancy_prior(fit: IndexFit) -> dict:
    """What the fit's discrepancy was pooled with (:mod:`surrogate.calibration.index_fit`): the prior std per kind,
    its pseudo-observations and where the std comes from."""
    scale = float(fit.options.get("discrepancy_prior_scale", 1.0))
    return {"std": dict(fit.discrepancy_prior),
            "pseudo_observations": NU0,
            "rule": (f"{scale:g} x " if scale != 1.0 else "") + "the standard uncertainty of the published experiments "
                    f"(+-{PUBLISHED_UNCERTAINTY['os1']:g} deg, +-{PUBLISHED_UNCERTAINTY['advance']:g} Lpp read as "
                    f"expanded uncertainties at 95 %, coverage factor {COVERAGE_FACTOR:g})"}


def calibration_file(fit: IndexFit, ship: Ship, runs: Sequence[str], seed: int, turn_fit: IndexFit | None = None):
    """The fitted set as a coefficient file (:mod:`mmg.io.coeffile`): the posterior as ``[covariance]``,
    the discrepancy per index kind as ``[discrepancy]`` (std, with its degrees of freedom in
    ``[calibration.discrepancy_dof]``, the prior it was pooled with in ``[calibration.discrepancy_prior]``), the
    covariance the bands vary with it (``[calibration.band_covariance]``,
    :func:`band_covariance`), the facilities' steering procedures and the fit's provenance; ``turn_fit``, the set the
    turning circles take (:func:`turning_set`), as ``[manoeuvre_sets.turning]``."""
    from mmg.io import coeffile

    prior_std = np.sqrt(np.diag(fit.prior.covariance))
    sources = {n: f"prior: {fit.prior.label}" for n in fit.coefficients().names}
    for j, n in enumerate(fit.names):
        sources[n] = (f"index fit to free-running runs {', '.join(runs)} (posterior std {fit.std[j]:.3g}); "
                      f"prior {fit.prior.mean[j]:.6g} +- {prior_std[j]:.3g}")
    calibration = {
        "method": "indices (surrogate.calibration.index_fit)", "fit_runs": list(runs), "prior": fit.prior.label,
        "seed": int(seed), "fitted_directions": int(fit.directions.shape[1]),
        "information_eigenvalues": [float(x) for x in fit.information],
        "discrepancy_dof": {k: float(v) for k, v in fit.dof.items()},
        "discrepancy_prior": discrepancy_prior(fit),
        "band_covariance": _band_table(fit), "turns": "calibrated" if turn_fit is None else DEFAULT_TURNS,
        "procedures": {f: vars(p) for f, p in fit.procedures.items()},
        "steering": dict(fit.steering), "residuals": residual_form(fit.options.get("residual_dof")),
        "options": _plain(fit.options), "notes": list(fit.notes),
    }
    return coeffile.CoefficientFile(
        coefficients=fit.coefficients(), name=f"{ship.name}-calibrated",
        description=(f"{ship.coefficient_set} with {', '.join(fit.names)} fitted to the indices of free-running runs "
                     f"{', '.join(runs)}. [covariance]: the posterior in the directions the runs determine, the prior "
                     "in the others (what is known of the coefficients); calibrate's index bands vary the determined "
                     "directions only and add the model-form [discrepancy], which holds what the others get wrong"
                     + ("" if turn_fit is None else f". [manoeuvre_sets.turning]: {TURN_RULE}")),
        ship=ship.name, sources=sources, status={n: "calibrated" if n in fit.names else "prior" for n in sources},
        std={n: float(s) for n, s in zip(fit.names, fit.std)}, covariance=(fit.names, fit.covariance),
        discrepancy={k: float(v) for k, v in fit.discrepancy.items()},
        tables={"calibration": calibration, "plausibility": plausibility_table(fit.coefficients().to_dict()),
                **({} if turn_fit is None else {coeffile.MANOEUVRE_SETS: {"turning": turning_set(turn_fit, ship)}})})


def check_run_lists(fit_runs: Sequence[str], predict_runs: Sequence[str] = ()) -> list[str]:
    """The runs to fit and to predict, checked: at least one to fit, none named twice in a list (``ValueError``);
    returns the runs named in both, whose predictions are of fitted runs, not held-out tests (the caller says so)."""
    if not [n for n in fit_runs if str(n).strip()]:
        raise ValueError("calibrate needs at least one run to fit (--fit tc_35,zz_20 or files)")
    for option, names in (("--fit", fit_runs), ("--predict", predict_runs)):
        twice = sorted({n for n in names if list(names).count(n) > 1})
        if twice:
            raise ValueError(f"{option} names {', '.join(twice)} twice: each run is fitted or predicted once")
    return [n for n in predict_runs if n in fit_runs]


def run_index_calibration(fit_runs: Sequence[str], predict_runs: Sequence[str] = (), *, ship: Ship,
                          folders=None, prior="hmri", prior_scale: float = DEFAULT_PRIOR_SCALE, out=None,
                          seed: int = 1, n_samples: int = BAND_SAMPLES, asymmetry: Sequence[str] = (),
                          fit_options: dict | None = None, unmeasured: str = "published",
                          turns: str = DEFAULT_TURNS, turn_asymmetry: Sequence[str] | None = None,
                          transfer_steering: str = "own-facility") -> dict:
    """Fit ``fit_runs`` (names or files, :func:`mmg.io.runs.find_run`), predict ``predict_runs``
    with bands; write the calibrated set to ``out``. Returns a plain report (JSON-ready).

    ``asymmetry``: the single screw's terms to fit as well, in both fits (:func:`calibration_prior`; none by default:
    cross-validation does not keep them in the main fit, :data:`TURN_ASYMMETRY`); ``fit_options``: keyword arguments of
    :func:`~surrogate.calibration.index_fit.fit_indices` (its steering defaults to
    :data:`~surrogate.calibration.index_fit.RUN_STEERING`); ``unmeasured``: the discrepancy rule of an index kind
    no fitted run measured (:func:`~surrogate.calibration.index_prediction.unmeasured_discrepancy`); ``turns``: how
    the turning circles are predicted and which set the file gives them (:data:`DEFAULT_TURNS`, ``"calibrated"``: the
    main set, one fit); ``turn_asymmetry``: the single screw's terms the turning set's prior adds
    (:data:`TURN_ASYMMETRY` by default with per-kind turns and the balanced neutral helm, none otherwise; the file's
    turning set then derives each sample's delta_0, :data:`mmg.coefficients.NEUTRAL_TRIM`); ``transfer_steering``: how
    a predicted zig-zag of a facility no fitted zig-zag came from is steered
    (:data:`~surrogate.calibration.held_out.TRANSFER_STEERING`: by default with its facility's procedure measured on
    the other predicted zig-zags of that facility; each row says which, ``steering``)."""
    from mmg.io import coeffile
    from mmg.io.runs import read_run_for

    from mmg.io.plausibility import check_positive

    fit_runs, predict_runs = list(fit_runs), list(predict_runs)
    both = check_run_lists(fit_runs, predict_runs)
    options = dict(fit_options or {})
    check_turns(turns, options)
    check_steering(transfer_steering)
    if turn_asymmetry is None:
        default_helm = options.get("neutral_helm", RUN_STEERING["neutral_helm"]) == "balanced"
        turn_asymmetry = TURN_ASYMMETRY if turns != "calibrated" and default_helm else ()
    turn_asymmetry = tuple(turn_asymmetry)
    check_turn_asymmetry(turn_asymmetry, turns, options)
    prior_scale = check_positive("prior_scale", prior_scale, "")
    base = calibration_prior(prior, ship, seed=seed, prior_scale=prior_scale, asymmetry=asymmetry)
    turn_base = (turn_calibration_prior(prior, ship, seed=seed, prior_scale=prior_scale, asymmetry=asymmetry,
                                        turn_asymmetry=turn_asymmetry) if turn_asymmetry else base)
    runs = {n: read_run_for(n, ship.particulars.Lpp, folders) for n in dict.fromkeys(fit_runs + predict_runs)}
    targets = {n: target_of(r, n) for n, r in runs.items()}
    fitted_targets = [targets[n] for n in fit_runs]
    fit = fit_indices(ship, fitted_targets, base, **options)
    turn_fit = (fit_indices(ship, fitted_targets, turn_base, **{**options, "turn_neutral": True})
                if turns != "calibrated" else None)
    check_identified(fit.coefficients().to_dict(), "calibrated set")  # warns about each coefficient outside its
    # plausibility range
    if turn_fit is not None:
        check_identified(turn_fit.coefficients().to_dict(), "calibrated turning set")

    def turn_of(name):  # whether the turning set predicts the run
        return turn_fit is not None and targets[name].manoeuvre == "turning"

    def rows_of(names):
        groups = steer_groups([(fit, [targets[n] for n in names if not turn_of(n)], None),
                               (turn_fit, [targets[n] for n in names if turn_of(n)], None)],
                              [targets[n] for n in names], transfer_steering)
        return [{**r, "set": "turning" if turn_of(r["run"]) else "main"}
                for r in predict_in_order(ship, groups, names, n_samples=n_samples, seed=seed, unmeasured=unmeasured)]

    fitted, predicted = rows_of(fit_runs), rows_of(predict_runs)
    for row in fitted:  # how much each fitted index counted: its Student-t weight in the fit that predicts it
        row["residual_weight"] = (turn_fit if row["set"] == "turning" else fit).residual_weight(row["run"], row["kind"])
    prior_rows = predict_targets(ship, None, list(targets.values()), prior=base, n_samples=n_samples, seed=seed).rows
    prior_point = {(r["run"], r["kind"]): r["predicted"] for r in prior_rows}
    for row in fitted + predicted:
        row["prior"] = prior_point[(row["run"], row["kind"])]
    for row in predicted:
        row["held_out"] = row["run"] not in both
    report = _report(fit, base, ship, fit_runs, predict_runs, seed, fitted, predicted, both, turn_fit, turn_base,
                     transfer_steering)
    if out is not None:
        report["out"] = str(coeffile.write(out, calibration_file(fit, ship, fit_runs, seed, turn_fit)))
    return report


def _estimate(fit: IndexFit, base: CaptivePrior) -> list[dict]:
    prior_std = np.sqrt(np.diag(base.covariance))
    return [{"name": n, "prior": float(base.mean[j]), "estimate": float(fit.mean[j]), "std": float(fit.std[j]),
             "prior_std": float(prior_std[j]), "drift": float((fit.mean[j] - base.mean[j]) / prior_std[j])}
            for j, n in enumerate(fit.names)]


def _report(fit: IndexFit, base: CaptivePrior, ship: Ship, fit_runs, predict_runs, seed, fitted, predicted,
            both, turn_fit: IndexFit | None = None, turn_base: CaptivePrior | None = None,
            transfer_steering: str = "own-facility") -> dict:
    """calibrate's report (JSON-ready); ``both``: the runs fitted and predicted (not held-out tests); ``turn_fit``:
    the set the turning circles take (None: the main set), ``turn_base`` its prior (default ``base``)."""
    held_out = [row for row in predicted if row["held_out"]]
    steering = ("each zig-zag checked about its own approach course" if fit.steering["heading_reference"] == "course"
                else "each zig-zag checked about its facility's mean heading offset")
    helm = {True: "each run's rudder neutral angle the helm it held on its approach",
            "balanced": "each run's rudder neutral angle the one at which the set runs straight at the helm it held on "
                        "its approach, with its propeller moment"}.get(fit.steering["neutral_helm"], "no neutral helm")
    return {
        "ship": ship.name, "prior": base.label, "fit_runs": fit_runs, "predict_runs": predict_runs, "seed": seed,
        "estimate": _estimate(fit, base),
        "turns": {"treatment": "calibrated", "rule": "turning circles take the main set"} if turn_fit is None else {
            "treatment": DEFAULT_TURNS, "rule": TURN_RULE, "estimate": _estimate(turn_fit, turn_base or base),
            "prior": (turn_base or base).label,
            "fitted_directions": int(turn_fit.directions.shape[1]), "discrepancy": dict(turn_fit.discrepancy),
            "discrepancy_dof": dict(turn_fit.dof),
            "plausibility": implausible_coefficients(turn_fit.coefficients().to_dict())},
        "fitted_directions": int(fit.directions.shape[1]),
        "information_eigenvalues": [float(x) for x in fit.information],
        "discrepancy": dict(fit.discrepancy), "discrepancy_dof": dict(fit.dof),
        "procedures": {f: vars(p) for f, p in fit.procedures.items()},
        "steering": dict(fit.steering), "transfer_steering": transfer_steering,
        "residuals": residual_form(fit.options.get("residual_dof")), "options": _plain(fit.options),
        "plausibility": implausible_coefficients(fit.coefficients().to_dict()),
        "fitted": fitted, "predicted": predicted,
        "summary_predicted": summarise(held_out) if held_out else None,
        "notes": list(fit.notes) + [
            "bands: posterior parameter uncertainty plus the model-form discrepancy estimated from the fitted runs' "
            "leverage-corrected residuals (surrogate.calibration.index_fit)"
            + ("" if fit.options.get("residual_dof") is None else
               f", the residuals Student-t with {fit.options['residual_dof']:g} degrees of freedom (a run the model "
               "cannot follow pulls the coefficients less)")
            + "; an index kind no fitted run measured gets a stated discrepancy (its row's discrepancy_source)",
            f"steering: each facility's measured reversal delay (a predicted zig-zag of a facility no fitted "
            f"zig-zag came from: {TRANSFER_STEERING_TEXT[transfer_steering]}; each row's steering); {steering}; {helm}",
            "turns: " + (TURN_RULE + " (rows with set 'turning'; the file's [manoeuvre_sets.turning])"
                         if turn_fit is not None else "from the main set (--turns calibrated)")] + ([
            f"{', '.join(both)}: fitted and predicted, so not a held-out test (held_out false; left out of "
            "summary_predicted)"] if both else []),
    }


def _plain(options: dict) -> dict:
    """A fit's options as TOML and JSON take them (no empty tables)."""
    return {k: v for k, v in options.items() if v not in ({}, None)}
