"""The two parts of a band, as bands.md, zigzag_growth.md and validation.md show them side by side.

A Monte Carlo result whose space adds a model form (:mod:`uq.space.model_form`) holds, for each index with a
model-form term, the prediction (``<index>``: simulated value plus the term's draw) and its parameter part
(``<index>_parameter``: the simulated value), the term's ``model_form_std`` and ``model_form_dof``, and for every
output ``band_contents``, what its band holds. The job's model forms come from each set's residuals on the
measured runs (:mod:`reports.job.model_form`).
"""

from __future__ import annotations

import numpy as np

from mmg.intervals import MIN_SAMPLES_95

MIN_MEMBERS_95 = MIN_SAMPLES_95
"""An ensemble (SVM bootstrap refits, ANN members) needs this many distinct members for a 95 % interval (one
member beyond each 2.5 % tail; the one rule, :mod:`mmg.intervals`); with fewer, the members and their range are shown."""


def distinct_members(space) -> int | None:
    """The members of an ensemble space (SVM bootstrap refits, ANN members), drawn with replacement; None for
    another space."""
    if space is None or space.kind != "ensemble":
        return None
    return int(space.members.shape[0])


def parameter_output(ds, output: str) -> str:
    """The output holding the simulated value (the parameter part) of ``output``: ``<output>_parameter`` where the
    band adds a model form, else the output itself."""
    from uq.space.model_form import SUFFIX

    return output + SUFFIX if output + SUFFIX in ds["output"].values else output


def model_form_columns(ds, output: str) -> dict:
    """A band's parts: the parameter part's 95 % interval, the model form's std and dof (NaN: none), what it holds."""
    p, s = ds.sel(output=parameter_output(ds, output)), ds.sel(output=output)
    return {"parameter_low_95": float(p["interval_95_low"]), "parameter_high_95": float(p["interval_95_high"]),
            "model_form_std": float(s["model_form_std"]) if "model_form_std" in ds else np.nan,
            "model_form_dof": float(s["model_form_dof"]) if "model_form_dof" in ds else np.nan,
            "band_contents": str(s["band_contents"].values) if "band_contents" in ds else ""}


REPORTED = {
    "turning": ("the advance and the tactical diameter", "±0.1 Lpp",
                "the transfer, the steady turning diameter and the tracks and headings"),
    "zigzag": ("the first and second overshoots of the least-squares posterior", "±1 deg",
               "the box, the later overshoots, the reversal times and the heading bands"),
}
"""Per manoeuvre kind: the indices whose bands add a model form, their published experiment uncertainty, and what
the report shows without one."""


def band_parts_text(results, methods, kind: str) -> str:
    """What the bands of a report on a ``kind`` of manoeuvre (:data:`REPORTED`) hold: the parameter part, and the
    model form where the job has one for the sets ``methods``."""
    indices, published, parameter_only = REPORTED[kind]
    forms = [f for m, f in results.model_forms.items() if m in methods]
    if not any(f.term(o) for f in forms for o in f.terms) or not forms:
        reason = forms[0].missing if forms else "parameter only: no model-form estimate"
        return f"**What the bands hold.** {reason[0].upper() + reason[1:]}: the bands are not the model's own error."
    return ("**What the bands hold.** Two parts, shown side by side. The *parameter part* is the uncertainty that "
            "comes from the captive data through the identification (the spread of the simulated values). The *model "
            f"form* is what the set gets wrong on free-running runs beyond that: a Student-t draw added to {indices}, its "
            "scale from the set's residuals on the measured MARIN and HSVA runs (the runs compared with here among "
            f"them) with two pseudo-observations at the standard uncertainty of the published {published}, read as 95 % "
            "(`reports.job.model_form`). "
            f"{parameter_only[0].upper() + parameter_only[1:]} have no model-form estimate: they are parameter only.")
