"""The one coefficient-file format (mmg.io.coeffile): every field round-trips, names are checked, and
``montecarlo --from`` samples what identify and calibrate write."""

import math
import tomllib

import numpy as np
import pytest
import xarray as xr

import mmg
from mmg.io import coeffile
from mmg.coefficients import Coefficients
from reports.cli.main import main as cli_main


def _full_file(l7) -> coeffile.CoefficientFile:
    coef = l7.coefficients
    rng = np.random.default_rng(4)
    a = rng.standard_normal((3, 3))
    cov = a @ a.T * 1e-6 + np.eye(3) * 1e-6
    members = Coefficients(("Y_v", "N_r"), np.array([[-0.31, -0.05], [-0.32, -0.048], [-0.30, -0.051]]))
    return coeffile.CoefficientFile(
        coefficients=coef, name="test-set", description='a "quoted" description', ship="kvlcc2-l7",
        sources={"Y_v": "identified by LeastSquares", "N_r": "given"}, status={"Y_v": "identified"},
        std={"Y_v": 0.0058, "N_r": 0.0015}, covariance=(("Y_v", "N_r", "a_H"), cov), ensemble=members,
        bounds=(("t_P",), np.array([0.2]), np.array([0.24])), discrepancy={"overshoot_deg": 1.25},
        extra={"Y_v": {"meaning": "Y'_v"}}, header={"reference_speed_m_s": 1.179},
        tables={"identification": {"method": "lsq", "notes": ["one", "two"], "nested": {"k": 1.5}}})


def test_every_field_round_trips(tmp_path, l7):
    cf = _full_file(l7)
    path = coeffile.write(tmp_path / "set.toml", cf)
    assert [p.name for p in tmp_path.iterdir()] == ["set.toml"]  # no temporary file left
    back = coeffile.read(path)
    np.testing.assert_array_equal(back.coefficients.values, cf.coefficients.values)
    assert back.coefficients.names == cf.coefficients.names
    for attr in ("name", "description", "ship", "system"):
        assert getattr(back, attr) == getattr(cf, attr)
    assert dict(back.sources) == dict(cf.sources) and dict(back.status) == dict(cf.status)
    assert dict(back.std) == dict(cf.std) and dict(back.discrepancy) == dict(cf.discrepancy)
    assert back.covariance[0] == cf.covariance[0]
    np.testing.assert_array_equal(back.covariance[1], cf.covariance[1])
    np.testing.assert_array_equal(back.ensemble.values, cf.ensemble.values)
    assert back.bounds[0] == ("t_P",) and back.bounds[1][0] == 0.2 and back.bounds[2][0] == 0.24
    assert back.extra["Y_v"] == {"meaning": "Y'_v"}
    assert back.header["reference_speed_m_s"] == 1.179
    assert back.tables["identification"] == cf.tables["identification"]
    assert back.uncertainty == "covariance"


def test_shipped_sets_read_through_the_same_module():
    for name in mmg.available_coefficient_sets():
        coef = mmg.load_coefficients(name)
        assert coef.n_samples == 1
    y = mmg.load_coefficients("yasukawa2015").to_dict()
    assert y["N_r"] == -0.049 and y["x_H"] == -0.464  # Y&Y 2015 Table 4 and 3 (REFERENCE.md §2)


def test_unknown_name_is_an_error_with_the_nearest_names(tmp_path):
    path = tmp_path / "typo.toml"
    path.write_text("[coefficients]\nY_v = -0.3\nN_rr = -0.05\n")
    with pytest.raises(coeffile.CoefficientFileError, match=r"typo.toml: unknown coefficient name 'N_rr' \(did you mean [^)]*\bN_r\b"):
        coeffile.read(path)


@pytest.mark.parametrize("text, message", [
    ("[coefficients\nY_v = 1", "not valid TOML"),
    ("name = 'x'\n", "no \\[coefficients\\] table"),
    ("[coefficients]\nY_v = 'a'\n", "Y_v must be a finite number"),
    ("[coefficients]\nY_v = { value = -0.3, std = inf }\n", "Y_v std must be a finite number"),
    ("[coefficients]\nY_v = { value = -0.3, std = -0.1 }\n", "Y_v std must be non-negative \\(or nan: not estimated\\)"),
    ("[coefficients]\nY_v = -0.3\n[covariance]\nnames = ['Y_v']\n", "needs names, matrix"),
    ("[coefficients]\nY_v = -0.3\n[covariance]\nnames = ['Y_v']\nmatrix = [[1.0, 2.0]]\n", "shape"),
])
def test_bad_files_name_the_file_and_the_entry(tmp_path, text, message):
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(ValueError, match=message) as err:
        coeffile.read(path)
    assert "bad.toml" in str(err.value)


def test_binary_file_and_folder(tmp_path):
    path = tmp_path / "binary.toml"
    path.write_bytes(b"\x82\xff\x00\x01")
    with pytest.raises(ValueError, match="binary.toml"):
        coeffile.read(path)
    with pytest.raises(ValueError, match="is a folder"):
        coeffile.read(tmp_path)


def test_non_finite_value_is_not_written(tmp_path, l7):
    cf = _full_file(l7).with_(coefficients=l7.coefficients.replace(Y_v=math.nan))
    with pytest.raises(ValueError, match="Y_v"):
        coeffile.write(tmp_path / "nan.toml", cf)
    assert list(tmp_path.iterdir()) == []


def test_legacy_calibration_posterior_is_read_as_a_covariance(tmp_path):
    """Files written before the posterior went into [covariance] keep working: std x correlation x std."""
    path = tmp_path / "old.toml"
    path.write_text("[coefficients]\nY_v = -0.25\nN_r = -0.05\n[calibration]\nparameters = ['Y_v', 'N_r']\n"
                    "[calibration.posterior_std]\nY_v = 0.02\nN_r = 0.004\n"
                    "[calibration.correlation]\nY_v = [1.0, 0.5]\nN_r = [0.5, 1.0]\n")
    names, cov = coeffile.read(path).covariance
    assert names == ("Y_v", "N_r")
    np.testing.assert_allclose(cov, [[4e-4, 0.5 * 0.02 * 0.004], [0.5 * 0.02 * 0.004, 1.6e-5]], rtol=1e-15)


def test_montecarlo_from_an_identified_and_a_calibrated_file(tmp_path, l7, capsys):
    """The files identify and calibrate write both serve ``montecarlo --from`` (issue 11)."""
    from surrogate import LeastSquares, write_coefficients
    from surrogate.calibration.replay.replay_calibration import write_calibrated_set
    from mmg.tank.virtual_tank import MeasurementModel, virtual_captive_test

    est = LeastSquares().fit(virtual_captive_test(l7, measurement=MeasurementModel(absolute=1e-4), seed=5))
    identified = write_coefficients(est, tmp_path / "lsq.toml")
    assert coeffile.read(identified).ship == "kvlcc2-l7"

    class Posterior:  # the part of a CalibrationResult the writer reads
        parameters = ("Y_v", "N_r")
        mean = np.array([-0.30, -0.052])
        covariance = np.array([[1e-4, -2e-6], [-2e-6, 4e-6]])
        prior_mean = np.array([-0.315, -0.049])
        prior_covariance = np.diag([1e-3, 2.4e-5])
        condition_number = condition_number_regularised = 3.0
        converged = True
        std = __import__("pandas").Series(np.sqrt(np.diag(covariance)), index=list(parameters))
        prior_std = __import__("pandas").Series(np.sqrt(np.diag(prior_covariance)), index=list(parameters))
        correlation = __import__("pandas").DataFrame(
            covariance / np.outer(np.sqrt(np.diag(covariance)), np.sqrt(np.diag(covariance))),
            index=list(parameters), columns=list(parameters))

        def coefficients(self):
            return l7.coefficients.replace(Y_v=-0.30, N_r=-0.052)

    calibrated = write_calibrated_set(tmp_path / "cal.toml", Posterior(), name="cal", description="x",
                                      prior_set="yasukawa2015", fit_runs=["tc_35"], seed=1, ship="kvlcc2-l7")
    doc = tomllib.loads(calibrated.read_text())
    assert doc["covariance"]["names"] == ["Y_v", "N_r"] and doc["ship"] == "kvlcc2-l7"
    for path in (identified, calibrated):
        out = tmp_path / f"mc-{path.stem}.nc"
        code = cli_main(["montecarlo", "--from", str(path), "--manoeuvre", "turning", "--until-heading", "200",
                         "--n", "16", "--chunk-size", "16", "--workers", "1", "--no-progress", "--out", str(out)])
        assert code == 0, capsys.readouterr().err
        ds = xr.open_dataset(out)
        assert ds.sizes["sample"] == 16 and np.isfinite(ds["tactical_diameter_lpp"]).all()
    # the calibrated file's samples are the posterior: their spread of Y_v is the posterior std
    from uq import ParameterSpace

    space = ParameterSpace.from_file(calibrated, base=l7.coefficients)
    draws = space.sample(4000, seed=2).column("Y_v")
    assert draws.std() == pytest.approx(0.01, rel=0.05) and draws.mean() == pytest.approx(-0.30, abs=0.001)


def _set_file(l7, **turning) -> coeffile.CoefficientFile:
    """A calibrated-like file with a turning set: its own Y_v, N_r, covariance and discrepancy."""
    cov = np.diag([1e-4, 4e-6])
    entry = {"manoeuvres": ["turning"], "description": "the turns' own set",
             "coefficients": {"Y_v": -0.33, "N_r": -0.051},
             "covariance": {"names": ["Y_v", "N_r"], "matrix": (0.5 * cov).tolist()},
             "discrepancy": {"tactical_diameter": 0.09},
             "calibration": {"discrepancy_dof": {"tactical_diameter": 4.0}}, **turning}
    return coeffile.CoefficientFile(l7.coefficients, name="cal", ship="kvlcc2-l7", covariance=(("Y_v", "N_r"), cov),
                                    discrepancy={"os1": 1.0, "tactical_diameter": 0.2},
                                    tables={"calibration": {"discrepancy_dof": {"os1": 6.0, "tactical_diameter": 5.0},
                                                            "seed": 3},
                                            coeffile.MANOEUVRE_SETS: {"turning": entry}})


def test_a_manoeuvre_takes_the_set_that_names_it(tmp_path, l7):
    """[manoeuvre_sets.turning]: a turning circle takes its values over the main ones and its own covariance,
    discrepancy and dof; the calibration entries it lacks are the main set's; every other manoeuvre (and none)
    takes the main set; the sets survive a round trip."""
    path = coeffile.write(tmp_path / "cal.toml", _set_file(l7))
    cf = coeffile.read(path)
    assert cf.manoeuvre_set("turning") == "turning" and cf.manoeuvre_set("zigzag") is None
    assert cf.for_manoeuvre("zigzag") is cf and cf.for_manoeuvre(None) is cf
    turn = cf.for_manoeuvre("turning", str(path))
    values = turn.values
    assert values["Y_v"] == -0.33 and values["N_r"] == -0.051
    assert {n: v for n, v in values.items() if n not in ("Y_v", "N_r")} == {
        n: v for n, v in l7.coefficients.to_dict().items() if n not in ("Y_v", "N_r")}
    np.testing.assert_array_equal(turn.covariance[1], 0.5 * cf.covariance[1])
    assert dict(turn.discrepancy) == {"tactical_diameter": 0.09}
    assert turn.tables["calibration"] == {"discrepancy_dof": {"tactical_diameter": 4.0}, "seed": 3}
    assert coeffile.MANOEUVRE_SETS not in turn.tables and turn.name == "cal [manoeuvre_sets.turning]"


@pytest.mark.parametrize("turning, message", [
    ({"manoeuvres": []}, r"\[manoeuvre_sets.turning\] needs manoeuvres = \[manoeuvre keys"),
    ({"colour": "red"}, "unknown: colour"),
    ({"coefficients": {"Y_vv": 0.1}}, r"manoeuvre_sets.turning\]: unknown coefficient name 'Y_vv'"),
    ({"covariance": {"names": ["Y_v", "N_r"], "matrix": [[1e-4, 0.0], [1.0, 4e-6]]}}, "not symmetric"),
])
def test_a_bad_manoeuvre_set_names_the_file_and_the_set(tmp_path, l7, turning, message):
    path = tmp_path / "cal.toml"
    path.write_text(coeffile.dumps(_set_file(l7, **turning)))
    with pytest.raises(coeffile.CoefficientFileError, match=f"{path}.*{message}"):
        coeffile.read(path)


def test_a_manoeuvre_in_two_sets_is_refused(tmp_path, l7):
    cf = _set_file(l7)
    sets = cf.tables[coeffile.MANOEUVRE_SETS]
    two = cf.with_(tables={**cf.tables, coeffile.MANOEUVRE_SETS: {**sets, "other": {"manoeuvres": ["turning"]}}})
    path = tmp_path / "cal.toml"
    path.write_text(coeffile.dumps(two))
    with pytest.raises(coeffile.CoefficientFileError, match="names the manoeuvre 'turning' in two sets"):
        coeffile.read(path)


def test_a_turning_space_from_the_file_is_the_turning_set(tmp_path, l7):
    """``--from`` for a turning circle (space_and_model_form with its key): the base at the turning set's values,
    its model form from the set's discrepancy and dof, named after the set; a zig-zag's from the main set."""
    from uq.space.options import space_and_model_form

    path = coeffile.write(tmp_path / "cal.toml", _set_file(l7))
    outputs = ("tactical_diameter_lpp", "overshoot_1_deg")
    space, form = space_and_model_form(l7.coefficients, outputs, path=path, manoeuvre="turning")
    assert space.base.to_dict()["Y_v"] == -0.33 and space.base.to_dict()["N_r"] == -0.051
    term = form.term("tactical_diameter_lpp")
    assert (term.std, term.dof) == (0.09, 4.0) and "cal.toml [manoeuvre_sets.turning]" in term.source
    assert form.term("overshoot_1_deg") is None
    main_space, main_form = space_and_model_form(l7.coefficients, outputs, path=path, manoeuvre="zigzag")
    assert main_space.base.to_dict()["Y_v"] == l7.coefficients.to_dict()["Y_v"]
    assert (main_form.term("tactical_diameter_lpp").std, main_form.term("overshoot_1_deg").std) == (0.2, 1.0)


def test_simulate_and_from_file_take_the_turning_set(tmp_path, l7, capsys):
    """``mmguq simulate turning --coefficients cal.toml`` runs the turning set (and says so), a zig-zag the main set;
    ``ParameterSpace.from_file(..., manoeuvre="turning")`` is the turning set's own space."""
    import json

    from uq import ParameterSpace

    path = coeffile.write(tmp_path / "cal.toml", _set_file(l7))
    assert cli_main(["simulate", "turning", "--coefficients", str(path), "--json"]) == 0
    out, err = capsys.readouterr()
    assert json.loads(out)["coefficients"] == f"{path} [manoeuvre_sets.turning]"
    assert "the turning manoeuvre takes" in err and "(the turns' own set)" in err
    assert cli_main(["simulate", "zigzag", "--coefficients", str(path), "--json"]) == 0
    out, err = capsys.readouterr()
    assert json.loads(out)["coefficients"] == str(path) and "manoeuvre_sets" not in err
    space = ParameterSpace.from_file(path, base=l7.coefficients, manoeuvre="turning")
    assert space.base.to_dict()["Y_v"] == -0.33 and "cal.toml [manoeuvre_sets.turning]" in space.description
    np.testing.assert_allclose(np.diag(space.distributions[0].covariance()), [0.5e-4, 2e-6])
    main_space = ParameterSpace.from_file(path, base=l7.coefficients)
    assert main_space.base.to_dict()["Y_v"] == l7.coefficients.to_dict()["Y_v"]
