"""Coefficient sets as a labelled ``(sample, parameter)`` array: one sample or a million, one type."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Iterable, Mapping

import numpy as np

# The MMG coefficient names (Prime system II, Y&Y 2015 notation without primes).
HULL = (
    "R0", "X_vv", "X_vr", "X_rr", "X_vvvv",
    "Y_v", "Y_r", "Y_vvv", "Y_vvr", "Y_vrr", "Y_rrr",
    "N_v", "N_r", "N_vvv", "N_vvr", "N_vrr", "N_rrr",
)
ADDED_MASS = ("m_x", "m_y", "J_z")
RUDDER = (
    "t_R", "a_H", "x_H", "x_R", "f_alpha", "epsilon", "kappa", "l_R",
    "gamma_R_minus", "gamma_R_plus",
)
PROPELLER = ("k0", "k1", "k2", "t_P", "w_P0", "C1", "C2_plus", "C2_minus", "x_P")
PARAMETERS = HULL + ADDED_MASS + RUDDER + PROPELLER
ASYMMETRY = ("delta_0", "Y_P0", "N_P0")
"""The single screw's asymmetry, optional: the rudder's neutral angle delta_0 [rad] (alpha_R = delta - delta_0 -
atan(v_R/u_R)) and the propeller's side force Y_P = Y'_P0 T_P and yaw moment N_P = N'_P0 T_P Lpp
(:func:`mmg.model.forces.force_terms`). The MMG standard leaves them out ("only the longitudinal force induced by the
propeller is considered", Y&Y 2015 Sec. 2.2); they are the zero-rudder terms Y_*, N_* of the paper's Abkowitz form
(its eqs. 10-11; Abkowitz 1964), carried by the loading, as the VMMs of Alexandersson et al. 2022 (Ocean Eng.
266:112940) keep Y_0, N_0 for a single screw. A set without them has them at 0, the symmetric Y&Y model bit for bit;
they are not in :data:`PARAMETERS`, so every existing set, file and space is unchanged."""
PROPELLER_TERMS = ASYMMETRY[1:]
"""The asymmetry's propeller terms, Y'_P0 and N'_P0: what a set's straight trim balances
(:data:`NEUTRAL_TRIM`) and what calibrate's turning set may add (``--turn-asymmetry``)."""

EXTENSION_DEFAULTS = {
    "astern_thrust_factor": 1.0,
    "cross_flow_drag_factor": 1.0,
}
"""Coefficients of the stopping model (mmg.model.four_quadrant, mmg.model.low_speed) beyond the MMG standard's:
factors on the propeller's four-quadrant series outside the first quadrant and on the hull's cross-flow drag,
1 where a set does not give them (the model as stated). They act only astern, at n_P <= 0 or below 10 % of the
approach speed, so no ahead result depends on them; a set need not hold them, and
:meth:`Coefficients.columns` supplies the defaults. Their stated uncertainty: :data:`EXTENSION_UNCERTAINTY`."""

EXTENSION_UNCERTAINTY = {
    "astern_thrust_factor": (0.8, 1.2, "the Wageningen B-series interpolated to the ship's pitch and blade-area "
                             "ratio stands for its own screw (the two forms of the blade-area correction differ by "
                             "17 % at the astern bollard) and open water for behind the hull"),
    "cross_flow_drag_factor": (0.7, 1.3, "Hoerner's 2-D section drag for the hull's B/(2 d), without end "
                               "corrections; matching the MMG polynomials at 20 deg drift instead gives 0.74 of it"),
}
"""The stated uniform range (low, high) of each extension coefficient, and what it rests on."""

OPTIONAL = {**{name: 0.0 for name in ASYMMETRY}, **EXTENSION_DEFAULTS}
"""Parameters the force model reads with a default where a set lacks them (:meth:`Coefficients.columns`): the
single screw's asymmetry at 0, the stopping model's extension factors at 1."""
NEUTRAL_TRIM = "neutral_angle_trim"
"""A rule, not a force coefficient: where a sample has it at 1, its delta_0 is not given but derived, the neutral angle
at which that sample runs straight and steady at zero helm (:func:`mmg.model.forces.straight_trim`, applied by
:func:`mmg.simulation.simulate.simulate` to every sample of a batch). It is how a set carries the single screw's
Y'_P0, N'_P0 from captive tests with the straight approach that balanced them (``mmguq calibrate``'s turning set):
without it they would act on top of the helm that held the approach straight. 0 or absent: delta_0 as given."""
MODEL_PARAMETERS = PARAMETERS + ASYMMETRY + tuple(EXTENSION_DEFAULTS)
"""Every coefficient the MMG force model reads, in the order the compiled kernels lay them out: the standard's, the
asymmetry, the extensions."""

GROUPS = {
    "hull-X": ("R0", "X_vv", "X_vr", "X_rr", "X_vvvv"),
    "hull-Y": ("Y_v", "Y_r", "Y_vvv", "Y_vvr", "Y_vrr", "Y_rrr"),
    "hull-N": ("N_v", "N_r", "N_vvv", "N_vvr", "N_vrr", "N_rrr"),
    "added-mass": ADDED_MASS,
    "rudder": RUDDER,
    "propeller": PROPELLER,
    "asymmetry": ASYMMETRY,
}


@dataclass(frozen=True)
class Coefficients:
    """A batch of coefficient sets: ``values[sample, parameter]`` with named parameters.

    A single set is a batch of one. ``names`` may be any subset order of a model's parameters;
    the force model checks that the ones it needs are present.
    """

    names: tuple[str, ...]
    values: np.ndarray

    def __post_init__(self):
        values = np.asarray(self.values, dtype=float)
        if values.ndim == 1:
            values = values[None, :]
        if values.ndim != 2 or values.shape[1] != len(self.names):
            raise ValueError(
                f"coefficient values must have shape (sample, {len(self.names)}) for "
                f"{len(self.names)} names, got {np.shape(self.values)}"
            )
        if len(set(self.names)) != len(self.names):
            dup = sorted({n for n in self.names if self.names.count(n) > 1})
            raise ValueError(f"duplicate coefficient names: {dup}")
        object.__setattr__(self, "names", tuple(self.names))
        object.__setattr__(self, "values", values)

    @classmethod
    def from_mapping(cls, mapping: Mapping[str, float], names: Iterable[str] | None = None):
        """One set from ``{name: value}``; ``names`` fixes the order (default: the mapping's)."""
        names = tuple(mapping) if names is None else tuple(names)
        missing = [n for n in names if n not in mapping]
        if missing:
            raise KeyError(f"coefficients missing: {missing}")
        return cls(names, np.array([[float(mapping[n]) for n in names]]))

    @property
    def n_samples(self) -> int:
        return self.values.shape[0]

    def __len__(self) -> int:
        return self.n_samples

    def __contains__(self, name: str) -> bool:
        return name in self.names

    def column(self, name: str) -> np.ndarray:
        """Values of one parameter over the samples, shape ``(sample,)``."""
        try:
            return self.values[:, self.names.index(name)]
        except ValueError:
            raise KeyError(
                f"coefficient {name!r} is not in this set (it has: {', '.join(self.names)})"
            ) from None

    def columns(self, names: Iterable[str] | None = None) -> dict[str, np.ndarray]:
        """``{name: values over samples}``, the form the force functions take; without ``names``, every
        parameter of the set and the :data:`OPTIONAL` ones it lacks (the asymmetry, the extension coefficients), at
        their defaults."""
        if names is not None:
            return {n: self.column(n) for n in tuple(names)}
        columns = {n: self.column(n) for n in self.names}
        for name, default in OPTIONAL.items():
            columns.setdefault(name, np.full(self.n_samples, default))
        return columns

    def to_dict(self, sample: int = 0) -> dict[str, float]:
        return {n: float(v) for n, v in zip(self.names, self.values[sample])}

    def select(self, index) -> "Coefficients":
        """A sub-batch (``index`` is anything numpy takes on the sample axis)."""
        return Coefficients(self.names, np.atleast_2d(self.values[index]))

    def replace(self, **values) -> "Coefficients":
        """A copy with some parameters set (scalars or arrays over samples); new names are appended."""
        names = list(self.names)
        cols = [self.values[:, i] for i in range(len(names))]
        for k, v in values.items():
            v = np.broadcast_to(np.asarray(v, dtype=float), (self.n_samples,))
            if k in names:
                cols[names.index(k)] = v
            else:
                names.append(k)
                cols.append(v)
        return Coefficients(tuple(names), np.stack(cols, axis=1))

    def repeat(self, n: int) -> "Coefficients":
        """The first set repeated ``n`` times (a batch for perturbation)."""
        return Coefficients(self.names, np.repeat(self.values[:1], n, axis=0))

    @classmethod
    def concat(cls, batches: Iterable["Coefficients"]) -> "Coefficients":
        batches = list(batches)
        names = batches[0].names
        for b in batches[1:]:
            if b.names != names:
                raise ValueError("cannot concatenate coefficient batches with different names")
        return cls(names, np.concatenate([b.values for b in batches], axis=0))
