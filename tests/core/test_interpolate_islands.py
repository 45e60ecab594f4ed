"""Interpolation on a mesh of several islands, some of which carry no wave."""
import numpy as np
import pytest

from core.cwf import CWF, Keyframe
from core.interpolation import interpolate_keyframes
from core.mesh import TriMesh
from tests.core.fixtures import disc


def _two_patches():
    """Two disjoint discs (the second shifted by 3 along x): (mesh, vertices of each)."""
    V, F = disc(rings=4, seed=3)
    n = V.shape[0]
    mesh = TriMesh(np.r_[V, V + [3.0, 0, 0]], np.r_[F, F + n])
    return mesh, np.arange(n), np.arange(n, 2 * n)


def _keyframes(mesh, left, right, dead):
    """Keyframes differing on ``left`` (a rotating plane wave); on ``right`` no wave:
    dead = 'amp' (a = 0 and z = 0, ω ≠ 0) or 'omega' (ω = 0 and z = 1, a ≠ 0)."""
    out = []
    for frame, theta in ((0, 0.0), (8, np.deg2rad(70))):
        k = 7.0 * np.array([np.cos(theta), np.sin(theta), 0.0])
        phi = mesh.V @ k
        omega = mesh.d0 @ phi
        a = np.ones(mesh.n_vertices)
        z = np.exp(1j * phi)
        on_right = np.isin(mesh.E, right).all(axis=1)
        if dead == "amp":
            a[right], z[right] = 0.0, 0.0
        else:
            omega[on_right] = 0.0
            z[right] = 1.0
        out.append(Keyframe(frame, CWF(omega, a, z)))
    return out


@pytest.mark.parametrize("dead", ["amp", "omega"])
def test_an_island_without_a_wave_is_held_and_the_other_solved(dead):
    """Before: the direct solve stopped at "matrix ... is singular" (a = 0, z = 0 island)."""
    mesh, left, right = _two_patches()
    kfs = _keyframes(mesh, left, right, dead)
    lin = interpolate_keyframes(mesh, kfs, method="linear")
    seqs = [interpolate_keyframes(mesh, kfs, solver=s) for s in ("pcg", "direct")]
    for seq in seqs:
        # the island without a wave keeps the keyframes' linear blend (nothing moves it)
        assert np.array_equal(seq.z[:, right], lin.z[:, right])
        assert seq.stats["segments"][0]["held_vertices"] == right.size
        assert seq.stats["grad_norm"] < 1e-6
        assert np.abs(seq.z[1:-1, left] - lin.z[1:-1, left]).max() > 1e-2   # it did solve
    # the two solvers find the same minimum on the wrinkled island
    assert np.abs(seqs[0].z[:, left] - seqs[1].z[:, left]).max() <= 1e-5


def test_islands_all_with_a_wave_are_all_solved():
    mesh, left, right = _two_patches()
    kfs = _keyframes(mesh, left, np.arange(0), "amp")
    seq = interpolate_keyframes(mesh, kfs)
    assert "held_vertices" not in seq.stats["segments"][0]
    lin = interpolate_keyframes(mesh, kfs, method="linear")
    assert np.abs(seq.z[1:-1, right] - lin.z[1:-1, right]).max() > 1e-2


def test_a_singular_first_frame_block_is_a_solver_error():
    from core.errors import SolverError
    from core.interpolation.preconditioners import frame_ordering
    # 2×2 block pattern of two vertices, the second with an all-zero row and column
    indptr = np.array([0, 2, 4, 6, 8], dtype=np.int32)
    indices = np.array([0, 1, 0, 1, 2, 3, 2, 3], dtype=np.int32)
    data = np.array([2.0, 0.0, 0.0, 2.0, 0.0, 0.0, 0.0, 0.0])
    with pytest.raises(SolverError, match="first frame block is singular"):
        frame_ordering(data, indices, indptr)
    data[[4, 7]] = 1.0
    assert frame_ordering(data, indices, indptr).perm.size == 4
