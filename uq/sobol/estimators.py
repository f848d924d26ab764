"""SALib's Sobol estimators over one output column at a time: first-order ``S1`` and total ``ST``
indices (Saltelli et al. 2010, Comput. Phys. Commun. 181:259) and, on request, second-order ``S2``
(Saltelli 2002), each with a bootstrap half-width ``*_conf`` (normal approximation over
``num_resamples`` resamples). A design block with a NaN (a failed run) is left out, so each output is
analysed on the base points whose whole block of runs succeeded."""

from __future__ import annotations

import functools
import warnings

import numpy as np


def bootstrap_seed(seed: int) -> int:
    # SALib's analyze treats seed=0 as "no seed": derive a non-zero one from the campaign's seed.
    return int(np.random.SeedSequence([seed, 7]).generate_state(1)[0]) or 1


def first_and_total_order(y: np.ndarray, d: int, num_resamples: int, conf_level: float, seed: int) -> dict:
    """SALib's ``analyze.sobol`` without second order, computed the same way with each resample drawn once.

    Saltelli et al. 2010 estimators on the normalised output, bootstrap half-widths ``Z std``: the
    same draws (``default_rng(seed).integers``), the same arithmetic per index, so the same numbers
    as SALib's (tests/uq/test_sobol.py), without SALib's re-gathering of the resampled base points
    and their variance for every coordinate (which made the analysis outlast the campaign's runs).
    Each resample's mean is a product with its draw counts (:func:`_draw_counts`, one matrix product for all
    coordinates): the indices as before to the bit, their half-widths to rounding (1e-15).
    """
    from scipy.special import ndtri  # norm.ppf's own, without importing scipy.stats (half a second per worker)

    step = d + 2
    n = y.size // step
    y = (y - y.mean()) / y.std()
    A, B = y[0 : y.size : step], y[step - 1 : y.size : step]
    AB = y[: n * step].reshape(n, step)[:, 1 : d + 1]
    counts = _draw_counts(n, num_resamples, seed)  # (resample, base point): how often each point is drawn
    Z = ndtri(0.5 + conf_level / 2)
    eps = np.finfo(float).eps
    both = np.r_[A, B]
    drawn = counts.sum(axis=0) > 0
    var_diff = np.ptp(np.r_[A[drawn], B[drawn]])  # the range of the resampled values
    constant, constant_r = np.ptp(both) <= eps, var_diff <= eps
    var = np.var(both, axis=0)
    mean_r = (counts @ A + counts @ B) / (2 * n)
    var_r = (counts @ (A * A) + counts @ (B * B)) / (2 * n) - mean_r**2

    def ratio(num, den, flat):
        if flat:
            return np.zeros(np.broadcast_shapes(np.shape(num), np.shape(den)), dtype=np.float64)
        den = np.broadcast_to(den, np.shape(num))
        return np.divide(num, den, out=np.zeros(np.shape(num), dtype=np.float64), where=den > eps)

    out = {k: np.zeros(d) for k in ("S1", "S1_conf", "ST", "ST_conf")}
    for j in range(d):
        ab = AB[:, j]
        out["S1"][j] = ratio(np.mean(B * (ab - A), axis=0), var, constant)
        out["ST"][j] = ratio(0.5 * np.mean((A - ab) ** 2, axis=0), var, constant)
    if var_diff != 0.0:
        first = counts @ (B[:, None] * (AB - A[:, None])) / n  # (resample, coordinate)
        total = counts @ (0.5 * (A[:, None] - AB) ** 2) / n
        out["S1_conf"] = Z * ratio(first, var_r[:, None], constant_r).std(axis=0, ddof=1)
        out["ST_conf"] = Z * ratio(total, var_r[:, None], constant_r).std(axis=0, ddof=1)
    return out


def _draw_counts(n: int, num_resamples: int, seed: int) -> np.ndarray:
    """``(num_resamples, n)``: how often each of ``n`` base points is drawn in each bootstrap resample of SALib's
    draws (``default_rng(seed).integers(n, size=(n, num_resamples))``); the same for every output of a design, so
    kept (seed 0: SALib's unseeded draws, new each time)."""
    if not seed:
        return _counts(np.random.randint(n, size=(n, num_resamples)), n)
    return _seeded_counts(int(n), int(num_resamples), int(seed))


@functools.lru_cache(maxsize=8)
def _seeded_counts(n: int, num_resamples: int, seed: int) -> np.ndarray:
    counts = _counts(np.random.default_rng(seed).integers(n, size=(n, num_resamples)), n)
    counts.setflags(write=False)
    return counts


def _counts(draws: np.ndarray, n: int) -> np.ndarray:
    k = draws.shape[1]
    flat = (draws + n * np.arange(k)[None, :]).ravel()
    return np.bincount(flat, minlength=n * k).reshape(k, n).astype(float)


def analyze_column(problem: dict, y: np.ndarray, step: int, second_order: bool, num_resamples: int, conf_level: float, seed: int):
    """SALib indices of one output column over the design's rows; blocks with a NaN are dropped."""
    d = len(problem["names"]) if not problem.get("groups") else len(dict.fromkeys(problem["groups"]))
    blocks = y.reshape(-1, step)
    ok = np.isfinite(blocks).all(axis=1)
    n_used = int(ok.sum())
    nan = {"S1": np.full(d, np.nan), "S1_conf": np.full(d, np.nan), "ST": np.full(d, np.nan), "ST_conf": np.full(d, np.nan)}
    if second_order:
        nan.update(S2=np.full((d, d), np.nan), S2_conf=np.full((d, d), np.nan))
    used = blocks[ok]
    ab = np.concatenate([used[:, 0], used[:, -1]]) if n_used else np.zeros(0)
    moments = (float(ab.mean()) if n_used else np.nan, float(ab.var(ddof=1)) if n_used > 1 else np.nan)
    if n_used < 2 or np.ptp(used) == 0.0:
        return nan, n_used, moments
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        if second_order:
            from SALib.analyze import sobol as sobol_analyze  # here: SALib brings scipy.stats, seconds to import

            result = sobol_analyze.analyze(problem, used.reshape(-1), calc_second_order=True,
                                           num_resamples=num_resamples, conf_level=conf_level, seed=seed)
        else:
            result = first_and_total_order(used.reshape(-1), d, num_resamples, conf_level, seed)
    return {k: np.asarray(result[k], dtype=float) for k in nan}, n_used, moments


def analyze_columns(task):
    """Worker task: SALib analyses of a batch of output columns ``Y[row, column]``."""
    problem, columns, step, second_order, num_resamples, conf_level, seed = task
    return [analyze_column(problem, columns[:, j], step, second_order, num_resamples, conf_level, seed)
            for j in range(columns.shape[1])]
