"""What every measured-run reader shares: a text file's lines, its rows of numbers checked column by column,
strictly increasing times, and the attributes a run is completed with (execute time, approach speed)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import xarray as xr

from mmg.indices.run import approach_speed, execute_time
from mmg.io.data_paths import data_dir


BOMS = ((b"\xef\xbb\xbf", "utf-8-sig", "UTF-8"), (b"\xff\xfe", "utf-16", "UTF-16"), (b"\xfe\xff", "utf-16", "UTF-16"))


def decode_text(raw: bytes, path: Path, what: str, fallback: str = "cp1252") -> tuple[str, str]:
    """A run file's text and the encoding it was in: a byte-order mark's (UTF-8, UTF-16), else UTF-16 without one
    (every other byte NUL), else UTF-8, else ``fallback`` (the HSVA files' cp1252). Bytes none of these reads, or
    NUL bytes in 8-bit text, are refused naming the file and the byte."""
    for mark, codec, name in BOMS:
        if raw.startswith(mark):
            try:
                return raw.decode(codec), name
            except UnicodeDecodeError as exc:
                raise ValueError(f"{path}: starts with a {name} byte-order mark but byte {exc.start} is not {name}; "
                                 f"expected a {what}") from None
    even, odd = raw[0::2], raw[1::2]
    for half, high, low in (("le", odd, even), ("be", even, odd)):  # Latin text in UTF-16: each high byte NUL
        if len(raw) >= 4 and len(raw) % 2 == 0 and high.count(0) >= 0.9 * len(high) and low.count(0) < 0.1 * len(low):
            try:
                return raw.decode(f"utf-16-{half}"), f"UTF-16-{half.upper()}"
            except UnicodeDecodeError:
                break
    if 0 in raw:
        raise ValueError(f"{path}: not a text file (NUL byte at position {raw.index(0)}; not UTF-8, UTF-16 or "
                         f"{fallback}); expected a {what}")
    try:
        return raw.decode("utf-8"), "UTF-8"
    except UnicodeDecodeError:
        pass
    try:
        return raw.decode(fallback), fallback
    except UnicodeDecodeError as exc:
        raise ValueError(f"{path}: not a text file (byte 0x{raw[exc.start]:02x} at position {exc.start} is neither "
                         f"UTF-8 nor {fallback}); expected a {what}") from None


def read_text_lines(path: Path, what: str, fallback: str = "cp1252") -> tuple[list[str], str]:
    """The lines of a run file and its encoding (:func:`decode_text`); the errors name the file and what was
    expected of it."""
    path = Path(path)
    if path.is_dir():
        raise ValueError(f"{path} is a folder; expected a {what}")
    try:
        raw = path.read_bytes()
    except FileNotFoundError:
        raise FileNotFoundError(
            f"{what} not found: {path} (data directory: {data_dir()}; set MMGUQ_DATA to change it)"
        ) from None
    except PermissionError:
        raise ValueError(f"{path}: cannot be read (permission denied); expected a readable {what}") from None
    text, encoding = decode_text(raw, path, what, fallback)
    return text.splitlines(), encoding


def parse_rows(path: Path, lines: list[str], first_line: int, delimiter: str, columns: tuple[str, ...]) -> np.ndarray:
    """Numbers from ``lines`` (line numbers count from ``first_line``), one row per line, checked against ``columns``.

    A well-formed table is read by numpy's compiled reader; anything else (or a table it reads otherwise) goes line
    by line, and the error names the line and the column."""
    end = len(lines)
    while end and not lines[end - 1].strip():  # trailing blank lines: one slice, not one copy per line
        end -= 1
    lines = lines[:end]
    table = _fast_rows(lines, delimiter, len(columns))
    if table is not None:
        return table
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
            bad = next(i for i, field in enumerate(fields) if not is_number(field))
            raise ValueError(
                f"{path}, line {number}, column {bad + 1} ({columns[bad]}): not a number: {fields[bad].strip()!r}"
            ) from None
        if not all(math.isfinite(x) for x in rows[-1]):
            bad = next(i for i, x in enumerate(rows[-1]) if not math.isfinite(x))
            raise ValueError(f"{path}, line {number}, column {bad + 1} ({columns[bad]}): {fields[bad].strip()!r} "
                             "is not a finite number")
    if len(rows) < 2:
        raise ValueError(f"{path}: {len(rows) or 'no'} data row{'' if len(rows) == 1 else 's'}"
                         + (f" (line {first_line})" if rows else "")
                         + f": a run needs at least 2 (expected {len(columns)} {separator}-separated columns: "
                           f"{', '.join(columns)})")
    return np.array(rows)


def _fast_rows(lines: list[str], delimiter: str, n_columns: int) -> np.ndarray | None:
    """The table of :func:`parse_rows` where it is well formed (at least 2 rows, ``n_columns`` finite numbers in
    each, no blank line), read at once; None where it is not, for the line-by-line reader to say why."""
    if len(lines) < 2 or any(line.count(delimiter) != n_columns - 1 or not line.strip() for line in lines):
        return None
    try:
        # the fields as float() reads them (correctly rounded, surrounding whitespace allowed); no comments
        table = np.loadtxt(lines, delimiter=delimiter, comments=None, ndmin=2, dtype=float)
    except ValueError:
        return None
    return table if table.shape == (len(lines), n_columns) and np.isfinite(table).all() else None


def check_time(path: Path, time: np.ndarray, first_line: int, column: str) -> None:
    """Time must increase strictly, row by row (the error names the first line where it does not)."""
    steps = np.diff(time)
    if (steps <= 0).any():
        i = int(np.argmax(steps <= 0))
        raise ValueError(f"{path}, line {first_line + i + 1}, column {column}: time {time[i + 1]:g} s does not "
                         f"increase from the previous line's {time[i]:g} s (expected strictly increasing times)")


def is_number(text: str) -> bool:
    """Whether ``text`` reads as a float."""
    try:
        float(text)
    except ValueError:
        return False
    return True


def finish_run(ds: xr.Dataset, attrs: dict, stated: str, columns: dict) -> xr.Dataset:
    """Execute time and approach speed from the data unless given in ``attrs``, then the run's sanity checked
    (:func:`mmg.io.run_checks.check_run`: ``stated`` is what its attributes come from, ``columns`` the file's
    column names of time, psi, r, x, y, u, v and delta)."""
    from mmg.io.run_checks import check_run, first_rudder_side

    ds.attrs.update(attrs)
    where = str(ds.attrs.get("source", "run"))
    first_rudder_side(ds, where)  # a run whose rudder never moves has no execute
    if "execute_time" not in ds.attrs:
        ds.attrs["execute_time"] = float(execute_time(ds)[0])
    if "U0" not in ds.attrs:
        ds.attrs["U0"] = float(approach_speed(ds)[0])
    before = ds["time"] <= ds.attrs["execute_time"]
    ds.attrs.setdefault("n_P_approach", float(ds["n_P"].isel(sample=0).where(before).mean()))
    check_run(ds, where, stated, columns)
    return ds


