"""``mmguq sobol`` and ``mmguq montecarlo``: a campaign over a parameter space, in resumable chunks."""

from __future__ import annotations

import shutil
import sys
from contextlib import contextmanager
from pathlib import Path

import numpy as np

from reports.cli.environment_options import add_environment_options, environment_from_args
from reports.cli.errors import UsageError
from reports.cli.options import add_manoeuvre_options, add_ship_and_set, load_ship, manoeuvre_from_args

MAX_FAILED = 0.01
"""Largest share of failed (diverged) runs a Sobol or Monte Carlo campaign accepts: the value of ``uq.sobol.failures.DEFAULT_MAX_FAILED``
(a test holds them equal), which ``mmguq report`` uses. Written out here because the parser must not import
uq: it imports SALib and xarray, and ``mmguq --help`` would take half a second longer."""

STUDY_DEFAULTS = {"until_heading": 360.0}
"""The studied manoeuvres' defaults where they differ from the manoeuvre's own: a turn studied runs to 360 deg."""

SMALL_SOBOL_N = 512
"""Below this many base points the command line warns that the Sobol indices are rough."""


def _uq_inputs(args):
    """Ship, manoeuvre, space (with the model form of a --from file's [discrepancy], unless --no-model-form, and the
    environment's ranges and formula factors), the model form, the campaign options (its chunks in --workdir,
    default OUT.parts) and the environment; the simulation kernel compiled here first where it is not cached, so
    that the workers load it rather than each compile it."""
    from mmg.simulation.numba_backend import prepare_kernel
    from uq import CampaignOptions
    from uq.space.environment import with_environment
    from uq.space.options import space_and_model_form

    manoeuvre = manoeuvre_from_args(args, STUDY_DEFAULTS)
    ship = load_ship(args, manoeuvre.key)
    environment, ranges = environment_from_args(args, ranges=True)
    space, model_form = space_and_model_form(
        ship.coefficients, manoeuvre.default_outputs(), spread=args.spread, path=args.from_file,
        kind=args.distribution, parameters=None if args.parameters is None else args.parameters.split(","),
        model_form=not args.no_model_form, model_terms=getattr(manoeuvre, "model_terms", ()), manoeuvre=manoeuvre.key)
    space = with_environment(space, ship, environment, ranges)
    workdir = args.workdir if args.workdir else Path(str(args.out) + ".parts")
    if workdir.exists() and not workdir.is_dir():
        raise UsageError(f"--workdir {workdir} is a file; expected a folder for the campaign's chunks")
    options = CampaignOptions(args.chunk_size, scheduler=args.scheduler, workers=args.workers, workdir=workdir,
                              progress=not args.no_progress, force=args.force, output=args.out)
    if args.scheduler is None:  # a cluster's workers compile on their own machines
        prepare_kernel()
    return ship, manoeuvre, space, model_form, options, environment


@contextmanager
def _campaign_folder(args, workdir: Path):
    """The default OUT.parts folder goes when the command ends: after success (its chunks are in OUT), and on a
    failure (not an interruption, which a rerun resumes) if this run made it: its chunks came from inputs that
    failed and no rerun will resume them. A --workdir the user named stays."""
    made = args.workdir is None and not workdir.exists()
    try:
        yield
    except Exception:
        if made:
            shutil.rmtree(workdir, ignore_errors=True)
        raise
    if args.workdir is None and workdir.is_dir():
        shutil.rmtree(workdir, ignore_errors=True)


def cmd_sobol(args) -> int:
    from uq import run_sobol, save

    ship, manoeuvre, space, model_form, options, environment = _uq_inputs(args)
    with _campaign_folder(args, options.workdir):
        ds = run_sobol(ship, manoeuvre, space, args.n, args.seed, second_order=args.second_order,
                       groups=not args.no_groups, max_failed=args.max_failed, options=options, model_form=model_form,
                       environment=environment)
        save(ds, args.out)
    ranked, conf = ds["ST"].to_pandas(), ds["ST_conf"].to_pandas()
    print(f"wrote {args.out}; total-order indices S_T ± 95 % bootstrap interval (largest first):")
    for output in ranked.index:
        top = ranked.loc[output].sort_values(ascending=False).head(3)
        print(f"  {output}: " + ", ".join(f"{k} {v:.2f} ± {conf.loc[output, k]:.2f}" for k, v in top.items()))
    for line in _model_form_share_lines(ds):
        print(line)
    widest = float(np.nanmax(conf.to_numpy())) if conf.size else float("nan")
    if args.n < SMALL_SOBOL_N:
        print(f"mmguq: warning: N = {args.n} base points is small: the intervals reach ±{widest:.2f}, so close "
              f"indices do not rank reliably; use --n {SMALL_SOBOL_N} or more for conclusions", file=sys.stderr)
    return 0


def _check_failures(ds, label: str) -> None:
    """All samples failed: an error (nothing to summarise); some (up to --max-failed): a warning with the reasons."""
    import warnings

    n, failed = int(ds.attrs.get("N", ds.sizes.get("sample", 0))), int(ds.attrs.get("n_failed", 0))
    reasons = ds.attrs.get("diverged_reasons", "{}")
    if n and failed >= n:
        raise UsageError(f"{label}: all {n} samples failed (diverged: {reasons}); nothing to summarise. "
                         "Is --spread too wide (a spread above 100 % lets coefficients change sign)?")
    if failed:
        warnings.warn(f"{label}: {failed} of {n} samples failed (diverged: {reasons}); the statistics use the others")


def unit_label(name: str, units: str) -> str:
    """The unit an index is printed in: Lpp for ``*_lpp`` (stored as '1'), '-' for another ratio, else its units."""
    if name.endswith("_lpp"):
        return "Lpp"
    return "-" if units in ("", "1") else {"degree": "deg"}.get(units, units)


def interval_line(name: str, units: str, mean: float, values) -> str:
    """One index's line: its mean and 95 % interval, or the samples' range where they are too few (mmg.intervals)."""
    from mmg.intervals import MIN_SAMPLES_95, percentile_interval

    iv = percentile_interval(values)
    head = f"  {name} [{unit_label(name, units)}]: "
    if iv.kind == "none":
        return head + "no valid sample"
    bounds = f"[{iv.lower:.4g}, {iv.upper:.4g}]"
    if iv.is_interval:
        return head + f"mean {mean:.4g}, 95 % interval {bounds} ({iv.n} samples)"
    return head + f"mean {mean:.4g}, range {bounds} ({iv.n} samples: fewer than {MIN_SAMPLES_95}, no 95 % interval)"


def cmd_montecarlo(args) -> int:
    from uq import run_montecarlo, save

    ship, manoeuvre, space, model_form, options, environment = _uq_inputs(args)
    with _campaign_folder(args, options.workdir):
        ds = run_montecarlo(ship, manoeuvre, space, args.n, args.seed, max_failed=args.max_failed, options=options,
                            model_form=model_form, environment=environment)
        _check_failures(ds, "montecarlo")
        save(ds, args.out)
    print(f"wrote {args.out}; each index's mean and 95 % interval over its valid samples (their range below 40 of "
          f"them; {ship.name} scale), and what each band holds:")
    for line in _band_lines(ds):
        print(line)
    return 0


def _band_lines(ds) -> list[str]:
    """One line per output: mean and 95 % interval with units (:func:`interval_line`: the samples' range where they
    are too few); for an output with a model-form term, its parameter part's beside it; and what the band holds."""
    from mmg.intervals import percentile_interval
    from uq.space.model_form import SUFFIX

    outputs = [str(o) for o in ds["output"].values]
    lines = []
    for output in outputs:
        if output.endswith(SUFFIX) and output[:-len(SUFFIX)] in outputs:
            continue  # shown beside its prediction
        s = ds.sel(output=output)
        text = interval_line(output, str(s["output_units"].values), float(s["mean"]), ds[output].values)
        contents = str(s["band_contents"].values)
        if output + SUFFIX in outputs:
            p = percentile_interval(ds[output + SUFFIX].values)
            text += (f" = parameter part [{p.lower:.4g}, {p.upper:.4g}]"
                     " + model form (" + contents.removeprefix("parameter and model form (model form "))
            lines.append(text)
        else:
            lines.append(f"{text}; {contents}")
    return lines


def _model_form_share_lines(ds) -> list[str]:
    """The model-form group's total-order index per output (its share of the prediction's variance), if any."""
    from uq.space.model_form import GROUP

    if "ST_group" not in ds or GROUP not in [str(g) for g in ds["group"].values]:
        return []
    st, conf = ds["ST_group"].sel(group=GROUP), ds["ST_group_conf"].sel(group=GROUP)
    shares = [f"{o} {float(st.sel(output=o)):.2f} ± {float(conf.sel(output=o)):.2f}" for o in ds["output"].values
              if "and model form" in str(ds["band_contents"].sel(output=o).values)]
    return ["model-form share (S_T of the model-form group ± 95 % bootstrap interval): " + ", ".join(shares)]


def _add_studied_manoeuvre_options(p) -> None:
    """``--manoeuvre`` (the registered manoeuvres with indices) and their options, each once."""
    from mmg.manoeuvres.registry import registry

    studied = {key: cls for key, cls in registry().items() if cls.options is not None and cls.indices is not None}
    p.add_argument("--manoeuvre", choices=tuple(studied), default="turning", help="manoeuvre whose indices are studied")
    options = {}  # the studied manoeuvres' options, each once, with the manoeuvres that take it
    for key, cls in studied.items():
        for o in cls.options:
            options.setdefault(o.name, (o, []))[1].append(key)
    helps = {}
    for name, (o, keys) in options.items():
        own = {key: next(x.default for x in studied[key].options if x.name == name) for key in keys}
        shown = STUDY_DEFAULTS.get(name, o.default)
        if name not in STUDY_DEFAULTS and len(set(own.values())) > 1:  # --rudder: a turn's 35 deg, a stop's 0
            text = " (default: " + ", ".join(f"{key} {value:g}" for key, value in own.items() if value is not None) + ")"
        else:
            text = "" if shown is None else f" (default: {shown:g})"
        helps[name] = f"{', '.join(keys)}: {o.help}{text}"
    # a turn studied runs to 360 deg (ManoeuvreModel runs on to 720 deg where its outputs need the steady turn)
    helps["until_heading"] = "turning: heading change [deg] to run to (default: 360; the steady outputs' runs go on to 720)"
    # no defaults here: an option the chosen manoeuvre does not take is an error (manoeuvre_from_args), and a
    # manoeuvre's own options not given take their defaults (STUDY_DEFAULTS, else the manoeuvre's)
    add_manoeuvre_options(p, [o for o, _ in options.values()], defaults={name: None for name in options}, helps=helps)


def _add_uq_options(p, default_n: int):
    add_ship_and_set(p, "nominal coefficient set", "the --coefficients or --from file")
    _add_studied_manoeuvre_options(p)
    p.add_argument("--from", dest="from_file", type=Path, default=None,
                   help="coefficients TOML with uncertainty (covariance, ensemble or std), e.g. from mmguq identify")
    p.add_argument("--spread", default=None, help="spread around the nominal: 10%% or 'hull-Y=5%%,rudder=10%%'")
    p.add_argument("--distribution", choices=("uniform", "normal"), default=None,
                   help="distribution of --spread (default: uniform)")
    p.add_argument("--parameters", default=None, help="comma-separated names or groups that vary (default: all)")
    p.add_argument("--no-model-form", action="store_true",
                   help="leave out the model-form discrepancy of a --from file's [discrepancy] (parameter uncertainty "
                        "only; the output says so)")
    p.add_argument("--n", type=int, default=default_n, help=("base points N (N (D + 2) runs)" if default_n == 1024
                                                            else "samples"))
    p.add_argument("--seed", type=int, default=1, help="seed of the sampling")
    p.add_argument("--out", type=Path, required=True, help="result NetCDF file")
    p.add_argument("--chunk-size", type=int, default=2048, help="samples per chunk (bounds the memory; a rerun resumes by chunk)")
    p.add_argument("--workers", type=int, default=None, help="local processes (default: all cores)")
    p.add_argument("--scheduler", default=None,
                   help="Dask scheduler address (tcp://host:8786); an error when it has no workers for 60 s")
    p.add_argument("--workdir", type=Path, default=None, help="folder of finished chunks (default: OUT.parts); a rerun resumes")
    p.add_argument("--no-progress", action="store_true", help="no progress or estimate lines on stderr")
    p.add_argument("--force", action="store_true",
                   help="run even where the estimate says the campaign needs more memory or disk than there is")
    p.add_argument("--max-failed", type=float, default=MAX_FAILED,
                   help="largest share of failed runs accepted (diverged, or an index not reached; as in mmguq report)")
    add_environment_options(p, ranges=True)


def add_campaign_parsers(sub) -> None:
    """``mmguq sobol`` and ``mmguq montecarlo``."""
    so = sub.add_parser("sobol", help="Sobol sensitivity of a manoeuvre's indices (SALib)")
    _add_uq_options(so, 1024)
    so.add_argument("--second-order", action="store_true", help="also the second-order indices")
    so.add_argument("--no-groups", action="store_true", help="skip the group indices")
    so.set_defaults(func=cmd_sobol)
    mc = sub.add_parser("montecarlo", help="Monte Carlo propagation of coefficient uncertainty")
    _add_uq_options(mc, 4096)
    mc.set_defaults(func=cmd_montecarlo)
