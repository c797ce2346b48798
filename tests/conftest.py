"""Shared fixtures. Real data is read in place from ../shared/data and never copied here."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

SHARED_DATA = Path(__file__).resolve().parents[1].parent / "shared" / "data"


@pytest.fixture(scope="session")
def shared_data() -> Path:
    """The licensed real data set: a failure on CI (it must be there), a skip elsewhere."""
    if not SHARED_DATA.is_dir():
        message = f"real data not found at {SHARED_DATA} (see shared/data/README.md)"
        if os.environ.get("CI", "").lower() == "true":
            pytest.fail(message)
        pytest.skip(message)
    return SHARED_DATA
