"""What a finished run shows: the paper's tables it describes, plots, and a README listing all.

Tables come from `metrics.csv`'s rows only; an experiment with nothing scored (a test split:
submission only) adds its notes to the caption instead of rows.
"""

from __future__ import annotations

from pathlib import Path

from roadtrack.datasets.atomic import write_text_atomic
from roadtrack.harness.report.class_tables import ClassTable, class_table, write_class_table
from roadtrack.harness.report.plots import write_plots
from roadtrack.harness.report.tables import PaperTable, build_table, write_table
from roadtrack.harness.runs.config import Config
from roadtrack.harness.runs.execute import Run


def run_tables(run: Run, config: Config, numbers: list[int] | None = None) -> list[PaperTable]:
    """The config's tables (or `numbers` of them) whose experiments this run holds."""
    out = []
    ran = set(run.notes)
    for number, names in sorted(config.tables.items()):
        if (numbers is not None and number not in numbers) or not set(names) <= ran:
            continue
        scored = [n for n in names if (run.metrics["experiment"] == n).any()]
        notes = [f"{n}: {note}" for n in names for note in run.notes.get(n, [])]
        out.append(build_table(number, run.metrics, scored, notes))
    return out


def _readme(run: Run, tables: list[Path], plots: list[Path]) -> str:
    folder = run.folder
    lines = [f"# Run `{folder.name}`", "",
             f"{len(run.units)} units ({run.ran} run this time, the rest were complete).", "",
             "- `config.yaml`: the resolved config, every variant and parameter as run",
             "- `fingerprint.json`: machine, library versions, git sha, code hash",
             "- `metrics.csv`: scores per experiment, variant and sequence, and COMBINED",
             *(["- `metrics_by_class.csv`: the same per agent class, and the class averages"]
               if len(run.class_metrics) else []),
             "- `timings.csv`: tracker-only timing per unit",
             "- `outputs/`: tracker outputs in MOTChallenge layout", "- `units/`: unit records"]
    if tables:
        lines += ["", "## Tables", ""] + [f"- [{p.name}]({p.relative_to(folder)})"
                                          for p in tables]
    if plots:
        lines += ["", "## Plots", ""] + [f"- ![{p.stem}]({p.relative_to(folder)})" for p in plots]
    notes = [f"- {name}: {note}" for name, items in run.notes.items() for note in items]
    if notes:
        lines += ["", "## Notes", "", *notes]
    return "\n".join(lines) + "\n"


def class_tables(run: Run) -> list[ClassTable]:
    """A per-class table for each experiment whose dataset has classes."""
    found = (class_table(run.metrics, run.class_metrics, name)
             for name in dict.fromkeys(u.experiment for u in run.units))
    return [t for t in found if t is not None]


def finish(run: Run, config: Config) -> list[PaperTable]:
    """Write tables, plots and the README into the run folder; return the paper's tables
    (the per-class tables go to `run.class_tables`)."""
    tables = run_tables(run, config)
    table_files = [p for t in tables for p in write_table(t, run.folder / "tables")
                   if p.suffix == ".md"]
    run.class_tables = class_tables(run)
    table_files += [p for t in run.class_tables
                    for p in write_class_table(t, run.folder / "tables") if p.suffix == ".md"]
    plots = write_plots(run.metrics, run.timings, run.folder / "plots")
    write_text_atomic(run.folder / "README.md", _readme(run, table_files, plots))
    return tables
