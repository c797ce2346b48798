"""`harness table N` (`make table1` ... `table4`): what the paper's Table N needs, resumed."""

from __future__ import annotations

import argparse
from pathlib import Path

from roadtrack.harness.cli import options

DEFAULT_TABLES = "results/tables"
DEFAULT_CONFIG = "configs/paper.yaml"


def add(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("table", help="run what the paper's Table N needs (resuming) and write "
                       "results/tables/tableN.{md,csv,tex}; prints the Markdown")
    p.add_argument("number", type=int, choices=[1, 2, 3, 4])
    options.add_config(p, default=DEFAULT_CONFIG)
    p.add_argument("--data-root", help="default: $ROADTRACK_DATA, else the config's data_root")
    options.add_cache(p, no_cache=False)
    p.add_argument("--tables-dir", default=DEFAULT_TABLES, help=f"default {DEFAULT_TABLES}")
    options.add_executor(p)
    p.set_defaults(func=cmd_table)


def cmd_table(args: argparse.Namespace) -> int:
    from roadtrack.harness.cli.run import execute
    from roadtrack.harness.report.tables import write_table
    from roadtrack.harness.runs.config import config_names, load_config

    paths = args.config or [DEFAULT_CONFIG]
    config = load_config(paths)
    if args.number not in config.tables:
        raise ValueError(f"{config_names(paths)}: no table {args.number} under tables:")
    run = execute(args, config, config.tables[args.number])
    (table,) = [t for t in run.tables if t.number == args.number]
    write_table(table, Path(args.tables_dir))
    print(table.markdown())
    return 0
