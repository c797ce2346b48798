"""Shared fixtures. Real data is read in place and never copied here.

The data root is $ROADTRACK_DATA if set, else ../shared/data beside the repository. A missing
data set fails the test on CI (CI=true: it must be there) and skips it elsewhere.
"""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from roadtrack.datasets.registry import DATA_ROOT_ENV

REPO = Path(__file__).resolve().parents[1]
SHARED = REPO.parent / "shared"
DEFAULT_DATA = SHARED / "data"
SHARED_DOCS = SHARED / "docs"  # the paper's LaTeX, conventions.md, simcai.md
DATA_SETS = ("MOT15", "MOT17", "TRAF")  # what the tests read under the data root


def data_root() -> Path:
    """$ROADTRACK_DATA (made absolute: some tests chdir) if set, else ../shared/data."""
    value = os.environ.get(DATA_ROOT_ENV)
    return Path(value).expanduser().resolve() if value else DEFAULT_DATA


def require_shared(path: Path, message: str) -> Path:
    """A file or folder the tests need from outside the repo: a CI failure, else a skip."""
    if not path.exists():
        if os.environ.get("CI", "").lower() == "true":
            pytest.fail(message)
        pytest.skip(message)
    return path


def find_shared_data() -> Path:
    """The real data root, holding every one of DATA_SETS (else a failure or a skip)."""
    root = data_root()
    hint = (f"set {DATA_ROOT_ENV} to the folder holding {', '.join(s + '/' for s in DATA_SETS)}; "
            "see shared/data/README.md")
    require_shared(root, f"real data not found at {root} ({hint})")
    missing = [name for name in DATA_SETS if not (root / name).is_dir()]
    if missing:
        require_shared(root / missing[0],
                       f"real data at {root} lacks {', '.join(missing)} ({hint})")
    return root


@pytest.fixture(scope="session")
def shared_data() -> Path:
    """The licensed real data set."""
    return find_shared_data()
