"""mmg: the 3-DOF MMG manoeuvring model (Yasukawa & Yoshimura 2015), batched over coefficient samples.

The vocabulary: ``load_ship(name)`` gives a :class:`Ship`; ``simulate(ship, coefficients, manoeuvre, solver=RK4(),
execution=Execution())`` a trajectory (an ``xarray.Dataset`` over ``(sample, time)``; ``solver=Adaptive()``: the
reference); ``indices(trajectory)`` the ITTC indices over ``sample``; ``imo_criteria(...)`` the IMO MSC.137(76) verdict.
"""

from mmg.lazy import lazy_package

_MANOEUVRES = {
    "Straight": "mmg.manoeuvres",
    "Turning": "mmg.manoeuvres",
    "PullOut": "mmg.manoeuvres",
    "ZigZag": "mmg.manoeuvres",
    "Spiral": "mmg.manoeuvres",
    "Williamson": "mmg.williamson",
}
"""The manoeuvre classes (name -> module): :func:`mmg.registry.registry` imports their modules."""

_EXPORTS = {
    **_MANOEUVRES,
    "Coefficients": "mmg.coefficients",
    "PARAMETERS": "mmg.coefficients",
    "Particulars": "mmg.ship",
    "Ship": "mmg.ship",
    "load_ship": "mmg.datasets",
    "load_coefficients": "mmg.datasets",
    "available_ships": "mmg.datasets",
    "available_coefficient_sets": "mmg.datasets",
    "pull_out": "mmg.manoeuvres",
    "simulate": "mmg.simulate",
    "RK4": "mmg.simulate",
    "Execution": "mmg.simulate",
    "Adaptive": "mmg.adaptive",
    "indices": "mmg.indices",
    "turning_indices": "mmg.indices",
    "zigzag_indices": "mmg.indices",
    "spiral_indices": "mmg.indices",
    "pullout_indices": "mmg.indices",
    "imo_criteria": "mmg.imo",
    "imo_verdict_json": "mmg.imo",
    "imo_for_trajectory": "mmg.imo",
    "read_marin": "mmg.freerunning",
    "read_csv_run": "mmg.freerunning",
    "write_csv_run": "mmg.freerunning",
    "read_run": "mmg.freerunning",
    "data_dir": "mmg.data_paths",
    "marin_run_path": "mmg.data_paths",
    "CaptiveDataError": "mmg.captive",
    "read_captive": "mmg.captive",
    "write_captive": "mmg.captive",
    "captive_frame": "mmg.captive",
    "read_hmri": "mmg.hmri",
    "MeasurementModel": "mmg.virtual_tank",
    "paper_plan": "mmg.virtual_tank",
    "virtual_captive_test": "mmg.virtual_tank",
}

__all__ = list(_EXPORTS)
__version__ = "0.1.0"

lazy_package(__name__, _EXPORTS)
