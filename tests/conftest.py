"""Shared fixtures. Real data is read in place from ../shared/data and never copied here."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

SHARED_DATA = Path(__file__).resolve().parents[1].parent / "shared" / "data"


def require_shared(path: Path, message: str) -> Path:
    """A file of ../shared: a failure on CI (it must be there), a skip elsewhere."""
    if not path.exists():
        if os.environ.get("CI", "").lower() == "true":
            pytest.fail(message)
        pytest.skip(message)
    return path


@pytest.fixture(scope="session")
def shared_data() -> Path:
    """The licensed real data set."""
    return require_shared(SHARED_DATA, f"real data not found at {SHARED_DATA} "
                                       "(see shared/data/README.md)")
