"""Free-running readers: MARIN SIMMAN files (synthetic and the real ones), the CSV format, data paths."""

import math
import re
from pathlib import Path

import numpy as np
import pytest

from mmg.io import data_paths
from mmg.io.data_paths import data_dir, marin_run_path
from mmg.io.csv_run import read_csv_run, write_csv_run
from mmg.io.marin import read_marin
from mmg.io.runs import read_run
from mmg.indices.turning import turning_indices
from mmg.manoeuvres.dispatch import indices

KNOT = 1852.0 / 3600.0


def marin_text(rows, title="Turning / Pull-out manoeuvring for KVLCC2 : 35 (deg)", trailing="\t\t\n\t\t\n"):
    lines = ["MARIN(Maritime Research Institute Netherlands)", title, ""]
    lines += ["\t".join(f"{value:.10E}" for value in row) for row in rows]
    return "\n".join(lines) + "\n" + trailing


def synthetic_port_circle(dt=0.5, R=400.0, U=8.0, t_exec=5.0, revolutions=1.2, drift_deg=0.0):
    """MARIN-format rows of a 35 deg turn to port (SIMMAN rudder +35) on an exact circle from t_exec.

    The rudder ramps at 0.8 deg/s so that, between samples, it passes 0.5 deg exactly at t_exec.
    """
    t = np.arange(0.0, t_exec + revolutions * 2 * math.pi * R / U, dt)
    tau = np.maximum(t - t_exec, 0.0)
    turned = U / R * tau
    psi = -turned  # port: heading decreases
    along = np.where(t < t_exec, U * (t - t_exec), R * np.sin(turned))
    across = -R * (1 - np.cos(turned))
    r = np.where(t < t_exec, 0.0, -U / R)
    # body velocities with a drift angle, rotated to earth axes as MARIN gives them
    u, v = U * math.cos(math.radians(drift_deg)), -U * math.sin(math.radians(drift_deg))
    dxdt = u * np.cos(psi) - v * np.sin(psi)
    dydt = u * np.sin(psi) + v * np.cos(psi)
    rate = 0.8
    delta_simman = np.clip(rate * (t - (t_exec - 0.5 / rate)), 0.0, 35.0)
    rows = np.column_stack([t, along, across, 0 * t, np.degrees(psi), dxdt, dydt, 0 * t, np.degrees(r), delta_simman, np.full_like(t, 91.7)])
    return rows, (u, v)


@pytest.fixture
def port_circle_file(tmp_path):
    rows, body = synthetic_port_circle()
    path = tmp_path / "MARIN_FREE_KVLCC2_tc_35_m.dat"
    path.write_text(marin_text(rows))
    return path, rows, body


def test_synthetic_marin_file_gives_mmg_signs_and_known_indices(port_circle_file):
    """A port circle of R = 400 m = 1.25 Lpp from execute: advance = transfer = 1.25, tactical and steady diameters 2.5."""
    path, rows, _ = port_circle_file
    ds = read_marin(path)
    assert ds.sizes["time"] == len(rows)  # trailing tab-only lines are ignored
    assert ds.attrs["manoeuvre"] == "turning" and ds.attrs["rudder_angle_deg"] == 35.0
    assert ds.attrs["first_rudder"] == "port"
    assert float(ds["delta"].sel(time=slice(60.0, None)).max()) == pytest.approx(-math.radians(35.0))  # SIMMAN +35 is MMG -35
    assert ds.attrs["execute_time"] == pytest.approx(5.0, abs=1e-9)
    assert ds.attrs["U0"] == pytest.approx(8.0)
    ix = turning_indices(ds)
    got = [float(ix[name][0]) for name in ("advance_lpp", "transfer_lpp", "tactical_diameter_lpp", "steady_turning_diameter_lpp")]
    np.testing.assert_allclose(got, [1.25, 1.25, 2.5, 2.5], atol=1e-4)
    assert ix["turn_direction"][0] == -1.0


def test_marin_velocities_rotate_into_body_axes(tmp_path):
    rows, (u, v) = synthetic_port_circle(revolutions=0.3, drift_deg=4.0)
    path = tmp_path / "MARIN_FREE_KVLCC2_tc_35_m.dat"
    path.write_text(marin_text(rows))
    ds = read_marin(path)
    np.testing.assert_allclose(ds["u"], u, atol=1e-9)
    np.testing.assert_allclose(ds["v"], v, atol=1e-9)


def test_model_scale_keeps_indices_in_ship_lengths(port_circle_file):
    path, _, _ = port_circle_file
    full, model = read_marin(path), read_marin(path, model_scale=True)
    assert model.attrs["Lpp"] == pytest.approx(320.0 / 45.714)
    assert (full.attrs["scale"], model.attrs["scale"]) == (1.0, 45.714)
    assert float(model["u"][0, 0]) == pytest.approx(float(full["u"][0, 0]) / math.sqrt(45.714))
    assert model.attrs["n_P_approach"] == pytest.approx(91.7 / 60 * math.sqrt(45.714))
    a, b = turning_indices(full), turning_indices(model)
    for name in ("advance_lpp", "transfer_lpp", "tactical_diameter_lpp", "steady_turning_diameter_lpp", "speed_ratio"):
        assert float(b[name][0]) == pytest.approx(float(a[name][0]), rel=1e-9)
    assert float(b["time_to_90_s"][0]) == pytest.approx(float(a["time_to_90_s"][0]) / math.sqrt(45.714))


def test_marin_wrong_column_count_names_line_and_expected(tmp_path):
    rows, _ = synthetic_port_circle(revolutions=0.1)
    text = marin_text(rows).splitlines()
    text[6] = "\t".join(text[6].split("\t")[:7])
    path = tmp_path / "MARIN_FREE_KVLCC2_tc_35_m.dat"
    path.write_text("\n".join(text))
    with pytest.raises(ValueError, match=r"MARIN_FREE_KVLCC2_tc_35_m.dat, line 7: expected 11 tab-separated columns \(t, x0.*\), found 7"):
        read_marin(path)


def test_marin_non_numeric_value_names_line_and_column(tmp_path):
    rows, _ = synthetic_port_circle(revolutions=0.1)
    text = marin_text(rows).splitlines()
    fields = text[9].split("\t")
    fields[4] = "n/a"
    text[9] = "\t".join(fields)
    path = tmp_path / "MARIN_FREE_KVLCC2_tc_35_m.dat"
    path.write_text("\n".join(text))
    with pytest.raises(ValueError, match=r"line 10, column 5 \(psi\): not a number: 'n/a'"):
        read_marin(path)


def test_marin_blank_line_inside_data_is_an_error(tmp_path):
    rows, _ = synthetic_port_circle(revolutions=0.1)
    text = marin_text(rows).splitlines()
    text[8] = "\t\t"
    path = tmp_path / "MARIN_FREE_KVLCC2_tc_35_m.dat"
    path.write_text("\n".join(text))
    with pytest.raises(ValueError, match=r"line 9: blank line inside the data"):
        read_marin(path)


def test_marin_missing_file_names_path_and_data_dir(tmp_path):
    path = tmp_path / "MARIN_FREE_KVLCC2_zz_20_m.dat"
    with pytest.raises(FileNotFoundError, match=r"MARIN free-running file not found: .*zz_20_m.dat \(data directory: .*MMGUQ_DATA"):
        read_marin(path)


def test_marin_file_name_must_tell_the_manoeuvre(tmp_path):
    rows, _ = synthetic_port_circle(revolutions=0.1)
    path = tmp_path / "turn.dat"
    path.write_text(marin_text(rows))
    with pytest.raises(ValueError, match=r"turn.dat: cannot tell the manoeuvre from the file name \(expected a name ending in _tc_"):
        read_marin(path)


# --- CSV ------------------------------------------------------------------------------------------


def test_csv_round_trip(port_circle_file, tmp_path):
    original = read_marin(port_circle_file[0])
    path = tmp_path / "run.csv"
    write_csv_run(original, path)
    assert [p.name for p in tmp_path.iterdir() if p.name.startswith(".")] == []  # no temporary file left
    text = path.read_text()
    assert "# Lpp = 320.0" in text and "time_s,x_m,y_m,psi_deg,u_m_s,v_m_s,r_deg_s,delta_deg,n_rps" in text
    back = read_csv_run(path)
    for name in ("u", "v", "r", "x", "y", "psi", "delta", "n_P"):
        np.testing.assert_allclose(back[name], original[name], rtol=1e-12, atol=1e-12)
    for key in ("Lpp", "U0", "manoeuvre", "rudder_angle_deg", "first_rudder", "execute_time"):
        assert back.attrs[key] == original.attrs[key]
    assert back.attrs["source"] == str(path) and back.attrs["original_source"] == original.attrs["source"]
    assert float(turning_indices(back)["advance_lpp"][0]) == pytest.approx(float(turning_indices(original)["advance_lpp"][0]), rel=1e-10)


CSV_HEAD = "time_s,x_m,y_m,psi_deg,u_m_s,v_m_s,r_deg_s,delta_deg,n_rps\n"


def csv_rows(n=40, dt=0.5):
    t = np.arange(n) * dt
    delta = np.where(t > 5.0, 10.0, 0.0)
    return "".join(f"{ti},{1.2 * ti},0,0,1.2,0,0,{di},10\n" for ti, di in zip(t, delta))


def test_read_run_picks_the_reader_by_suffix(port_circle_file, tmp_path):
    marin_path = port_circle_file[0]
    assert read_run(marin_path).attrs["source"] == str(marin_path)
    csv_path = tmp_path / "copy.CSV"
    write_csv_run(read_marin(marin_path), csv_path)
    assert read_run(csv_path).attrs["original_source"] == str(marin_path)


def test_csv_header_gives_attributes_and_missing_ones_are_found(tmp_path):
    path = tmp_path / "run.csv"
    path.write_text("# a measured run\n# Lpp = 7.0\n# manoeuvre = zigzag\n# heading_angle_deg = 10\n" + CSV_HEAD + csv_rows())
    ds = read_csv_run(path)
    assert ds.attrs["Lpp"] == 7.0 and ds.attrs["manoeuvre"] == "zigzag" and ds.attrs["heading_angle_deg"] == 10.0
    assert ds.attrs["U0"] == pytest.approx(1.2)
    assert ds.attrs["execute_time"] == pytest.approx(5.0 + 0.5 * 0.5 / 10.0)
    assert read_csv_run(path, Lpp=8.0).attrs["Lpp"] == 8.0


def test_csv_without_lpp_says_how_to_give_it(tmp_path):
    path = tmp_path / "run.csv"
    path.write_text(CSV_HEAD + csv_rows())
    with pytest.raises(ValueError, match=r"run.csv: needs the ship length: add a header line '# Lpp = <m>' or pass Lpp="):
        read_csv_run(path)
    assert read_csv_run(path, Lpp=7.0).attrs["Lpp"] == 7.0


def test_csv_missing_column_lists_expected(tmp_path):
    path = tmp_path / "run.csv"
    path.write_text("# Lpp = 7\n" + CSV_HEAD.replace(",r_deg_s", ",yaw") + csv_rows())
    with pytest.raises(ValueError, match=r"line 2: missing column\(s\) r_deg_s \(expected: time_s, x_m, .*n_rps\)"):
        read_csv_run(path)


def test_csv_wrong_column_count_and_non_numeric(tmp_path):
    path = tmp_path / "run.csv"
    rows = csv_rows().splitlines()
    rows[3] = rows[3] + ",5"
    path.write_text("# Lpp = 7\n" + CSV_HEAD + "\n".join(rows) + "\n")
    with pytest.raises(ValueError, match=r"run.csv, line 6: expected 9 ','-separated columns \(time_s, .*\), found 10"):
        read_csv_run(path)
    rows = csv_rows().splitlines()
    rows[0] = rows[0].replace(",1.2,0,0,", ",fast,0,0,")
    path.write_text("# Lpp = 7\n" + CSV_HEAD + "\n".join(rows) + "\n")
    with pytest.raises(ValueError, match=r"line 3, column 5 \(u_m_s\): not a number: 'fast'"):
        read_csv_run(path)


def test_csv_missing_file(tmp_path):
    with pytest.raises(FileNotFoundError, match=r"measured-run CSV file not found: .*nothing.csv"):
        read_csv_run(tmp_path / "nothing.csv")


# --- data paths -----------------------------------------------------------------------------------


def test_data_dir_follows_the_environment(monkeypatch, tmp_path):
    monkeypatch.setenv("MMGUQ_DATA", str(tmp_path))
    assert data_dir() == tmp_path
    assert marin_run_path("zz_-20") == tmp_path / "kvlcc2" / "free_running" / "MARIN_FREE_KVLCC2_zz_-20_m.dat"
    monkeypatch.delenv("MMGUQ_DATA")
    monkeypatch.chdir(tmp_path)  # no ../shared/data beside it: the checkout's layout
    assert data_dir() == Path(data_paths.__file__).resolve().parents[3] / "shared" / "data"


def test_unknown_marin_run_lists_the_runs():
    with pytest.raises(ValueError, match=r"unknown MARIN free-running run 'tc_20' \(expected one of: tc_35, tc_-35, zz_20, zz_-20\)"):
        marin_run_path("tc_20")


# --- the measured MARIN runs (REFERENCE §3) ---------------------------------------------------------


def marin(name):
    path = marin_run_path(name)
    if not path.exists():
        pytest.skip(f"MARIN free-running data not found: expected {path} (data_dir() = {data_dir()}; set MMGUQ_DATA)")
    return read_marin(path)


@pytest.mark.parametrize("name, expected", [("tc_-35", (3.10, 1.35, 3.33)), ("tc_35", (3.02, 1.20, 3.07))])
def test_marin_turning_reproduces_reference_indices(name, expected):
    ix = indices(marin(name))
    got = [float(ix[v][0]) for v in ("advance_lpp", "transfer_lpp", "tactical_diameter_lpp")]
    np.testing.assert_allclose(got, expected, atol=0.05)
    assert ix["turn_direction"][0] == (1.0 if name == "tc_-35" else -1.0)


def test_marin_signs_follow_mmg():
    """In tc_-35 (SIMMAN rudder -35: to starboard) MMG rudder, heading, yaw rate and y all grow positive."""
    ds = marin("tc_-35").isel(sample=0)
    late = ds.sel(time=slice(100.0, 200.0))
    assert float(late["delta"].mean()) == pytest.approx(math.radians(35.0), abs=math.radians(1.0))
    assert float(late["r"].min()) > 0 and float(late["psi"][-1]) > float(late["psi"][0]) and float(late["y"][-1]) > 0
    assert ds.attrs["first_rudder"] == "starboard"


def test_marin_approach_and_time_base():
    for name in ("tc_35", "tc_-35", "zz_20", "zz_-20"):
        ds = marin(name)
        assert 15.4 <= ds.attrs["U0"] / KNOT <= 15.8 + 0.05, name
        assert ds.attrs["n_P_approach"] * 60 == pytest.approx(91.7, abs=0.5)
        assert ds.attrs["time_step"] == pytest.approx(0.13526, abs=2e-5)
        assert ds.attrs["Lpp"] == 320.0
    model = read_marin(marin_run_path("zz_20"), model_scale=True)
    assert model.attrs["n_P_approach"] == pytest.approx(10.33, abs=0.05)  # REFERENCE §3: 10.33 rps model


def test_marin_zigzag_attributes_and_first_side():
    for name, side in (("zz_20", -1.0), ("zz_-20", 1.0)):
        ds = marin(name)
        assert ds.attrs["manoeuvre"] == "zigzag" and ds.attrs["heading_angle_deg"] == 20.0
        ix = indices(ds)
        assert ix["first_turn_direction"][0] == side
        first, second = (float(v) for v in ix["overshoot_deg"][0, :2])
        assert 8.0 < first < 20.0 and 8.0 < second < 20.0
        assert 60.0 < float(ix["initial_turning_time_s"][0]) < 90.0


@pytest.mark.parametrize("body, error", [
    (["1.5\t-2e-3\t 7", "2.0E+00\t0.25\t8 ", "3\t.5\t-0"], None),  # exponents, spaces around fields, signs
    (["1\t2\t3", "2\t#4\t5"], "line 11, column 2 (b): not a number: '#4'"),  # no comment syntax
    (["1\t2\t3", "2\tnan\t5"], "line 11, column 2 (b): 'nan' is not a finite number"),
    (["1\t2\t3", "2\t4"], "line 11: expected 3 tab-separated columns (a, b, c), found 2"),
    (["1\t2\t3", "", "2\t4\t5"], "line 11: blank line inside the data"),
    (["1\t2\t3", "2\t4\t5", "", "  "], None),  # trailing blank lines
])
def test_run_rows_are_the_numbers_float_reads(body, error):
    """The tables of run files (mmg.io.run_tables.parse_rows): a well-formed one is the numbers float() reads from
    each field, bit for bit; anything else is the error of its first bad line, naming the line and the column."""
    from mmg.io.run_tables import parse_rows

    if error is not None:
        with pytest.raises(ValueError, match=re.escape(error)):
            parse_rows(Path("run.txt"), body, 10, "\t", ("a", "b", "c"))
        return
    table = parse_rows(Path("run.txt"), body, 10, "\t", ("a", "b", "c"))
    expected = np.array([[float(f) for f in line.split("\t")] for line in body if line.strip()])
    assert table.dtype == np.float64 and np.array_equal(table, expected)
