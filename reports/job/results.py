"""What the main job computed, as the reports read it: one :class:`Identified` per method, and :class:`JobResults`."""

from __future__ import annotations

from dataclasses import dataclass, field

import xarray as xr

import mmg
from mmg.io.marin import MARIN_LPP_FULL_SCALE
from mmg.ship import Ship
from reports.job.config import ReportConfig
from reports.job.inputs import Inputs
from reports.provenance import Provenance


@dataclass
class Identified:
    """One identifier's outcome: the fitted estimator, its fit's CPU time (its thread's: the identifiers run side by
    side), the ship it gives, its uncertainty space."""

    method: str
    estimator: object
    fit_time_s: float
    ship: Ship
    space: object | None
    space_note: str = ""
    warnings: list[str] = field(default_factory=list)


@dataclass
class JobResults:
    """Everything the reports are written from (each number in a report comes from here)."""

    config: ReportConfig
    provenance: Provenance
    inputs: Inputs
    identified: dict[str, Identified]
    box_space: object
    sobol: dict[str, xr.Dataset]
    posterior_sobol: dict[str, xr.Dataset]
    posterior_note: str
    mc_turning: dict[str, xr.Dataset]
    mc_turning_notes: dict[str, str]
    mc_zigzag: dict[tuple[str, str], xr.Dataset]
    sources: list[str]
    nominal: dict[str, xr.Dataset]
    timings: dict[str, float] = field(default_factory=dict)
    holdout: object = None
    """Held-out predictions of the measured free-running runs (:class:`reports.holdout.Holdout`), or None."""
    captive_comparison: object = None
    """The captive prior on every measured run and the facility transfer (:class:`reports.transfer.CaptiveComparison`),
    or None."""
    design: object | None = None
    """The captive-test design study (:class:`reports.captive_design.DesignResult`), or None."""
    posterior_sobol_reversed: dict[str, xr.Dataset] = field(default_factory=dict)
    """The posterior group indices again with the groups' Cholesky order reversed: the order effect beside them."""
    environment: object | None = None
    """The environment study (:class:`reports.environment.EnvironmentResult`): TD against h/T, beam-wind drift."""
    model_forms: dict = field(default_factory=dict)
    """Each identified set's model form (:class:`uq.space.model_form.ModelForm`, :mod:`reports.job.model_form`):
    what its Monte Carlo bands add to the parameter part, by method."""
    imo: object = None
    """Every source's IMO trial, both sides (:class:`mmg.simulation.imo_trial.ImoTrial`; sample k: source k), or None."""

    @property
    def ship(self) -> Ship:
        """The least-squares ship: the centre of the sensitivity box and the zig-zag studies."""
        return self.identified["lsq"].ship

    def nominal_indices(self, key: str) -> xr.Dataset:
        """ITTC indices of every source's own run of a manoeuvre (``source`` labels the samples)."""
        traj = self.nominal[key]
        return mmg.indices(traj).assign_coords(source=("sample", [str(s) for s in traj["source"].values]))

    def marin(self, run: str, model_scale: bool = False) -> xr.Dataset | None:
        """A MARIN run (full scale), or Froude-scaled to the simulated ship's length (``model_scale``)."""
        if run not in self.inputs.marin:
            return None
        if not model_scale:
            return self.inputs.marin[run]
        scale = MARIN_LPP_FULL_SCALE / self.ship.particulars.Lpp
        return mmg.read_marin(self.inputs.marin[run].attrs["source"], model_scale=True, scale=scale)


def without_sobol(results: JobResults) -> JobResults:
    """``results`` without the Sobol studies (identification.md reads the identified sets, their nominal runs and the
    Monte Carlo ones): what the job's second lane is sent."""
    from dataclasses import replace

    return replace(results, sobol={}, posterior_sobol={}, posterior_sobol_reversed={})


def for_validation(results: JobResults) -> JobResults:
    """``results`` with only the campaigns validation.md reads (:func:`reports.validation.index_table`: the
    least-squares Monte Carlo of the 35 deg turn and the 20/20 zig-zag): what the job's second lane is sent
    (:mod:`reports.job.lane`), without the other campaigns' samples (about 70 MB)."""
    from dataclasses import replace

    from reports.vocabulary import ZIGZAG_20

    return replace(without_sobol(results), mc_turning={k: v for k, v in results.mc_turning.items() if k == "lsq"},
                   mc_zigzag={k: v for k, v in results.mc_zigzag.items() if k == (ZIGZAG_20, "lsq")})


def for_design(results: JobResults) -> JobResults:
    """``results`` without its campaigns: what design.md and environment.md read (their studies and the run's
    provenance), as the job's second lane is sent them."""
    from dataclasses import replace

    return replace(without_sobol(results), mc_turning={}, mc_zigzag={})
