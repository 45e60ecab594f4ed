"""core.strain: per-face Cauchy–Green tensors, principal stretches and directions."""
import numpy as np
import pytest

from core.errors import CWFError, MeshError
from core.strain import face_strain, rest_frames

from .fixtures import cylinder, flat_grid, one_triangle


def _rotation(seed):
    q, _ = np.linalg.qr(np.random.default_rng(seed).standard_normal((3, 3)))
    return q * np.sign(np.linalg.det(q))


def test_one_triangle_compressed_along_x():
    V0, F = one_triangle()
    st = face_strain(V0, F, V0 * [0.9, 1.0, 1.0])
    np.testing.assert_allclose(st.stretch[0], [0.9, 1.0], atol=1e-15)
    np.testing.assert_allclose(np.abs(st.direction_min[0]), [1, 0, 0], atol=1e-15)
    np.testing.assert_allclose(np.abs(st.direction_max[0]), [0, 1, 0], atol=1e-15)
    assert st.compression[0] == pytest.approx(0.1, abs=1e-15)


def test_rigid_motion_gives_identity():
    V0, F = flat_grid(6, jitter=0.3)
    V0 = V0 @ _rotation(1).T                                     # a tilted rest plane
    V = V0 @ _rotation(2).T + [3.0, -1.0, 2.0]
    st = face_strain(V0, F, V)
    np.testing.assert_allclose(st.C, np.broadcast_to(np.eye(2), st.C.shape), atol=1e-13)
    np.testing.assert_allclose(st.stretch, 1.0, atol=1e-13)
    assert np.all(st.compression < 1e-13)


def test_affine_map_identity_and_eigen_pairs():
    """A planar map x ↦ A x has C = AᵀA on every face; C d = s² d for both directions."""
    V0, F = flat_grid(5, jitter=0.3)
    A = np.array([[0.8, 0.3, 0.0], [-0.1, 1.2, 0.0], [0.0, 0.0, 1.0]])
    st = face_strain(V0, F, V0 @ A.T)
    C3 = st.tensor3()
    np.testing.assert_allclose(C3[:, :2, :2], np.broadcast_to((A.T @ A)[:2, :2], (len(F), 2, 2)),
                               atol=1e-13)
    s_ref = np.sqrt(np.linalg.eigvalsh((A.T @ A)[:2, :2]))
    np.testing.assert_allclose(st.stretch, np.broadcast_to(s_ref, st.stretch.shape), atol=1e-13)
    for k, D in ((0, st.direction_min), (1, st.direction_max)):
        np.testing.assert_allclose(np.einsum("mab,mb->ma", C3, D),
                                   st.stretch[:, k:k + 1] ** 2 * D, atol=1e-13)
        np.testing.assert_allclose(np.linalg.norm(D, axis=1), 1.0, atol=1e-15)
    np.testing.assert_allclose(np.sum(st.direction_min * st.direction_max, 1), 0, atol=1e-15)


def test_directions_lie_in_rest_face_planes():
    V0, F = cylinder(12, 4)
    V = V0 * [1.0, 1.0, 0.8] + 0.05 * np.sin(3 * V0)
    st = face_strain(V0, F, V)
    e1, e2 = V0[F[:, 1]] - V0[F[:, 0]], V0[F[:, 2]] - V0[F[:, 0]]
    n = np.cross(e1, e2)
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    assert np.abs(np.sum(st.direction_min * n, 1)).max() < 1e-14
    assert np.abs(np.sum(st.direction_max * n, 1)).max() < 1e-14
    assert np.all(st.stretch[:, 0] <= st.stretch[:, 1])
    # stored frames reused give the same answer
    st2 = face_strain(V0, F, V, frames=rest_frames(V0, F))
    np.testing.assert_array_equal(st2.C, st.C)


def test_errors_name_argument_and_index():
    V0, F = flat_grid(2)
    with pytest.raises(CWFError, match=r"V: expected shape \(9, 3\), got \(8, 3\)"):
        face_strain(V0, F, V0[:8])
    V = V0.copy()
    V[4, 1] = np.nan
    with pytest.raises(CWFError, match="V: non-finite position at vertex 4"):
        face_strain(V0, F, V)
    Fd = F.copy()
    Fd[3] = [0, 1, 2]                                          # three collinear vertices
    with pytest.raises(MeshError, match=r"V0: rest triangle 3 is degenerate \(zero area\)"):
        rest_frames(V0, Fd)
