"""The command line: JSON output carries the indices and the IMO verdict; bad input is one clear line."""

import json

import pytest

from reports.cli.main import main


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_turning_json(capsys, l7):
    code, out, _ = run(capsys, "simulate", "turning", "--ship", "kvlcc2-l7", "--rudder", "35", "--json")
    assert code == 0
    report = json.loads(out)
    from mmg.indices.turning import turning_indices
    from mmg.manoeuvres.turning import Turning
    from mmg.simulation.simulate import simulate

    expected = turning_indices(simulate(l7, manoeuvre=Turning(35.0)))
    for key in ("advance_lpp", "transfer_lpp", "tactical_diameter_lpp", "steady_turning_diameter_lpp", "speed_ratio"):
        assert report["indices"][key] == pytest.approx(float(expected[key][0]), rel=1e-12)
    rows = {c["criterion"]: c for c in report["imo"]["criteria"]}
    assert rows["tactical_diameter"]["limit"] == 5.0 and rows["tactical_diameter"]["passed"] is True
    assert rows["stopping_track_reach"]["passed"] is None


def test_stopping_json_has_the_reaches_and_the_seventh_criterion(capsys, l7):
    code, out, _ = run(capsys, "simulate", "stopping", "--ship", "kvlcc2-l7", "--json")
    assert code == 0
    report = json.loads(out)
    from mmg.indices.stopping import stopping_indices
    from mmg.manoeuvres.stopping import Stopping
    from mmg.simulation.simulate import simulate

    expected = stopping_indices(simulate(l7, manoeuvre=Stopping()))
    for key in ("track_reach_lpp", "head_reach_lpp", "stopping_time_s"):
        assert report["indices"][key] == pytest.approx(float(expected[key][0]), rel=1e-12)
    row = {c["criterion"]: c for c in report["imo"]["criteria"]}["stopping_track_reach"]
    assert row["limit"] == 15.0 and row["passed"] is True


def test_zigzag_json_lists_overshoots(capsys, tmp_path):
    out_file = tmp_path / "zz.nc"
    code, out, _ = run(capsys, "simulate", "zigzag", "--angle", "20", "--first", "port", "--json", "--out", str(out_file))
    assert code == 0 and out_file.exists()
    report = json.loads(out)
    assert len(report["indices"]["overshoots_deg"]) == 3
    assert all(o > 0 for o in report["indices"]["overshoots_deg"])


@pytest.mark.parametrize(
    "argv,message",
    [
        (("simulate", "turning", "--ship", "kvlcc9"), "unknown ship 'kvlcc9'"),
        (("simulate", "turning", "--coefficients", "nonesuch"), "unknown coefficient set 'nonesuch'"),
        (("simulate", "turning", "--rudder", "120"), "rudder angle must be in (-90, 90) deg, got 120"),
        (("simulate", "zigzag", "--angle", "-95"), "rudder angle must be in (-90, 90) deg"),
    ],
)
def test_bad_input_is_one_line(capsys, argv, message):
    code, out, err = run(capsys, *argv)
    assert code == 2 and out == ""
    assert message in err and err.count("\n") == 1


def test_coefficient_file_missing_or_non_finite_value(capsys, tmp_path):
    import mmg

    values = mmg.load_ship().coefficients.to_dict()
    lines = ["[coefficients]"] + [f"{k} = {v!r}" for k, v in values.items() if k != "Y_v"]
    path = tmp_path / "set.toml"
    path.write_text("\n".join(lines) + "\n")
    code, _, err = run(capsys, "simulate", "turning", "--coefficients", str(path))
    assert code == 2 and "missing coefficients Y_v" in err and str(path) in err
    path.write_text("\n".join(lines + ["Y_v = nan"]) + "\n")
    code, _, err = run(capsys, "simulate", "turning", "--coefficients", str(path))
    assert code == 2 and "Y_v must be a finite number" in err


def test_free_running_file_with_wrong_columns(capsys, tmp_path):
    bad = tmp_path / "MARIN_FREE_KVLCC2_tc_35_m.dat"
    bad.write_text("MARIN\nTurning\n\n0.0\t1.0\t2.0\n")
    code, _, err = run(capsys, "indices", str(bad))
    assert code == 2 and str(bad) in err and "11" in err


def test_sobol_and_montecarlo_commands_write_their_results(capsys, tmp_path):
    import xarray as xr

    out = tmp_path / "sobol.nc"
    code, text, _ = run(capsys, "sobol", "--manoeuvre", "turning", "--spread", "10%", "--parameters", "Y_v,N_v,a_H",
                        "--n", "16", "--no-groups", "--no-progress", "--workers", "1", "--out", str(out))
    assert code == 0 and "tactical_diameter_lpp" in text
    ds = xr.open_dataset(out)
    assert sorted(ds.parameter.values.tolist()) == ["N_v", "Y_v", "a_H"]
    assert {"S1", "ST", "S1_conf", "ST_conf"} <= set(ds.data_vars)
    mc = tmp_path / "mc.nc"
    code, text, _ = run(capsys, "montecarlo", "--manoeuvre", "turning", "--spread", "5%", "--n", "48",
                        "--no-progress", "--workers", "1", "--out", str(mc))
    assert code == 0 and "95 % interval [" in text  # 40 valid samples or more (mmg.intervals)
    m = xr.open_dataset(mc).sel(output="tactical_diameter_lpp")
    assert float(m.interval_95_low) < float(m["mean"]) < float(m.interval_95_high) and m.interval_95_kind == "interval"


def test_help_imports_no_heavy_library():
    """`mmguq --help` builds every subcommand's options (the manoeuvre registry included) without importing xarray,
    pandas, scipy, scikit-learn, torch, Numba or matplotlib (each costs a tenth of a second to a second)."""
    import subprocess
    import sys

    heavy = ("xarray", "pandas", "scipy", "sklearn", "torch", "numba", "matplotlib")
    code = ("import sys\nfrom reports.cli.main import main\ntry:\n    main(['--help'])\nexcept SystemExit:\n    pass\n"
            f"print('imported:', ','.join(m for m in {heavy!r} if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.splitlines()[-1] == "imported: ", out.splitlines()[-1]


def test_every_subcommand_s_help_is_formatted():
    """`mmguq CMD --help` for every command and subcommand: argparse formats each option's help with %-formatting,
    so a bare "95 %" in a help text broke `mmguq calibrate --help` (a ValueError instead of the help)."""
    import argparse

    from reports.cli.parser import build_parser

    def walk(parser, path):
        assert parser.format_help().startswith("usage: "), path
        yield path
        for action in parser._actions:
            if isinstance(action, argparse._SubParsersAction):
                for name, sub in action.choices.items():
                    yield from walk(sub, f"{path} {name}")

    commands = list(walk(build_parser(), "mmguq"))
    assert "mmguq calibrate" in commands and len(commands) > 10


def test_identify_asymmetry_writes_the_single_screw_terms_with_their_std(capsys, tmp_path):
    """The virtual tank's Y&Y ship is single-screw symmetric: the identified delta_0, Y'_P0, N'_P0 lie within 3 std
    of 0, and the file carries them with their std (montecarlo --from and sobol --from vary them)."""
    from mmg.io import coeffile

    captive = tmp_path / "c.csv"
    assert run(capsys, "captive", "virtual", "--negative", "computed", "--noise", "2%", "--noise-abs", "1e-4",
               "--seed", "3", "--out", str(captive))[0] == 0
    code, out, err = run(capsys, "identify", str(captive), "--asymmetry", "--json", "--out", str(tmp_path / "a.toml"))
    assert code == 0, err
    coefficients = json.loads(out)["coefficients"]
    for name in ("delta_0", "Y_P0", "N_P0"):
        assert abs(coefficients[name]["value"]) < 3 * coefficients[name]["std"], (name, coefficients[name])
    cf = coeffile.read(tmp_path / "a.toml")
    assert {"delta_0", "Y_P0", "N_P0"} <= set(cf.std) and "delta_0" in cf.covariance[0]
@pytest.mark.parametrize("manoeuvre, rudder", [("stopping", 0.0), ("turning", 35.0), ("williamson", 35.0)])
def test_a_campaign_s_shared_rudder_option_defaults_to_each_manoeuvre_s_own(manoeuvre, rudder):
    """--rudder serves the turn (35 deg), the Williamson turn (35) and the stopping test (amidships): unset, each
    manoeuvre takes its own default (it once ran the stopping study with the rudder held at 35 deg)."""
    from reports.cli.options import manoeuvre_from_args
    from reports.cli.parser import build_parser

    for command in ("sobol", "montecarlo"):
        args = build_parser().parse_args([command, "--manoeuvre", manoeuvre, "--spread", "5%", "--out", "x.nc"])
        assert manoeuvre_from_args(args).rudder_deg == rudder
