"""Coefficient files: one TOML format for shipped, identified and calibrated sets and parameter spaces.

Every reader and writer of coefficient files goes through this module. A file holds::

    name = "identified-lsq"            # the set's name
    description = "..."
    system = "prime-II"
    ship = "kvlcc2-l7"                 # the ship the set belongs to (optional)
    model = "abkowitz"                 # only for a non-MMG set; other top-level keys are kept as header

    [coefficients]                     # name = value, or name = { value, source, status, std, ... }
    Y_v = { value = -0.3025, source = "identified by LeastSquares ...", status = "identified", std = 0.0058 }

    [covariance]                       # optional: a multivariate normal over some coefficients
    names = ["Y_v", "N_r"]
    matrix = [[...], [...]]

    [ensemble]                         # optional: members (bootstrap refits, ANN members, posterior draws)
    names = [...]
    members = [[...], ...]

    [bounds]                           # optional: a uniform box (names, lower, upper)

    [discrepancy]                      # optional: model-form standard deviation per index kind (os1, os2, advance,
    os1 = 1.08                         # tactical_diameter), its dof in [calibration.discrepancy_dof]: uq.space.model_form

    [manoeuvre_sets.turning]           # optional: another set for some manoeuvres (mmguq calibrate's per-kind fit)
    manoeuvres = ["turning"]           # the manoeuvre keys it is for; description = "..." says why
    coefficients = { Y_v = -0.31 }     # the values that differ from [coefficients]
    covariance = { names, matrix }     # its own [covariance], [discrepancy] and [calibration] entries (replaced
    discrepancy = { ... }              # whole; what it lacks is the main set's)

    [identification] / [calibration] / [space] ...   # provenance tables, kept as they are

The uncertainty a reader uses is, in this order: ``[covariance]``, ``[ensemble]``, ``[bounds]``,
the ``std`` entries (``std = nan``: absent, the identifier did not estimate one; a reader holds that
coefficient at its value and says so). A calibrated set writes its posterior as ``[covariance]``; older calibrated
files with only ``[calibration.posterior_std]`` and ``[calibration.correlation]`` are read back
into one. Coefficient names are checked against the set's model (MMG or Abkowitz): a name the
model does not know is an error that suggests the nearest known names.
"""

from __future__ import annotations

import difflib
import json
import math
import tomllib
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Mapping

import numpy as np

from mmg.coefficients import MODEL_PARAMETERS, NEUTRAL_TRIM, Coefficients
from mmg.io.fileio import write_text_atomic

#: Tables with a meaning of their own; every other table is provenance, kept as read.
STRUCTURED = ("coefficients", "covariance", "ensemble", "bounds", "discrepancy")
MANOEUVRE_SETS = "manoeuvre_sets"
"""The table of the sets some manoeuvres take instead of the main one (module docstring); kept in ``tables``."""
_SET_PARTS = ("coefficients", "covariance", "discrepancy", "calibration")
_SET_KEYS = ("manoeuvres", "description") + _SET_PARTS
_TOP = ("name", "description", "system", "ship")
_ENTRY_KEYS = ("value", "source", "status", "std")


class CoefficientFileError(ValueError):
    """A coefficient file that cannot be read or written; the message names the file and the entry."""


@dataclass(frozen=True)
class CoefficientFile:
    """The content of one coefficient file (module docstring).

    ``coefficients`` is one set (a batch of one) in file order; ``covariance`` is
    ``(names, matrix)``; ``ensemble`` a :class:`Coefficients` batch; ``bounds`` is
    ``(names, lower, upper)``; ``extra`` holds other per-coefficient keys (``meaning``, ...);
    ``header`` other top-level keys; ``tables`` the provenance tables.
    """

    coefficients: Coefficients
    name: str = ""
    description: str = ""
    system: str = "prime-II"
    ship: str | None = None
    sources: Mapping[str, str] = field(default_factory=dict)
    status: Mapping[str, str] = field(default_factory=dict)
    std: Mapping[str, float] = field(default_factory=dict)
    covariance: tuple[tuple[str, ...], np.ndarray] | None = None
    ensemble: Coefficients | None = None
    bounds: tuple[tuple[str, ...], np.ndarray, np.ndarray] | None = None
    discrepancy: Mapping[str, float] = field(default_factory=dict)
    extra: Mapping[str, Mapping] = field(default_factory=dict)
    header: Mapping[str, object] = field(default_factory=dict)
    tables: Mapping[str, Mapping] = field(default_factory=dict)

    @property
    def model(self) -> str:
        return str(self.header.get("model", "mmg"))

    @property
    def values(self) -> dict[str, float]:
        return self.coefficients.to_dict()

    @property
    def uncertainty(self) -> str | None:
        """Which uncertainty a reader uses: ``covariance``, ``ensemble``, ``bounds``, ``std`` or None."""
        for kind, present in (("covariance", self.covariance), ("ensemble", self.ensemble),
                              ("bounds", self.bounds), ("std", self.std)):
            if present is not None and (kind != "std" or any(math.isfinite(v) for v in present.values())):
                return kind
        return None

    def metadata(self) -> dict:
        """Everything but the coefficient values, as plain data (header keys, tables, ``sources``)."""
        meta = {"name": self.name, "description": self.description, "system": self.system, **self.header}
        if self.ship is not None:
            meta["ship"] = self.ship
        meta.update({k: dict(v) for k, v in self.tables.items()})
        if self.discrepancy:
            meta["discrepancy"] = dict(self.discrepancy)
        meta["sources"] = dict(self.sources)
        return meta

    def manoeuvre_set(self, key: str | None) -> str | None:
        """The name of the ``[manoeuvre_sets]`` entry the manoeuvre ``key`` takes (None: the main set)."""
        for name, entry in self.tables.get(MANOEUVRE_SETS, {}).items():
            if key is not None and key in entry.get("manoeuvres", ()):
                return name
        return None

    def for_manoeuvre(self, key: str | None, where: str = "coefficient file") -> "CoefficientFile":
        """The set the manoeuvre ``key`` takes: the ``[manoeuvre_sets]`` entry that names it, as a file of its own
        (its values over the main ones; its covariance, discrepancy and calibration entries in place of the main
        set's where it has them; no sets of its own), else this file."""
        name = self.manoeuvre_set(key)
        if name is None:
            return self
        return _set_file(self, name, self.tables[MANOEUVRE_SETS][name], where)

    def with_(self, **changes) -> "CoefficientFile":
        """A copy with some fields changed (:func:`dataclasses.replace`)."""
        return replace(self, **changes)


# --- names -------------------------------------------------------------------------------------


def known_names(model: str) -> tuple[str, ...] | None:
    """The coefficient names a model's file may hold (None: not checked)."""
    if model == "mmg":
        return MODEL_PARAMETERS + (NEUTRAL_TRIM,)
    if model == "abkowitz":
        from mmg.model.abkowitz import ABKOWITZ_PARAMETERS, ASYMMETRY_TERMS

        return tuple(ABKOWITZ_PARAMETERS) + tuple(ASYMMETRY_TERMS)
    return None


def check_names(names, model: str, where: str) -> None:
    """Raise :class:`CoefficientFileError` for names ``model`` does not know, with the nearest known ones."""
    known = known_names(model)
    if known is None:
        return
    unknown = [n for n in names if n not in known]
    if unknown:
        near = {n: difflib.get_close_matches(n, known, n=3, cutoff=0.5) for n in unknown}
        hints = [f"{n!r} (did you mean {', '.join(near[n])}?)" if near[n] else repr(n) for n in unknown]
        label = {"mmg": "an MMG", "abkowitz": "an Abkowitz"}[model]
        raise CoefficientFileError(
            f"{where}: unknown coefficient name{'s' if len(unknown) > 1 else ''} {', '.join(hints)} "
            f"for {label} set (known: {', '.join(known)})")


# --- reading -----------------------------------------------------------------------------------


def _number(raw, where: str) -> float:
    if isinstance(raw, bool) or not isinstance(raw, (int, float)) or not math.isfinite(raw):
        raise CoefficientFileError(f"{where} must be a finite number, got {raw!r}")
    return float(raw)


def _std(raw, where: str) -> float:
    """A standard deviation: a non-negative number, or nan where the identifier did not estimate one (absent)."""
    if isinstance(raw, float) and math.isnan(raw):
        return raw
    value = _number(raw, where)
    if value < 0:
        raise CoefficientFileError(f"{where} must be non-negative (or nan: not estimated), got {raw!r}")
    return value


def _table(doc: dict, name: str, keys, where: str) -> list:
    entry = doc[name]
    if not isinstance(entry, dict):
        raise CoefficientFileError(f"{where}: [{name}] must be a table")
    missing = [k for k in keys if k not in entry]
    if missing:
        raise CoefficientFileError(f"{where}: [{name}] needs {', '.join(keys)} (missing {', '.join(missing)})")
    return [entry[k] for k in keys]


def _matrix(rows, shape, where: str) -> np.ndarray:
    try:
        m = np.asarray(rows, dtype=float)
    except (TypeError, ValueError):
        raise CoefficientFileError(f"{where} must be a numeric matrix") from None
    if m.shape != shape:
        raise CoefficientFileError(f"{where} must have shape {shape}, got {m.shape}")
    if not np.all(np.isfinite(m)):
        raise CoefficientFileError(f"{where} holds non-finite numbers")
    return m


def _covariance(names, m: np.ndarray, where: str) -> np.ndarray:
    """A ``[covariance]`` matrix checked to be one: symmetric (to rounding), no negative variance, no negative
    eigenvalue (beyond rounding). A singular one passes: what may use it is the reader's to say."""
    scale = float(np.max(np.abs(m), initial=0.0))
    if not np.allclose(m, m.T, rtol=1e-10, atol=1e-12 * scale):
        i, j = np.unravel_index(np.argmax(np.abs(m - m.T)), m.shape)
        raise CoefficientFileError(f"{where}: [covariance] matrix is not symmetric: ({names[i]}, {names[j]}) is "
                                   f"{m[i, j]:.4g} but ({names[j]}, {names[i]}) is {m[j, i]:.4g}")
    negative = [n for n, v in zip(names, np.diag(m)) if v < 0]
    if negative:
        raise CoefficientFileError(f"{where}: [covariance] has a negative variance for {', '.join(negative)} "
                                   f"({', '.join(f'{v:.4g}' for v in np.diag(m) if v < 0)}): not a covariance")
    smallest = float(np.linalg.eigvalsh(0.5 * (m + m.T))[0]) if len(names) else 0.0
    if smallest < -1e-10 * scale:
        raise CoefficientFileError(f"{where}: [covariance] matrix is not positive semi-definite (smallest eigenvalue "
                                   f"{smallest:.4g}; a correlation beyond +-1): not a covariance")
    return 0.5 * (m + m.T)


def parse(doc: dict, where: str = "coefficient file") -> CoefficientFile:
    """A :class:`CoefficientFile` from a parsed TOML document (``where`` names it in errors)."""
    if "coefficients" not in doc or not isinstance(doc["coefficients"], dict):
        raise CoefficientFileError(f"{where}: no [coefficients] table")
    header = {k: v for k, v in doc.items() if k not in _TOP and not isinstance(v, dict)}
    model = str(header.get("model", "mmg"))
    values, sources, status, std, extra = {}, {}, {}, {}, {}
    for name, entry in doc["coefficients"].items():
        at = f"{where}: [coefficients] {name}"
        if isinstance(entry, dict):
            values[name] = _number(entry.get("value"), at)
            if "source" in entry:
                sources[name] = str(entry["source"])
            if "status" in entry:
                status[name] = str(entry["status"])
            if "std" in entry:
                std[name] = _std(entry["std"], at + " std")
            rest = {k: v for k, v in entry.items() if k not in _ENTRY_KEYS}
            if rest:
                extra[name] = rest
        else:
            values[name] = _number(entry, at)
    check_names(values, model, where)
    coefficients = Coefficients.from_mapping(values)
    tables = {k: v for k, v in doc.items() if isinstance(v, dict) and k not in STRUCTURED}
    covariance = ensemble = bounds = None
    if "covariance" in doc:
        names, matrix = _table(doc, "covariance", ("names", "matrix"), where)
        names = tuple(str(n) for n in names)
        check_names(names, model, f"{where}: [covariance]")
        covariance = (names, _covariance(names, _matrix(matrix, (len(names), len(names)),
                                                         f"{where}: [covariance] matrix"), where))
    elif "calibration" in tables and "posterior_std" in tables["calibration"]:
        covariance = _legacy_posterior(tables["calibration"], where)
    if "ensemble" in doc:
        names, members = _table(doc, "ensemble", ("names", "members"), where)
        names = tuple(str(n) for n in names)
        check_names(names, model, f"{where}: [ensemble]")
        m = _matrix(members, (len(members), len(names)), f"{where}: [ensemble] members")
        ensemble = Coefficients(names, m)
    if "bounds" in doc:
        names, lower, upper = _table(doc, "bounds", ("names", "lower", "upper"), where)
        names = tuple(str(n) for n in names)
        check_names(names, model, f"{where}: [bounds]")
        lo = _matrix(lower, (len(names),), f"{where}: [bounds] lower")
        hi = _matrix(upper, (len(names),), f"{where}: [bounds] upper")
        bounds = (names, lo, hi)
    discrepancy = {str(k): _number(v, f"{where}: [discrepancy] {k}") for k, v in doc.get("discrepancy", {}).items()}
    ship = doc.get("ship")
    if ship is None:
        for section in ("identification", "calibration"):
            if isinstance(doc.get(section), dict) and doc[section].get("ship"):
                ship = doc[section]["ship"]
                break
    cf = CoefficientFile(
        coefficients=coefficients, name=str(doc.get("name", "")), description=str(doc.get("description", "")),
        system=str(doc.get("system", "prime-II")), ship=None if ship is None else str(ship),
        sources=sources, status=status, std=std, covariance=covariance, ensemble=ensemble, bounds=bounds,
        discrepancy=discrepancy, extra=extra, header=header, tables=tables)
    sets = tables.get(MANOEUVRE_SETS, {})
    if not isinstance(sets, dict):
        raise CoefficientFileError(f"{where}: [{MANOEUVRE_SETS}] must be a table of sets")
    taken = {}
    for name, entry in sets.items():
        _set_file(cf, name, entry, where)  # each set checked now: an error names the file and the set
        for key in entry["manoeuvres"]:
            if key in taken:
                raise CoefficientFileError(f"{where}: [{MANOEUVRE_SETS}] names the manoeuvre {key!r} in two sets "
                                           f"({taken[key]}, {name}): each manoeuvre takes one")
            taken[key] = name
    return cf


def _set_file(cf: CoefficientFile, name: str, entry, where: str) -> CoefficientFile:
    """The file of ``cf``'s ``[manoeuvre_sets.<name>]`` (:meth:`CoefficientFile.for_manoeuvre`), checked as a file is."""
    at = f"{where}: [{MANOEUVRE_SETS}.{name}]"
    if not isinstance(entry, dict):
        raise CoefficientFileError(f"{at} must be a table")
    unknown = [k for k in entry if k not in _SET_KEYS]
    keys = entry.get("manoeuvres")
    if unknown or not isinstance(keys, list) or not keys or not all(isinstance(k, str) for k in keys):
        raise CoefficientFileError(f"{at} needs manoeuvres = [manoeuvre keys, ...] and may hold "
                                   f"{', '.join(_SET_KEYS[1:])}" + (f"; unknown: {', '.join(unknown)}" if unknown else ""))
    doc = {"name": f"{cf.name} [{MANOEUVRE_SETS}.{name}]", "description": str(entry.get("description", cf.description)),
           "system": cf.system, **({"ship": cf.ship} if cf.ship else {}), **cf.header,
           "coefficients": {**cf.values, **entry.get("coefficients", {})},
           **{k: v for k, v in cf.tables.items() if k != MANOEUVRE_SETS}}
    for part, own in (("covariance", cf.covariance), ("discrepancy", dict(cf.discrepancy) or None)):
        if part in entry:
            doc[part] = entry[part]
        elif own is not None:
            doc[part] = own if part == "discrepancy" else {"names": list(own[0]), "matrix": own[1].tolist()}
    if "calibration" in entry:
        doc["calibration"] = {**cf.tables.get("calibration", {}), **entry["calibration"]}
    return parse(doc, at)


def _legacy_posterior(cal: dict, where: str):
    """``(names, covariance)`` from a calibrated file's ``posterior_std`` and ``correlation`` tables."""
    std = {str(k): _number(v, f"{where}: [calibration.posterior_std] {k}") for k, v in cal["posterior_std"].items()}
    names = tuple(std)
    s = np.array([std[n] for n in names])
    corr = cal.get("correlation")
    c = (_matrix([corr[n] for n in names], (len(names), len(names)), f"{where}: [calibration.correlation]")
         if isinstance(corr, dict) and all(n in corr for n in names) else np.eye(len(names)))
    return names, c * np.outer(s, s)


def read(path: str | Path) -> CoefficientFile:
    """Read a coefficient file; errors name the file and the entry."""
    path = Path(path)
    if path.is_dir():
        raise CoefficientFileError(f"coefficient file {path} is a folder; expected a .toml file")
    if not path.is_file():
        raise FileNotFoundError(f"coefficient file {path} does not exist")
    try:
        with open(path, "rb") as fh:
            doc = tomllib.load(fh)
    except tomllib.TOMLDecodeError as exc:
        raise CoefficientFileError(f"{path}: not valid TOML ({exc})") from None
    except UnicodeDecodeError:
        raise CoefficientFileError(f"{path}: not a text file (expected a TOML coefficient file)") from None
    return parse(doc, str(path))


def read_for(path: str | Path, manoeuvre: str | None) -> tuple[CoefficientFile, str]:
    """The coefficient file ``path`` as the manoeuvre ``manoeuvre`` (a key) takes it
    (:meth:`CoefficientFile.for_manoeuvre`: a calibrated file's turning set for a turning circle), and the name that
    says which set it is (``"cal.toml [manoeuvre_sets.turning]"``)."""
    cf = read(path)
    chosen = cf.manoeuvre_set(manoeuvre)
    if chosen is None:
        return cf, str(path)
    return cf.for_manoeuvre(manoeuvre, str(path)), f"{path} [{MANOEUVRE_SETS}.{chosen}]"


# --- writing -----------------------------------------------------------------------------------


def toml_value(value) -> str:
    """One TOML value: numbers (non-finite as nan/inf), booleans, strings, arrays, None as ""."""
    if isinstance(value, (bool, np.bool_)):
        return "true" if value else "false"
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    if isinstance(value, (float, np.floating)):
        v = float(value)
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(value, (list, tuple, np.ndarray)):
        return "[" + ", ".join(toml_value(v) for v in value) + "]"
    if value is None:
        return '""'
    return json.dumps(str(value), ensure_ascii=False)


def _key(name: str) -> str:
    return name if name.replace("_", "").replace("-", "").isalnum() else json.dumps(name)


def _matrix_lines(key: str, rows) -> list[str]:
    return [f"{key} = ["] + [f"  {toml_value(list(r))}," for r in rows] + ["]"]


def _table_lines(title: str, table: Mapping) -> list[str]:
    scalars = [(k, v) for k, v in table.items() if not isinstance(v, Mapping)]
    subs = [(k, v) for k, v in table.items() if isinstance(v, Mapping)]
    lines = ["", f"[{title}]"] + [f"{_key(k)} = {toml_value(v)}" for k, v in scalars]
    for k, v in subs:
        lines += _table_lines(f"{title}.{_key(k)}", v)
    return lines


def dumps(cf: CoefficientFile) -> str:
    """The TOML text of a coefficient file (module docstring); coefficient values must be finite."""
    lines = [f"name = {toml_value(cf.name)}", f"description = {toml_value(cf.description)}",
             f"system = {toml_value(cf.system)}"]
    if cf.ship is not None:
        lines.append(f"ship = {toml_value(cf.ship)}")
    lines += [f"{_key(k)} = {toml_value(v)}" for k, v in cf.header.items()]
    lines += ["", "[coefficients]"]
    for name, value in cf.values.items():
        if not math.isfinite(value):
            raise CoefficientFileError(f"cannot write coefficient {name} = {value}: values must be finite")
        entry = {"value": value}
        for key, table in (("source", cf.sources), ("status", cf.status), ("std", cf.std)):
            if name in table:
                entry[key] = table[name]
        entry.update(cf.extra.get(name, {}))
        if len(entry) == 1:
            lines.append(f"{_key(name)} = {toml_value(value)}")
        else:
            lines.append(f"{_key(name)} = {{ " + ", ".join(f"{k} = {toml_value(v)}" for k, v in entry.items()) + " }")
    if cf.covariance is not None:
        names, matrix = cf.covariance
        lines += ["", "[covariance]", f"names = {toml_value(list(names))}", *_matrix_lines("matrix", matrix)]
    if cf.ensemble is not None:
        lines += ["", "[ensemble]", f"names = {toml_value(list(cf.ensemble.names))}",
                  *_matrix_lines("members", cf.ensemble.values)]
    if cf.bounds is not None:
        names, lower, upper = cf.bounds
        lines += ["", "[bounds]", f"names = {toml_value(list(names))}", f"lower = {toml_value(list(lower))}",
                  f"upper = {toml_value(list(upper))}"]
    if cf.discrepancy:
        lines += _table_lines("discrepancy", cf.discrepancy)
    for title, table in cf.tables.items():
        lines += _table_lines(_key(title), table)
    return "\n".join(lines) + "\n"


def write(path: str | Path, cf: CoefficientFile) -> Path:
    """Write ``cf`` to ``path`` atomically, after checking that the text reads back; returns the path."""
    text = dumps(cf)
    parse(tomllib.loads(text), str(path))  # never leave a file the readers cannot parse
    return write_text_atomic(path, text)
