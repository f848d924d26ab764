"""The vectorised Numba kernel (mmg/simulation/numba_block.py) against the C library's functions and the scalar paths."""

import numpy as np
import pytest

import mmg
from mmg.simulation import numba_backend
from mmg.manoeuvres.turning import Turning
from mmg.manoeuvres.zigzag import ZigZag
from mmg.simulation.simulate import Execution, simulate

pytestmark = pytest.mark.skipif(not numba_backend.numba_available(), reason="numba not installed")
STATE = ("u", "v", "r", "x", "y", "psi", "delta")


def _vectorised(fn, n_args):
    """``fn`` in a compiled loop, compiled with the kernel's flags (:data:`mmg.simulation.numba_block.FLAGS`)."""
    import numba

    from mmg.simulation.numba_block import FLAGS

    if n_args == 1:
        def loop(x, _, out):
            for i in range(x.size):
                out[i] = fn(x[i])
    else:
        def loop(y, x, out):
            for i in range(x.size):
                out[i] = fn(y[i], x[i])
    jitted = numba.njit(**FLAGS)(loop)
    return lambda *a: (jitted(*a, out := np.empty(a[0].size)), out)[1]


def _ulps(ours, libm):
    return np.max(np.abs(ours - libm) / np.spacing(np.abs(libm)))


def test_block_functions_are_the_c_librarys_to_two_ulps():
    """sin, cos (headings of many turns), exp (the wake's argument) and atan2 (every quadrant) within 2 ulp of libm
    (which is within 0.5 ulp of the truth; ours measured 1.4, 1.4, 0.9 and 2.3 ulp from 120-bit mpmath)."""
    from mmg.simulation import numba_block as nb

    rng = np.random.default_rng(3)
    sin, cos = _vectorised(nb.sin, 1), _vectorised(nb.cos, 1)
    for lo, hi in ((-np.pi, np.pi), (-300.0, 300.0), (-1e5, 1e5)):
        x = rng.uniform(lo, hi, 50_000)
        assert _ulps(sin(x, x), np.sin(x)) <= 2 and _ulps(cos(x, x), np.cos(x)) <= 2
    x = rng.uniform(-40.0, 5.0, 50_000)
    exp = _vectorised(nb.exp, 1)
    assert _ulps(exp(x, x), np.exp(x)) <= 1
    y, x = (rng.standard_normal((2, 50_000)) * 10.0 ** rng.uniform(-4, 2, (2, 50_000)))
    atan2 = _vectorised(nb.arctan2, 2)
    assert _ulps(atan2(y, x), np.arctan2(y, x)) <= 2
    zeros = np.array([0.0, -0.0, 1.0, -1.0, 0.0, -0.0, 0.0])
    signs = np.array([1.0, 1.0, 0.0, 0.0, -1.0, -1.0, 0.0])
    np.testing.assert_array_equal(atan2(zeros, signs), np.arctan2(zeros, signs))
    np.testing.assert_array_equal(np.signbit(atan2(zeros, signs)), np.signbit(np.arctan2(zeros, signs)))
    assert np.isnan(atan2(np.array([np.nan, 1.0]), np.array([1.0, np.nan]))).all()
    np.testing.assert_array_equal(exp(np.array([0.0, -np.inf, -800.0, np.inf, 800.0]), None), [1.0, 0.0, 0.0, np.inf, np.inf])
    x = np.linspace(700.0, 709.7, 1001)
    assert _ulps(exp(x, None), np.exp(x)) <= 1
    assert np.isnan(exp(np.array([np.nan]), None)).all()


def _perturbed(ship, n, sd=0.05, seed=8):
    base = ship.coefficients
    rng = np.random.default_rng(seed)
    return mmg.Coefficients(base.names, base.repeat(n).values * (1 + sd * rng.standard_normal((n, len(base.names)))))


def _run(ship, coef, man, form, backend="numba"):
    return simulate(ship, coef, man, execution=Execution(backend, threads=1, numba_kernel=form))


@pytest.mark.parametrize("man", [Turning(35.0, until_heading_deg=360), ZigZag(20.0, 20.0),
                                 ZigZag(10.0, 10.0, first="port")], ids=["turning", "zigzag20", "zigzag10"])
def test_block_kernel_is_the_scalar_path_within_1e_12(l7, man):
    """Per-sample coefficients (5 % spread), reversals located inside steps: every saved state within 1e-12 of its
    variable's scale, of the one-sample compiled loop and of numpy's reference."""
    coef = _perturbed(l7, 37)  # two blocks and a short one
    block = _run(l7, coef, man, "block")
    for form, backend in (("scalar", "numba"), ("block", "numpy")):
        other = _run(l7, coef, man, form, backend)
        np.testing.assert_array_equal(block.time.values, other.time.values)
        np.testing.assert_array_equal(block.finished.values, other.finished.values)
        for name in STATE:
            a, b = block[name].values, other[name].values
            np.testing.assert_array_equal(np.isnan(a), np.isnan(b))
            scale = np.nanmax(np.abs(b))
            np.testing.assert_allclose(a, b, rtol=0, atol=1e-12 * scale, err_msg=f"{name} against {form}/{backend}")
    if isinstance(man, ZigZag):
        assert (np.abs(np.diff(np.sign(block.delta.values[:, 1:]), axis=1)) > 0).sum(axis=1).min() >= 2


def test_block_kernel_sample_alone_is_the_sample_in_a_batch(l7):
    """A sample's bits do not depend on its place in a block or on the block's other samples."""
    coef = _perturbed(l7, 21, seed=5)
    man = ZigZag(20.0, 20.0)
    batch = _run(l7, coef, man, "block")
    for i in (0, 17, 20):
        alone = _run(l7, coef.select(np.array([i])), man, "block")
        n = alone.sizes["time"]
        for name in STATE:
            np.testing.assert_array_equal(alone[name].values[0], batch[name].values[i, :n], err_msg=f"{name} {i}")


@pytest.mark.parametrize("form", ["block", "scalar"])
def test_a_subset_is_its_samples_laid_out_alone(l7, form):
    """An event's partial steps run on ``subset(rows)``, which gathers the rows' constants inside the kernel: the
    same bits as a stepper built for those samples alone, rudder ramps with corners inside the step included."""
    import math

    from mmg.model.forces import self_propulsion_rps
    from mmg.model.rudder import RudderState

    coef = _perturbed(l7, 150, seed=11)
    p = l7.particulars
    n_P = self_propulsion_rps(p, coef.columns())
    rng = np.random.default_rng(2)
    state = np.vstack([p.U0 * (1 + 0.1 * rng.standard_normal(150)), 0.05 * rng.standard_normal((2, 150)),
                       rng.standard_normal((3, 150))])
    rudder = RudderState.at_rest(150, math.radians(35.0), math.radians(p.rudder_rate_deg_s))
    rudder.start_time = rng.uniform(0.0, 10.0, 150)  # corners between t and t + dt for some samples
    t, dt = 12.0, rng.uniform(1.0, 3.0, 150)
    rows = np.array([149, 3, 64, 65, 0, 127, 128, 3])  # across blocks, out of order, one twice
    whole = numba_backend.NumbaStepper(p, coef, n_P, kernel=form)
    part = whole.subset(rows)
    alone = numba_backend.NumbaStepper(p, coef.select(rows), n_P[rows], kernel=form)
    split = np.isfinite(rudder.take(rows).corner(t, dt[rows]))
    assert 0 < split.sum() < rows.size
    ours = part.step(t, state[:, rows], dt[rows], rudder.take(rows))
    np.testing.assert_array_equal(ours, alone.step(t, state[:, rows], dt[rows], rudder.take(rows)))
    np.testing.assert_array_equal(part.subset(np.array([2, 0])).step(t, state[:, rows[[2, 0]]], dt[rows[[2, 0]]],
                                                                       rudder.take(rows[[2, 0]])), ours[:, [2, 0]])
    np.testing.assert_array_equal(ours, whole.step(t, state, dt, rudder)[:, rows])


def test_the_ramp_reaches_its_command_at_the_steering_gears_rate():
    """The rudder law of every backend (mmg/model/rudder.py): 2.32 deg/s from 5 deg at t = 1 s towards -35 deg reaches it at
    t = 1 + 40 / 2.32 s; a step across that corner is split there, one ending on it is not."""
    import math

    from mmg.model.rudder import ramp_angle, stage_angles

    rate, start, command = math.radians(2.32), math.radians(5.0), math.radians(-35.0)
    corner = 1.0 + 40.0 / 2.32
    t = np.array([0.0, 1.0, 6.0, corner, 30.0])
    expected = np.radians([5.0, 5.0, 5.0 - 2.32 * 5.0, -35.0, -35.0])
    np.testing.assert_allclose(ramp_angle(t, command, 1.0, start, rate), expected, rtol=0, atol=1e-14)
    h1, h2, inside, *angles = stage_angles(np.array([15.0, corner - 4.0]), 4.0, command, 1.0, start, rate)
    assert inside.tolist() == [True, False]
    np.testing.assert_allclose([h1[0], h2[0], h1[1], h2[1]], [corner - 15.0, 19.0 - corner, 4.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(np.array(angles)[:, 0], np.radians(
        [5.0 - 2.32 * 14.0, 5.0 - 2.32 * (14.0 + (corner - 15.0) / 2), -35.0, -35.0, -35.0]), rtol=0, atol=1e-14)


def test_the_same_batch_gives_the_same_bits_every_time(l7):
    """Repeats of one batch are bit-identical. With FMA contraction (``fastmath={"contract"}``) they were not: the
    vectoriser's run-time overlap checks of the scratch arrays chose a vector or a scalar loop, which fused
    differently, and this test failed in 4 runs of 4."""
    coef = _perturbed(l7, 3 * 256 + 7, seed=2)
    man = ZigZag(20.0, 20.0)
    first = simulate(l7, coef, man, execution=Execution("numba", threads=1))
    for k in range(40):
        again = simulate(l7, coef, man, execution=Execution("numba", threads=1 + k % 2))
        for name in STATE:
            np.testing.assert_array_equal(again[name].values, first[name].values, err_msg=f"{name}, repeat {k}")


def _yaw_accelerations_both_ways(ship, coef, man, environment=mmg.Environment()):
    """dr/dt at a run's saved states: the block kernel's first stage and the numpy force model's."""
    from mmg.model.dynamics import yaw_accelerations as numpy_yaw_accelerations
    from mmg.simulation.backends import yaw_accelerations
    from mmg.simulation.environment_terms import resolve

    traj = simulate(ship, coef, man, environment=environment)
    run = resolve(environment, ship, coef)
    return traj, (yaw_accelerations(traj, ship, run.coefficients, run.wind, backend="numba"),
                  numpy_yaw_accelerations(traj, ship, run.coefficients, run.wind))


@pytest.mark.parametrize("man, environment", [
    (ZigZag(20.0, 20.0), mmg.Environment()),
    (mmg.Stopping(), mmg.Environment()),  # below 0.2 U0 the extended model's low-speed hull and astern propeller
    (Turning(35.0, until_heading_deg=360), mmg.Environment(wind_speed=1.5, wind_direction=60.0, current_speed=0.05,
                                                          current_direction=150.0)),
], ids=["zigzag20", "crash-stop", "turning-wind-current"])
def test_compiled_yaw_accelerations_are_the_force_models_to_rounding(l7, man, environment):
    """The campaigns' yaw-rate series take dr/dt at the saved states from the compiled first stage: the numpy force
    model's (the reference, Y&Y eq. 4) within 1e-12 of the largest, in and out of the standard's regime and in wind."""
    coef = _perturbed(l7, 70)
    traj, (compiled, reference) = _yaw_accelerations_both_ways(l7, coef, man, environment)
    assert compiled.shape == reference.shape == (70, traj.sizes["time"])
    assert np.isfinite(reference).all()
    np.testing.assert_allclose(compiled, reference, rtol=0, atol=1e-12 * np.abs(reference).max())


def test_compiled_yaw_accelerations_leave_a_diverged_samples_points_nan(l7):
    """A diverged sample's saved points are NaN: its rates are NaN there (not evaluated), the others' unchanged."""
    from mmg.simulation.backends import yaw_accelerations

    coef = _perturbed(l7, 3)
    traj = simulate(l7, coef, ZigZag(20.0, 20.0))
    whole = yaw_accelerations(traj, l7, coef, backend="numba")
    cut = traj.copy(deep=True)
    for name in ("u", "v", "r", "psi", "delta"):
        cut[name][1, 40:] = np.nan
    got = yaw_accelerations(cut, l7, coef, backend="numba")
    assert np.isnan(got[1, 40:]).all() and np.array_equal(got[1, :40], whole[1, :40])
    assert np.array_equal(got[[0, 2]], whole[[0, 2]])
