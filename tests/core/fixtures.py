"""Tiny hand-checkable meshes with explicit dtypes, shared by the core tests."""
from pathlib import Path

import numpy as np

SHARED = Path(__file__).resolve().parents[2].parent / "shared"
DATA = SHARED / "data"
BUNNY = DATA / "bunny_localRotation"
HOLES = DATA / "boundary_bunny_holes"


def one_triangle():
    V = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
    F = np.array([[0, 1, 2]], dtype=np.int64)
    return V, F


def two_triangle_square():
    V = np.array([[0.0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]])
    F = np.array([[0, 1, 2], [0, 2, 3]], dtype=np.int64)
    return V, F


def tetrahedron():
    V = np.array([[1.0, 1, 1], [1, -1, -1], [-1, 1, -1], [-1, -1, 1]])
    F = np.array([[0, 1, 2], [0, 3, 1], [0, 2, 3], [1, 3, 2]], dtype=np.int64)
    return V, F


def flat_grid(n=8, size=1.0, jitter=0.0, seed=0):
    """(n+1)^2 vertices on [0,size]^2 (z = 0), 2n^2 triangles, optional interior jitter."""
    x = np.linspace(0.0, size, n + 1)
    X, Y = np.meshgrid(x, x, indexing="xy")
    V = np.stack([X.ravel(), Y.ravel(), np.zeros(X.size)], axis=1)
    if jitter:
        rng = np.random.default_rng(seed)
        inner = (V[:, 0] > 0) & (V[:, 0] < size) & (V[:, 1] > 0) & (V[:, 1] < size)
        V[inner, :2] += jitter * size / n * rng.uniform(-1, 1, (inner.sum(), 2))
    idx = np.arange((n + 1) ** 2).reshape(n + 1, n + 1)
    a, b = idx[:-1, :-1].ravel(), idx[:-1, 1:].ravel()
    c, d = idx[1:, 1:].ravel(), idx[1:, :-1].ravel()
    F = np.concatenate([np.stack([a, b, c], 1), np.stack([a, c, d], 1)]).astype(np.int64)
    return V, F


def disc(rings=6, seed=None):
    """Flat unit disc: centre + concentric rings with 6k vertices, Delaunay-like fan."""
    pts = [np.zeros(2)]
    for k in range(1, rings + 1):
        t = np.arange(6 * k) * 2 * np.pi / (6 * k)
        pts.extend(np.stack([np.cos(t), np.sin(t)], 1) * k / rings)
    P = np.array(pts)
    if seed is not None:
        rng = np.random.default_rng(seed)
        r = np.linalg.norm(P, axis=1)
        inner = (r > 0) & (r < 1 - 1e-9)
        P[inner] += 0.15 / rings * rng.uniform(-1, 1, (inner.sum(), 2))
    from scipy.spatial import Delaunay
    F = Delaunay(P).simplices.astype(np.int64)
    V = np.c_[P, np.zeros(len(P))]
    # make every face counter-clockwise about +z
    e1, e2 = V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]]
    flip = np.cross(e1, e2)[:, 2] < 0
    F[flip] = F[flip][:, [0, 2, 1]]
    return V, F


def cylinder(n_around=16, n_up=6, height=1.0, radius=0.5):
    """Open cylinder (two boundary loops), outward-facing."""
    t = np.arange(n_around) * 2 * np.pi / n_around
    h = np.linspace(0.0, height, n_up + 1)
    V = np.array([[radius * np.cos(a), radius * np.sin(a), z] for z in h for a in t])
    F = []
    for i in range(n_up):
        for j in range(n_around):
            a = i * n_around + j
            b = i * n_around + (j + 1) % n_around
            c, d = a + n_around, b + n_around
            F += [(a, b, d), (a, d, c)]
    return V, np.array(F, dtype=np.int64)


def icosphere(level=2):
    """Unit sphere by midpoint-subdividing an icosahedron ``level`` times."""
    p = (1 + 5 ** 0.5) / 2
    V = np.array([[-1, p, 0], [1, p, 0], [-1, -p, 0], [1, -p, 0], [0, -1, p], [0, 1, p],
                  [0, -1, -p], [0, 1, -p], [p, 0, -1], [p, 0, 1], [-p, 0, -1], [-p, 0, 1]],
                 dtype=np.float64)
    F = np.array([[0, 11, 5], [0, 5, 1], [0, 1, 7], [0, 7, 10], [0, 10, 11], [1, 5, 9],
                  [5, 11, 4], [11, 10, 2], [10, 7, 6], [7, 1, 8], [3, 9, 4], [3, 4, 2],
                  [3, 2, 6], [3, 6, 8], [3, 8, 9], [4, 9, 5], [2, 4, 11], [6, 2, 10],
                  [8, 6, 7], [9, 8, 1]], dtype=np.int64)
    for _ in range(level):
        E = np.sort(np.concatenate([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]]), axis=1)
        uE, inv = np.unique(E, axis=0, return_inverse=True)
        inv = inv.reshape(3, -1).T + len(V)
        V = np.vstack([V, 0.5 * (V[uE[:, 0]] + V[uE[:, 1]])])
        a, b, c = F.T
        ab, bc, ca = inv.T
        F = np.concatenate([np.stack(x, 1) for x in
                            ((a, ab, ca), (b, bc, ab), (c, ca, bc), (ab, bc, ca))])
    V /= np.linalg.norm(V, axis=1, keepdims=True)
    return V, F.astype(np.int64)


def bunny():
    """(V, F) of the example bunny (502 vertices)."""
    from core.io import read_obj
    return read_obj(BUNNY / "mesh.obj")
