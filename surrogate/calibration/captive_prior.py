"""A captive identification as the prior of the index fit: mean and covariance of the coefficients it moves.

:func:`captive_prior` makes it from the HMRI captive tests, the virtual tank or a coefficient file
with a ``[covariance]``; :meth:`CaptivePrior.extended` adds coefficients captive tests do not
identify, at an assumed relative standard deviation; :func:`whitening` gives the root L of its
covariance (L L^T = Cov) in which the fit works.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from mmg.coefficients import Coefficients
from mmg.ship import Ship

ASSUMED_RELATIVE_STD = 0.10
"""Prior std of a coefficient the captive tests do not identify, relative to its value (an assumption)."""


@dataclass(frozen=True)
class CaptivePrior:
    """A captive identification as a prior: the full set ``base``, and mean and covariance of ``names``."""

    base: Coefficients
    names: tuple[str, ...]
    covariance: np.ndarray
    label: str

    @property
    def mean(self) -> np.ndarray:
        return np.array([self.base.column(n)[0] for n in self.names])

    def sample(self, n: int, seed: int) -> Coefficients:
        """``n`` seeded draws from the prior (a full coefficient batch); without names, the base repeated."""
        rng = np.random.default_rng(np.random.SeedSequence(int(seed)))
        theta = self.mean + rng.standard_normal((int(n), len(self.names))) @ whitening(self).T
        return self.base.repeat(int(n)).replace(**{n_: theta[:, j] for j, n_ in enumerate(self.names)})

    def subset(self, names) -> "CaptivePrior":
        """The marginal prior of ``names`` (the others stay at their values); unknown names are ignored."""
        keep = [self.names.index(n) for n in names if n in self.names]
        return CaptivePrior(self.base, tuple(self.names[i] for i in keep), self.covariance[np.ix_(keep, keep)],
                            self.label)

    def extended(self, names, relative: float = ASSUMED_RELATIVE_STD) -> "CaptivePrior":
        """The prior with independent normals for ``names`` it lacks: ``relative`` x |value| (an assumption,
        for coefficients captive tests do not identify, such as gamma_R; said in the label)."""
        extra = [n for n in names if n not in self.names]
        if not extra:
            return self
        std = np.array([relative * abs(self.base.column(n)[0]) for n in extra])
        cov = np.zeros((len(self.names) + len(extra),) * 2)
        cov[:len(self.names), :len(self.names)] = self.covariance
        cov[len(self.names):, len(self.names):] = np.diag(std ** 2)
        return CaptivePrior(self.base, self.names + tuple(extra), cov,
                            f"{self.label}; {', '.join(extra)}: {relative:.0%} of the value (assumed)")

    def with_normals(self, normals: dict, label: str) -> "CaptivePrior":
        """The prior with independent normals ``{name: (mean, std)}`` for names it lacks, their means put into the
        base set (e.g. the single screw's asymmetry of :mod:`surrogate.identification.asymmetry`, which the set may
        not have); ``label`` says where they come from."""
        extra = [n for n in normals if n not in self.names]
        if not extra:
            return self
        cov = np.zeros((len(self.names) + len(extra),) * 2)
        cov[:len(self.names), :len(self.names)] = self.covariance
        cov[len(self.names):, len(self.names):] = np.diag([float(normals[n][1]) ** 2 for n in extra])
        base = self.base.replace(**{n: float(normals[n][0]) for n in extra})
        return CaptivePrior(base, self.names + tuple(extra), cov, f"{self.label}; {label}")

    def truncated(self, ranges: dict, label: str) -> "CaptivePrior":
        """The Gaussian nearest the prior truncated to ``ranges`` ``{name: (low, high)}`` (names it lacks are
        ignored): one range at a time, the mean and covariance of the normal truncated in that coordinate, exact for
        one range (the others follow by their regression on it, as a Gaussian's do), the moments matched after each
        (assumed density filtering; Minka 2001, Expectation propagation, UAI). ``label`` says which ranges."""
        from scipy.stats import truncnorm

        mean, cov = self.mean.astype(float), self.covariance.astype(float).copy()
        for name, (low, high) in ranges.items():
            if name not in self.names:
                continue
            j = self.names.index(name)
            sd = math.sqrt(cov[j, j])
            a, b = (float(low) - mean[j]) / sd, (float(high) - mean[j]) / sd
            if not a < b:
                raise ValueError(f"range of {name} [{low}, {high}]: expected low < high")
            m, v = truncnorm.stats(a, b, loc=mean[j], scale=sd, moments="mv")
            gain = cov[:, j] / cov[j, j]  # the regression of every coefficient on this one
            mean = mean + gain * (float(m) - mean[j])
            cov = cov - np.outer(gain, gain) * (cov[j, j] - float(v))
        base = self.base.replace(**{n: float(mean[k]) for k, n in enumerate(self.names)})
        return CaptivePrior(base, self.names, 0.5 * (cov + cov.T), f"{self.label}; {label}")

    def scaled(self, factor: float) -> "CaptivePrior":
        """The prior with every standard deviation multiplied by ``factor`` (the captive-to-free-running scale)."""
        return CaptivePrior(self.base, self.names, self.covariance * float(factor) ** 2,
                            f"{self.label}; std x {factor:g}")

    @classmethod
    def from_estimator(cls, estimator, ship: Ship, label: str) -> "CaptivePrior":
        """The identified coefficients of a fitted identifier, on ``ship``'s full set."""
        cov = estimator.covariance_
        values = estimator.coefficients_
        names = tuple(n for n in cov.index if np.isfinite(cov.loc[n, n])
                      and math.sqrt(max(cov.loc[n, n], 0.0)) > 1e-9 * max(abs(values[n]), 1e-6))
        base = ship.coefficients.replace(**{n: float(values[n]) for n in values.index})
        return cls(base, names, cov.loc[list(names), list(names)].to_numpy(dtype=float), label)

    @classmethod
    def from_file(cls, path, ship: Ship) -> "CaptivePrior":
        """A coefficient file with a ``[covariance]`` (:mod:`mmg.io.coeffile`), on ``ship``'s full set."""
        from mmg.io import coeffile

        from mmg.io.datasets import check_recorded_ship

        cf = coeffile.read(path)
        if cf.covariance is None:
            raise ValueError(f"{path}: a prior needs a [covariance] table (as mmguq identify --method lsq writes)")
        check_recorded_ship(cf.ship, ship.name, f"prior {path}")
        names, cov = cf.covariance
        cov = np.asarray(cov, dtype=float)
        zero = [n for n, v in zip(names, np.diag(cov)) if not v > 0]
        if zero:
            raise ValueError(f"prior {path}: {', '.join(zero)} has variance 0 in [covariance]: a prior needs a "
                             "positive variance for every coefficient it lists (leave a fixed one out)")
        try:
            np.linalg.cholesky(cov)
        except np.linalg.LinAlgError:
            raise ValueError(f"prior {path}: [covariance] is not positive definite (rank "
                             f"{np.linalg.matrix_rank(cov)} of {len(names)}): a prior needs every combination of "
                             f"{', '.join(names)} to have a variance (perfectly correlated coefficients do not)") from None
        return cls(ship.coefficients.replace(**cf.values), tuple(names), cov, str(path))


def plausible_prior(prior: CaptivePrior) -> CaptivePrior:
    """``prior`` truncated to the merchant-hull plausibility ranges of the coefficients it has
    (:func:`mmg.io.plausibility.merchant_hull_ranges`; :meth:`CaptivePrior.truncated`): for the HMRI least squares,
    whose x'_H = -0.943 lies aft of the stern, x'_H is drawn into [-0.5, 0] and a'_H, correlated with it, follows."""
    from mmg.io.plausibility import RANGES_FILE, merchant_hull_ranges

    ranges = {n: r[:2] for n, r in merchant_hull_ranges().items() if n in prior.names}
    return prior.truncated(ranges, f"truncated to the plausible ranges of {', '.join(ranges)} ({RANGES_FILE})")


def captive_prior(source, ship: Ship, seed: int = 1) -> CaptivePrior:
    """The prior of ``source``: ``"hmri"`` (least squares on the HMRI captive tests, rudder forces in
    rudder axes, as ``mmguq identify hmri``), ``"virtual"`` (least squares on the virtual tank's
    paper plan of ``ship`` with 2 % + 1e-4 noise, ``seed``), or a coefficient file with a covariance."""
    from surrogate.identification.least_squares import LeastSquares

    if source == "hmri":
        from mmg.io.hmri import read_hmri

        return CaptivePrior.from_estimator(LeastSquares(rudder_force="rudder_axes").fit(read_hmri()), ship,
                                           "HMRI captive tests, least squares")
    if source == "virtual":
        from mmg.tank.virtual_tank import MeasurementModel, virtual_captive_test

        frame = virtual_captive_test(ship, measurement=MeasurementModel(relative=0.02, absolute=1e-4), seed=seed)
        return CaptivePrior.from_estimator(LeastSquares(ship=ship).fit(frame), ship,
                                           f"virtual tank of {ship.coefficient_set}, least squares (seed {seed})")
    from pathlib import Path

    if not Path(str(source)).is_file():
        raise ValueError(f"prior {source!r}: neither hmri, virtual nor a coefficient file (no such file)")
    return CaptivePrior.from_file(source, ship)


def whitening(prior: CaptivePrior) -> np.ndarray:
    """The root L of the prior's covariance, L L^T = Cov, from its correlation's eigen-decomposition (tiny
    eigenvalues floored): the fit's whitened coordinates are z = L^-1 (theta - theta_0)."""
    cov = prior.covariance
    if not len(prior.names):
        return np.zeros((0, 0))
    scale = np.sqrt(np.diag(cov))
    corr = cov / np.outer(scale, scale)
    w, V = np.linalg.eigh(corr)
    w = np.maximum(w, 1e-10 * w.max())  # a rank-deficient captive covariance: keep its tiny directions tiny
    return scale[:, None] * (V * np.sqrt(w))  # L with L L^T = cov (to the floor)
