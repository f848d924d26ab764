"""``mmguq calibrate``: coefficients calibrated on free-running runs, and the prediction of others with bands."""

from __future__ import annotations

import argparse
from pathlib import Path

from reports.cli.errors import UsageError
from reports.cli.options import ship_help
from reports.cli.printing import json_text

MISSING_DATA_HINT = ("The measured data are not shipped: set MMGUQ_DATA to the folder that holds "
                     "kvlcc2/free_running (default ../shared/data), or pass --free-running DIR")


def _names(text: str) -> list[str]:
    return [t.strip() for t in text.split(",") if t.strip()]


def _run_lists(args) -> tuple[list[str], list[str]]:
    """``--fit`` and ``--predict`` checked (:func:`surrogate.calibration.index_calibration.check_run_lists`); a
    run in both is said to be no held-out test."""
    import warnings

    from surrogate.calibration.index_calibration import check_run_lists

    fit, predict = _names(args.fit), _names(args.predict)
    both = check_run_lists(fit, predict)
    if both:
        warnings.warn(f"{', '.join(both)} in both --fit and --predict: its prediction is of a fitted run, not a "
                      "held-out test (marked held_out false, left out of the predicted runs' summary)")
    return fit, predict


def _calibrate_indices(args) -> int:
    """``--method indices`` (:func:`surrogate.index_fit.run_index_calibration`)."""
    import mmg
    from reports.calibration_summary import format_index_calibration
    from surrogate.calibration.index_calibration import DEFAULT_PRIOR_SCALE, DEFAULT_TURNS, run_index_calibration
    from surrogate.calibration.index_fit import RUN_STEERING

    given = [option for option, value in (("--parameters", args.parameters), ("--prior-std", args.prior_std))
             if value is not None]
    if given:
        raise UsageError(f"{' and '.join(given)} belong{'s' if len(given) == 1 else ''} to --method replay; the "
                         "index fit (--method indices) takes --prior and --prior-scale")
    fit, predict = _run_lists(args)
    steering = dict(RUN_STEERING)
    if args.heading_reference is not None:
        steering["heading_reference"] = args.heading_reference
    if args.neutral_helm is not None:
        steering["neutral_helm"] = {**NEUTRAL_HELM_CHOICES, "none": False}[args.neutral_helm]
    if args.residual_dof is not None:
        steering["residual_dof"] = _residual_dof(args.residual_dof)
    asymmetry = _asymmetry_terms(args.asymmetry)
    if "delta_0" in asymmetry and steering["neutral_helm"]:
        raise UsageError("--asymmetry delta_0 fits the rudder's neutral angle, which the default neutral helm sets "
                         "from each run's approach helm: add --no-neutral-helm to fit it")
    turn_asymmetry = None if args.turn_asymmetry is None else _turn_asymmetry_terms(args.turn_asymmetry)
    try:
        report = run_index_calibration(
            fit, predict, ship=mmg.load_ship(args.ship), folders=args.free_running,
            prior=args.prior or "hmri", prior_scale=DEFAULT_PRIOR_SCALE if args.prior_scale is None else args.prior_scale,
            out=args.out, seed=args.seed, asymmetry=asymmetry, fit_options=steering, **_samples(args),
            unmeasured=args.unmeasured or "published", turns=args.turns or DEFAULT_TURNS,
            turn_asymmetry=turn_asymmetry, transfer_steering=args.transfer_steering or "own-facility")
    except FileNotFoundError as exc:
        raise UsageError(f"{exc}. {MISSING_DATA_HINT}") from None
    print(json_text(report) if args.json else format_index_calibration(report))
    return 0


def _samples(args) -> dict:
    """``--samples`` as the methods' ``n_samples``, given only when set: each method keeps its own default."""
    return {} if args.samples is None else {"n_samples": args.samples}


def _residual_dof(text: str) -> float | None:
    """``--residual-dof``: a positive number of degrees of freedom, or ``gaussian`` (None)."""
    from mmg.io.plausibility import check_positive

    if text.strip().lower() == "gaussian":
        return None
    return check_positive("--residual-dof", text, "degrees of freedom (or gaussian)")


def _asymmetry_terms(text: str | None) -> tuple[str, ...]:
    """``--asymmetry``: the single screw's terms to fit (names, or ``all``)."""
    from mmg.coefficients import ASYMMETRY

    if text is None:
        return ()
    terms = ASYMMETRY if text.strip() == "all" else tuple(_names(text))
    unknown = [t for t in terms if t not in ASYMMETRY]
    if unknown or not terms:
        raise UsageError(f"--asymmetry takes {', '.join(ASYMMETRY)} (comma-separated) or all, got {text!r}")
    return terms


def _turn_asymmetry_terms(text: str) -> tuple[str, ...]:
    """``--turn-asymmetry``: the single screw's terms of the turning set's prior (Y_P0, N_P0), or ``none``."""
    from mmg.coefficients import PROPELLER_TERMS

    if text.strip().lower() == "none":
        return ()
    terms = tuple(_names(text))
    wrong = [t for t in terms if t not in PROPELLER_TERMS]
    if wrong or not terms:
        raise UsageError(f"--turn-asymmetry takes {', '.join(PROPELLER_TERMS)} (comma-separated) or none, got {text!r}")
    return terms


NEUTRAL_HELM_CHOICES = {"balanced": "balanced", "approach": True}
"""``--neutral-helm`` by name: the fit's ``neutral_helm`` (``--no-neutral-helm``: False)."""


class _NeutralHelm(argparse.Action):
    """``--neutral-helm [balanced|approach]`` (alone: balanced) and ``--no-neutral-helm``."""

    def __call__(self, parser, namespace, values, option_string=None):
        if option_string == "--no-neutral-helm":
            if values is not None:
                parser.error("--no-neutral-helm takes no value")
            setattr(namespace, self.dest, "none")
        else:
            setattr(namespace, self.dest, values or "balanced")


INDEX_ONLY = ("heading_reference", "neutral_helm", "residual_dof", "asymmetry", "unmeasured", "turns",
              "turn_asymmetry", "transfer_steering")
"""Options of the index fit that --method replay does not take."""


def _calibrate_replay(args) -> int:
    """``--method replay`` (:func:`surrogate.calibration.run_calibration`)."""
    from mmg.io.data_paths import data_dir
    from reports.calibration_summary import format_report
    from surrogate.calibration.replay.replay_calibration import run_calibration

    given = [option for option, value in (("--prior", args.prior), ("--prior-scale", args.prior_scale))
             if value is not None] + [f"--{k.replace('_', '-')}" for k in INDEX_ONLY if getattr(args, k) is not None]
    if given:
        raise UsageError(f"{' and '.join(given)} belong{'s' if len(given) == 1 else ''} to --method indices; the "
                         "replay fit (--method replay) takes --parameters and --prior-std")
    if args.free_running and len(args.free_running) > 1:
        raise UsageError("--method replay reads one --free-running folder")
    fit, predict = _run_lists(args)
    folder = args.free_running[0] if args.free_running else data_dir() / "kvlcc2" / "free_running"
    try:
        report = run_calibration(folder, fit, predict,
                                 parameters=_names(args.parameters) if args.parameters else None, out=args.out,
                                 seed=args.seed, ship=args.ship, prior_std=args.prior_std, **_samples(args))
    except FileNotFoundError as exc:
        raise UsageError(f"{exc}. {MISSING_DATA_HINT}") from None
    print(json_text(report) if args.json else format_report(report))
    return 0


def cmd_calibrate(args) -> int:
    return _calibrate_indices(args) if args.method == "indices" else _calibrate_replay(args)


def add_calibrate_parser(sub) -> None:
    cal = sub.add_parser("calibrate", help="calibrate coefficients on free-running runs, predict others")
    cal.add_argument("--method", choices=("indices", "replay"), default="indices",
                     help="indices (default): fit the runs' overshoots, advance and tactical diameter with a "
                          "cross-validated model-form discrepancy; replay: fit heading, yaw rate and speed of "
                          "the measured-rudder replays (the earlier method, kept for comparison)")
    cal.add_argument("--free-running", type=Path, action="append", default=None,
                     help="folder of measured runs, repeatable (default: $MMGUQ_DATA's MARIN and HSVA folders)")
    cal.add_argument("--fit", required=True,
                     help="runs to fit: names (tc_35, zz_-20, hsva_10_05, ...) or files, comma-separated")
    cal.add_argument("--predict", default="", help="runs to predict, e.g. zz_20,zz_-20")
    cal.add_argument("--prior", default=None,
                     help="indices: the captive prior, hmri (least squares on the HMRI tests), virtual, or a "
                          "coefficient file with a [covariance] (default: hmri)")
    cal.add_argument("--prior-scale", type=float, default=None,
                     help="indices: factor on the prior's standard deviations (default: the cross-validated 2.5)")
    cal.add_argument("--heading-reference", choices=("course", "facility"), default=None,
                     help="indices: about what each zig-zag's +-b checks are made: course (default), the run's own "
                          "approach course, as both tanks steer; facility, the facility's mean measured heading "
                          "offset (the earlier default)")
    cal.add_argument("--neutral-helm", "--no-neutral-helm", dest="neutral_helm", action=_NeutralHelm, nargs="?",
                     choices=tuple(NEUTRAL_HELM_CHOICES), default=None,
                     help="indices: each run's rudder neutral angle from the helm it held on its approach: balanced "
                          "(default), the angle at which the set runs straight at that helm with its propeller side "
                          "force and moment (the helm itself without them); approach, the helm itself whatever the "
                          "set (the earlier default); --no-neutral-helm: the set's own neutral angle")
    cal.add_argument("--residual-dof", default=None, metavar="NU",
                     help="indices: the fit's residuals are Student-t with NU degrees of freedom (8 was the default "
                          "before), so a run the model cannot follow pulls the coefficients less; gaussian: the "
                          "cross-validated default")
    cal.add_argument("--asymmetry", default=None,
                     help="indices: also fit the single screw's asymmetry terms delta_0, Y_P0, N_P0 (comma-separated, "
                          "or all), with their prior from a --prior file that carries them (mmguq identify "
                          "--asymmetry), else from the HMRI static rudder tests (default: none, as cross-validation "
                          "chose; delta_0 needs --no-neutral-helm)")
    cal.add_argument("--unmeasured", choices=("published", "ratio", "zero"), default=None,
                     help="indices: the model-form discrepancy of an index kind no fitted run measured: published "
                          "(default: the published experiment uncertainty read as 95 %%, 0.5 deg and 0.05 Lpp, 2 "
                          "degrees of freedom), ratio (the measured kinds' discrepancy relative to theirs), zero "
                          "(parameter band only)")
    cal.add_argument("--turn-asymmetry", default=None, metavar="TERMS",
                     help="indices: the single screw's terms the turning set's prior adds, Y_P0, N_P0 (comma-separated) "
                          "or none (default: N_P0 from the HMRI static rudder tests, as cross-validation chose; it "
                          "needs the per-kind turns and the balanced neutral helm)")
    cal.add_argument("--turns", choices=("turn-neutral", "calibrated"), default=None,
                     help="indices: which set predicts turning circles: turn-neutral (default, chosen by leave-one-run-"
                          "out), a second fit of the same runs in which only the directions that leave the 35 deg "
                          "turns unchanged are fitted, written to the file as [manoeuvre_sets.turning], which turning "
                          "circles simulated from the file take; calibrated, the main set (one fit)")
    cal.add_argument("--transfer-steering", choices=("own-facility", "fitted"), default=None,
                     help="indices: how a predicted zig-zag of a facility no fitted zig-zag came from is steered: "
                          "own-facility (default), with that facility's reversal delay measured on its other predicted "
                          "zig-zags (never on the run itself; the fitted facilities' mean where it has none); fitted, "
                          "with the fitted facilities' mean (the earlier default)")
    cal.add_argument("--parameters", default=None,
                     help="replay: coefficients to calibrate (default: Y_v,Y_r,N_v,N_r,gamma_R)")
    cal.add_argument("--ship", default="kvlcc2-l7", help=ship_help())
    cal.add_argument("--prior-std", type=float, default=None,
                     help="replay: relative prior standard deviation (default 0.1)")
    cal.add_argument("--samples", type=int, default=None,
                     help="posterior samples for the prediction bands (default: 1000 with --method indices, 200 with "
                          "replay)")
    cal.add_argument("--seed", type=int, default=1, help="seed of the posterior samples")
    cal.add_argument("--out", type=Path, default=None, help="calibrated coefficient set (.toml)")
    cal.add_argument("--json", action="store_true", help="print one JSON object instead of tables")
    cal.set_defaults(func=cmd_calibrate)
