"""`harness demo` (`make demo`): the embedded default, the packaged demo.yaml run like any
config (resumable, same folder): the four motion models on a generated dense scene."""

from __future__ import annotations

import argparse
from pathlib import Path

from roadtrack.harness.cli import options

DEMO_CONFIG = Path(__file__).with_name("demo.yaml")  # installed with the package


def add(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("demo", help="the embedded default: the four motion models on a "
                       "generated dense traffic scene (no download needed); table with FPS, "
                       "plots")
    options.add_executor(p)
    p.set_defaults(func=cmd_demo)


def cmd_demo(args: argparse.Namespace) -> int:
    from roadtrack.harness.cli.run import execute, print_run
    from roadtrack.harness.runs.config import load_config

    run = execute(args, load_config(DEMO_CONFIG))
    print_run(run)
    for plot in sorted((run.folder / "plots").glob("*.png")):
        print(f"plot: {plot}")
    return 0
