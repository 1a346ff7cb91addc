"""Command-line interface ``glass`` (thin: parse, call the API, write, exit codes).

User mistakes (bad files, bad values) print one line ``glass: error: ...`` to stderr and exit
with status 2, before anything is written. One module per command; this one only assembles
the group.
"""

from __future__ import annotations

import atexit
import os
import sys
import threading

import click

from glass_guidance import __version__
from glass_guidance.cli.compare import compare, tune
from glass_guidance.cli.errors import GlassGroup, user_errors
from glass_guidance.cli.evaluate import evaluate
from glass_guidance.cli.fly import fly
from glass_guidance.cli.plan import plan_cmd
from glass_guidance.cli.reproduce import reproduce_cmd
from glass_guidance.cli.run import run_cmd
from glass_guidance.cli.sim_vehicle import sim_vehicle
from glass_guidance.cli.sweep import sweep

__all__ = ["main", "console", "user_errors"]


@click.group(cls=GlassGroup, context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, prog_name="glass")
def main() -> None:
    """GLASS standoff-inspection guidance: run scenarios, reproduce the paper, compare, sweep."""


for _command in (run_cmd, reproduce_cmd, tune, compare, sweep, evaluate, fly, sim_vehicle,
                 plan_cmd):
    main.add_command(_command)


def console() -> None:
    """The ``glass`` console script: :func:`main`, then exit without the interpreter's teardown.

    When ``main`` returns, the work is done and every output file closed. The interpreter's
    teardown after that (freeing the module state of Numba, pandas and matplotlib) took
    ~0.3 s of a 2 s ``glass run``. Here the exit handlers run (``atexit``: temporary
    directories, Dask, logging), the streams are flushed and the process exits with ``main``'s
    status. With another thread still running, or an exception ``main`` did not turn into a
    status, the exit is Python's own.
    """
    try:
        main()
        code = 0
    except SystemExit as exc:
        if exc.code is not None and not isinstance(exc.code, int):
            raise  # a message to print: Python's own exit prints it
        code = exc.code or 0
    if threading.active_count() > 1 or not -(2**31) <= code < 2**31:
        sys.exit(code)
    atexit._run_exitfuncs()
    for stream in (sys.stdout, sys.stderr):
        try:
            if stream is not None and not stream.closed:
                stream.flush()
        except (OSError, ValueError):  # a closed pipe, a full disk: Python's exit gives 120
            code = 120
    os._exit(code)


if __name__ == "__main__":  # pragma: no cover
    main()
