"""A captive prior truncated to the plausibility ranges, against the truncated normal's closed forms."""

import math

import numpy as np
import pytest

import mmg
from surrogate.calibration.captive_prior import CaptivePrior, plausible_prior


def _prior(mean, cov, names=("x_H", "a_H")):
    base = mmg.load_ship("kvlcc2-l7").coefficients.replace(**dict(zip(names, mean)))
    return CaptivePrior(base, tuple(names), np.asarray(cov, dtype=float), "a test prior")


def test_a_half_normal_has_the_closed_form_moments():
    """N(0, s^2) truncated to [0, inf): mean s sqrt(2 / pi), variance s^2 (1 - 2 / pi)."""
    s = 0.3
    t = _prior([0.0], [[s**2]], names=("a_H",)).truncated({"a_H": (0.0, math.inf)}, "half")
    assert t.mean[0] == pytest.approx(s * math.sqrt(2 / math.pi), rel=1e-12)
    assert t.covariance[0, 0] == pytest.approx(s**2 * (1 - 2 / math.pi), rel=1e-12)
    assert t.label == "a test prior; half"


def test_a_correlated_coefficient_follows_by_its_regression():
    """(x, y) normal with correlation rho, x truncated to [0, inf): E[y] = mu_y + rho s_y / s_x (E[x] - mu_x) and
    Var y = s_y^2 (1 - rho^2) + (rho s_y / s_x)^2 Var x, Cov(x, y) = rho s_y / s_x Var x (y given x is normal with a
    mean linear in x); a coefficient without a range is untouched if uncorrelated."""
    sx, sy, rho = 0.5, 0.2, 0.8
    cov = [[sx**2, rho * sx * sy], [rho * sx * sy, sy**2]]
    t = _prior([0.0, 1.0], cov).truncated({"x_H": (0.0, math.inf), "not_in_the_prior": (0.0, 1.0)}, "x >= 0")
    ex, vx = sx * math.sqrt(2 / math.pi), sx**2 * (1 - 2 / math.pi)
    g = rho * sy / sx
    np.testing.assert_allclose(t.mean, [ex, 1.0 + g * ex], rtol=1e-12)
    np.testing.assert_allclose(t.covariance, [[vx, g * vx], [g * vx, sy**2 * (1 - rho**2) + g**2 * vx]], rtol=1e-12)
    u = _prior([0.0, 1.0], [[sx**2, 0.0], [0.0, sy**2]]).truncated({"x_H": (0.0, math.inf)}, "x >= 0")
    assert u.mean[1] == 1.0 and u.covariance[1, 1] == sy**2


def test_the_hmri_x_h_aft_of_the_stern_is_drawn_inside_the_ship():
    """x'_H = -0.943 +- 0.74 truncated to the aft perpendicular and midship: a truncated normal's mean lies inside
    its range and its std below the range's uniform std (0.5 / sqrt(12))."""
    t = plausible_prior(_prior([-0.943, 0.28], [[0.74**2, 0.0], [0.0, 0.25**2]]))
    assert -0.5 < t.mean[0] < 0.0 and math.sqrt(t.covariance[0, 0]) < 0.5 / math.sqrt(12)
    assert "truncated to the plausible ranges of x_H" in t.label
    with pytest.raises(ValueError, match=r"range of x_H \[0.0, -1.0\]: expected low < high"):
        _prior([0.0, 0.0], np.eye(2)).truncated({"x_H": (0.0, -1.0)}, "bad")
