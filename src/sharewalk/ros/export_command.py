"""``sharewalk export RUN_DIR --format mcap|rosbag2 [--out PATH]``: the command-line wiring
of :mod:`sharewalk.ros.export`.

:func:`add_arguments` imports nothing heavy (``sharewalk --help`` stays fast);
:func:`run_command` writes the bag and returns the exit status: 0 done, 2 invalid input
(a folder that is not a run folder, a log without the columns a bag needs, an output
that cannot be written: an :class:`~sharewalk.errors.InputError` printed by the CLI),
1 internal error or interrupted (nothing half-written is left: the bag is written under
a temporary name and renamed).
"""

from __future__ import annotations

import argparse
from typing import Any

EXIT_OK, EXIT_INTERNAL, EXIT_INPUT = 0, 1, 2


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The arguments of ``sharewalk export``."""
    parser.add_argument("run_dir", metavar="RUN_DIR",
                        help="a run folder written by `sharewalk run ... --export FORMAT` (log.npz or log.parquet, and "
                             "run.json: the planned path and the map)")
    parser.add_argument("--format", dest="format", choices=("mcap", "rosbag2"), default="mcap",
                        help="mcap: one .mcap file; rosbag2: a rosbag2 folder (metadata.yaml and an MCAP "
                             "file) (default: %(default)s)")
    parser.add_argument("--out", default=None,
                        help="the bag to write (default: RUN_DIR/run.mcap or RUN_DIR/run_bag/)")
    parser.add_argument("--json", action="store_true", help="print the outcome as one JSON object on stdout")


def run_command(args: argparse.Namespace, out_console: Any, err_console: Any) -> int:
    """Run ``sharewalk export``; return the exit status (0 done, 1 internal or interrupted, 2 bad input)."""
    import json
    import sys

    from .export import export_run

    bag, summary = export_run(args.run_dir, args.format, out=args.out, with_summary=True)
    if args.json:
        sys.stdout.write(json.dumps({"bag": str(bag), **summary}) + "\n")
    else:
        out_console.print(f"wrote {bag} ({summary['messages']} messages on {len(summary['topics'])} topics, "
                          f"{summary['duration_s']:.3f} s)", markup=False)
    return EXIT_OK
