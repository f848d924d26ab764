"""surrogate: MMG coefficients from captive tests, with their uncertainty.

Three identifiers, one contract (scikit-learn estimators, :mod:`surrogate.base`):
:class:`LeastSquares` (ordinary / weighted, covariance propagated through the regression
sequence), :class:`SVM` (linear-kernel SVR, bootstrap) and :class:`ANN` (MLP ensemble plus a
second least-squares step). ``fit(captive_frame)`` sets ``coefficients_``, ``covariance_``,
``samples_``; ``to_coefficient_set()`` / ``to_ship()`` hand the result to :func:`mmg.simulate`.
:func:`identify` does it in one call, :func:`write_coefficients` writes the TOML file.
"""

from mmg.lazy import lazy_package

_EXPORTS = {
    "ANN": "surrogate.ann",
    "AbsentTestWarning": "surrogate.errors",
    "CaptiveDataError": "surrogate.errors",
    "IdentifiabilityError": "surrogate.errors",
    "read_identification": "surrogate.files",
    "write_coefficients": "surrogate.files",
    "METHODS": "surrogate.identify",
    "CaptiveKFold": "surrogate.identify",
    "identify": "surrogate.identify",
    "tune_svm": "surrogate.identify",
    "LeastSquares": "surrogate.least_squares",
    "IDENTIFIED": "surrogate.stages",
    "SVM": "surrogate.svm",
}

__all__ = [
    "LeastSquares", "SVM", "ANN", "identify", "tune_svm", "CaptiveKFold", "METHODS", "write_coefficients",
    "read_identification", "IDENTIFIED", "CaptiveDataError", "IdentifiabilityError",
    "AbsentTestWarning",
]

lazy_package(__name__, _EXPORTS)
