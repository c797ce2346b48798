"""`harness`: the command line, one module per command; shared flags live in `options`.

Exit codes: 0 success, 2 bad input (message on stderr, nothing half-written), 1 a check failed
(`regress` out of bounds, `datasets verify` found problems) or a run's executor could not go on
(a Dask cluster with no worker for $ROADTRACK_DASK_WORKER_TIMEOUT s, its scheduler gone, a
worker process killed), 130 Ctrl-C and 143 SIGTERM (128 + the signal, the shell's convention):
a stopped run keeps its complete units, and one line on stderr says how many and that the
same command resumes. Command modules import their heavy dependencies inside the command, so
the thread variables of tracking commands are set before numpy loads.
"""

from __future__ import annotations

import argparse
import importlib
import signal
import sys
import warnings
from collections.abc import Sequence as Seq

from roadtrack.harness.runs.executors import (
    ExecutorLost,
    interrupt_within,
    terminate_as_interrupt,
)

EXIT_BAD_INPUT = 2
EXIT_FAILED = 1
# Modules in the order `harness --help` lists their commands.
COMMAND_MODULES = ("datasets", "score", "run", "detect", "bench", "demo", "table", "regress",
                   "render", "tune", "train_motion")
TRACKING_COMMANDS = ("run", "compare", "bench", "demo", "table", "regress", "tune",
                     "train-motion")


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="harness",
        description="RoadTrack harness: datasets, tracking runs, devkit-exact scoring, benchmarks.",
    )
    parser.add_argument("--version", action="version", version=f"%(prog)s {_version()}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="<command>")
    for name in COMMAND_MODULES:
        importlib.import_module(f"{__name__}.{name}").add(sub)
    return parser


def _version() -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("roadtrack")
    except PackageNotFoundError:  # pragma: no cover - running from a source tree
        return "unknown"


def _show_warning(message, category, filename, lineno, file=None, line=None) -> None:
    print(f"warning: {message}", file=sys.stderr)


SUBCOMMANDS = {("detect", "fit"), ("detect", "validate")}  # parsed as detect-fit, ...


def main(argv: Seq[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if tuple(argv[:2]) in SUBCOMMANDS:
        argv = [f"{argv[0]}-{argv[1]}", *argv[2:]]
    args = build_parser().parse_args(argv)
    if args.command in TRACKING_COMMANDS:
        from roadtrack.harness.runs.threads import set_thread_variables

        set_thread_variables()  # workers inherit them; timed passes also pin_threads()
        terminate_as_interrupt()  # SIGTERM stops a run as Ctrl-C does
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("default")
            warnings.showwarning = _show_warning  # restored when the block ends
            return args.func(args)
    except ValueError as exc:  # DataError and ConfigError are ValueErrors
        print(f"harness {args.command}: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except ExecutorLost as exc:  # says what is complete and that a rerun resumes
        print(f"harness {args.command}: error: {exc}", file=sys.stderr)
        return EXIT_FAILED
    except (KeyboardInterrupt, SystemError) as exc:  # Ctrl-C, or SIGTERM as Interrupted
        interrupt = interrupt_within(exc)  # a SystemError wrapping one (numba): the same
        if interrupt is None:
            raise
        # A run's phase says what it keeps; stopped anywhere else, nothing is half-written.
        line = (str(interrupt) if interrupt.args
                else "interrupted; run the same command again to resume")
        print(f"harness {args.command}: {line}", file=sys.stderr)
        return 128 + getattr(interrupt, "signum", signal.SIGINT)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
