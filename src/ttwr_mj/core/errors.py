"""Typed exceptions raised at the boundary (parameters, files, outputs, command line).

Each subclasses a builtin so callers may catch ``ValueError`` as usual, and each message
names the parameter, the value it got and the valid range.
"""

from __future__ import annotations

import math
import numbers


class ParameterError(ValueError):
    """A parameter is out of range, non-finite or of the wrong kind."""


class PathError(ValueError):
    """A reference curve cannot be used (cusp, zero speed, too few points, no solution)."""


class ModelError(ValueError):
    """An MJCF file or element is missing or inconsistent with the parameters."""


class ConfigError(ValueError):
    """A scenario file is malformed: syntax, unknown key, wrong type, missing key."""


class OutputError(ValueError):
    """An output path cannot take a run's files: the wrong kind (file or folder) or extension,
    not writable, or a folder that holds files the run does not write."""


def require_finite(owner: str, name: str, value: float,
                   error: type[ValueError] = ParameterError) -> float:
    """Return ``float(value)`` or raise ``error`` if it is not a finite real number."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real) \
            or not math.isfinite(value):
        raise error(f"{owner}.{name} = {value!r} must be a finite number")
    return float(value)


def require_positive(owner: str, name: str, value: float,
                     error: type[ValueError] = ParameterError) -> float:
    """Return ``value`` if it is finite and > 0, else raise ``error``."""
    value = require_finite(owner, name, value, error)
    if value <= 0.0:
        raise error(f"{owner}.{name} = {value!r} is out of range: must be > 0")
    return value


def require_range(
    owner: str, name: str, value: float, low: float | None = None, high: float | None = None,
    *, low_open: bool = False, high_open: bool = False,
) -> float:
    """Return ``value`` if it lies in the interval [low, high] (ends open when asked)."""
    value = require_finite(owner, name, value)
    lo_bad = low is not None and (value <= low if low_open else value < low)
    hi_bad = high is not None and (value >= high if high_open else value > high)
    if lo_bad or hi_bad:
        lb = "-inf" if low is None else repr(low)
        hb = "inf" if high is None else repr(high)
        left = "(" if low_open or low is None else "["
        right = ")" if high_open or high is None else "]"
        interval = f"{left}{lb}, {hb}{right}"
        raise ParameterError(f"{owner}.{name} = {value!r} is out of range: must be in {interval}")
    return value
