"""Typed validation of untrusted YAML through pydantic, with errors turned into InputError.

The message names the file, the dotted field path (``markers.3.id``) and the problem, on one
line: field names come from the file, so control characters in them are escaped.
"""

from __future__ import annotations

from pathlib import Path
from typing import TypeVar

from pydantic import BaseModel, ValidationError

from plumbing.errors import InputError, one_line

M = TypeVar("M", bound=BaseModel)
_MAX_FIELD_CHARS = 120


def validate(model: type[M], data: dict, source: str | Path) -> M:
    """``model`` validated from ``data``; the first pydantic error becomes an InputError."""
    try:
        return model.model_validate(data)
    except ValidationError as err:
        first = err.errors()[0]
        field = ".".join(one_line(str(p)) for p in first["loc"]) or None
        if field is not None and len(field) > _MAX_FIELD_CHARS:
            field = field[:_MAX_FIELD_CHARS] + "..."
        msg = first["msg"]
        if first["type"] == "extra_forbidden":
            msg = "unknown field"
        # pydantic prefixes messages of custom validators ("Value error, waypoint 0 ...").
        msg = one_line(msg.removeprefix("Value error, ").removeprefix("Assertion failed, "))
        raise InputError(source, msg, field) from None


__all__ = ["one_line", "validate"]  # one_line lives in plumbing.errors; re-exported
