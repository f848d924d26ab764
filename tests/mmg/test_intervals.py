"""The one 95 % interval rule (mmg.intervals): an interval from 40 valid samples on, the samples' range below."""

import numpy as np
import pytest

from mmg.intervals import MIN_SAMPLES_95, min_samples, mixture_interval, percentile_interval


def test_forty_samples_is_the_least_for_a_95_percent_interval():
    # one sample beyond each 2.5 % tail: 0.025 n >= 1
    assert MIN_SAMPLES_95 == min_samples(0.95) == 40
    assert min_samples(0.90) == 20 and min_samples(0.99) == 200


def test_percentiles_of_an_evenly_spaced_sample():
    # 41 values 1..41: linear percentiles at positions 0.025 * 40 = 1 and 0.975 * 40 = 39, i.e. the values 2 and 40
    iv = percentile_interval(np.arange(1.0, 42.0))
    assert iv.kind == "interval" and iv.n == 41
    assert (iv.lower, iv.upper) == pytest.approx((2.0, 40.0), abs=1e-12)
    assert iv.describe() == "95 % interval of 41 samples"


def test_fewer_samples_give_their_range_and_say_so():
    iv = percentile_interval([3.0, np.nan, 1.0, 2.0] + [2.5] * 35)  # 38 valid values
    assert iv.kind == "range" and not iv.is_interval and iv.n == 38
    assert (iv.lower, iv.upper) == (1.0, 3.0)
    assert iv.describe() == "range of 38 samples (fewer than 40: no 95 % interval)"


def test_no_valid_sample():
    iv = percentile_interval([np.nan, np.inf])
    assert iv.kind == "none" and iv.n == 0 and np.isnan(iv.lower) and iv.describe() == "no valid sample"


def test_a_level_outside_zero_and_one_is_refused():
    with pytest.raises(ValueError, match="level must lie between 0 and 1"):
        percentile_interval([1.0, 2.0], level=95)


def test_a_mixture_of_one_centre_is_the_scaled_t_interval_itself():
    """Every centre at 3: the interval is 3 -+ 0.5 t_0.975(8) = 3 -+ 1.15300 (t table: 2.306004), and the normal's
    1.959964 without degrees of freedom."""
    iv = mixture_interval(np.full(100, 3.0), 0.5, 8)
    assert iv.kind == "interval" and iv.n == 100
    assert iv.lower == pytest.approx(3 - 0.5 * 2.306004135, abs=1e-8)
    assert iv.upper == pytest.approx(3 + 0.5 * 2.306004135, abs=1e-8)
    normal = mixture_interval(np.full(50, -1.0), 2.0)
    assert (normal.lower, normal.upper) == pytest.approx((-1 - 2 * 1.959963985, -1 + 2 * 1.959963985), abs=1e-8)


def test_a_two_point_mixture_reaches_its_tail_probabilities():
    """Half the centres at -1, half at +1, normal errors of scale 0.5: the ends are where the mixture's distribution
    function, 0.5 (Phi((x + 1) / 0.5) + Phi((x - 1) / 0.5)), is 0.025 and 0.975, and symmetric about 0."""
    from math import erf, sqrt

    def cdf(x):
        return 0.5 * sum(0.5 * (1 + erf((x - m) / (0.5 * sqrt(2)))) for m in (-1.0, 1.0))

    iv = mixture_interval(np.r_[np.full(30, -1.0), np.full(30, 1.0)], 0.5)
    assert cdf(iv.lower) == pytest.approx(0.025, abs=1e-10) and cdf(iv.upper) == pytest.approx(0.975, abs=1e-10)
    assert iv.lower == pytest.approx(-iv.upper, abs=1e-9)


def test_a_mixture_interval_agrees_with_drawing_its_errors():
    """Centres normal (10, 0.2), t errors of scale 0.5 and 4 dof: the ends of 4 x 10^6 drawn sums lie within five of
    their standard errors, sqrt(p (1 - p) / n) / f(q) = 0.0015 here, of the exact ones."""
    rng = np.random.default_rng(7)
    centres = rng.normal(10.0, 0.2, 2000)
    iv = mixture_interval(centres, 0.5, 4)
    drawn = np.repeat(centres, 2000) + 0.5 * rng.standard_t(4, size=centres.size * 2000)
    lower, upper = np.percentile(drawn, [2.5, 97.5])
    assert abs(iv.lower - lower) < 5 * 0.0015 and abs(iv.upper - upper) < 5 * 0.0015


def test_a_mixture_without_scale_or_with_too_few_centres_is_the_percentile_rule():
    """Scale 0: the centres' percentile interval; fewer centres than 40: the range of the draws given, never an
    interval; a negative scale or no degrees of freedom refused."""
    x = np.linspace(0.0, 1.0, 101)
    assert mixture_interval(x, 0.0) == percentile_interval(x)
    few = mixture_interval(x[:10], 0.5, 8, draws=x[:10] + 5.0)
    assert few.kind == "range" and (few.lower, few.upper) == (5.0, 5.09)
    with pytest.raises(ValueError, match="scale"):
        mixture_interval(x, -0.1)
    with pytest.raises(ValueError, match="degrees of freedom"):
        mixture_interval(x, 0.5, 0)
