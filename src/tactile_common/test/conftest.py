"""Fixtures of the shared plumbing's tests: the source tree's message definitions."""

from pathlib import Path

import pytest
from tactile_common.typestore import tactile_typestore

MSG_DIR = Path(__file__).resolve().parents[2] / "tactile_interfaces" / "msg"


@pytest.fixture(scope="session")
def store():
    """The typestore of the source tree's .msg files (the tests skip without them)."""
    if not MSG_DIR.is_dir():
        pytest.skip(f"tactile_interfaces msg directory {MSG_DIR} not found")
    return tactile_typestore(MSG_DIR)
