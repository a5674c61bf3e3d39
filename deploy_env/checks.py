"""One validation layer for the numbers that enter the package from outside.

Every public interface (the environments' arguments and reset options, :class:`AircraftParams`,
wind distributions, scenario files, the command lines' JSON arguments) checks its numbers here,
so that the rule is the same everywhere:

* a number is a Python ``int`` or ``float`` or a numpy integer or floating scalar (0-d arrays
  too); a ``bool`` (or ``numpy.bool_``), a string, ``None`` or a container is *not* a number;
* it must be finite, and inside the stated range;
* the error is a ``ValueError`` that names the parameter, the allowed kind and range with its
  unit, and the value received: ``"deadline must be a finite number in (0, 10] s, got '1'"``.

Nothing is clipped or coerced from text: a caller that parses text (a CSV cell, a command-line
word) converts it first and says where it came from in ``name``.
"""

from __future__ import annotations

import math
import numbers

import numpy as np

__all__ = ["is_number", "number", "integer", "flag", "vector", "choice", "interval_text"]


def is_number(value) -> bool:
    """True for int, float and numpy integer/floating scalars (0-d arrays too), not for bools."""
    if type(value) is float or type(value) is int:  # the common case, without the ABC checks
        return True
    if isinstance(value, np.ndarray):
        if value.ndim != 0:
            return False
        value = value[()]
    if isinstance(value, bool | np.bool_):
        return False
    return isinstance(value, numbers.Real | np.integer | np.floating)


def _g(x: float) -> str:
    """``x`` as ``:g`` writes it, exponents without ``+`` and leading zeros (1e6, 1e-05)."""
    return f"{x:g}".replace("e+0", "e").replace("e+", "e")


def interval_text(lo: float, hi: float, lo_open: bool = False, hi_open: bool = False) -> str:
    """``[lo, hi]`` with open ends as parentheses; infinite ends are always open."""
    lb = "(" if lo_open or lo == -math.inf else "["
    rb = ")" if hi_open or hi == math.inf else "]"
    return f"{lb}{_g(lo)}, {_g(hi)}{rb}"


def _describe(kind: str, lo, hi, lo_open, hi_open, unit: str) -> str:
    text = kind
    if lo != -math.inf or hi != math.inf:
        text += " in " + interval_text(lo, hi, lo_open, hi_open)
    return text + (f" {unit}" if unit else "")


def number(
    name: str,
    value,
    lo: float = -math.inf,
    hi: float = math.inf,
    *,
    lo_open: bool = False,
    hi_open: bool = False,
    unit: str = "",
) -> float:
    """``value`` as a float, or ValueError naming ``name``, the range and the unit."""
    # the message is built only on failure: this runs at every reset of every env
    if is_number(value):
        v = float(value)
        bad = not math.isfinite(v)
        bad = bad or (v <= lo if lo_open else v < lo) or (v >= hi if hi_open else v > hi)
        if not bad:
            return v
    desc = _describe("a finite number", lo, hi, lo_open, hi_open, unit)
    raise ValueError(f"{name} must be {desc}, got {value!r}")


def integer(name: str, value, lo: int | None = None, hi: int | None = None, *, unit="") -> int:
    """``value`` as an int (int or numpy integer; not a bool, not a float), inside [lo, hi]."""
    lo_f = -math.inf if lo is None else lo
    hi_f = math.inf if hi is None else hi
    if isinstance(value, np.ndarray) and value.ndim == 0:
        value = value[()]
    if not isinstance(value, bool | np.bool_) and isinstance(value, int | np.integer):
        v = int(value)
        if lo_f <= v <= hi_f:
            return v
    desc = _describe("an integer", lo_f, hi_f, False, False, unit)
    raise ValueError(f"{name} must be {desc}, got {value!r}")


def flag(name: str, value) -> bool:
    """``value`` as a bool: only True or False (or numpy's) are accepted."""
    if isinstance(value, bool | np.bool_):
        return bool(value)
    raise ValueError(f"{name} must be True or False, got {value!r}")


def vector(
    name: str,
    value,
    length: int,
    lo: float = -math.inf,
    hi: float = math.inf,
    *,
    unit: str = "",
) -> np.ndarray:
    """A float array of shape ``(length,)``, every entry a number in [lo, hi] (a fresh copy)."""
    items = None
    if isinstance(value, np.ndarray):
        if value.ndim == 1 and value.shape[0] == length and value.dtype.kind in "iuf":
            items = value.tolist()  # Python floats/ints: cheaper than numpy for a few entries
    elif not isinstance(value, str | bytes | dict) and hasattr(value, "__len__"):
        items = list(value)
        if len(items) != length or not all(is_number(v) for v in items):
            items = None
    if items is not None and len(items) == length:
        floats = [float(v) for v in items]
        if all(lo <= v <= hi for v in floats):  # NaN fails, +-inf outside a finite range
            if all(math.isfinite(v) for v in floats):
                return np.array(floats, dtype=float)
    desc = f"a sequence of {length} finite numbers" + (
        f" in {interval_text(lo, hi)}" if lo != -math.inf or hi != math.inf else ""
    )
    desc += f" {unit}" if unit else ""
    raise ValueError(f"{name} must be {desc}, got {value!r}")


def choice(name: str, value, options) -> str:
    """``value`` if it is one of ``options`` (compared as given; strings stay strings)."""
    opts = list(options)
    if isinstance(value, str) and value in opts:
        return value
    raise ValueError(f"{name} must be one of {opts}, got {value!r}")
