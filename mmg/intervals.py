"""The one rule for a 95 % interval from samples, used by every command and report.

An empirical 95 % interval takes the 2.5 and 97.5 percentiles of the valid samples; it rests on data only when
each tail holds at least one sample beyond it, so it needs at least :data:`MIN_SAMPLES_95` = 40 valid samples
(0.025 x 40 = 1). With fewer, what can be stated is the range of the samples themselves, and it is called
that (``kind == "range"``), never an interval. Where each sample stands for a known distribution about it (a
posterior draw plus a Student-t model-form discrepancy), :func:`mixture_interval` gives the interval of their mixture
exactly, under the same rule on the number of samples.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

MIN_SAMPLES_95 = 40
"""Fewest valid samples (or distinct ensemble members) for a 95 % interval: one sample beyond each 2.5 % tail."""


@dataclass(frozen=True)
class SampleInterval:
    """``lower``/``upper`` of ``n`` valid samples: a percentile ``interval`` at ``level``, or the samples' ``range``
    where they are too few for one (``kind``); NaN bounds and ``kind == "none"`` for no valid sample."""

    lower: float
    upper: float
    kind: str
    n: int
    level: float

    @property
    def is_interval(self) -> bool:
        return self.kind == "interval"

    def describe(self) -> str:
        """What the bounds are, in words (``"95 % interval of 4096 samples"``, ``"range of 8 samples"``)."""
        if self.kind == "interval":
            return f"{100 * self.level:g} % interval of {self.n} samples"
        if self.kind == "range":
            return f"range of {self.n} samples (fewer than {min_samples(self.level)}: no {100 * self.level:g} % interval)"
        return "no valid sample"


def min_samples(level: float = 0.95) -> int:
    """Fewest samples for a central ``level`` interval with one sample beyond each tail (40 for 95 %)."""
    if not 0.0 < level < 1.0:
        raise ValueError(f"an interval's level must lie between 0 and 1, got {level!r}")
    return int(np.ceil(2.0 / (1.0 - level) - 1e-9))


def percentile_interval(values, level: float = 0.95) -> SampleInterval:
    """The central ``level`` interval of the finite ``values`` (linear percentiles), or their range when fewer
    than :func:`min_samples` of them are valid (see the module docstring)."""
    x = np.asarray(values, dtype=float).ravel()
    x = x[np.isfinite(x)]
    if x.size == 0:
        return SampleInterval(np.nan, np.nan, "none", 0, level)
    if x.size < min_samples(level):
        return SampleInterval(float(x.min()), float(x.max()), "range", int(x.size), level)
    tail = 50.0 * (1.0 - level)
    lower, upper = np.percentile(x, [tail, 100.0 - tail])
    return SampleInterval(float(lower), float(upper), "interval", int(x.size), level)


def mixture_interval(centres, scale: float, dof: float = np.inf, level: float = 0.95, draws=None) -> SampleInterval:
    """The central ``level`` interval of ``centre + scale * e`` over the finite ``centres``, e a Student-t with
    ``dof`` degrees of freedom (normal where infinite), found exactly rather than by drawing e: the quantiles of the
    equal mixture of the centres' scaled distributions, where its distribution function, the mean of
    F((x - centre) / scale), reaches (1 - level) / 2 and (1 + level) / 2 (Brent's method). So a band's model-form part
    adds no sampling noise of its own; what remains is the centres'. With ``scale`` 0 it is the centres'
    :func:`percentile_interval`. With fewer valid centres than :func:`min_samples` there is no interval: the
    :func:`percentile_interval` rule's range of ``draws`` (each centre plus a drawn e; the centres where not given)."""
    from scipy import optimize, stats

    if not (scale >= 0 and np.isfinite(scale)):
        raise ValueError(f"a mixture interval's scale must be a finite number >= 0, got {scale!r}")
    if not dof > 0:
        raise ValueError(f"a mixture interval's degrees of freedom must be positive, got {dof!r}")
    c = np.asarray(centres, dtype=float).ravel()
    c = c[np.isfinite(c)]
    if scale == 0:
        return percentile_interval(c, level)
    if c.size < min_samples(level):
        return percentile_interval(c if draws is None else draws, level)
    dist = stats.t(dof) if np.isfinite(dof) else stats.norm()
    q = (1.0 - level) / 2.0

    def end(p: float) -> float:
        z = float(dist.ppf(p))
        a, b = float(c.min() + scale * z), float(c.max() + scale * z)  # F(a) <= p <= F(b): each term is <= / >= p
        if a == b:
            return a
        return optimize.brentq(lambda x: float(np.mean(dist.cdf((x - c) / scale))) - p, a, b,
                               xtol=1e-12 * scale, rtol=4 * np.finfo(float).eps)

    return SampleInterval(end(q), end(1.0 - q), "interval", int(c.size), level)
