"""Checks for the numbers a recording carries, applied where they are read.

A recording's event details (JSON in ``/nav_events``) and metadata strings come from the file,
so each number that drives a loop, an index or an allocation is checked for its type, its
finiteness and its range against the site or run it describes — ``waypoints: 1e9`` once made
a comparison loop a billion times.  Every failure is one :class:`InputError` naming the
recording and the field.
"""

from __future__ import annotations

import math

from plumbing.errors import InputError

MAX_SEED = 2**31 - 1  # what robot-run accepts (numpy seeds are non-negative)
MAX_COUNT = 1_000_000  # bumps, legs, observations of one waypoint: far beyond any real run


def recorded_int(v, src: str, field: str, lo: int, hi: int) -> int:
    """An integer in ``lo..hi`` (a JSON integer: not a bool, not a float, not a string)."""
    if isinstance(v, bool) or not isinstance(v, int):
        raise InputError(src, f"expected an integer, got {_show(v)}", field)
    if not lo <= v <= hi:
        raise InputError(src, f"{_show(v)} is outside {lo}..{hi}", field)
    return int(v)


def recorded_float(v, src: str, field: str, lo: float, hi: float) -> float:
    """A finite number in ``[lo, hi]``."""
    if isinstance(v, bool) or not isinstance(v, int | float):
        raise InputError(src, f"expected a number, got {_show(v)}", field)
    x = float(v)
    if not math.isfinite(x):
        raise InputError(src, f"expected a finite number, got {x}", field)
    if not lo <= x <= hi:
        raise InputError(src, f"{x} is outside [{lo}, {hi}]", field)
    return x


def metadata_int(text: str, src: str, field: str, lo: int, hi: int) -> int:
    """A metadata string holding a decimal integer: ASCII digits only (``"²"`` is a digit to
    ``str.isdigit``), at most 20 of them (Python refuses to parse over 4300), in ``lo..hi``."""
    s = str(text)
    body = s[1:] if s.startswith("-") else s
    if not (0 < len(body) <= 20 and body.isascii() and body.isdigit()):
        raise InputError(src, f"expected an integer, got {_show(s)}", field)
    v = int(s)
    if not lo <= v <= hi:
        raise InputError(src, f"{v} is outside {lo}..{hi}", field)
    return v


def _show(v) -> str:
    r = repr(v)
    return r if len(r) <= 40 else r[:37] + "..."


__all__ = ["MAX_COUNT", "MAX_SEED", "metadata_int", "recorded_float", "recorded_int"]
