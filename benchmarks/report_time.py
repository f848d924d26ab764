"""How long the main job takes: ``mmguq report`` and ``mmguq report --quick``, run in turn on the same
machine as a user runs them (a fresh process each, start-up included), with the wall time of each
stage from the run's own ``run.json`` (``wall_times_s``). Run it, don't assert it:

    python benchmarks/report_time.py --json [--only quick|full] [--workers N] [--keep DIR]

``wall_s`` is the whole process from outside (time.perf_counter around it); ``stages_s`` the job's
own stage timings; ``machine`` the core count and the load average before and after, since the
figures are only comparable between runs on the same, equally loaded machine. ``busy_core_s`` is the
CPU time the whole machine spent busy during the run (every process: the job, its workers and any
other load), and ``mean_busy_cores`` that over ``wall_s``: below the core count, part of the job ran on
fewer cores than there are (its serial stages).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _busy_seconds() -> float:
    """CPU seconds the machine has spent busy since boot, all cores and processes: user, nice, system and interrupt
    time (psutil; not idle, I/O wait or a hypervisor's steal; guest time is inside user time already)."""
    import psutil

    t = psutil.cpu_times()
    return sum(getattr(t, name, 0.0) for name in ("user", "nice", "system", "irq", "softirq"))


def run_report(out: Path, quick: bool, workers: int | None, seed: int) -> dict:
    """One ``python -m reports.cli report`` in a fresh process; its wall time and stage times."""
    cmd = [sys.executable, "-m", "reports.cli", "report", "--out", str(out), "--seed", str(seed), "--no-progress"]
    if quick:
        cmd.append("--quick")
    if workers is not None:
        cmd += ["--workers", str(workers)]
    env = {**os.environ, "PYTHONPATH": str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", "")}
    load_before = list(os.getloadavg())
    busy_before = _busy_seconds()
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, cwd=ROOT, env=env, capture_output=True, text=True, check=False)
    wall = time.perf_counter() - t0
    busy = _busy_seconds() - busy_before
    result = {"command": " ".join(["mmguq"] + cmd[3:]), "returncode": proc.returncode, "wall_s": wall,
              "busy_core_s": busy, "mean_busy_cores": busy / wall,
              "load_average_before": load_before, "load_average_after": list(os.getloadavg())}
    if proc.returncode != 0:
        result["stderr_tail"] = proc.stderr[-2000:]
        return result
    run = json.loads((out / "run.json").read_text())
    result["stages_s"] = run.get("wall_times_s", {})
    result["job_total_s"] = result["stages_s"].get("total")
    result["startup_and_exit_s"] = None if result["job_total_s"] is None else wall - result["job_total_s"]
    return result


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true", help="print one JSON object (default: a table)")
    ap.add_argument("--only", choices=("quick", "full"), default=None, help="run one budget only")
    ap.add_argument("--workers", type=int, default=None, help="passed to mmguq report (default: all cores)")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--keep", type=Path, default=None, help="write the reports here (default: a temporary folder)")
    args = ap.parse_args(argv)
    budgets = [b for b in ("quick", "full") if args.only in (None, b)]
    res = {"benchmark": "report_time", "machine": {
        "cores_usable": len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count(),
        "python": platform.python_version(), "platform": platform.platform()}}
    with tempfile.TemporaryDirectory() as tmp:
        base = Path(tmp) if args.keep is None else args.keep
        for budget in budgets:
            print(f"[report_time] mmguq report{' --quick' if budget == 'quick' else ''}", file=sys.stderr, flush=True)
            res[budget] = run_report(base / budget, budget == "quick", args.workers, args.seed)
    if args.json:
        print(json.dumps(res, indent=2))
    else:
        for budget in budgets:
            r = res[budget]
            print(f"{r['command']}: {r['wall_s']:.1f} s (exit {r['returncode']}), "
                  f"{r['mean_busy_cores']:.2f} cores busy on average")
            for stage, s in r.get("stages_s", {}).items():
                print(f"  {stage:50s} {s:8.1f} s")
    return 0 if all(res[b]["returncode"] == 0 for b in budgets) else 1


if __name__ == "__main__":
    raise SystemExit(main())
