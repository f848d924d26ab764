"""The main job: captive data -> identification (LSQ, SVM, ANN) -> Sobol and Monte Carlo -> the seven reports.

``run_report(out, config)`` does it all; ``mmguq report`` calls it. With no captive data the
input is the virtual towing tank on KVLCC2 L7 (Y&Y 2015 as the truth, the paper's test plan,
seeded measurement noise); with no free-running folder the MARIN runs are looked for where
:func:`mmg.data_dir` says, and the comparisons with them are left out, with a note, when absent.

Stages (each printed to stderr as ``[k/n] ...``, campaigns with their own progress line):

1. inputs: captive frame (read and checked against the schema before anything else runs),
   the MARIN runs (:mod:`reports.job.inputs`);
2. identification: the three identifiers on the same frame, side by side on two threads
   (:mod:`reports.job.identifiers`); least squares first, a fraction of a second;
3. handed to a second process as soon as the least-squares set is there, beside the SVM and the ANN still fitting
   (:mod:`reports.job.lane`; this process with ``workers=1`` or a scheduler): the held-out predictions of the
   measured runs, the captive-test design and the environment study;
4. the model form of each identified set, from its residuals on the measured runs (:mod:`reports.job.model_form`);
5. Sobol sensitivity of the 35 deg turn and the 10/10 and 20/20 zig-zags over a box of
   +-``spread`` around the least-squares set ("which coefficients dominate if each is uncertain
   by that much"), and over the least-squares posterior ("which matter given our captive data");
6. nominal runs of every identified set (and the truth) for the validation against MARIN; sensitivity.md to the
   second process, which writes it beside the Monte Carlo stages;
7. Monte Carlo: the turn per identifier (its own uncertainty and its model form), the zig-zags over the box (parameter
   only) and the least-squares posterior with its model form (5 and 7: :mod:`reports.job.simulations`), each in a
   chunk per worker;
8. the other reports: :mod:`~reports.bands` and :mod:`~reports.zigzag_growth` here, :mod:`~reports.validation`,
   :mod:`~reports.captive_design`, :mod:`~reports.environment` and :mod:`~reports.identification` in the second
   process beside them; then the index ``README.md`` (:mod:`reports.job.index_page`).

Every report reads the job's results alone and every study is seeded from the config, so where and in which order
each runs changes no number (the footers' "wall times so far" list the stages done when each was written).
"""

from __future__ import annotations

import sys
import threading
import time
from dataclasses import replace
from pathlib import Path

import mmg
from mmg.manoeuvres.studies import UQ_STUDIES, study
from mmg.simulation.numba_backend import prepare_kernel_in_background
from reports.job.config import ReportConfig
from reports.job.identifiers import Identification
from reports.job.index_page import write_index
from reports.job.inputs import Inputs, read_inputs
from reports.job.lane import LANE_NOTE, design_and_environment, design_reports, held_out, second_lane, write_report
from reports.job.results import Identified, JobResults, for_design, for_validation, without_sobol
from reports.job.simulations import imo_trials, montecarlo_studies, nominal_runs, sobol_studies
from reports.job.stages import Stages
from reports.provenance import Provenance
from reports.vocabulary import METHOD_NAMES, TURNING_35
from uq.campaign.executors import Executor
from uq.campaign.workers import one_blas_thread

ZIGZAG_MONTECARLO_STAGES = 2 * 2
"""The zig-zag Monte Carlo stages: the 10/10 and the 20/20, each over the box and the least-squares posterior."""


def _identification_sizes(provenance: Provenance, inputs: Inputs, identified: dict[str, Identified], config) -> None:
    """The captive conditions, the SVM's refits and the ANN's ensemble, for the footers and the index."""
    provenance.samples["captive conditions"] = str(len(inputs.frame))
    svm_est, ann_est = identified["svm"].estimator, identified["ann"].estimator
    provenance.samples["SVM bootstrap refits"] = str(svm_est.n_bootstrap) + (
        f" (C = {svm_est.C:g}, epsilon = {svm_est.epsilon:g}" + (", chosen by 3-fold cross-validation)" if config.tune_svm else ", fixed)"))
    provenance.samples["ANN ensemble"] = f"{ann_est.n_members} members, hidden {tuple(ann_est.hidden)}, at most {ann_est.max_epochs} epochs"


def _sobol_sizes(provenance: Provenance, config: ReportConfig, box, sobol: dict, posterior: dict) -> None:
    """The Sobol sample sizes, for the footers and the index."""
    provenance.samples["Sobol, box"] = (
        f"N = {config.sobol_n} base points, D = {box.dimension} coefficients ({box.description}), "
        f"{sobol[TURNING_35].attrs['n_runs']} runs per manoeuvre with the group design; "
        f"{config.sobol_times} time points for the zig-zags' time-resolved indices")
    if posterior:
        any_ds = next(iter(posterior.values()))
        provenance.samples["Sobol, least-squares posterior"] = (
            f"N = {config.posterior_sobol_n}, D = {any_ds.attrs['dimension']}, {any_ds.attrs['n_runs']} runs per manoeuvre "
            f"({', '.join(study(k).label for k in posterior)}), and again with the groups' Cholesky order reversed")


def _montecarlo_sizes(provenance: Provenance, config: ReportConfig) -> None:
    """The Monte Carlo sample sizes, for the footers and the index."""
    provenance.samples["Monte Carlo"] = (f"{config.mc_n} samples per space, {config.mc_times} time points; "
                                         "ensembles (SVM bootstrap, ANN members) are drawn with replacement")


def _campaigns(identified: dict[str, Identified], box, config: ReportConfig, stage: Stages, provenance: Provenance,
               workers, scheduler, progress: bool, model_forms: dict, between=None) -> dict:
    """Sobol and Monte Carlo on one executor: a Dask one with a scheduler; with one worker and none, this process.
    ``between(done)``: called after the Sobol studies, before the Monte Carlo ones, with their results (``done``: the
    :class:`JobResults` fields they fill).

    The campaigns keep their chunks in memory (no chunk files to resume from) and start without the resource probe:
    the budget fixes their sizes (the largest, 41 984 runs, takes seconds and under 1 GiB), so a killed job is run
    again whole, and an estimate would say nothing the budget does not."""
    from uq import CampaignOptions

    with Executor("serial" if workers == 1 and scheduler is None else "local", scheduler, workers) as ex:
        provenance.executor = ex.describe()
        common = dict(options=CampaignOptions(config.chunk_size, ex, probe=False, progress=progress or None),
                      environment=config.environment)
        lsq = identified["lsq"]
        sobol, posterior, posterior_note, reversed_ = sobol_studies(lsq.ship, box, lsq, config, stage, common)
        _sobol_sizes(provenance, config, box, sobol, posterior)
        done = dict(sobol=sobol, posterior_sobol=posterior, posterior_note=posterior_note,
                    posterior_sobol_reversed=reversed_)
        if between is not None:
            between(done)
        # each Monte Carlo in a chunk per worker (a campaign's numbers do not depend on its chunks)
        per_worker = -(-config.mc_n // max(1, ex.workers or 1))
        common["options"] = replace(common["options"], chunk_size=min(config.chunk_size, per_worker))
        mc_turning, mc_notes, mc_zigzag = montecarlo_studies(identified, box, config, stage, common, model_forms)
    _montecarlo_sizes(provenance, config)
    return done | dict(mc_turning=mc_turning, mc_turning_notes=mc_notes, mc_zigzag=mc_zigzag)


def _run_folders(free_running) -> list[Path] | None:
    """Where the measured free-running runs are looked for (None: ``$MMGUQ_DATA``'s MARIN and HSVA folders)."""
    return None if free_running is None else [Path(free_running), mmg.data_dir() / "kvlcc2" / "free_running_hsva"]


def _model_forms(identified: dict[str, Identified], free_running, stage: Stages, include: bool = True) -> dict:
    """Each identified set's model form from its residuals on the measured runs (:mod:`reports.job.model_form`);
    ``include=False``: none, each band saying it was left out."""
    from reports.job.model_form import LEFT_OUT, set_model_forms
    from uq.space.model_form import ModelForm

    with stage("model form of each identified set: its residuals on the measured free-running runs", "model form"):
        if not include:
            return {m: ModelForm(missing=LEFT_OUT, left_out=True) for m in identified}
        forms, _ = set_model_forms({m: item.ship for m, item in identified.items()},
                                   {m: METHOD_NAMES[m] for m in identified}, _run_folders(free_running))
    return forms


def run_report(
    out: str | Path = "report",
    config: ReportConfig | None = None,
    captive=None,
    free_running=None,
    *,
    workers: int | None = None,
    scheduler=None,
    progress: bool = True,
    inputs: Inputs | None = None,
) -> dict:
    """Run the main job and write the reports into ``out``; returns ``{"index": path, "files": [...], "wall_s": ..}``.

    ``captive``: a captive CSV/NetCDF file or ``"hmri"`` (default: the virtual towing tank);
    ``free_running``: the MARIN folder (default: ``$MMGUQ_DATA``); ``workers``: local processes
    (1: this process only; default: all cores); ``scheduler``: a Dask scheduler address.
    """
    from surrogate import METHODS
    from uq import ParameterSpace

    config = ReportConfig.full() if config is None else config
    t0 = time.perf_counter()
    inputs = read_inputs(config, captive, free_running) if inputs is None else inputs
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    provenance = Provenance(seed=config.seed, budget=config.budget, captive_source=inputs.source)
    n_stages = 8 + len(UQ_STUDIES) + len(config.posterior_manoeuvres) + len(METHODS) + ZIGZAG_MONTECARLO_STAGES
    stage = Stages(n_stages, provenance, enabled=progress)
    provenance.wall_times["inputs"] = time.perf_counter() - t0
    stage.announce(f"inputs: {inputs.source}; {inputs.marin_note}")

    # the simulation kernel compiles (once per machine) in another process while the identifiers run; the local
    # pool's forkserver imports what its workers need, and a thread imports SALib for the first Sobol design
    compiling = prepare_kernel_in_background()
    if compiling is None and scheduler is None and workers != 1:
        from uq.campaign.workers import start_forkserver

        start_forkserver()
    threading.Thread(target=_import_sampling, daemon=True).start()
    side = {}
    # while the SVM and the ANN fit on their threads, the lane takes what needs only the least-squares set: the
    # held-out predictions, then the design and environment studies (the ANN's thread alone leaves a core free)
    # BLAS on one thread here too, as in the pool's workers (uq.campaign.workers.one_blas_thread): the job's processes
    # and threads keep the cores busy
    with one_blas_thread(), Identification(inputs, config, stage, progress) as identification, \
            second_lane(workers, scheduler) as lane:
        lsq = identification.identified("lsq")
        if compiling is not None:
            compiling.wait()
        box = ParameterSpace.from_spread(lsq.ship.coefficients, config.spread, names=config.sobol_parameters)
        local = lane.kind == "local"
        beside = " (in a second process)" if local else ""
        stage.announce(f"held-out prediction of the measured free-running runs (index calibration){beside}")
        side["held"] = lane.submit(held_out, lsq, config, _run_folders(free_running),
                                   what="the job's held-out predictions")
        stage.announce(f"captive-test design: the fewest conditions for the paper plan's bands{beside}")
        stage.announce(f"shallow water and wind: TD against h/T with its band, the drift in a beam wind{beside}")
        side["studies"] = lane.submit(design_and_environment, lsq, box, config,
                                      what="the job's captive-test design and environment study")
        identified = identification.all()
        _identification_sizes(provenance, inputs, identified, config)
        model_forms = _model_forms(identified, free_running, stage, config.model_form)
        sources = ({"truth": inputs.truth} if inputs.truth is not None else {}) | {m: identified[m].ship for m in METHODS}

        def nominal(sobol: dict):
            """After the Sobol studies, before the Monte Carlo ones: the nominal runs; sensitivity.md to the lane (it
            reads the Sobol studies alone)."""
            with stage("nominal runs of every coefficient set (validation, IMO)", "nominal runs"):
                side["nominal"], side["imo"] = nominal_runs(sources), imo_trials(sources)
            provenance.executor += LANE_NOTE if local else ""
            so_far = JobResults(config, provenance, inputs, identified, box, mc_turning={}, mc_turning_notes={},
                                mc_zigzag={}, sources=list(sources), nominal=side["nominal"], model_forms=model_forms,
                                imo=side["imo"], **sobol)
            side["sensitivity"] = lane.submit(write_report, "sensitivity", so_far, out, what="the job's sensitivity report")

        campaigns = _campaigns(identified, box, config, stage, provenance, workers, scheduler, progress, model_forms,
                               between=nominal)
        results = JobResults(config, provenance, inputs, identified, box, sources=list(sources),
                             nominal=side["nominal"], model_forms=model_forms, imo=side["imo"], **campaigns)
        with stage(f"writing the reports into {out}", "reports"):
            written = write_reports(results, out, side, lane)
            written["data"] = (save_results(results, out / "data"), "")
    total = time.perf_counter() - t0
    provenance.wall_times["total"] = total
    index = write_index(results, out, written)
    if progress:
        print(f"done in {total:.0f} s: {index}", file=sys.stderr, flush=True)
    return {"index": index, "files": [p for paths, _ in written.values() for p in paths] + [index], "wall_s": total,
            "results": results}


def _import_sampling() -> None:
    """Import what the first Sobol design needs (SALib, with scipy.stats: about a second), off the main thread."""
    try:
        import SALib.sample.sobol  # noqa: F401
    except ImportError:  # the campaign says what is missing when it needs it
        pass


REPORTS = ("sensitivity", "bands", "identification", "zigzag_growth", "validation", "captive_design", "environment")
"""The reports in the order the index lists them (their modules in :mod:`reports`)."""


def write_reports(results: JobResults, out: Path, side: dict, lane: Executor) -> dict[str, tuple[list[Path], str]]:
    """The seven reports: ``{name: (files, headline)}``, in :data:`REPORTS`' order.

    ``side``: the futures of the lane's studies and of sensitivity.md (:func:`run_report`). The lane
    (:func:`reports.job.lane.second_lane`) writes validation.md, design.md and environment.md (their studies are in by
    now: the lane ran them while the identifiers fitted) and identification.md, this process bands.md and
    zigzag_growth.md meanwhile; every report reads ``results`` alone, so each gives the same file wherever it is
    written."""
    import importlib

    results.holdout, results.captive_comparison, seconds = side["held"].result()
    results.provenance.wall_times.update(seconds)
    results.design, results.environment, seconds = side["studies"].result()
    results.provenance.wall_times.update(seconds)
    by_lane = {"validation": lane.submit(write_report, "validation", for_validation(results), out,
                                         what="the job's validation report"),
               "design": lane.submit(design_reports, for_design(results), out, what="the job's design and environment reports"),
               "identification": lane.submit(write_report, "identification", without_sobol(results), out,
                                             what="the job's identification report")}
    modules = {name: importlib.import_module(f"reports.{name}") for name in REPORTS}
    written = {name: modules[name].write(results, out) for name in ("bands", "zigzag_growth")}
    written["sensitivity"] = side["sensitivity"].result()
    written |= by_lane.pop("design").result()
    written |= {name: future.result() for name, future in by_lane.items()}
    return {modules[name].NAME: written[name] for name in REPORTS}


def save_results(results: JobResults, folder: Path) -> list[Path]:
    """Every campaign's result as NetCDF in ``folder`` (Monte Carlo: the statistics, without per-sample outputs)."""
    from uq import save

    folder.mkdir(parents=True, exist_ok=True)
    paths = [save(ds, folder / f"sobol_box_{key}.nc") for key, ds in results.sobol.items()]
    paths += [save(ds, folder / f"sobol_lsq_posterior_{key}.nc") for key, ds in results.posterior_sobol.items()]
    paths += [save(ds, folder / f"sobol_lsq_posterior_reversed_order_{key}.nc")
              for key, ds in results.posterior_sobol_reversed.items()]
    paths += [save(ds.drop_dims("sample"), folder / f"montecarlo_{TURNING_35}_{method}.nc")
              for method, ds in results.mc_turning.items()]
    paths += [save(ds.drop_dims("sample"), folder / f"montecarlo_{key}_{space}.nc") for (key, space), ds in results.mc_zigzag.items()]
    return paths
