"""Shared test fixtures.

``shared/`` (the thesis and the real maps) sits beside the checkout, both here and in CI.
"""

from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SHARED_MAPS = ROOT.parent / "shared" / "maps"


@pytest.fixture(scope="session")
def shared_maps() -> Path:
    assert SHARED_MAPS.is_dir(), f"expected the real maps at {SHARED_MAPS}"
    return SHARED_MAPS
