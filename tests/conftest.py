"""Shared pytest fixtures. Keep small: one fixture per shared resource."""

from pathlib import Path

import meshlab_smooth  # noqa: F401  first, as users should: its threading layer loads before pymeshlab's libtbb

import pytest


@pytest.fixture
def shared_meshes() -> Path:
    """Path to the real meshes in ../shared/meshes (skips the test when absent)."""
    path = Path(__file__).resolve().parents[2] / "shared" / "meshes"
    if not path.is_dir():
        pytest.skip("../shared/meshes not found: the shared real meshes are absent on this clone")
    return path


@pytest.fixture
def tet_sphere_meshset():
    """A MeshSet with pymeshlab's sphere (subdiv 2) filled with tets by TetGen (max volume 0.01)."""
    from meshlab_smooth import MeshSet

    m = MeshSet()
    m.create_sphere(subdiv=2)
    m.generate_tetrahedral_mesh(max_volume=0.01)
    return m
