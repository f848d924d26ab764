"""Estimates before a campaign starts: what the result will hold, the line printed, the refusal and --force."""

import numpy as np
import pytest

from mmg.coefficients import Coefficients
from uq.analytic import Linear
from uq.campaign import estimate
from uq.campaign.campaign import Campaign, CampaignOptions
from uq.campaign.estimate import MIN_PROBED_SAMPLES, ResourceError
from uq.campaign.streaming import StreamSeries
from uq.montecarlo import montecarlo_campaign
from uq.space.parameter_space import ParameterSpace

SPACE = ParameterSpace.from_spread(Coefficients(("p", "q"), np.array([1.0, 2.0])), 0.2, kind="normal")
LINEAR = Linear(("p", "q"), (2.0, -1.0), intercept=0.5, time=tuple(np.linspace(0.0, 1.0, 50)))


class Lines:
    """A progress that keeps the notes it is given."""

    def __init__(self):
        self.notes = []

    def __call__(self, done, total):
        pass

    def note(self, text):
        self.notes.append(text)


def test_the_held_bytes_estimate_is_what_a_streamed_result_holds():
    n, reduction = 30_000, StreamSeries(30_000, keep=1000)
    chunk = LINEAR(SPACE.sample(64, 1))
    accumulator = reduction.accumulator(n)
    for start in range(0, n, 5000):
        accumulator.add(start, reduction(LINEAR(SPACE.sample_rows(start, start + 5000, 1)), start))
    held = accumulator.result().nbytes
    assert held == pytest.approx(reduction.held_bytes(chunk, n), rel=0.02)
    # per sample its output, its flag and its number; the series only their 1000 kept samples (all 30 000: 12 MB)
    assert held < 1.05 * (n * (8 + 1 + 8) + 1000 * 50 * 8)


def test_a_large_campaign_prints_its_estimate_from_a_probe():
    lines = Lines()
    campaign = Campaign(LINEAR, SPACE.sample(MIN_PROBED_SAMPLES, 1), CampaignOptions(1024, "serial", progress=lines))
    campaign.run()
    assert campaign.estimate is not None and campaign.estimate.n_samples == MIN_PROBED_SAMPLES
    assert len(lines.notes) == 1 and "estimate from a probe of 256 samples" in lines.notes[0]
    assert "of memory" in lines.notes[0] and campaign.estimate.memory_bytes > 0
    small = Campaign(LINEAR, SPACE.sample(100, 1), CampaignOptions(50, "serial", progress=lines))
    small.run()
    assert small.estimate is None and len(lines.notes) == 1  # seconds of work: no probe


def test_a_campaign_told_not_to_probe_runs_without_an_estimate_to_the_same_numbers(monkeypatch):
    inputs = SPACE.sample(MIN_PROBED_SAMPLES, 1)
    probed = Campaign(LINEAR, inputs, CampaignOptions(1024, "serial", progress=None))
    expected = probed.run()
    assert probed.estimate is not None
    monkeypatch.setattr(estimate, "available_memory", lambda: 1e6)  # a probe would refuse it now
    lines = Lines()
    unprobed = Campaign(LINEAR, inputs, CampaignOptions(1024, "serial", progress=lines, probe=False))
    got = unprobed.run()
    assert unprobed.estimate is None and lines.notes == []
    assert got.identical(expected)
    with pytest.raises(ValueError, match="probe must be True or False"):
        CampaignOptions(probe="no")


def test_a_campaign_beyond_the_memory_there_is_is_refused_unless_forced(monkeypatch, tmp_path):
    monkeypatch.setattr(estimate, "available_memory", lambda: 1e6)
    options = CampaignOptions(2048, "serial", progress=None, workdir=tmp_path / "work")
    with pytest.raises(ResourceError, match=r"would need about .* of memory, more than the 976.6 KiB available.*--force"):
        montecarlo_campaign(LINEAR, SPACE, 10_000, 1, options=options)
    assert not list((tmp_path / "work").glob("*/chunk-*"))  # refused before any chunk
    forced = montecarlo_campaign(LINEAR, SPACE, 10_000, 1, options=CampaignOptions(2048, "serial", progress=None,
                                                                                    force=True))
    assert forced.attrs["N"] == 10_000


def test_a_campaign_beyond_the_free_disk_is_refused_naming_the_folder(monkeypatch, tmp_path):
    import shutil
    from collections import namedtuple

    usage = namedtuple("Usage", "total used free")
    monkeypatch.setattr(shutil, "disk_usage", lambda path: usage(10**6, 10**6 - 1000, 1000))
    out = tmp_path / "results" / "mc.nc"
    with pytest.raises(ResourceError, match=f"on disk in .*{tmp_path.name}.*more than the 1000 B free there"):
        montecarlo_campaign(LINEAR, SPACE, 10_000, 1, options=CampaignOptions(2048, "serial", progress=None, output=out))
