"""The ``mmguq`` entry (reports.cli.entry): the command's status and everything it printed survive the exit that skips
the interpreter's teardown."""

import json
import subprocess
import sys


def _mmguq(*args):
    return subprocess.run([sys.executable, "-m", "reports.cli", *args], capture_output=True, text=True, timeout=300)


def test_output_and_status_survive_the_fast_exit():
    done = _mmguq("simulate", "turning", "--json")
    assert done.returncode == 0, done.stderr
    report = json.loads(done.stdout)  # the whole JSON object, flushed before the exit
    assert report["manoeuvre"] == "turning" and report["indices"]["tactical_diameter_lpp"] > 0
    bad = _mmguq("simulate", "turning", "--rudder", "99")
    assert bad.returncode == 2 and bad.stderr.startswith("mmguq: error:") and bad.stdout == ""
    assert _mmguq("--help").returncode == 0
