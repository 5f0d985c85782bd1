"""experiment: the paper's study, simulated (Table II, Fig. 8).

The experiment is the simulation runner's (``dolphin-sitl experiment``, ``sitl_runner``);
dolphin-gcs keeps the command under its first name and hands every argument over to it
unread, so both take the same options and ``--help`` shows dolphin-sitl's.
"""

from __future__ import annotations

import argparse

from groundstation.cli.common import Adder


def cmd_experiment(args: argparse.Namespace) -> int:
    from sitl_runner.cli import main as sitl_main

    return sitl_main(["experiment", *args.sitl_args])


def register(add: Adder, conn: argparse.ArgumentParser) -> None:
    """Add experiment to ``dolphin-gcs``: ``dolphin-sitl experiment`` under its first name."""
    p = add(
        "experiment",
        cmd_experiment,
        "Reproduce the paper's study: look-ahead 1.5/1.75/2.0 L x LOS/ALOS x maximum "
        "amplitude/amplitude control, simulated in parallel; writes Table II (Markdown, CSV), "
        "the Fig. 8 plots and a summary of where the results agree with the paper "
        "(= dolphin-sitl experiment).",
        add_help=False,
        prefix_chars="\0",  # no option is this parser's: all of them go to dolphin-sitl
    )
    p.add_argument("sitl_args", nargs=argparse.REMAINDER)
