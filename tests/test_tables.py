"""The paper's tables: our numbers beside the paper's, conventions kept apart, three renderings.

All metrics are synthetic (built here in metrics.csv's exact columns); the paper's numbers are
checked against the paper's own LaTeX, so a transcription typo fails.
"""

from __future__ import annotations

import io
import json
import re
from pathlib import Path

import pandas as pd
import pytest

from roadtrack.harness.report import paper_values
from roadtrack.harness.report.tables import (
    METRICS,
    TABLE_EXPERIMENTS_HINT,
    PaperTable,
    build_table,
    write_table,
)
from roadtrack.harness.runs.collect import METRIC_COLUMNS  # checked against the docs elsewhere
from tests.conftest import SHARED_DOCS, require_shared

PAPER_TEX = SHARED_DOCS / "roadtrack-paper.tex"

EXPERIMENTS = {
    "traf": {"label": "TRAF", "dataset": "traf", "split": "train",
             "detections": "gt-noise maskrcnn-like seed 0"},
    "kitti": {"label": "KITTI (MOT15 train)", "dataset": "mot15", "split": "train",
              "detections": "public"},
    "mot15": {"label": "2D MOT15 (train)", "dataset": "mot15", "split": "train",
              "detections": "public"},
    "mot17": {"label": "MOT16 (proxy: MOT17 train)", "dataset": "mot17", "split": "train",
              "detections": "public FRCNN"},
}
DEFAULT_SCORES = {
    "HOTA": 50.0, "DetA": 50.0, "AssA": 50.0, "LocA": 80.0, "MOTA": 40.0, "MOTP": 70.0,
    "IDF1": 55.0, "IDP": 60.0, "IDR": 50.0, "MT": 10, "PT": 20, "ML": 10, "FP": 500, "FN": 1000,
    "IDSW": 50, "Frag": 60, "GT_Dets": 4000, "GT_IDs": 40, "MOTA_noFP": 60.0, "FPS": 200.0,
    "agents_per_frame": 12.0, "FPS_floor": 210.0,
}
MOTIONS = {"simcai": "{}", "constvel": "{}", "socialforce": "{}", "rvo": "{}"}


def metrics_row(experiment: str, variant: str, sequence: str, **scores: float) -> dict:
    """One metrics.csv row; the motion model is the variant's first word."""
    motion = variant.split()[0]
    params = {k: json.loads(v) for k, v in (p.split("=") for p in variant.split()[1:])}
    return (EXPERIMENTS[experiment] | {"experiment": experiment, "variant": variant,
                                       "motion": motion, "params": json.dumps(params),
                                       "sequence": sequence} | DEFAULT_SCORES | scores)


def make_metrics(rows: list[dict]) -> pd.DataFrame:
    """Rows in metrics.csv's column order, through a CSV round trip as the runner reads it."""
    unknown = {key for row in rows for key in row} - set(METRIC_COLUMNS)
    assert not unknown, f"not metrics.csv columns (a renamed column?): {sorted(unknown)}"
    frame = pd.DataFrame(rows, columns=list(METRIC_COLUMNS))
    return pd.read_csv(io.StringIO(frame.to_csv(index=False)))


def experiment_rows(experiment: str, variants: list[str], sequences: list[str],
                    combined: dict[str, dict] | None = None) -> list[dict]:
    """Every variant on every sequence plus its COMBINED row (`combined` overrides scores)."""
    combined = combined or {}
    rows = [metrics_row(experiment, v, s, FPS=150.0 + i) for v in variants
            for i, s in enumerate(sequences)]
    rows += [metrics_row(experiment, v, "COMBINED", **combined.get(v, {})) for v in variants]
    return rows


ROADTRACK_TRAF = {"MT": 3, "ML": 20, "GT_IDs": 40, "FN": 1000, "GT_Dets": 4000, "IDSW": 1200,
                  "FPS": 100.0, "MOTP": 70.2, "MOTA": 61.1, "MOTA_noFP": 74.3, "HOTA": 45.5}


@pytest.fixture(scope="module")
def metrics() -> pd.DataFrame:
    traf = experiment_rows("traf", [*MOTIONS, "simcai phi=30"], ["TRAF29", "TRAF53_1"],
                           {"simcai": ROADTRACK_TRAF, "constvel": {"MOTA_noFP": 65.2}})
    kitti = experiment_rows("kitti", ["simcai", "constvel"], ["KITTI-13", "KITTI-17"],
                            {"simcai": {"MOTA": 20.5, "MOTA_noFP": 55.5, "MT": 4, "GT_IDs": 16}})
    mot15 = experiment_rows("mot15", ["simcai"], ["KITTI-13", "TUD-Campus"],
                            {"simcai": {"MOTA": 25.5}})
    mot17 = experiment_rows("mot17", ["simcai"], ["MOT17-02-FRCNN"], {"simcai": {"MOTA": 30.5}})
    return make_metrics(traf + kitti + mot15 + mot17)


def pick(table: PaperTable, block: str, tracker: str, source: str) -> pd.Series:
    frame = table.frame
    match = frame[(frame["block"] == block) & (frame["tracker"] == tracker)
                  & (frame["source"] == source)]
    assert len(match) == 1, (block, tracker, source, frame[["block", "tracker", "source"]])
    return match.iloc[0]


# -- Table I ----------------------------------------------------------------------------------


def test_table1_percentages_come_from_counts(metrics: pd.DataFrame) -> None:
    ours = pick(build_table(1, metrics, ["traf"]), "Summary", "RoadTrack (SimCAI)", "ours")
    assert ours["MT(%)"] == pytest.approx(7.5)  # 3 of 40 tracks, not the raw count 3
    assert ours["ML(%)"] == pytest.approx(50.0)
    assert ours["FN(%)"] == pytest.approx(25.0)  # 1000 of 4000 boxes
    assert ours["FN"] == 1000 and ours["IDS"] == 1200


def test_table1_diff_is_ours_minus_paper_on_the_no_fp_convention(metrics: pd.DataFrame) -> None:
    table = build_table(1, metrics, ["traf"])
    ours, paper, diff = (pick(table, "Summary", "RoadTrack (SimCAI)", s)
                         for s in ("ours", "paper", "diff"))
    assert paper["MOTA_noFP"] == 75.8 and pd.isna(paper["MOTA"])  # the paper's MOTA is without FP
    assert paper["FN"] == 178997 and paper["FN(%)"] == 24.0 and paper["MT(%)"] == 7.0
    for column in METRICS:
        if pd.isna(paper[column]):
            assert pd.isna(diff[column]), column
        else:
            assert diff[column] == ours[column] - paper[column], column
    assert diff["MOTA_noFP"] == pytest.approx(74.3 - 75.8)
    assert diff["FN"] == 1000 - 178997
    assert pd.isna(diff["HOTA"]) and pd.isna(diff["IDF1"]) and pd.isna(diff["MOTA"])


def test_table1_peers_are_paper_rows_and_sequences_not_paired(metrics: pd.DataFrame) -> None:
    table = build_table(1, metrics, ["traf"])
    frame = table.frame
    for peer, mota in (("MOTDT", 70.6), ("MDP", 67.4)):
        rows = frame[(frame["block"] == "Summary") & (frame["tracker"] == peer)]
        assert list(rows["source"]) == ["paper"]
        assert rows["MOTA_noFP"].iloc[0] == mota
    # Our sequences are ours only; the paper's TRAF1..6 are their own, uncompared blocks.
    assert set(frame.loc[frame["block"] == "TRAF29", "source"]) == {"ours"}
    assert set(frame.loc[frame["source"] == "diff", "block"]) == {"Summary"}
    paper_blocks = frame.loc[frame["block"].str.endswith("(paper)"), "block"].unique()
    assert list(paper_blocks) == [f"TRAF{i} (paper)" for i in range(1, 7)]
    assert set(frame.loc[frame["block"].isin(paper_blocks), "source"]) == {"paper"}
    assert pick(table, "TRAF3 (paper)", "RoadTrack", "paper")["MOTA_noFP"] == 84.8


def test_table1_names_every_variant_and_only_roadtrack_is_compared(metrics: pd.DataFrame) -> None:
    frame = build_table(1, metrics, ["traf"]).frame
    summary = frame[frame["block"] == "Summary"]
    ours = list(summary.loc[summary["source"] == "ours", "tracker"])
    assert ours[0] == "RoadTrack (SimCAI)"
    assert set(ours) == {"RoadTrack (SimCAI)", "Const. Vel", "SF", "RVO", "simcai phi=30"}
    assert list(summary.loc[summary["source"] == "diff", "tracker"]) == ["RoadTrack (SimCAI)"]
    per_sequence = frame[frame["block"] == "TRAF53_1"]
    assert len(per_sequence) == 5 and per_sequence["FPS"].iloc[0] == 151.0


def test_caption_names_data_conventions_fps_and_notes(metrics: pd.DataFrame) -> None:
    caption = build_table(1, metrics, ["traf"], notes=["Submission written to x/y."]).caption
    assert "TRAF: gt-noise maskrcnn-like seed 0" in caption
    assert "TRAF29, TRAF53_1" in caption
    assert "MOTA_noFP" in caption and "without false positives" in caption
    assert "tracker-only" in caption and "authors' machine" in caption
    assert caption.endswith("Submission written to x/y.")


# -- Tables II to IV ---------------------------------------------------------------------------


def test_table2_is_a_labelled_proxy_compared_on_standard_mota(metrics: pd.DataFrame) -> None:
    table = build_table(2, metrics, ["kitti"])
    block = "KITTI-16 (proxy: MOT15 train KITTI-13, KITTI-17)"
    assert set(table.frame["block"]) == {block}
    assert "proxy: MOT15 train KITTI-13, KITTI-17" in table.caption
    paper = pick(table, block, "RoadTrack (SimCAI)", "paper")
    diff = pick(table, block, "RoadTrack (SimCAI)", "diff")
    assert paper["MOTA"] == 12.2 and pd.isna(paper["MOTA_noFP"])
    assert diff["MOTA"] == 20.5 - 12.2 and pd.isna(diff["MOTA_noFP"])
    assert diff["MT(%)"] == 100 * 4 / 16 - 29.4
    assert pd.isna(paper["FN(%)"])  # Table II prints no FN percentage
    peers = table.frame[table.frame["source"] == "paper"]["tracker"]
    assert set(peers) - {"RoadTrack (SimCAI)"} == {"AP_HWDPL_p", "RAR_15_pub", "AMIR15",
                                                  "HybridDAT", "AM"}
    assert len(table.frame[table.frame["tracker"] == "Const. Vel"]) == 1  # ours, uncompared


def test_table3_blocks_follow_labels_and_the_right_paper_block(metrics: pd.DataFrame) -> None:
    table = build_table(3, metrics, ["mot15", "mot17"])
    assert list(table.frame["block"].unique()) == ["2D MOT15 (train)", "MOT16 (proxy: MOT17 train)"]
    mot15 = pick(table, "2D MOT15 (train)", "RoadTrack (SimCAI)", "diff")
    mot16 = pick(table, "MOT16 (proxy: MOT17 train)", "RoadTrack (SimCAI)", "diff")
    assert mot15["MOTA"] == 25.5 - 20.0 and mot16["MOTA"] == 30.5 - 40.9
    assert pick(table, "MOT16 (proxy: MOT17 train)", "MOTDT", "paper")["FPS"] == 20.6
    assert pick(table, "2D MOT15 (train)", "AMIR15", "paper")["IDS"] == 1026
    assert "test set" in table.caption and "train sequences" in table.caption


def test_table4_compares_each_motion_model(metrics: pd.DataFrame) -> None:
    table = build_table(4, metrics, ["traf"])
    compared = table.frame[table.frame["source"] == "diff"]
    assert list(compared["tracker"]) == ["Const. Vel", "SF", "RVO", "SimCAI"]
    assert pick(table, "TRAF", "Const. Vel", "diff")["MOTA_noFP"] == 65.2 - 66.7
    assert pd.isna(pick(table, "TRAF", "SimCAI", "paper")["MOTA"])
    assert pick(table, "TRAF", "simcai phi=30", "ours")["FPS"] == 200.0


def test_table4_without_a_motion_model_shows_the_paper_row_alone(metrics: pd.DataFrame) -> None:
    partial = metrics[~((metrics["experiment"] == "traf") & (metrics["motion"] == "rvo"))]
    table = build_table(4, partial, ["traf"])
    rvo = table.frame[table.frame["tracker"] == "RVO"]
    assert list(rvo["source"]) == ["paper"]
    assert "the paper's row alone: RVO" in table.caption


@pytest.mark.parametrize(("number", "experiments"), [(1, ["nope"]), (2, ["nope"]),
                                                     (3, ["mot15", "nope"]), (4, ["nope"])])
def test_missing_experiment_names_table_and_experiment(metrics: pd.DataFrame, number: int,
                                                        experiments: list[str]) -> None:
    with pytest.raises(ValueError, match=rf"table {number}: experiment 'nope'") as error:
        build_table(number, metrics, experiments)
    assert TABLE_EXPERIMENTS_HINT[number] in str(error.value)


def test_bad_table_number_or_experiment_count(metrics: pd.DataFrame) -> None:
    with pytest.raises(ValueError, match="table 5"):
        build_table(5, metrics, ["traf"])
    with pytest.raises(ValueError, match="table 3 takes 2"):
        build_table(3, metrics, ["mot15"])


def test_no_roadtrack_variant_compares_nothing_and_says_so(metrics: pd.DataFrame) -> None:
    only = metrics[metrics["variant"] != "simcai"]
    table = build_table(1, only, ["traf"])
    assert "traf: no RoadTrack variant" in table.caption
    assert not (table.frame["source"] == "diff").any()


# -- renderings --------------------------------------------------------------------------------


def expected_cell(value: object, column: str, source: str) -> str:
    if pd.isna(value):
        return ""
    if column in ("IDS", "FN"):
        return f"{int(value):+d}" if source == "diff" else f"{int(value):d}"
    return f"{float(value):+.1f}" if source == "diff" else f"{float(value):.1f}"


def markdown_rows(text: str) -> list[list[str]]:
    lines = [line for line in text.splitlines() if line.startswith("|")]
    return [[c.strip() for c in line.strip("|").split("|")] for line in lines[2:]]


def latex_rows(text: str) -> list[list[str]]:
    body = text.split(r"\midrule", 1)[1].split(r"\bottomrule")[0]
    lines = [line for line in body.splitlines() if line.endswith(r"\\")]
    unescape = {r"\_": "_", r"\%": "%", r"\&": "&"}
    rows = []
    for line in lines:
        cells = re.split(r"(?<!\\)&", line[: -len(r"\\")])
        rows.append([re.sub(r"\\[_%&]", lambda m: unescape[m.group(0)], c.strip())
                     for c in cells])
    return rows


@pytest.mark.parametrize(("number", "experiments"), [(1, ["traf"]), (2, ["kitti"]),
                                                     (3, ["mot15", "mot17"]), (4, ["traf"])])
def test_markdown_csv_latex_carry_the_same_numbers(metrics: pd.DataFrame, number: int,
                                                   experiments: list[str]) -> None:
    table = build_table(number, metrics, experiments)
    back = pd.read_csv(io.StringIO(table.csv()))
    assert list(back.columns) == ["block", "tracker", "source", *METRICS]
    assert len(back) == len(table.frame)
    for column in METRICS:  # full precision: the CSV is the frame
        ours = table.frame[column].astype("float64").to_numpy()
        assert back[column].to_numpy() == pytest.approx(ours, nan_ok=True, rel=0, abs=0)
    expected = [[str(r["block"]), str(r["tracker"]), str(r["source"])]
                + [expected_cell(r[c], c, r["source"]) for c in METRICS]
                for _, r in back.iterrows()]
    assert markdown_rows(table.markdown()) == expected
    assert latex_rows(table.latex()) == expected


def test_markdown_starts_with_title_and_caption(metrics: pd.DataFrame) -> None:
    table = build_table(1, metrics, ["traf"])
    text = table.markdown()
    assert text.startswith(f"## Table I: {table.title}\n\n{table.caption}\n\n|")
    assert "| +72 " in text or "| +72|" in text  # signed count difference: IDS 1200 - 1128


def test_latex_is_a_complete_escaped_table(metrics: pd.DataFrame) -> None:
    rows = [metrics_row("traf", "simcai", "COMBINED", **ROADTRACK_TRAF),
            metrics_row("traf", "simcai phi_x=30", "COMBINED")]
    rows += [metrics_row("traf", m, "COMBINED") for m in ("constvel", "socialforce", "rvo")]
    table = build_table(4, make_metrics(rows), ["traf"], notes=["50% of a_b & c."])
    text = table.latex()
    assert text.startswith(r"\begin{table}") and text.rstrip().endswith(r"\end{table}")
    for command in (r"\caption{", r"\toprule", r"\midrule", r"\bottomrule", r"\begin{tabular}"):
        assert command in text
    assert r"simcai phi\_x=30" in text and r"MOTA\_noFP" in text and r"MT(\%)" in text
    assert r"50\% of a\_b \& c." in text
    caption = re.search(r"\\caption\{(.*)\}\n", text).group(1)
    assert not re.search(r"(?<!\\)[_%&]", caption)
    for line in text.splitlines():
        if line.endswith(r"\\"):
            assert not re.search(r"(?<!\\)[_%]", line), line


def test_write_table_writes_three_files(metrics: pd.DataFrame, tmp_path: Path) -> None:
    table = build_table(2, metrics, ["kitti"])
    paths = write_table(table, tmp_path / "tables")
    assert [p.name for p in paths] == ["table2.md", "table2.csv", "table2.tex"]
    assert paths[0].read_text() == table.markdown()
    assert paths[1].read_text() == table.csv()
    assert paths[2].read_text() == table.latex()


# -- the transcription, against the paper's LaTeX ----------------------------------------------


@pytest.fixture(scope="module")
def paper_tex() -> str:
    """The paper's source: a failure on CI (it must be there), a skip elsewhere."""
    return require_shared(PAPER_TEX, f"the paper's LaTeX is not at {PAPER_TEX}: cannot check "
                                     "the transcription").read_text(encoding="utf-8")


def tex_table(tex: str, label: str) -> str:
    """The tabular body (after the header rule) of the table environment with `label`."""
    for chunk in tex.split(r"\begin{table}")[1:]:
        chunk = chunk.split(r"\end{table}")[0]
        if rf"\label{{{label}}}" in chunk:
            return chunk.split(r"\midrule", 1)[1].split(r"\bottomrule")[0]
    raise AssertionError(f"no table labelled {label} in the paper")


MULTIROW = re.compile(r"\\multirow\{\d+\}\{\*\}\{(?:\\rotatebox\{90\}\{([^{}]*)\}|([^{}]*))\}")
CELL = re.compile(r"([\d,]+(?:\.\d+)?)\s*(?:\((<?[\d.]+)%\))?")


def clean(cell: str) -> str:
    """Markup off: citations, struts, bold, rules; the typo '\\&' for '\\%' read as '%'."""
    for pattern, repl in ((r"\\cite\{[^}]*\}", ""), (r"\\Tstrut", ""), (r"\\cline\{[^}]*\}", ""),
                          (r"\\midrule", ""), (r"\\textless\s*", "<"), (r"\\[%&]", "%"),
                          (r"\\_", "_"), (r"\\textbf\{([^{}]*)\}", r"\1")):
        cell = re.sub(pattern, repl, cell)
    return cell.strip()


def parse_rows(body: str, block: str) -> list[tuple]:
    """(block, tracker, values...) per data row, percentages in parentheses as printed."""
    rows = []
    for line in body.split("\\\\"):
        found = MULTIROW.search(line)
        if found:
            block = found.group(1) or found.group(2)
        cells = [clean(c) for c in re.split(r"(?<!\\)&", MULTIROW.sub("", line))]
        cells = [c for c in cells if c]
        if not cells:
            continue
        values: list[object] = []
        for cell in cells[1:]:
            match = CELL.fullmatch(cell)
            assert match, f"unparsed cell {cell!r} in {line!r}"
            values.append(float(match.group(1).replace(",", "")))
            if match.group(2) is not None:
                values.append(match.group(2))
        rows.append((block, cells[0], *values))
    return rows


def printed(row: tuple) -> tuple:
    """A transcribed row as the parser reads the paper: None dropped, FN(%) as printed text."""
    fn_pct = paper_values.COLUMNS.index("FN(%)")
    return tuple(f"{v:.1f}" if i == fn_pct else v for i, v in enumerate(row) if v is not None)


@pytest.mark.parametrize("number", [1, 2, 3, 4])
def test_transcription_matches_the_paper(paper_tex: str, number: int) -> None:
    body = tex_table(paper_tex, paper_values.TEX_LABELS[number])
    parsed = parse_rows(body, block={2: "KITTI-16", 4: "TRAF"}.get(number, ""))
    assert parsed == [printed(r) for r in paper_values.TABLES[number]]


def test_headline_values_against_the_tex(paper_tex: str) -> None:
    """The rows the tables compare with, spelled out: a typo in either fails here."""
    summary = re.search(r"\\textbf\{RoadTrack\} & 31\.6 & \\textbf\{7\.0\} & \\textbf\{66\.9\} "
                        r"& 1128 \(0\.2\\%\)\s*& \\textbf\{178,997 \(24\.0\\%\)\} "
                        r"& \\textbf\{65\.7\} & \\textbf\{75\.8\}", paper_tex)
    assert summary, "Table I's Summary RoadTrack row changed in the paper"
    row = next(r for r in paper_values.TABLE_I if r[:2] == ("Summary", "RoadTrack"))
    assert row == ("Summary", "RoadTrack", 31.6, 7.0, 66.9, 1128, "0.2", 178997, 24.0, 65.7,
                   75.8)
    assert [r[1] for r in paper_values.TABLE_IV] == ["Const. Vel", "SF", "RVO", "SimCAI"]
    # Table IV's SimCAI row is Table I's Summary RoadTrack row, but for FPS and IDS(%).
    assert paper_values.TABLE_IV[3][3:] == row[3:6] + (None,) + row[7:]
    assert paper_values.MOTA_CONVENTION == {1: "MOTA_noFP", 2: "MOTA", 3: "MOTA", 4: "MOTA_noFP"}


def test_table1_mota_is_the_no_fp_convention() -> None:
    """The reason Table I's MOTA is compared with MOTA_noFP: 100 - FN% - IDS%, row by row."""
    for row in paper_values.TABLE_I:
        ids_pct = 0.05 if row[6] == "<0.1" else float(row[6])
        assert row[10] == pytest.approx(100 - row[8] - ids_pct, abs=0.16), row[:2]
