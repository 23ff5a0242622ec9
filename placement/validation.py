"""Typed validation of untrusted YAML through pydantic, with errors turned into InputError.

The message names the file, the dotted field path (``markers.3.id``) and the problem.
"""

from __future__ import annotations

from pathlib import Path
from typing import TypeVar

from pydantic import BaseModel, ValidationError

from codec.errors import InputError

M = TypeVar("M", bound=BaseModel)


def validate(model: type[M], data: dict, source: str | Path) -> M:
    try:
        return model.model_validate(data)
    except ValidationError as err:
        first = err.errors()[0]
        field = ".".join(str(p) for p in first["loc"]) or None
        msg = first["msg"]
        if first["type"] == "extra_forbidden":
            msg = "unknown field"
        raise InputError(source, msg, field) from None
