"""``python -m reports.cli``: the ``mmguq`` command."""

from reports.cli.entry import run

run()
