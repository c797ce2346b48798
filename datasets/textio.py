"""Strict, fast reading of the numeric text tables that MOT datasets are made of.

The fast path hands the file to pandas' C parser. Only when that fails, or when a value check
fails afterwards, do we scan the file line by line, so that every error names the file and the
line (never a traceback from inside numpy), while good files cost no Python loop. Integer
columns (frame, id) are converted exactly to int64 (see `integers`), never through float64.
"""

from __future__ import annotations

import io
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from .integers import exact_int, exact_ints

# How much of a file is looked at for NUL bytes before all of it is read: a text table has
# none, and a sparse or binary file (often huge) is then refused without reading it.
SNIFF_BYTES = 1 << 16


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
    # column -> its exact int64 values, for the columns read as integers (`int_cols`)
    ints: dict[int, np.ndarray] = field(default_factory=dict)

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
    with open(path, "rb") as handle:
        head = handle.read(SNIFF_BYTES)
    nul = head.find(b"\0")
    if nul >= 0:
        raise DataError(path, f"not a text file (NUL byte at offset {nul})")
    try:
        text = path.read_text(encoding="utf-8-sig")
    except UnicodeDecodeError as exc:
        raise DataError(path, f"not a text file ({exc.reason})") from None
    if "\0" in text:
        nul = text.index("\0")
        raise DataError(path, "not a text file (NUL byte)", text.count("\n", 0, nul) + 1)
    return text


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


def _count_error(found: int, min_cols: int, max_cols: int, layout: str | None) -> str:
    """'expected 9 to 10 values, found 5; columns: frame, id, ...': the columns by name."""
    expected = f"{min_cols}" if min_cols == max_cols else f"{min_cols} to {max_cols}"
    names = f"; columns: {layout}" if layout else ""
    return f"expected {expected} values, found {found}{names}"


def _scan(
    path: Path, text: str, delimiter: str | None, min_cols: int, max_cols: int,
    int_cols: Mapping[int, str], layout: str | None,
) -> None:
    """Slow path: find the first bad line and raise a DataError that names it."""
    for number, raw in enumerate(text.splitlines(), start=1):
        if not raw.strip():
            continue
        parts = _split(raw, delimiter)
        if len(parts) < min_cols or len(parts) > max_cols:
            raise DataError(path, _count_error(len(parts), min_cols, max_cols, layout), number)
        for column, part in enumerate(parts, start=1):
            try:
                value = float(part)
            except ValueError:
                reason = f"column {column}: {part!r} is not a number"
                raise DataError(path, reason, number) from None
            if not np.isfinite(value):
                raise DataError(path, f"column {column}: {part!r} is not a finite number", number)
            if column - 1 in int_cols:
                exact = exact_int(part)
                if not isinstance(exact, int):
                    raise DataError(path, f"{int_cols[column - 1]} {part} {exact}", number)


def _parse_slow(
    path: Path, text: str, delimiter: str | None, max_cols: int, int_cols: Mapping[int, str]
) -> Table:
    rows = [_split(raw, delimiter) for raw in text.splitlines() if raw.strip()]
    values = np.full((len(rows), max_cols), np.nan)
    for i, parts in enumerate(rows):
        values[i, : len(parts)] = [float(p) for p in parts]
    ints = {c: np.array([exact_int(p[c]) for p in rows], np.int64) for c in int_cols}
    return Table(path, values, np.array([len(p) for p in rows], np.int64), text, ints)


def _read_csv(text: str, delimiter: str | None, dtype: object, usecols: list[int] | None = None
              ) -> pd.DataFrame:
    """pandas' parse of the whole text (the C parser for commas, else the python one)."""
    options: dict[str, object] = {}
    if delimiter == "," and dtype is object:
        # The C parser reads in chunks by default, and then turns some text into floats.
        options["low_memory"] = False
    return pd.read_csv(
        io.StringIO(text),
        header=None,
        sep="," if delimiter == "," else r"\s+",
        dtype=dtype,
        usecols=usecols,
        skip_blank_lines=True,
        skipinitialspace=True,
        engine="c" if delimiter == "," else "python",
        na_filter=True,
        keep_default_na=False,
        na_values=[""],
        **options,
    )


def _int_columns(
    values: np.ndarray, text: str, delimiter: str | None, int_cols: Mapping[int, str]
) -> tuple[dict[int, np.ndarray], int | None, str]:
    """(exact ints, first bad row or None, why) of the integer columns of a float64 parse.

    Only a column that float64 may have rounded is read again, as text (`exact_ints`).
    """
    ints: dict[int, np.ndarray] = {}
    for column, name in int_cols.items():

        def texts(column: int = column) -> np.ndarray:
            return _read_csv(text, delimiter, dtype=object, usecols=[column])[column].to_numpy()

        exact, row, reason = exact_ints(values[:, column], texts)
        if row is not None:
            return ints, row, f"{name} {texts()[row]} {reason}"
        ints[column] = exact
    return ints, None, ""


def read_table(
    path: str | Path,
    *,
    min_cols: int,
    max_cols: int,
    allow_empty: bool = False,
    int_cols: Mapping[int, str] | None = None,
    layout: str | None = None,
) -> Table:
    """Read a comma- (or whitespace-) separated numeric file of `min_cols`..`max_cols` columns.

    Every value must be a finite number. Blank lines are skipped, CRLF line ends and a trailing
    comma are accepted. An empty file is an error unless `allow_empty` (a tracker that output
    nothing for a sequence wrote a valid, empty file). `int_cols` (0-based column -> name, e.g.
    {0: "frame", 1: "id"}) are read as exact int64 (`Table.ints`); a value there that is not an
    integer fitting int64 is an error. `layout` names the columns, for a row of the wrong width.
    """
    path = Path(path)
    int_cols = dict(int_cols or {})
    text = read_text(path)
    if not text.strip():
        if allow_empty:
            empty = {c: np.zeros(0, np.int64) for c in int_cols}
            return Table(path, np.zeros((0, max_cols)), np.zeros(0, np.int64), text, empty)
        raise DataError(path, "file is empty")

    delimiter = _delimiter(text)
    try:
        frame = _read_csv(text, delimiter, dtype=np.float64)
    except (ValueError, pd.errors.ParserError):
        # Rows of different widths (each within bounds) also end up here: parse them one by one.
        _scan(path, text, delimiter, min_cols, max_cols, int_cols, layout)
        return _parse_slow(path, text, delimiter, max_cols, int_cols)

    values = frame.to_numpy(dtype=np.float64)
    ints, bad_row, reason = _int_columns(values, text, delimiter, int_cols)
    if bad_row is not None:
        _scan(path, text, delimiter, min_cols, max_cols, int_cols, layout)
        raise Table(path, values, np.zeros(0, np.int64), text).error(bad_row, reason)
    # Trailing commas give a last column that is empty on every row: not data.
    while values.shape[1] > min_cols and np.isnan(values[:, -1]).all():
        values = values[:, :-1]
    present = ~np.isnan(values)
    # A row's values must be a prefix of the columns; a hole means a missing value.
    ncols = present.sum(axis=1)
    holes = present.cumprod(axis=1).sum(axis=1) != ncols
    bad = (ncols < min_cols) | (ncols > max_cols) | holes | np.isinf(values).any(axis=1)
    if bad.any():
        _scan(path, text, delimiter, min_cols, max_cols, int_cols, layout)
        table = Table(path, values, ncols, text)
        raise table.error(int(np.flatnonzero(bad)[0]), "malformed row")
    if values.shape[1] < max_cols:
        pad = np.full((values.shape[0], max_cols - values.shape[1]), np.nan)
        values = np.hstack([values, pad])
    return Table(path, values, ncols.astype(np.int64), text, ints)
