"""The one-line-error argparse parser of every runtime command (defined in ``codec``).

Kept as a module so ``from runtime.cli.parser import OneLineParser`` goes on working.
"""

from __future__ import annotations

from codec.cli_parser import OneLineParser

__all__ = ["OneLineParser"]
