"""The fold-over limiter and the collider limit (core.foldover) on Loop surfaces: a deep
concave crease that flips without the limiter has 0 flipped triangles after it, limited
locally and smoothly; where nothing flips the heights are returned bit for bit."""
import numpy as np
import pytest

from core.errors import CWFError
from core.foldover import (FoldoverLimiter, flipped_faces, limit_heights, limit_inward)
from core.mesh import TriMesh
from core.subdivision import Upsampler
from tests.core.fixtures import bunny, flat_grid


def _crease(levels=2, slope=1.7):
    """A V-shaped sheet (a concave crease along x = 0, ~60° opening), Loop-subdivided."""
    V, F = flat_grid(8, size=2.0)
    V = V - [1.0, 1.0, 0.0]
    V[:, 2] = np.abs(V[:, 0]) * slope
    up = Upsampler(TriMesh(V, F), levels)
    return np.asarray(up.V), np.asarray(up.F), np.asarray(up.N)


@pytest.fixture(scope="module")
def crease():
    return _crease()


def _waves(X, amp=0.12, offset=0.15, wavelength=0.25):
    return amp * np.cos(2 * np.pi * X[:, 1] / wavelength) + offset


def test_a_deep_crease_flips_without_the_limiter_and_not_with_it(crease):
    X, F, N = crease
    h = _waves(X)
    assert flipped_faces(X, F, N, h).sum() > 50
    hl, info = limit_heights(X, F, N, h)
    assert flipped_faces(X, F, N, hl).sum() == 0
    assert info.flipped_before > 50 and info.flipped_after == 0 and info.regions == 1
    # locally: only near the crease, and never more than the input
    c = hl / h
    assert np.all(c <= 1.0) and np.all(c >= 0.0)
    far = np.abs(X[:, 0]) > 0.5
    assert np.array_equal(hl[far], h[far])
    assert info.limited_vertices < 0.5 * X.shape[0]
    # not much more than needed: the uniform factor that fixes the crease is ~0.3
    assert info.min_factor > 0.2
    # smoothly: neighbouring factors differ by at most 1/(spread + 1) = 0.2
    E = TriMesh(X, F).E
    assert np.abs(c[E[:, 0]] - c[E[:, 1]]).max() <= 0.2 + 1e-12
    # deterministic
    h2, _ = limit_heights(X, F, N, h)
    assert np.array_equal(hl, h2)


def test_nothing_flips_returns_the_heights_bit_for_bit(crease):
    X, F, N = crease
    h = _waves(X, amp=0.004, offset=0.0)
    assert flipped_faces(X, F, N, h).sum() == 0
    hl, info = limit_heights(X, F, N, h)
    assert hl is h and info.flipped_before == 0 and info.limited_vertices == 0
    h32 = h.astype(np.float32)
    assert limit_heights(X, F, N, h32)[0] is h32


def test_the_bunny_at_its_wrinkle_scale_does_not_move():
    V, F = bunny()
    mesh = TriMesh(V, F)
    up = Upsampler(mesh, 1)
    X, Ff, N = np.asarray(up.V), np.asarray(up.F), np.asarray(up.N)
    h = 0.005 * mesh.mean_edge_length * np.cos(40 * X[:, 0] / np.ptp(X[:, 0]))
    assert limit_heights(X, Ff, N, h)[0] is h


def test_a_steep_step_on_a_flat_sheet_counts_as_flipped():
    V, F = flat_grid(10)
    N = np.tile([0.0, 0.0, 1.0], (V.shape[0], 1))
    h = np.where(V[:, 0] > 0.5, 3.0, 0.0)           # edge-on triangles at the step
    assert flipped_faces(V, F, N, h).sum() > 0
    hl, info = limit_heights(V, F, N, h)
    assert flipped_faces(V, F, N, hl).sum() == 0 and info.flipped_after == 0


def test_many_rounds_end_with_no_flip_even_for_absurd_heights(crease):
    X, F, N = crease
    rng = np.random.default_rng(0)
    h = rng.normal(scale=5.0, size=X.shape[0])
    hl, info = limit_heights(X, F, N, h)
    assert flipped_faces(X, F, N, hl).sum() == 0 and info.flipped_after == 0


def test_limiter_checks_shapes(crease):
    X, F, N = crease
    with pytest.raises(CWFError, match="h: expected shape"):
        limit_heights(X, F, N, np.zeros(3))
    with pytest.raises(CWFError, match="N: expected shape"):
        limit_heights(X, F, N[:5], np.zeros(X.shape[0]))


def _sheet_over_plane():
    V, F = flat_grid(12)
    N = np.tile([0.0, 0.0, 1.0], (V.shape[0], 1))
    h = -0.08 * np.sin(2 * np.pi * V[:, 0] / 0.3) ** 2 + 0.02
    return V, F, N, h


def test_limit_inward_keeps_the_wrinkles_outside_a_collider():
    V, F, N, h = _sheet_over_plane()
    lim = FoldoverLimiter(F, V.shape[0])

    def sdf(Y):                                    # the plane z = −0.03, outside above
        return Y[:, 2] + 0.03
    hl, info = limit_inward(V, N, h, sdf=sdf, limiter=lim)
    assert (V + hl[:, None] * N)[:, 2].min() >= -0.03 - 1e-3
    assert info.limited_vertices > 0 and info.regions > 0
    assert np.all(hl * h >= 0) and np.all(np.abs(hl) <= np.abs(h))      # c in [0, 1]
    # the same collider given as surface samples with normals
    g = np.linspace(-0.5, 1.5, 41)
    P = np.array([[x, y, -0.03] for x in g for y in g])
    hp, infop = limit_inward(V, N, h, P, normals=np.tile([0, 0, 1.0], (P.shape[0], 1)))
    assert (V + hp[:, None] * N)[:, 2].min() >= -0.03 - 1e-3
    # a collider out of reach changes nothing, bit for bit
    same, i0 = limit_inward(V, N, h, sdf=lambda Y: Y[:, 2] + 1.0)
    assert same is h and i0.limited_vertices == 0
    with pytest.raises(CWFError, match="collider"):
        limit_inward(V, N, h)
