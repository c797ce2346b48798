"""Parameter checks shared by `TrackerConfig` and the motion models' constructors.

Why: the parameters come from YAML and the command line, where `1.5`, `true`, `.nan` or `abc`
reach the tracker as they are. Unchecked, a float `max_age` or a negative `gate` silently
changes the results, NaN thresholds turn every comparison false, and a string reaches numba
as a TypingError. So every parameter is checked by its declared type (the annotation) and its
declared range, and a bad one is a `ParamError` (a ValueError) that names the parameter, the
value and what is expected.

Types, from the annotations: `int` takes an integer, never a bool; `float` takes an integer
or a float, never a bool; `bool` only true or false; `X | None` also None; `Literal[...]` and
a `Choice` range one of the listed values; `dict` a mapping. Numbers must be finite unless
their range says `allow_inf` (only where infinity has a documented meaning); NaN never passes.
"""

from __future__ import annotations

import functools
import math
import numbers
import types
import typing
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any, Literal, Union

import numpy as np


class ParamError(ValueError):
    """A bad parameter value; `param` is its name, so a config error can point at its line."""

    def __init__(self, message: str, param: str) -> None:
        super().__init__(message)
        self.param = param


@dataclass(frozen=True)
class Range:
    """Where a number may lie: `low`/`high` bounds (None: unbounded), open or closed."""

    low: float | None = None
    high: float | None = None
    low_open: bool = False
    high_open: bool = False
    allow_inf: bool = False  # +-inf is meaningful (e.g. min_score's default -inf: no cut)

    def __contains__(self, x: float) -> bool:
        if math.isnan(x) or (math.isinf(x) and not self.allow_inf):
            return False
        if self.low is not None and (x < self.low or (self.low_open and x == self.low)):
            return False
        return self.high is None or not (x > self.high or (self.high_open and x == self.high))

    def bounds(self) -> str:
        """'> 0', 'in [0, 1]', or '' when unbounded."""
        if self.low is not None and self.high is not None:
            left, right = "(" if self.low_open else "[", ")" if self.high_open else "]"
            return f"in {left}{self.low:g}, {self.high:g}{right}"
        if self.low is not None:
            return f"{'>' if self.low_open else '>='} {self.low:g}"
        if self.high is not None:
            return f"{'<' if self.high_open else '<='} {self.high:g}"
        return ""


@dataclass(frozen=True)
class Choice:
    """A str parameter that takes one of a few names."""

    names: tuple[str, ...]


@dataclass(frozen=True)
class Search:
    """Where `harness tune` looks for a parameter: [low, high], log-uniform if `log`, whole
    numbers if `integer`. Declared beside the parameter's check (a model's `search`, a tracker
    field's metadata); tests/test_tune_search.py checks each lies inside its check's range."""

    low: float
    high: float
    log: bool = False
    integer: bool = False

    def __post_init__(self) -> None:
        if not (math.isfinite(self.low) and math.isfinite(self.high) and self.low < self.high):
            raise ValueError(f"Search: need finite low < high, got [{self.low}, {self.high}]")
        if self.log and self.low <= 0:
            raise ValueError(f"Search: a log range needs low > 0, got {self.low}")


POSITIVE = Range(0.0, low_open=True)
AT_LEAST_ONE = Range(1.0)  # counts that cannot be zero
NON_NEGATIVE = Range(0.0)
UNIT = Range(0.0, 1.0)  # [0, 1]
ANY_FINITE = Range()

# A per-parameter check: a Range (numbers), a Choice (str), or a function returning what is
# wrong with the value (None when nothing is), for structured values such as type_params.
Check = Range | Choice | Callable[[Any], str | None]


def type_table(value: Any) -> str | None:
    """`type_params`: {agent type name: {parameter: number}}. The models check the names and
    ranges; the numbers are checked here, since their float() would take '5' and true."""
    shape = "{agent type: {parameter: number}}"
    for name, values in value.items():
        if not isinstance(values, Mapping):
            return f"{shape} ([{name!r}] is {values!r})"
        for key, number in values.items():
            if not _is_real(number) or math.isnan(number):
                return f"{shape} ([{name!r}][{key!r}] is {number!r})"
    return None


@functools.cache
def declared_types(func: Callable[..., Any]) -> dict[str, Any]:
    """The evaluated annotations of a function or a dataclass (cached: built per tracker)."""
    hints = typing.get_type_hints(func)
    hints.pop("return", None)
    return hints


def check_params(owner: str, hints: dict[str, Any], checks: Mapping[str, Check],
                 values: Mapping[str, Any]) -> None:
    """Every value in `values` whose name has an annotation in `hints`: of that type, and
    within its check. `owner` ("simcai") prefixes the message; "" for none."""
    for name, value in values.items():
        if name not in hints:
            continue
        check = checks.get(name)
        problem = _type_problem(hints[name], value, check)
        if problem is None and value is not None:
            problem = _check_problem(check, value)
        if problem is not None:
            prefix = f"{owner}: " if owner else ""
            raise ParamError(f"{prefix}{name} must be {problem}, got {value!r}", name)


def _is_real(value: Any) -> bool:
    return isinstance(value, numbers.Real) and not isinstance(value, (bool, np.bool_))


def _alternatives(hint: Any) -> tuple[list[Any], bool]:
    """(the non-None types of a hint, whether None is allowed)."""
    if typing.get_origin(hint) in (Union, types.UnionType):
        args = list(typing.get_args(hint))
    else:
        args = [hint]
    optional = type(None) in args
    return [a for a in args if a is not type(None)], optional


def _fits(hint: Any, value: Any) -> bool:
    origin = typing.get_origin(hint) or hint
    if origin is Literal:
        return value in typing.get_args(hint)
    if origin is bool:
        return isinstance(value, (bool, np.bool_))
    if origin is int:
        return isinstance(value, numbers.Integral) and not isinstance(value, (bool, np.bool_))
    if origin is float:
        return _is_real(value)
    if origin in (dict, Mapping):
        return isinstance(value, Mapping)
    if isinstance(origin, type):
        return isinstance(value, origin)
    return True  # a hint this checker does not know: left to the constructor


def _what(hint: Any, check: Check | None) -> str:
    origin = typing.get_origin(hint) or hint
    if origin is Literal:
        return _one_of(typing.get_args(hint))
    if isinstance(check, Choice):
        return _one_of(check.names)
    if origin is bool:
        return "true or false"
    bounds = check.bounds() if isinstance(check, Range) else ""
    if origin is int:
        return " ".join(filter(None, ["an integer", bounds]))
    if origin is float:
        inf = isinstance(check, Range) and check.allow_inf
        noun = "a number (not NaN)" if inf else "a finite number"
        return " ".join(filter(None, [noun, bounds]))
    if origin in (dict, Mapping):
        return "a mapping"
    return getattr(origin, "__name__", str(origin))


def _type_problem(hint: Any, value: Any, check: Check | None) -> str | None:
    alternatives, optional = _alternatives(hint)
    if value is None and optional:
        return None
    if value is not None and any(_fits(a, value) for a in alternatives):
        if not isinstance(check, Range) or not _is_real(value) or value in check:
            return None
    what = " or ".join(_what(a, check) for a in alternatives)
    return what + (" or null" if optional else "")


def _one_of(names: tuple[Any, ...]) -> str:
    return "one of " + ", ".join(repr(n) for n in names)


def _check_problem(check: Check | None, value: Any) -> str | None:
    if isinstance(check, Choice):
        return None if value in check.names else _one_of(check.names)
    if callable(check):
        return check(value)
    return None
