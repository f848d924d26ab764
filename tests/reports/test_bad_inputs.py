"""A table of bad inputs, as a new user would give them, on the command line and in the API.

Each command-line case must exit with status 2, print exactly one line on stderr (``mmguq: error: ...``,
no traceback) and name the file, column or parameter at fault. Each API case must raise its
documented exception with a message naming the same. Implausible input (possible, but most likely a
mistake) must not pass silently: its cases must print a warning that says why. ``main()`` runs
in-process, so the table stays fast.
"""

from __future__ import annotations

import math
import re
import warnings
from pathlib import Path

import numpy as np
import pytest

import mmg
from mmg.io.captive import read_captive, write_captive
from mmg.io.captive_schema import CaptiveDataError
from mmg.coefficients import Coefficients
from mmg.io.datasets import read_coefficient_file
from mmg.io.fileio import check_writable
from mmg.io.csv_run import read_csv_run, write_csv_run
from mmg.io.hsva import read_hsva
from mmg.io.marin import read_marin
from mmg.io.runs import read_run, read_run_for
from mmg.indices.zigzag import zigzag_indices
from mmg.manoeuvres.dispatch import indices
from mmg.manoeuvres.pullout import PullOut
from mmg.manoeuvres.registry import build
from mmg.manoeuvres.spiral import Spiral
from mmg.manoeuvres.turning import Turning
from mmg.manoeuvres.zigzag import ZigZag
from mmg.io.plausibility import PlausibilityWarning
from mmg.ship import Particulars
from mmg.simulation.rk4 import RK4
from mmg.simulation.simulate import Execution, simulate
from mmg.tank.plans import read_plan, write_plan
from mmg.tank.virtual_tank import MeasurementModel, virtual_captive_test
from reports.cli.main import main
from surrogate.calibration.captive_prior import captive_prior
from surrogate.calibration.index_calibration import check_run_lists, run_index_calibration
from surrogate.design.targets import parse_targets
from uq.campaign.campaign import Campaign, CampaignOptions
from uq.space.options import space_from_options

YY = Path(__file__).resolve().parents[2] / "datasets" / "kvlcc2" / "coefficients" / "yasukawa2015.toml"
L7 = Path(__file__).resolve().parents[2] / "datasets" / "kvlcc2" / "ships" / "kvlcc2-l7.toml"


def _edit(text: str, name: str, value) -> str:
    """The TOML ``text`` with entry ``name = {{ value = ... }}`` given ``value``."""
    out = []
    for line in text.splitlines():
        if line.split("=")[0].strip() == name:
            line = f"{name} = {{ value = {value} }}" if value is not None else ""
        out.append(line)
    return "\n".join(out) + "\n"


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    """Every bad file of the table, once; ``{name}`` in a case stands for ``files[name]``."""
    d = tmp_path_factory.mktemp("bad")
    f = {"dir": d / "a-folder", "tmp": d}
    f["dir"].mkdir()
    coefficients = YY.read_text()
    ship = L7.read_text()

    def put(name, text, binary=False):
        path = d / name
        path.write_bytes(text) if binary else path.write_text(text)
        f[Path(name).stem.replace("-", "_")] = path
        return path

    put("binary-dat.dat", b"\x00\x82\xff\xfe binary \x00", binary=True)
    put("binary-csv.csv", b"\x00\x82\xff\xfe binary \x00", binary=True)
    put("binary-toml.toml", b"\x00\x82\xff\xfe binary \x00", binary=True)
    put("empty.csv", "")
    put("typo.toml", coefficients.replace("N_r = {", "N_rr_ = {").replace("N_rr_", "N_rx"))
    put("invalid.toml", "[coefficients\nR0 = 1\n")
    put("no-table.toml", "name = 'nothing'\n")
    put("not-a-number.toml", _edit(coefficients, "Y_v", '"minus a third"'))
    put("missing.toml", _edit(coefficients, "N_r", None))
    put("flipped.toml", _edit(coefficients, "N_r", 0.049))
    put("no-point.toml", _edit(coefficients, "t_P", 1.5))
    put("ship-negative-u.toml", _edit(ship, "U0", -1.0))
    put("ship-fast.toml", _edit(ship, "U0", 1179.0))
    put("ship-unknown.toml", ship.replace("[particulars]", "[particulars]\nLength = { value = 7.0 }"))
    put("ship-missing.toml", _edit(ship, "Lpp", None))
    put("notes.txt", "not a coefficient file\n")

    # a measured-run CSV from a coarse simulated turn, and its bad variants
    traj = simulate(mmg.load_ship("kvlcc2-l7"), manoeuvre=Turning(35.0, until_heading_deg=400.0), solver=RK4(1.0),
                    save_interval=2.0)
    good = d / "run.csv"
    write_csv_run(traj, good)
    f["run"] = good
    lines = good.read_text().splitlines()
    head = next(i for i, line in enumerate(lines) if line.startswith("time_s"))
    names = lines[head].split(",")

    def variant(name, row=None, column=None, value=None, drop=None, header=None, body=None):
        new = list(lines)
        if header is not None:
            new[head] = header
        if row is not None:
            fields = new[head + 1 + row].split(",")
            fields[names.index(column)] = value
            new[head + 1 + row] = ",".join(fields)
        if drop is not None:
            new = [line for i, line in enumerate(new) if i not in drop]
        if body is not None:
            new = body(new)
        return put(name, "\n".join(new) + "\n")

    variant("run-inf.csv", row=5, column="x_m", value="inf")
    variant("run-nan.csv", row=7, column="psi_deg", value="nan")
    variant("run-text.csv", row=3, column="u_m_s", value="fast")
    variant("run-time-back.csv", row=10, column="time_s", value="0.5")
    variant("run-missing-column.csv", header=lines[head].replace("psi_deg", "heading"))
    variant("run-no-lpp.csv", drop=[i for i, line in enumerate(lines) if line.startswith("# Lpp")])
    variant("run-blank.csv", body=lambda new: new[:head + 5] + [""] + new[head + 5:])
    variant("run-short-row.csv", body=lambda new: new[:head + 4] + [new[head + 4].rsplit(",", 2)[0]] + new[head + 5:])

    def radians(new):
        out = new[:head + 1]
        for line in new[head + 1:]:
            fields = line.split(",")
            fields[names.index("psi_deg")] = repr(math.radians(float(fields[names.index("psi_deg")])))
            out.append(",".join(fields))
        return out

    variant("run-radians.csv", body=radians)
    put("garbage.dat", "t\tx0\n1\t2\n")
    marin_row = "\t".join(["0.5"] * 11)
    put("MARIN_FREE_KVLCC2_xx_35_m.dat", "title\ncolumns\n\n" + "\n".join([marin_row] * 4) + "\n")

    # captive frames
    frame = virtual_captive_test(mmg.load_ship("kvlcc2-l7"), measurement=MeasurementModel(relative=0.02), seed=1)
    write_captive(frame, d / "captive.csv")
    f["captive"] = d / "captive.csv"
    text = f["captive"].read_text()
    put("captive-no-test.csv", text.replace("\ntest,", "\nkind,", 1))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        noisy = virtual_captive_test(mmg.load_ship("kvlcc2-l7"), measurement=MeasurementModel(relative=10.0), seed=1)
    write_captive(noisy, d / "captive-noisy.csv")
    f["captive_noisy"] = d / "captive-noisy.csv"
    (d / "a-file").write_text("x")
    f["file"] = d / "a-file"
    return f


def _argv(case, files):
    return [str(a).format(**{k: str(v) for k, v in files.items()}) for a in case]


SIM = ("simulate", "turning")
ZZ = ("simulate", "zigzag")
MC = ("montecarlo", "--spread", "10%", "--n", "4", "--workers", "1", "--no-progress", "--out", "{tmp}/mc.nc")
SOBOL = ("sobol", "--spread", "10%", "--n", "4", "--workers", "1", "--no-progress", "--out", "{tmp}/sobol.nc")
ID = ("identify", "{captive}")

# (argv, text the one error line must contain)
CLI_CASES = [
    # --- simulate: impossible numbers
    (SIM + ("--rps", "0"), "--rps"),
    (SIM + ("--rps", "-5"), "--rps"),
    (SIM + ("--rps", "nan"), "--rps"),
    (SIM + ("--rps", "inf"), "--rps"),
    (SIM + ("--rudder-rate", "0"), "--rudder-rate"),
    (SIM + ("--rudder-rate", "-2.3"), "--rudder-rate"),
    (SIM + ("--rudder", "0"), "--rudder"),
    (SIM + ("--rudder", "120"), "rudder angle must be in (-90, 90) deg"),
    (SIM + ("--rudder", "nan"), "--rudder"),
    (SIM + ("--rudder", "hard"), "--rudder"),
    (SIM + ("--until-heading", "0"), "--until-heading"),
    (SIM + ("--until-heading", "-90"), "--until-heading"),
    (ZZ + ("--angle", "0"), "--angle"),
    (ZZ + ("--angle", "-95"), "rudder angle must be in (-90, 90) deg"),
    (ZZ + ("--heading", "0"), "--heading"),
    (ZZ + ("--overshoots", "0"), "--overshoots"),
    (ZZ + ("--first", "middle"), "--first"),
    (("simulate", "spiral", "--max-rudder", "0"), "--max-rudder"),
    (("simulate", "spiral", "--hold-lengths", "0"), "--hold-lengths"),
    (("simulate", "pullout", "--rudder", "0"), "--rudder"),
    (("simulate",), "manoeuvre"),
    (("simulate", "circle"), "circle"),
    (("simulat", "turning"), "simulat"),
    (SIM + ("--rps",), "--rps"),
    (SIM + ("--bogus",), "--bogus"),
    # --- simulate: ship and coefficient files
    (SIM + ("--ship", "nosuch"), "unknown ship 'nosuch'"),
    (SIM + ("--ship", "{ship_negative_u}"), "U0"),
    (SIM + ("--ship", "{ship_unknown}"), "Length"),
    (SIM + ("--ship", "{ship_missing}"), "Lpp"),
    (SIM + ("--ship", "{invalid}"), "not valid TOML"),
    (SIM + ("--ship", "{binary_toml}"), "binary-toml.toml"),
    (SIM + ("--coefficients", "nosuch"), "unknown coefficient set 'nosuch'"),
    (SIM + ("--coefficients", "{typo}"), "did you mean"),
    (SIM + ("--coefficients", "{typo}"), "N_rx"),
    (SIM + ("--coefficients", "{not_a_number}"), "Y_v"),
    (SIM + ("--coefficients", "{missing}"), "N_r"),
    (SIM + ("--coefficients", "{no_table}"), "[coefficients]"),
    (SIM + ("--coefficients", "{invalid}"), "not valid TOML"),
    (SIM + ("--coefficients", "{binary_toml}"), "not a text file"),
    (SIM + ("--coefficients", "{notes}"), "notes.txt"),
    (SIM + ("--coefficients", "{no_point}"), "no-self-propulsion"),
    # --- simulate: outputs, checked before any work
    (SIM + ("--out", "{dir}"), "is a folder"),
    (SIM + ("--out", "{file}/run.nc"), "is not a folder"),
    (SIM + ("--out", "/proc/run.nc"), "/proc"),
    (SIM + ("--out", "{tmp}/run.txt"), "--out"),
    (SIM + ("--coefficients", "{typo}", "--out", "{tmp}/made/deeper/run.nc"), "N_rx"),
    (SIM + ("--plot", "{tmp}/track.txt"), "--plot"),
    (SIM + ("--plot", "{dir}"), "is a folder"),
    (SIM + ("--plot", "{file}/track.png"), "is not a folder"),
    # --- indices
    (("indices", "{tmp}/nosuch.csv"), "nosuch.csv"),
    (("indices", "{dir}"), "is a folder"),
    (("indices", "{binary_dat}"), "not a text file"),
    (("indices", "{empty}"), "empty.csv"),
    (("indices", "{run_missing_column}"), "psi_deg"),
    (("indices", "{run_inf}"), "x_m"),
    (("indices", "{run_nan}"), "psi_deg"),
    (("indices", "{run_text}"), "u_m_s"),
    (("indices", "{run_time_back}"), "time_s"),
    (("indices", "{run_no_lpp}"), "Lpp"),
    (("indices", "{run_blank}"), "blank line"),
    (("indices", "{run_short_row}"), "expected 9"),
    (("indices", "{MARIN_FREE_KVLCC2_xx_35_m}"), "cannot tell the manoeuvre"),
    (("indices", "{garbage}"), "unknown measured-run format"),
    (("indices", "tc_99"), "tc_99"),
    (("indices",), "file"),
    # --- captive
    (("captive", "virtual", "--noise", "lots", "--out", "{tmp}/c.csv"), "lots"),
    (("captive", "virtual", "--noise=-2%", "--out", "{tmp}/c.csv"), "relative noise"),
    (("captive", "virtual", "--noise-abs", "nan", "--out", "{tmp}/c.csv"), "absolute noise"),
    (("captive", "virtual", "--discrepancy", "inf", "--out", "{tmp}/c.csv"), "--discrepancy"),
    (("captive", "virtual", "--out", "{tmp}/c.txt"), "--out"),
    (("captive", "virtual", "--out", "{dir}"), "is a folder"),
    (("captive", "virtual", "--negative", "both", "--out", "{tmp}/c.csv"), "--negative"),
    (("captive", "virtual", "--ship", "nosuch", "--out", "{tmp}/c.csv"), "nosuch"),
    (("captive", "virtual", "--seed", "-1", "--out", "{tmp}/c.csv"), "--seed"),
    (("captive", "virtual"), "--out"),
    (("captive", "hmri", "{tmp}/no-hmri-here", "--out", "{tmp}/h.csv"), "no-hmri-here"),
    # --- identify
    (("identify", "{tmp}/nosuch.csv"), "nosuch.csv"),
    (("identify", "{binary_csv}"), "binary-csv.csv"),
    (("identify", "{empty}"), "empty.csv"),
    (("identify", "{captive_no_test}"), "'test'"),
    (("identify", "{notes}"), "notes.txt"),
    (ID + ("--out", "{tmp}/c.txt"), "--out"),
    (ID + ("--out", "{dir}"), "is a folder"),
    (ID + ("--method", "magic"), "--method"),
    (ID + ("--speed", "fast"), "--speed"),
    (ID + ("--asymmetry",), "--asymmetry"),
    (ID + ("--method", "svm", "--n-bootstrap", "1"), "--n-bootstrap"),
    (ID + ("--ship", "nosuch"), "nosuch"),
    # --- sobol and montecarlo
    (MC[:4] + ("1",) + MC[5:], "--n"),
    (MC[:6] + ("0",) + MC[7:], "--workers"),
    (MC + ("--chunk-size", "0"), "--chunk-size"),
    (MC + ("--seed", "-3"), "--seed"),
    (MC + ("--scheduler", "nonsense"), "--scheduler"),
    (("montecarlo", "--n", "4", "--out", "{tmp}/mc.nc"), "--spread"),
    (MC[:2] + ("wide",) + MC[3:], "wide"),
    (MC + ("--from", "{tmp}/nosuch.toml"), "nosuch.toml"),
    (MC + ("--from", "{typo}"), "N_rx"),
    (MC + ("--parameters", "Y_vx"), "Y_vx"),
    (MC[:-1] + ("{dir}",), "is a folder"),
    (MC[:-1] + ("{tmp}/mc.txt",), "--out"),
    (MC + ("--workdir", "{file}"), "--workdir"),
    (MC + ("--manoeuvre", "spiral"), "--manoeuvre"),
    (MC[:2] + ("300%",) + MC[3:], "samples failed"),
    (SOBOL[:4] + ("0",) + SOBOL[5:], "--n"),
    (SOBOL + ("--max-failed", "2"), "--max-failed"),
    (SOBOL[:6] + ("0",) + SOBOL[7:], "--workers"),
    # --- report and calibrate
    (("report", "--workers", "0", "--out", "{tmp}/rep"), "--workers"),
    (("report", "--seed", "-1", "--out", "{tmp}/rep"), "--seed"),
    (("report", "--out", "{file}"), "is a file"),
    (("report", "--captive", "{tmp}/nosuch.csv", "--out", "{tmp}/rep"), "nosuch.csv"),
    (("calibrate", "--fit", "tc_35", "--out", "{tmp}/cal.txt"), "--out"),
    (("calibrate", "--fit", "tc_35", "--samples", "0"), "--samples"),
    (("calibrate", "--fit", "tc_35", "--prior-std", "0"), "--prior-std"),
    (("calibrate",), "--fit"),
    (("calibrate", "--fit", "tc_35", "--asymmetry", "Y_Q0"), "--asymmetry"),
    (("calibrate", "--fit", "tc_35", "--asymmetry", "delta_0"), "--no-neutral-helm"),
    (("calibrate", "--method", "replay", "--fit", "tc_35", "--heading-reference", "course"), "--heading-reference"),
    (("calibrate", "--method", "replay", "--fit", "tc_35", "--turns", "calibrated"), "--turns"),
    (("calibrate", "--fit", "tc_35", "--residual-dof", "0"), "--residual-dof"),
    (("calibrate", "--fit", "tc_35", "--residual-dof", "many"), "--residual-dof"),
    (("calibrate", "--method", "replay", "--fit", "tc_35", "--residual-dof", "8"), "--residual-dof"),
]


@pytest.mark.parametrize("case, mention", CLI_CASES, ids=[" ".join(c[0])[:60] for c in CLI_CASES])
def test_cli_bad_input_is_one_line_exit_2_naming_the_culprit(files, capsys, case, mention):
    code = main(_argv(case, files))
    out, err = capsys.readouterr()
    lines = [line for line in err.splitlines() if not line.startswith("mmguq: warning:")]
    assert code == 2, (code, err)
    assert len(lines) == 1 and lines[0].startswith("mmguq: error: "), err
    assert "Traceback" not in err
    assert mention in lines[0], lines[0]


def test_no_half_written_files_are_left(files, capsys):
    """Failures of the table leave no output, no temporary file, and no campaign folder behind."""
    for case, _ in CLI_CASES:
        main(_argv(case, files))
    capsys.readouterr()
    outputs = {"run.nc", "run.txt", "track.txt", "track.png", "c.csv", "c.txt", "h.csv", "mc.nc", "mc.txt",
               "sobol.nc", "cal.txt"}
    left = sorted(str(p.relative_to(files["tmp"])) for p in files["tmp"].rglob("*")
                  if ".tmp-" in p.name or p.name.endswith(".parts") or p.name in outputs)
    assert left == []
    assert not (files["tmp"] / "rep").exists() and not (files["tmp"] / "made").exists()


def test_debug_shows_the_traceback(files, capsys):
    assert main(["simulate", "turning", "--coefficients", str(files["typo"]), "--debug"]) == 2
    err = capsys.readouterr().err
    assert "Traceback (most recent call last)" in err and err.strip().splitlines()[-1].startswith("mmguq: error:")


# implausible input: accepted, with a warning line that says why (never silently)
WARNING_CASES = [
    (SIM + ("--coefficients", "{flipped}", "--until-heading", "90"), "N_r = 0.049"),
    (SIM + ("--ship", "{ship_fast}", "--until-heading", "90"), "Froude number"),
    (("captive", "virtual", "--noise", "60%", "--out", "{tmp}/noisy.csv"), "60 %"),
    (("indices", "{run_radians}"), "look like radians"),
    (("identify", "{captive_noisy}", "--method", "lsq"), "R0"),
]


@pytest.mark.parametrize("case, mention", WARNING_CASES, ids=[" ".join(c[0])[:60] for c in WARNING_CASES])
def test_implausible_input_warns_saying_why(files, capsys, case, mention):
    main(_argv(case, files))
    err = capsys.readouterr().err
    assert "Traceback" not in err
    warned = [line for line in err.splitlines() if line.startswith("mmguq: warning:")]
    assert any(mention in line for line in warned), err


def _ship():
    return mmg.load_ship("kvlcc2-l7")


def _traj():
    return simulate(_ship(), manoeuvre=Turning(35.0, until_heading_deg=200.0), solver=RK4(1.0))


# (call, documented exception, text the message must contain)
API_CASES = [
    (lambda f: mmg.load_ship(None), TypeError, "ship"),
    (lambda f: mmg.load_ship("nosuch"), ValueError, "nosuch"),
    (lambda f: mmg.load_ship("kvlcc2-l7", "nosuch"), ValueError, "nosuch"),
    (lambda f: mmg.load_ship(str(f["ship_negative_u"])), ValueError, "U0"),
    (lambda f: simulate(_ship(), manoeuvre="turning"), TypeError, "manoeuvre"),
    (lambda f: simulate("kvlcc2-l7"), TypeError, "ship"),
    (lambda f: simulate(_ship(), n_P=0), ValueError, "n_P"),
    (lambda f: simulate(_ship(), n_P=-3.0), ValueError, "n_P"),
    (lambda f: simulate(_ship(), n_P=np.nan), ValueError, "n_P"),
    (lambda f: simulate(_ship(), rudder_rate_deg_s=0), ValueError, "rudder rate"),
    (lambda f: simulate(_ship(), solver=RK4(0)), ValueError, "dt"),
    (lambda f: simulate(_ship(), solver="rk4"), TypeError, "solver"),
    (lambda f: simulate(_ship(), execution="numpy"), TypeError, "execution"),
    (lambda f: simulate(_ship(), _ship().coefficients.repeat(2), solver=mmg.Adaptive()), ValueError,
     "one coefficient sample"),
    (lambda f: CampaignOptions(executor="cluster"), ValueError, "executor"),
    (lambda f: simulate(_ship(), coefficients={"N_r": 1}), TypeError, "coefficients"),
    (lambda f: Turning(120.0), ValueError, "rudder angle"),
    (lambda f: ZigZag(20.0, 20.0, first="middle"), ValueError, "first"),
    (lambda f: Particulars(Lpp=7, B=1.1, d=0.46, displacement=3.27, x_G=0.25, D_P=0.2, H_R=0.35, A_R=0.05, U0=0),
     ValueError, "U0"),
    (lambda f: Coefficients(("a", "b"), np.zeros((2, 3))), ValueError, "shape"),
    (lambda f: _ship().coefficients.column("N_rx"), KeyError, "N_rx"),
    (lambda f: read_coefficient_file(f["typo"]), ValueError, "did you mean"),
    (lambda f: read_coefficient_file(f["tmp"] / "nosuch.toml"), FileNotFoundError, "nosuch.toml"),
    (lambda f: read_run(f["dir"]), ValueError, "is a folder"),
    (lambda f: read_run(f["binary_dat"]), ValueError, "not a text file"),
    (lambda f: read_csv_run(f["run_time_back"]), ValueError, "time_s"),
    (lambda f: read_csv_run(f["run_inf"]), ValueError, "x_m"),
    (lambda f: read_captive(f["binary_csv"]), CaptiveDataError, "not a text (CSV) file"),
    (lambda f: read_captive(f["tmp"] / "nosuch.csv"), FileNotFoundError, "nosuch.csv"),
    (lambda f: MeasurementModel(relative=-0.1), ValueError, "relative noise"),
    (lambda f: MeasurementModel(absolute=float("nan")), ValueError, "absolute noise"),
    (lambda f: zigzag_indices(_traj()), ValueError, "heading angle b"),
    (lambda f: indices(_traj().assign_attrs(manoeuvre="circle")), ValueError, "circle"),
    (lambda f: check_writable(f["dir"]), ValueError, "is a folder"),
    (lambda f: check_writable(f["file"] / "x.nc"), ValueError, "is not a folder"),
    (lambda f: Campaign(lambda c: c, _ship().coefficients, CampaignOptions(chunk_size=0)), ValueError, "chunk size"),
]


@pytest.mark.parametrize("call, exception, mention", API_CASES, ids=[f"api-{i}" for i in range(len(API_CASES))])
def test_api_bad_input_raises_the_documented_exception(files, call, exception, mention):
    with pytest.raises(exception) as info:
        call(files)
    message = str(info.value.args[0]) if isinstance(info.value, KeyError) else str(info.value)
    assert mention in message and "\n" not in message, message


def test_api_implausible_input_warns():
    ship = _ship()
    with pytest.warns(PlausibilityWarning, match="N_r"):
        mmg.io.plausibility.check_ship(ship.with_coefficients(ship.coefficients.replace(N_r=0.049)))
    with pytest.warns(PlausibilityWarning, match="Froude"):
        mmg.io.plausibility.check_ship(ship.with_particulars(U0=1179.0))
    with pytest.warns(PlausibilityWarning, match="noise"):
        MeasurementModel(relative=0.6)


def test_the_table_is_big_enough():
    assert len(CLI_CASES) + len(API_CASES) >= 80
    assert len(CLI_CASES) >= 60 and len(API_CASES) >= 20


# ---- issue 23 (items 3, 7, 8, 9): calibrate's inputs, measured runs that contradict themselves or their name,
# captive-test plans, options a manoeuvre or method does not use. The files: tests/reports/corrupted_inputs.py.

@pytest.fixture(scope="module")
def bad(files):
    """The files above and the corrupted runs, plans and coefficient files of :mod:`corrupted_inputs`."""
    from corrupted_inputs import build

    folder = files["tmp"] / "corrupted"
    folder.mkdir()
    return {**files, **build(folder)}


def _bad_argv(case, bad):
    keys = {k for a in case for k in re.findall(r"\{(\w+)\}", str(a))}
    if keys - set(bad):
        pytest.skip(f"needs the measured data (MARIN and HSVA runs) for {', '.join(sorted(keys - set(bad)))}")
    return _argv(case, bad)


CAL = ("calibrate", "--fit", "tc_35", "--samples", "2")
DESIGN = ("design", "--target", "tactical_diameter_lpp=0.03")
VIRTUAL = ("captive", "virtual", "--out", "{tmp}/c.csv", "--plan")
MC_ZZ = MC + ("--manoeuvre", "zigzag")
SPIRAL = ("simulate", "spiral")

# (class, argv, text or texts the one error line must contain)
INPUT_CASES = [
    # --- calibrate: the prior (finite, positive definite, this ship), its scale, the run lists, the method's options
    ("calibrate", CAL + ("--prior", "{prior_negative}"), ("prior_negative.toml", "negative variance")),
    ("calibrate", CAL + ("--prior", "{prior_nan}"), ("prior_nan.toml", "finite")),
    ("calibrate", CAL + ("--prior", "{prior_asymmetric}"), ("prior_asymmetric.toml", "symmetric")),
    ("calibrate", CAL + ("--prior", "{prior_singular}"), ("prior_singular.toml", "positive definite")),
    ("calibrate", CAL + ("--prior", "{prior_indefinite}"), ("prior_indefinite.toml", "positive")),
    ("calibrate", CAL + ("--prior", "{prior_zero}"), ("prior_zero.toml", "Y_v")),
    ("calibrate", CAL + ("--prior", "{prior_kcs}"), ("prior_kcs.toml", "kcs")),
    ("calibrate", CAL + ("--prior", "{tmp}/nosuch-prior.toml"), "nosuch-prior.toml"),
    ("calibrate", CAL + ("--prior", "hmri2"), "hmri2"),
    ("calibrate", CAL + ("--prior", "{captive}"), "captive.csv"),
    ("calibrate", CAL + ("--prior", "{typo}"), "N_rx"),
    ("calibrate", CAL + ("--prior", "{binary_toml}"), "binary-toml.toml"),
    ("calibrate", CAL + ("--prior-scale", "-2"), "--prior-scale"),
    ("calibrate", CAL + ("--prior-scale", "0"), "--prior-scale"),
    ("calibrate", CAL + ("--prior-scale", "nan"), "--prior-scale"),
    ("calibrate", CAL + ("--prior-scale", "inf"), "--prior-scale"),
    ("calibrate", CAL + ("--prior-scale", "two"), "--prior-scale"),
    ("calibrate", ("calibrate", "--fit", "tc_35,tc_35"), ("--fit", "tc_35", "twice")),
    ("calibrate", ("calibrate", "--fit", "tc_35,zz_20", "--predict", "zz_-20,zz_-20"), ("--predict", "zz_-20")),
    ("calibrate", ("calibrate", "--fit", ""), "--fit"),
    ("calibrate", ("calibrate", "--fit", " , "), "--fit"),
    ("calibrate", CAL + ("--method", "replay", "--prior", "virtual"), ("--prior", "replay")),
    ("calibrate", CAL + ("--method", "replay", "--prior-scale", "3"), ("--prior-scale", "replay")),
    ("calibrate", CAL + ("--parameters", "Y_v"), "--parameters"),
    ("calibrate", CAL + ("--prior-std", "0.1"), "--prior-std"),
    ("calibrate", CAL + ("--method", "replay", "--prior-std", "-0.1"), "--prior-std"),
    ("calibrate", CAL + ("--samples", "-5"), "--samples"),
    ("calibrate", CAL + ("--seed", "-2"), "--seed"),
    ("calibrate", CAL + ("--free-running", "{tmp}/no-runs-here"), "no-runs-here"),
    ("calibrate", CAL + ("--ship", "nosuch"), "nosuch"),
    ("calibrate", CAL + ("--out", "{dir}"), "is a folder"),
    ("calibrate", ("calibrate", "--fit", "tc_99"), "tc_99"),
    # --- measured runs: time units, the rudder against the yaw, heading against yaw rate, positions against
    # velocities, the content against the name, encodings, every error naming the file (and line)
    ("readers", ("indices", "{csv_ms}"), ("csv-ms.csv", "milliseconds")),
    ("readers", ("indices", "{csv_minutes}"), ("csv-minutes.csv", "time_s")),
    ("readers", ("indices", "{csv_flipped}"), ("csv-flipped.csv", "rudder")),
    ("readers", ("indices", "{csv_psi_r}"), ("csv-psi-r.csv", "psi_deg")),
    ("readers", ("indices", "{csv_xy}"), ("csv-xy.csv", "x_m")),
    ("readers", ("indices", "{csv_uv}"), ("csv-uv.csv", "u_m_s")),
    ("readers", ("indices", "{csv_r_rad}"), ("csv-r-rad.csv", "rad/s")),
    ("readers", ("indices", "{csv_says_turning}"), ("csv-says-turning.csv", "manoeuvre")),
    ("readers", ("indices", "{csv_says_35}"), ("csv-says-35.csv", "rudder_angle_deg")),
    ("readers", ("indices", "{csv_says_port}"), ("csv-says-port.csv", "first_rudder")),
    ("readers", ("indices", "{csv_says_b5}"), ("csv-says-b5.csv", "heading_angle_deg")),
    ("readers", ("indices", "{csv_lpp_text}"), ("csv-lpp-text.csv", "Lpp")),
    ("readers", ("indices", "{csv_says_circle}"), ("csv-says-circle.csv", "circle")),
    ("readers", ("indices", "{csv_no_b}"), ("csv-no-b.csv", "heading_angle_deg")),
    ("readers", ("indices", "{csv_lpp_negative}"), ("csv-lpp-negative.csv", "Lpp")),
    ("readers", ("indices", "{csv_one_row}"), ("csv-one-row.csv", "line")),
    ("readers", ("indices", "{csv_still}"), ("csv-still.csv", "rudder")),
    ("readers", ("indices", "{hsva_ms}"), ("hsva_ms_Z_10_05.dat", "milliseconds")),
    ("readers", ("indices", "{hsva_flipped}"), ("hsva_flipped_Z_10_05.dat", "rudder")),
    ("readers", ("indices", "{hsva_psi_r}"), ("hsva_psi_r_Z_10_05.dat", "psi")),
    ("readers", ("indices", "{hsva_xy}"), ("hsva_xy_Z_10_05.dat", "x0")),
    ("readers", ("indices", "{hsva_dxdy}"), ("hsva_dxdy_Z_10_05.dat", "dx0/dt")),
    ("readers", ("indices", "{hsva_still}"), ("hsva_still_Z_10_05.dat", "rudder never moves")),
    ("readers", ("indices", "{hsva_as_marin}"), ("MARIN_FREE_KVLCC2_zz_20_m.dat", "HSVA")),
    ("readers", ("indices", "{marin_as_hsva}"), ("HSVA_CPMC_KVLCC2_Z_20_20.dat", "MARIN")),
    ("readers", ("indices", "{marin_ms}"), ("marin_ms_zz_20_m.dat", "milliseconds")),
    ("readers", ("indices", "{marin_flipped}"), ("marin_flipped_zz_20_m.dat", "port")),
    ("readers", ("indices", "{marin_psi_r}"), ("marin_psi_r_zz_20_m.dat", "psi")),
    ("readers", ("indices", "{marin_xy}"), ("marin_xy_zz_20_m.dat", "x0")),
    ("readers", ("indices", "{marin_turn_as_zigzag}"), ("marin_turn_as_zigzag_zz_35_m.dat", "zig-zag")),
    ("readers", ("indices", "{marin_zigzag_as_turn}"), ("marin_zigzag_as_turn_tc_20_m.dat", "turn")),
    ("readers", ("indices", "{marin_says_10}"), ("marin_says_10_zz_10_m.dat", "10")),
    ("readers", CAL[:2] + ("zz_20", "--free-running", "{named_dir}"), ("MARIN_FREE_KVLCC2_zz_20_m.dat", "HSVA")),
    # --- plans: every column against the captive schema's ranges, naming the plan file and row; targets; --out
    ("plans", DESIGN + ("--plan", "{plan_beta95}"), ("plan_beta95.csv", "row", "beta_deg")),
    ("plans", DESIGN + ("--plan", "{plan_delta95}"), ("plan_delta95.csv", "row", "delta_deg")),
    ("plans", DESIGN + ("--plan", "{plan_r50}"), ("plan_r50.csv", "row", "r_prime")),
    ("plans", DESIGN + ("--plan", "{plan_u1179}"), ("plan_u1179.csv", "row", "U_m_s")),
    ("plans", DESIGN + ("--plan", "{plan_j5}"), ("plan_j5.csv", "row", "J_P")),
    ("plans", DESIGN + ("--plan", "{plan_jneg}"), ("plan_jneg.csv", "row", "J_P")),
    ("plans", DESIGN + ("--plan", "{plan_np_neg}"), ("plan_np_neg.csv", "row", "n_P_rps")),
    ("plans", DESIGN + ("--plan", "{plan_np_zero}"), ("plan_np_zero.csv", "row", "n_P_rps")),
    ("plans", DESIGN + ("--plan", "{plan_inf}"), ("plan_inf.csv", "row", "r_prime")),
    ("plans", DESIGN + ("--plan", "{plan_radians}"), ("plan_radians.csv", "radians")),
    ("plans", DESIGN + ("--plan", "{plan_drift_turning}"), ("plan_drift_turning.csv", "row", "r_prime")),
    ("plans", DESIGN + ("--plan", "{plan_rudder_drifting}"), ("plan_rudder_drifting.csv", "row", "beta_deg")),
    ("plans", DESIGN + ("--plan", "{plan_empty}"), ("plan_empty.csv", "no conditions")),
    ("plans", DESIGN + ("--plan", "{plan_comments}"), ("plan_comments.csv", "no conditions")),
    ("plans", DESIGN + ("--plan", "{plan_misnamed}"), ("plan_misnamed.csv", "beta_deg")),
    ("plans", DESIGN + ("--candidates", "{plan_r50}"), ("plan_r50.csv", "r_prime")),
    ("plans", DESIGN + ("--candidates", "{plan_empty}"), ("plan_empty.csv", "no conditions")),
    ("plans", ("design", "--target", "tactical_diameter_lpp=0.03,tactical_diameter_lpp=0.05"),
     ("tactical_diameter_lpp", "twice")),
    ("plans", ("design", "--target", "advance_lpp=0.1, advance_lpp=0.1"), ("advance_lpp", "twice")),
    ("plans", ("design", "--target", "tactical_diameter_lpp=inf"), "tactical_diameter_lpp"),
    ("plans", ("design", "--target", "tactical_diameter_lpp"), "tactical_diameter_lpp"),
    ("plans", DESIGN + ("--out", "{tmp}/plan.toml"), "--out"),
    ("plans", DESIGN + ("--out", "{tmp}/plan"), "--out"),
    ("plans", DESIGN + ("--out", "{dir}"), "is a folder"),
    ("plans", DESIGN + ("--max-conditions", "0"), "--max-conditions"),
    ("plans", DESIGN + ("--max-conditions", "-3"), "--max-conditions"),
    ("plans", DESIGN + ("--noise", "-1%"), "noise"),
    ("plans", VIRTUAL + ("{plan_np_neg}",), ("plan_np_neg.csv", "n_P_rps")),
    ("plans", VIRTUAL + ("{plan_u1179}",), ("plan_u1179.csv", "U_m_s")),
    ("plans", VIRTUAL + ("{plan_j5}",), ("plan_j5.csv", "J_P")),
    ("plans", VIRTUAL + ("{plan_beta95}",), ("plan_beta95.csv", "beta_deg")),
    ("plans", VIRTUAL + ("{plan_empty}",), ("plan_empty.csv", "no conditions")),
    ("plans", VIRTUAL + ("{tmp}/no-plan.csv",), "no-plan.csv"),
    ("plans", VIRTUAL + ("{binary_csv}",), "binary-csv.csv"),
    # --- options: what the manoeuvre or method does not use is an error; no silent caps or sign changes
    ("options", ZZ + ("--heading", "-20"), "--heading"),
    ("options", SPIRAL + ("--max-rudder", "95"), "--max-rudder"),
    ("options", SPIRAL + ("--max-rudder", "-20"), "--max-rudder"),
    ("options", SPIRAL + ("--max-rudder", "nan"), "--max-rudder"),
    ("options", SIM + ("--until-heading", "1e6"), "--until-heading"),
    ("options", SIM + ("--until-heading", "inf"), "--until-heading"),
    ("options", ZZ + ("--overshoots", "100000"), "--overshoots"),
    ("options", ("simulate", "pullout", "--lengths-after", "-1"), "--lengths-after"),
    ("options", ("simulate", "pullout", "--lengths-after", "0"), "--lengths-after"),
    ("options", ("simulate", "pullout", "--until-heading", "-90"), "--until-heading"),
    ("options", ("simulate", "williamson", "--lengths-after", "-1"), "--lengths-after"),
    ("options", ("simulate", "williamson", "--switch-heading", "-60"), "switch"),
    ("options", ("simulate", "williamson", "--return-within", "200"), "return"),
    ("options", MC_ZZ + ("--rudder", "35"), ("--rudder", "zigzag")),
    ("options", MC_ZZ + ("--until-heading", "90"), ("--until-heading", "zigzag")),
    ("options", MC + ("--angle", "20"), ("--angle", "turning")),
    ("options", MC + ("--overshoots", "2"), ("--overshoots", "turning")),
    ("options", MC + ("--first", "port"), ("--first", "turning")),
    ("options", MC + ("--manoeuvre", "williamson", "--heading", "10"), ("--heading", "williamson")),
    ("options", SOBOL + ("--manoeuvre", "zigzag", "--rudder", "35"), ("--rudder", "zigzag")),
    ("options", MC_ZZ + ("--heading", "-10"), "--heading"),
    ("options", MC + ("--parameters", ""), "--parameters"),
    ("options", MC + ("--parameters", " , "), "--parameters"),
    ("options", MC[:1] + MC[3:] + ("--from", "{prior_ok}", "--spread", "10%"), ("--spread", "prior_ok.toml")),
    ("options", MC[:1] + MC[3:] + ("--from", "{prior_ok}", "--distribution", "normal"), "--distribution"),
    ("options", MC[:1] + MC[3:] + ("--from", "{prior_kcs}", "--ship", "kvlcc2-l7"), ("prior_kcs.toml", "kcs")),
    ("options", MC[:1] + MC[3:] + ("--from", "{prior_negative}"), ("prior_negative.toml", "negative variance")),
    ("options", SIM + ("--coefficients", "{coef_kcs}", "--ship", "kvlcc2-l7"), ("coef_kcs.toml", "kcs")),
    ("options", SIM + ("--coefficients", "{coef_kcs}"), ("kcs", "--ship")),
    ("options", ID + ("--method", "lsq", "--n-bootstrap", "10"), ("--n-bootstrap", "svm")),
    ("options", ID + ("--method", "lsq", "--members", "4"), ("--members", "ann")),
    ("options", ID + ("--method", "svm", "--noise", "0.001"), ("--noise", "lsq")),
    ("options", ID + ("--method", "svm", "--device", "cpu"), ("--device", "ann")),
    ("options", ID + ("--method", "ann", "--n-bootstrap", "10"), ("--n-bootstrap", "svm")),
    ("options", DESIGN + ("--plan", "paper", "--max-conditions", "10"), ("--max-conditions", "--plan")),
    ("options", DESIGN + ("--plan", "paper", "--candidates", "grid"), ("--candidates", "--plan")),
    ("options", ("captive", "virtual", "--plan", "paper", "--negative", "mirrored", "--out", "{tmp}/c.csv"), "--negative"),
]


def _texts(mention):
    return (mention,) if isinstance(mention, str) else mention


@pytest.mark.parametrize("kind, case, mention", INPUT_CASES, ids=[f"{k}: {' '.join(c)[:70]}" for k, c, _ in INPUT_CASES])
def test_input_cli_bad_input_is_one_line_exit_2_naming_it(bad, capsys, kind, case, mention):
    code = main(_bad_argv(case, bad))
    err = capsys.readouterr().err
    lines = [line for line in err.splitlines() if not line.startswith(("mmguq: warning:", "mmguq: note:"))]
    assert code == 2, (code, err)
    assert len(lines) == 1 and lines[0].startswith("mmguq: error: "), err
    assert "Traceback" not in err and "internal error" not in err
    for text in _texts(mention):
        assert text in lines[0], lines[0]


# valid but implausible (or short of what is asked): accepted, with a warning that says why
INPUT_WARNINGS = [
    ("readers", ("indices", "{csv_short}"), ("csv-short.csv", "1 overshoot")),
    ("readers", ("indices", "{hsva_short}"), ("hsva_short_Z_10_05.dat", "1 overshoot")),
    ("readers", ("indices", "{marin_short}"), ("marin_short_zz_20_m.dat", "1 overshoot")),
    ("readers", ("indices", "{turn_150}"), ("turn-150.csv", "150")),
    ("options", ZZ + ("--angle", "1", "--heading", "40", "--overshoots", "2"), "time limit"),
    ("options", SIM + ("--coefficients", "{coef_hmri}", "--ship", "kvlcc2-l7", "--until-heading", "90"),
     ("coef_hmri.toml", "kvlcc2-hmri-t530")),
    ("plans", VIRTUAL + ("{plan_u_fast}",), ("plan_u_fast.csv", "row", "Froude")),
]


@pytest.mark.parametrize("kind, case, mention", INPUT_WARNINGS, ids=[f"{k}: {' '.join(c)[:70]}" for k, c, _ in INPUT_WARNINGS])
def test_input_implausible_or_short_input_warns_saying_why(bad, capsys, kind, case, mention):
    code = main(_bad_argv(case, bad))
    err = capsys.readouterr().err
    assert code == 0 and "Traceback" not in err, err
    warned = [line for line in err.splitlines() if line.startswith("mmguq: warning:")]
    assert any(all(text in line for text in _texts(mention)) for line in warned), err


def _batch(n):
    return _ship().coefficients.repeat(n) if n else _ship().coefficients.select(slice(0, 0))


# (class, call, documented exception, texts its one-line message must contain)
INPUT_API_CASES = [
    ("options", lambda b: CampaignOptions(workers=0), ValueError, "workers"),
    ("options", lambda b: CampaignOptions(workers=-1), ValueError, "workers"),
    ("options", lambda b: CampaignOptions(workers=1.5), ValueError, "workers"),
    ("options", lambda b: CampaignOptions(chunk_size=1.5), ValueError, "chunk size"),
    ("options", lambda b: CampaignOptions(chunk_size="abc"), ValueError, "chunk size"),
    ("options", lambda b: CampaignOptions(chunk_size=True), ValueError, "chunk size"),
    ("options", lambda b: CampaignOptions(lock_timeout=-1), ValueError, "lock_timeout"),
    ("options", lambda b: Execution(threads=0), ValueError, "threads"),
    ("options", lambda b: Execution(threads=-3), ValueError, "threads"),
    ("options", lambda b: Execution(threads=1.5), ValueError, "threads"),
    ("options", lambda b: Execution(backend="gpu"), ValueError, "gpu"),
    ("options", lambda b: Execution(device="cuda:7"), ValueError, ("device", "torch")),
    ("options", lambda b: Execution(backend="numpy", numba_kernel="scalar"), ValueError, ("numba_kernel", "numpy")),
    ("options", lambda b: simulate(_ship(), execution=Execution(backend="torch", device="cuda:7")), ValueError, "cuda:7"),
    ("options", lambda b: simulate(_ship(), execution=Execution(backend="torch", device="tpu")), ValueError, "tpu"),
    ("options", lambda b: simulate(_ship(), save_interval=-1), ValueError, "save_interval"),
    ("options", lambda b: simulate(_ship(), save_interval=0), ValueError, "save_interval"),
    ("options", lambda b: simulate(_ship(), time_limit=-5), ValueError, "time_limit"),
    ("options", lambda b: simulate(_ship(), time_limit=float("nan")), ValueError, "time_limit"),
    ("options", lambda b: simulate(_ship(), speed_floor=-1), ValueError, "speed_floor"),
    ("options", lambda b: simulate(_ship(), yaw_rate_limit=0), ValueError, "yaw_rate_limit"),
    ("options", lambda b: RK4(step="abc"), ValueError, "step"),
    ("options", lambda b: RK4(step=[0.1]), ValueError, "step"),
    ("options", lambda b: simulate(_ship(), _batch(0)), ValueError, "no coefficient samples"),
    ("options", lambda b: ZigZag(20.0, -20.0), ValueError, "heading"),
    ("options", lambda b: ZigZag(-20.0, 20.0), ValueError, "first"),
    ("options", lambda b: ZigZag(20.0, overshoots=0), ValueError, "overshoots"),
    ("options", lambda b: ZigZag(20.0, overshoots=2.5), ValueError, "overshoots"),
    ("options", lambda b: Turning(35.0, until_heading_deg=float("inf")), ValueError, "until_heading"),
    ("options", lambda b: PullOut(pullout_lengths=-1.0), ValueError, "pullout_lengths"),
    ("options", lambda b: Spiral(hold_lengths=-1.0), ValueError, "hold_lengths"),
    ("options", lambda b: build("spiral", max_rudder=95.0), ValueError, "max_rudder"),
    ("options", lambda b: build("zigzag", rudder=35.0), ValueError, "rudder"),
    ("options", lambda b: build("pullout", lengths_after=-1.0), ValueError, "lengths_after"),
    ("options", lambda b: build("zigzag", heading=-5.0), ValueError, "heading"),
    ("options", lambda b: space_from_options(_ship().coefficients, spread="10%", path=b["prior_ok"]), ValueError,
     ("spread", "prior_ok.toml")),
    ("options", lambda b: space_from_options(_ship().coefficients, spread="10%", parameters=[]), ValueError,
     "parameters"),
    ("calibrate", lambda b: captive_prior(str(b["prior_negative"]), _ship()), ValueError, "negative variance"),
    ("calibrate", lambda b: captive_prior(str(b["prior_singular"]), _ship()), ValueError, "positive definite"),
    ("calibrate", lambda b: captive_prior(str(b["prior_kcs"]), _ship()), ValueError, "kcs"),
    ("calibrate", lambda b: check_run_lists(["tc_35", "tc_35"], []), ValueError, "twice"),
    ("calibrate", lambda b: check_run_lists([], ["zz_20"]), ValueError, "fit"),
    ("calibrate", lambda b: run_index_calibration(["tc_35"], ship=_ship(), prior_scale=-2.0), ValueError,
     "prior_scale"),
    ("readers", lambda b: read_run(b["csv_xy"]), ValueError, ("csv-xy.csv", "x_m")),
    ("readers", lambda b: read_run(b["csv_ms"]), ValueError, ("csv-ms.csv", "milliseconds")),
    ("readers", lambda b: read_csv_run(b["csv_lpp_text"]), ValueError, ("csv-lpp-text.csv", "Lpp")),
    ("readers", lambda b: read_csv_run(b["zz_csv"], Lpp=-7.0), ValueError, ("zz.csv", "Lpp")),
    ("readers", lambda b: read_hsva(b["hsva_ms"]), ValueError, ("hsva_ms_Z_10_05.dat", "milliseconds")),
    ("readers", lambda b: read_hsva(b["hsva_still"]), ValueError, "hsva_still_Z_10_05.dat"),
    ("readers", lambda b: read_hsva(b["marin_as_hsva"]), ValueError, "HSVA_CPMC_KVLCC2_Z_20_20.dat"),
    ("readers", lambda b: read_marin(b["marin_xy"]), ValueError, ("marin_xy_zz_20_m.dat", "x0")),
    ("readers", lambda b: read_marin(b["hsva_as_marin"]), ValueError, ("MARIN_FREE_KVLCC2_zz_20_m.dat", "line")),
    ("readers", lambda b: read_run(b["hsva_as_marin"]), ValueError, ("MARIN_FREE_KVLCC2_zz_20_m.dat", "HSVA")),
    ("readers", lambda b: read_run_for("zz_20", 7.0, [b["hsva_as_marin"].parent]), ValueError, "HSVA"),
    ("readers", lambda b: mmg.turning_indices(_traj().isel(time=[0, 0, 1])), ValueError, ("time", "increase")),
    ("plans", lambda b: read_plan(b["plan_beta95"], _ship()), ValueError, ("plan_beta95.csv", "row", "beta_deg")),
    ("plans", lambda b: read_plan(b["plan_j5"], _ship()), ValueError, ("plan_j5.csv", "row", "J_P")),
    ("plans", lambda b: read_plan(b["plan_empty"], _ship()), ValueError, ("plan_empty.csv", "no conditions")),
    ("plans", lambda b: virtual_captive_test(_ship(), read_plan("paper", _ship()).assign(n_P_rps=-5.0)), ValueError,
     "n_P_rps"),
    ("plans", lambda b: write_plan(read_plan("paper", _ship()).iloc[:0], b["tmp"] / "empty-plan.csv"), ValueError,
     "no conditions"),
    ("plans", lambda b: parse_targets("advance_lpp=0.1,advance_lpp=0.2"), ValueError, ("advance_lpp", "twice")),
]


@pytest.mark.parametrize("kind, call, exception, mention", INPUT_API_CASES,
                         ids=[f"{k}-api-{i}" for i, (k, *_) in enumerate(INPUT_API_CASES)])
def test_input_api_bad_input_raises_with_one_line(bad, kind, call, exception, mention):
    with pytest.raises(exception) as info:
        call(bad)
    message = str(info.value)
    assert "\n" not in message, message
    for text in _texts(mention):
        assert text in message, message


def test_input_runs_in_other_encodings_read_as_the_original(bad):
    """An HSVA file re-encoded as UTF-8 or UTF-16, a MARIN or CSV run as UTF-16: the same run, its encoding named."""
    from mmg.io.data_paths import hsva_run_path

    pairs = [("csv_utf16", bad["zz_csv"], "UTF-16")]
    if "hsva_utf8" in bad:
        pairs += [("hsva_utf8", hsva_run_path("hsva_10_05"), "UTF-8"), ("hsva_utf16", hsva_run_path("hsva_10_05"),
                                                                        "UTF-16"), ("marin_utf16", "zz_20", "UTF-16")]
    for key, original, encoding in pairs:
        run, reference = read_run(bad[key]), read_run(original)
        assert run.attrs["encoding"] == encoding
        np.testing.assert_array_equal(run["psi"].values, reference["psi"].values)
        np.testing.assert_array_equal(zigzag_indices(run).overshoot_deg.values, zigzag_indices(reference).overshoot_deg.values)


@pytest.mark.slow
def test_input_the_measured_runs_pass_the_sanity_checks_without_a_word():
    """The 13 MARIN and HSVA runs agree with themselves (within 3 %) and their names: no error, no warning."""
    from mmg.io.data_paths import HSVA_RUNS, MARIN_RUNS, run_path

    if not all(run_path(n).is_file() for n in MARIN_RUNS + HSVA_RUNS):
        pytest.skip("needs the measured data (MARIN and HSVA runs)")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        for name in MARIN_RUNS + HSVA_RUNS:
            assert read_run(name).attrs["source"].endswith(".dat")


def test_input_a_zigzag_completes_the_overshoots_asked_and_a_spiral_its_largest_rudder():
    """Formerly capped: 14 overshoots ended at 11 (60 ship lengths), --max-rudder 25 started at 20."""
    traj = simulate(_ship(), manoeuvre=ZigZag(20.0, 20.0, overshoots=14))
    assert bool(traj["finished"].values[0]) and np.isfinite(zigzag_indices(traj).overshoot_deg.values[0]).sum() == 14
    assert ZigZag(20.0).prepared(7.0, 1.179).time_limit() == pytest.approx(60 * 7.0 / 1.179)  # the default's, kept
    assert build("spiral", max_rudder=25.0).rudders_deg[:3] == (25.0, 20.0, 15.0)
    assert build("spiral").rudders_deg[:13] == (20, 15, 10, 5, 3, 1, 0, -1, -3, -5, -10, -15, -20)


def test_input_json_is_null_where_a_number_is_not_finite(bad, capsys):
    import json

    from reports.cli.printing import json_text

    text = json_text({"a": math.nan, "b": [math.inf, 1.0], "c": np.float64("nan"), "d": np.array([1.0, np.nan])})
    assert json.loads(text) == {"a": None, "b": [None, 1.0], "c": None, "d": [1.0, None]}
    assert main(["indices", str(bad["turn_150"]), "--json"]) == 0  # a turn to 150 deg: no tactical diameter
    assert json.loads(capsys.readouterr().out)["indices"]["tactical_diameter_lpp"] is None
    cli = Path(__file__).resolve().parents[2] / "reports" / "cli"
    assert [p.name for p in cli.glob("*.py") if "json.dumps" in p.read_text() and p.name != "printing.py"] == []


def test_input_bad_plans_and_priors_fail_naming_the_input_not_the_output_and_leave_nothing(bad, capsys):
    out = {"toml": bad["tmp"] / "never.toml", "csv": bad["tmp"] / "never.csv", "plan": bad["tmp"] / "never-plan.csv"}
    for case, named in ((CAL + ("--prior", "{prior_negative}", "--out", str(out["toml"])), "prior_negative.toml"),
                        (("captive", "virtual", "--out", str(out["csv"]), "--plan", "{plan_empty}"), "plan_empty.csv"),
                        (("captive", "virtual", "--out", str(out["csv"]), "--plan", "{plan_np_neg}"), "plan_np_neg.csv"),
                        (DESIGN + ("--plan", "{plan_np_neg}", "--out", str(out["plan"])), "plan_np_neg.csv")):
        assert main(_bad_argv(case, bad)) == 2
        line = capsys.readouterr().err.strip().splitlines()[-1]
        assert named in line and "never" not in line, line
    assert not any(path.exists() for path in out.values())


@pytest.mark.slow
def test_input_calibrate_flags_a_predicted_run_it_fitted_and_prints_json_with_nulls(capsys):
    """``--fit tc_35 --predict tc_35,zz_20 --json``: a warning; tc_35's rows held_out false and out of the summary,
    which then has no turn, so its band width in Lpp is null (was NaN and an error)."""
    import json

    from mmg.io.data_paths import run_path

    if not (run_path("tc_35").is_file() and run_path("zz_20").is_file()):
        pytest.skip("needs the MARIN runs")
    assert main(["calibrate", "--fit", "tc_35", "--predict", "tc_35,zz_20", "--samples", "4", "--json"]) == 0
    out, err = capsys.readouterr()
    assert "tc_35 in both --fit and --predict" in err
    report = json.loads(out)
    assert {(r["run"], r["held_out"]) for r in report["predicted"]} == {("tc_35", False), ("zz_20", True)}
    assert report["summary_predicted"]["median_band_width_lpp"] is None


def test_input_the_table_covers_every_class_with_150_cases():
    cases = INPUT_CASES + INPUT_WARNINGS + INPUT_API_CASES
    counts = {kind: sum(case[0] == kind for case in cases) for kind in ("calibrate", "readers", "plans", "options")}
    assert len(cases) >= 150 and min(counts.values()) >= 20, counts


def test_a_failing_plot_takes_the_trajectory_file_with_it(tmp_path, capsys, monkeypatch):
    import reports.manoeuvre_plots

    def broken(traj, path):
        raise RuntimeError("the figure could not be drawn")

    monkeypatch.setattr(reports.manoeuvre_plots, "plot_trajectory", broken)
    out = tmp_path / "run.nc"
    assert main(["simulate", "turning", "--until-heading", "90", "--out", str(out), "--plot", str(tmp_path / "t.png")]) == 2
    assert "the figure could not be drawn" in capsys.readouterr().err
    assert sorted(p.name for p in tmp_path.iterdir()) == []


# --- campaigns and long runs: statements with too little data behind them, resources, workers, full disks -------
# (issue 23, items 2, 4, 6, 10; the faults themselves are in tests/uq/test_campaign_faults.py)

from uq.campaign.estimate import Estimate  # noqa: E402 (this block's own imports, kept with it)
from uq.campaign.streaming import StreamSeries  # noqa: E402

CAMPAIGN_CLI_CASES = [
    (MC + ("--max-failed", "2"), "--max-failed"),
    (MC + ("--max-failed", "-0.5"), "--max-failed"),
    (MC + ("--max-failed", "nan"), "--max-failed"),
    (MC[:4] + ("1000000000",) + MC[5:], "of memory"),
    (SOBOL[:4] + ("1073741824",) + SOBOL[5:], "of memory"),
    (("simulate", "williamson", "--lengths-after", "1e12"), "of memory"),
    (("simulate", "spiral", "--hold-lengths", "1e9", "--max-hold-lengths", "1e9"), "of memory"),
]


@pytest.mark.parametrize("case, mention", CAMPAIGN_CLI_CASES, ids=[" ".join(c[0])[:60] for c in CAMPAIGN_CLI_CASES])
def test_campaign_cli_bad_input_is_one_line_exit_2_naming_the_culprit(files, capsys, case, mention):
    code = main(_argv(case, files))
    err = capsys.readouterr().err
    lines = [line for line in err.splitlines() if not line.startswith(("mmguq: warning:", "simulate: "))]
    assert code == 2, (code, err)
    assert len(lines) == 1 and lines[0].startswith("mmguq: error: ") and mention in lines[0], err
    assert "--force" in lines[0] or "memory" not in mention
    left = [p for p in files["tmp"].rglob("*") if ".tmp-" in p.name or p.name.endswith(".parts")]
    assert left == []


def test_a_long_run_prints_its_estimate_before_it_starts(files, capsys):
    assert main(["simulate", "spiral", "--hold-lengths", "1e9", "--max-hold-lengths", "1e9"]) == 2
    err = capsys.readouterr().err
    estimate = [line for line in err.splitlines() if line.startswith("simulate: ")]
    assert len(estimate) == 1 and "steps of" in estimate[0] and "of memory" in estimate[0], err


CAMPAIGN_WARNING_CASES = [
    (MC[:6] + ("1000",) + MC[7:], "cores"),
]


@pytest.mark.slow  # a pool of every core, each loading the simulator
@pytest.mark.parametrize("case, mention", CAMPAIGN_WARNING_CASES, ids=[" ".join(c[0])[:60] for c in CAMPAIGN_WARNING_CASES])
def test_campaign_implausible_input_warns_saying_why(files, capsys, case, mention):
    assert main(_argv(case, files)) == 0
    warned = [line for line in capsys.readouterr().err.splitlines() if line.startswith("mmguq: warning:")]
    assert any(mention in line for line in warned), warned


def test_fewer_samples_than_a_95_percent_interval_needs_print_their_range_and_say_so(files, capsys):
    assert main(["montecarlo", "--spread", "5%", "--n", "2", "--workers", "1", "--no-progress",
                 "--out", str(files["tmp"] / "mc2.nc")]) == 0
    lines = capsys.readouterr().out.splitlines()[1:]
    assert len(lines) == 7 and all("range [" in line and "2 samples: fewer than 40, no 95 % interval" in line
                                   for line in lines), lines
    assert "tactical_diameter_lpp [Lpp]" in "\n".join(lines)


def _no_space(*args, **kwargs):
    import errno

    raise OSError(errno.ENOSPC, "No space left on device")


def _hdf_error_on_a_full_disk(monkeypatch):
    """netCDF4 on a full disk: "NetCDF: HDF error", with no free space left."""
    import shutil
    from collections import namedtuple

    def hdf_error(*args, **kwargs):
        raise RuntimeError("NetCDF: HDF error")

    monkeypatch.setattr("xarray.Dataset.to_netcdf", hdf_error)
    usage = shutil.disk_usage
    monkeypatch.setattr(shutil, "disk_usage", lambda path: namedtuple("Usage", "total used free")(
        usage(path).total, usage(path).total, 0))


@pytest.mark.parametrize("fault", ["errno", "hdf"])
def test_a_full_disk_is_said_naming_the_file(files, capsys, monkeypatch, fault):
    if fault == "errno":
        monkeypatch.setattr("xarray.Dataset.to_netcdf", _no_space)
    else:
        _hdf_error_on_a_full_disk(monkeypatch)
    out = files["tmp"] / "full" / "run.nc"
    assert main(["simulate", "turning", "--until-heading", "90", "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [f"mmguq: error: no space left on device writing {out}"], err
    if fault == "hdf":
        return
    mc_out, work = files["tmp"] / "full" / "mc.nc", files["tmp"] / "full" / "work"
    assert main(["montecarlo", "--spread", "5%", "--n", "4", "--workers", "1", "--no-progress", "--workdir", str(work),
                 "--out", str(mc_out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("mmguq: error: no space left on device writing ") and str(work) in err[0], err
    assert not out.exists() and not mc_out.exists() and not list(files["tmp"].rglob("*.tmp-*"))


def _linear_montecarlo(n, max_failed=0.01):
    from uq.analytic import Linear
    from uq.montecarlo import montecarlo_campaign
    from uq.space.parameter_space import ParameterSpace

    space = ParameterSpace.from_spread(Coefficients(("p", "q"), np.array([1.0, 2.0])), 0.2)
    return montecarlo_campaign(Linear(("p", "q"), (1.0, 1.0)), space, n, 1, max_failed=max_failed,
                               options=CampaignOptions(executor="serial", progress=None))


def _estimate(tmp):
    return Estimate("a campaign", 10, 1, 1.0, 1.0, {tmp: 1e18}, 64)


CAMPAIGN_API_CASES = [
    (lambda f: CampaignOptions(workers=0), ValueError, "workers"),
    (lambda f: CampaignOptions(workers=-1), ValueError, "workers"),
    (lambda f: CampaignOptions(workers=2.5), ValueError, "workers"),
    (lambda f: CampaignOptions(chunk_size=1.5), ValueError, "chunk size"),
    (lambda f: CampaignOptions(chunk_size="big"), ValueError, "chunk size"),
    (lambda f: CampaignOptions(worker_timeout=0), ValueError, "worker_timeout"),
    (lambda f: CampaignOptions(executor="cluster"), ValueError, "executor"),
    (lambda f: _linear_montecarlo(100, max_failed=2), ValueError, "max_failed"),
    (lambda f: _linear_montecarlo(10**10), RuntimeError, "of memory"),
    (lambda f: _estimate(f["tmp"]).check(), RuntimeError, "on disk"),
    (lambda f: StreamSeries(10, keep=-1), ValueError, "keep"),
]


@pytest.mark.parametrize("call, exception, mention", CAMPAIGN_API_CASES, ids=[f"campaign-api-{i}" for i in range(len(CAMPAIGN_API_CASES))])
def test_campaign_api_bad_input_raises_the_documented_exception(files, call, exception, mention):
    with pytest.raises(exception) as info:
        call(files)
    message = str(info.value)
    assert mention in message and "\n" not in message, message


def test_more_workers_than_cores_are_capped_with_a_warning():
    from uq.campaign.executors import Executor
    from uq.campaign.workers import available_cores

    with pytest.warns(UserWarning, match=f"workers=1000 is more than the {available_cores()} cores"):
        with Executor("local", workers=1000) as ex:
            assert ex.workers == available_cores()
