"""The HMRI captive tests of KVLCC2 (SIMMAN 2014), read into the captive schema of :mod:`mmg.captive`.

Data (not shipped): ``data_dir()/kvlcc2/captive_hmri/``, one CSV per sheet of
``KVLCC2_HMRI_Model_Self_PP.xls`` (the CSVs hold the workbook's cells exactly), beside the test
specification ``HMRI_KVLCC2_PMM_test_spec_2012.docx`` ("the spec"). Model T530, scale 1/46.426,
propeller HP801, all tests at the model self-propulsion point, 9.9 rps at U0 = 1.1702 m/s.
Particulars: ship file ``kvlcc2-hmri-t530``.

``read_hmri()`` gives one frame with every sheet:

==============================  ==============================================  ============  ======
file                            rows                                            test          origin
==============================  ==============================================  ============  ======
Resistance_Test.csv             11 speeds 0.94-1.32 m/s                         resistance    static
Propeller_Open_Water_Test.csv   17 J, 0-0.777                                   open_water    static
Static_Rudder_Test.csv          29: delta -25..15 at U0, -20..10 at 5 lower U   rudder        static
Static_Drift_Test.csv           18: beta -30..30                                drift         static
Static_Drift_Rudder_Test.csv    17 with delta != 0 (its delta = 0 rows are the  drift_rudder  static
                                static drift runs)
Pure_Sway_Test.csv              4 runs x phases                                 drift         pmm
Pure_Yaw_Test.csv               6 runs x phases                                 yaw           pmm
Yaw_with_Drift_Test.csv         15 runs (beta 4-16) x phases                    yaw_drift     pmm
==============================  ==============================================  ============  ======

(rudder angles in MMG sign). Extra columns: ``run`` (HMRI run number), and for PMM rows
``pmm_amplitude`` (v'_a or r'_a), ``pmm_omega_prime`` (omega Lpp / U), ``pmm_phase_deg``.

**Normalisation.** The sheets leave "Nondimensionalization :" blank. The magnitudes fit
force / (1/2 rho U^2 Lpp^2) and moment / (1/2 rho U^2 Lpp^3): times Lpp/d (15.24) the static
drift slopes near zero are dY'/dv' = -0.310, dN'/dv' = -0.128, as Y&Y's -0.315, -0.137 for the
L7 model. So every force and moment (also rudder force and thrust) is multiplied by Lpp/d
(:func:`mmg.captive.from_lpp2`); U is the carriage speed. The resistance sheet is in newtons,
normalised here with the ship file's rho (998.5, fresh water at 18.6 deg C); it is taken as the
resistance test without propeller (``n_P_rps`` NaN).

**Signs.** The spec's axes (x forward, y to starboard, z down, right-hand rule) are MMG's for
X, Y, N, v and r. The rudder angle is the other way round, found from the physics:

- static drift, with the sheet's beta read as MMG's (v' = -sin beta): dY'/dv' and dN'/dv' are
  negative, the hull resisting sideways motion, so beta needs no change;
- static rudder: the sheet's delta = +25 deg gives Y' > 0 and N' < 0 (bow to port), while a rudder
  that turns the ship to starboard gives Y < 0, N > 0 (Y&Y eqs. 15-17). So
  ``delta_deg = -delta(sheet)`` (SIMMAN's rudder sign). With it the drift & rudder sheet's
  pairs (beta +30, delta(sheet) -25, ...) are the combinations of a starboard turn, as expected.

**Rudder, thrust.** RX', RY' (force on the rudder's movable part) -> ``X_R_prime``, ``Y_R_prime``;
TX' -> ``T_prime``. The sheets do not say whether RX/RY are in ship or rudder axes, so no rudder
normal force ``F_N_prime`` is given (the two readings differ by up to 8 % at 25 deg).

**Open water.** From Propeller_Open_Water_Test.csv, the workbook's own sheet, model columns.
Its "K_T" and "K_Q" columns hold 10 K_T and 100 K_Q (J = 0: 3.113 and 3.184): with K_Q = 1.686/100
at J = 0.5 the open-water efficiency J K_T / (2 pi K_Q) is 0.63, as it should be near the optimum
of a P/D 0.72 propeller; K_Q = 10 K_Q / 10 would give 0.063. open_water_HP801.csv holds the same
model curve (Kt = K_T, Kq = 100 K_Q, both unlabelled) and is not read; neither are the
full-scale ("Real") columns.

**PMM sheets.** Per run: the mean and three harmonics,
F(t) = F_mean + sum_k F_in_k sin(k w t) + F_out_k cos(k w t). The phase convention is not stated;
the physics fixes it: the motion is v' = v'_a cos(wt) (pure sway, v'_a = -vdot'/w',
w' = 2 pi Freq Lpp / U with Freq in Hz as printed, 3 decimals: up to 3 % in v'_a) or
r' = r'_a cos(wt) (yaw, r'_a = the sheet's r, w' = -rdot'/r'); "in" is the sin (acceleration)
part, "out" the cos (velocity) part. Then the velocity parts give Y'_v -0.29 to -0.33 (static
drift: -0.31) and N'_r - m' x'_G = -0.057, the acceleration parts -(m' + m'_y) = -0.48 to -0.53
and -(I'_z + J'_z) = -0.03 (negative, as masses must be; the other reading gives positive
masses), and the second sin harmonic of X in pure yaw is the surge inertia -(m'+m'_x) du'/dt of
the yaw path within 15 %. So, whatever the spec says, the model's inertia is in the data: forces
are dynamometer forces, as X_prime of a steady captive test (see :mod:`mmg.captive`).

*Quasi-steady points.* A quasi-steady force F(v', r') with v', r' proportional to cos(wt) is
even in time, so every sin part is inertia or memory and is dropped:
F(phi) = F_0 + sum_k F_out_k cos(k phi). The sheets' means cannot give F_0: they are 1/30 to
1/50 of what the static tests give, with no common factor (T_mean' 3.0e-5 against 1.22e-3
static; X_mean' -2e-6 against -8e-5; yaw & drift Y_mean' 1/32 of the static drift Y' at beta
4-12 deg). So F_0 = F_static(beta) + F_out_2, exact for a force of degree <= 3 in the oscillating
variable at fixed beta, which the MMG hull polynomial is in r' (X quadratic, Y and N cubic); in
pure sway X'_vvvv v'^4 adds an error X'_vvvv v'_a^4 / 8 < 1e-4. F_static(beta) is the static
drift sheet at the run's beta (same U0, 9.9 rps, delta 0; cubic spline at 8 deg, not tested).
The points are sampled at ``pmm_phases_deg`` (default 0 and 180: r' = +-r'_a or v' = +-v'_a, no
acceleration, heading along the carriage). At other phases the pure sway kinematics are exact
(u = U, v = v_a cos phi); yaw assumes the spec's heading psi = psi_a sin(phi),
psi_a = r'_a / w', on a path-tangent (zero-drift) PMM path at speed U / cos(psi). Each point's
U is its speed through the water (U, or U sqrt(1 + v_c'^2) in pure sway), and beta, r' and the
forces are renormalised to it. Quasi-steady means frequency-independent: w' is 0.6-2.1 here and
PMM derivatives do depend on frequency and amplitude (the paper's Sec. 2.1.2), so
``origin == "pmm"`` lets identification leave these rows out.

*Rows dropped* (listed in ``frame.attrs["notes"]``): the yaw & drift sheet's beta = 0 rows are
the pure yaw runs 380-385 (same numbers and values; read once, as ``yaw``); run 279 appears at
beta 12 and again, with identical values, at beta 16 (whose series is 283, 287, 291): the copy
at 16 deg is dropped. Run 314 (straight ahead at U0) is in both the static rudder and the static
drift sheets and is kept in both, as a ``rudder`` and a ``drift`` row.
"""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np
import pandas as pd

from mmg.captive import CaptiveDataError, from_lpp2, to_prime_ii, validate
from mmg.data_paths import data_dir
from mmg.datasets import load_ship
from mmg.ship import Particulars

SHIP = "kvlcc2-hmri-t530"
SHEETS = {
    "resistance": "Resistance_Test.csv",
    "open_water": "Propeller_Open_Water_Test.csv",
    "static_rudder": "Static_Rudder_Test.csv",
    "static_drift": "Static_Drift_Test.csv",
    "static_drift_rudder": "Static_Drift_Rudder_Test.csv",
    "pure_sway": "Pure_Sway_Test.csv",
    "pure_yaw": "Pure_Yaw_Test.csv",
    "yaw_drift": "Yaw_with_Drift_Test.csv",
}
CHANNELS = {"x": "X_prime", "y": "Y_prime", "n": "N_prime", "rx": "X_R_prime", "ry": "Y_R_prime", "t": "T_prime"}
"""Sheet channel (canonical, lower case) -> schema column."""
HARMONICS = ("mean", "in1", "out1", "in2", "out2", "in3", "out3")
PMM_TESTS = {"pure_sway": "drift", "pure_yaw": "yaw", "yaw_drift": "yaw_drift"}
SOURCE = "HMRI captive (PMM) tests of KVLCC2 model T530, scale 1/46.426, SIMMAN 2014"


def hmri_dir() -> Path:
    """Where the HMRI sheets are expected: ``data_dir()/kvlcc2/captive_hmri``."""
    return data_dir() / "kvlcc2" / "captive_hmri"


def read_hmri(path: str | Path | None = None, *, pmm_phases_deg=(0.0, 180.0)) -> pd.DataFrame:
    """Every HMRI sheet as one validated captive frame (Prime II, MMG signs); see the module docstring."""
    folder = _folder(path)
    p = load_ship(SHIP).particulars
    notes: list[str] = []
    parts = [
        _resistance(folder, p),
        _open_water(folder),
        _static(folder, "static_rudder", "rudder", p, notes, seen=set()),
    ]
    drift = _static(folder, "static_drift", "drift", p, notes, seen=set())
    parts += [drift, _static(folder, "static_drift_rudder", "drift_rudder", p, notes, seen=set(drift["run"]))]
    harmonics = _pmm_harmonics(folder, p, notes)
    parts.append(_quasi_steady(harmonics, _static_table(folder, "static_drift", p), p, pmm_phases_deg))
    frame = pd.concat(parts, ignore_index=True)
    frame.attrs = {
        "normalisation": "prime-II",
        "sign_convention": "MMG",
        "Lpp_m": p.Lpp,
        "d_m": p.d,
        "rho": p.rho,
        "source": f"{SOURCE}: {folder}",
        "ship": SHIP,
        "rudder_force": "rudder_axes",  # the sheets give the rudder's force in its own axes: F'_N = -Y'_R
        "self_propulsion": _self_propulsion(folder, p),
        "pmm_phases_deg": [float(p) for p in np.atleast_1d(pmm_phases_deg)],
        "units": {"pmm_amplitude": "1 (v'_a or r'_a)", "pmm_omega_prime": "1 (omega Lpp / U)", "pmm_phase_deg": "deg"},
        "notes": notes,
    }
    return validate(frame, source=str(folder))


def read_pmm_harmonics(path: str | Path | None = None) -> pd.DataFrame:
    """The PMM sheets as one row per run: motion and harmonics of each channel, in Prime II and MMG signs.

    Columns: ``sheet`` (pure_sway, pure_yaw, yaw_drift), ``test``, ``run``, ``beta_deg``, ``U_m_s``
    (carriage), ``n_P_rps``, ``freq_Hz``, ``omega_prime``, ``amplitude`` (v'_a or r'_a),
    ``accel_amplitude`` (the sheet's vdot' or rdot': the sin(wt) coefficient of the acceleration),
    and ``<column>_<h>`` for each of X_prime, Y_prime, N_prime, X_R_prime, Y_R_prime, T_prime and
    h in mean, in1, out1, in2, out2, in3, out3 (in: sin, out: cos; normalised on the carriage
    speed). The sheets' ``mean`` values are given as printed, times Lpp/d; they are not
    consistent with the static tests (module docstring).
    """
    folder = _folder(path)
    notes: list[str] = []
    table = _pmm_harmonics(folder, load_ship(SHIP).particulars, notes)
    table.attrs = {"source": f"{SOURCE}: {folder}", "normalisation": "prime-II (carriage speed)", "notes": notes}
    return table


# --------------------------------------------------------------------------- sheets


def _folder(path) -> Path:
    folder = Path(path) if path is not None else hmri_dir()
    if not folder.is_dir():
        raise FileNotFoundError(
            f"HMRI captive data not found: {folder} is not a folder (expected the sheets "
            f"{', '.join(SHEETS.values())} there; data_dir() is {data_dir()}, set MMGUQ_DATA to move it)"
        )
    return folder


def _lines(folder: Path, sheet: str) -> tuple[Path, list[list[str]]]:
    path = folder / SHEETS[sheet]
    if not path.is_file():
        raise FileNotFoundError(f"HMRI sheet {path} does not exist (expected in {folder})")
    with open(path, encoding="utf-8-sig", newline="") as fh:
        return path, list(csv.reader(fh))


def _canonical(name: str) -> str:
    return name.strip().lower().replace("'", "").replace(" ", "").rstrip(".")


def _table(folder: Path, sheet: str, first_header: str) -> pd.DataFrame:
    """The data block whose header row's second cell is ``first_header``, columns canonicalised."""
    path, lines = _lines(folder, sheet)
    for start, row in enumerate(lines):
        if len(row) > 1 and _canonical(row[1]) == _canonical(first_header):
            break
    else:
        raise CaptiveDataError(f"{path}: no table with a header starting {first_header!r}")
    header = [_canonical(c) for c in lines[start][1:]]
    width = max(i for i, c in enumerate(header) if c) + 1
    header = header[:width]
    records = []
    for lineno, row in enumerate(lines[start + 1:], start=start + 2):
        cells = [c.strip() for c in row[1:width + 1]]
        if not any(cells):
            break
        record = []
        for column, cell in zip(header, cells + [""] * (width - len(cells))):
            try:
                record.append(float(cell))
            except ValueError:
                raise CaptiveDataError(f"{path} line {lineno}: column {column!r} is not a number ({cell!r})") from None
        records.append(record)
    if not records:
        raise CaptiveDataError(f"{path}: the table under {first_header!r} has no rows")
    table = pd.DataFrame(records, columns=header)
    table.attrs["path"] = str(path)
    return table


def _pick(table: pd.DataFrame, *names: str) -> np.ndarray:
    for name in names:
        if name in table.columns:
            return table[name].to_numpy(dtype=float)
    raise CaptiveDataError(
        f"{table.attrs.get('path', '<sheet>')}: no column {' or '.join(repr(n) for n in names)} "
        f"(found: {', '.join(table.columns)})"
    )


def _scalar(folder: Path, sheet: str, label: str) -> float | None:
    """A ``label : value`` entry of a sheet's header, as ``Scale Ratio : 46.426`` or ``label :,0.428``."""
    _, lines = _lines(folder, sheet)
    for row in lines:
        for i, cell in enumerate(row):
            if _canonical(cell).startswith(_canonical(label)):
                text = cell.split(":", 1)[1].strip() if ":" in cell else ""
                if not text and i + 1 < len(row):
                    text = row[i + 1].strip()
                try:
                    return float(text.split()[0])
                except (ValueError, IndexError):
                    return None
    return None


def _check_header(folder: Path, sheet: str, particulars: Particulars) -> None:
    scale = _scalar(folder, sheet, "Scale Ratio")
    if scale is not None and abs(scale * particulars.scale - 1) > 1e-3:
        raise CaptiveDataError(
            f"{folder / SHEETS[sheet]}: scale ratio 1/{scale:g} is not the ship file's "
            f"1/{1 / particulars.scale:.3f} ({SHIP}); is this the HMRI T530 data?"
        )


def _self_propulsion(folder: Path, p: Particulars) -> dict:
    values = {
        "n_P_rps": _scalar(folder, "resistance", "rps (Model Self Propulsion Point)"),
        "U_m_s": p.U0,
        "w_P_model": _scalar(folder, "resistance", "Wake at Design Speed (Model)"),
        "w_P_ship": _scalar(folder, "resistance", "Wake at Design Speed (Real)"),
        "t_P": _scalar(folder, "resistance", "Thrust Deduction Factor"),
    }
    return {k: v for k, v in values.items() if v is not None}


def _rows(test: str, n: int, **columns) -> pd.DataFrame:
    base = {"test": [test] * n, "beta_deg": 0.0, "r_prime": 0.0, "delta_deg": 0.0, "U_m_s": np.nan,
            "n_P_rps": np.nan, "J_P": np.nan, "X_prime": np.nan, "Y_prime": np.nan, "N_prime": np.nan,
            "origin": "static"}
    base.update(columns)
    return pd.DataFrame(base, index=range(n))


def _resistance(folder: Path, p: Particulars) -> pd.DataFrame:
    _check_header(folder, "resistance", p)
    table = _table(folder, "resistance", "Model Speed (m/s)")
    U = _pick(table, "modelspeed(m/s)")
    R = _pick(table, "resistance(n)")
    return _rows("resistance", len(U), U_m_s=U, X_prime=-to_prime_ii(R, "force", U, p.Lpp, p.d, p.rho))


def _open_water(folder: Path) -> pd.DataFrame:
    table = _table(folder, "open_water", "J")
    J = _pick(table, "j")
    # the sheet's "K_T (Model)" / "K_Q (Model)" hold 10 K_T and 100 K_Q (module docstring)
    K_T, K_Q = _pick(table, "k_t(model)") / 10, _pick(table, "k_q(model)") / 100
    return _rows("open_water", len(J), beta_deg=np.nan, r_prime=np.nan, delta_deg=np.nan, J_P=J, K_T=K_T, K_Q=K_Q)


def _static_table(folder: Path, sheet: str, p: Particulars) -> pd.DataFrame:
    _check_header(folder, sheet, p)
    table = _table(folder, sheet, "Run No.")
    out = pd.DataFrame({
        "run": _pick(table, "runno"),
        "beta": _pick(table, "beta") if sheet != "static_rudder" else 0.0,
        "delta": _pick(table, "delta(deg)", "delta") if sheet != "static_drift" else 0.0,
        "U": _pick(table, "speed(m/s)", "speed"),
        "rps": _pick(table, "rps"),
    })
    for channel in CHANNELS:
        out[channel] = _pick(table, "tx" if channel == "t" else channel)
    out.attrs["path"] = table.attrs["path"]
    return out


def _static(folder: Path, sheet: str, test: str, p: Particulars, notes: list, seen: set) -> pd.DataFrame:
    table = _static_table(folder, sheet, p)
    repeated = table["run"].isin(seen) & (table["delta"] == 0)
    if repeated.any():
        runs = ", ".join(str(int(r)) for r in table.loc[repeated, "run"])
        notes.append(f"{SHEETS[sheet]}: the delta = 0 rows (runs {runs}) are the static drift runs; read once, as 'drift'")
        table = table[~repeated]
    n = len(table)
    columns = {CHANNELS[c]: from_lpp2(table[c].to_numpy(), p.Lpp, p.d) for c in CHANNELS}
    return _rows(test, n, beta_deg=table["beta"].to_numpy(), delta_deg=-table["delta"].to_numpy(),
                 U_m_s=table["U"].to_numpy(), n_P_rps=table["rps"].to_numpy(), run=table["run"].to_numpy(), **columns)


def _pmm_harmonics(folder: Path, p: Particulars, notes: list) -> pd.DataFrame:
    frames = []
    yaw_runs: set = set()
    for sheet, test in PMM_TESTS.items():
        _check_header(folder, sheet, p)
        table = _table(folder, sheet, "Run No.")
        path = table.attrs["path"]
        U = _pick(table, "speed")
        freq = _pick(table, "freq")
        omega_from_freq = 2 * np.pi * freq * p.Lpp / U
        if sheet == "pure_sway":
            accel = _pick(table, "vdot")
            omega = omega_from_freq
            amplitude = -accel / omega
        else:
            amplitude, accel = _pick(table, "r"), _pick(table, "rdot")
            omega = -accel / amplitude
            off = np.abs(omega / omega_from_freq - 1) > 0.06
            if off.any():
                raise CaptiveDataError(
                    f"{path}: rdot'/r' gives omega' {omega[off][0]:.4g}, 2 pi Freq Lpp/U {omega_from_freq[off][0]:.4g}: "
                    "expected r' = r'_a cos(wt), rdot' = -r'_a w' sin(wt)"
                )
        out = pd.DataFrame({
            "sheet": sheet, "test": test, "run": _pick(table, "runno"),
            "beta_deg": _pick(table, "beta") if sheet == "yaw_drift" else 0.0,
            "U_m_s": U, "n_P_rps": _pick(table, "rps"), "freq_Hz": freq, "omega_prime": omega,
            "amplitude": amplitude, "accel_amplitude": accel,
        })
        if (out["amplitude"] <= 0).any():
            raise CaptiveDataError(f"{path}: a PMM run with a non-positive motion amplitude (expected v'_a, r'_a > 0)")
        for channel, column in CHANNELS.items():
            for h in HARMONICS:
                name = f"{channel}_{h}" if h == "mean" or h.endswith(("2", "3")) else f"{channel}_{h[:-1]}"
                out[f"{column}_{h}"] = from_lpp2(_pick(table, name), p.Lpp, p.d)
        keep = np.ones(len(out), dtype=bool)
        first_beta: dict = {}
        for i, (run, beta) in enumerate(zip(out["run"], out["beta_deg"])):
            if sheet == "yaw_drift" and beta == 0 and run in yaw_runs:
                keep[i] = False
            elif run in first_beta:
                keep[i] = False
                notes.append(f"{SHEETS[sheet]}: run {int(run)} at beta {beta:g} repeats run {int(run)} at beta "
                             f"{first_beta[run]:g} (copied row); dropped")
            else:
                first_beta[run] = beta
        dropped_yaw = [int(r) for r, k, b in zip(out["run"], keep, out["beta_deg"]) if not k and b == 0]
        if dropped_yaw:
            notes.append(f"{SHEETS[sheet]}: the beta = 0 rows (runs {', '.join(map(str, dropped_yaw))}) are the pure "
                         "yaw runs; read once, as 'yaw'")
        if sheet == "pure_yaw":
            yaw_runs = set(out["run"])
        frames.append(out[keep])
    return pd.concat(frames, ignore_index=True)


def _quasi_steady(harmonics: pd.DataFrame, static: pd.DataFrame, p: Particulars, phases_deg) -> pd.DataFrame:
    """Quasi-steady captive rows from PMM harmonics (module docstring, "Quasi-steady points")."""
    from scipy.interpolate import CubicSpline

    phases = np.atleast_1d(np.asarray(phases_deg, dtype=float))
    if phases.size == 0 or not np.all(np.isfinite(phases)):
        raise ValueError(f"pmm_phases_deg must be finite angles in degrees, got {phases_deg!r}")
    base = static.sort_values("beta")
    for column, value in (("U", harmonics["U_m_s"]), ("rps", harmonics["n_P_rps"])):
        if not np.allclose(value, base[column].iloc[0]) or not np.allclose(base[column], base[column].iloc[0]):
            raise CaptiveDataError(
                f"{static.attrs['path']}: the static drift runs and the PMM runs differ in {column}; "
                "their mean forces cannot be taken from the static drift test"
            )
    spline = {c: CubicSpline(base["beta"], from_lpp2(base[c].to_numpy(), p.Lpp, p.d)) for c in CHANNELS}
    beta_sheet = harmonics["beta_deg"].to_numpy()
    amplitude, omega = harmonics["amplitude"].to_numpy(), harmonics["omega_prime"].to_numpy()
    sway = (harmonics["sheet"] == "pure_sway").to_numpy()
    rows = []
    for phase in phases:
        phi = np.radians(phase)
        cos = [_cos(k * phi) for k in range(4)]
        oscillating = amplitude * cos[1]
        # pure sway: v'_c = v'_a cos(phi) at u = U; yaw: r'_c = r'_a cos(phi) on a path at psi_a sin(phi)
        psi = np.where(sway, 0.0, amplitude / omega * _cos(phi - np.pi / 2))  # psi_a sin(phi)
        speed_ratio = np.where(sway, np.sqrt(1 + oscillating**2), 1 / np.cos(psi))  # U_water / U_carriage
        beta = np.where(sway, np.degrees(np.arctan(-oscillating)), beta_sheet) + 0.0  # no -0.0
        r = np.where(sway, 0.0, oscillating * np.cos(psi))
        columns = {}
        for channel, column in CHANNELS.items():
            h = {k: harmonics[f"{column}_{k}"].to_numpy() for k in HARMONICS}
            force = spline[channel](beta_sheet) + h["out2"] + h["out1"] * cos[1] + h["out2"] * cos[2] + h["out3"] * cos[3]
            columns[column] = force / speed_ratio**2
        rows.append(pd.DataFrame({
            "test": harmonics["test"].to_numpy(), "beta_deg": beta, "r_prime": r, "delta_deg": 0.0,
            "U_m_s": harmonics["U_m_s"].to_numpy() * speed_ratio, "n_P_rps": harmonics["n_P_rps"].to_numpy(),
            "J_P": np.nan, **columns, "origin": "pmm", "run": harmonics["run"].to_numpy(),
            "pmm_amplitude": amplitude, "pmm_omega_prime": omega, "pmm_phase_deg": float(phase),
        }))
    return pd.concat(rows, ignore_index=True).sort_values(["test", "run", "pmm_phase_deg"], kind="stable",
                                                           ignore_index=True)


def _cos(angle: float) -> float:
    """cos(angle), exactly 0 or +-1 at multiples of 90 deg (so a quarter-period point has v' = 0, not 6e-17)."""
    value = math.cos(angle)
    return 0.0 if abs(value) < 1e-12 else value
