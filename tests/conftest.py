"""Shared test fixtures.

The tests read only what the repository holds: the real maps are bundled in
``placement/data/maps`` (see :mod:`placement.bundled_maps`).
"""
