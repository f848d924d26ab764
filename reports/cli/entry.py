"""The ``mmguq`` console entry: :func:`reports.cli.main.main`, then an exit that skips the interpreter's teardown.

After the main job, Python's own teardown of its modules and objects (torch, Numba and LLVM, scikit-learn,
matplotlib, the job's results) takes about 3 s and writes nothing: every file is closed by then. :func:`run` registers
its exit handler before anything else does, so that it runs after every other one (they run last in, first out:
logging's, multiprocessing's, the thread pools'), flushes the standard streams and leaves with the command's status.
Called as :func:`reports.cli.main.main` (the tests do), nothing changes."""

import atexit
import os
import sys

_STATUS: list[int] = []


def _leave() -> None:
    if not _STATUS:  # main did not return (an uncaught error): the usual teardown
        return
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except (OSError, ValueError):  # a closed pipe or stream: nothing more to say on it
            pass
    os._exit(_STATUS[0])


def run() -> None:
    """``mmguq``: :func:`reports.cli.main.main`'s status as the process's, without the interpreter's teardown."""
    atexit.register(_leave)
    from reports.cli.main import main

    status = int(main())
    _STATUS.append(status)
    sys.exit(status)
