"""The ``robot-place`` subcommands, one module each.

A module here defines ``register(subparsers)``, which adds its parser and sets
``func=run`` (``run(args) -> int``); :mod:`placement.cli` discovers the modules.  Modules
whose name starts with ``_`` are helpers.  Heavy imports go inside ``run`` so ``--help`` stays
fast.
"""
