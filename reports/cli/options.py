"""The options several commands share: the ship and its coefficient set, and a manoeuvre's own options."""

from __future__ import annotations

import sys
from pathlib import Path

from reports.cli.errors import UsageError

DEFAULT_SHIP = "kvlcc2-l7"


def ship_name(args) -> str:
    """The ship a command runs: the one the coefficient files given (``--coefficients``, ``--from``) record,
    unless ``--ship`` says otherwise (a warning when the two differ); else the default ship."""
    import warnings

    from mmg.io import coeffile

    recorded = []
    for option in ("coefficients", "from_file"):
        path = getattr(args, option, None)
        if path is not None and Path(path).suffix == ".toml" and Path(path).is_file():
            ship = coeffile.read(path).ship
            if ship:
                recorded.append((ship, path))
    given = getattr(args, "ship", None)
    if given is None:
        if len({ship for ship, _ in recorded}) > 1:
            raise UsageError("the coefficient files record different ships: "
                             + ", ".join(f"{p} ({s})" for s, p in recorded) + "; give --ship")
        return recorded[0][0] if recorded else DEFAULT_SHIP
    from mmg.io.datasets import check_recorded_ship

    name = ship_file_name(given)
    for ship, path in recorded:
        if ship != name:
            check_recorded_ship(ship, name, f"{path}")
            warnings.warn(f"--ship {given} overrides the ship {ship} recorded in {path} (a model of the same hull)")
    return given


def ship_file_name(ship: str) -> str:
    """The name of the ship ``--ship`` gives: a shipped ship's, or the ``name`` in a ship file."""
    path = Path(ship)
    if path.suffix == ".toml" and path.is_file():
        import tomllib

        try:
            with open(path, "rb") as fh:
                return str(tomllib.load(fh).get("name", path.stem))
        except (OSError, ValueError):  # the ship's reader says what is wrong with it
            return ship
    return ship


def load_ship(args, manoeuvre: str | None = None):
    """The ship of :func:`ship_name` with the ``--coefficients`` set: for the manoeuvre key ``manoeuvre``, the
    file's set for it where it has one (a calibrated file's turning set: :mod:`mmg.io.coeffile`), said on stderr."""
    import mmg

    name = ship_name(args)
    try:
        ship = mmg.load_ship(name, args.coefficients)
    except ValueError as exc:
        if getattr(args, "ship", None) is None and name != DEFAULT_SHIP:
            raise UsageError(f"{exc} (the ship {name!r} is recorded in the coefficient file; give --ship)") from None
        raise
    if getattr(args, "ship", None) is None and name != DEFAULT_SHIP:
        print(f"mmguq: note: ship {name}, as the coefficient file records (--ship to choose another)", file=sys.stderr)
    return ship_for_manoeuvre(args, ship, manoeuvre)


def ship_for_manoeuvre(args, ship, manoeuvre: str | None):
    """``ship`` (of :func:`load_ship`) with the ``--coefficients`` file's set for the manoeuvre key ``manoeuvre``
    where the file has one (:meth:`mmg.io.coeffile.CoefficientFile.for_manoeuvre`), said on stderr; else ``ship``."""
    path = getattr(args, "coefficients", None)
    if manoeuvre is None or path is None or Path(path).suffix != ".toml" or not Path(path).is_file():
        return ship
    from mmg.io import coeffile

    cf, source = coeffile.read_for(path, manoeuvre)
    if source == str(path):
        return ship
    print(f"mmguq: note: the {manoeuvre} manoeuvre takes {source} ({cf.description})", file=sys.stderr)
    return ship.with_coefficients(ship.coefficients.replace(**cf.values), source)


def manoeuvre_from_args(args, defaults: dict | None = None):
    """The manoeuvre ``args.manoeuvre`` from its options (:func:`mmg.manoeuvres.build`): those given (not None),
    else ``defaults``, else the manoeuvre's own. A command that offers the options of several manoeuvres
    (``sobol``, ``montecarlo``) refuses one the chosen manoeuvre does not take."""
    from mmg.manoeuvres.registry import build, manoeuvre_class, registry

    own = {o.name for o in manoeuvre_class(args.manoeuvre).options}
    for key, cls in registry().items():
        for o in cls.options or ():
            if o.name not in own and getattr(args, o.name, None) is not None:
                raise UsageError(f"{o.flag} is an option of the {key} manoeuvre, not of the {args.manoeuvre} "
                                 f"(its options: {', '.join(p.flag for p in manoeuvre_class(args.manoeuvre).options)})")
    values = {name: getattr(args, name) for name in own if getattr(args, name, None) is not None}
    return build(args.manoeuvre, **{**{k: v for k, v in (defaults or {}).items() if k in own}, **values})


def add_manoeuvre_options(p, options, defaults=None, helps=None) -> None:
    """The argparse options of a manoeuvre's :class:`mmg.manoeuvres.base.Option` s."""
    for o in options:
        p.add_argument(o.flag, type=o.type, choices=o.choices, default=(defaults or {}).get(o.name, o.default),
                       help=(helps or {}).get(o.name, o.help))


def ship_help() -> str:
    import mmg

    return f"ship name ({', '.join(mmg.available_ships())}) or a ship .toml file"


def add_ship_and_set(p, what: str = "coefficient set", recorded: str = "the --coefficients file") -> None:
    """``--ship`` (default: the ship the coefficient files record) and ``--coefficients``."""
    import mmg

    p.add_argument("--ship", default=None, help=f"{ship_help()} (default: the one {recorded} records, else kvlcc2-l7)")
    p.add_argument("--coefficients", default=None,
                   help=f"{what} ({', '.join(mmg.available_coefficient_sets())}) or a .toml file (default: the ship's)")
