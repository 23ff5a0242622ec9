"""``--seeds`` of the analysis commands: ``0-19`` (a range, both ends included) or ``0,1,5``."""

from __future__ import annotations

from plumbing.errors import InputError

MAX_SEEDS = 1000


def parse_seeds(text: str) -> list[int]:
    """The seeds ``text`` names; one-line :class:`InputError` for anything else."""
    try:
        if "-" in text:
            a, b = (int(v) for v in text.split("-", 1))
            if b - a >= MAX_SEEDS:
                raise ValueError
            seeds = list(range(a, b + 1))
        else:
            seeds = [int(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise InputError(
            "<arg>", f"--seeds wants 0-19 or 0,1,5 (at most {MAX_SEEDS}), got {text!r}", "seeds"
        ) from None
    if len(set(seeds)) != len(seeds):
        raise InputError("<arg>", f"--seeds names a seed twice: {text!r}", "seeds")
    if not seeds or len(seeds) > MAX_SEEDS or min(seeds) < 0:
        raise InputError("<arg>", f"--seeds: 1..{MAX_SEEDS} seeds >= 0, got {text!r}", "seeds")
    return seeds
