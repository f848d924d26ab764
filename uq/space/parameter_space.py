"""Parameter spaces: which coefficients vary, and how; sampled as :class:`mmg.Coefficients` batches.

A space holds a full nominal coefficient set (``base``: every simulator parameter) and the
distributions of the varied ones (:mod:`uq.space.distributions`): one marginal per independent
coefficient (uniform, normal) and one joint object per correlated block (a multivariate normal, an
ensemble). The space's ``names`` are theirs, in order; its ``kind`` is theirs when they share one
(``uniform``, ``normal``, ``mvnormal``, ``ensemble``), else ``mixed``.

Sobol sampling works on the unit cube ``u`` in ``[0, 1]^D`` (:meth:`ParameterSpace.from_unit`), each
distribution mapping its own columns; a correlated one is sampled in decorrelated coordinates, so a
Sobol index's meaning depends on the order of its coefficients (:attr:`ParameterSpace.coordinates`).
Indices of groups of coordinates are free of that order whenever the groups are mutually independent; a
space reports its largest correlation across groups (:meth:`ParameterSpace.cross_group_correlation`) so a
report can say which case holds.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Iterable, Mapping

import numpy as np

from mmg.io import coeffile
from mmg.coefficients import GROUPS, Coefficients
from mmg.environment import ENVIRONMENT_GROUPS
from uq.seeds import check_seed
from uq.space.correlated import Ensemble, MultivariateNormal
from uq.space.distributions import MIXED, common_kind
from uq.space.file_uncertainty import file_distributions, space_file
from uq.space.identification import identified_distribution
from uq.space.marginals import Uniform, salib_marginals
from uq.space.spreads import spread_marginals

# Monte Carlo draws come in fixed blocks, each from its own seeded stream, so that any range of
# rows is reproducible on its own: sample(n, seed)[a:b] == sample_rows(a, b, seed).
_BLOCK = 4096


@dataclass(frozen=True, eq=False)
class ParameterSpace:
    """The ``distributions`` of some coefficients of a full nominal set ``base``; see the module docstring.

    Build one with :meth:`from_spread`, :meth:`from_bounds`, :meth:`from_normal`,
    :meth:`from_ensemble`, :meth:`from_salib_problem`, :meth:`from_identification` or :meth:`from_file`.
    """

    base: Coefficients
    distributions: tuple
    description: str = ""
    names: tuple[str, ...] = field(init=False)

    def __post_init__(self):
        object.__setattr__(self, "distributions", tuple(self.distributions))
        if self.base.n_samples != 1:
            raise ValueError(f"a parameter space's base is one coefficient set, got {self.base.n_samples} samples")
        names = tuple(n for d in self.distributions for n in d.names)
        object.__setattr__(self, "names", names)
        unknown = [n for n in names if n not in self.base]
        if unknown:
            raise ValueError(
                f"varied coefficients {', '.join(unknown)} are not in the base set (it has: {', '.join(self.base.names)})"
            )
        if not names:
            raise ValueError("a parameter space needs at least one varied coefficient")
        if len(set(names)) != len(names):
            raise ValueError(f"varied coefficients repeat: {sorted({n for n in names if names.count(n) > 1})}")

    # --- constructors ---------------------------------------------------------------------

    @classmethod
    def from_spread(cls, base: Coefficients, spread: float | str | Mapping[str, float] = 0.1,
                    names: Iterable[str] | None = None, kind: str = "uniform") -> "ParameterSpace":
        """A box (``uniform``: nominal +- spread x |nominal|) or independent normals (``normal``:
        standard deviation spread x |nominal|) around ``base``.

        ``spread`` is one fraction (``0.1``, ``"10%"``) for every coefficient in ``names`` (default:
        all of ``base``), or a mapping from group names (:data:`mmg.coefficients.GROUPS`: ``hull-Y``,
        ``rudder``, ...) and coefficient names to fractions; a coefficient's own entry wins over its
        group's, and with a mapping only the coefficients it covers vary. Coefficients whose nominal
        value is 0 cannot take a relative spread and are left fixed (say so in ``description``).
        """
        return cls(base, *spread_marginals(base, spread, names, kind))

    @classmethod
    def from_bounds(cls, base: Coefficients, bounds: Mapping[str, tuple[float, float]], description: str = "") -> "ParameterSpace":
        """Independent uniforms on explicit ``{name: (lower, upper)}`` bounds."""
        names = tuple(bounds)
        lo = np.array([float(bounds[n][0]) for n in names])
        hi = np.array([float(bounds[n][1]) for n in names])
        return cls(base, Uniform.of(names, lo, hi), description or "explicit bounds (uniform)")

    @classmethod
    def from_normal(cls, mean, cov, names: Iterable[str] | None = None, base: Coefficients | None = None,
                    description: str = "") -> "ParameterSpace":
        """A multivariate normal (an identification result: estimate and covariance).

        ``mean`` is a :class:`Coefficients` of one sample, a ``{name: value}`` mapping or an array
        over ``names``; ``cov`` is over ``names`` (default: the mean's names). ``base`` supplies
        the coefficients that do not vary (default: the mean itself, which must then be a full set).
        """
        base, normal = MultivariateNormal.about(mean, cov, names, base)
        return cls(base, (normal,), description or "multivariate normal (estimate and covariance)")

    @classmethod
    def from_ensemble(cls, members: Coefficients, base: Coefficients | None = None, names: Iterable[str] | None = None,
                      description: str = "") -> "ParameterSpace":
        """An identification ensemble: ``members`` is a batch, one sample per member.

        ``names`` default: the coefficients that differ between members. ``base`` default: the
        members' mean (it supplies the fixed coefficients).
        """
        if names is None:
            names = tuple(n for n in members.names if np.ptp(members.column(n)) > 0)
        if base is None:
            base = Coefficients(members.names, members.values.mean(axis=0))
        return cls(base, (Ensemble.of(members, tuple(names)),), description or f"ensemble of {members.n_samples} members")

    @classmethod
    def from_salib_problem(cls, problem: Mapping, base: Coefficients | None = None) -> "ParameterSpace":
        """A space from a SALib problem (``names``, ``bounds``, optional ``dists``: ``unif`` or ``norm``,
        one per variable, mixed as the problem has them).

        ``unif`` bounds are ``[lower, upper]``, ``norm`` bounds are ``[mean, std]`` (SALib's
        convention). ``base`` supplies fixed coefficients (default: the problem's names only, at the
        centre of each distribution). A problem's ``groups`` are not part of the space; pass them
        to the Sobol functions.
        """
        marginals = salib_marginals(problem)
        if base is None:
            base = Coefficients(tuple(m.name for m in marginals), np.array([m.centre for m in marginals]))
        return cls(base, marginals, f"from a SALib problem ({common_kind(marginals)})")

    @classmethod
    def from_identification(cls, estimator, base: Coefficients | None = None, use: str = "auto") -> "ParameterSpace":
        """A space from a fitted identifier (the :mod:`surrogate` contract: ``coefficients_``,
        ``covariance_``, ``samples_``, ``to_coefficient_set()``).

        ``use="auto"``: its members where it has ``samples_`` (SVM bootstrap fits, an ANN ensemble),
        else the multivariate normal of ``coefficients_`` and ``covariance_`` (least squares);
        ``"samples"`` or ``"covariance"`` choose. Coefficients it did not identify stay at ``base``
        (default: the identifier's full set, its prior for those).
        """
        return cls(*identified_distribution(estimator, base, use))

    @classmethod
    def from_file(cls, path, base: Coefficients | None = None, spread: float | str | Mapping[str, float] | None = None,
                  kind: str = "uniform", manoeuvre: str | None = None) -> "ParameterSpace":
        """A space from a coefficients TOML file (the shipped sets' format plus optional uncertainty;
        :meth:`to_file` writes it).

        The file's ``[coefficients]`` entries are ``name = value`` or ``name = {value = .., std = ..}``.
        With ``spread``, a box or normals around the file's values (:meth:`from_spread`); else the
        file's own uncertainty: a ``[covariance]`` table (``names = [...]``, ``matrix = [[...], ...]``:
        a multivariate normal), an ``[ensemble]`` table (``names``, ``members = [[...], ...]``),
        ``std`` entries (independent normals) or a ``[bounds]`` table (``names``, ``lower``,
        ``upper``: uniform). Coefficients the file lacks come from ``base`` (e.g. the ship's set). ``manoeuvre``:
        the key of the manoeuvre the space is for, which takes the file's set for it where it has one
        (:meth:`mmg.io.coeffile.CoefficientFile.for_manoeuvre`: a calibrated file's turning set).
        """
        cf, source = coeffile.read_for(path, manoeuvre)
        return cls.from_coefficient_file(cf, base=base, spread=spread, kind=kind, source=source)

    @classmethod
    def from_coefficient_file(cls, cf: coeffile.CoefficientFile, base: Coefficients | None = None, spread=None,
                              kind: str = "uniform", source: str = "") -> "ParameterSpace":
        """The space of a read coefficient file (:meth:`from_file`; ``source``, its path, names it)."""
        coef = cf.coefficients
        if base is not None:
            coef = base.replace(**coef.to_dict())
        if spread is not None:
            return cls.from_spread(coef, spread, kind=kind)
        return cls(coef, *file_distributions(cf, coef, source))

    def to_coefficient_file(self, ship: str | None = None) -> coeffile.CoefficientFile:
        """The space as a coefficient file (:mod:`mmg.io.coeffile`) that :meth:`from_coefficient_file` reads back."""
        return space_file(self.base, self.distributions, self.kind, self.description, ship)

    def to_file(self, path, ship: str | None = None) -> Path:
        """Write the space as a coefficient file that :meth:`from_file` reads back (atomically)."""
        return coeffile.write(path, self.to_coefficient_file(ship))

    # --- properties -----------------------------------------------------------------------

    @property
    def kind(self) -> str:
        """The kind its distributions share (``uniform``, ``normal``, ``mvnormal``, ``ensemble``), else ``mixed``."""
        return common_kind(self.distributions)

    @property
    def dimension(self) -> int:
        return len(self.names)

    @property
    def nominal(self) -> np.ndarray:
        """The base values of the varied coefficients."""
        return np.array([self.base.column(n)[0] for n in self.names])

    @property
    def correlated(self) -> bool:
        return any(d.correlated for d in self.distributions)

    @property
    def coordinates(self) -> str:
        """What a Sobol index's ``parameter`` means for this space (for reports and NetCDF attributes)."""
        if not self.correlated:
            return "independent: each coordinate is the coefficient itself"
        return (
            "cholesky: coordinate i is the standardised innovation of coefficient i given coefficients 1..i-1 "
            f"in the order {', '.join(self.names)}; the first coefficient's index is its full index (with what its "
            "correlated partners carry along), a later one's is what it adds beyond the coefficients before it"
        )

    def _joined(self, attribute: str, join=np.concatenate) -> np.ndarray | None:
        """A parameter over all the varied coefficients, where every distribution has it (else None)."""
        parts = [getattr(d, attribute, None) for d in self.distributions]
        return None if any(p is None for p in parts) else join([np.atleast_1d(p) for p in parts])

    lower = property(lambda self: self._joined("lower"), doc="Lower bounds (a space of uniforms; else None).")
    upper = property(lambda self: self._joined("upper"), doc="Upper bounds (a space of uniforms; else None).")
    mean = property(lambda self: self._joined("mean"), doc="Means (a space of normals, correlated or not; else None).")
    std = property(lambda self: self._joined("std"), doc="Standard deviations (independent normals; else None).")
    members = property(lambda self: self._joined("members", lambda parts: np.concatenate(parts, axis=1)),
                       doc="Ensemble members ``[member, name]`` (an ensemble space; else None).")

    @property
    def cov(self) -> np.ndarray | None:
        """Covariance of the varied coefficients (None for independent spaces)."""
        if not self.correlated:
            return None
        cov, start = np.zeros((self.dimension, self.dimension)), 0
        for d in self.distributions:  # independent blocks: block-diagonal
            cov[start:start + d.dimension, start:start + d.dimension] = d.covariance()
            start += d.dimension
        return cov

    def correlation(self) -> np.ndarray | None:
        """Correlation matrix of the varied coefficients (None for independent spaces)."""
        cov = self.cov
        if cov is None:
            return None
        s = np.sqrt(np.diag(cov))
        return cov / np.outer(s, s)

    def groups(self, groups: Mapping[str, Iterable[str]] | None = None) -> list[str]:
        """Group label per sampling coordinate (a SALib ``groups`` list): ``groups`` default
        :data:`mmg.coefficients.GROUPS` and :data:`mmg.environment.ENVIRONMENT_GROUPS` (wind, current, depth); a
        variable whose distribution names its group (the model-form terms, :mod:`uq.space.model_form`) is in that
        one; a coefficient in no group is a group of its own."""
        groups = {**GROUPS, **ENVIRONMENT_GROUPS} if groups is None else groups
        label = {}
        for g, members in groups.items():
            for m in members:
                label.setdefault(m, g)
        own = {n: d.group for d in self.distributions if getattr(d, "group", None) for n in d.names}
        return [label.get(n, own.get(n, n)) for n in self.names]

    def cross_group_correlation(self, groups: Mapping[str, Iterable[str]] | None = None) -> float:
        """Largest |correlation| between coefficients of different groups (0 for independent spaces)."""
        corr = self.correlation()
        if corr is None:
            return 0.0
        labels = np.array(self.groups(groups))
        across = labels[:, None] != labels[None, :]
        return float(np.max(np.abs(corr[across]))) if across.any() else 0.0

    def describe(self) -> dict:
        """A plain description (kind, names, parameters) for fingerprints and file attributes.

        A space of one kind lists each parameter over all its names (``lower``, ``upper``, ``mean``,
        ``std``, ``cov``, ``members``: the form result files and campaign folders have always had);
        a mixed one lists its distributions."""
        out = {"kind": self.kind, "names": list(self.names), "description": self.description,
               "base": self.base.to_dict()}
        parts = [d.describe() for d in self.distributions]
        if self.kind == MIXED:
            return {**out, "distributions": parts}
        for part in parts:
            for key, value in part.items():
                if key not in ("kind", "names"):
                    out.setdefault(key, []).extend(value)
        return out

    # --- SALib ---------------------------------------------------------------------------

    def to_salib_problem(self, groups: bool | Mapping[str, Iterable[str]] = False) -> dict:
        """The SALib problem of the sampling coordinates, one ``dists`` entry per variable.

        Independent coefficients map one to one (``unif`` bounds ``[lower, upper]``, ``norm`` bounds
        ``[mean, std]``); correlated ones give their decorrelated coordinates, standard normals
        named after the coefficients (see :attr:`coordinates`), so :meth:`from_salib_problem`
        recovers an independent space exactly but not a covariance. ``groups=True`` adds
        :data:`~mmg.coefficients.GROUPS` labels, a mapping adds its own.
        """
        coordinates = [c for d in self.distributions for c in d.salib()]
        problem = {"num_vars": self.dimension, "names": list(self.names), "bounds": [b for _, b in coordinates],
                   "dists": [dist for dist, _ in coordinates]}
        if groups:
            problem["groups"] = self.groups(None if groups is True else groups)
        return problem

    def unit_problem(self, groups: list[str] | None = None) -> dict:
        """The SALib problem of the unit cube this space maps from (:meth:`from_unit`)."""
        problem = {"num_vars": self.dimension, "names": list(self.names), "bounds": [[0.0, 1.0]] * self.dimension}
        if groups is not None:
            problem["groups"] = list(groups)
        return problem

    # --- sampling ------------------------------------------------------------------------

    @property
    def sobol_ready(self) -> bool:
        """Whether Sobol sampling can use this space (an ensemble with a singular covariance serves Monte Carlo only)."""
        return all(d.sobol_ready for d in self.distributions)

    def _by_distribution(self, u: np.ndarray, width, values) -> np.ndarray:
        """``values(distribution, its columns of u)`` side by side, ``[sample, name]``; ``width(d)``: its columns of u."""
        out = np.empty((u.shape[0], self.dimension))
        column = start = 0
        for d in self.distributions:
            out[:, column:column + d.dimension] = values(d, u[:, start:start + width(d)])
            column, start = column + d.dimension, start + width(d)
        return out

    def varied_values(self, u: np.ndarray) -> np.ndarray:
        """Unit-cube points ``u[sample, coordinate]`` -> varied coefficient values ``[sample, name]``."""
        u = np.asarray(u, dtype=float)
        if u.ndim != 2 or u.shape[1] != self.dimension:
            raise ValueError(f"unit samples must have shape (sample, {self.dimension}), got {u.shape}")
        return self._by_distribution(u, lambda d: d.dimension, lambda d, part: d.ppf(part))

    def with_values(self, values: np.ndarray) -> Coefficients:
        """A full batch: the base set repeated, with the varied coefficients set to ``values[sample, name]``."""
        values = np.asarray(values, dtype=float)
        return self.base.repeat(values.shape[0]).replace(**{name: values[:, j] for j, name in enumerate(self.names)})

    def from_unit(self, u: np.ndarray) -> Coefficients:
        """Unit-cube points -> a full coefficient batch (every simulator parameter; fixed ones at base)."""
        return self.with_values(self.varied_values(u))

    def sample_rows(self, start: int, stop: int, seed: int) -> Coefficients:
        """Rows ``start:stop`` of this space's seeded Monte Carlo sequence (independent random draws).

        The sequence comes in blocks of 4096 rows, block ``b`` from the stream
        ``SeedSequence(seed, spawn_key=(b,))``, so a chunk is reproducible on its own and the rows
        do not depend on how a campaign is chunked. A block is ``rng.random((4096, columns))`` for the
        distributions drawn through the unit cube, then each distribution's own draw (an ensemble's
        members) in order.
        """
        if not (0 <= start <= stop):
            raise ValueError(f"sample rows need 0 <= start <= stop, got {start}:{stop}")
        seed = check_seed(seed)
        columns = sum(d.random_columns for d in self.distributions)
        parts = []
        for b in range(start // _BLOCK, (stop - 1) // _BLOCK + 1 if stop > start else start // _BLOCK):
            rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(b,)))
            u = rng.random((_BLOCK, columns))
            block = self._by_distribution(u, lambda d: d.random_columns, lambda d, part: d.draw(part, rng))
            lo, hi = max(start - b * _BLOCK, 0), min(stop - b * _BLOCK, _BLOCK)
            parts.append(block[lo:hi])
        values = np.concatenate(parts, axis=0) if parts else np.zeros((0, self.dimension))
        return self.with_values(values)

    def sample(self, n: int, seed: int) -> Coefficients:
        """``n`` independent random draws (Monte Carlo), a full coefficient batch; same seed, same numbers."""
        n = int(n)
        if n < 1:
            raise ValueError(f"number of samples must be positive, got {n}")
        return self.sample_rows(0, n, seed)

    # --- narrowing -----------------------------------------------------------------------

    def fix(self, *names: str) -> "ParameterSpace":
        """The space with ``names`` held at their base values.

        A normal's coefficients are held at their means (the base takes them); a multivariate normal is
        conditioned on them (the others keep their means and get the conditional covariance); an
        ensemble keeps its members' other columns.
        """
        unknown = [n for n in names if n not in self.names]
        if unknown:
            raise ValueError(f"cannot fix {', '.join(unknown)}: not varied in this space (varied: {', '.join(self.names)})")
        if not [n for n in self.names if n not in names]:
            raise ValueError("fixing every varied coefficient leaves nothing to vary")
        kept, held = [], {}
        for d in self.distributions:
            if not set(d.names) & set(names):
                kept.append(d)
                continue
            rest, values = d.fixed(names)
            held.update(values)
            kept += [rest] if rest is not None else []
        base = self.base.replace(**held) if held else self.base
        return ParameterSpace(base, kept, f"{self.description}; fixed: {', '.join(names)}")

    def narrowed(self, factor: float) -> "ParameterSpace":
        """The space shrunk about its centre by ``factor`` (0.5: half the width / standard deviation)."""
        if not 0 < factor:
            raise ValueError(f"narrowing factor must be positive, got {factor}")
        return ParameterSpace(self.base, [d.narrowed(factor) for d in self.distributions],
                              f"{self.description}; narrowed x{factor:g}")
