"""Measured free-running runs read into the trajectory Dataset of :mod:`mmg.trajectory`.

Measured runs then get their indices from the same code as simulated ones
(:func:`mmg.indices.indices`). The data folder is :func:`mmg.data_paths.data_dir`.

MARIN (SIMMAN 2008) files, :func:`read_marin`
    Two text lines, a blank line, then 11 tab-separated columns: t [s], x0, y0 [m] (earth-fixed),
    phi [deg], psi [deg], dx0/dt, dy0/dt [m/s] (earth-fixed), p [deg/s], r [deg/s], delta [deg],
    n [rpm], at full scale (model 1:45.714, Lpp 7.0 m model, 320 m ship). What the data show:

    - every value has 3 significant digits, so the time column resolves 1 s after 100 s and 10 s
      after 1000 s (and x, y resolve 10 m beyond 1000 m, psi 1 deg beyond 100 deg). Time is
      rebuilt as index x dt, with dt the least-squares slope of the time column against the
      index: 0.13526 s in all four files (50 Hz at model scale is 0.13522 s; REFERENCE §3 quotes
      0.1352 s, which drifts 1 s behind over the 2130 s turning runs);
    - heading, y and r follow the MMG convention: in ``tc_-35`` psi, r and y grow together
      (a turn to starboard); only the rudder has SIMMAN's sign (delta > 0 turns to port), so it
      is negated;
    - the files do not say which point of the hull x0, y0 and the velocities refer to. They are
      taken as midship (pass ``reference_x`` [m, ahead of midship] to move them). Read so, the
      files reproduce REFERENCE §3's indices; taken as the centre of gravity (x_G = 11.2 m),
      advance would grow and transfer shrink by 0.035 Lpp;
    - u and v are the earth-fixed velocities rotated into the body axes by psi. In the turning
      runs these velocities differ from the derivative of the positions by an offset of about
      0.1 m/s fixed in the earth frame (the integrated velocities drift some 90 m per loop, the
      positions close their loops), so the speed wobbles by about +-0.1 m/s around each loop;
      r runs 0.004-0.007 deg/s above dpsi/dt;
    - trailing lines holding only tabs or spaces are ignored.

    Attributes: ``manoeuvre`` and the angles from the file name (``tc_35`` is a 35 deg turn,
    ``zz_20`` a 20/20 zig-zag, both first to port in SIMMAN's sign), ``first_rudder``,
    ``execute_time`` (rudder starts to move: first 0.5 deg of rudder motion), ``U0`` and
    ``n_P_approach`` (means over the approach, see :func:`mmg.indices.approach_speed`),
    ``Lpp``, ``scale`` (full-scale length / this run's length, as :attr:`mmg.ship.Particulars.scale`:
    1 for the ship, 45.714 with ``model_scale=True``), ``model_scale_ratio``, ``source`` (the file).

HSVA (SIMMAN 2008) files, :func:`read_hsva`
    Nine zig-zags of the KVLCC2 model (1:45.714, Lpp 7.000 m), ``HSVA_CPMC_KVLCC2_Z_<a>_<b>.dat``:
    four text lines in cp1252 (the third names the manoeuvre, e.g. ``Z10°/5°``), then 12
    whitespace-separated columns every 0.05 s at MODEL scale: time [s], x0, y0 [m] (earth-fixed,
    midship, y to starboard), psi [deg] (positive to starboard), dx0/dt, dy0/dt [m/s] (earth-fixed),
    r [deg/s], an unused channel, delta [deg] (SIMMAN sign: positive steers to port, so negated),
    n [rps], thrust [N], torque [N m] (REFERENCE §3b: the HSVA report's "full scale, 13 channels" is
    wrong for these files). The angles come from the title line and must agree with the file name.
    Attributes as for MARIN runs, with ``facility = "HSVA"``, ``scale`` 45.714 (model scale).

CSV runs, :func:`read_csv_run` and :func:`write_csv_run`; :func:`read_run` recognises every format by content
    Any measured run, in the MMG sign convention (x along the approach course, y to starboard,
    psi and r clockwise from above, delta > 0 turns to starboard), midship values::

        # mmg-uq free-running run
        # Lpp = 7.0
        # manoeuvre = zigzag
        # rudder_angle_deg = 20
        # heading_angle_deg = 20
        time_s,x_m,y_m,psi_deg,u_m_s,v_m_s,r_deg_s,delta_deg,n_rps
        0.0,0.0,0.0,0.0,1.179,0.0,0.0,0.0,10.33
        ...

    Lines starting with ``#`` before the column names are comments; those of the form
    ``# key = value`` become attributes (numbers where they parse as one). ``Lpp`` [m] is required
    (here or as a keyword of :func:`read_csv_run`); ``execute_time`` [s] and ``U0`` [m/s] are
    found from the data when absent. Columns may come in any order; other columns are ignored.
"""

from __future__ import annotations

import math
import re
import warnings
from pathlib import Path

import numpy as np
import xarray as xr

from mmg.fileio import atomic_write
from mmg.data_paths import HSVA_RUNS, MARIN_RUNS, data_dir, hsva_run_path, marin_run_path
from mmg.indices import approach_speed, execute_time
from mmg.plausibility import PlausibilityWarning, headings_look_like_radians, integrated_heading_deg
from mmg.trajectory import make_trajectory

MARIN_SCALE = 45.714
MARIN_LPP_FULL_SCALE = 320.0
MARIN_COLUMNS = ("t", "x0", "y0", "phi", "psi", "dx0/dt", "dy0/dt", "p", "r", "delta", "n")
MARIN_HEADER_LINES = 3
_MARIN_NAME = re.compile(r"_(?P<kind>tc|zz)_(?P<angle>-?\d+(?:\.\d+)?)_m\.dat$")

CSV_COLUMNS = ("time_s", "x_m", "y_m", "psi_deg", "u_m_s", "v_m_s", "r_deg_s", "delta_deg", "n_rps")
CSV_TITLE = "# mmg-uq free-running run (format: mmg.freerunning module docstring)"


# --- reading text tables -----------------------------------------------------------------------


def _read_lines(path: Path, what: str) -> list[str]:
    if path.is_dir():
        raise ValueError(f"{path} is a folder; expected a {what}")
    try:
        return path.read_text(encoding="utf-8").splitlines()
    except FileNotFoundError:
        raise FileNotFoundError(
            f"{what} not found: {path} (data directory: {data_dir()}; set MMGUQ_DATA to change it)"
        ) from None
    except UnicodeDecodeError as exc:
        raise ValueError(f"{path}: not a text file (byte 0x{exc.object[exc.start]:02x} at position {exc.start}); "
                         f"expected a {what}") from None
    except PermissionError:
        raise ValueError(f"{path}: cannot be read (permission denied); expected a readable {what}") from None


def _parse_rows(path: Path, lines: list[str], first_line: int, delimiter: str, columns: tuple[str, ...]) -> np.ndarray:
    """Numbers from ``lines`` (line numbers count from ``first_line``), one row per line, checked against ``columns``."""
    while lines and not lines[-1].strip():
        lines = lines[:-1]
    separator = "tab" if delimiter == "\t" else repr(delimiter)
    rows = []
    for number, line in enumerate(lines, start=first_line):
        fields = line.split(delimiter)
        if not line.strip():
            raise ValueError(f"{path}, line {number}: blank line inside the data (only trailing blank lines are allowed)")
        if len(fields) != len(columns):
            raise ValueError(
                f"{path}, line {number}: expected {len(columns)} {separator}-separated columns "
                f"({', '.join(columns)}), found {len(fields)}"
            )
        try:
            rows.append([float(field) for field in fields])
        except ValueError:
            bad = next(i for i, field in enumerate(fields) if not _is_number(field))
            raise ValueError(
                f"{path}, line {number}, column {bad + 1} ({columns[bad]}): not a number: {fields[bad].strip()!r}"
            ) from None
        if not all(math.isfinite(x) for x in rows[-1]):
            bad = next(i for i, x in enumerate(rows[-1]) if not math.isfinite(x))
            raise ValueError(f"{path}, line {number}, column {bad + 1} ({columns[bad]}): {fields[bad].strip()!r} "
                             "is not a finite number")
    if not rows:
        raise ValueError(f"{path}: no data rows (expected {len(columns)} {separator}-separated columns: {', '.join(columns)})")
    return np.array(rows)


def _check_time(path: Path, time: np.ndarray, first_line: int, column: str) -> None:
    """Time must increase strictly, row by row (the error names the first line where it does not)."""
    steps = np.diff(time)
    if (steps <= 0).any():
        i = int(np.argmax(steps <= 0))
        raise ValueError(f"{path}, line {first_line + i + 1}, column {column}: time {time[i + 1]:g} s does not "
                         f"increase from the previous line's {time[i]:g} s (expected strictly increasing times)")


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def _finish(ds: xr.Dataset, attrs: dict) -> xr.Dataset:
    """Execute time and approach speed from the data unless given in ``attrs``."""
    ds.attrs.update(attrs)
    if "execute_time" not in ds.attrs:
        ds.attrs["execute_time"] = float(execute_time(ds)[0])
    if "U0" not in ds.attrs:
        ds.attrs["U0"] = float(approach_speed(ds)[0])
    before = ds["time"] <= ds.attrs["execute_time"]
    ds.attrs.setdefault("n_P_approach", float(ds["n_P"].isel(sample=0).where(before).mean()))
    return ds


# --- MARIN ---------------------------------------------------------------------------------------


def _marin_path(path_or_run) -> Path:
    # a run name (tc_35, zz_-20), given as a str or a Path, unless a file of that name is here
    name = str(path_or_run)
    if name in MARIN_RUNS and not Path(name).exists():
        return marin_run_path(name)
    return Path(path_or_run)


def _marin_manoeuvre(path: Path) -> dict:
    """Manoeuvre attributes from a MARIN file name (SIMMAN rudder sign: positive is to port)."""
    match = _MARIN_NAME.search(path.name)
    if not match:
        raise ValueError(
            f"{path}: cannot tell the manoeuvre from the file name (expected a name ending in "
            "_tc_<rudder deg>_m.dat or _zz_<rudder deg>_m.dat, e.g. MARIN_FREE_KVLCC2_zz_-20_m.dat)"
        )
    angle_simman = float(match["angle"])
    attrs = {"rudder_angle_deg": abs(angle_simman), "first_rudder": "port" if angle_simman > 0 else "starboard"}
    if match["kind"] == "tc":
        return {"manoeuvre": "turning", **attrs}
    return {"manoeuvre": "zigzag", "heading_angle_deg": abs(angle_simman), **attrs}


def read_marin(
    path_or_run,
    *,
    lpp: float = MARIN_LPP_FULL_SCALE,
    scale: float = MARIN_SCALE,
    model_scale: bool = False,
    reference_x: float = 0.0,
) -> xr.Dataset:
    """A MARIN SIMMAN free-running file (or run name such as ``"tc_35"``) as a one-sample trajectory.

    ``lpp`` [m] and the file's values are full scale; ``model_scale=True`` Froude-scales the run
    to the model (lengths / scale, times and speeds / sqrt(scale)). ``reference_x`` [m, full
    scale] is where the measured point lies ahead of midship (0: the file is taken as midship).
    """
    path = _marin_path(path_or_run)
    lines = _read_lines(path, "MARIN free-running file")
    manoeuvre = _marin_manoeuvre(path)
    table = _parse_rows(path, lines[MARIN_HEADER_LINES:], MARIN_HEADER_LINES + 1, "\t", MARIN_COLUMNS)
    column = dict(zip(MARIN_COLUMNS, table.T))

    index = np.arange(len(table), dtype=float)
    time_step = float(np.dot(index, column["t"]) / np.dot(index, index))
    psi = np.unwrap(np.radians(column["psi"]))
    r = np.radians(column["r"])
    # move the measured point to midship (rigid body: v_point = v_mid + x r)
    cos, sin = np.cos(psi), np.sin(psi)
    x = column["x0"] - reference_x * cos
    y = column["y0"] - reference_x * sin
    dxdt = column["dx0/dt"] + reference_x * sin * r
    dydt = column["dy0/dt"] - reference_x * cos * r

    length, speed, rate = 1.0, 1.0, 1.0  # Froude scale factors
    if model_scale:
        length, speed, rate = 1 / scale, 1 / math.sqrt(scale), math.sqrt(scale)
    data = {
        "u": (dxdt * cos + dydt * sin) * speed,
        "v": (-dxdt * sin + dydt * cos) * speed,
        "r": r * rate,
        "x": x * length,
        "y": y * length,
        "psi": psi,
        "delta": -np.radians(column["delta"]),  # SIMMAN: delta > 0 turns to port
        "n_P": column["n"] / 60.0 * rate,
    }
    ds = make_trajectory(index * time_step / rate, data, attrs={"ship": "KVLCC2", "Lpp": lpp * length})
    return _finish(ds, {
        **manoeuvre,
        "source": str(path),
        "facility": "MARIN",
        "scale": float(scale) if model_scale else 1.0,
        "model_scale_ratio": float(scale),
        "model_Lpp": lpp / scale,
        "time_step": time_step / rate,
        "reference_point": "midship" if reference_x == 0 else f"midship (moved from {reference_x:g} m ahead of it)",
        "sign_convention": "MMG (rudder negated from SIMMAN's)",
    })


# --- HSVA ----------------------------------------------------------------------------------------

HSVA_COLUMNS = ("t", "x0", "y0", "psi", "dx0/dt", "dy0/dt", "r", "unused", "delta", "n", "thrust", "torque")
HSVA_HEADER_LINES = 4
HSVA_LPP = 7.0
_HSVA_TITLE = re.compile(r"Z\s*(?P<rudder>\d+(?:\.\d+)?)\s*°?\s*/\s*(?P<heading>\d+(?:\.\d+)?)\s*°?")
_HSVA_NAME = re.compile(r"_Z_(?P<rudder>\d+)_(?P<heading>\d+)\.dat$", re.IGNORECASE)


def _decode(path: Path, encoding: str, what: str) -> list[str]:
    try:
        raw = path.read_bytes()
    except FileNotFoundError:
        raise FileNotFoundError(
            f"{what} not found: {path} (data directory: {data_dir()}; set MMGUQ_DATA to change it)") from None
    except IsADirectoryError:
        raise ValueError(f"{path} is a folder; expected a {what}") from None
    try:
        return raw.decode(encoding).splitlines()
    except UnicodeDecodeError as exc:
        raise ValueError(f"{path}: not a text file ({what}; byte {exc.start} is not {encoding})") from None


def read_hsva(path_or_run, *, lpp: float = HSVA_LPP, scale: float = MARIN_SCALE) -> xr.Dataset:
    """An HSVA SIMMAN free-running file (or run name such as ``"hsva_10_05"``) as a one-sample trajectory.

    The files are at model scale (``lpp`` 7.0 m, ``scale`` 45.714 to full scale); nothing is scaled.
    """
    path = hsva_run_path(path_or_run) if isinstance(path_or_run, str) and path_or_run in HSVA_RUNS else Path(path_or_run)
    lines = _decode(path, "cp1252", "HSVA free-running file")
    title = " ".join(lines[:HSVA_HEADER_LINES])
    match = _HSVA_TITLE.search(title)
    if len(lines) <= HSVA_HEADER_LINES or not match:
        raise ValueError(f"{path}: not an HSVA zig-zag file (expected {HSVA_HEADER_LINES} text lines naming the "
                         "manoeuvre, e.g. 'Z10°/5°', then 12 whitespace-separated columns)")
    rudder, heading = float(match["rudder"]), float(match["heading"])
    named = _HSVA_NAME.search(path.name)
    if named and (float(named["rudder"]), float(named["heading"])) != (rudder, heading):
        raise ValueError(f"{path}: the title says Z{rudder:g}/{heading:g} but the file name says "
                         f"Z{named['rudder']}/{named['heading']}")
    rows = [" ".join(line.split()) for line in lines[HSVA_HEADER_LINES:]]
    table = _parse_rows(path, rows, HSVA_HEADER_LINES + 1, " ", HSVA_COLUMNS)
    column = dict(zip(HSVA_COLUMNS, table.T))
    psi = np.unwrap(np.radians(column["psi"]))
    cos, sin = np.cos(psi), np.sin(psi)
    data = {
        "u": column["dx0/dt"] * cos + column["dy0/dt"] * sin,
        "v": -column["dx0/dt"] * sin + column["dy0/dt"] * cos,
        "r": np.radians(column["r"]),
        "x": column["x0"],
        "y": column["y0"],
        "psi": psi,
        "delta": -np.radians(column["delta"]),  # SIMMAN: delta > 0 steers to port
        "n_P": column["n"],
    }
    ds = make_trajectory(column["t"], data, attrs={"ship": "KVLCC2", "Lpp": float(lpp)})
    first = _first_rudder_side(data["delta"])
    return _finish(ds, {
        "manoeuvre": "zigzag", "rudder_angle_deg": rudder, "heading_angle_deg": heading, "first_rudder": first,
        "facility": "HSVA", "source": str(path), "scale": float(scale), "model_scale_ratio": float(scale),
        "model_Lpp": float(lpp), "time_step": float(np.median(np.diff(column["t"]))), "reference_point": "midship",
        "sign_convention": "MMG (rudder negated from SIMMAN's)",
    })


def _first_rudder_side(delta: np.ndarray) -> str:
    moved = np.flatnonzero(np.abs(delta - delta[0]) > math.radians(EXECUTE_SIDE_DEG))
    if not moved.size:
        raise ValueError("the rudder never moves: not a zig-zag")
    return "starboard" if delta[moved[0]] > delta[0] else "port"


EXECUTE_SIDE_DEG = 2.0
"""Rudder travel [deg] from its first value that tells which side the first rudder goes to."""


# --- CSV -------------------------------------------------------------------------------------------


def _attribute_value(text: str):
    text = text.strip()
    try:
        return float(text)
    except ValueError:
        return text


def read_csv_run(path, **attrs) -> xr.Dataset:
    """A measured run in the CSV format of the module docstring; ``attrs`` add to or override the header's."""
    path = Path(path)
    lines = _read_lines(path, "measured-run CSV file")
    header = {}
    number = 0
    while number < len(lines) and lines[number].lstrip().startswith("#"):
        key, equals, value = lines[number].lstrip()[1:].partition("=")
        if equals and key.strip():
            header[key.strip()] = _attribute_value(value)
        number += 1
    if number == len(lines) or not lines[number].strip():
        raise ValueError(f"{path}: no column-name line after the '#' header (expected: {','.join(CSV_COLUMNS)})")
    names = tuple(name.strip() for name in lines[number].split(","))
    missing = [name for name in CSV_COLUMNS if name not in names]
    if missing:
        raise ValueError(
            f"{path}, line {number + 1}: missing column(s) {', '.join(missing)} (expected: {', '.join(CSV_COLUMNS)})"
        )
    table = _parse_rows(path, lines[number + 1:], number + 2, ",", names)
    column = {name: table[:, names.index(name)] for name in CSV_COLUMNS}
    _check_time(path, column["time_s"], number + 2, "time_s")
    if headings_look_like_radians(column["psi_deg"], column["delta_deg"], column["time_s"], column["r_deg_s"]):
        turned = integrated_heading_deg(column["time_s"], column["r_deg_s"])
        warnings.warn(
            f"{path}: column psi_deg changes by {np.ptp(column['psi_deg']):.3g} over the run, while the rudder "
            f"moves {np.ptp(column['delta_deg']):.3g} deg and r_deg_s turns the ship through {turned:.3g} deg: "
            "the headings look like radians (expected degrees; multiply by 180/pi), and the indices will be NaN",
            PlausibilityWarning, stacklevel=2)

    header.update(attrs)
    if "Lpp" not in header:
        raise ValueError(f"{path}: needs the ship length: add a header line '# Lpp = <m>' or pass Lpp=... to read_csv_run")
    original = header.pop("source", None)
    data = {
        "u": column["u_m_s"],
        "v": column["v_m_s"],
        "r": np.radians(column["r_deg_s"]),
        "x": column["x_m"],
        "y": column["y_m"],
        "psi": np.radians(column["psi_deg"]),
        "delta": np.radians(column["delta_deg"]),
        "n_P": column["n_rps"],
    }
    ds = make_trajectory(column["time_s"], data)
    if original is not None and original != str(path):
        header["original_source"] = original
    return _finish(ds, {**header, "source": str(path)})


def write_csv_run(ds: xr.Dataset, path, sample: int = 0) -> None:
    """Write one sample of a trajectory in the CSV format of the module docstring, atomically."""
    path = Path(path)
    run = ds.isel(sample=sample)
    header = [CSV_TITLE]
    for key, value in ds.attrs.items():
        if key != "Conventions" and isinstance(value, (str, int, float)) and "\n" not in str(value):
            header.append(f"# {key} = {value}")
    columns = np.column_stack([
        run["time"].values,
        run["x"].values,
        run["y"].values,
        np.degrees(run["psi"].values),
        run["u"].values,
        run["v"].values,
        np.degrees(run["r"].values),
        np.degrees(run["delta"].values),
        run["n_P"].values,
    ])
    with atomic_write(path, "w") as fh:
        fh.write("\n".join(header) + "\n" + ",".join(CSV_COLUMNS) + "\n")
        np.savetxt(fh, columns, delimiter=",", fmt="%.15g")


def run_format(path) -> str:
    """The format of a measured-run file, told by its content: ``"marin"``, ``"hsva"`` or ``"csv"``."""
    path = Path(path)
    if path.is_dir():
        raise ValueError(f"{path} is a folder; expected a measured-run file (MARIN or HSVA .dat, or CSV)")
    if not path.is_file():
        raise FileNotFoundError(f"measured-run file not found: {path} (data directory: {data_dir()}; "
                                "set MMGUQ_DATA to change it)")
    with open(path, "rb") as fh:
        head = fh.read(4096)
    if b"\x00" in head:
        raise ValueError(f"{path}: not a text file (expected a MARIN or HSVA .dat file or a CSV run)")
    text = head.decode("cp1252", errors="replace").splitlines()
    if text and text[0].lstrip().startswith("#") or any(line.startswith("time_s") for line in text[:50]):
        return "csv"
    if len(text) > HSVA_HEADER_LINES and _HSVA_TITLE.search(" ".join(text[:HSVA_HEADER_LINES])) \
            and len(text[HSVA_HEADER_LINES].split()) == len(HSVA_COLUMNS):
        return "hsva"
    if len(text) > MARIN_HEADER_LINES and len(text[MARIN_HEADER_LINES].split("\t")) == len(MARIN_COLUMNS):
        return "marin"
    raise ValueError(f"{path}: unknown measured-run format (expected a MARIN .dat file: 2 text lines, a blank line, "
                     f"{len(MARIN_COLUMNS)} tab-separated columns; an HSVA .dat file: 4 text lines, "
                     f"{len(HSVA_COLUMNS)} columns; or a CSV run with the columns {','.join(CSV_COLUMNS)})")


def read_run(path, **options) -> xr.Dataset:
    """A measured run by name (``tc_35``, ``hsva_10_05``) or file, its format told by content (:func:`run_format`)."""
    if isinstance(path, str) and path in MARIN_RUNS:
        return read_marin(path, **options)
    if isinstance(path, str) and path in HSVA_RUNS:
        return read_hsva(path, **options)
    reader = {"csv": read_csv_run, "hsva": read_hsva, "marin": read_marin}[run_format(path)]
    return reader(path, **options)


def find_run(name: str, folders=None) -> Path:
    """A measured run's file: a path, a MARIN or HSVA run name (``tc_35``, ``hsva_10_05``), or a file
    name inside one of ``folders`` (default: the data directory's MARIN and HSVA folders)."""
    path = Path(name)
    if path.is_file():
        return path
    from mmg.data_paths import run_path

    folders = [Path(f) for f in folders] if folders else []
    for folder in folders:
        if not folder.is_dir():
            raise FileNotFoundError(f"free-running data folder {folder} does not exist")
    candidates = [folder / name for folder in folders]
    if name in MARIN_RUNS:
        candidates = [folder / f"MARIN_FREE_KVLCC2_{name}_m.dat" for folder in folders] + candidates
    if name in HSVA_RUNS:
        a, b = name.split("_")[1:]
        candidates = [folder / f"HSVA_CPMC_KVLCC2_Z_{a}_{b}.dat" for folder in folders] + candidates
    candidates += [folder / f"{name}.csv" for folder in folders]
    if not folders and (name in MARIN_RUNS or name in HSVA_RUNS):
        candidates.append(run_path(name))
    for c in candidates:
        if c.is_file():
            return c
    looked = ", ".join(str(f) for f in folders) or str(data_dir())
    present = sorted(p.name for f in folders for p in f.glob("*") if p.suffix.lower() in (".csv", ".dat"))
    raise FileNotFoundError(f"free-running run {name!r} not found (looked in {looked}"
                            + (f", which has: {', '.join(present)}" if folders else "")
                            + f"; names: {', '.join(MARIN_RUNS + HSVA_RUNS)}, or a file)")


def read_run_for(name: str, Lpp: float, folders=None) -> xr.Dataset:
    """A measured run (:func:`find_run`) at the scale of a ship of length ``Lpp`` [m]: MARIN files
    (full scale) are Froude-scaled to the model when ``Lpp`` is the model's; other runs must match."""
    path = find_run(name, folders)
    fmt = run_format(path)
    if fmt == "marin":
        model = abs(Lpp / (MARIN_LPP_FULL_SCALE / MARIN_SCALE) - 1) < 0.05
        run = read_marin(path, model_scale=model, scale=MARIN_SCALE)
    else:
        run = read_run(path)
    if abs(float(run.attrs["Lpp"]) / Lpp - 1) > 0.02:
        raise ValueError(f"{path}: the run is for Lpp {float(run.attrs['Lpp']):g} m but the ship has Lpp {Lpp:g} m "
                         "(predict it with a ship of its size, e.g. --ship kvlcc2-l7 for the 7 m models)")
    run.attrs.setdefault("run_name", name)
    return run
