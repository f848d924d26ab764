"""The Sobol design: SALib's ``sample.sobol`` (Saltelli's scheme on a scrambled, seeded Sobol' sequence;
``N`` a power of 2) on the unit cube, mapped to coefficients by the space
(:meth:`uq.space.parameter_space.ParameterSpace.from_unit`)."""

from __future__ import annotations

import functools
import json
import math

import numpy as np

from uq.seeds import check_seed
from uq.space.parameter_space import ParameterSpace


def check_n(n: int) -> int:
    """``n`` as an int, or a ValueError naming the powers of 2 around it."""
    n = int(n)
    if n < 2 or n & (n - 1):
        below = 2 ** max(1, int(math.floor(math.log2(max(n, 2)))))
        raise ValueError(f"Sobol N must be a power of 2 (SALib's sample.sobol), got {n}: use {below} or {2 * below}")
    return n


def group_labels(space: ParameterSpace, groups) -> list[str] | None:
    """The group label of each coordinate (``groups``: None or False for none, True for
    :data:`mmg.coefficients.GROUPS`, or a mapping), refused unless there are two groups or more."""
    if groups is None or groups is False:
        return None
    labels = space.groups(None if groups is True else groups)
    if len(set(labels)) < 2:
        raise ValueError(f"group indices need at least two groups; the varied coefficients all fall in {labels[0]!r}")
    return labels


def design_rows(space: ParameterSpace, n: int, second_order: bool = False, groups: list[str] | None = None) -> int:
    """Runs of the design: ``n (D + 2)``, or ``n (2 D + 2)`` with second order (``D``: coordinates or groups)."""
    d = len(set(groups)) if groups else space.dimension
    return n * ((2 * d if second_order else d) + 2)


def sobol_design(space: ParameterSpace, n: int, seed: int, second_order: bool = False, groups: list[str] | None = None):
    """SALib's Sobol' design on the unit cube and its coefficients: ``(u, Coefficients)``.

    ``n (D + 2)`` rows (``n (2 D + 2)`` with second order), ``D`` the number of coordinates, or of
    groups when ``groups`` (one label per coordinate) is given.
    """
    n, seed = check_n(n), check_seed(seed)
    problem = space.unit_problem(groups)
    u = _unit_design(json.dumps(problem, sort_keys=True, default=_plain), n, seed, bool(second_order)).copy()
    return u, space.from_unit(u)


def _plain(value):
    """A numpy array or number of a SALib problem as JSON takes it."""
    return value.tolist()


@functools.lru_cache(maxsize=4)
def _unit_design(problem: str, n: int, seed: int, second_order: bool) -> np.ndarray:
    """SALib's design on the unit cube for the problem ``problem`` (its JSON): the studies of one space (every
    manoeuvre's over the same box, say) share it instead of drawing it again (a fifth of a second each at N = 1024)."""
    from SALib.sample import sobol as sobol_sample  # here: SALib brings scipy.stats, seconds to import

    u = sobol_sample.sample(json.loads(problem), n, calc_second_order=second_order, scramble=True, seed=seed)
    u.flags.writeable = False
    return u
