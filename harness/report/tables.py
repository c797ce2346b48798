"""The paper's Tables I-IV rebuilt from a run's metrics.csv, ours beside the paper's numbers.

Each table is a tidy frame: one row per (block, tracker, source), `source` being "ours",
"paper" or "diff" (ours - paper). A row of ours that has a paper counterpart is followed by
that paper row and the difference; trackers we cannot run (the paper's peers) are "paper"
rows alone. The same rows render as Markdown, CSV and LaTeX, so the three never disagree.
An experiment run with several seeds gives the mean over seeds ± its standard error, marked
where it differs from the experiment's first variant (`report/seeds.py`); the frame then also
holds `seeds`, `<metric>_se` and `marked` (the metrics marked), and CSV writes them.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path

import pandas as pd

from roadtrack.datasets.atomic import write_text_atomic
from roadtrack.harness.report import paper_values
from roadtrack.harness.report.seeds import (
    SE_TEXT,
    Estimate,
    detections_text,
    estimates,
    format_estimate,
    mark_text,
    seed_count,
    seeds_text,
)
from roadtrack.harness.scoring.score import COMBINED

ROMAN = {1: "I", 2: "II", 3: "III", 4: "IV"}
METRICS = (
    "FPS", "MT(%)", "ML(%)", "IDS", "FN", "FN(%)", "MOTP", "MOTA", "MOTA_noFP", "HOTA", "IDF1",
)
COUNTS = ("IDS", "FN")
FRAME_COLUMNS = ("block", "tracker", "source", *METRICS)
# With several seeds: how many, each metric's mean beside its standard error, what is marked.
SEEDED_COLUMNS = ("block", "tracker", "source", "seeds",
                  *(c for m in METRICS for c in (m, f"{m}_se")), "marked")
MOTION_NAMES = {
    "constvel": "Const. Vel", "socialforce": "SF", "rvo": "RVO", "simcai": "RoadTrack (SimCAI)",
}
ABLATION = ("constvel", "socialforce", "rvo", "simcai")  # Table IV's rows, in the paper's order
ABLATION_PAPER = {"constvel": "Const. Vel", "socialforce": "SF", "rvo": "RVO", "simcai": "SimCAI"}
EXPERIMENT_COUNT = {1: 1, 2: 1, 3: 2, 4: 1}
TITLES = {
    1: "Evaluation on the TRAF dataset",
    2: "Evaluation on KITTI-16 (local proxy)",
    3: "Evaluation on 2D MOT15 and MOT16",
    4: "Motion-model ablation on TRAF",
}
# The data each of the paper's tables is on: only an experiment on it is compared with the
# paper's rows. Another dataset (a user's own, DETRAC, KITTI) gets the table's shape, ours only.
PAPER_DATASETS = {1: {"traf"}, 2: {"mot15"}, 3: {"mot15", "mot16", "mot17"}, 4: {"traf"}}
SHAPES = {1: "Evaluation", 2: "Evaluation", 3: "Evaluation", 4: "Motion-model ablation"}
TABLE_EXPERIMENTS_HINT: dict[int, str] = {
    1: "one TRAF experiment (train); RoadTrack = motion simcai with params {}, other variants "
       "as baselines",
    2: "one 2D MOT15 train experiment on the KITTI sequences (e.g. KITTI-13, KITTI-17), a local "
       "proxy for the test sequence KITTI-16",
    3: "two experiments, in order: 2D MOT15 train, then MOT16-like (MOT16 or MOT17 train)",
    4: "one TRAF experiment running the motion models constvel, socialforce, rvo and simcai "
       "(each with params {})",
}
# The paper's columns in ours; "MOTA(%)" goes to the column of the table's MOTA convention.
PAPER_TO_OURS = {
    "FPS": "FPS", "MT(%)": "MT(%)", "ML(%)": "ML(%)", "IDS": "IDS", "FN": "FN", "FN(%)": "FN(%)",
    "MOTP(%)": "MOTP",
}
MOTA_TEXT = (
    "MOTA is the standard CLEAR MOTA, 100 (1 - (FN + FP + IDS) / GT); MOTA_noFP leaves false "
    "positives out, the paper's convention (100 - FN(%) - IDS(%))."
)
FPS_TEXT = (
    "FPS is tracker-only (predict, associate, update) on this machine; the paper's FPS was "
    "measured on the authors' machine."
)
UNITS_TEXT = (
    "MT(%) and ML(%) are percentages of ground-truth tracks, FN(%) of ground-truth boxes; "
    "diff = ours - paper; an empty cell is a figure the paper does not print."
)
LATEX_ESCAPES = {
    "\\": r"\textbackslash{}", "&": r"\&", "%": r"\%", "$": r"\$", "#": r"\#", "_": r"\_",
    "{": r"\{", "}": r"\}", "~": r"\textasciitilde{}", "^": r"\textasciicircum{}",
    "±": r"$\pm$",
}


@dataclass
class PaperTable:
    """One of the paper's tables: tidy rows plus the words that say what they are."""

    number: int
    title: str
    caption: str
    frame: pd.DataFrame

    def markdown(self) -> str:
        """Title, caption, then a GitHub table of the rounded rows."""
        return markdown_section(f"Table {ROMAN[self.number]}: {self.title}", self.caption,
                                self.frame)

    def csv(self) -> str:
        """The tidy rows at full precision (diff exactly ours - paper); empty = not printed."""
        return self.frame.to_csv(index=False, lineterminator="\n")

    def latex(self) -> str:
        """A complete table environment (needs booktabs and graphicx), text escaped."""
        text = _formatted(self.frame)
        lines = [
            r"\begin{table}[!htb]", r"\centering",
            rf"\caption{{{latex_escape(f'{self.title}. {self.caption}')}}}",
            rf"\label{{tab:roadtrack-table{self.number}}}",
            r"\resizebox{\linewidth}{!}{%",
            r"\begin{tabular}{lll" + "r" * len(METRICS) + "}", r"\toprule",
            " & ".join(latex_escape(c) for c in text.columns) + r" \\", r"\midrule",
        ]
        previous = None
        for row in text.itertuples(index=False):
            if previous is not None and row[0] != previous:
                lines.append(r"\midrule")
            previous = row[0]
            lines.append(" & ".join(latex_escape(str(v)) for v in row) + r" \\")
        lines += [r"\bottomrule", r"\end{tabular}", "}", r"\end{table}"]
        return "\n".join(lines) + "\n"


def markdown_section(title: str, caption: str, frame: pd.DataFrame) -> str:
    """`## title`, the caption, then a GitHub table of the frame's rounded rows."""
    table = _formatted(frame).to_markdown(index=False, tablefmt="github", disable_numparse=True)
    return f"## {title}\n\n{caption}\n\n{table}\n"


def latex_escape(text: str) -> str:
    """LaTeX's special characters as literals (captions hold '%', names hold '_')."""
    return "".join(LATEX_ESCAPES.get(ch, ch) for ch in text)


def _cell(value: object, column: str, source: str, se: object = None,
          marked: bool = False) -> str:
    """Counts whole, ratios to one decimal, differences signed; missing is empty. A mean over
    seeds (an `se` given) is 'mean ± se', counts too, to one decimal, MARK appended if marked."""
    if value is None or pd.isna(value):
        return ""
    number = float(value)
    if se is not None and not pd.isna(se):
        return format_estimate(Estimate(number, float(se), marked))
    if column in COUNTS:
        return f"{round(number):+d}" if source == "diff" else f"{round(number):d}"
    if source == "diff":
        return f"{0.0 if round(number, 1) == 0 else number:+.1f}"
    return f"{number:.1f}"


def _formatted(frame: pd.DataFrame) -> pd.DataFrame:
    """The frame as the strings Markdown and LaTeX print."""
    text = frame[["block", "tracker", "source"]].astype(str)
    seeded = "seeds" in frame
    for column in METRICS:
        ses = frame[f"{column}_se"] if seeded else [None] * len(frame)
        marks = frame["marked"] if seeded else [""] * len(frame)
        text[column] = [_cell(v, column, s, e, column in str(m).split())
                        for v, s, e, m in zip(frame[column], frame["source"], ses, marks,
                                              strict=True)]
    return text


def _ratio(part: object, whole: object) -> float:
    """100 * part / whole, NaN when there is no whole."""
    whole = float(whole)
    return 100.0 * float(part) / whole if whole > 0 else math.nan


def ours_values(row: pd.Series) -> dict[str, float]:
    """A metrics.csv row in the tables' columns: MT(%), ML(%), FN(%) from the counts."""
    return {
        "FPS": float(row["FPS"]), "MT(%)": _ratio(row["MT"], row["GT_IDs"]),
        "ML(%)": _ratio(row["ML"], row["GT_IDs"]), "IDS": float(row["IDSW"]),
        "FN": float(row["FN"]), "FN(%)": _ratio(row["FN"], row["GT_Dets"]),
        "MOTP": float(row["MOTP"]), "MOTA": float(row["MOTA"]),
        "MOTA_noFP": float(row["MOTA_noFP"]), "HOTA": float(row["HOTA"]),
        "IDF1": float(row["IDF1"]),
    }


def paper_frame(number: int) -> pd.DataFrame:
    """The paper's rows of one table in our columns (its MOTA in the column of its convention)."""
    raw = pd.DataFrame(list(paper_values.TABLES[number]), columns=list(paper_values.COLUMNS))
    frame = raw[["block", "tracker"]].copy()
    for paper_column, column in PAPER_TO_OURS.items():
        frame[column] = pd.to_numeric(raw[paper_column], errors="coerce")
    frame[paper_values.MOTA_CONVENTION[number]] = raw["MOTA(%)"].astype(float)
    return frame


def paper_values_of(number: int, block: str, tracker: str) -> dict[str, float]:
    """One paper row as {column: value}; a metric it does not print is NaN."""
    frame = paper_frame(number)
    match = frame[(frame["block"] == block) & (frame["tracker"] == tracker)]
    if len(match) != 1:
        raise KeyError(f"paper table {number} has no row ({block!r}, {tracker!r})")
    values = match.iloc[0]
    return {c: float(values[c]) if c in values and pd.notna(values[c]) else math.nan
            for c in METRICS}


def _row(block: str, tracker: str, source: str, values: dict[str, float]) -> dict[str, object]:
    return {"block": block, "tracker": tracker, "source": source} | values


def _compared(block: str, tracker: str, ours: dict[str, float],
              paper: dict[str, float]) -> list[dict[str, object]]:
    """Ours, the paper's, and ours - paper where both exist."""
    diff = {c: ours[c] - paper[c] for c in METRICS}
    return [_row(block, tracker, "ours", ours), _row(block, tracker, "paper", paper),
            _row(block, tracker, "diff", diff)]


def _paper_only(number: int, block: str, trackers: list[str] | None = None,
                shown_as: str | None = None) -> list[dict[str, object]]:
    """The paper's rows of one of its blocks, shown under `shown_as` (default: its own name)."""
    frame = paper_frame(number)
    frame = frame[frame["block"] == block]
    names = trackers if trackers is not None else list(frame["tracker"])
    return [_row(shown_as or block, name, "paper", paper_values_of(number, block, name))
            for name in names]


def _to_frame(rows: list[dict[str, object]]) -> pd.DataFrame:
    """Rows in FRAME_COLUMNS order (SEEDED_COLUMNS where a row is a mean over seeds); counts
    as nullable integers so CSV writes them whole (not so a mean over seeds: it is not)."""
    seeded = any("seeds" in r for r in rows)
    frame = pd.DataFrame(rows, columns=list(SEEDED_COLUMNS if seeded else FRAME_COLUMNS))
    numeric = [*METRICS, *(f"{c}_se" for c in METRICS)] if seeded else METRICS
    for column in numeric:
        frame[column] = pd.to_numeric(frame[column]).astype("Float64")
    if seeded:
        frame["seeds"] = pd.to_numeric(frame["seeds"]).astype("Int64")
        frame["marked"] = frame["marked"].fillna("")
        return frame
    for column in COUNTS:
        frame[column] = frame[column].round().astype("Int64")
    return frame


# -- the metrics of one experiment -------------------------------------------------------------


def _params_empty(value: object) -> bool:
    """A variant's `params` JSON is `{}` (the motion model's defaults)."""
    if not isinstance(value, str):
        return False
    try:
        return json.loads(value) == {}
    except ValueError:
        return False


@dataclass(frozen=True)
class Variant:
    """One variant of an experiment, as the tables name it."""

    variant: str
    motion: str
    default: bool  # the model with its defaults: params == {} and no grid or fit in the name

    @property
    def name(self) -> str:
        return MOTION_NAMES.get(self.motion, self.motion) if self.default else self.variant

    @property
    def roadtrack(self) -> bool:
        return self.motion == "simcai" and self.default


def _experiment(metrics: pd.DataFrame, number: int, name: str) -> pd.DataFrame:
    rows = metrics[metrics["experiment"] == name]
    if rows.empty:
        raise ValueError(
            f"table {number}: experiment {name!r} has no rows in metrics.csv "
            f"(table {number} expects {TABLE_EXPERIMENTS_HINT[number]})"
        )
    return rows


def _run_order(rows: pd.DataFrame) -> list[Variant]:
    """The experiment's variants in run order: the config's first motion model first."""
    unique = rows.drop_duplicates("variant")
    return [Variant(str(r.variant), str(r.motion),
                    _params_empty(r.params) and str(r.variant) == str(r.motion))
            for r in unique.itertuples(index=False)]


def _variants(rows: pd.DataFrame) -> list[Variant]:
    """The experiment's variants in run order, RoadTrack first."""
    return sorted(_run_order(rows), key=lambda v: not v.roadtrack)


NO_ROADTRACK = ("{name}: no RoadTrack variant (simcai with its default parameters) was run, "
                "so no row is compared with the paper's.")


def _roadtrack(variants: list[Variant]) -> list[Variant]:
    """[RoadTrack] to compare it, or [] where the experiment did not run it."""
    return [v for v in variants if v.roadtrack]


def _per_seed(rows: pd.DataFrame, variant: str, sequence: str) -> dict[int, dict[str, float]]:
    match = rows[(rows["variant"] == variant) & (rows["sequence"] == sequence)]
    return {int(r["seed"]): ours_values(r) for _, r in match.iterrows()}


def _values(rows: pd.DataFrame, number: int, variant: Variant, sequence: str
            ) -> dict[str, object]:
    """A variant's values on `sequence` (or COMBINED). With several seeds: the mean over the
    seeds' rows, `<metric>_se`, `seeds`, and `marked`: the metrics whose difference from the
    experiment's first variant, paired by seed, exceeds twice its standard error."""
    match = rows[(rows["variant"] == variant.variant) & (rows["sequence"] == sequence)]
    if match.empty:
        raise ValueError(f"table {number}: variant {variant.variant!r} of experiment "
                         f"{rows['experiment'].iloc[0]!r} has no {sequence} row")
    if seed_count(rows) < 2:
        return ours_values(match.iloc[0])
    first = _run_order(rows)[0].variant
    own = _per_seed(rows, variant.variant, sequence)
    found = estimates(own, METRICS, None if variant.variant == first
                      else _per_seed(rows, first, sequence))
    return ({c: e.mean for c, e in found.items()} | {f"{c}_se": e.se for c, e in found.items()}
            | {"seeds": len(own), "marked": " ".join(c for c, e in found.items() if e.marked)})


def _sequences(rows: pd.DataFrame) -> list[str]:
    return [str(s) for s in rows["sequence"].drop_duplicates() if s != COMBINED]


def _first(rows: pd.DataFrame, column: str) -> str:
    return str(rows[column].iloc[0])


def _data_text(rows: pd.DataFrame) -> str:
    """'<label>: <detections> (sequences ...)', how the caption names one experiment's data;
    several seeds are named once ('gt-noise maskrcnn-like seeds 0-4')."""
    detections = "; ".join(detections_text(rows))
    return (f"{_first(rows, 'label')}: {detections} ({_first(rows, 'dataset').upper()} "
            f"{_first(rows, 'split')} sequences {', '.join(_sequences(rows))})")


def _combined_rows(number: int, rows: pd.DataFrame, block: str,
                   paper: dict[Variant, tuple[int, str, str]]) -> list[dict[str, object]]:
    """The COMBINED row of every variant; those in `paper` followed by that row and the diff."""
    out: list[dict[str, object]] = []
    for variant in _variants(rows):
        ours = _values(rows, number, variant, COMBINED)
        if paper.get(variant) is not None:
            out += _compared(block, variant.name, ours, paper_values_of(*paper[variant]))
        else:
            out.append(_row(block, variant.name, "ours", ours))
    return out


def _sequence_rows(rows: pd.DataFrame, variants: list[Variant]) -> list[dict[str, object]]:
    """One block per sequence: each variant that ran it, ours only."""
    out: list[dict[str, object]] = []
    for sequence in _sequences(rows):
        present = set(rows.loc[rows["sequence"] == sequence, "variant"])
        out += [_row(sequence, v.name, "ours", _values(rows, 1, v, sequence))
                for v in variants if v.variant in present]
    return out


# -- the four tables ---------------------------------------------------------------------------


def _table1(rows: pd.DataFrame, name: str) -> tuple[list[dict[str, object]], str]:
    variants = _variants(rows)
    out = _sequence_rows(rows, variants)
    out += _combined_rows(1, rows, "Summary",
                          {v: (1, "Summary", "RoadTrack") for v in _roadtrack(variants)})
    out += _paper_only(1, "Summary", ["MOTDT", "MDP"])
    for block in (f"TRAF{i}" for i in range(1, 7)):
        out += _paper_only(1, block, shown_as=f"{block} (paper)")
    text = (
        "Ours: RoadTrack and every other variant the harness ran on the same detections, per "
        "sequence, then combined (block Summary, combined as TrackEval combines sequences). "
        "The paper's per-sequence rows TRAF1 to TRAF6 are in their own blocks, marked (paper), "
        "and not compared: the paper never says which video each is. The comparison is at the "
        "Summary block only: our combined RoadTrack row against the paper's RoadTrack Summary "
        "row. MOTDT and MDP cannot be run here: their rows are the paper's. The paper's MOTA is "
        "without false positives, compared with our MOTA_noFP."
    )
    return out, text


def _table2(rows: pd.DataFrame, name: str) -> tuple[list[dict[str, object]], str]:
    proxy = (f"proxy: {_first(rows, 'dataset').upper()} {_first(rows, 'split')} "
             f"{', '.join(_sequences(rows))}")
    block = f"KITTI-16 ({proxy})"
    out = _combined_rows(2, rows, block,
                         {v: (2, "KITTI-16", "RoadTrack") for v in _roadtrack(_variants(rows))})
    peers = [t for t in paper_frame(2)["tracker"] if t != "RoadTrack"]
    out += _paper_only(2, "KITTI-16", peers, shown_as=block)
    text = (
        f"KITTI-16 is a 2D MOT15 test sequence with no public ground truth, so ours is scored "
        f"locally on a {proxy}, combined; the paper's rows are KITTI-16 itself, scored by the "
        "MOTChallenge server. Compared: our combined RoadTrack row with the paper's RoadTrack "
        "KITTI-16 row; the five peers are the paper's rows. The paper's MOTA is the server's "
        "standard MOTA, compared with our MOTA."
    )
    return out, text


def _table3(blocks: list[pd.DataFrame], names: list[str]) -> tuple[list[dict[str, object]], str]:
    out: list[dict[str, object]] = []
    for rows, paper_block in zip(blocks, ("2D MOT15", "MOT16"), strict=True):
        label = _first(rows, "label")
        out += _combined_rows(3, rows, label, {v: (3, paper_block, "RoadTrack")
                                               for v in _roadtrack(_variants(rows))})
        paper = paper_frame(3)
        peers = [t for t in paper.loc[paper["block"] == paper_block, "tracker"]
                 if t != "RoadTrack"]
        out += _paper_only(3, paper_block, peers, shown_as=label)
    text = (
        "The paper's numbers are on the 2D MOT15 and MOT16 test sets, scored by the MOTChallenge "
        "server; ours are on train sequences with public ground truth, so the data differ as "
        "well as the run. Each block's combined RoadTrack row is compared with the paper's "
        "RoadTrack row of that block; the peers are the paper's rows. The paper's MOTA is the "
        "server's standard MOTA, compared with our MOTA."
    )
    return out, text


def _table4(rows: pd.DataFrame, name: str) -> tuple[list[dict[str, object]], str]:
    variants = {v.motion: v for v in _variants(rows) if v.default}
    block = _first(rows, "label")
    out: list[dict[str, object]] = []
    for motion in ABLATION:
        paper = paper_values_of(4, "TRAF", ABLATION_PAPER[motion])
        if motion not in variants:  # not run: the paper's row alone
            out.append(_row(block, ABLATION_PAPER[motion], "paper", paper))
            continue
        ours = _values(rows, 4, variants[motion], COMBINED)
        out += _compared(block, ABLATION_PAPER[motion], ours, paper)
    shown = {variants[m].variant for m in ABLATION if m in variants}
    out += [_row(block, v.name, "ours", _values(rows, 4, v, COMBINED))
            for v in _variants(rows) if v.variant not in shown]
    text = (
        "The motion model swapped in the same tracker on the same detections: constant "
        "velocity, Social Forces, RVO and SimCAI, each combined row compared with the paper's "
        "row of that model (other variants of the experiment follow, not compared). The paper "
        "prints about 30 FPS for all four. The paper's MOTA is without false positives, "
        "compared with our MOTA_noFP."
    )
    missing = [ABLATION_PAPER[m] for m in ABLATION if m not in variants]
    if missing:
        text += (f" Not run with default parameters here, so the paper's row alone: "
                 f"{', '.join(missing)}.")
    return out, text


def build_table(number: int, metrics: pd.DataFrame, experiments: list[str],
                notes: list[str] | None = None) -> PaperTable:
    """Table `number` (1-4) from a run's metrics.csv rows and the experiments that feed it."""
    if number not in EXPERIMENT_COUNT:
        raise ValueError(f"no paper table {number}: tables are 1 to 4")
    if len(experiments) != EXPERIMENT_COUNT[number]:
        raise ValueError(f"table {number} takes {EXPERIMENT_COUNT[number]} experiment(s), got "
                         f"{experiments}: {TABLE_EXPERIMENTS_HINT[number]}")
    blocks = [_experiment(metrics, number, name) for name in experiments]
    if number == 1:
        rows, text = _table1(blocks[0], experiments[0])
    elif number == 2:
        rows, text = _table2(blocks[0], experiments[0])
    elif number == 3:
        rows, text = _table3(blocks, experiments)
    else:
        rows, text = _table4(blocks[0], experiments[0])
    datasets = sorted({_first(b, "dataset") for b in blocks})
    on_paper_data = set(datasets) <= PAPER_DATASETS[number]
    data = "Data: " + "; ".join(_data_text(b) for b in blocks) + "."
    if number != 4 and on_paper_data:
        data += "".join(" " + NO_ROADTRACK.format(name=name)
                        for name, b in zip(experiments, blocks, strict=True)
                        if not _roadtrack(_variants(b)))
    title = TITLES[number]
    if not on_paper_data:
        rows = [r for r in rows if r["source"] == "ours"]
        shown = ", ".join(d.upper() for d in datasets)
        title = f"{SHAPES[number]} on {shown}"
        text = (f"The shape of the paper's Table {ROMAN[number]}, on {shown}: the paper's "
                f"rows are on {', '.join(sorted(d.upper() for d in PAPER_DATASETS[number]))}, "
                "other data, so none is shown and nothing is compared. Every row is ours.")
    caption = " ".join([text, data, *_seeds_notes(blocks), MOTA_TEXT, UNITS_TEXT, FPS_TEXT,
                        *(notes or [])])
    return PaperTable(number, title, caption, _to_frame(rows))


def _seeds_notes(blocks: list[pd.DataFrame]) -> list[str]:
    """What the ± and the marks mean, for the experiments run with several seeds."""
    out = []
    for rows in blocks:
        n = seed_count(rows)
        if n < 2:
            continue
        first = _run_order(rows)[0].name
        out.append(f"{_first(rows, 'label')}: {n} seeds ({seeds_text(rows['seed'])}) of the "
                   "simulated detections; each value of ours is the mean over seeds of that "
                   f"seed's value (COMBINED: all sequences of the seed) ± its standard error; "
                   f"{mark_text(first)}; diff = mean - paper.")
    if out:
        out.append(SE_TEXT[0].upper() + SE_TEXT[1:] + ".")
    return out


def write_table(table: PaperTable, folder: Path) -> list[Path]:
    """folder/table{N}.md, .csv and .tex, each written atomically."""
    folder = Path(folder)
    stem = folder / f"table{table.number}"
    outputs = {".md": table.markdown(), ".csv": table.csv(), ".tex": table.latex()}
    return [write_text_atomic(stem.with_suffix(ext), text) for ext, text in outputs.items()]
