"""The job's measured runs (reports.holdout.available_runs): read once per process while a file is unchanged, and
read again when it changes."""

import shutil

import pytest

from mmg.io.data_paths import data_dir
from reports.holdout import available_runs
from surrogate.calibration.index_targets import target_of

HSVA = data_dir() / "kvlcc2" / "free_running_hsva"


@pytest.mark.skipif(not HSVA.is_dir(), reason=f"HSVA runs not found under {HSVA} (set MMGUQ_DATA)")
def test_a_changed_run_file_is_read_again(tmp_path, l7):
    from mmg.io.runs import read_run

    name = "HSVA_CPMC_KVLCC2_Z_10_05.dat"
    shutil.copy(HSVA / name, tmp_path / name)
    first, missing = available_runs(l7, [tmp_path])
    assert [t.name for t in first] == ["hsva_10_05"] and "hsva_20_05" in missing
    again, _ = available_runs(l7, [tmp_path])
    assert again[0] is first[0]  # unchanged: the same target, not read again
    assert first[0].measured == target_of(read_run(HSVA / name), "hsva_10_05").measured
    shutil.copy(HSVA / "HSVA_CPMC_KVLCC2_Z_20_05.dat", tmp_path / name)  # other content under the same name
    with pytest.raises(ValueError, match="the title says Z20/5 but the file name says Z10/05"):
        available_runs(l7, [tmp_path])  # read again, and refused
