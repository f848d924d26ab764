"""The space a command line describes: ``--spread``, ``--from FILE``, ``--distribution``, ``--parameters``."""

from __future__ import annotations

from typing import Iterable

from dataclasses import replace

from mmg.coefficients import EXTENSION_DEFAULTS, EXTENSION_UNCERTAINTY, GROUPS, Coefficients
from mmg.io import coeffile
from uq.space.marginals import Uniform
from uq.space.model_form import ModelForm, band_distribution, file_model_form, is_term, with_model_form
from uq.space.parameter_space import ParameterSpace


def expand_names(items: Iterable[str], base: Coefficients) -> tuple[str, ...]:
    """Coefficient names from a mix of names and group names (``hull-Y``, ``rudder``, ...), in base order."""
    wanted = set()
    for item in items:
        if item in GROUPS:
            wanted.update(GROUPS[item])
        elif item in base:
            wanted.add(item)
        else:
            raise ValueError(f"unknown coefficient or group {item!r} (groups: {', '.join(GROUPS)}; coefficients: {', '.join(base.names)})")
    return tuple(n for n in base.names if n in wanted)


def space_from_options(
    base: Coefficients,
    spread=None,
    path=None,
    kind: str | None = None,
    parameters: Iterable[str] | None = None,
    model_terms: Iterable[str] = (),
    manoeuvre: str | None = None,
) -> ParameterSpace:
    """The space a command line describes: ``--from FILE`` (its uncertainty; ``--spread`` around its values only
    where it states none), else ``--spread`` around ``base`` (``kind``, ``--distribution``: uniform by default);
    ``--parameters`` (names or groups) limits what varies (the rest are fixed; a correlated space is conditioned on
    them, see :meth:`ParameterSpace.fix`). An option that does not apply is an error. ``model_terms``: the extension
    coefficients of the manoeuvre's model (``Stopping.model_terms``), varied over their stated ranges
    (:func:`with_model_terms`) unless ``parameters`` leaves them out. ``manoeuvre``: the key of the manoeuvre the
    space is for, which takes the file's set for it (:func:`mmg.io.coeffile.read_for`)."""
    model_terms, parameters = _split_terms(model_terms, parameters)
    names = None
    if parameters is not None:
        items = [str(p).strip() for p in parameters if str(p).strip()]
        if not items:
            if not model_terms:
                raise ValueError("parameters (--parameters) names no coefficient or group; leave it out to vary "
                                 "them all")
            return _terms_only(base, model_terms)
        names = expand_names(items, base)
    if path is not None:
        cf, source = coeffile.read_for(path, manoeuvre)
        _check_file_options(path, cf.uncertainty, spread, kind)
        space = ParameterSpace.from_coefficient_file(cf, base=base, spread=spread, kind=kind or "uniform",
                                                     source=source)
        if names is not None:
            others = [n for n in space.names if n not in names and not is_term(n)]
            space = space.fix(*others) if others else space
        return with_model_terms(space, model_terms)
    if spread is None:
        raise ValueError("a parameter space needs a spread (e.g. --spread 10%) or a coefficients file with uncertainty (--from)")
    return with_model_terms(ParameterSpace.from_spread(base, spread, names=names, kind=kind or "uniform"), model_terms)


def _check_file_options(path, own: str | None, spread, kind) -> None:
    """Refuse a ``--spread`` or ``--distribution`` beside a file that states its own uncertainty ``own``."""
    if own is not None and spread is not None:
        raise ValueError(f"a spread (--spread) would replace the {own} that {path} states: give the file alone "
                         "for its own uncertainty, or --coefficients FILE --spread for a box around its values")
    if own is not None and kind is not None:
        raise ValueError(f"a distribution (--distribution) applies to a --spread, not to the {own} that {path} "
                         "states")


def _split_terms(model_terms, parameters):
    """The extension coefficients that vary (those ``parameters`` names, all without it) and ``parameters`` less
    them."""
    model_terms = tuple(model_terms)
    if parameters is None:
        return model_terms, None
    parameters = tuple(parameters)
    return tuple(t for t in model_terms if t in parameters), tuple(p for p in parameters if p not in EXTENSION_DEFAULTS)


def _stated(names: tuple[str, ...]) -> tuple[tuple, str]:
    """The uniform marginals of extension coefficients over their stated ranges, and what they rest on."""
    lo = [EXTENSION_UNCERTAINTY[n][0] for n in names]
    hi = [EXTENSION_UNCERTAINTY[n][1] for n in names]
    text = "; ".join(f"{n} uniform [{a:g}, {b:g}] x the stated model: {EXTENSION_UNCERTAINTY[n][2]}"
                     for n, a, b in zip(names, lo, hi))
    return Uniform.of(names, lo, hi), text


def _terms_only(base: Coefficients, names: tuple[str, ...]) -> ParameterSpace:
    marginals, text = _stated(names)
    return ParameterSpace(base.replace(**{n: EXTENSION_DEFAULTS[n] for n in names if n not in base}), marginals, text)


def with_model_terms(space: ParameterSpace, names: Iterable[str]) -> ParameterSpace:
    """``space`` with the extension coefficients ``names`` (:data:`mmg.coefficients.EXTENSION_DEFAULTS`) varied too,
    each uniform over its stated range (:data:`mmg.coefficients.EXTENSION_UNCERTAINTY`); those it varies already
    are left as they are."""
    names = tuple(n for n in names if n not in space.names)
    unknown = [n for n in names if n not in EXTENSION_UNCERTAINTY]
    if unknown:
        raise ValueError(f"no stated uncertainty for {', '.join(unknown)} (known: {', '.join(EXTENSION_UNCERTAINTY)})")
    if not names:
        return space
    marginals, text = _stated(names)
    base = space.base.replace(**{n: EXTENSION_DEFAULTS[n] for n in names if n not in space.base})
    return ParameterSpace(base, space.distributions + marginals, f"{space.description}; {text}")


def space_and_model_form(base: Coefficients, outputs, spread=None, path=None, kind: str | None = None,
                         parameters: Iterable[str] | None = None, model_form: bool = True, model_terms=(),
                         manoeuvre: str | None = None) -> tuple[ParameterSpace, ModelForm | None]:
    """The space of :func:`space_from_options` with the model form of its ``--from`` file for ``outputs``
    (:mod:`uq.space.model_form`), and that model form (None without a file, or with a spread around its values).

    A file with a ``[discrepancy]``: its coefficients vary as its bands vary them
    (``[calibration.band_covariance]``; a file without one, its ``[covariance]``, and the description says that
    this counts the prior's directions twice) and each output it has a discrepancy for gets its term.
    ``model_form=False`` leaves the terms out (the file's ``[covariance]`` alone), and the model form says so;
    it is refused where there is no discrepancy to leave out. ``model_terms`` and ``manoeuvre``: as
    :func:`space_from_options`'s (a calibrated file's turning set, with its own discrepancy, for a turning circle)."""
    if path is None or spread is not None:
        if not model_form:
            raise ValueError("leaving the model form out (--no-model-form) applies to a coefficient file with a "
                             "[discrepancy] (--from cal.toml, without --spread)")
        return space_from_options(base, spread, path, kind, parameters, model_terms, manoeuvre), None
    cf, source = coeffile.read_for(path, manoeuvre)
    _check_file_options(path, cf.uncertainty, None, kind)
    form = file_model_form(cf, source)
    if not model_form:
        if not form.terms:
            raise ValueError(f"--no-model-form: {path} has no [discrepancy], so there is no model form to leave out")
        form = replace(form, left_out=True, missing=(
            f"parameter only: the model form was left out (--no-model-form; {path} holds a [discrepancy] for "
            f"{', '.join(form.terms)})"))
        return space_from_options(base, None, path, kind, parameters, model_terms, manoeuvre), form
    band = band_distribution(cf, base.replace(**cf.coefficients.to_dict()), source) if form.terms else None
    if band is None:
        space = space_from_options(base, None, path, kind, parameters, model_terms, manoeuvre)
        if form.terms:
            space = ParameterSpace(space.base, space.distributions, f"{space.description} (the file has no "
                                   "[calibration.band_covariance]: with its model form, the directions its runs did "
                                   "not determine are counted in both parts)")
    else:
        space = ParameterSpace(base.replace(**cf.coefficients.to_dict()), *band)
        model_terms, parameters = _split_terms(model_terms, parameters)
        names = None if parameters is None else expand_names(parameters, base)
        others = [n for n in space.names if names is not None and n not in names]
        space = with_model_terms(space.fix(*others) if others else space, model_terms)
    return with_model_form(space, form, outputs), form
