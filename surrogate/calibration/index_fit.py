"""Free-running identification on manoeuvre indices, with a model-form discrepancy from the data.

The problem it answers: a coefficient set from captive tests predicts free-running trials it never
saw with errors several times its parameter uncertainty (issue 15). Two reasons, each handled here:

1. **How the trial was steered.** Measured overshoots include the tank's steering procedure: the
   reversal delay and heading reference of :mod:`mmg.manoeuvres.procedure`. Every zig-zag is predicted with
   the reversal delay of its facility, measured from that facility's runs in the fitting set (the mean
   of :func:`mmg.manoeuvres.procedure.measure_procedure` over them; a facility with no fitted run gets the
   mean of the facilities' reversal delays), checked about its own approach course, and every run's rudder
   neutral angle is the one at which the set runs straight at the helm it held on its approach (the helm itself
   where the set has no propeller side force or moment; :data:`RUN_STEERING`: both measured initial conditions
   of the trial; :data:`FACILITY_STEERING`, each facility's mean heading offset and no neutral helm, was
   issue 15's).
2. **What the coefficients and the model get wrong.** A Gauss-Newton / Levenberg-Marquardt fit of
   the coefficients to the measured indices (overshoots 1 and 2 of the zig-zags; advance and
   tactical diameter of the turns), regularised by the prior of a captive identification
   (``mean``, ``covariance``: :func:`surrogate.calibration.captive_prior.captive_prior`). Only the
   directions the data determine are fitted: in the prior's whitened coordinates
   z = L^-1 (theta - theta_0), the eigenvectors of the data information matrix F = J^T W J with
   eigenvalue above ``min_information`` (1: the data say more than the prior); the other
   directions stay at the prior mean (the written file keeps the prior's variance there;
   prediction bands leave it to the discrepancy, see below).

What no coefficient set explains is the **discrepancy**: one standard deviation per index kind
(``os1``, ``os2``, ``advance``, ``tactical_diameter``), estimated from the fit's residuals e_i
corrected by their leverage, sigma^2 = sum e_i^2 / sum (1 - h_ii) with h the hat matrix of the
regularised linearised fit (E[e_i^2] = sigma^2 (1 - h_ii)), pooled with a weak prior: ``NU0``
pseudo-observations at the standard uncertainty of the published experiments (REFERENCE §3: +-1 deg on
overshoots, +-0.1 Lpp on advance and tactical diameter, read as expanded uncertainties at 95 %: 0.5 deg and 0.05 Lpp,
:data:`~surrogate.calibration.index_targets.STANDARD_UNCERTAINTY`). The exact leave-one-out residuals of the linearised
fit, e_i / (1 - h_ii), are kept as ``loo_residuals``. The residual weights W are 1 / discrepancy^2, re-estimated and the
fit repeated ``passes`` times. The residuals are Gaussian by default (:data:`RESIDUAL_DOF`); with
``residual_dof`` a number they are Student-t with that many degrees of freedom, a scale mixture of normals: each pass
weights a residual by (nu + 1) / (nu + t^2), t it in units of its kind's discrepancy, and the discrepancy is the
weighted estimate above (the EM iteration of Lange, Little & Taylor 1989, JASA 84:881), so a run the model cannot
follow pulls the coefficients less. A
prediction's band draws coefficient samples from the posterior in the fitted directions (Laplace; the others held at
the prior mean, as in the fit, so that what they get wrong is counted once, in the discrepancy), simulates them, and
adds the Student-t discrepancy with the kind's degrees of freedom (NU0 + residuals of that kind, at most the
residuals' ``residual_dof``), exactly rather than by drawing it: the band holds
parameter and model-form uncertainty, reported apart (``parameter_halfwidth``, ``discrepancy_std``;
:func:`surrogate.calibration.index_prediction.predict_targets`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import partial
from typing import Sequence

import numpy as np

from mmg.coefficients import Coefficients
from mmg.io.plausibility import check_positive
from mmg.ship import Ship
from surrogate.calibration.captive_prior import CaptivePrior, whitening
from surrogate.calibration.index_targets import (
    PUBLISHED_UNCERTAINTY, STANDARD_UNCERTAINTY, Target, check_neutral_helm, facility_procedures, measured_vector, observation_kinds, simulate_indices,
)

NU0 = 2.0
"""Pseudo-observations of the discrepancy prior (weak: a kind with 20 residuals is 90 % data)."""
FITTED = ("X_vv", "X_vr", "X_rr", "X_vvvv", "Y_v", "Y_r", "Y_vvv", "Y_vvr", "Y_vrr", "Y_rrr",
          "N_v", "N_r", "N_vvv", "N_vvr", "N_vrr", "N_rrr", "t_R", "a_H", "x_H", "gamma_R_minus", "gamma_R_plus", "l_R")
"""Coefficients the index fit may move: the hull's manoeuvring derivatives and the rudder's interaction
and inflow coefficients. R'_0, t_P and the K_T curve stay at the prior: they set the self-propulsion point,
which the approach speed already fixes."""
FD_STEP = 0.5
"""Finite-difference step in prior standard deviations (whitened coordinates)."""
RUN_STEERING = {"heading_reference": "course", "neutral_helm": "balanced"}
"""The default steering of the fitted and predicted runs: each zig-zag checked about its own approach course, each
run's rudder neutral angle the one at which the set runs straight at the helm it held on its approach (the helm itself
for a set without the single screw's Y'_P0, N'_P0, as the main fit's; with them, the turning set's, the angle that
balances them there, :func:`mmg.model.forces.straight_trim`). Both are measured initial conditions of the trial, not
tuned terms; leave-one-run-out over the 13 MARIN and HSVA runs supports them (benchmarks/holdout_cv.py: interval
score 3.72 against 6.16 for :data:`FACILITY_STEERING`; first overshoots 0.39 against 0.55 deg, advance 0.075
against 0.133 Lpp; the balanced form with the turning set's N'_P0:
:data:`surrogate.calibration.index_calibration.TURN_ASYMMETRY`)."""
FACILITY_STEERING = {"heading_reference": "facility", "neutral_helm": False}
"""Issue 15's steering: each zig-zag about its facility's mean measured heading offset, no neutral helm."""
RESIDUAL_DOF = None
"""The fit's residuals by default (:func:`fit_indices`' ``residual_dof``): None, Gaussian; a number, Student-t with
that many degrees of freedom (``mmguq calibrate --residual-dof``, benchmarks/holdout_cv.py ``@t<nu>``), under which a
run the model cannot follow (HSVA's 10/5, whose second overshoot exceeds the 15/5's) pulls the coefficients less.
Chosen by the held-out interval score of leave-one-run-out over the 13 MARIN and HSVA runs, mean of band seeds 1 / 2 /
3, with calibrate's other defaults (the turning set's N'_P0, the balanced neutral helm) and the bands' model-form part
computed exactly (:func:`mmg.intervals.mixture_interval`): Gaussian 2.90 at prior scale 2.5 (2.93 / 2.88 / 2.90),
2.91 at 3, 3.14 at 2, against Student-t with 8 degrees of freedom 2.94 (2.94 / 2.93 / 2.96), 3.08 at 3, 3.01 at 2;
held out, first and second overshoots 0.39 / 0.485 deg against 0.38 / 0.52, advance and tactical diameter 0.023 /
0.051 Lpp against 0.014 / 0.057, coverage 0.96 against 0.92 at each seed. Student-t with 8 was the default before
(chosen among 1, 2, 4, 8, 16 and Gaussian with the discrepancy drawn: at prior scale 2, 4.41 / 4.41 / 5.08 against
4.63 / 5.00 / 5.22 Gaussian; with the published figures read as 95 % and 1000 draws, 2.94 / 2.73 / 2.81 against
2.92 / 2.87 / 2.88; with 4000 draws and the present form a tie, 2.882 against 2.880,
benchmarks/results/holdout_cv_4000_draws.json). The drawn discrepancy's noise was as large as these margins; computed
exactly, Gaussian residuals lead by 0.04, against a spread of 0.03-0.05 over the seeds."""


def residual_form(residual_dof: float | None) -> str:
    """What a fit's residuals were, in words (calibrate's report and file, ``residuals``): ``"gaussian"``, or
    ``"student-t, <nu> degrees of freedom"``."""
    return "gaussian" if residual_dof is None else f"student-t, {residual_dof:g} degrees of freedom"


@dataclass
class IndexFit:
    """The outcome of :func:`fit_indices` (module docstring)."""

    prior: CaptivePrior
    mean: np.ndarray
    covariance: np.ndarray
    z: np.ndarray
    directions: np.ndarray
    information: np.ndarray
    discrepancy: dict
    dof: dict
    procedures: dict
    targets: tuple
    residuals: np.ndarray
    loo_residuals: np.ndarray
    whitening: np.ndarray | None = None
    fitted_covariance_z: np.ndarray | None = None
    left_out: list = field(default_factory=list)
    notes: list = field(default_factory=list)
    steering: dict = field(default_factory=lambda: dict(FACILITY_STEERING))
    """How the runs were steered (:func:`surrogate.calibration.index_targets.simulate_indices`'s options); a
    prediction with this fit steers its runs the same way."""
    options: dict = field(default_factory=dict)
    """The fit's other options (kind weights, turn-neutral, discrepancy scaling), as given."""
    size_reference: dict = field(default_factory=dict)
    """Each kind's mean size (:func:`index_sizes` of the prior's indices), the discrepancy scaling's reference."""
    discrepancy_prior: dict = field(default_factory=dict)
    """Each kind's discrepancy prior std, which ``NU0`` pseudo-observations pooled with the residuals."""
    residual_weights: np.ndarray | None = None
    """Each fitted index's Student-t weight (nu + 1) / (nu + t^2) in the last pass, in the order of ``residuals``
    (all 1 with Gaussian residuals): below 1, the fit counted that index less than an ordinary one."""

    def residual_weight(self, run: str, kind: str) -> float | None:
        """The Student-t weight of fitted ``run``'s ``kind`` (None: not a fitted index, or no weights kept)."""
        if self.residual_weights is None:
            return None
        keys = [(t.name, k) for t in self.targets for k in t.kinds]
        return float(self.residual_weights[keys.index((run, kind))]) if (run, kind) in keys else None

    def discrepancy_factor(self, kind: str, size: float) -> float:
        """The factor on ``kind``'s discrepancy at an index of ``size``: (size / the kind's mean size)^gamma,
        gamma the fit's ``discrepancy_scaling`` (1 without)."""
        gamma = float(self.options.get("discrepancy_scaling", 0.0))
        if not gamma or kind not in self.size_reference:
            return 1.0
        return float(index_sizes(np.array([size]), [kind])[0] / self.size_reference[kind]) ** gamma

    @property
    def names(self) -> tuple[str, ...]:
        return self.prior.names

    @property
    def std(self) -> np.ndarray:
        return np.sqrt(np.diag(self.covariance))

    def coefficients(self) -> Coefficients:
        return self.prior.base.replace(**dict(zip(self.names, self.mean)))

    def sample(self, n: int, seed: int, fitted_only: bool = False) -> Coefficients:
        """``n`` posterior draws (a full coefficient batch); same seed, same numbers.

        ``fitted_only``: vary the fitted directions only, the others held at the prior mean as in the
        fit. That is the parameter part of a prediction band: what the unfitted directions get wrong is
        in the fit's residuals, hence in the discrepancy, and drawing them too would count it twice.
        """
        rng = np.random.default_rng(np.random.SeedSequence(int(seed)))
        if fitted_only:
            k = self.directions.shape[1]
            if k == 0:
                draws = np.repeat(self.mean[None, :], int(n), axis=0)
            else:
                root = self.whitening @ self.directions @ np.linalg.cholesky(self.fitted_covariance_z)
                draws = self.mean + rng.standard_normal((int(n), k)) @ root.T
        else:
            chol = np.linalg.cholesky(self.covariance + 1e-18 * np.eye(len(self.names)))
            draws = self.mean + rng.standard_normal((int(n), len(self.names))) @ chol.T
        batch = self.coefficients().repeat(int(n))
        return batch.replace(**{name: draws[:, j] for j, name in enumerate(self.names)})


def _batch_at(prior: CaptivePrior, L: np.ndarray, Z: np.ndarray) -> Coefficients:
    theta = prior.mean + Z @ L.T
    batch = prior.base.repeat(Z.shape[0])
    return batch.replace(**{n: theta[:, j] for j, n in enumerate(prior.names)})


def _jacobian(ship, prior, L, z, basis, targets, procedures, step=FD_STEP, **steering):
    """f(z) and the central-difference Jacobian df/da along the columns of ``basis`` (one batch per target)."""
    k = basis.shape[1]
    Z = np.vstack([z, z + step * basis.T, z - step * basis.T])
    values, diverged = simulate_indices(ship, _batch_at(prior, L, Z), targets, procedures, **steering)
    f0 = values[0]
    J = (values[1:1 + k] - values[1 + k:]).T / (2 * step)
    return f0, J, diverged


def fit_indices(ship: Ship, targets: Sequence[Target], prior: CaptivePrior, *, min_information: float = 1.0,
                max_directions: int | None = None, passes: int | None = None, max_iterations: int = 6,
                use_procedure: bool = True, heading_reference: str = RUN_STEERING["heading_reference"],
                neutral_helm: bool | str = RUN_STEERING["neutral_helm"], kind_weights: dict | None = None,
                turn_neutral: bool = False, discrepancy_scaling: float = 0.0,
                residual_dof: float | None = RESIDUAL_DOF, discrepancy_prior_scale: float = 1.0) -> IndexFit:
    """Fit the coefficients of ``prior`` to the indices of ``targets`` (module docstring).

    Steering (:data:`RUN_STEERING`; issue 15's is :data:`FACILITY_STEERING`): ``heading_reference`` about what the
    zig-zags' checks are made (:data:`~surrogate.calibration.index_targets.HEADING_REFERENCES`); ``neutral_helm``
    each run's delta_0 set from its approach helm, so delta_0 cannot be fitted with it (``"balanced"``, the default:
    the angle at which each sample runs straight at that helm with its own Y'_P0, N'_P0, the helm itself without
    them; True: the helm itself whatever the set; :data:`~surrogate.calibration.index_targets.NEUTRAL_HELMS`). Options cross-validation did not
    keep (benchmarks/holdout_cv.py), for trying: ``kind_weights``, a factor on the residual weights 1 /
    discrepancy^2 of a kind (e.g. ``{"advance": 3, "tactical_diameter": 3}``); ``turn_neutral``, fit only directions
    that leave the 35 deg turns to both sides at U0 unchanged to first order (the turns keep the prior's prediction);
    ``discrepancy_scaling`` gamma, an observation's discrepancy is its kind's times (size / the kind's mean size)^gamma,
    the size being the prior set's prediction (at least the published uncertainty).

    ``residual_dof``: None, Gaussian residuals (:data:`RESIDUAL_DOF`, chosen by cross-validation), or Student-t
    residuals with that many degrees of freedom. ``passes``: how many times the weights and the discrepancy are
    re-estimated and the fit repeated (default 3 with Student-t residuals, whose weights need the residuals of a
    first pass; 2 with Gaussian ones). ``discrepancy_prior_scale``: a factor on the discrepancy prior's standard
    deviation, the published figures' standard uncertainty (2 reads the published +-1 deg and +-0.1 Lpp as standard
    deviations, the fit before the expanded reading; for trying)."""
    discrepancy_prior_scale = check_positive("discrepancy_prior_scale", discrepancy_prior_scale, "")
    if residual_dof is not None:
        residual_dof = check_positive("residual_dof", residual_dof, "degrees of freedom (None: Gaussian residuals)")
    passes = (2 if residual_dof is None else 3) if passes is None else int(passes)
    check_neutral_helm(neutral_helm)
    if neutral_helm and "delta_0" in prior.names:
        raise ValueError("neutral_helm sets each run's delta_0 to the helm it held on its approach: it cannot be "
                         "fitted too (fit delta_0 with neutral_helm=False, or leave it out of the prior)")
    targets, steering = tuple(targets), {"heading_reference": heading_reference, "neutral_helm": neutral_helm}
    options = {"kind_weights": dict(kind_weights or {}), "turn_neutral": bool(turn_neutral),
               "discrepancy_scaling": float(discrepancy_scaling), "residual_dof": residual_dof,
               "discrepancy_prior_scale": discrepancy_prior_scale}
    procedures = facility_procedures(targets) if use_procedure else None
    L = whitening(prior)
    p = len(prior.names)
    targets, y, f0, J_full, left_out, notes = _prior_slopes(ship, prior, L, targets, procedures, steering)
    kinds = observation_kinds(targets)
    disc_prior = {k: discrepancy_prior_scale * STANDARD_UNCERTAINTY[k] for k in dict.fromkeys(kinds)}
    disc = dict(disc_prior)
    sizes = index_sizes(f0, kinds)
    size_ref = {k: float(np.mean(sizes[[kk == k for kk in kinds]])) for k in dict.fromkeys(kinds)}
    rel = np.array([(sizes[i] / size_ref[k]) ** float(discrepancy_scaling) for i, k in enumerate(kinds)])
    factor = np.array([options["kind_weights"].get(k, 1.0) for k in kinds])
    P = _turn_projector(ship, prior, L, notes, steering) if turn_neutral else np.eye(p)
    slopes = partial(_jacobian, ship, prior, L, targets=targets, procedures=procedures, **steering)
    z, V = np.zeros(p), np.zeros((p, 0))
    u = np.ones(len(kinds))

    def weights():  # the residuals' weights: kind factor and Student-t weight over the discrepancy's variance
        return factor * u / np.array([disc[k] ** 2 for k in kinds]) / rel ** 2

    for _ in range(passes):
        w = weights()
        lam, V = _fitted_directions(J_full, w, min_information, max_directions, P)
        a, f, J = _warm_start(slopes, V, z, f0, J_full)
        a, f, J = _levenberg_marquardt(slopes, V, y, w, a, f, J, max_iterations)
        z = V @ a
        e = y - f
        u = _student_weights(e, disc, kinds, rel, residual_dof)  # Student-t residuals: their weights, then scale
        loo, dof = _update_discrepancy(disc, e, J, w, kinds, rel, u, residual_dof, disc_prior)
    # posterior in whitened coordinates: fitted directions from the data, the rest at the prior
    w = weights()
    Ck = np.linalg.inv(J.T @ (w[:, None] * J) + np.eye(V.shape[1])) if V.shape[1] else np.zeros((0, 0))
    cov_z = V @ Ck @ V.T + (np.eye(p) - V @ V.T)
    mean = prior.mean + L @ z
    cov = L @ cov_z @ L.T
    return IndexFit(prior, mean, cov, z, V, lam, disc, dof, procedures or {}, targets, e, loo, whitening=L,
                    fitted_covariance_z=Ck, left_out=left_out, notes=notes, steering=steering, options=options,
                    size_reference=size_ref, discrepancy_prior=disc_prior, residual_weights=u)


def index_sizes(values: np.ndarray, kinds) -> np.ndarray:
    """An index's size for the discrepancy's scaling: its value, at least the kind's published uncertainty."""
    floor = np.array([PUBLISHED_UNCERTAINTY[k] for k in kinds])
    v = np.abs(np.asarray(values, dtype=float))
    return np.where(np.isfinite(v), np.maximum(v, floor), floor)


def _turn_projector(ship, prior, L, notes, steering) -> np.ndarray:
    """The projector onto the directions (whitened) that leave the 35 deg turns to both sides at U0 unchanged to
    first order: the null space of the turns' sensitivities, each in units of its published uncertainty. The turns
    start from a straight approach at zero helm, steered as the fit's runs (``steering``: with a balanced neutral
    helm, the set's propeller moment is balanced there as in the runs)."""
    p = len(prior.names)
    probes = [Target(f"35 deg turn to {side}", "probe", "turning", 35.0, None, side, ship.particulars.U0,
                     (math.nan, math.nan), None, approach_rudder_deg=0.0) for side in ("port", "starboard")]
    _, G, _ = _jacobian(ship, prior, L, np.zeros(p), np.eye(p), probes, None, **steering)
    G = np.nan_to_num(G) / np.array([PUBLISHED_UNCERTAINTY[k] for t in probes for k in t.kinds])[:, None]
    Ug, sg, _ = np.linalg.svd(G.T, full_matrices=False)
    Ug = Ug[:, sg > 1e-9 * max(sg.max(), 1e-300)]
    notes.append(f"turn-neutral: the {Ug.shape[1]} directions that move the 35 deg turns are not fitted")
    return np.eye(p) - Ug @ Ug.T


def _prior_slopes(ship, prior, L, targets, procedures, steering):
    """The targets the prior set reproduces, their measured indices, the indices at the prior and their slopes
    along every whitened coordinate, the names of the targets left out, and notes on both."""
    p = len(prior.names)
    y = measured_vector(targets)
    f0, J_full, diverged = _jacobian(ship, prior, L, np.zeros(p), np.eye(p), targets, procedures, **steering)
    notes = []
    owner = np.array([i for i, t in enumerate(targets) for _ in t.kinds])
    bad = sorted({int(owner[j]) for j in np.flatnonzero(~np.isfinite(f0))})
    left_out = [targets[i].name for i in bad]
    if bad:
        if len(bad) == len(targets):
            raise ValueError(f"the prior set reproduces none of the runs {', '.join(left_out)}: every simulation "
                             "diverged or never reached the check heading")
        notes.append(f"left out (the prior set's simulation diverged or never reached the check heading): "
                     f"{', '.join(left_out)}")
        keep_obs = ~np.isin(owner, bad)
        targets = tuple(t for i, t in enumerate(targets) if i not in bad)
        y, f0, J_full = y[keep_obs], f0[keep_obs], J_full[keep_obs]
        diverged = diverged[:, [i for i in range(diverged.shape[1]) if i not in bad]]
    J_full = np.nan_to_num(J_full)  # a diverged perturbation: that coefficient's slope taken as 0 (reported)
    if diverged[1:].any():
        notes.append(f"{int(diverged[1:].sum())} perturbed simulations diverged; their slopes were taken as zero")
    return targets, y, f0, J_full, left_out, notes


def _fitted_directions(J_full, w, min_information, max_directions, P):
    """The eigenvalues of the data information matrix F = P J^T W J P (descending; P a projector on the directions
    that may be fitted) and the eigenvectors fitted: eigenvalue above ``min_information``, at most
    ``max_directions``."""
    F = P @ (J_full.T @ (w[:, None] * J_full)) @ P
    lam, U = np.linalg.eigh(F)
    order = np.argsort(lam)[::-1]
    lam, U = lam[order], U[:, order]
    keep = int(np.sum(lam > min_information))
    if max_directions is not None:
        keep = min(keep, int(max_directions))
    return lam, U[:, :keep]


def _warm_start(slopes, V, z, f0, J_full):
    """The previous pass's optimum projected on this pass's directions ``V``, its indices and their slopes
    (the prior's, where the projection is zero or its simulation fails)."""
    keep = V.shape[1]
    a = V.T @ z
    if keep and np.any(a):
        f, J, _ = slopes(V @ a, V)
        if not np.all(np.isfinite(f)):
            a, f, J = np.zeros(keep), f0, J_full @ V
        J = np.nan_to_num(J)
    else:
        a, f, J = np.zeros(keep), f0, J_full @ V
    return a, f, J


def _levenberg_marquardt(slopes, V, y, w, a, f, J, max_iterations):
    """Levenberg-Marquardt on the regularised cost sum w (f - y)^2 + |a|^2 along the directions ``V``."""
    keep = V.shape[1]
    mu = 1e-2
    cost = float(np.sum(w * (f - y) ** 2) + a @ a)
    for _ in range(max_iterations):
        if keep == 0:
            break
        g = J.T @ (w * (f - y)) + a
        H = J.T @ (w[:, None] * J) + np.eye(keep)
        step = -np.linalg.solve(H + mu * np.diag(np.diag(H)), g)
        a_new = a + step
        f_new, J_new, _ = slopes(V @ a_new, V)
        new_cost = float(np.sum(w * (f_new - y) ** 2) + a_new @ a_new) if np.all(np.isfinite(f_new)) else np.inf
        if new_cost < cost:
            converged = cost - new_cost < 1e-4 * cost
            a, f, J, cost, mu = a_new, f_new, np.nan_to_num(J_new), new_cost, mu / 3
            if converged:
                break
        else:
            mu *= 10
    return a, f, J


def _student_weights(e, disc: dict, kinds, rel, nu: float | None) -> np.ndarray:
    """Each residual's weight when the residuals are Student-t with ``nu`` degrees of freedom and scale the kind's
    discrepancy: (nu + 1) / (nu + t^2), t the residual in units of that scale (the E step of the t distribution as a
    scale mixture of normals; Lange, Little & Taylor 1989). All 1 with ``nu`` None: Gaussian residuals."""
    if nu is None:
        return np.ones(len(kinds))
    t = e / rel / np.array([disc[k] for k in kinds])
    return (nu + 1.0) / (nu + t ** 2)


def _update_discrepancy(disc: dict, e, J, w, kinds, rel, u, nu: float | None, prior: dict) -> tuple[np.ndarray, dict]:
    """Re-estimate ``disc`` (in place) from the residuals ``e`` at the optimum, each in units of its relative size
    ``rel`` (1 without the discrepancy scaling) and weighted by ``u`` (:func:`_student_weights`), with ``NU0``
    pseudo-observations at ``prior`` (each kind's prior standard deviation); returns the
    leave-one-out residuals of the linearised, regularised fit, e_i / (1 - h_ii), and the degrees of freedom per kind
    (with Student-t residuals of ``nu`` degrees of freedom, at most ``nu``: the band's draw has the residuals' tails)."""
    keep = J.shape[1]
    Hk = J.T @ (w[:, None] * J) + np.eye(keep)
    h = np.einsum("ij,jk,ik->i", J, np.linalg.inv(Hk), J) * w if keep else np.zeros_like(e)
    leverage = np.clip(1.0 - h, 1e-3, None)
    loo = e / leverage
    dof = {}
    for k in dict.fromkeys(kinds):  # in the observations' order (a set's would change between processes)
        # E[e_i^2] = sigma^2 (1 - h_ii): the residuals at the optimum, corrected by their leverage, estimate the
        # discrepancy alone (the leave-one-out residuals would hold the parameter error too, which the
        # prediction adds from the posterior)
        sel = np.array([kk == k for kk in kinds])
        n_k = float(np.sum(leverage[sel]))
        disc[k] = math.sqrt((NU0 * prior[k] ** 2 + float(np.sum(u[sel] * (e[sel] / rel[sel]) ** 2)))
                            / (NU0 + n_k))
        dof[k] = NU0 + n_k if nu is None else min(NU0 + n_k, nu)
    return loo, dof
