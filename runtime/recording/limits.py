"""The bounds the recording reader puts on an untrusted file, and how to raise them.

A recording is a file someone hands you, so what it makes the reader do is bounded by what a
real run produces, not by the file's size (a few kilobytes of compressed zeros can claim
gigabytes):

* ``chunk_bytes`` — decompressed bytes of one chunk.  Our recorder closes a chunk at 4 MiB or
  once a second, so 128 MiB is 30× what it writes; a chunk that claims more is refused before it
  is decompressed, and decompression itself stops at the claimed size (a chunk whose data
  decompresses to more than it claims is damaged).
* ``total_bytes`` — decompressed bytes of all chunks together (16 GiB: an hour of five cameras).
* ``rate_hz`` — messages per topic per second of the recording's own duration (the span of its
  log times), plus ``slack`` messages: the fastest of our topics is the gyro at about 100 Hz.

Each can be raised for big real recordings through an environment variable, read when the
reader starts (``RCTAG_REC_MAX_CHUNK_MIB``, ``RCTAG_REC_MAX_TOTAL_GIB``,
``RCTAG_REC_MAX_RATE_HZ``); the error that a limit stops names its variable.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass

from plumbing.errors import InputError

ENV_CHUNK = "RCTAG_REC_MAX_CHUNK_MIB"
ENV_TOTAL = "RCTAG_REC_MAX_TOTAL_GIB"
ENV_RATE = "RCTAG_REC_MAX_RATE_HZ"


@dataclass(frozen=True)
class ReadLimits:
    chunk_bytes: int = 128 * 2**20
    total_bytes: int = 16 * 2**30
    rate_hz: float = 1000.0
    slack: int = 10_000

    def topic_bound(self, span_s: float) -> int:
        """The most messages one topic may hold in a recording spanning ``span_s`` seconds."""
        return int(self.rate_hz * max(0.0, span_s)) + self.slack

    @classmethod
    def from_env(cls, environ=None) -> ReadLimits:
        env = os.environ if environ is None else environ
        d = cls()
        return cls(
            chunk_bytes=int(_env_number(env, ENV_CHUNK, d.chunk_bytes / 2**20) * 2**20),
            total_bytes=int(_env_number(env, ENV_TOTAL, d.total_bytes / 2**30) * 2**30),
            rate_hz=_env_number(env, ENV_RATE, d.rate_hz),
        )


def _env_number(env, name: str, default: float) -> float:
    text = env.get(name)
    if text is None or text == "":
        return default
    try:
        v = float(text)
    except ValueError:
        v = math.nan
    if not (math.isfinite(v) and 0 < v <= 1e9):
        raise InputError(f"${name}", f"expected a positive number, got {text[:40]!r}")
    return v


__all__ = ["ENV_CHUNK", "ENV_RATE", "ENV_TOTAL", "ReadLimits"]
