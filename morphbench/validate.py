"""One validation layer for every number and setting a user types: CLI flags, `--set` and sweep TOML.

Everything here runs before anything is created or computed, and turns bad input into one
`MorphbenchError` sentence. Counts and seeds must be whole numbers, every number finite, and text
ASCII digits only (Python's `int` also reads "٣" and "1_000").
"""

from __future__ import annotations

import dataclasses
import math
import re
import types
import typing
from typing import Any

from morphbench.errors import MorphbenchError

MAX_SEED = 2**31 - 1
"""Seeds are whole numbers 0 … 2³¹ − 1: JAX, NumPy and MuJoCo all take them without overflow."""
MAX_COUNT = 10**9
"""A bound on counts (robots, runs, iterations) that keeps every allocation finite."""

_NUMBER_TEXT = re.compile(r"[+-]?(([0-9]+(\.[0-9]*)?|\.[0-9]+)([eE][+-]?[0-9]+)?|nan|inf|infinity)", re.IGNORECASE)


def number(value: Any, what: str, low: float | None = None, high: float | None = None,
           low_open: bool = False, integral: bool = False) -> float:
    """A finite number (from text or a value) in [low, high] (or (low, high] with low_open)."""
    wanted = _wanted(low, high, low_open, integral)
    if isinstance(value, bool) or not isinstance(value, (str, int, float)):
        raise MorphbenchError(f"The {what} must be {wanted}, got {value!r}.")
    if isinstance(value, str):
        if not _NUMBER_TEXT.fullmatch(value.strip()):
            raise MorphbenchError(f"The {what} must be {wanted}, got {value!r}.")
        value = float(value)
    if isinstance(value, int):
        if abs(value) > 2**63:
            raise MorphbenchError(f"The {what} is out of range, got {value!r}.")
    value = float(value)
    if not math.isfinite(value):
        raise MorphbenchError(f"The {what} must be {wanted}, got {value!r}.")
    too_low = low is not None and (value <= low if low_open else value < low)
    too_high = high is not None and value > high
    if (integral and not value.is_integer()) or too_low or too_high:
        raise MorphbenchError(f"The {what} must be {wanted}, got {value:g}.")
    return value + 0.0  # -0.0 becomes 0.0: "-0" names the same body and the same seed as "0"


def _wanted(low: float | None, high: float | None, low_open: bool, integral: bool) -> str:
    kind = "a whole number" if integral else "a number" if (low, high) != (None, None) else "a finite number"
    if low is not None and high is not None and not low_open:
        return f"{kind} from {low:g} to {high:g}"
    bounds = [f"above {low:g}" if low_open else f"at least {low:g}"] if low is not None else []
    bounds += [f"at most {high:g}"] if high is not None else []
    return f"{kind} {' and '.join(bounds)}".strip()


def comma_items(text: str, what: str) -> list[str]:
    """The items of a comma list from the CLI, stripped: none empty (`0,,0.15` and a trailing comma
    are refused, not read as defaults) and none twice."""
    items = [item.strip() for item in str(text).split(",")]
    if not str(text).strip():
        raise MorphbenchError(f"{what} is empty.")
    if any(not item for item in items):
        raise MorphbenchError(f"{what} has an empty item: {text!r}.")
    twice = sorted({item for item in items if items.count(item) > 1})
    if twice:
        raise MorphbenchError(f"{what} names {', '.join(twice)} twice: {text!r}.")
    return items


def count(value: Any, what: str, minimum: int = 1, maximum: int = MAX_COUNT) -> int:
    """A whole number in [minimum, maximum]: robots, runs, iterations, jobs."""
    return int(number(value, what, minimum, maximum, integral=True))


def seed(value: Any, what: str = "seed") -> int:
    return int(number(value, what, 0, MAX_SEED, integral=True))


def positive(value: Any, what: str) -> float:
    return number(value, what, 0.0, low_open=True)


# --- settings (`--set key=value`, `[train.set]`) ----------------------------------------------


def setting(current: Any, annotation: Any, value: Any, name: str) -> Any:
    """`value` for a config field whose present value is `current`, of type `annotation`.

    Python's types are the contract: a bool field takes true/false, an int field a whole number, a
    float field a finite number, a str field text, a tuple field a list of those, and a section
    (a nested config) cannot be replaced by one value.
    """
    if dataclasses.is_dataclass(current):
        raise MorphbenchError(f"{name!r} is a section of settings; set one of its fields, e.g. {name}.NAME=VALUE.")
    return _typed(annotation, value, name)


def _describe(annotation: Any) -> str:
    return getattr(annotation, "__name__", str(annotation))


def _typed(annotation: Any, value: Any, name: str) -> Any:
    origin = typing.get_origin(annotation)
    if origin in (typing.Union, types.UnionType):
        options = typing.get_args(annotation)
        if value is None and type(None) in options:
            return None
        errors = []
        for option in options:
            if option is type(None):
                continue
            try:
                return _typed(option, value, name)
            except MorphbenchError as error:
                errors.append(error)
        raise errors[0]
    if origin is tuple:
        if not isinstance(value, (tuple, list)):
            raise MorphbenchError(f"The setting {name!r} takes a list, got {value!r}.")
        args = typing.get_args(annotation)
        if len(args) == 2 and args[1] is Ellipsis:
            return tuple(_typed(args[0], v, f"{name}[{i}]") for i, v in enumerate(value))
        if len(args) != len(value):
            raise MorphbenchError(f"The setting {name!r} takes a list of {len(args)} values, got {len(value)}.")
        return tuple(_typed(a, v, f"{name}[{i}]") for i, (a, v) in enumerate(zip(args, value)))
    if annotation is bool:
        if not isinstance(value, bool):
            raise MorphbenchError(f"The setting {name!r} takes true or false, got {value!r}.")
        return value
    if annotation is int:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise MorphbenchError(f"The setting {name!r} takes a whole number, got {value!r}.")
        return int(number(value, f"setting {name!r}", -MAX_COUNT, MAX_COUNT, integral=True))
    if annotation is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise MorphbenchError(f"The setting {name!r} takes a number, got {value!r}.")
        return number(value, f"setting {name!r}")
    if annotation is str:
        if not isinstance(value, str):
            raise MorphbenchError(f"The setting {name!r} takes text, got {value!r}.")
        return value
    raise MorphbenchError(f"The setting {name!r} ({_describe(annotation)}) cannot be set from the command line.")


def field_types(config_type: type) -> dict[str, Any]:
    """The resolved annotation of each field (the modules use `from __future__ import annotations`)."""
    return typing.get_type_hints(config_type)
