"""The one error type for bad untrusted input (files, configs, images, CLI arguments).

Every command catches :class:`InputError` at its top level and prints ``str(err)`` as a single
line, then exits with status 2.  The message always names the source (a file path or ``<arg>``),
the field path inside it (when there is one) and what is wrong, so a user never sees a traceback
for their own mistake.  ``codec``, ``placement`` and ``runtime`` raise this same type.

Sources, fields and problems often quote the hostile input itself (a file name with a newline,
a YAML key holding ``\\x1b[2J``), so ``str(err)`` escapes control characters in all three: the
message is one line whatever it quotes, and a terminal never interprets an escape sequence.
"""

from __future__ import annotations


def one_line(text: str) -> str:
    """``text`` with newlines and other control characters escaped (``\\n``, ``\\x00``)."""
    if text.isprintable():
        return text
    return "".join(c if c.isprintable() else repr(c)[1:-1] for c in text)


class InputError(ValueError):
    """Bad input: ``source: field: problem`` (always one line, see the module doc)."""

    def __init__(self, source: object, problem: str, field: str | None = None) -> None:
        self.source = str(source)
        self.field = field
        self.problem = problem
        super().__init__(str(self))

    def __reduce__(self) -> tuple[type, tuple[str, str, str | None]]:
        # Pickled by its three parts, not by ``args`` (the message): a worker process's error
        # must come back to the parent as itself.  Unpickled from ``args``, ``__init__`` got
        # one argument, the parent's unpickling raised, and concurrent.futures reported a
        # BrokenProcessPool with a traceback instead of the user's one-line error.
        return (type(self), (self.source, self.problem, self.field))

    def __str__(self) -> str:
        source, problem = one_line(self.source), one_line(str(self.problem))
        where = f"{source}: {one_line(str(self.field))}" if self.field else source
        return f"{where}: {problem}"


__all__ = ["InputError", "one_line"]
