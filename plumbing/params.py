"""``--param NAME=VALUE`` pairs of the commands that pass free-form parameters on (optimizer
parameters of ``robot-place optimize``, detector parameters of ``robot-replay --redetect``).

A value is read as JSON when it is JSON (``3``, ``0.5``, ``true``, ``[1, 0.5]``), else kept as
its text; the receiver checks names and types.  JSON, not YAML: a value is one small literal,
and YAML's anchors would let one argument expand into a huge structure.
"""

from __future__ import annotations

import json
import math

from plumbing.errors import InputError

MAX_PARAMS = 32


def parse_params(items: list[str] | None, flag: str = "--param") -> dict:
    """``{name: value}`` of ``NAME=VALUE`` strings; one :class:`InputError` line naming ``flag``
    for a pair without ``=``, an empty name, a non-finite number or more than ``MAX_PARAMS``."""
    out: dict = {}
    for item in items or []:
        if "=" not in item or len(out) >= MAX_PARAMS:
            raise InputError("<arg>", f"expected NAME=VALUE, got {item!r}", flag)
        k, v = item.split("=", 1)
        name = k.strip()
        if not name:
            raise InputError("<arg>", f"expected NAME=VALUE, got {item!r}", flag)
        try:
            value = json.loads(v)
        except (json.JSONDecodeError, RecursionError):
            value = v
        # json.loads takes NaN and Infinity, which no parameter means.
        if _has_non_finite(value):
            raise InputError("<arg>", f"{name} must be finite, got {v!r}", flag)
        out[name] = value
    return out


def _has_non_finite(value: object) -> bool:
    todo = [value]  # a loop, not recursion: json nests as deep as the interpreter allows
    while todo:
        v = todo.pop()
        if isinstance(v, float) and not math.isfinite(v):
            return True
        if isinstance(v, list):
            todo += v
        elif isinstance(v, dict):
            todo += v.values()
    return False


__all__ = ["MAX_PARAMS", "parse_params"]
