"""metrics.csv's and timings.csv's columns: what docs/experiments.md promises is what is written.

Other tests import the code's column constants instead of keeping their own copies (a copy had
already drifted: it lacked `FPS_floor` and `fps_floor`); this test ties those constants to the
documentation, so a column added, dropped or renamed in one place alone fails here.
"""

from __future__ import annotations

import re
from pathlib import Path

from roadtrack.harness.runs.collect import KEY_COLUMNS, METRIC_COLUMNS, TIMING_COLUMNS
from roadtrack.harness.scoring.score import COLUMNS

EXPERIMENTS_MD = Path(__file__).resolve().parents[1] / "docs" / "experiments.md"


def section(title: str) -> str:
    """The text under the `### <title>` heading, up to the next heading."""
    text = EXPERIMENTS_MD.read_text(encoding="utf-8")
    match = re.search(rf"^### {re.escape(title)}\n(.*?)(?=^#)", text, re.M | re.S)
    assert match, f"docs/experiments.md has no section {title!r}"
    return match.group(1)


def without_parentheses(text: str) -> str:
    """Asides dropped, nested ones too: they hold examples such as `traf`, not columns."""
    while True:
        stripped = re.sub(r"\([^()]*\)", "", text)
        if stripped == text:
            return text
        text = stripped


def names(text: str) -> list[str]:
    """Every `code` span split into names (a span may list several, by spaces or commas)."""
    return [name for span in re.findall(r"`([^`]+)`", text) for name in re.split(r"[\s,]+", span)
            if name]


def bullets(text: str) -> list[str]:
    """The items of the section's list, continuation lines joined."""
    return [" ".join(item.split()) for item in re.split(r"^- ", text, flags=re.M)[1:]]


def test_metrics_csv_columns_are_the_documented_ones_in_order() -> None:
    text = section("`metrics.csv`")
    assert "Columns, in order:" in text
    keys, scores, extra = (names(without_parentheses(item)) for item in bullets(text))
    assert keys == list(KEY_COLUMNS)
    assert scores == list(COLUMNS)  # "the scorer's columns"
    assert [*keys, *scores, *extra] == list(METRIC_COLUMNS)


def test_timings_csv_columns_are_the_documented_ones_in_order() -> None:
    text = section("`timings.csv`")
    documented = names(without_parentheses(text.split("One row per unit:", 1)[1]))
    assert documented == list(TIMING_COLUMNS)
