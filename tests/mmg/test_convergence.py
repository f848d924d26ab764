"""The default fixed RK4 step against a tight-tolerance adaptive solution (solve_ivp DOP853, rtol 1e-10).

Tolerances from the issue: 1e-3 Lpp on turning indices, 0.05 deg on zig-zag overshoots. The
zig-zag's reversals are located inside the step (the step is finished to the reversal, the rudder
law switched there), so its overshoots converge at RK4's order; these tests are what justify the
defaults ``Turning.default_step`` and ``ZigZag.default_step``.

Measured with this suite's cases (errors against the adaptive solution), per step in Lpp/U0:

- turning 35 deg (advance / transfer / tactical, then steady diameter): 0.4: 1.4e-4, 6.9e-4;
  0.5: 3.7e-4, 6.0e-4; 0.6: 8.6e-4, 1.1e-3 (fails). Over +-10 % coefficient spreads the first
  three reach 3.4e-4 at 0.4 and 7.4e-4 at 0.5: the default is 0.4.
- zig-zag overshoots, nominal: 0.2: 0.0018 deg; 0.3: 0.008; 0.4: 0.027; 0.5: 0.060 (fails).
  Over +-10 % spreads: 0.3: 0.015; 0.4: 0.048: the default is 0.3.
"""

import numpy as np
import pytest

import mmg
from mmg.simulation.adaptive import Adaptive
from mmg.indices.turning import turning_indices
from mmg.indices.zigzag import zigzag_indices
from mmg.simulation.integrate import crossing_time
from mmg.manoeuvres.turning import Turning
from mmg.manoeuvres.zigzag import ZigZag
from mmg.simulation.rk4 import RK4
from mmg.simulation.simulate import simulate

TURNING = ("advance_lpp", "transfer_lpp", "tactical_diameter_lpp", "steady_turning_diameter_lpp")


def spread(ship, n, fraction=0.1, seed=5):
    """``n`` coefficient sets, each value scaled by a seeded uniform factor in 1 +- ``fraction``."""
    base = ship.coefficients
    rng = np.random.default_rng(seed)
    return mmg.Coefficients(base.names, base.repeat(n).values * (1 + fraction * rng.uniform(-1, 1, (n, len(base.names)))))


@pytest.mark.parametrize("rudder", [35.0, -35.0, 10.0])
def test_turning_indices_match_adaptive_solution(l7, rudder):
    ref = turning_indices(simulate(l7, manoeuvre=Turning(rudder), solver=Adaptive()))
    rk4 = turning_indices(simulate(l7, manoeuvre=Turning(rudder)))
    for name in ("advance_lpp", "transfer_lpp", "tactical_diameter_lpp", "steady_turning_diameter_lpp"):
        assert np.isfinite(ref[name].values[0])
        assert abs(float(rk4[name][0] - ref[name][0])) < 1e-3, name


@pytest.mark.parametrize("angle,first", [(20.0, "starboard"), (20.0, "port"), (10.0, "starboard")])
def test_zigzag_overshoots_match_adaptive_solution(l7, angle, first):
    man = ZigZag(angle, angle, first=first)
    ref = zigzag_indices(simulate(l7, manoeuvre=man, solver=Adaptive()))
    rk4 = zigzag_indices(simulate(l7, manoeuvre=man))
    a = ref.overshoot_deg.values[0, :3]
    b = rk4.overshoot_deg.values[0, :3]
    assert np.isfinite(a).all() and np.isfinite(b).all()
    np.testing.assert_allclose(b, a, atol=0.05, rtol=0)


def test_default_steps_are_the_coarse_ones():
    """The defaults these tests justify: at least 0.2 Lpp/U0 for the zig-zag (10x the old 0.02)."""
    assert ZigZag.default_step >= 0.2
    assert Turning.default_step >= 0.4


@pytest.mark.parametrize("step", [0.2, None])
@pytest.mark.parametrize("angle", [20.0, 10.0])
def test_zigzag_over_coefficient_spreads_match_adaptive_solution(l7, angle, step):
    """Over +-10 % spreads of every coefficient (what the Sobol campaigns sample), at 0.2 Lpp/U0 and at the default."""
    coef = spread(l7, 4)
    man = ZigZag(angle, angle)
    unit = l7.particulars.Lpp / l7.particulars.U0
    ref = np.array([zigzag_indices(simulate(l7, coef.select([i]), man, solver=Adaptive())).overshoot_deg.values[0, :3]
                    for i in range(coef.n_samples)])
    solver = RK4(None if step is None else step * unit)
    rk4 = zigzag_indices(simulate(l7, coef, man, solver=solver)).overshoot_deg.values[:, :3]
    assert np.isfinite(ref).all() and np.isfinite(rk4).all()
    np.testing.assert_allclose(rk4, ref, atol=0.05, rtol=0)


def test_turning_over_coefficient_spreads_match_adaptive_solution(l7):
    coef = spread(l7, 4)
    man = Turning(35.0, until_heading_deg=360.0)
    rk4 = turning_indices(simulate(l7, coef, man))
    for i in range(coef.n_samples):
        ref = turning_indices(simulate(l7, coef.select([i]), man, solver=Adaptive()))
        for name in TURNING[:3]:
            assert abs(float(rk4[name][i] - ref[name][0])) < 1e-3, (i, name)


def test_reversal_is_bit_identical_alone_and_in_a_batch(l7):
    """The reversal's partial steps are each sample's own arithmetic: one sample alone gives the batch's bits."""
    coef = spread(l7, 6, seed=8)
    man = ZigZag(20.0, 20.0)
    together = simulate(l7, coef, man)
    for i in (0, 4):
        alone = simulate(l7, coef.select([i]), man)
        n = alone.sizes["time"] - 1  # the last point is the lone run's own end
        for name in ("u", "v", "r", "x", "y", "psi", "delta"):
            np.testing.assert_array_equal(together[name].values[i, :n], alone[name].values[0, :n], err_msg=name)


def test_crossing_time_on_a_cubic_is_exact():
    """g(t) = (t - 0.3)(t^2 + 1) on [0, 1]: cubic, so its Hermite interpolant is g and the root is 0.3;
    a straight line through the end values misses it."""
    def g(t):
        return (t - 0.3) * (t * t + 1.0)

    def slope(t):
        return 3 * t * t - 0.6 * t + 1.0

    t0, dt = np.array([0.0, 2.0]), 1.0  # the second: the same cubic shifted to [2, 3]
    ends = (g(0.0), g(1.0), slope(0.0), slope(1.0))
    root = crossing_time(t0, dt, *(np.full(2, e) for e in ends))
    np.testing.assert_allclose(root, t0 + 0.3, rtol=0, atol=1e-14)
    linear = crossing_time(t0, dt, np.full(2, ends[0]), np.full(2, ends[1]))
    assert abs(linear[0] - 0.3) > 0.05


def test_compiled_event_root_is_the_array_iteration_to_the_last_bit():
    """The events' root (mmg.simulation.integrate.hermite_root, compiled by Numba) against the same iteration as numpy
    array operations: every bit equal over brackets spanning ten decades, NaN slopes (bisection only) and a flat
    bracket (g0 == g1)."""
    pytest.importorskip("numba")
    from mmg.simulation import integrate

    assert integrate.compiled_root() is not None
    rng = np.random.default_rng(7)
    for trial in range(300):
        n = int(rng.integers(1, 200))
        g0 = -rng.exponential(1.0, n) * 10.0 ** rng.uniform(-8, 2, n)
        g1 = rng.exponential(1.0, n) * 10.0 ** rng.uniform(-8, 2, n)
        d0 = rng.normal(0.0, 3.0, n) * 10.0 ** rng.uniform(-8, 2, n)
        d1 = rng.normal(0.0, 3.0, n) * 10.0 ** rng.uniform(-8, 2, n)
        if trial % 7 == 0:
            d1[: n // 3] = np.nan
        if trial % 11 == 0:
            g1[: n // 4] = g0[: n // 4]
        with np.errstate(all="ignore"):
            start = np.clip(np.where(g1 != g0, g0 / (g0 - g1), 1.0), 0.0, 1.0)
            reference = integrate._hermite_root(g0, g1, d0, d1, start)
        np.testing.assert_array_equal(integrate.hermite_root(g0, g1, d0, d1, start), reference)


def test_series_at_the_default_step_match_adaptive_solution(l7):
    """The campaigns' time series (heading, yaw rate on a grid) from the coarse default step: cubic
    Hermite between saved points with dpsi/dt = r and dr/dt from the model, within 0.05 deg / 0.05 deg/s."""
    from uq.outputs import ManoeuvreModel, interpolate_series

    man = ZigZag(20.0, 20.0)
    unit = l7.particulars.Lpp / l7.particulars.U0
    ref = simulate(l7, manoeuvre=man, solver=Adaptive(), save_interval=0.01 * unit)
    grid = np.linspace(0.0, 0.95 * float(ref.time[-1]), 121)[1:]
    model = ManoeuvreModel(l7, man, outputs=(), series=("psi_deg", "r_deg_s"), time=tuple(grid))
    got = model(l7.coefficients)
    for name in ("psi_deg", "r_deg_s"):
        np.testing.assert_allclose(got[name].values[0], interpolate_series(ref, name, grid)[0], rtol=0, atol=0.05,
                                   err_msg=name)


def test_trial_zigzag_with_a_reversal_delay_matches_adaptive_solution(l7):
    """A reversal with a yaw-rate lead (mmg.manoeuvres.procedure.TrialZigZag: its event has a term the slope leaves
    out) is still located to RK4's accuracy: the partial step's own event corrects the crossing."""
    from mmg.manoeuvres.procedure import TrialZigZag

    man = TrialZigZag(20.0, 20.0, heading_offset_deg=-1.0, reversal_delay_s=0.28)
    ref = zigzag_indices(simulate(l7, manoeuvre=man, solver=Adaptive())).overshoot_deg.values[0, :3]
    rk4 = zigzag_indices(simulate(l7, manoeuvre=man)).overshoot_deg.values[0, :3]
    assert np.isfinite(ref).all() and np.isfinite(rk4).all()
    np.testing.assert_allclose(rk4, ref, atol=0.05, rtol=0)
