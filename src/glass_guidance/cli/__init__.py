"""Command-line interface ``glass`` (thin: parse, call the API, write, exit codes).

User mistakes (bad files, bad values) print one line ``glass: error: ...`` to stderr and exit
with status 2, before anything is written. One module per command; this one only assembles
the group.
"""

from __future__ import annotations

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

__all__ = ["main", "user_errors"]


@click.group(cls=GlassGroup, context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, prog_name="glass")
def main() -> None:
    """GLASS standoff-inspection guidance: run scenarios, reproduce the paper, compare, sweep."""


for _command in (run_cmd, reproduce_cmd, tune, compare, sweep, evaluate, fly, sim_vehicle,
                 plan_cmd):
    main.add_command(_command)

if __name__ == "__main__":  # pragma: no cover
    main()
