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

CSV runs, :func:`read_csv_run` and :func:`write_csv_run`; :func:`read_run` picks the reader by suffix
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
from pathlib import Path

import numpy as np
import xarray as xr

from mmg.fileio import atomic_write
from mmg.data_paths import MARIN_RUNS, data_dir, marin_run_path
from mmg.indices import approach_speed, execute_time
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
    try:
        return path.read_text().splitlines()
    except FileNotFoundError:
        raise FileNotFoundError(
            f"{what} not found: {path} (data directory: {data_dir()}; set MMGUQ_DATA to change it)"
        ) from None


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
    if not rows:
        raise ValueError(f"{path}: no data rows (expected {len(columns)} {separator}-separated columns: {', '.join(columns)})")
    return np.array(rows)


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
    if isinstance(path_or_run, str) and path_or_run in MARIN_RUNS:
        return marin_run_path(path_or_run)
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
        "scale": float(scale) if model_scale else 1.0,
        "model_scale_ratio": float(scale),
        "model_Lpp": lpp / scale,
        "time_step": time_step / rate,
        "reference_point": "midship" if reference_x == 0 else f"midship (moved from {reference_x:g} m ahead of it)",
        "sign_convention": "MMG (rudder negated from SIMMAN's)",
    })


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


def read_run(path, **options) -> xr.Dataset:
    """A measured run: ``.csv`` files by :func:`read_csv_run`, others (MARIN ``.dat``, run names) by :func:`read_marin`."""
    if Path(path).suffix.lower() == ".csv":
        return read_csv_run(path, **options)
    return read_marin(path, **options)
