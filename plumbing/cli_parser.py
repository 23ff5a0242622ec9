"""An argparse parser whose usage errors are one line, for every command of the project.

argparse's default ``error`` prints the whole usage block and then the message; the project's
rule is one line per bad input (``prog: error: ... (see prog --help)``), exit status 2.
``add_subparsers`` builds the subcommand parsers with the same class, so they inherit it.
It lives in ``plumbing`` (below every domain package) so ``rctag``, ``robot-place`` and the
``runtime`` commands share it.
"""

from __future__ import annotations

import argparse
from typing import NoReturn

from plumbing.errors import one_line


class OneLineParser(argparse.ArgumentParser):
    """:class:`argparse.ArgumentParser` with one-line errors (exit 2)."""

    def error(self, message: str) -> NoReturn:
        # The message quotes the bad argument, which may hold a newline or an escape sequence.
        self.exit(2, f"{self.prog}: error: {one_line(message)} (see {self.prog} --help)\n")


__all__ = ["OneLineParser"]
