"""The same command writes the same file in every process: nothing the numbers or the order of a file depend on may
follow a set's order, which follows the strings' hashes (PYTHONHASHSEED, a new one per process)."""

import os
import subprocess
import sys

import pytest

import mmg

HAVE_RUNS = all(mmg.marin_run_path(r).is_file() for r in ("tc_35", "zz_20"))


@pytest.mark.slow
@pytest.mark.skipif(not HAVE_RUNS, reason="MARIN free-running data not found (set MMGUQ_DATA)")
def test_calibrate_writes_the_same_coefficient_file_whatever_the_string_hashes(tmp_path):
    """`mmguq calibrate --fit tc_35,zz_20 --samples 20` with hash seeds 0 and 1: the same bytes. Before, the captive
    prior's covariance differed in its last bits and the [discrepancy] table changed its order between the two."""
    files = []
    for seed in ("0", "1"):
        out = tmp_path / f"cal_{seed}.toml"
        subprocess.run([sys.executable, "-m", "reports.cli", "calibrate", "--fit", "tc_35,zz_20", "--samples", "20",
                        "--out", str(out)], capture_output=True, text=True, check=True,
                       env={**os.environ, "PYTHONHASHSEED": seed})
        files.append(out.read_bytes())
    assert b"[discrepancy]" in files[0] and files[0] == files[1]
