"""A first run says that it compiles the kernel, once; a later one loads it without a word."""

import io
import os
import subprocess
import sys
from pathlib import Path

import pytest

from mmg.simulation import numba_backend

pytest.importorskip("numba")

ROOT = Path(__file__).resolve().parents[2]
NOTICE = "mmg: compiling the simulation kernel"


@pytest.fixture
def fresh_process(monkeypatch):
    """This process as if it had announced nothing yet."""
    monkeypatch.setattr(numba_backend, "_ANNOUNCED", set())


def test_one_line_when_the_kernel_is_not_ready(fresh_process, monkeypatch):
    monkeypatch.setattr(numba_backend, "kernel_ready", lambda kernel="block": False)
    stream = io.StringIO()
    numba_backend.compile_notice("block", stream)
    numba_backend.compile_notice("block", stream)  # a second stepper of the same process says nothing more
    lines = stream.getvalue().splitlines()
    assert len(lines) == 1 and lines[0].startswith(NOTICE)
    assert "once per machine" in lines[0] and f"about {numba_backend.COMPILE_TIME_S} s" in lines[0]


def test_nothing_when_it_is_ready(fresh_process, monkeypatch):
    monkeypatch.setattr(numba_backend, "kernel_ready", lambda kernel="block": True)
    stream = io.StringIO()
    numba_backend.compile_notice("block", stream)
    assert stream.getvalue() == ""
    assert numba_backend.prepare_kernel_in_background() is None  # nothing to compile beside the job


def _fresh_cache_run(cache: Path) -> subprocess.CompletedProcess:
    """One process with ``cache`` as its cache folder: whether the kernel was ready, whether prepare_kernel compiled
    it, whether it is ready after, and how many processes compiled it beside this one, with their exit codes (none
    where nothing was compiled)."""
    code = ("from mmg.simulation import numba_backend as b\n"
            "started, background = [], b.prepare_kernel_in_background\n"
            "def spy(*args):\n    started.append(background(*args)); return started[-1]\n"
            "b.prepare_kernel_in_background = spy\n"
            "before = b.kernel_ready(); compiled = b.prepare_kernel()\n"
            "processes = started[0].processes if started and started[0] is not None else []\n"
            "print(before, compiled, b.kernel_ready(), len(processes), *[p.returncode for p in processes])")
    env = {**os.environ, "MMG_UQ_CACHE_DIR": str(cache), "PYTHONPATH": str(ROOT)}
    return subprocess.run([sys.executable, "-c", code], cwd=ROOT, env=env, capture_output=True, text=True, check=True,
                          timeout=900)


@pytest.fixture(scope="module")
def fresh_cache(tmp_path_factory):
    """An empty cache folder and the first process's run in it (the one compile of the kernel that both slow tests
    below look at: about a minute, so it is made once)."""
    cache = tmp_path_factory.mktemp("kernel-cache")
    return cache, _fresh_cache_run(cache)


@pytest.mark.slow
def test_a_fresh_machine_compiles_once_and_says_so(fresh_cache):
    """An empty cache folder: the first process compiles (one notice line) and leaves the kernel cached; the second
    finds it and says nothing."""
    cache, first = fresh_cache
    assert first.stdout.split()[:3] == ["False", "True", "True"]
    assert [line for line in first.stderr.splitlines() if line.startswith(NOTICE)] == [first.stderr.strip()]
    second = _fresh_cache_run(cache)
    assert second.stdout.split() == ["True", "False", "True", "0"]
    assert NOTICE not in second.stderr


def test_each_half_of_the_block_kernel_calls_only_its_model():
    """load_kernel(part=...): the extended half calls the extended kernels where the standard's are called (the same
    argument types), the standard half makes the extended calls do nothing; the module is as it was afterwards."""
    from mmg.simulation import numba_block

    class Stepper:
        compiled, extended = "standard step", "extended step"

    before = numba_block.yaw_rate_blocks, numba_block.yaw_rate_blocks_extended
    with numba_backend._half(stepper := Stepper(), "extended"):
        assert stepper.compiled == "extended step" and numba_block.yaw_rate_blocks is before[1]
    assert (numba_block.yaw_rate_blocks, numba_block.yaw_rate_blocks_extended) == before
    with numba_backend._half(stepper := Stepper(), "standard"):
        assert stepper.compiled == "standard step" and stepper.extended is numba_backend._nothing
        assert numba_block.yaw_rate_blocks is before[0] and numba_block.yaw_rate_blocks_extended is numba_backend._nothing
    assert (numba_block.yaw_rate_blocks, numba_block.yaw_rate_blocks_extended) == before
    with pytest.raises(ValueError, match="part applies to the block kernel"):
        numba_backend.load_kernel("scalar", "standard")


@pytest.mark.slow
def test_the_two_halves_compiled_side_by_side_make_the_kernel(fresh_cache):
    """An empty cache folder: prepare_kernel compiles the two halves in two processes (prepare_kernel_in_background),
    says so once, and a later process finds the whole kernel ready and simulates with it as the numpy model does."""
    cache, first = fresh_cache
    assert first.stdout.split()[3:] == ["2", "0", "0"]
    assert [line for line in first.stderr.splitlines() if line.startswith(NOTICE)] == [first.stderr.strip()]
    env = {**os.environ, "MMG_UQ_CACHE_DIR": str(cache), "PYTHONPATH": str(ROOT)}
    check = ("import numpy as np, mmg\nfrom mmg.simulation import numba_backend as nbk, numba_block as nb\n"
             "from mmg.simulation.simulate import Execution\nready = nbk.kernel_ready()\n"
             "l7 = mmg.load_ship('kvlcc2-l7'); c = l7.coefficients.repeat(3)\n"
             "a, b = (mmg.simulate(l7, c, mmg.ZigZag(20, 20), execution=Execution(k)) for k in ('numba', 'numpy'))\n"
             # a crash stop with 20 deg of rudder: astern revolutions and the low-speed hull, the extended model's
             # half of the kernel, its step and its yaw accelerations at the saved states
             "from mmg.simulation.backends import yaw_accelerations as ya\n"
             "s, t = (mmg.simulate(l7, c, mmg.Stopping(rudder_deg=20.0), execution=Execution(k)) "
             "for k in ('numba', 'numpy'))\n"
             "stop = float(max(np.max(np.abs(s[k].values - t[k].values)) for k in ('u', 'r'))) "
             "if s.sizes == t.sizes else np.inf\n"
             "yaw = float(np.max(np.abs(ya(t, l7, c, backend='numba') - ya(t, l7, c, backend='numpy'))))\n"
             "nbk.load_kernel('block')  # every kernel with its own call's arguments: none compiled again\n"
             "misses = sum(len(d.stats.cache_misses) for d in (nb.rk4_blocks, nb.rk4_blocks_extended, "
             "nb.yaw_rate_blocks, nb.yaw_rate_blocks_extended))\n"
             "print(ready, float(np.max(np.abs(a.psi.values - b.psi.values))), stop, yaw, misses)")
    second = subprocess.run([sys.executable, "-c", check], cwd=ROOT, env=env, capture_output=True, text=True,
                            check=True, timeout=900)
    ready, gap, stop_gap, yaw_gap, misses = second.stdout.split()
    assert ready == "True" and float(gap) < 1e-9 and misses == "0" and NOTICE not in second.stderr
    # each half runs its own model: the extended one was the standard's when the halves' copies shared a name
    assert float(stop_gap) < 1e-9, "the crash stop's surge speed [m/s] or yaw rate [rad/s] differs from numpy's"
    assert float(yaw_gap) < 1e-12, "the crash stop's yaw accelerations [rad/s^2] differ from numpy's"


def test_every_compiled_function_of_the_kernels_has_a_name_of_its_own():
    """Numba names a compiled function by its module and qualified name (and a number counted in the process that
    compiles it): two copies with one name, compiled in two processes and cached, let the kernel that loads second call
    the other's code (the extended model's step ran the standard's, fixed by naming each variant's copies apart). Every
    jitted function reachable from the kernel modules, their variants' scopes included, has a qualified name no other
    has."""
    from numba.core.registry import CPUDispatcher

    from mmg.simulation import numba_block, numba_kernels

    seen, stack = {}, [vars(numba_block), vars(numba_kernels)]
    while stack:
        for value in stack.pop().values():
            if isinstance(value, CPUDispatcher) and id(value) not in {id(d) for d in seen.values()}:
                name = f"{value.py_func.__module__}.{value.py_func.__qualname__}"
                assert name not in seen, f"two compiled functions named {name}"
                seen[name] = value
                stack.append(value.py_func.__globals__)
    copies = {f"mmg.simulation.numba_block.{fn}_{variant}" for fn in ("_stage", "_step", "_blocks", "_yaw_rates")
              for variant in ("standard", "extended")}
    assert copies <= set(seen), f"the block loop's variants' copies, missing: {sorted(copies - set(seen))}"
