"""``mmguq simulate`` (one standard manoeuvre, its indices and IMO verdict) and ``mmguq indices`` (of a measured run)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from reports.cli.environment_options import add_environment_options, environment_from_args
from mmg.indices.scaling import SCALES
from reports.cli.errors import UsageError
from reports.cli.options import add_manoeuvre_options, add_ship_and_set, load_ship, manoeuvre_from_args
from reports.cli.printing import emit, finite

INTEGER_INDICES = ("turn_direction", "first_turn_direction")
"""Indices that are whole numbers (+1 / -1): printed and written as integers."""


def _index_values(ds) -> tuple[dict, dict]:
    """Sample 0 of an indices Dataset, JSON-ready, and what each absent (null) index means (its ``absent``)."""
    ds = ds.isel(sample=0)
    ds = ds.rename({k: v for k, v in {"overshoot_deg": "overshoots_deg", "overshoot_time_s": "overshoot_times_s",
                                      "reversal_time_s": "reversal_times_s"}.items() if k in ds})
    out, absent = {}, {}
    for name, da in ds.data_vars.items():
        values = np.atleast_1d(np.asarray(da.values, dtype=float))
        if da.dtype == bool:
            out[name] = bool(values[0])
        elif da.ndim == 0 and name in INTEGER_INDICES and math.isfinite(values[0]):
            out[name] = int(values[0])
        elif da.ndim == 0:
            out[name] = finite(values[0])
            if out[name] is None and "absent" in da.attrs:
                absent[name] = da.attrs["absent"]
        else:
            out[name] = [finite(v) for v in values if math.isfinite(v)]
    return out, absent


def indices_summary(traj) -> dict:
    """The ``indices`` object of ``--json`` for sample 0 of a trajectory, at the run's own scale."""
    from mmg.manoeuvres.dispatch import indices

    return _index_values(indices(traj))[0]


def scaled_report(values: dict, attrs, scale: str | None, absent: dict | None = None) -> dict:
    """``scale`` (what the indices are given at), ``indices`` at that scale, the ``units`` of each, and what an
    absent one means: the run's own scale unless ``scale`` (model, full) names another (Froude-scaled)."""
    from mmg.indices.scaling import scaled_values, target_scale, unit_of

    try:
        target, ratio = target_scale(attrs, scale)
    except ValueError as exc:
        raise UsageError(f"--scale {scale}: {exc}") from None
    report = {"scale": target.json(), "indices": scaled_values(values, ratio),
              "units": {name: unit_of(name) for name, value in values.items() if not isinstance(value, str)}}
    if absent:
        report["absent"] = absent
    return report


def run_description(traj, manoeuvre) -> dict:
    """What was run: the manoeuvre with its attributes, the solver's step and the backend (at the ship's scale)."""
    attrs = traj.attrs
    recorded = manoeuvre.prepared(float(attrs["Lpp"]), float(attrs["U0"])).attrs()
    return {"manoeuvre_attrs": {k: v.tolist() if hasattr(v, "tolist") else v for k, v in recorded.items()},
            "solver": "RK4", "time_step_s": float(attrs["time_step_s"]),
            "time_step_lpp_u0": float(attrs["time_step_s"]) * float(attrs["U0"]) / float(attrs["Lpp"]),
            "backend": attrs["backend"], "ship_Lpp_m": float(attrs["Lpp"])}


def _simulate_one(ship, args, manoeuvre):
    from mmg.simulation.simulate import Execution, simulate
    from reports.cli.estimates import check_long_run

    # one ship: numpy's reference path ends a run of a few hundred steps (0.05 s) before Numba has
    # loaded its kernel (0.5 s); long runs (the spiral) pay for it
    m, p = manoeuvre.prepared(ship.particulars.Lpp, ship.particulars.U0), ship.particulars
    execution = Execution("numpy" if m.time_limit() < 2000 * m.default_step * p.Lpp / p.U0 else "auto")
    run = {"n_P": args.rps, "rudder_rate_deg_s": args.rudder_rate, "environment": environment_from_args(args)[0]}
    check_long_run(ship, manoeuvre, execution, args.out, args.force, **run)
    traj = simulate(ship, manoeuvre=manoeuvre, execution=execution, **run)
    if bool(traj.diverged.values[0]):
        raise UsageError(
            f"the simulation diverged ({traj.diverged_reason.values[0]}) at t = {float(traj.diverged_time.values[0]):.1f} s"
        )
    rule = m.stopping_rule()
    if rule is not None and not bool(traj["finished"].values[0]):
        import warnings

        end = float(traj["time"].values[-1])
        warnings.warn(f"the {m.key} run stopped at its time limit, {end:.0f} s ({end * p.U0 / p.Lpp:.0f} ship lengths), "
                      f"before {rule}: what it reports is of the shorter run")
    return traj


def cmd_simulate(args) -> int:
    from mmg.io.fileio import save_netcdf
    from reports import manoeuvre_plots as plots

    manoeuvre = manoeuvre_from_args(args)
    ship = load_ship(args, manoeuvre.key)
    # the runs of the manoeuvre's trial (a pull-out's: one to each side), the one asked for first
    runs = {name: _simulate_one(ship, args, m) for name, m in manoeuvre.trial_runs().items()}
    traj = next(iter(runs.values()))
    report = {"ship": ship.name, "coefficients": ship.coefficient_set, "manoeuvre": traj.attrs["manoeuvre"],
              "n_P_rps": float(traj.n_P.values[0, 0]), "rudder_rate_deg_s": float(traj.attrs["rudder_rate_deg_s"]),
              "environment": environment_from_args(args)[0].describe(), **run_description(traj, manoeuvre)}
    summary = manoeuvre.trial_summary(runs)
    if summary is not None:
        report.update(scaled_report(summary, traj.attrs, args.scale))
    elif manoeuvre.indices is not None:
        from mmg.manoeuvres.dispatch import imo_for_trajectory, indices

        ds = indices(traj)
        values, absent = _index_values(ds)
        report.update(scaled_report(values, traj.attrs, args.scale, absent))
        report["imo"] = imo_for_trajectory(traj, ds)
    elif args.scale is not None:
        raise UsageError(f"--scale: a {manoeuvre.key} run has no indices to give at a scale")
    new = args.out is not None and not Path(args.out).exists()
    try:
        if args.out:
            save_netcdf(traj, args.out)
        if args.plot:
            plots.FIGURES.get(type(manoeuvre), plots.plot_trajectory)(runs if len(runs) > 1 else traj, args.plot)
    except Exception:
        if new:  # the command failed: leave no output of it
            Path(args.out).unlink(missing_ok=True)
        raise
    emit(report, args.json)
    return 0


def cmd_indices(args) -> int:
    from mmg.io.runs import read_run
    from mmg.manoeuvres.dispatch import imo_for_trajectory, indices

    import warnings

    from mmg.io.run_checks import short_run_note

    traj = read_run(args.file)
    note = short_run_note(traj, str(args.file))
    if note:
        warnings.warn(note)
    ds = indices(traj)
    values, absent = _index_values(ds)
    report = {"file": str(args.file), "manoeuvre": traj.attrs.get("manoeuvre"),
              **scaled_report(values, traj.attrs, args.scale, absent), "imo": imo_for_trajectory(traj, ds)}
    emit(report, args.json)
    return 0


def add_scale_option(p) -> None:
    p.add_argument("--scale", choices=SCALES, default=None,
                   help="give the indices at model or full scale, Froude-scaled from the run's own where it differs "
                        "(default: the run's own scale; the output says which, with its Lpp)")


def add_run_options(p):
    """The ship, the propeller and rudder settings, and what ``mmguq simulate`` writes."""
    add_ship_and_set(p)
    p.add_argument("--rps", type=float, default=None, help="propeller revolutions [1/s] (default: self-propulsion at U0)")
    p.add_argument("--rudder-rate", type=float, default=None, help="rudder rate [deg/s] at this scale (default: 2.34 deg/s full scale, Froude-scaled)")
    p.add_argument("--out", type=Path, default=None, help="write the trajectory to this NetCDF file")
    p.add_argument("--plot", type=Path, default=None,
                   help="write the manoeuvre's standard figure (PNG or SVG): zig-zag heading and rudder with the "
                        "overshoots, spiral r' against delta, pull-out r against time (both sides), turning track")
    p.add_argument("--json", action="store_true", help="print one JSON object instead of tables")
    p.add_argument("--force", action="store_true",
                   help="run even where the estimate says a long run needs more memory or disk than there is")
    add_environment_options(p, ranges=False)


def add_simulate_parser(sub) -> None:
    """``mmguq simulate MANOEUVRE``: one subcommand per registered manoeuvre that has command-line options."""
    from mmg.manoeuvres.registry import registry

    sim = sub.add_parser("simulate", help="simulate a standard manoeuvre")
    msub = sim.add_subparsers(dest="manoeuvre", required=True)
    for key, cls in registry().items():
        if cls.options is not None:
            p = msub.add_parser(key, help=cls.summary)
            add_manoeuvre_options(p, cls.options)
            add_run_options(p)
            add_scale_option(p)
            p.set_defaults(func=cmd_simulate)


def add_indices_parser(sub) -> None:
    ind = sub.add_parser("indices", help="indices and IMO verdict of a measured run (MARIN or HSVA .dat, or CSV)")
    ind.add_argument("file", help="a run file (MARIN or HSVA .dat, or the CSV format) or a run name (tc_35, zz_-20, "
                                  "hsva_10_05, ...)")
    add_scale_option(ind)
    ind.add_argument("--json", action="store_true", help="print one JSON object instead of tables")
    ind.set_defaults(func=cmd_indices)
