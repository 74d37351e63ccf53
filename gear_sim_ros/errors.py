"""Exception types of gear_sim_ros.

Every error a user can cause names the offending value and what is allowed,
so that a command-line tool can print it as one line without a traceback.
"""

from __future__ import annotations

from typing import Any


class GearSimError(Exception):
    """Base class of every error raised on purpose by gear_sim_ros."""


class ParameterError(GearSimError, ValueError):
    """A model or operating parameter is outside its allowed range."""

    def __init__(self, name: str, value: Any, allowed: str) -> None:
        self.name = name
        self.value = value
        self.allowed = allowed
        super().__init__(f"{name} = {value!r} is not allowed: {allowed}")


    @classmethod
    def from_reason(cls, reason: str) -> ParameterError:
        """From a complete "name = value is not allowed: ..." sentence."""
        e = cls.__new__(cls)
        Exception.__init__(e, reason)
        e.name, _, rest = reason.partition(" = ")
        e.value, e.allowed = rest.partition(" is not allowed: ")[::2]
        return e


def check_range(name: str, value: Any, low: float | None = None, high: float | None = None, *,
                low_open: bool = False, high_open: bool = False, integer: bool = False) -> float:
    """Return ``value`` as float (or int) if it lies in the range, else raise.

    ``low_open``/``high_open`` exclude the bound itself (``> low`` rather than
    ``>= low``). NaN and infinities are always rejected.
    """
    import math
    if isinstance(value, bool):
        raise ParameterError(name, value, "a number is needed, not a boolean")
    try:
        v = int(value) if integer else float(value)
    except (TypeError, ValueError):
        kind = "an integer" if integer else "a number"
        raise ParameterError(name, value, f"{kind} is needed") from None
    if integer and float(value) != v:
        raise ParameterError(name, value, "an integer is needed")
    if not math.isfinite(v):
        raise ParameterError(name, value, "a finite number is needed")
    lo_ok = low is None or (v > low if low_open else v >= low)
    hi_ok = high is None or (v < high if high_open else v <= high)
    if not (lo_ok and hi_ok):
        lo = "" if low is None else ("(" if low_open else "[") + f"{low:g}"
        hi = "" if high is None else f"{high:g}" + (")" if high_open else "]")
        if low is None:
            allowed = f"must be {'<' if high_open else '<='} {high:g}"
        elif high is None:
            allowed = f"must be {'>' if low_open else '>='} {low:g}"
        else:
            allowed = f"must lie in {lo}, {hi}"
        raise ParameterError(name, value, allowed)
    return v
