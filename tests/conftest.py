"""Shared pytest fixtures. Keep small: one fixture per shared resource."""

from pathlib import Path

import pytest


@pytest.fixture
def shared_meshes() -> Path:
    """Path to the real meshes in ../shared/meshes (skips the test when absent)."""
    path = Path(__file__).resolve().parents[2] / "shared" / "meshes"
    if not path.is_dir():
        pytest.skip("../shared/meshes not found: the shared real meshes are absent on this clone")
    return path
