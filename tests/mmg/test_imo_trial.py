"""The IMO trial (mmg/simulation/imo_trial.py): every run the criteria need, both sides, the verdict on the worse side,
and a manoeuvre class with IMO tests of its own joining it through the registry alone."""

from dataclasses import dataclass

import numpy as np
import pytest

import mmg
from mmg.manoeuvres.base import REGISTERED
from mmg.manoeuvres.dispatch import indices
from mmg.simulation.imo_trial import imo_runs, imo_trial

NUMPY = mmg.Execution("numpy")


@pytest.fixture(scope="module")
def trial(l7):
    return imo_trial(l7, execution=NUMPY)


def test_the_trial_runs_every_manoeuvre_to_both_sides(trial):
    assert list(trial.runs) == ["turning_35_starboard", "turning_35_port", "zigzag_10_starboard", "zigzag_10_port",
                                "zigzag_20_starboard", "zigzag_20_port", "stopping_0"]
    assert trial.sides["zigzag_10_port"] == "port" and trial.runs["zigzag_10_port"].attrs["first_rudder"] == "port"


def test_each_criterion_is_the_worse_of_the_two_sides_simulated_alone(l7, trial):
    """The values the verdict uses are the larger of each side's run simulated on its own: KVLCC2's 20/20 first
    overshoot is 10.5 deg with the first rudder to starboard and 13.6 deg to port (validation.md used only the first)."""
    criteria = trial.criteria().set_index("criterion")
    alone = {first: indices(mmg.simulate(l7, None, mmg.ZigZag(20, 20, first), execution=NUMPY)) for first in ("starboard", "port")}
    first_overshoots = {s: float(ix["overshoot_deg"].sel(overshoot=1)[0]) for s, ix in alone.items()}
    assert first_overshoots["port"] > first_overshoots["starboard"] + 2.0
    row = criteria.loc["zigzag_20_first_overshoot"]
    assert row["value"] == pytest.approx(first_overshoots["port"], abs=1e-12) and row["side"] == "port"
    assert row["value_starboard"] == pytest.approx(first_overshoots["starboard"], abs=1e-12)
    turns = {s: indices(mmg.simulate(l7, None, mmg.Turning(r, until_heading_deg=360.0), execution=NUMPY))
             for s, r in (("starboard", 35.0), ("port", -35.0))}
    advance = max(float(t["advance_lpp"][0]) for t in turns.values())
    assert criteria.loc["advance", "value"] == pytest.approx(advance, abs=1e-12)
    stop = indices(mmg.simulate(l7, None, mmg.Stopping(), execution=NUMPY))  # the crash stop, rudder amidships
    assert criteria.loc["stopping_track_reach", "value"] == pytest.approx(float(stop["track_reach_lpp"][0]), abs=1e-12)
    verdict = trial.verdict()  # all seven criteria assessed, each within its limit
    assert verdict["n_assessed"] == 7 and verdict["not_assessed"] == []
    assert verdict["passed"] is True and verdict["sides"]["port"]["n_assessed"] == 7


def test_a_new_manoeuvre_class_with_imo_tests_joins_the_trial(l7):
    """A registered class that defines ``imo_tests`` is run (its default manoeuvre, for both sides) with no edit of
    the trial or the command: here a stand-in for a turn of 30 deg that fills the turning criteria."""

    @dataclass
    class ProbeTurn(mmg.Turning):
        rudder_deg: float = 30.0
        until_heading_deg: float = 200.0
        key = "probe_turn"

        @classmethod
        def imo_tests(cls, found):
            return {"turning": found}

    try:
        assert [type(m) for m in imo_runs()][-1] is ProbeTurn
        found = imo_trial(l7, execution=NUMPY)
        assert "probe_turn_30_starboard" in found.runs and found.sides["probe_turn_30_starboard"] == "starboard"
    finally:
        REGISTERED.pop("probe_turn", None)
    assert not any(type(m).__name__ == "ProbeTurn" for m in imo_runs())
    assert np.isfinite(found.criteria().set_index("criterion").loc["advance", "value"])


def test_a_manoeuvre_takes_its_own_coefficients(l7):
    """``by_manoeuvre``: the turning runs with the set given for them (a calibrated file's turning set), every other
    run with the ship's: each run as a trial run wholly with that set."""
    other = l7.coefficients.replace(N_r=l7.coefficients.to_dict()["N_r"] * 1.2)
    mixed = imo_trial(l7, by_manoeuvre={"turning": other})
    own, turned = imo_trial(l7), imo_trial(l7, other)
    for name, kind in mixed.kinds.items():
        expected = turned if kind.key == "turning" else own
        np.testing.assert_array_equal(mixed.runs[name].psi.values, expected.runs[name].psi.values)
    assert {k.key for k in mixed.kinds.values()} >= {"turning", "zigzag"}
