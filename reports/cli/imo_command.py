"""``mmguq imo``: the IMO MSC.137(76) trial of a ship, every run its criteria need to both sides, the worse side's
verdict (:func:`mmg.simulation.imo_trial.imo_trial`)."""

from __future__ import annotations

from reports.cli.options import add_ship_and_set, load_ship, ship_for_manoeuvre
from reports.cli.printing import json_text, print_table


def _criterion_row(c: dict) -> tuple[str, str]:
    """One criterion as printed: the worse side's value against the limit, each side's value, PASS or FAIL."""
    sides = ", ".join(f"{key[6:]} {value:.3f}" for key, value in c.items() if key.startswith("value_")
                      and value is not None)
    if c["passed"] is None:
        return c["criterion"], c["note"] + (f" ({sides})" if sides else "")
    where = "the same on both sides" if c["side"] == "both" else f"on the {c['side']} side ({sides})"
    return c["criterion"], (f"{c['value']:.3f} {c['unit']} (limit {c['limit']:.3f}) {where}: "
                            f"{'PASS' if c['passed'] else 'FAIL'}")


def cmd_imo(args) -> int:
    from mmg.indices.scaling import run_scale
    from mmg.simulation.imo_trial import imo_runs, imo_trial
    from mmg.simulation.simulate import Execution
    from reports.cli.simulate_commands import _index_values, run_description

    ship = load_ship(args)
    # each manoeuvre with the file's set for it (a calibrated file's turning set for the turns)
    own = {key: ship_for_manoeuvre(args, ship, key) for key in dict.fromkeys(m.key for m in imo_runs())}
    trial = imo_trial(ship, by_manoeuvre={k: s.coefficients for k, s in own.items() if s is not ship},
                      n_P=args.rps, rudder_rate_deg_s=args.rudder_rate, execution=Execution("numpy"))
    verdict = trial.verdict()
    first = next(iter(trial.runs.values()))
    runs = {}
    for name, traj in trial.runs.items():
        values, absent = _index_values(trial.indices[name])
        runs[name] = {"side": trial.sides[name] or "both", **run_description(traj, trial.kinds[name].from_attrs(traj.attrs)),
                      "indices": values, **({"absent": absent} if absent else {})}
    report = {"ship": ship.name, "coefficients": ship.coefficient_set, "scale": run_scale(first.attrs).json(),
              "n_P_rps": float(first.n_P.values[0, 0]), "rudder_rate_deg_s": float(first.attrs["rudder_rate_deg_s"]),
              "runs": runs, "imo": verdict}
    if args.json:
        print(json_text(report))
        return 0
    print_table("run", [("ship", ship.name), ("coefficients", ship.coefficient_set),
                        ("scale", run_scale(first.attrs).describe()), ("L/V at full scale", f"{verdict['L_over_V_s']:.1f} s"),
                        ("runs", ", ".join(runs))])
    print_table("IMO MSC.137(76), worse side", [_criterion_row(c) for c in verdict["criteria"]]
                + [("verdict", verdict["verdict"])])
    return 0


def add_imo_parser(sub) -> None:
    p = sub.add_parser("imo", help="IMO MSC.137(76) verdict: every manoeuvre the criteria need, both sides, the worse "
                                   "side counts")
    add_ship_and_set(p)
    p.add_argument("--rps", type=float, default=None, help="propeller revolutions [1/s] (default: self-propulsion at U0)")
    p.add_argument("--rudder-rate", type=float, default=None,
                   help="rudder rate [deg/s] at this scale (default: 2.34 deg/s full scale, Froude-scaled)")
    p.add_argument("--json", action="store_true", help="print one JSON object instead of tables")
    p.set_defaults(func=cmd_imo)
