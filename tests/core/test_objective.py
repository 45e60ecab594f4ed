"""Space-time objective (ALGORITHMS.md A §2.6–2.7): constants pinned on the bunny, derivatives
against finite differences, SPD projection of the unit blocks, the no-selection area quirk."""
import numpy as np
import pytest

from core.errors import CWFError
from core.geodesic import heat_geodesic_distance
from core.io import read_amp, read_data_json, read_obj, read_omega, read_zvals
from core.mesh import TriMesh
from core.cwf import unit_phase as _unit
from core.interpolation.hessian import unit_block_hessian
from core.interpolation.objective import SpaceTimeObjective
from core.interpolation.omega_interp import KeyframeTrack
from core.interpolation.preconditioners import FrameLayout
from core.interpolation.weights import kinetic_vertex_weights
from core.regions import labels_from_reference
from tests.core.fixtures import BUNNY, disc


@pytest.fixture(scope="module")
def bunny_problem():
    V, F = read_obj(BUNNY / "mesh.obj")
    mesh = TriMesh(V, F)
    w0 = read_omega(BUNNY / "omega.txt")
    z0 = read_zvals(BUNNY / "zvals.txt")
    w1 = read_omega(BUNNY / "refOmega" / "omega_50.txt")
    z1 = read_zvals(BUNNY / "optZvals" / "zvals_50.txt")
    track = KeyframeTrack(mesh, [0, 50], [w0, w1], [np.abs(z0), np.abs(z1)],
                          [_unit(z0), _unit(z1)])
    labels, _ = labels_from_reference(mesh, read_data_json(BUNNY / "data.json"))
    w = kinetic_vertex_weights(mesh, labels)
    obj = SpaceTimeObjective(mesh, track, labels=labels, vertex_weight=w)
    return mesh, track, labels, w, obj


def test_bunny_initial_guess_objective_pins_constants(bunny_problem):
    mesh, track, labels, w, obj = bunny_problem
    Z0 = track.linear_z()
    t = obj.terms(Z0)
    assert t["total"] == pytest.approx(1187.081704, abs=2e-6)
    assert t["kinetic"] == pytest.approx(1.18659, abs=1e-5)
    assert t["unit"] == pytest.approx(261.64491, abs=1e-5)
    assert t["knoppel"] == pytest.approx(924.25021, abs=1e-5)
    assert np.linalg.norm(obj.gradient(Z0)) == pytest.approx(35.7287, abs=1e-4)
    assert obj.g_ave[0] == pytest.approx(1597.50, abs=5e-3)
    assert obj.active.sum() == 64            # V_sel ∪ V_int


def test_bunny_kinetic_weight_counts(bunny_problem):
    """The heat-geodesic weights are pinned by their counts (A §2.7): 313 above 1e3, 134 at
    the 1e10 cap, 1 on the sources (the solve test checks their shape)."""
    mesh, track, labels, w, obj = bunny_problem
    assert np.count_nonzero(w > 1e3) == 313
    assert np.count_nonzero(w >= 1e10) == 134
    assert np.all(w[~labels.V_fix] == 1.0)


def test_weights_are_one_without_selection(bunny_problem):
    mesh = bunny_problem[0]
    assert np.array_equal(kinetic_vertex_weights(mesh, None), np.ones(mesh.n_vertices))


def test_heat_distance_on_flat_disc_is_radial():
    V, F = disc(rings=10)
    mesh = TriMesh(V, F)
    d = heat_geodesic_distance(mesh, np.array([0]))
    r = np.linalg.norm(V[:, :2], axis=1)
    inner = r < 0.8
    # shape matters, scale does not (A §2.7): d/max d ≈ r/max r away from the boundary
    assert np.corrcoef(d[inner], r[inner])[0, 1] > 0.995
    assert d[0] == pytest.approx(0.0)
    with pytest.raises(CWFError, match="sources: expected a non-empty vertex set"):
        heat_geodesic_distance(mesh, np.zeros(mesh.n_vertices, dtype=bool))


def _small_problem(seed=0, labels=None, K=6):
    V, F = disc(rings=3, seed=1)
    mesh = TriMesh(V, F)
    rng = np.random.default_rng(seed)
    v0, v1 = np.array([6.0, 1.0, 0]), np.array([-1.0, 5.0, 0])
    zs = [np.exp(1j * (V @ v0)), np.exp(1j * (V @ v1 + 0.3))]
    om = [mesh.d0 @ (V @ v0) + 0.1 * rng.standard_normal(mesh.n_edges),
          mesh.d0 @ (V @ v1)]
    amp = [1 + 0.2 * rng.random(mesh.n_vertices), np.ones(mesh.n_vertices)]
    track = KeyframeTrack(mesh, [0, K - 1], om, amp, zs)
    w = 1 + rng.random(mesh.n_vertices)
    return mesh, track, SpaceTimeObjective(mesh, track, vertex_weight=w, ratios=(30.0, 70.0))


def test_gradient_matches_finite_differences():
    mesh, track, obj = _small_problem()
    rng = np.random.default_rng(3)
    Z = track.linear_z() + 0.3 * (rng.standard_normal(obj.shape) + 1j * rng.standard_normal(obj.shape))
    Z[~obj.free] = obj.z_fixed[~obj.free]
    G = obj.gradient(Z)
    assert np.all(G[~obj.free] == 0)
    h = 1e-6
    for _ in range(3):
        dZ = rng.standard_normal(obj.shape) + 1j * rng.standard_normal(obj.shape)
        dZ[~obj.free] = 0
        fd = (obj.energy(Z + h * dZ) - obj.energy(Z - h * dZ)) / (2 * h)
        an = np.sum(G.real * dZ.real + G.imag * dZ.imag)
        assert fd == pytest.approx(an, rel=1e-7)


def test_hessian_matches_finite_differences_and_is_symmetric():
    mesh, track, obj = _small_problem(seed=1)
    rng = np.random.default_rng(4)
    Z = track.linear_z() + 0.3 * (rng.standard_normal(obj.shape) + 1j * rng.standard_normal(obj.shape))
    Z[~obj.free] = obj.z_fixed[~obj.free]
    hs = obj.hessian_structure()
    H = hs.matrix(Z, project=False)
    assert abs(H - H.T).max() == 0.0
    h = 1e-6
    dZ = rng.standard_normal(obj.shape) + 1j * rng.standard_normal(obj.shape)
    dZ[~obj.free] = 0
    fd = (hs.to_vector(obj.gradient(Z + h * dZ)) - hs.to_vector(obj.gradient(Z - h * dZ))) / (2 * h)
    assert np.abs(fd - H @ hs.to_vector(dZ)).max() <= 1e-7 * np.abs(fd).max()
    # restriction to a vertex subset = the principal submatrix of the full Hessian
    sub = np.arange(0, mesh.n_vertices, 3)
    hsub = obj.hessian_structure(sub)
    idx = (np.arange(hs.P)[:, None, None] * mesh.n_vertices + sub[None, :, None]) * 2 \
        + np.arange(2)[None, None, :]
    idx = idx.ravel()
    Hs = hsub.matrix(Z, project=False)
    assert abs(Hs - H[idx][:, idx]).max() <= 1e-12 * abs(H).max()
    # frame blocks are the diagonal blocks
    n2 = 2 * mesh.n_vertices
    for p, B in enumerate(FrameLayout(hs).blocks(H)):
        assert abs(B - H[p * n2:(p + 1) * n2, p * n2:(p + 1) * n2]).max() == 0.0


def test_unit_block_projection():
    rng = np.random.default_rng(0)
    z = rng.standard_normal(200) * 1.5 + 1j * rng.standard_normal(200) * 1.5
    z[0] = 0.0
    alpha = rng.random(200) + 0.1
    He = unit_block_hessian(z, alpha, project=False)
    Hp = unit_block_hessian(z, alpha, project=True)
    ev_e = np.linalg.eigvalsh(He)
    ev_p = np.linalg.eigvalsh(Hp)
    assert ev_p.min() >= -1e-12
    # eigenvalues: 2α(6|z|²−2) along z, 4α(|z|²−1) across; projection clamps at 0
    r2 = np.abs(z) ** 2
    expect = np.sort(np.stack([2 * alpha * (6 * r2 - 2), 4 * alpha * (r2 - 1)], 1), axis=1)
    assert np.allclose(ev_e, expect, rtol=1e-12, atol=1e-12)
    assert np.allclose(ev_p, np.maximum(expect, 0), rtol=1e-12, atol=1e-12)
    big = r2 > 1
    assert np.allclose(He[big], Hp[big], rtol=1e-12, atol=1e-12)


def test_g_ave_doubles_area_without_selection():
    mesh, track, obj = _small_problem()
    Av = mesh.vertex_areas
    t = track.local_t[:, None]
    from core.cwf import vertex_a_omega2
    f0 = vertex_a_omega2(mesh, track.amp[0], track.omega_com[0])
    f1 = vertex_a_omega2(mesh, track.amp[1], track.omega_com[1])
    f = (1 - t) * f0 + t * f1
    assert obj.g_ave[0] == pytest.approx(np.sum(f ** 2 * Av) / (f.shape[0] * 2 * Av.sum()),
                                         rel=1e-14)


def test_objective_errors():
    mesh, track, obj = _small_problem()
    with pytest.raises(CWFError, match=r"ratios\[0\] \(amp_ratio\): expected a number in "
                                       r"\(0, 1e\+12\], got 0.0"):
        SpaceTimeObjective(mesh, track, ratios=(0, 1))
    with pytest.raises(CWFError, match=r"ratios\[1\] \(knoppel_ratio\): .* got 1e\+308"):
        SpaceTimeObjective(mesh, track, ratios=(1000, 1e308))
    with pytest.raises(CWFError, match=r"ratios\[1\] \(knoppel_ratio\): .* got nan"):
        SpaceTimeObjective(mesh, track, ratios=(1000, float("nan")))
    with pytest.raises(CWFError, match="ratios: expected two numbers"):
        SpaceTimeObjective(mesh, track, ratios=(1000,))
    with pytest.raises(CWFError, match=r"vertex_weight: expected shape \(37,\), got \(3,\)"):
        SpaceTimeObjective(mesh, track, vertex_weight=np.ones(3))


def test_hessian_structure_is_immutable():
    """No attribute can be added or replaced after construction and its arrays are read-only;
    the frame-block view is a separate FrameLayout (the structure stays as built)."""
    mesh, track, obj = _small_problem()
    hs = obj.hessian_structure()
    with pytest.raises(AttributeError, match="HessianStructure is immutable"):
        hs.frame_fill = 1
    with pytest.raises(AttributeError, match="HessianStructure is immutable"):
        hs.var = np.arange(3)
    with pytest.raises(ValueError):
        hs.diag_const[0, 0] = 1.0
    before = set(vars(hs))
    H = hs.matrix(track.linear_z(), True)
    layout = FrameLayout(hs)
    fp = layout.pattern(H)
    assert set(vars(hs)) == before and fp.ordering.fill > 0
    assert all((B != b).nnz == 0 for B, b in zip(layout.blocks(H), [
        H[2 * hs.q * p:2 * hs.q * (p + 1), 2 * hs.q * p:2 * hs.q * (p + 1)]
        for p in range(hs.P)]))
