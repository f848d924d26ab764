"""What one run of the main job computes, and with which budgets: :class:`ReportConfig` and its two presets."""

from __future__ import annotations

from dataclasses import dataclass, field, replace

from mmg.environment import Environment
from mmg.tank.virtual_tank import MeasurementModel
from reports.vocabulary import TURNING_35, ZIGZAG_20
from surrogate.calibration.index_prediction import BAND_SAMPLES
from uq.sobol.failures import DEFAULT_MAX_FAILED

QUICK_PARAMETERS = ("Y_v", "Y_r", "N_v", "N_r", "a_H", "x_H", "t_R", "l_R", "f_alpha", "epsilon",
                    "gamma_R_minus", "gamma_R_plus")
"""The coefficients the quick budget varies: the linear hull derivatives, the rudder's
interaction and inflow coefficients (with the Sakamoto et al. set Y'v, a_H, gamma_R)."""


@dataclass(frozen=True)
class ReportConfig:
    """Budgets and choices of one report run; :meth:`full` and :meth:`quick` are the two presets.

    Sample sizes: ``sobol_n`` base points of the box study (``N (D + 2)`` runs plus the group
    design's ``N (G + 2)``), ``posterior_sobol_n`` of the least-squares posterior study,
    ``mc_n`` Monte Carlo samples per space; ``sobol_parameters`` limits what the box varies
    (None: every coefficient). Identification: ``svm`` and ``ann`` are estimator parameters;
    ``tune_svm`` chooses C and epsilon by cross-validation first. ``model_form``: the bands add each set's
    model form (:mod:`reports.job.model_form`); False leaves it out, and the reports say so.
    ``facility_transfer``: validation.md's fit of HSVA's zig-zags predicting MARIN's runs (one more index fit; the
    full budget only).
    """

    budget: str = "full"
    seed: int = 1
    noise_relative: float = 0.02
    noise_absolute: float = 1e-4
    discrepancy: float = 0.0
    negative: str = "mirrored"
    spread: float = 0.10
    sobol_n: int = 1024
    sobol_parameters: tuple[str, ...] | None = None
    sobol_times: int = 40
    posterior_sobol_n: int = 512
    posterior_manoeuvres: tuple[str, ...] = (TURNING_35, ZIGZAG_20)
    mc_n: int = 2000
    mc_times: int = 200
    svm: dict = field(default_factory=lambda: {"n_bootstrap": 50})
    tune_svm: bool = True
    ann: dict = field(default_factory=dict)
    chunk_size: int = 2048
    max_failed: float = DEFAULT_MAX_FAILED
    top_k: int = 5
    holdout_samples: int = BAND_SAMPLES
    """Posterior draws per band of validation.md's held-out predictions and facility transfer: calibrate's
    (:data:`surrogate.calibration.index_prediction.BAND_SAMPLES`; the quick budget takes 100)."""
    environment: Environment = Environment()
    """The stated environment every campaign and nominal run of the job runs in (default calm deep water)."""
    environment_n: int = 256
    """Monte Carlo samples per depth of the environment report's band of the tactical diameter against h/T."""
    model_form: bool = True
    facility_transfer: bool = True

    @classmethod
    def full(cls, seed: int = 1, **changes) -> "ReportConfig":
        """Every coefficient varied, N = 1024: under 10 minutes on 2 cores."""
        return replace(cls(budget="full", seed=seed), **changes)

    @classmethod
    def quick(cls, seed: int = 1, **changes) -> "ReportConfig":
        """12 coefficients, N = 64, small ensembles: under a minute on 2 cores; for trying the job out, not for conclusions."""
        return replace(cls(
            budget="quick", seed=seed, sobol_n=64, sobol_parameters=QUICK_PARAMETERS, sobol_times=20,
            posterior_sobol_n=32, posterior_manoeuvres=(TURNING_35,), mc_n=128, mc_times=60,
            svm={"C": 1.0, "epsilon": 0.005, "n_bootstrap": 8}, tune_svm=False,
            ann={"n_members": 3, "max_epochs": 15, "grid_points": 11}, chunk_size=512, environment_n=48,
            holdout_samples=100, facility_transfer=False), **changes)

    def measurement(self) -> MeasurementModel:
        return MeasurementModel(relative=self.noise_relative, absolute=self.noise_absolute, discrepancy=self.discrepancy)

    def method_options(self) -> dict[str, dict]:
        """The estimator parameters of each identification method (keyed as :data:`surrogate.identify.METHODS`)."""
        return {"lsq": {}, "svm": {"seed": self.seed, **self.svm}, "ann": {"seed": self.seed, **self.ann}}
