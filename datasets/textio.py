"""Strict, fast reading of the numeric text tables that MOT datasets are made of.

The fast path hands the file to pandas' C parser. Only when that fails, or when a value check
fails afterwards, do we scan the file line by line, so that every error names the file and the
line (never a traceback from inside numpy), while good files cost no Python loop.
"""

from __future__ import annotations

import io
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd


class DataError(ValueError):
    """Bad input data. The message names the file and, where one is to blame, the line."""

    def __init__(self, path: str | Path, message: str, line: int | None = None) -> None:
        self.path = str(path)
        self.line = line
        self.reason = message
        where = f"{self.path}:{line}" if line is not None else self.path
        super().__init__(f"{where}: {message}")

    def __reduce__(self) -> tuple:
        """Rebuild from the parts, so the error crosses process and Dask worker boundaries."""
        return (type(self), (self.path, self.reason, self.line))


@dataclass(frozen=True)
class Table:
    """Numeric rows of a text file, with where each row came from (for error messages)."""

    path: Path
    values: np.ndarray  # (n, k) float64, k = widest row; short rows padded with NaN
    ncols: np.ndarray  # (n,) number of values on each row
    text: str  # the file's text, kept so line numbers can be found when an error needs one

    def line_of(self, row: int) -> int:
        """1-based line number of data row `row` (blank lines are not rows)."""
        count = -1
        for number, raw in enumerate(self.text.splitlines(), start=1):
            if raw.strip():
                count += 1
                if count == row:
                    return number
        raise IndexError(row)

    def error(self, row: int, message: str) -> DataError:
        return DataError(self.path, message, self.line_of(int(row)))


def read_text(path: Path) -> str:
    """A data file's text (BOM dropped), or a DataError saying why it cannot be read."""
    if path.is_dir():
        raise DataError(path, "is a folder, expected a text file")
    if not path.is_file():
        raise DataError(path, "is not a file" if path.exists() else "file not found")
    try:
        return path.read_text(encoding="utf-8-sig")
    except UnicodeDecodeError as exc:
        raise DataError(path, f"not a text file ({exc.reason})") from None


def _delimiter(text: str) -> str | None:
    """',' if the first non-blank line has a comma, else None (any whitespace)."""
    start = 0
    while start < len(text):
        end = text.find("\n", start)
        end = len(text) if end < 0 else end
        if text[start:end].strip():
            return "," if "," in text[start:end] else None
        start = end + 1
    return ","


def _split(raw: str, delimiter: str | None) -> list[str]:
    parts = [p.strip() for p in raw.strip().split(delimiter)]
    if delimiter == "," and parts and parts[-1] == "":
        parts = parts[:-1]  # a trailing comma, as some tools write, is not a value
    return parts


def _scan(path: Path, text: str, delimiter: str | None, min_cols: int, max_cols: int) -> None:
    """Slow path: find the first bad line and raise a DataError that names it."""
    for number, raw in enumerate(text.splitlines(), start=1):
        if not raw.strip():
            continue
        parts = _split(raw, delimiter)
        if len(parts) < min_cols or len(parts) > max_cols:
            expected = f"{min_cols}" if min_cols == max_cols else f"{min_cols} to {max_cols}"
            raise DataError(path, f"expected {expected} values, found {len(parts)}", number)
        for column, part in enumerate(parts, start=1):
            try:
                value = float(part)
            except ValueError:
                reason = f"column {column}: {part!r} is not a number"
                raise DataError(path, reason, number) from None
            if not np.isfinite(value):
                raise DataError(path, f"column {column}: {part!r} is not a finite number", number)


def _parse_slow(path: Path, text: str, delimiter: str | None, max_cols: int) -> Table:
    rows = [_split(raw, delimiter) for raw in text.splitlines() if raw.strip()]
    values = np.full((len(rows), max_cols), np.nan)
    for i, parts in enumerate(rows):
        values[i, : len(parts)] = [float(p) for p in parts]
    return Table(path, values, np.array([len(p) for p in rows], np.int64), text)


def read_table(
    path: str | Path,
    *,
    min_cols: int,
    max_cols: int,
    allow_empty: bool = False,
) -> Table:
    """Read a comma- (or whitespace-) separated numeric file of `min_cols`..`max_cols` columns.

    Every value must be a finite number. Blank lines are skipped, CRLF line ends and a trailing
    comma are accepted. An empty file is an error unless `allow_empty` (a tracker that output
    nothing for a sequence wrote a valid, empty file).
    """
    path = Path(path)
    text = read_text(path)
    if not text.strip():
        if allow_empty:
            return Table(path, np.zeros((0, max_cols)), np.zeros(0, np.int64), text)
        raise DataError(path, "file is empty")

    delimiter = _delimiter(text)
    try:
        frame = pd.read_csv(
            io.StringIO(text),
            header=None,
            sep="," if delimiter == "," else r"\s+",
            dtype=np.float64,
            skip_blank_lines=True,
            skipinitialspace=True,
            engine="c" if delimiter == "," else "python",
            na_filter=True,
            keep_default_na=False,
            na_values=[""],
        )
    except (ValueError, pd.errors.ParserError):
        # Rows of different widths (each within bounds) also end up here: parse them one by one.
        _scan(path, text, delimiter, min_cols, max_cols)
        return _parse_slow(path, text, delimiter, max_cols)

    values = frame.to_numpy(dtype=np.float64)
    # Trailing commas give a last column that is empty on every row: not data.
    while values.shape[1] > min_cols and np.isnan(values[:, -1]).all():
        values = values[:, :-1]
    present = ~np.isnan(values)
    # A row's values must be a prefix of the columns; a hole means a missing value.
    ncols = present.sum(axis=1)
    holes = present.cumprod(axis=1).sum(axis=1) != ncols
    bad = (ncols < min_cols) | (ncols > max_cols) | holes | np.isinf(values).any(axis=1)
    if bad.any():
        _scan(path, text, delimiter, min_cols, max_cols)
        table = Table(path, values, ncols, text)
        raise table.error(int(np.flatnonzero(bad)[0]), "malformed row")
    if values.shape[1] < max_cols:
        pad = np.full((values.shape[0], max_cols - values.shape[1]), np.nan)
        values = np.hstack([values, pad])
    return Table(path, values, ncols.astype(np.int64), text)
