"""uq: parameter spaces, Sobol sensitivity and Monte Carlo propagation through mmg, in chunked campaigns.

The vocabulary: a :class:`ParameterSpace` says which coefficients vary and how;
``run_sobol(ship, manoeuvre, space, n, seed)`` and ``run_montecarlo(ship, manoeuvre, space, n, seed)`` give
``xarray.Dataset`` results that save to NetCDF; underneath, a :class:`Campaign` evaluates any picklable model in
chunks (both take how as ``options=CampaignOptions(...)``), serially, on a local process pool or on a Dask
cluster, and resumes from its finished chunks.
"""

from uq.campaign import Campaign, CampaignError, CampaignOptions, StderrProgress
from uq.space import ParameterSpace, parse_spread, space_from_options
from uq.outputs import ManoeuvreModel, manoeuvre_model
from uq.sobol import TooManyFailures, run_sobol, save, sobol_campaign
from uq.montecarlo import montecarlo_campaign, run_montecarlo

__all__ = [
    "Campaign",
    "CampaignError",
    "CampaignOptions",
    "ManoeuvreModel",
    "ParameterSpace",
    "StderrProgress",
    "TooManyFailures",
    "manoeuvre_model",
    "montecarlo_campaign",
    "parse_spread",
    "run_montecarlo",
    "run_sobol",
    "save",
    "sobol_campaign",
    "space_from_options",
]
