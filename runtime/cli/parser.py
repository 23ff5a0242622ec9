"""An argparse parser whose errors are one line, for every runtime command.

argparse's default ``error`` prints the whole usage block and then the message; the project's
rule is one line per bad input (``prog: error: ... (see prog --help)``), exit status 2.
``add_subparsers`` builds the subcommand parsers with the same class, so they inherit it.
"""

from __future__ import annotations

import argparse
from typing import NoReturn


class OneLineParser(argparse.ArgumentParser):
    """:class:`argparse.ArgumentParser` with one-line errors (exit 2)."""

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


__all__ = ["OneLineParser"]
