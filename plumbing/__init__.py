"""Shared plumbing of every command: one-line input errors, atomic output, bounded readers, the
one-line CLI parser.

``codec``, ``placement`` and ``runtime`` all depend on this package; it depends on nothing of
theirs (a test checks it), so it sits at the bottom of the import order.
"""
