"""The one error type for bad untrusted input (files, configs, images, CLI arguments).

Every command catches :class:`InputError` at its top level and prints ``str(err)`` as a single
line, then exits with status 2.  The message always names the source (a file path or ``<arg>``),
the field path inside it (when there is one) and what is wrong, so a user never sees a traceback
for their own mistake.  ``placement`` and ``runtime`` raise this same type.
"""

from __future__ import annotations


class InputError(ValueError):
    """Bad input: ``source: field: problem``."""

    def __init__(self, source: object, problem: str, field: str | None = None) -> None:
        self.source = str(source)
        self.field = field
        self.problem = problem
        super().__init__(str(self))

    def __str__(self) -> str:
        where = f"{self.source}: {self.field}" if self.field else self.source
        return f"{where}: {self.problem}"
