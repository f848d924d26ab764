"""Leave-one-run-out cross-validation over every free-running run available (4 MARIN + 9 HSVA).

For each coefficient source (the Y&Y 2015 and paper-CFD sets; least squares, SVM and ANN on the
HMRI captive tests; least squares on the virtual tank of the Y&Y set) every run is predicted as a
user would: the standard closed-loop manoeuvre at the run's approach speed, with a 95 % band from
the source's own coefficient uncertainty (none for the two published sets). For the calibrated
predictions (:mod:`surrogate.calibration.index_fit`) each run is held out in turn: the coefficients are fitted
to the indices of the other 12 runs, the discrepancy is estimated from those 12, the held-out
zig-zag is steered with its facility's procedure measured on the other runs of that facility, and
its indices are predicted with a band of parameter plus model-form uncertainty. Variants: the
captive prior's scale (``--scales``: the HMRI least-squares covariance times 1, 3, 10), without
the steering procedure, and with the virtual-tank prior. The headline calibrated prediction is
the variant with the lowest mean held-out interval score (:func:`surrogate.calibration.held_out.interval_score`:
band width plus the penalised miss, so neither narrow-and-wrong nor wide-and-vague bands win).

Per source: ``mae_deg`` {os1, os2} over the 11 zig-zags, ``mae_lpp`` {advance,
tactical_diameter} over the 2 turns, ``coverage_95`` (fraction of the 26 held-out indices inside
their 95 % band), ``median_band_width_deg`` (median HALF-width of the overshoot bands, the "+-" of
the band, in deg), and the parameter and discrepancy parts of it.

``python benchmarks/holdout_cv.py --json`` (about 10-15 minutes on 2 cores); ``--quick`` (one
scale, 40 samples, no SVM/ANN) for a smoke run. Needs the measured data (``MMGUQ_DATA``).
It asserts nothing: a benchmark is run, not tested.

Issue 21's variants (:func:`extended_variants`; ``--only NAME,...`` runs some of them, ``--sources NAME,...`` some
captive sources, ``''`` none). Every variant is steered as issue 15's fit
(:data:`~surrogate.calibration.index_fit.FACILITY_STEERING`) unless tagged: ``NAME@course``, each zig-zag checked
about its own approach course; ``NAME@helm``, each run's rudder neutral angle the helm it held on its approach (the
two together are :data:`~surrogate.calibration.index_fit.RUN_STEERING`, calibrate's default); ``NAME@helm-balanced``,
the neutral angle at which each sample runs straight at that helm with its own propeller moment N'_P0 (with N'_P0 in
a fit: the moment is not counted on top of the helm that balanced it); ``NAME@turn-neutral``,
only directions that leave the 35 deg turns unchanged are fitted; ``NAME@scaled<g>``, the discrepancy scales with the
index's size to the power g; ``NAME@t<nu>``, Student-t residuals with nu degrees of freedom (every other variant's
are Gaussian, calibrate's default: :data:`~surrogate.calibration.index_fit.RESIDUAL_DOF`); ``NAME@dprior<f>``, the
discrepancy prior's standard deviation f times the published figures' standard uncertainty (``@dprior2``: the ± read
as a standard deviation, the fit before the 95 % reading); ``NAME@plausible``, the prior truncated to the
merchant-hull plausibility ranges (:func:`~surrogate.calibration.captive_prior.plausible_prior`); ``NAME@per-kind``, the zig-zags
from the calibrated set and the turns from a turn-neutral fit of the same runs
(:data:`~surrogate.calibration.held_out.TURN_TREATMENTS`; with ``@course@helm`` and ``@t8``, calibrate's default,
:data:`CALIBRATE_DEFAULT`); tags combine. ``+C2`` fits the wake's
C2+- too (10 % prior, as gamma_R); ``+<terms>-<how>`` the single screw's asymmetry (``delta0``, ``NP0``, ``YP0-NP0``,
``asym`` = all three) with the HMRI static rudder tests' prior (``hmri``, scaled with the rest) or a zero-mean one the
size of the HMRI value (``free``, an assumption); ``+turns-<terms>-hmri`` the same terms in the prior of the turns'
turn-neutral fit only (with ``@per-kind``: the zig-zags' fit is the stem's); ``-turns-w<w>`` weights the turning residuals w times. A run without
``--only`` adds the final candidates (:data:`FINAL_CANDIDATES`) to issue 15's variants. ``--transfer`` also fits
HSVA's nine zig-zags and predicts MARIN's four runs for each variant, every index
(``transfer.hsva_to_marin.<run>.<index>``: measured, predicted, error_pct, lower, upper), the turning indices with the
stated discrepancy of an index kind no fitted run measured (``--unmeasured``,
:func:`surrogate.calibration.index_prediction.unmeasured_discrepancy`), each of MARIN's zig-zags steered with MARIN's
reversal delay measured on its other zig-zag or (``--transfer-steering fitted``, the earlier default) with HSVA's
(:data:`~surrogate.calibration.held_out.TRANSFER_STEERING`). ``--nested NAME,...`` runs only a nested
leave-one-run-out (:func:`~surrogate.calibration.held_out.nested_leave_one_out`): each fold chooses among the named
variants by the interval score of leave-one-run-out over its other 12 runs, so the summary is what choosing a variant
on these runs would give on a run it never saw.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time

import numpy as np

import mmg
from mmg.io.data_paths import HSVA_RUNS, MARIN_RUNS, data_dir
from mmg.io.marin import MARIN_SCALE, read_marin
from mmg.io.runs import read_run
from reports.cli.printing import json_ready
from surrogate.calibration.captive_prior import CaptivePrior, captive_prior, plausible_prior
from surrogate.calibration.held_out import (
    STEERING_RULES, TRANSFER_STEERING, facility_transfer, leave_one_out, nested_leave_one_out, steering_leave_one_out,
    summarise,
)
from surrogate.calibration.index_calibration import DEFAULT_PRIOR_SCALE
from surrogate.calibration.index_fit import FACILITY_STEERING, FITTED, RESIDUAL_DOF, RUN_STEERING, fit_indices
from surrogate.calibration.index_prediction import BAND_SAMPLES, UNMEASURED_RULES, predict_targets
from surrogate.calibration.index_targets import INDEX_KINDS

TURN_KINDS = ("advance", "tactical_diameter")
ASYMMETRY_TAGS = {"delta0": ("delta_0",), "NP0": ("N_P0",), "YP0-NP0": ("Y_P0", "N_P0"), "asym": ("delta_0", "Y_P0", "N_P0")}
"""The single screw's terms of a ``+<terms>-<how>`` or ``+turns-<terms>-hmri`` variant."""
CALIBRATE_DEFAULT = (f"calibrated-hmri-x{DEFAULT_PRIOR_SCALE:g}+turns-NP0-hmri@course@helm-balanced@per-kind"
                     + ("" if RESIDUAL_DOF is None else f"@t{RESIDUAL_DOF:g}"))
"""The variant ``mmguq calibrate`` runs with its defaults (its prior scale, :data:`RUN_STEERING`, the per-kind turns of
:data:`~surrogate.calibration.index_calibration.DEFAULT_TURNS` with the turning set's
:data:`~surrogate.calibration.index_calibration.TURN_ASYMMETRY`, the residuals of
:data:`~surrogate.calibration.index_fit.RESIDUAL_DOF`: Gaussian, an untagged variant's)."""
FINAL_CANDIDATES = ("calibrated-hmri-x2", "calibrated-hmri-x2@course", "calibrated-hmri-x2@course@helm",
                    "calibrated-hmri-x2+NP0-hmri@course@helm", "calibrated-hmri-x2+C2+NP0-hmri@course@helm",
                    "calibrated-hmri-x2@course@helm@per-kind", "calibrated-hmri-x2@course@helm@per-kind@t8",
                    f"calibrated-hmri-x{DEFAULT_PRIOR_SCALE:g}@course@helm@per-kind@t8",
                    f"calibrated-hmri-x{DEFAULT_PRIOR_SCALE:g}+turns-NP0-hmri@course@helm-balanced@per-kind@t8",
                    CALIBRATE_DEFAULT)
"""Issue 21's final candidates, which a run without ``--only`` adds to issue 15's variants."""
CANDIDATE_SCALE = 2.0
"""The prior scale of issue 21's candidates (the default then), whose variants every run builds."""
TAGS = {"course": {"heading_reference": "course"}, "helm": {"neutral_helm": True},
        "helm-balanced": {"neutral_helm": "balanced"}, "turn-neutral": {"turn_neutral": True},
        "per-kind": {"turns": "turn-neutral"}}
NUMBER_TAGS = {"scaled": "discrepancy_scaling", "t": "residual_dof", "dprior": "discrepancy_prior_scale"}
"""Tags with a number: ``@scaled<g>`` the discrepancy's scaling exponent, ``@t<nu>`` Student-t residuals,
``@dprior<f>`` a factor on the discrepancy prior's standard deviation (the published figures' standard
uncertainty)."""
PRIOR_TAGS = {"plausible": plausible_prior}
"""Tags that change the prior: ``@plausible`` truncates it to the merchant-hull plausibility ranges (after the
scale)."""
GAUSSIAN = {**FACILITY_STEERING, "residual_dof": None}
"""What an untagged variant fits with: issue 15's steering and Gaussian residuals (calibrate's default residuals)."""


def _number_tag(tag: str) -> dict | None:
    """``{option: value}`` of a tag with a number (:data:`NUMBER_TAGS`), None for any other tag."""
    for prefix, option in NUMBER_TAGS.items():
        if tag.startswith(prefix):
            try:
                return {option: float(tag[len(prefix):])}
            except ValueError:
                pass
    return None


def measured_targets(ship):
    """Every MARIN and HSVA run as an index-fit target; all 13 are needed."""
    from reports.holdout import available_runs

    targets, missing = available_runs(ship)
    if missing:
        raise FileNotFoundError(f"measured runs {', '.join(missing)} not found under {data_dir()} (set MMGUQ_DATA)")
    return targets


def source_priors(ship, quick: bool, seed: int) -> dict[str, CaptivePrior]:
    from mmg.io.hmri import read_hmri
    from surrogate import identify

    priors = {
        "yasukawa2015": CaptivePrior(ship.coefficients, (), np.zeros((0, 0)), "Y&Y 2015 (no uncertainty given)"),
        "paper-cfd": CaptivePrior(mmg.load_ship(ship.name, "paper-cfd").coefficients, (), np.zeros((0, 0)),
                                  "paper CFD (no uncertainty given)"),
        "hmri-lsq": captive_prior("hmri", ship),
        "virtual-lsq": captive_prior("virtual", ship, seed=seed),
    }
    if not quick:
        frame = read_hmri()
        for method in ("svm", "ann"):
            est = identify(frame, method, seed=seed, rudder_force="rudder_axes")
            priors[f"hmri-{method}"] = CaptivePrior.from_estimator(est, ship, f"HMRI captive tests, {method}")
    return priors


def facility_holdout(ship, targets, prior, n_samples: int, seed: int) -> dict:
    """Fit on MARIN's four runs, predict HSVA's nine: a facility the fit never saw (its steering
    procedure unknown, so the MARIN one is used), by the index fit and by the earlier replay fit
    (heading, yaw rate and speed of the measured-rudder replays, surrogate.calibration.replay.fit)."""
    import pandas as pd

    from surrogate.calibration.replay.fit import calibrate
    from surrogate.calibration.replay.prediction import predict

    marin = [t for t in targets if t.facility == "MARIN"]
    hsva = [t for t in targets if t.facility == "HSVA"]
    out = {}
    fit = fit_indices(ship, marin, prior, **GAUSSIAN)  # issue 15's fit, as the README's figures
    out["index fit"] = summarise(predict_targets(ship, fit, hsva, n_samples=n_samples, seed=seed).rows)
    runs = {n: read_marin(n, model_scale=True, scale=MARIN_SCALE) for n in MARIN_RUNS}
    base = prior.base
    cov = pd.DataFrame(prior.covariance, index=list(prior.names), columns=list(prior.names))
    params = ("Y_v", "Y_r", "N_v", "N_r", "gamma_R_minus", "gamma_R_plus")
    result = calibrate(ship, base, cov.loc[list(params), list(params)], list(runs.values()), params,
                       names=list(runs))
    preds = predict(ship, result, [read_run(n) for n in HSVA_RUNS], list(HSVA_RUNS), n_samples=n_samples, seed=seed)
    rows = []
    for pr in preds:
        for kind, index in (("os1", "overshoot_1_deg"), ("os2", "overshoot_2_deg")):
            r = pr.indices.loc[index]
            rows.append({"run": pr.name, "kind": kind, "units": "deg", "measured": r["measured"],
                         "predicted": r["calibrated"], "inside": bool(r["inside"]), "lower": r["lower"],
                         "upper": r["upper"],
                         "halfwidth": (r["upper"] - r["lower"]) / 2, "parameter_halfwidth": (r["upper"] - r["lower"]) / 2,
                         "discrepancy_halfwidth": 0.0, "diverged_samples": 0})
    out["replay fit (heading, yaw rate, speed)"] = summarise(rows)
    return out


def extended_variants(ship, hmri: CaptivePrior, scales=(DEFAULT_PRIOR_SCALE,)) -> dict:
    """Issue 21's calibrated variants by name (module docstring): ``fit_indices`` options (``prior``, ...)."""
    from surrogate.identification.asymmetry import hmri_asymmetry

    est = hmri_asymmetry()
    identified, assumed = est.prior(), {n: (0.0, abs(v)) for n, v in est.values.items()}
    deg = f"{math.degrees(est.values['delta_0']):+.2f} +- {math.degrees(est.std['delta_0']):.2f} deg"
    wake = FITTED + ("C2_plus", "C2_minus")
    captive = {False: hmri, True: captive_prior("hmri", ship).extended(wake).subset(wake)}
    variants = {}
    for scale in scales:
        for c2 in (False, True):
            stem = f"calibrated-hmri-x{scale:g}" + ("+C2" if c2 else "")
            variants[stem] = dict(prior=captive[c2].scaled(scale))
            for tag, names in ASYMMETRY_TAGS.items():
                label = f"{', '.join(names)}: HMRI static rudder tests (delta_0 {deg})"
                variants[f"{stem}+{tag}-hmri"] = dict(
                    prior=captive[c2].with_normals({n: identified[n] for n in names}, label).scaled(scale))
                label = f"{', '.join(names)}: zero mean, std the size of the HMRI value (assumed)"
                variants[f"{stem}+{tag}-free"] = dict(
                    prior=captive[c2].scaled(scale).with_normals({n: assumed[n] for n in names}, label))
        for tag, names in ASYMMETRY_TAGS.items():  # the turning set's prior only (with @per-kind)
            label = f"{', '.join(names)}: HMRI static rudder tests (delta_0 {deg}), the turns' fit only"
            variants[f"calibrated-hmri-x{scale:g}+turns-{tag}-hmri"] = dict(
                prior=hmri.scaled(scale), turn_prior=hmri.with_normals({n: identified[n] for n in names}, label).scaled(scale))
        for w in (3.0, 10.0):
            variants[f"calibrated-hmri-x{scale:g}-turns-w{w:g}"] = dict(
                prior=hmri.scaled(scale), kind_weights={k: w for k in TURN_KINDS})
    return variants


def tagged(variants: dict, names) -> dict:
    """``variants`` with each of ``names`` of the form ``STEM@tag@...`` added (module docstring); unknown names
    are left for the caller to report."""
    out = {n: {**GAUSSIAN, **options} for n, options in variants.items()}
    for name in names:
        stem, *tags = name.split("@")
        numbers = {t: _number_tag(t) for t in tags if t not in TAGS and t not in PRIOR_TAGS}
        if stem in variants and tags and None not in numbers.values():
            options = dict(out[stem])
            for t in dict.fromkeys(tags):  # in the name's order, not a set's
                if t in PRIOR_TAGS:
                    options["prior"] = PRIOR_TAGS[t](options["prior"])
                else:
                    options.update(TAGS[t] if t in TAGS else numbers[t])
            out[name] = options
    return out


def transfer_rows(ship, targets, options: dict, n_samples: int, seed: int, unmeasured: str = "published",
                  steering: str = "own-facility") -> dict:
    """Fit HSVA's runs, predict MARIN's: ``{run: {index: {measured, predicted, error_pct, lower, upper, ...}}}``."""
    fit, rows = facility_transfer(ship, targets, n_samples=n_samples, seed=seed, unmeasured=unmeasured,
                                  steering=steering, **options)
    index_of = {k: v for kinds in INDEX_KINDS.values() for k, v in kinds.items()}
    keys = ("measured", "predicted", "error_pct", "lower", "upper", "inside", "parameter_halfwidth", "discrepancy_std",
            "discrepancy_source")
    out = {}
    for r in rows:
        steered = {"reversal_delay_s": r["reversal_delay_s"], "steering": r["steering"]} \
            if math.isfinite(r["reversal_delay_s"]) else {}  # a zig-zag's: what steered it (a turn's is NaN)
        out.setdefault(r["run"], {})[index_of[r["kind"]]] = {**{k: r[k] for k in keys}, **steered}
    return {"runs": out, "fitted": [t.name for t in fit.targets], "summary": summarise(rows),
            "asymmetry": {n: float(fit.mean[fit.names.index(n)]) for n in ("delta_0", "Y_P0", "N_P0") if n in fit.names},
            "fitted_directions": int(fit.directions.shape[1])}


def calibrated_variants(ship, hmri, args) -> dict:
    """The variants this run cross-validates (issue 15's scales and the final candidates, or ``--only``)."""
    scales = [1.0] if args.quick else [float(s) for s in args.scales.split(",")]
    variants = {f"calibrated-hmri-x{s:g}": dict(prior=hmri.scaled(s)) for s in scales}
    if not args.quick:
        middle = scales[len(scales) // 2]
        variants[f"calibrated-hmri-x{middle:g}-no-procedure"] = dict(prior=hmri.scaled(middle), use_procedure=False)
        virtual = captive_prior("virtual", ship, seed=args.seed).extended(FITTED).subset(FITTED)
        variants[f"calibrated-virtual-x{middle:g}"] = dict(prior=virtual.scaled(middle))
    if args.only is None and args.quick:
        return tagged(variants, ())
    wanted = [n for n in args.only.split(",") if n] if args.only is not None else list(variants) + list(FINAL_CANDIDATES)
    variants.update(extended_variants(ship, hmri, scales=sorted({CANDIDATE_SCALE, DEFAULT_PRIOR_SCALE, *scales})))
    variants = tagged(variants, wanted)
    unknown = [n for n in wanted if n not in variants]
    if unknown:
        raise SystemExit(f"unknown variants {', '.join(unknown)} (known: {', '.join(variants)}, with @tags)")
    return {n: variants[n] for n in wanted}


def cross_validate(ship, targets, options, args, n_samples) -> tuple[dict, list]:
    """One variant's leave-one-run-out result, with its own captive prior's (as it is) MAE beside it."""
    t0 = time.perf_counter()
    rows = leave_one_out(ship, targets, n_samples=n_samples, seed=args.seed, **options)
    own = summarise(predict_targets(ship, None, targets, prior=options["prior"], n_samples=n_samples,
                                    seed=args.seed).rows)
    result = {"kind": "calibrated (leave-one-run-out)", "prior": options["prior"].label,
              **({"turn_prior": options["turn_prior"].label} if "turn_prior" in options else {}),
              "prior_mae_deg": own["mae_deg"], "prior_mae_lpp": own["mae_lpp"],
              "procedure": options.get("use_procedure", True),
              **{k: v for k, v in options.items() if k not in ("prior", "turn_prior", "use_procedure")}, **summarise(rows),
              "wall_s": time.perf_counter() - t0}
    return result, rows


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", action="store_true")
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--scales", default="1,3,10", help="captive prior scales to cross-validate")
    parser.add_argument("--samples", type=int, default=BAND_SAMPLES,
                        help="posterior samples per band (default: calibrate's)")
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--facility-only", action="store_true",
                        help="only the facility hold-out: fit on MARIN's runs, predict HSVA's")
    parser.add_argument("--only", default=None, help="run only these calibrated variants (comma-separated names, "
                                                     "tags included; module docstring)")
    parser.add_argument("--sources", default=None, help="run only these captive sources (comma-separated; '' none)")
    parser.add_argument("--transfer", action="store_true",
                        help="also fit HSVA's nine runs and predict MARIN's four, for each calibrated variant run")
    parser.add_argument("--unmeasured", default="published", choices=UNMEASURED_RULES,
                        help="discrepancy of an index kind no fitted run measured (the transfer's turns)")
    parser.add_argument("--transfer-steering", default="own-facility", choices=TRANSFER_STEERING,
                        help="the transfer's MARIN zig-zags each steered with MARIN's reversal delay measured on its "
                             "other zig-zag (own-facility, the default) or with HSVA's (fitted, the earlier default)")
    parser.add_argument("--steering-cv", action="store_true",
                        help="only a leave-one-run-out of each zig-zag steered three ways from the same fit: its own "
                             "facility's procedure from the other runs, the facilities' mean delay, the other "
                             "facility's (the --only variants, default calibrate's)")
    parser.add_argument("--nested", default=None,
                        help="only a nested leave-one-run-out: in each fold the variant (names as --only) with the "
                             "lowest interval score of leave-one-run-out over the other runs predicts the held-out one")
    args = parser.parse_args(argv)
    if not mmg.marin_run_path("tc_35").is_file():
        print(f"measured free-running data not found under {data_dir()} (set MMGUQ_DATA)", file=sys.stderr)
        return 2
    started = time.perf_counter()
    ship = mmg.load_ship("kvlcc2-l7")
    targets = measured_targets(ship)
    n_samples = 40 if args.quick else args.samples
    hmri = captive_prior("hmri", ship).extended(FITTED).subset(FITTED)
    if args.facility_only:
        report = facility_holdout(ship, targets, hmri.scaled(CANDIDATE_SCALE), n_samples, args.seed)  # issue 15's
        print(json.dumps(json_ready(report), indent=1, allow_nan=False))
        return 0
    if args.nested is not None:
        print(json.dumps(json_ready(nested_report(ship, targets, hmri, args, n_samples, started)), indent=1, allow_nan=False))
        return 0
    if args.steering_cv:
        print(json.dumps(json_ready(steering_report(ship, targets, hmri, args, n_samples, started)), indent=1,
                         allow_nan=False))
        return 0

    def log(msg):
        print(f"[{time.perf_counter() - started:7.1f} s] {msg}", file=sys.stderr, flush=True)

    results, rows_all, transfer = {}, {}, {}
    wanted_sources = None if args.sources is None else [n for n in args.sources.split(",") if n]
    learned = ("hmri-svm", "hmri-ann")  # identified only when they are run (tens of seconds each)
    quick = args.quick or (wanted_sources is not None and not set(learned) & set(wanted_sources))
    for name, prior in source_priors(ship, quick, args.seed).items():
        if wanted_sources is None or name in wanted_sources:
            rows_all[name] = predict_targets(ship, None, targets, prior=prior, n_samples=n_samples, seed=args.seed).rows
            results[name] = {"kind": "captive source", "prior": prior.label, **summarise(rows_all[name])}
            log(f"{name}: {results[name]['mae_deg']}")
    for name, options in calibrated_variants(ship, hmri, args).items():
        results[name], rows_all[name] = cross_validate(ship, targets, options, args, n_samples)
        r = results[name]
        log(f"{name}: {r['mae_deg']} {r['mae_lpp']} coverage {r['coverage_95']:.2f} score {r['interval_score']:.2f}")
        if args.transfer:
            t1 = time.perf_counter()
            transfer[name] = transfer_rows(ship, targets, options, n_samples, args.seed, args.unmeasured,
                                           args.transfer_steering)
            transfer[name]["wall_s"] = time.perf_counter() - t1
            log(f"{name} transfer ({transfer[name]['wall_s']:.0f} s): " + "; ".join(
                f"{run} " + " ".join(f"{k.split('_')[0]}{v['error_pct']:+.1f}%{'' if v['inside'] else '!'}"
                                     for k, v in ix.items()) for run, ix in transfer[name]["runs"].items()))
    report = summary_report(targets, results, rows_all, transfer, args, n_samples, started)
    print(json.dumps(json_ready(report), indent=1, allow_nan=False) if args.json else table(results, report))
    return 0


def nested_report(ship, targets, hmri, args, n_samples: int, started: float) -> dict:
    """``--nested``: the held-out rows of :func:`~surrogate.calibration.held_out.nested_leave_one_out` over the named
    variants, their summary and each fold's choice (the variant's own leave-one-out is ``--only NAME``)."""
    candidates = calibrated_variants(ship, hmri, argparse.Namespace(**{**vars(args), "only": args.nested}))

    def progress(done, total):
        print(f"[{time.perf_counter() - started:7.1f} s] nested: {done} / {total} runs", file=sys.stderr, flush=True)

    rows, choices = nested_leave_one_out(ship, targets, candidates, n_samples=n_samples, seed=args.seed,
                                         progress=progress)
    return {"benchmark": "holdout_cv --nested", "candidates": list(candidates), "seed": args.seed,
            "n_samples": n_samples, "summary": summarise(rows), "choices": choices, "rows": rows,
            "wall_s": time.perf_counter() - started}


def steering_report(ship, targets, hmri, args, n_samples: int, started: float) -> dict:
    """``--steering-cv``: for each ``--only`` variant (default: calibrate's), every zig-zag held out and predicted
    from the same fit steered by each rule of :data:`~surrogate.calibration.held_out.STEERING_RULES`; their summaries
    and rows."""
    names = CALIBRATE_DEFAULT if args.only is None else args.only
    variants = calibrated_variants(ship, hmri, argparse.Namespace(**{**vars(args), "only": names}))
    out = {}
    for name, options in variants.items():
        rows = steering_leave_one_out(ship, targets, n_samples=n_samples, seed=args.seed, **options)
        out[name] = {rule: {"summary": summarise(r), "rows": r} for rule, r in rows.items()}
        print(f"[{time.perf_counter() - started:7.1f} s] {name}: " + "; ".join(
            f"{rule} {v['summary']['mae_deg']}" for rule, v in out[name].items()), file=sys.stderr, flush=True)
    return {"benchmark": "holdout_cv --steering-cv", "rules": list(STEERING_RULES), "seed": args.seed,
            "n_samples": n_samples, "variants": out, "wall_s": time.perf_counter() - started}


def summary_report(targets, results, rows_all, transfer, args, n_samples, started) -> dict:
    """The JSON report: every source's and variant's result, the headline (lowest interval score) and the transfer."""
    calibrated = [n for n in results if n.startswith("calibrated")]
    best_name = min(calibrated, key=lambda n: results[n]["interval_score"])
    sources = [n for n in results if not n.startswith("calibrated")]
    best_source = min(sources, key=lambda n: sum(results[n]["mae_deg"].values())) if sources else None
    best, base = results[best_name], results.get(best_source)
    return {
        "runs": [t.name for t in targets], "n_runs": len(targets), "sources": results, "calibrated": best_name,
        "calibrate_default": CALIBRATE_DEFAULT,
        "best_captive_source": best_source,
        "mae_ratio_calibrated_over_best_source": {k: best["mae_deg"][k] / base["mae_deg"][k]
                                                  for k in best["mae_deg"]} if base else None,
        "band_width_definition": "half-width (the +- of the 95 % band), median over the held-out overshoots",
        "band_over_mae": best["median_band_width_deg"] / float(np.mean(list(best["mae_deg"].values()))),
        "transfer": {"hsva_to_marin": transfer[best_name]["runs"]} if best_name in transfer else None,
        "transfer_variants": transfer, "unmeasured": args.unmeasured, "run_steering": RUN_STEERING,
        "transfer_steering": args.transfer_steering,
        "rows": rows_all, "seed": args.seed, "n_samples": n_samples, "wall_s": time.perf_counter() - started,
    }


def table(results: dict, report: dict) -> str:
    lines = ["| source | MAE os1 / os2 [deg] | MAE advance / TD [Lpp] | coverage 95 % | median half-width [deg] "
             "(parameter / discrepancy) | interval score |", "|---|---|---|---|---|---|"]
    for n, r in results.items():
        m, ml = r["mae_deg"], r["mae_lpp"]
        lines.append(f"| {n} | {m['os1']:.2f} / {m['os2']:.2f} | {ml['advance']:.3f} / {ml['tactical_diameter']:.3f} | "
                     f"{r['coverage_95']:.2f} | {r['median_band_width_deg']:.2f} ({r['median_parameter_halfwidth_deg']:.2f}"
                     f" / {r['median_discrepancy_halfwidth_deg']:.2f}) | {r['interval_score']:.2f} |")
    lines.append(f"\ncalibrated: {report['calibrated']}; best captive source: {report['best_captive_source']}; MAE ratio "
                 f"{report['mae_ratio_calibrated_over_best_source']}; band/MAE {report['band_over_mae']:.2f}")
    return "\n".join(lines)


if __name__ == "__main__":
    sys.exit(main())
