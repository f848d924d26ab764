"""MMG forces on hull, propeller and rudder (Yasukawa & Yoshimura 2015), vectorised over samples.

Every function takes arrays of shape ``(sample,)`` (or anything that broadcasts) and the
coefficient columns ``c[name] -> (sample,)`` from :meth:`mmg.Coefficients.columns`. SI units at
the interface, angles in radians; forces about midship. Equation numbers: Y&Y 2015 (J. Mar. Sci.
Technol. 20:37-52) and, in brackets, the paper in ``shared/reference`` where they coincide.

The model is written once, for every backend (:mod:`mmg.simulation.backends`): the functions below use
numpy's names, arithmetic and :func:`select` only, so the same source runs on numpy arrays,
compiles with Numba for one sample at a time (``c`` is then a record, ``p`` a named tuple) and
runs on torch tensors with ``np`` rebound to torch. Keep it that way: no dicts built, no
dataclasses and no ``np.where`` (it allocates under Numba) inside them; :func:`force_components`
and :func:`mmg_forces` wrap their tuples in dataclasses for the callers.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mmg.coefficients import NEUTRAL_TRIM
from mmg.model.branch import select
from mmg.model.four_quadrant import (
    first_quadrant, propeller_surge_force, propeller_thrust, rudder_inflow, standard_regime, standard_rudder_inflow,
    thrust_coefficient,
)
from mmg.model.low_speed import hull_forces
from mmg.ship import Particulars

__all__ = ["select", "thrust_coefficient"]  # re-exported: the kernels overload forces.select, callers import both


@dataclass(frozen=True)
class Forces:
    """Surge force X [N], sway force Y [N] and yaw moment N [N m] about midship, each ``(sample,)``."""

    X: np.ndarray
    Y: np.ndarray
    N: np.ndarray


def hull_force_coefficients(v_prime, r_prime, c):
    """X'_H, Y'_H, N'_H in Prime system II (Y&Y 2015 eq. 8; paper Eqs. 21-23, X'_vvvv v'^4)."""
    v, r = v_prime, r_prime
    v2, r2 = v * v, r * r
    X = -c["R0"] + c["X_vv"] * v2 + c["X_vr"] * v * r + c["X_rr"] * r2 + c["X_vvvv"] * v2 * v2
    Y = (c["Y_v"] * v + c["Y_r"] * r + c["Y_vvv"] * v2 * v + c["Y_vvr"] * v2 * r
         + c["Y_vrr"] * v * r2 + c["Y_rrr"] * r2 * r)
    N = (c["N_v"] * v + c["N_r"] * r + c["N_vvv"] * v2 * v + c["N_vvr"] * v2 * r
         + c["N_vrr"] * v * r2 + c["N_rrr"] * r2 * r)
    return X, Y, N


def propeller_wake_factor(beta, r_prime, c):
    """1 - w_P with the C1/C2 wake model (Y&Y eq. 13, paper Eq. 28).

    beta_P = beta - x'_P r'; C2 = C2_plus for beta_P > 0, C2_minus for beta_P <= 0.
    """
    beta_P = beta - c["x_P"] * r_prime
    C2 = select(beta_P > 0.0, c["C2_plus"], c["C2_minus"])
    return (1.0 - c["w_P0"]) * (1.0 + (1.0 - np.exp(-c["C1"] * np.abs(beta_P))) * (C2 - 1.0))


def advance_ratio(u, n_P, one_minus_w, D_P):
    """J_P = u (1 - w_P) / (n_P D_P) (Y&Y eq. 11; paper Eq. 27)."""
    return u * one_minus_w / (n_P * D_P)


def rudder_normal_force(u_R, U, beta, r_prime, sin_a, cos_a, p: Particulars, c):
    """Rudder normal force F_N [N] (Y&Y eqs. 15-23, with the corrections in REFERENCE.md §1) at an effective rudder
    angle a = delta - delta_0 given by ``sin_a``, ``cos_a`` (delta_0: the neutral angle, 0 in Y&Y) and the rudder
    inflow ``u_R`` (:func:`mmg.model.four_quadrant.rudder_inflow`: Y&Y eq. 17,
    u_R = eps u (1-w_P) sqrt(eta {1 + kappa [sqrt(1 + 8 K_T/(pi J_P^2)) - 1]}^2 + (1 - eta)), ahead).

    v_R = U gamma_R beta_R with beta_R = beta - l'_R r' and gamma_R by the sign of beta_R,
    alpha_R = delta - delta_0 - atan(v_R/u_R), F_N = 1/2 rho A_R U_R^2 f_alpha sin(alpha_R).
    With U_R = sqrt(u_R^2 + v_R^2), sin(alpha_R) = (u_R sin(a) - v_R cos(a)) / U_R, the
    angle-difference identity, exact for U_R > 0 (at U_R = 0 both forms give 0), so
    F_N = 1/2 rho A_R f_alpha U_R (u_R sin(a) - v_R cos(a)): no arctangent, no sine.
    """
    beta_R = beta - c["l_R"] * r_prime
    gamma_R = select(beta_R > 0.0, c["gamma_R_plus"], c["gamma_R_minus"])
    v_R = U * gamma_R * beta_R
    U_R = np.sqrt(u_R**2 + v_R**2)
    return 0.5 * p.rho * p.A_R * c["f_alpha"] * U_R * (u_R * sin_a - v_R * cos_a)


@dataclass(frozen=True)
class ForceComponents:
    """Hull, rudder and propeller parts of the MMG force (SI, about midship), each ``(sample,)``."""

    X_H: np.ndarray
    Y_H: np.ndarray
    N_H: np.ndarray
    X_R: np.ndarray
    Y_R: np.ndarray
    N_R: np.ndarray
    X_P: np.ndarray
    Y_P: np.ndarray
    N_P: np.ndarray
    F_N: np.ndarray
    T_P: np.ndarray
    J_P: np.ndarray  # the first-quadrant advance ratio and K_T(J_P) (Y&Y eqs. 10-11); T_P holds all four quadrants
    K_T: np.ndarray
    standard: np.ndarray  # the MMG standard's regime: every force is Y&Y's (mmg.model.four_quadrant.standard_regime)

    def total(self) -> Forces:
        """X = X_H + X_R + X_P, Y = Y_H + Y_R + Y_P, N = N_H + N_R + N_P (Y&Y eq. 4; paper Eqs. 15-17,
        Y = Y_H + Y_R; Y_P, N_P: the single screw's asymmetry, 0 in Y&Y)."""
        return Forces(*total_force(self.X_H, self.Y_H, self.N_H, self.X_R, self.Y_R, self.N_R, self.X_P,
                                   self.Y_P, self.N_P))


def total_force(X_H, Y_H, N_H, X_R, Y_R, N_R, X_P, Y_P, N_P):
    """(X, Y, N) from the components (Y&Y eq. 4; paper Eqs. 15-17). Y_P, N_P, the propeller's side force and yaw
    moment, are exactly 0 where Y'_P0 = N'_P0 = 0, and adding 0.0 leaves a sum as it was: Y&Y bit for bit."""
    return X_H + X_R + X_P, Y_H + Y_R + Y_P, N_H + N_R + N_P


def force_terms(u, v, r, delta, n_P, p, c, extended=True):
    """The fields of :class:`ForceComponents`, in order, as a tuple (the form every backend runs), and whether the
    state is in the MMG standard's regime (:func:`mmg.model.four_quadrant.standard_regime`).

    ``extended`` (a Python bool, a constant to the compiled kernels): with False the forces are the MMG standard's
    (Y&Y 2015) whatever the state, and right wherever the regime flag is True: the kernels step with it and step a
    sample again with the extended model (the low-speed hull, the four-quadrant propeller, the rudder inflow at any
    thrust) where the flag is False at a stage; in the regime the extended model gives the same numbers, bit for bit.
    """
    L, d = p.Lpp, p.d
    U2 = u * u + v * v
    U = np.sqrt(U2)
    # Prime-II velocities; a ship at rest has no defined drift, take v' = r' = 0 there.
    moving = U > 0.0
    safe_U = select(moving, U, 1.0)
    v_prime = select(moving, v / safe_U, 0.0)
    r_prime = select(moving, r * L / safe_U, 0.0)
    beta = np.arctan2(-v, np.abs(u))  # drift from the axis in the direction of motion (|beta| <= 90 deg)

    q = 0.5 * p.rho * L * d * U2
    XH, YH, NH = hull_force_coefficients(v_prime, r_prime, c)
    X_H, Y_H, N_H = q * XH, q * YH, q * L * NH

    one_minus_w = propeller_wake_factor(beta, r_prime, c)
    V_A = u * one_minus_w
    J_P = advance_ratio(u, select(n_P != 0.0, n_P, 1.0), one_minus_w, p.D_P)
    K_T = thrust_coefficient(J_P, c)
    T_P = p.rho * n_P**2 * p.D_P**4 * K_T  # Y&Y eq. 9
    first = first_quadrant(n_P, V_A, J_P, p)
    standard = standard_regime(u, V_A, first, p)
    u_R = standard_rudder_inflow(u, one_minus_w, J_P, K_T, standard, p, c)
    if extended:  # the hull at low speed, the propeller in four quadrants, the rudder's inflow at any thrust
        X_H, Y_H, N_H = hull_forces(u, v, r, U, X_H, Y_H, N_H, p, c)
        T_P = propeller_thrust(n_P, V_A, T_P, first, p, c)
        u_R = rudder_inflow(V_A, T_P, u_R, standard, p, c)
    sin_d, cos_d = np.sin(delta), np.cos(delta)
    # the neutral angle delta_0 turns the rudder's angle of attack only (F_N stays normal to the rudder at delta):
    # sin and cos of delta - delta_0 by the angle-difference identity, which at delta_0 = 0 are sin_d - 0.0 and
    # cos_d + 0.0, i.e. Y&Y's model bit for bit
    sin_0, cos_0 = np.sin(c["delta_0"]), np.cos(c["delta_0"])
    sin_a, cos_a = sin_d * cos_0 - cos_d * sin_0, cos_d * cos_0 + sin_d * sin_0
    F_N = rudder_normal_force(u_R, U, beta, r_prime, sin_a, cos_a, p, c)

    X_R = -(1.0 - c["t_R"]) * F_N * sin_d  # Y&Y eq. 14
    Y_R = -(1.0 + c["a_H"]) * F_N * cos_d
    N_R = -(c["x_R"] + c["a_H"] * c["x_H"]) * L * F_N * cos_d
    X_P = propeller_surge_force(T_P, c)  # Y&Y eq. 9; no thrust deduction astern
    # the single screw's side force and yaw moment, carried by its thrust: the paper's Y_*, N_* (Eqs. 10-11,
    # Abkowitz 1964) as a propeller term; MMG neglects them (Y&Y Sec. 2.2). Astern the same coefficients times the
    # (negative) thrust: no model of the astern paddle-wheel effect
    Y_P = c["Y_P0"] * T_P
    N_P = c["N_P0"] * L * T_P
    return X_H, Y_H, N_H, X_R, Y_R, N_R, X_P, Y_P, N_P, F_N, T_P, J_P, K_T, standard


def flagged_force_totals(u, v, r, delta, n_P, p, c, extended):
    """(X, Y, N, standard): the totals of :func:`force_terms` with its regime flag (what the kernels step with)."""
    X_H, Y_H, N_H, X_R, Y_R, N_R, X_P, Y_P, N_P, _, _, _, _, standard = force_terms(u, v, r, delta, n_P, p, c,
                                                                                   extended)
    X, Y, N = total_force(X_H, Y_H, N_H, X_R, Y_R, N_R, X_P, Y_P, N_P)
    return X, Y, N, standard


def mmg_force_totals(u, v, r, delta, n_P, p, c):
    """(X, Y, N) of :func:`mmg_forces` as a tuple (the form every backend runs)."""
    X, Y, N, _ = flagged_force_totals(u, v, r, delta, n_P, p, c, True)
    return X, Y, N


def force_components(u, v, r, delta, n_P, p: Particulars, c) -> ForceComponents:
    """All MMG force components at surge u, sway v (midship), yaw rate r, rudder delta, revolutions n_P."""
    return ForceComponents(*force_terms(u, v, r, delta, n_P, p, c))


def mmg_forces(u, v, r, delta, n_P, p: Particulars, c) -> Forces:
    """Total hydrodynamic force X, Y, N about midship: the force model the simulator integrates."""
    return Forces(*mmg_force_totals(u, v, r, delta, n_P, p, c))


def self_propulsion_rps(p: Particulars, c, U0: float | None = None, external_X=0.0) -> np.ndarray:
    """Propeller revolutions [1/s] at which X = 0 in straight motion at U0 (per sample), with an external surge
    force ``external_X`` [N] (the wind's at the approach; default none).

    At v = r = delta = 0 the rudder gives no force and 1 - w_P = 1 - w_P0, so
    (1 - t_P) rho n^2 D^4 K_T(J) = R'_0 q - X_ext with J = U0 (1 - w_P0) / (n D): a quadratic in n,
    k0 n^2 + k1 a n + k2 a^2 - (R'_0 q - X_ext) / ((1 - t_P) rho D^4) = 0, a = U0 (1 - w_P0) / D.
    """
    U0 = p.U0 if U0 is None else U0
    a = U0 * (1.0 - c["w_P0"]) / p.D_P
    resistance = c["R0"] * 0.5 * p.rho * p.Lpp * p.d * U0**2 - external_X
    rhs = resistance / ((1.0 - c["t_P"]) * p.rho * p.D_P**4)
    k0, k1, k2 = c["k0"], c["k1"], c["k2"]
    disc = (k1 * a) ** 2 - 4.0 * k0 * (k2 * a**2 - rhs)
    with np.errstate(invalid="ignore"):
        n = (-k1 * a + np.sqrt(disc)) / (2.0 * k0)
    return np.asarray(n, dtype=float)


def balancing_neutral_angle(p: Particulars, c, helm, U0: float | None = None) -> np.ndarray:
    """The rudder neutral angle delta_0 [rad] (per sample) of :func:`straight_trim`."""
    return straight_trim(p, c, helm, U0)[1]


def straight_trim(p: Particulars, c, helm, U0: float | None = None, iterations: int = 6):
    """(v [m/s], delta_0 [rad]) per sample: the rudder neutral angle at which the ship runs straight and steady at U0
    with the rudder at ``helm`` [rad] and the propeller at its self-propulsion point: r = 0 and Y = N = 0 at some
    small sway v. It makes a set's propeller side force and moment (Y'_P0, N'_P0) and a measured approach helm agree: the helm
    that held the approach straight balanced them, so they are not applied on top of it.

    Newton's method on (v, delta_0), from v = 0 and the neutral angle that balances the moment alone at v = 0 (there
    the hull gives none and v_R = 0, so F_N = K sin(helm - delta_0) with K the normal force at a 90 deg angle of
    attack and N_R + N_P = 0 gives delta_0 = helm - asin(N_P / ((x_R + a_H x_H) Lpp K cos(helm)))); the rudder's
    side force then leaves a drift whose hull moment the next steps take in (for the KVLCC2 L7 with the HMRI
    N'_P0 = -0.0174: -0.50 deg at zero helm against -0.84 deg from the moment alone, at 0.1 deg of drift). With
    Y'_P0 = N'_P0 = 0 (or absent) delta_0 is the helm itself and v = 0."""
    U0 = p.U0 if U0 is None else U0
    c = dict(c)
    n_P = self_propulsion_rps(p, c, U0)
    shape = np.shape(n_P)
    helm = np.broadcast_to(np.asarray(helm, dtype=float), shape)
    u, r = np.full(shape, U0), np.zeros(shape)
    f = force_components(u, r, r, np.full(shape, np.pi / 2), n_P, p, {**c, "delta_0": np.zeros(shape)})
    balanced = (f.Y_P == 0.0) & (f.N_P == 0.0)
    if np.all(balanced):  # no propeller terms anywhere (the main fit's sets): the helm itself, without Newton's steps
        return np.zeros(shape), np.array(helm)
    with np.errstate(invalid="ignore"):
        d0 = helm - np.arcsin(f.N_P / ((c["x_R"] + c["a_H"] * c["x_H"]) * p.Lpp * f.F_N * np.cos(helm)))
    v = np.zeros(shape)

    def residual(v, d0):
        total = force_components(u, v, r, helm, n_P, p, {**c, "delta_0": d0}).total()
        return np.stack([total.Y, total.N], axis=-1)

    hv, hd = 1e-6 * U0, 1e-6  # central differences: the forces are smooth in v and delta_0 near straight motion
    for _ in range(iterations):
        F = residual(v, d0)
        J = np.stack([(residual(v + hv, d0) - residual(v - hv, d0)) / (2 * hv),
                      (residual(v, d0 + hd) - residual(v, d0 - hd)) / (2 * hd)], axis=-1)
        with np.errstate(invalid="ignore", divide="ignore"):
            step = np.linalg.solve(J, F[..., None])[..., 0]
        v, d0 = v - step[..., 0], d0 - step[..., 1]
        if np.all(np.abs(step[..., 1]) <= 1e-15) and np.all(np.abs(step[..., 0]) <= 1e-15 * U0):
            break  # converged to rounding (from the moment's closed form: four steps)
    return np.where(balanced, 0.0, v), np.where(balanced, helm, d0)


def with_neutral_trim(p: Particulars, coefficients):
    """``coefficients`` (an :class:`mmg.coefficients.Coefficients` batch) with each sample's delta_0 derived where its
    :data:`~mmg.coefficients.NEUTRAL_TRIM` is 1: the neutral angle at which it runs straight at zero helm at p.U0
    (:func:`straight_trim`, in the set's own deep or shallow water; no wind). The batch itself where no sample has
    the rule; a value other than 0 or 1 is an error."""
    if NEUTRAL_TRIM not in coefficients:
        return coefficients
    rule = coefficients.column(NEUTRAL_TRIM)
    if not np.all((rule == 0.0) | (rule == 1.0)):
        bad = rule[(rule != 0.0) & (rule != 1.0)]
        raise ValueError(f"{NEUTRAL_TRIM} is a rule, 0 (delta_0 as given) or 1 (delta_0 trimmed straight at zero "
                         f"helm), not a coefficient to vary: got {bad[0]!r}")
    if not np.any(rule == 1.0):
        return coefficients
    columns = coefficients.columns()
    trimmed = balancing_neutral_angle(p, columns, 0.0)
    return coefficients.replace(delta_0=np.where(rule == 1.0, trimmed, columns["delta_0"]))
