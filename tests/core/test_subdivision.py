"""CWF Loop subdivision (core.subdivision, core.loop_stencils; ALGORITHMS.md B.0–B.6)."""
import gzip

import igl
import numpy as np
import pytest
import scipy.sparse as sp
from scipy.spatial import cKDTree

from core.errors import CWFError, MeshError
from core.io import read_obj, read_omega, read_zvals
from core.loop_stencils import LevelTopology, boundary_coefficients, sec_edges
from core.mesh import TriMesh
from core.subdivision import Upsampler, upsample, vertex_normals
from tests.core.fixtures import (BUNNY, HOLES, bunny, cylinder, disc, flat_grid, one_triangle,
                                 two_triangle_square)


# ------------------------------------------------------------------ fixtures
def half_fan(k=7, radius=1.0):
    """Flat fan of k triangles around boundary vertex 0 (boundary vertices with 1..k faces)."""
    t = np.linspace(0.0, np.pi, k + 1)
    V = np.r_[[[0.0, 0.0, 0.0]], np.c_[np.cos(t), np.sin(t), np.zeros(k + 1)] * radius]
    F = np.array([[0, i, i + 1] for i in range(1, k + 1)], dtype=np.int64)
    return V, F


def ear_strip(n=6):
    """Flat strip of 2n triangles; its two end triangles have two boundary edges (ears)."""
    x = np.arange(n + 1, dtype=np.float64)
    V = np.r_[np.c_[x, np.zeros(n + 1), np.zeros(n + 1)],
              np.c_[x + 0.5, np.ones(n + 1) * 0.9, np.zeros(n + 1)]]
    F = []
    for i in range(n):
        a, b, c, d = i, i + 1, n + 1 + i, n + 2 + i
        F += [(a, b, c), (b, d, c)]
    return V, np.array(F, dtype=np.int64)


MESHES = {
    "bunny": bunny,
    "grid": lambda: flat_grid(6, jitter=0.3, seed=3),
    "disc": lambda: disc(4, seed=1),
    "cylinder": cylinder,
    "fan": half_fan,
    "ears": ear_strip,
}
FLAT = ["grid", "disc", "fan", "ears"]


def d0(E, n):
    ne = E.shape[0]
    return sp.csr_matrix((np.tile([-1.0, 1.0], ne), (np.repeat(np.arange(ne), 2), E.ravel())),
                         shape=(ne, n))


def _gz_obj(path):
    V, F = [], []
    for line in gzip.open(path, "rt"):
        if line.startswith("v "):
            V.append([float(t) for t in line.split()[1:4]])
        elif line.startswith("f "):
            F.append([int(t) - 1 for t in line.split()[1:4]])
    return np.array(V), np.array(F, dtype=np.int64)


def _gz_cvs(path):
    return np.array([float(ln.split(",")[0]) for ln in gzip.open(path, "rt") if ln.strip()])


# ------------------------------------------------------------------ numbering
def test_sec_edges_first_appearance_and_permutation():
    V, F = two_triangle_square()                  # faces (0,1,2), (0,2,3)
    E, FE, mc = sec_edges(F, 4)
    np.testing.assert_array_equal(E, [[0, 1], [1, 2], [0, 2], [2, 3], [0, 3]])
    np.testing.assert_array_equal(FE, [[0, 1, 2], [2, 3, 4]])
    m = TriMesh(V, F)
    np.testing.assert_array_equal(m.E[mc], E)      # pure permutation, no sign change


def test_one_triangle_hand_values():
    V, F = one_triangle()
    up = Upsampler(TriMesh(V, F), 1)
    # boundary even vertex: 3/4 x + 1/8 (two neighbours); (0,0) -> (1/8, 1/8)
    np.testing.assert_allclose(up.V[0], [0.125, 0.125, 0.0], atol=0)
    # boundary odd vertex on (0,1): midpoint
    np.testing.assert_allclose(up.V[3], [0.5, 0.0, 0.0], atol=0)
    np.testing.assert_array_equal(up.F, [[0, 3, 5], [1, 4, 3], [2, 5, 4], [3, 4, 5]])


@pytest.mark.parametrize("name", list(MESHES))
def test_fine_topology_consistent(name):
    up = Upsampler(TriMesh(*MESHES[name]()), 2)
    for T in up._T:
        a, b = T.F, np.roll(T.F, -1, axis=1)
        np.testing.assert_array_equal(np.sort(np.stack([a, b], 2), axis=2), T.E[T.FE])
        assert np.all(T.E[:, 0] < T.E[:, 1])
        assert np.unique(T.E, axis=0).shape[0] == T.ne
    TriMesh(up.V, up.F)                            # the fine mesh is a valid manifold


def test_edge_permutation_maps_to_trimesh_order():
    up = Upsampler(TriMesh(*disc(3, seed=2)), 2)
    for lev in range(3):
        fine = TriMesh(up.level_V[lev], up.level_F[lev])
        np.testing.assert_array_equal(fine.E, up.level_E[lev][up.edge_permutation(lev)])


# ------------------------------------------------------------------ operators
@pytest.mark.parametrize("fix", [False, True])
@pytest.mark.parametrize("name", list(MESHES))
def test_S1_d0_commutes_exactly(name, fix):
    up = Upsampler(TriMesh(*MESHES[name]()), 2, fix_boundary=fix)
    for lev in range(2):
        T, Tf = up._T[lev], up._T[lev + 1]
        err = abs(T.S1 @ d0(T.E, T.nv) - d0(Tf.E, Tf.nv) @ T.S0).max()
        assert err < 1e-15, (name, fix, lev, err)
        np.testing.assert_allclose(np.asarray(T.S0.sum(axis=1)).ravel(), 1.0, atol=1e-15)


def test_boundary_cases_all_reached_and_fix_rule():
    # every case (F, j) up to 8 faces: fixBnd leaves d and only removes the -1/8 at k = 0, F
    for F in range(1, 9):
        for j in range(F + 1):
            c, d = boundary_coefficients(F, j)
            cf, df = boundary_coefficients(F, j, True)
            np.testing.assert_array_equal(d, df)
            if 0 < j < F:
                np.testing.assert_allclose(cf - c, np.r_[1 / 8, np.zeros(F - 1), 1 / 8], atol=1e-17)
    c, d = boundary_coefficients(3, 2)                # B' is the mirror of B
    cb, db = boundary_coefficients(3, 1)
    np.testing.assert_allclose(c, cb[::-1])
    np.testing.assert_allclose(d, -db[::-1])


@pytest.mark.parametrize("fix", [False, True])
def test_fix_boundary_keeps_boundary_vertices_and_z(fix):
    V, F = disc(3, seed=4)
    m = TriMesh(V, F)
    rng = np.random.default_rng(0)
    z = rng.normal(size=m.n_vertices) + 1j * rng.normal(size=m.n_vertices)
    om = rng.normal(size=m.n_edges)
    r = Upsampler(m, 1, fix_boundary=fix)(om, None, z)
    b = m.boundary_vertices
    if fix:
        np.testing.assert_array_equal(r.V[:m.n_vertices][b], V[b])
        np.testing.assert_array_equal(r.z[:m.n_vertices][b], z[b])
    else:
        assert np.abs(r.V[:m.n_vertices][b] - V[b]).max() > 1e-3


# ------------------------------------------------------------------ plane waves
@pytest.mark.parametrize("fix", [False, True])
@pytest.mark.parametrize("name", FLAT)
def test_plane_wave_reproduced(name, fix, capsys):
    V, F = MESHES[name]()
    m = TriMesh(V, F)
    k = np.array([4.0, -3.0, 0.0])
    a = 0.7
    om = (V[m.E[:, 1]] - V[m.E[:, 0]]) @ k
    z = a * np.exp(1j * (V @ k))
    up = Upsampler(m, 3, fix_boundary=fix)
    res = up(om, None, z)
    zc, wc = z, om[up.mc_of_sec]
    errs = []
    for lev, (plan, geo, S1) in enumerate(zip(up._plans, up._geo, up.S1), 1):
        from core.zstep import zstep as _zstep
        zc, wc = _zstep(plan, geo, wc, zc), S1 @ wc
        X, E = up.level_V[lev], up.level_E[lev]
        ez = np.abs(zc - a * np.exp(1j * (X @ k))).max()
        ew = np.abs(wc - (X[E[:, 1]] - X[E[:, 0]]) @ k).max()
        errs.append((lev, ez, ew))
        assert ez < 1e-13 and ew < 1e-13, (name, fix, lev, ez, ew)
    np.testing.assert_array_equal(zc, res.z)
    with capsys.disabled():
        print(f"\nplane wave {name} fix={fix}: " +
              ", ".join(f"L{lev} |dz| {ez:.1e} |dw| {ew:.1e}" for lev, ez, ew in errs))


# ------------------------------------------------------------------ igl
def test_positions_equal_igl_loop():
    V, F = bunny()
    up = Upsampler(TriMesh(V, F), 2)
    V1, F1 = igl.loop(V, F, 1)
    np.testing.assert_allclose(up.level_V[1], V1, rtol=0, atol=1e-15)
    # igl 4f+2 is our centre face 4f+3; igl 4f+3 = (m1, v2, m2) is our 4f+2 = (v2, m2, m1)
    ours = up.level_F[1].reshape(-1, 4, 3)
    theirs = F1.reshape(-1, 4, 3)
    np.testing.assert_array_equal(ours[:, [0, 1]], theirs[:, [0, 1]])
    np.testing.assert_array_equal(ours[:, 3], theirs[:, 2])
    np.testing.assert_array_equal(ours[:, 2], theirs[:, 3][:, [1, 2, 0]])
    V2, _ = igl.loop(V, F, 2)
    dist, idx = cKDTree(V2).query(up.V)
    assert dist.max() < 1e-14
    assert np.unique(idx).size == V2.shape[0]


def test_normals_equal_igl():
    up = Upsampler(TriMesh(*bunny()), 1)
    np.testing.assert_allclose(up.N, igl.per_vertex_normals(up.V, up.F), atol=1e-14)
    np.testing.assert_allclose(vertex_normals(up.V, up.F), up.N, atol=0)


# ------------------------------------------------------------------ reference data
@pytest.fixture(scope="module")
def holes():
    V, F = read_obj(HOLES / "mesh.obj")
    return TriMesh(V, F), Upsampler(TriMesh(V, F), 2)


def test_holes_upmesh_equals_reference(holes):
    mesh, up = holes
    Vr, Fr = _gz_obj(HOLES / "render" / "upmesh.obj.gz")
    np.testing.assert_array_equal(up.F, Fr)
    assert np.abs(up.V - Vr).max() < 1e-13


@pytest.mark.parametrize("frame", [0, 1])
def test_holes_frames_equal_reference(holes, frame, capsys):
    mesh, up = holes
    om = read_omega(HOLES / "optOmega" / f"omega_{frame}.txt", mesh.n_edges)
    z = read_zvals(HOLES / "optZvals" / f"zvals_{frame}.txt", mesh.n_vertices)
    r = up(om, None, z)
    Vw, Fw = _gz_obj(HOLES / "render" / f"wrinkledMesh_{frame}.obj.gz")
    amp = _gz_cvs(HOLES / "render" / f"upAmp_{frame}.cvs.gz")
    ph = _gz_cvs(HOLES / "render" / f"upPhase{frame}.cvs.gz")
    np.testing.assert_array_equal(r.F, Fw)
    ew = np.abs(r.wrinkled(1.0) - Vw).max()
    ea = np.abs(r.amp - amp).max()
    ep = np.abs(np.angle(np.exp(1j * (r.phase - ph)))).max()
    with capsys.disabled():
        print(f"\nholes frame {frame}: wrinkled {ew:.1e}, |z'| {ea:.1e} "
              f"(max {amp.max():.3f}), arg z' {ep:.1e}")
    assert ew < 1e-13
    assert ea < 1e-15
    assert ep < 1e-12


def test_bunny_example_upsamples_finite_and_bounded():
    m = TriMesh(*bunny())
    om = read_omega(BUNNY / "optOmega" / "omega_0.txt", m.n_edges)
    z = read_zvals(BUNNY / "optZvals" / "zvals_0.txt", m.n_vertices)
    r = upsample(m, om, None, z, 2)
    for a in (r.V, r.z, r.omega, r.N, r.wrinkled(1.0)):
        assert np.all(np.isfinite(a))
    # z' is a convex combination of unit-phase multiples of z: |z'| <= max |z|
    assert r.amp.max() <= np.abs(z).max() * (1 + 1e-12)
    assert r.z.shape == (r.V.shape[0],) and r.omega.shape == (r.E.shape[0],)
    np.testing.assert_allclose(r.amp_loop.max(), 0.01, rtol=1e-12)  # S0² |z|, |z| = 0.01
    assert np.median(r.amp / r.amp_loop) > 0.9


# ------------------------------------------------------------------ API paths
def _random_frame(m, seed):
    rng = np.random.default_rng(seed)
    return (rng.normal(size=m.n_edges),
            rng.normal(size=m.n_vertices) + 1j * rng.normal(size=m.n_vertices))


def test_stateful_equals_one_off_and_reuse():
    m = TriMesh(*disc(4, seed=7))
    up = Upsampler(m, 2)
    f0, f1 = _random_frame(m, 0), _random_frame(m, 1)
    a0, a1 = up(f0[0], None, f0[1]), up(f1[0], None, f1[1])
    b0 = upsample(m, f0[0], None, f0[1], 2)
    b1 = Upsampler(m, 2)(f1[0], None, f1[1])
    for a, b in ((a0, b0), (a1, b1)):
        for name in ("V", "F", "E", "omega", "z", "amp", "N"):
            np.testing.assert_array_equal(getattr(a, name), getattr(b, name))
    assert np.abs(a0.z - a1.z).max() > 1e-3


def test_with_positions_equals_fresh():
    V, F = cylinder()
    m = TriMesh(V, F)
    up = Upsampler(m, 2)
    Vd = V * np.array([1.2, 0.8, 1.1]) + 0.05 * np.sin(3 * V[:, [2, 0, 1]])
    om, z = _random_frame(m, 3)
    a = up.with_positions(Vd)(om, None, z)
    b = Upsampler(TriMesh(Vd, F), 2)(om, None, z)
    for name in ("V", "F", "omega", "z", "N"):
        np.testing.assert_allclose(getattr(a, name), getattr(b, name), rtol=0, atol=1e-14)
    assert up.with_positions(Vd)._plans is up._plans        # topology shared
    np.testing.assert_allclose(up.fine_positions(Vd), b.V, rtol=0, atol=1e-15)
    np.testing.assert_allclose(up.fine_normals(b.V), b.N, rtol=0, atol=1e-15)
    assert not a.F.flags.writeable and not a.V.flags.writeable


def test_amp_argument_renormalises_z():
    m = TriMesh(*flat_grid(4))
    om, z = _random_frame(m, 5)
    amp = np.linspace(0.0, 2.0, m.n_vertices)
    zt = z / np.abs(z)
    a = upsample(m, om, amp, 3.0 * z, 1)                    # any modulus is replaced by amp
    b = upsample(m, om, None, amp * zt, 1)
    np.testing.assert_allclose(a.z, b.z, rtol=0, atol=1e-15)


def test_levels_zero_is_identity():
    m = TriMesh(*disc(2))
    om, z = _random_frame(m, 6)
    r = Upsampler(m, 0)(om, None, z)
    np.testing.assert_array_equal(r.V, m.V)
    np.testing.assert_array_equal(r.F, m.F)
    np.testing.assert_array_equal(r.E, m.E)
    np.testing.assert_array_equal(r.omega, om)
    np.testing.assert_array_equal(r.z, z)


def test_wrinkled_formula():
    m = TriMesh(*bunny())
    om, z = _random_frame(m, 8)
    r = upsample(m, om, None, 0.01 * z, 1)
    np.testing.assert_allclose(r.wrinkled(2.5), r.V + 2.5 * r.z.real[:, None] * r.N, atol=0)
    np.testing.assert_allclose(np.linalg.norm(r.N, axis=1), 1.0, atol=1e-15)


# ------------------------------------------------------------------ errors
def test_error_messages():
    m = TriMesh(*bunny())
    up = Upsampler(m, 1)
    om, z = _random_frame(m, 9)
    ne, nv = m.n_edges, m.n_vertices
    with pytest.raises(CWFError, match=rf"omega: expected shape \({ne},\), got \({ne - 3},\)"):
        up(om[:-3], None, z)
    with pytest.raises(CWFError, match=rf"z: expected shape \({nv},\), got \(2, {nv}\)"):
        up(om, None, np.stack([z, z]))
    bad = om.copy()
    bad[17] = np.nan
    with pytest.raises(CWFError, match="omega: non-finite value at index 17"):
        up(bad, None, z)
    zb = z.copy()
    zb[4] = np.inf
    with pytest.raises(CWFError, match="z: non-finite value at index 4"):
        up(om, None, zb)
    amp = np.ones(nv)
    amp[2] = -1
    with pytest.raises(CWFError, match="amp: negative amplitude at vertex 2"):
        up(om, amp, z)
    with pytest.raises(CWFError, match=r"amp: expected shape"):
        up(om, np.ones(3), z)
    with pytest.raises(CWFError, match=r"levels: expected an integer >= 0, got -1"):
        Upsampler(m, -1)
    with pytest.raises(CWFError, match=r"levels: expected an integer >= 0, got 1.5"):
        Upsampler(m, 1.5)
    with pytest.raises(CWFError, match="mesh: expected a TriMesh"):
        Upsampler((m.V, m.F), 1)
    with pytest.raises(CWFError, match=r"vertices: expected shape \(502, 3\)"):
        up.with_positions(m.V[:-1])
    Vn = m.V.copy()
    Vn[7, 1] = np.nan
    with pytest.raises(CWFError, match="vertices: non-finite position at vertex 7"):
        up.with_positions(Vn)


def test_level_topology_rejects_bowtie():
    # two triangles sharing only vertex 0 (validated TriMesh rejects this already)
    F = np.array([[0, 1, 2], [0, 3, 4]])
    E, FE, _ = sec_edges(F, 5)
    with pytest.raises(MeshError, match="non-manifold vertex 0"):
        LevelTopology(F, E, FE, 5).ring


def test_interior_valence_two_rejected():
    # a doubly covered triangle is a valid closed TriMesh, but Loop needs valence >= 3
    V = np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0]])
    m = TriMesh(V, np.array([[0, 1, 2], [0, 2, 1]]))
    with pytest.raises(MeshError, match="interior vertex 0 is in only 2 faces"):
        Upsampler(m, 1)


def test_boundary_table_values():
    # B.3 table, written out: D (F=5, j=1), D' (F=5, j=4), E (F=5, j=2), G (F=6, j=3)
    c, d = boundary_coefficients(5, 1)
    np.testing.assert_allclose(c, [5 / 96, 5 / 16, 3 / 32, 1 / 24, 0, -1 / 8])
    np.testing.assert_allclose(d, [5 / 96, -1 / 96, -1 / 24, 0, 0])
    c, d = boundary_coefficients(5, 4)
    np.testing.assert_allclose(c, [-1 / 8, 0, 1 / 24, 3 / 32, 5 / 16, 5 / 96])
    np.testing.assert_allclose(d, [0, 0, 1 / 24, 1 / 96, -5 / 96])
    c, d = boundary_coefficients(5, 2)
    np.testing.assert_allclose(c, [-3 / 32, 1 / 8, 5 / 16, 1 / 8, 1 / 32, -1 / 8])
    c, d = boundary_coefficients(6, 3)
    np.testing.assert_allclose(c, [-1 / 8, 1 / 32, 1 / 8, 5 / 16, 1 / 8, 1 / 32, -1 / 8])
    np.testing.assert_allclose(d, [0, 1 / 32, 1 / 32, -1 / 32, -1 / 32, 0])
    c, d = boundary_coefficients(2, 1, True)             # A with fixBnd
    np.testing.assert_allclose(c, [17 / 96, 13 / 48, 17 / 96])
    c, _ = boundary_coefficients(4, 0)                   # boundary edge
    np.testing.assert_allclose(c, [3 / 8, 0, 0, 0, -1 / 8])
    c, _ = boundary_coefficients(4, 4, True)
    np.testing.assert_allclose(c, [0, 0, 0, 0, 1 / 2])


# ------------------------------------------------------------------ precision="single"
def test_single_precision_close_to_double_bunny():
    """float32 trig/sums: |Δz'| ≤ 1e-6 max|z'| after 3 levels; ω' is the same float64 chain."""
    m = TriMesh(*bunny())
    om = read_omega(BUNNY / "optOmega" / "omega_0.txt", m.n_edges)
    z = read_zvals(BUNNY / "optZvals" / "zvals_0.txt", m.n_vertices)
    up = Upsampler(m, 3)
    a, b = up(om, None, z), up(om, None, z, precision="single")
    assert b.z.dtype == np.complex128 and b.amp.dtype == np.float64
    err = np.abs(a.z - b.z).max() / np.abs(a.z).max()
    assert err <= 1e-6
    assert err > 0                                           # really a different arithmetic
    np.testing.assert_array_equal(a.omega, b.omega)
    np.testing.assert_allclose(b.amp, a.amp, rtol=0, atol=1e-6 * a.amp.max())
    for name in ("V", "F", "E", "N"):
        assert getattr(b, name) is getattr(a, name)
    # the double path is unchanged by having run the single one (no shared state)
    np.testing.assert_array_equal(up(om, None, z).z, a.z)


@pytest.mark.parametrize("fix", [False, True])
def test_single_precision_boundary_and_random_frames(fix):
    """Boundary rules (both fixBnd variants) and O(1) random ω per edge, z of varying modulus."""
    m = TriMesh(*disc(4, seed=2))
    up = Upsampler(m, 3, fix_boundary=fix)
    for seed in (0, 1):
        om, z = _random_frame(m, seed)
        a, b = up(om, None, z), up(om, None, z, precision="single")
        assert np.abs(a.z - b.z).max() <= 1e-6 * np.abs(a.z).max()


def test_single_precision_levels_zero_and_bad_value():
    m = TriMesh(*disc(2))
    om, z = _random_frame(m, 4)
    r = Upsampler(m, 0)(om, None, z, precision="single")
    np.testing.assert_array_equal(r.z, z)
    with pytest.raises(CWFError, match=r"precision: expected 'double' or 'single', got 'half'"):
        Upsampler(m, 1)(om, None, z, precision="half")


def test_fine_omega_is_the_S1_chain():
    """ω' (made on first access) is exactly S1_L ⋯ S1_1 ω_sec, for both precisions."""
    m = TriMesh(*disc(3, seed=5))
    up = Upsampler(m, 3)
    om, z = _random_frame(m, 6)
    w = om[up.mc_of_sec]
    for S1 in up.S1:
        w = S1 @ w
    for prec in ("double", "single"):
        r = up(om, None, z, precision=prec)
        np.testing.assert_array_equal(r.omega, w)
        assert r.omega is r.omega and r.omega.shape == (r.E.shape[0],)


def test_single_precision_after_with_positions_uses_new_geometry():
    """float32 geometry copies are per-geometry (a deformed copy does not reuse stale ones)."""
    V, F = cylinder()
    m = TriMesh(V, F)
    up = Upsampler(m, 2)
    om, z = _random_frame(m, 8)
    up(om, None, z, precision="single")                     # makes the float32 copies
    Vd = V * np.array([1.3, 0.7, 1.0])
    a = up.with_positions(Vd)(om, None, z, precision="single")
    b = Upsampler(TriMesh(Vd, F), 2)(om, None, z)
    assert np.abs(a.z - b.z).max() <= 1e-6 * np.abs(b.z).max()
