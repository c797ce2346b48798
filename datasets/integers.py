"""Exact int64 parsing of the integer columns (frame, id) of MOT text files.

Parsing them as float64, as the other columns are, merges ids above 2**53 (9007199254740992 and
9007199254740993 become one track) and wraps values beyond int64 (1e20 and 2e20 become one). So
these columns are read as text and converted exactly; integral spellings such as `3.0` or
`1e3`, which some writers produce, are accepted when the value they denote is an integer that
fits int64, and everything else is refused with the reason.
"""

from __future__ import annotations

from collections.abc import Callable
from decimal import Decimal, InvalidOperation

import numpy as np
import pandas as pd

INT64 = np.iinfo(np.int64)
SAFE = 2.0**52  # below this a float64 parse of an integer (or of a near one) is exact


def exact_int(text: str) -> int | str:
    """The int64 that `text` denotes exactly, or why it is not one (a reason to print)."""
    text = text.strip()
    try:
        value = int(text)  # the common case, exact at any size
    except ValueError:
        try:
            number = Decimal(text)  # exact too: "3.000" or "1e3" denote integers
        except (InvalidOperation, ArithmeticError):
            return "is not a number"
        if not number.is_finite():
            return "is not a finite number"
        try:
            integral = number == number.to_integral_value()
        except ArithmeticError:  # an exponent beyond the decimal context: far out of range
            return "does not fit in a 64-bit integer"
        if not integral:
            return "is not an integer"
        if not INT64.min <= number <= INT64.max:
            return "does not fit in a 64-bit integer"
        return int(number)
    if not INT64.min <= value <= INT64.max:
        return "does not fit in a 64-bit integer"
    return value


def int_column(raw: np.ndarray) -> tuple[np.ndarray, int | None, str]:
    """(int64 values, first bad row or None, its reason) for a column of text (NaN: missing).

    One vectorised conversion handles the usual file; only when it fails are the distinct
    spellings looked at one by one, so even a file written as `1.000000e+00` costs no loop over
    its rows.
    """
    try:
        return pd.Series(raw, dtype=object).astype(np.int64).to_numpy(), None, ""
    except (ValueError, TypeError, OverflowError):
        pass
    text = pd.Series(raw, dtype=object).fillna("").astype(str).to_numpy(dtype=object)
    uniques, inverse = np.unique(text, return_inverse=True)
    parsed = [exact_int(u) if u else "is missing" for u in uniques]
    good = np.array([isinstance(p, int) for p in parsed], bool)
    if not good[inverse].all():
        row = int(np.flatnonzero(~good[inverse])[0])
        return np.zeros(0, np.int64), row, str(parsed[inverse[row]])
    values = np.array([p if isinstance(p, int) else 0 for p in parsed], np.int64)
    return values[inverse], None, ""


def exact_ints(
    floats: np.ndarray, texts: Callable[[], np.ndarray]
) -> tuple[np.ndarray, int | None, str]:
    """(int64 values, first bad row or None, its reason) of a column already parsed as floats.

    Integers below 2**52 survive float64 exactly, so the usual column costs one check. Only a
    column with a value beyond that (or not integral, or missing) is converted again from its
    text, `texts()`, exactly (`int_column`).
    """
    if len(floats) == 0 or ((np.abs(floats) < SAFE) & (floats == np.round(floats))).all():
        return floats.astype(np.int64), None, ""
    return int_column(texts())
