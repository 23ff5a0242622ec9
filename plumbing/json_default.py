"""The ``default=`` of every ``json.dump`` of the project's reports and summaries.

Reports hold numpy scalars and arrays (``np.float64`` scores, ``np.int64`` indices, pose
arrays) and paths; anything else is written as its ``str`` so a report never fails at its very
end for one odd value.
"""

from __future__ import annotations

from pathlib import PurePath


def json_default(o: object) -> object:
    """A JSON-able stand-in for ``o``: numpy scalars as Python numbers, arrays as lists, paths
    and anything else as their text."""
    import numpy as np  # here, so that importing plumbing stays cheap

    if isinstance(o, np.generic):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, PurePath):
        return str(o)
    return str(o)


__all__ = ["json_default"]
