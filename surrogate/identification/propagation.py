"""Covariance of a sequential least-squares identification, propagated through the whole sequence.

Regression s solves ``beta_s = P_s y_s`` with ``P_s = (A^T W A)^-1 A^T W``; its target and design
hold coefficients of earlier regressions (R'_0 in rudder-X; t_P, t_R, a_H, a_H x'_H in the hull
regressions) and measured regressors (T', F'_N). Linearised, the error of every coefficient is a
linear map of the rows' effective errors ``e_s`` (the part of y_s - A_s beta_s that is noise):

    d beta_s = P_s (e_s + D_s d theta_earlier),     D_s = d residual_s / d theta_earlier,

so ``d theta = M e`` and ``Cov(theta) = M Cov(e) M^T``, mapped to the identified coefficients
by the Jacobian of x'_H = a_H_x_H / a_H. Per-stage covariances alone would miss the part of, for
example, Y'_v's error that comes from a_H.

``Cov(e)`` per row is ``kappa_s kappa_t sum_c (dr_s/dd_c)(dr_t/dd_c) sigma_c^2`` over the measured
channels c both regressions read (regressions on the same rows share the F'_N and T' errors; rows of
different tests are independent), with sigma_c per row:

- *from residuals* (default): the noise :func:`surrogate.identification.noise_model.estimate_noise`
  estimates from every regression's residuals (relative and absolute levels per channel, each
  regression's scale kappa_s^2, moderated towards one common scale); a regression with no residual
  degrees of freedom (a single resistance row) has its channel's levels at its own force. Intervals
  use Student's t with Welch-Satterthwaite degrees of freedom per coefficient.
- *known noise* (``noise``: sigma per channel, kappa = 1): normal intervals.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mmg.tank.virtual_tank import MeasurementModel
from surrogate.identification.noise_model import NoiseEstimate, estimate_noise
from surrogate.identification.pipeline import PipelineFit, channel_derivatives, solver_for, upstream_derivatives
from surrogate.identification.stages import Sequence, mmg_sequence


@dataclass
class Propagated:
    """Covariance over ``names`` (identified coefficients), degrees of freedom and notes."""

    names: list
    covariance: np.ndarray
    dof: np.ndarray
    notes: list


def identified_names(raw_fitted) -> list[str]:
    """The MMG coefficients whose regressions were all run (x'_H needs a_H and a_H_x_H)."""
    return mmg_sequence().identified_names(raw_fitted)


def propagate(fit: PipelineFit, solver, noise: MeasurementModel | NoiseEstimate | None = None,
              sequence: Sequence | None = None) -> Propagated:
    """Linearised covariance of the identified coefficients of a least-squares ``fit`` (module docstring),
    reported as ``sequence`` reports them (default the MMG identification's). ``noise``: None (estimated from
    the fit's residuals), an estimate (:class:`~surrogate.identification.noise_model.NoiseEstimate`) or a known
    noise."""
    sequence = mmg_sequence() if sequence is None else sequence
    stages = fit.stages
    known = fit.known
    raw_names = fit.fitted_names
    M, offsets = _error_map(stages, solver, known, raw_names)
    estimated = not isinstance(noise, MeasurementModel)
    if noise is None:
        noise = estimate_noise(fit, solver)
    if estimated:
        model = noise.model
        kappa = np.array([np.sqrt(noise.scale.get(s.regression.name, 1.0)) for s in stages])
        dof_stage = np.array([noise.dof.get(s.regression.name, np.inf) for s in stages])
        notes = [noise.describe(), *noise.notes]
    else:
        model, kappa, dof_stage, notes = noise, np.ones(len(stages)), np.full(len(stages), np.inf), []
    blocks = _error_blocks(stages, known, model, kappa)
    names = sequence.identified_names(raw_names)
    H = sequence.final_jacobian(known, raw_names, names)
    L = H @ M
    cols = [slice(offsets[k], offsets[k] + s.A.shape[0]) for k, s in enumerate(stages)]
    cov = _block_covariance(L, cols, blocks, blocks)
    if estimated:
        dof = _welch_satterthwaite(stages, L, cols, blocks, dof_stage, np.diag(cov))
    else:
        dof = np.full(len(names), np.inf)
    return Propagated(names, cov, dof, notes)


def _error_map(stages, solver, known: dict, raw_names) -> tuple[np.ndarray, list[int]]:
    """``M`` with d theta = M e over the rows' effective errors e of every stage, and each stage's first row in e."""
    index, start = {}, 0
    for s in stages:
        index[s.regression.name] = slice(start, start + len(s.regression.coefficients))
        start += len(s.regression.coefficients)
    offsets, N = [], 0
    for s in stages:
        offsets.append(N)
        N += s.A.shape[0]
    M = np.zeros((len(raw_names), N))
    for k, s in enumerate(stages):
        P = solver_for(solver, s.regression).projection(s.A, s.weights)
        D = upstream_derivatives(s, known, raw_names)
        rows = index[s.regression.name]
        M[rows] = (P @ D) @ M  # P (e_s + D d theta): d theta = M e, built stage by stage
        M[rows, offsets[k]:offsets[k] + s.A.shape[0]] += P
    return M, offsets


def _error_blocks(stages, known: dict, model: MeasurementModel, kappa: np.ndarray) -> dict:
    """Cov(e) (module docstring) under the channel noise ``model``, regression k's rows scaled by ``kappa[k]``:
    ``{(k, j): the diagonal of block (k, j)}`` for the regressions on the same rows."""
    blocks: dict[tuple[int, int], np.ndarray] = {}
    derivs = [channel_derivatives(s, known) for s in stages]
    for k, s in enumerate(stages):
        for j in range(k + 1):
            t = stages[j]
            if t.group is not s.group:
                continue
            c = np.zeros(s.A.shape[0])
            # the channels in regression k's order: a set's order follows the strings' hashes, which differ from one
            # process to the next, and so would the last bits of the sum
            for ch in (ch for ch in derivs[k] if ch in derivs[j]):
                c += derivs[k][ch] * derivs[j][ch] * model.sigma(ch, s.group.data[ch]) ** 2
            blocks[k, j] = blocks[j, k] = kappa[k] * kappa[j] * c
    return blocks


def _block_covariance(L: np.ndarray, cols, blocks: dict, pairs) -> np.ndarray:
    """sum over the block pairs (k, j) of L_k diag(Cov(e)_kj) L_j^T.

    Cov(e) is diagonal within and between regressions on the same rows, zero elsewhere: ``blocks`` holds it
    as {(k, j): the diagonal of block (k, j)}, never as the dense (rows x rows) matrix.
    """
    out = np.zeros((L.shape[0], L.shape[0]))
    for k, j in pairs:
        out += (L[:, cols[k]] * blocks[k, j]) @ L[:, cols[j]].T
    return out


def _welch_satterthwaite(stages, L: np.ndarray, cols, blocks: dict, dof_stage: np.ndarray,
                         total: np.ndarray) -> np.ndarray:
    """Degrees of freedom per coefficient, Welch-Satterthwaite over the independent row groups: a group's
    contribution to a coefficient counts with the smallest dof among its regressions that carry it. Groups whose
    scales were pooled share one estimate, so no coefficient has more dof than the most any regression has."""
    group_names = list(dict.fromkeys(s.regression.group for s in stages))
    parts = np.zeros((L.shape[0], len(group_names)))
    part_dof = np.full((L.shape[0], len(group_names)), np.inf)
    for g_i, g in enumerate(group_names):
        members = [k for k, s in enumerate(stages) if s.regression.group == g]
        pairs = [kj for kj in blocks if kj[0] in members and kj[1] in members]
        parts[:, g_i] = np.diag(_block_covariance(L, cols, blocks, pairs))
        for k in members:
            carries = np.any(L[:, cols[k]] != 0.0, axis=1)
            part_dof[carries, g_i] = np.minimum(part_dof[carries, g_i], dof_stage[k])
    with np.errstate(divide="ignore", invalid="ignore"):
        denom = np.sum(np.where(np.isfinite(part_dof), parts**2 / part_dof, 0.0), axis=1)
        dof = np.where(denom > 0, total**2 / denom, np.inf)
    return np.clip(dof, 1.0, np.max(dof_stage))
