"""The single screw's asymmetry (mmg.coefficients.ASYMMETRY) in the one force model: at zero it is Y&Y's symmetric
model bit for bit, on every backend; away from zero it acts as its equations say, alike on every backend."""

import math

import numpy as np
import pytest

import mmg
from mmg.coefficients import ASYMMETRY, OPTIONAL
from mmg.manoeuvres.turning import Turning
from mmg.manoeuvres.zigzag import ZigZag
from mmg.model import forces
from mmg.model.forces import Forces, force_components
from mmg.simulation.backends import available_backends
from mmg.simulation.simulate import Execution, simulate

ASYM = {"delta_0": math.radians(1.5), "Y_P0": 0.02, "N_P0": -0.015}
STATE = ("u", "v", "r", "x", "y", "psi")


def _batch(ship, n=6, **values):
    rng = np.random.default_rng(11)
    base = ship.coefficients.repeat(n)
    batch = mmg.Coefficients(base.names, base.values * (1 + 0.03 * rng.standard_normal(base.values.shape)))
    return batch.replace(**values) if values else batch


def symmetric_forces(u, v, r, delta, n_P, p, c):
    """Y&Y 2015 eqs. 4-23 as written before the asymmetry: F_N at sin(delta), cos(delta), Y = Y_H + Y_R, N = N_H + N_R."""
    U2 = u * u + v * v
    U = np.sqrt(U2)
    moving = U > 0.0
    safe_U = np.where(moving, U, 1.0)
    v_prime, r_prime = np.where(moving, v / safe_U, 0.0), np.where(moving, r * p.Lpp / safe_U, 0.0)
    beta = np.arctan2(-v, u)
    q = 0.5 * p.rho * p.Lpp * p.d * U2
    XH, YH, NH = forces.hull_force_coefficients(v_prime, r_prime, c)
    one_minus_w = forces.propeller_wake_factor(beta, r_prime, c)
    J_P = forces.advance_ratio(u, n_P, one_minus_w, p.D_P)
    K_T = forces.thrust_coefficient(J_P, c)
    T_P = p.rho * n_P**2 * p.D_P**4 * K_T
    sin_d, cos_d = np.sin(delta), np.cos(delta)
    eta = p.D_P / p.H_R  # Y&Y eq. 17's rudder inflow, ahead
    slipstream = 1.0 + c["kappa"] * (np.sqrt(1.0 + 8.0 * K_T / (np.pi * J_P**2)) - 1.0)
    u_R = c["epsilon"] * u * one_minus_w * np.sqrt(eta * slipstream**2 + (1.0 - eta))
    F_N = forces.rudder_normal_force(u_R, U, beta, r_prime, sin_d, cos_d, p, c)
    X_R, Y_R = -(1.0 - c["t_R"]) * F_N * sin_d, -(1.0 + c["a_H"]) * F_N * cos_d
    N_R = -(c["x_R"] + c["a_H"] * c["x_H"]) * p.Lpp * F_N * cos_d
    return Forces(q * XH + X_R + (1.0 - c["t_P"]) * T_P, q * YH + Y_R, q * p.Lpp * NH + N_R)


def test_a_set_without_the_asymmetry_reads_it_as_zero(l7):
    columns = l7.coefficients.columns()
    assert all(np.all(columns[name] == OPTIONAL[name]) for name in ASYMMETRY)
    assert set(l7.coefficients.columns(["Y_v"])) == {"Y_v"}  # asked-for names only


def test_zero_asymmetry_is_the_symmetric_force_model_bit_for_bit(l7):
    """Over random states and rudder angles (both signs, beyond 35 deg), F_N and X, Y, N at delta_0 = Y'_P0 = N'_P0 = 0
    are the symmetric model's to the last bit: the identity's sin_d - cos_d * 0.0 is sin_d."""
    rng = np.random.default_rng(3)
    n, p = 4000, l7.particulars
    c = {k: np.repeat(v, n) for k, v in l7.coefficients.columns().items()}
    u = p.U0 * rng.uniform(0.2, 1.2, n)
    v, r = p.U0 * rng.uniform(-0.3, 0.3, n), rng.uniform(-0.1, 0.1, n)
    # n_P keeps J_P below 0.6, in the MMG standard's regime (the stopping model's thrust is the ship's own K_T there;
    # above it the four-quadrant series takes over, mmg.model.four_quadrant)
    delta, n_P = np.radians(rng.uniform(-45, 45, n)), rng.uniform(9.0, 15.0, n)
    ours, ref = forces.mmg_forces(u, v, r, delta, n_P, p, c), symmetric_forces(u, v, r, delta, n_P, p, c)
    for name in ("X", "Y", "N"):
        assert getattr(ours, name).tobytes() == getattr(ref, name).tobytes(), name


def test_numpy_trajectories_at_zero_are_the_symmetric_models(l7):
    batch = _batch(l7)
    for manoeuvre in (Turning(35), ZigZag(20, 20, first="port")):
        ours = simulate(l7, batch, manoeuvre, execution=Execution(backend="numpy"))
        ref = simulate(l7, batch, manoeuvre, force_model=symmetric_forces, execution=Execution(backend="numpy"))
        for var in STATE:
            assert ours[var].values.tobytes() == ref[var].values.tobytes(), (manoeuvre.key, var)


@pytest.mark.parametrize("backend", available_backends())
def test_explicit_zeros_are_the_set_without_them_on_every_backend(l7, backend):
    batch = _batch(l7)
    zero = batch.replace(**{n: 0.0 for n in ASYMMETRY})
    for manoeuvre in (Turning(35), ZigZag(20, 20, first="port")):
        a = simulate(l7, batch, manoeuvre, execution=Execution(backend=backend))
        b = simulate(l7, zero, manoeuvre, execution=Execution(backend=backend))
        for var in STATE:
            assert a[var].values.tobytes() == b[var].values.tobytes(), (manoeuvre.key, var)


def test_every_backend_runs_the_asymmetry_alike(l7):
    batch = _batch(l7, **ASYM)
    ref = mmg.zigzag_indices(simulate(l7, batch, ZigZag(20, 20), execution=Execution(backend="numpy")))
    sym = mmg.zigzag_indices(simulate(l7, _batch(l7), ZigZag(20, 20), execution=Execution(backend="numpy")))
    assert np.all(np.abs(ref.overshoot_deg.values[:, 0] - sym.overshoot_deg.values[:, 0]) > 0.3)  # it does act
    for backend in set(available_backends()) - {"numpy"}:
        got = mmg.zigzag_indices(simulate(l7, batch, ZigZag(20, 20), execution=Execution(backend=backend)))
        np.testing.assert_allclose(got.overshoot_deg.values, ref.overshoot_deg.values, rtol=0, atol=1e-9)


def test_neutral_angle_and_propeller_terms_are_what_their_equations_say(l7):
    p = l7.particulars
    c = {k: v[:1] for k, v in l7.coefficients.replace(**ASYM).columns().items()}
    u, zero, n_P = np.array([p.U0]), np.zeros(1), np.array([11.0])
    at_neutral = force_components(u, zero, zero, np.array([ASYM["delta_0"]]), n_P, p, c)
    assert abs(at_neutral.F_N[0]) < 1e-12 * abs(at_neutral.T_P[0])  # no rudder force at the neutral angle
    f = force_components(u, zero, zero, zero, n_P, p, c)
    assert f.F_N[0] < 0  # delta_0 > 0: at zero helm the rudder meets its inflow at -delta_0, as at a port helm
    assert f.Y_P[0] == ASYM["Y_P0"] * f.T_P[0] and f.N_P[0] == ASYM["N_P0"] * p.Lpp * f.T_P[0]
    total = f.total()
    assert total.Y[0] == f.Y_H[0] + f.Y_R[0] + f.Y_P[0] and total.N[0] == f.N_H[0] + f.N_R[0] + f.N_P[0]


def test_the_virtual_tank_refuses_to_mirror_an_asymmetric_ship(l7):
    from mmg.tank.virtual_tank import virtual_captive_test

    with pytest.raises(ValueError, match="delta_0, Y_P0, N_P0 nonzero"):
        virtual_captive_test(l7, coefficients=l7.coefficients.replace(**ASYM), negative="mirrored")



def test_a_balancing_neutral_angle_trims_the_ship_straight_at_the_helm(l7):
    """At the trim's sway and neutral angle the total side force and yaw moment vanish at r = 0 with the rudder at the
    helm, by the force model itself; a set without propeller terms keeps the helm as its neutral angle."""
    p = l7.particulars
    batch = _batch(l7, n=4).replace(N_P0=np.array([-0.0174, -0.005, 0.0, 0.01]),
                                    Y_P0=np.array([0.02, 0.0, 0.0, -0.01]))
    c = batch.columns()
    for helm_deg in (0.0, 1.16, -2.0):
        helm = math.radians(helm_deg)
        v, d0 = forces.straight_trim(p, c, helm)
        assert d0[2] == helm and v[2] == 0.0  # no propeller terms: the helm is the neutral angle itself
        assert np.all(np.sign(d0 - helm)[[0, 1, 3]] == [-1, -1, 1])  # a port moment: the neutral angle to port
        at = {**c, "delta_0": d0}
        f = force_components(np.full(4, p.U0), v, np.zeros(4), np.full(4, helm), forces.self_propulsion_rps(p, at),
                             p, at)
        scale = p.Lpp * float(np.max(f.T_P))
        np.testing.assert_allclose(f.total().N, 0.0, atol=1e-9 * scale)
        np.testing.assert_allclose(f.total().Y, 0.0, atol=1e-9 * scale / p.Lpp)
        assert np.all(np.abs(f.N_P[[0, 1, 3]]) > 1e-3 * p.Lpp * f.T_P[[0, 1, 3]])  # and there was a moment to trim
        assert np.all(np.abs(v) < 0.01 * p.U0)  # at a drift of a fraction of a degree


def test_a_trim_rule_derives_each_samples_neutral_angle_in_the_simulation(l7):
    """neutral_angle_trim = 1 (mmg.coefficients.NEUTRAL_TRIM): the simulation takes each sample's delta_0 as the angle
    that trims it straight at zero helm, the same trajectory as that angle given; 0 leaves delta_0 as given, and a
    value in between, a rule varied as if it were a coefficient, is refused."""
    from mmg.coefficients import NEUTRAL_TRIM

    batch = _batch(l7, n=3).replace(N_P0=np.array([-0.0174, -0.01, 0.005]))
    trimmed = forces.balancing_neutral_angle(l7.particulars, batch.columns(), 0.0)
    ruled = simulate(l7, batch.replace(**{NEUTRAL_TRIM: np.array([1.0, 1.0, 0.0])}), Turning(35, until_heading_deg=90))
    given = simulate(l7, batch.replace(delta_0=np.array([trimmed[0], trimmed[1], 0.0])), Turning(35, until_heading_deg=90))
    for name in STATE:
        np.testing.assert_array_equal(ruled[name].values, given[name].values)
    with pytest.raises(ValueError, match=NEUTRAL_TRIM):
        simulate(l7, batch.replace(**{NEUTRAL_TRIM: 0.5}), Turning(35, until_heading_deg=90))
