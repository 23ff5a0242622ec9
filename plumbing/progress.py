"""The one progress/status line of every long command, on stderr.

On a terminal it is one line redrawn in place (``\\r``, padded over the previous text).
Anywhere else (CI logs, pipes, files) carriage returns would pile every update into one huge
line, so it prints plain lines instead, at most one every ``plain_every`` seconds, plus the
final one and the first of each new ``key`` (robot-run's waypoint), so a log stays short and
still shows each step.

Two ways to feed it: ``line(done, total)``, the optimizers' and precomputes' callback, draws
``label: 45.0% (864/1920) 1.2 s``; ``line.show(text)`` draws any text (robot-run's status).
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable
from typing import TextIO


class ProgressLine:
    """A throttled status line (see the module doc).

    ``quiet_for`` keeps it silent for its first seconds: a phase that ends sooner (or fails on
    bad input, whose error must stay the only line) prints nothing.  ``enabled=False`` makes
    every call a no-op.
    """

    def __init__(
        self,
        label: str = "",
        *,
        enabled: bool = True,
        quiet_for: float = 0.0,
        tty_every: float = 0.2,
        plain_every: float = 5.0,
        stream: TextIO | None = None,
        tty: bool | None = None,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        self.label = label
        self.enabled = enabled
        self.stream = sys.stderr if stream is None else stream
        self.tty = _is_tty(self.stream) if tty is None else bool(tty)
        self.every = tty_every if self.tty else plain_every
        self.quiet_for = float(quiet_for)
        self.clock = clock
        self.t0 = clock()
        self.awake = self.quiet_for <= 0.0
        self.finished = False
        self._last: float | None = None
        self._key: object = None
        self._width = 0  # of the line drawn in place and not yet ended (tty)

    def __call__(self, done: int, total: int | None = None, *args, **kwargs) -> None:
        """``done`` of ``total`` (extra arguments are ignored, to fit any callback)."""
        if not self.enabled:
            return
        elapsed = self.clock() - self.t0
        if total:
            text = f"{self.label}: {100.0 * done / total:5.1f}% ({done}/{total}) {elapsed:.1f} s"
        else:
            text = f"{self.label}: {done} {elapsed:.1f} s"
        self.show(text, final=total is not None and done >= total)

    def show(self, text: str, *, key: object = None, final: bool = False) -> None:
        """Draw ``text`` unless throttled; ``final`` (drawn once, ending the line) and a ``key``
        different from the last drawn one are never throttled."""
        if not self.enabled or (final and self.finished):
            return
        now = self.clock()
        if not self.awake:
            if now - self.t0 < self.quiet_for:
                return
            self.awake = True
        new_key = key is not None and key != self._key
        if not (final or new_key) and self._last is not None and now - self._last < self.every:
            return
        self._last = now
        if key is not None:
            self._key = key
        if self.tty:
            pad = max(0, self._width - len(text))
            self.stream.write("\r" + text + " " * pad + ("\n" if final else ""))
            self._width = 0 if final else len(text)
        else:
            self.stream.write(text.rstrip() + "\n")
        self.stream.flush()
        self.finished = final

    def close(self) -> None:
        """End a line left open on a terminal (the next output starts on a line of its own)."""
        if self._width:
            self.stream.write("\n")
            self.stream.flush()
            self._width = 0


def _is_tty(stream) -> bool:
    isatty = getattr(stream, "isatty", None)
    try:
        return bool(isatty()) if isatty else False
    except (OSError, ValueError):  # a closed or odd stream
        return False


__all__ = ["ProgressLine"]
