"""Region edits (ALGORITHMS.md A §3.3–3.6, paper §6.2)."""
import numpy as np
import pytest

from core.cwf import CWF, corner_vectors, validate_cwf
from core.edit import RegionEdit, VertexOps, edit_keyframe, edited_omega_amp
from core.edit_reference import edit_from_reference
from core.errors import CWFError
from core.io import load_reference, read_amp, read_omega, read_zvals
from core.mesh import TriMesh
from core.regions import labels_from_regions, region_from_seed, region_from_weights
from tests.core.fixtures import BUNNY, disc, flat_grid, icosphere


@pytest.fixture(scope="module")
def bunny_ref():
    ref = load_reference(BUNNY / "data.json")
    return TriMesh(ref.V, ref.F), ref


@pytest.fixture(scope="module")
def grid():
    return TriMesh(*flat_grid(50, 1.0, jitter=0.2))


def plane_wave(mesh, k):
    dx = mesh.V[mesh.E[:, 1]] - mesh.V[mesh.E[:, 0]]
    return dx @ k, np.exp(1j * mesh.V @ k)


def disc_weights(mesh, radius):
    return (np.linalg.norm(mesh.V[:, :2] - 0.5, axis=1) < radius).astype(float)


def literal_corner_loop(mesh, omega0, amp0, ops):
    """A §3.3 transcribed loop by loop (the oracle for the vectorised version)."""
    e0, e1, r0, r1, s0, s1 = mesh.corner_frames()
    d = np.where(mesh.boundary_edges, 1.0, 2.0)
    U = corner_vectors(mesh, omega0)
    om = np.zeros(mesh.n_edges)
    a = amp0.copy()
    visited = np.zeros(mesh.n_vertices, bool)
    for f in range(mesh.n_faces):
        n = mesh.face_normals[f]
        for c in range(3):
            v = mesh.F[f, c]
            if not ops.coupled[v] and not visited[v]:
                a[v] = ops.amp_scale[v] * amp0[v]
            if not ops.edited[v]:
                a[v] = amp0[v]
                om[e0[f, c]] = omega0[e0[f, c]]
                om[e1[f, c]] = omega0[e1[f, c]]
            else:
                u = U[f, c]
                t = ops.angle[v]
                u = (u * np.cos(t) + np.cross(n, u) * np.sin(t)
                     + n * np.dot(n, u) * (1 - np.cos(t)))
                u = ops.freq_scale[v] * u
                if ops.coupled[v] and not visited[v]:
                    a[v] = a[v] * ops.amp_scale[v] / ops.freq_scale[v]
                om[e0[f, c]] += s0[f, c] * np.dot(u, r0[f, c]) / (2 * d[e0[f, c]])
                om[e1[f, c]] += s1[f, c] * np.dot(u, r1[f, c]) / (2 * d[e1[f, c]])
            visited[v] = True
    return om, a


@pytest.mark.parametrize("which", ["bunny", "disc"])
def test_vectorised_corner_loop_equals_literal_loop(bunny_ref, which):
    rng = np.random.default_rng(3)
    if which == "bunny":
        mesh, ref = bunny_ref
        omega0, amp0 = ref.omega0, ref.amp0
    else:                                                   # boundary: d_e = 1 edges
        mesh = TriMesh(*disc(5, seed=1))
        omega0 = rng.uniform(-1, 1, mesh.n_edges)
        amp0 = rng.uniform(0.1, 1, mesh.n_vertices)
    n = mesh.n_vertices
    ops = VertexOps(rng.random(n) < 0.5, rng.uniform(-3, 3, n), rng.uniform(0.5, 2, n),
                    rng.uniform(0, 2, n), rng.random(n) < 0.3)
    om, a = edited_omega_amp(mesh, omega0, amp0, ops)
    om_ref, a_ref = literal_corner_loop(mesh, omega0, amp0, ops)
    # the order semantics are O(1) effects; what remains is rounding of the dot products
    np.testing.assert_allclose(om, om_ref, rtol=0, atol=1e-13)
    np.testing.assert_allclose(a, a_ref, rtol=1e-15, atol=0)


def test_bunny_frame50_reproduced(bunny_ref):
    mesh, ref = bunny_ref
    om, amp, z = edit_from_reference(mesh, ref.omega0, ref.z0, ref.config)
    ro = read_omega(BUNNY / "refOmega" / "omega_50.txt")
    ra = read_amp(BUNNY / "refAmp" / "amp_50.txt")
    rz = read_zvals(BUNNY / "optZvals" / "zvals_50.txt")
    assert np.abs(om - ro).max() < 1e-6                      # measured 8.65e-8
    assert np.abs(amp - ra).max() < 1e-9                     # measured 1.68e-11
    assert np.abs(z - rz).max() < 1e-8                       # measured 5.9e-10
    assert np.abs(np.angle(z * np.conj(rz))).max() < 1e-6    # measured 1.5e-7 rad
    np.testing.assert_allclose(np.abs(z), amp, rtol=1e-12)   # a¹ = |z¹|
    # the general API gives the same keyframe
    c = CWF.from_full_z(mesh, ref.omega0, ref.z0)
    kf = edit_keyframe(mesh, c.omega, c.amp, c.z,
                       RegionEdit(region_from_seed(mesh, 532, 7, 3), rotate_deg=90))
    assert np.abs(kf.omega - om).max() < 1e-12
    assert np.abs(kf.amp * kf.z - z).max() < 1e-12


def test_rotate_plane_wave_90_in_region(grid):
    k = np.array([40.0, 0, 0])
    omega, z = plane_wave(grid, k)
    amp = np.full(grid.n_vertices, 0.1)
    w = disc_weights(grid, 0.3)
    kf = edit_keyframe(grid, omega, amp, z, RegionEdit(w, rotate_deg=90, interface_width=3))
    L = labels_from_regions(grid, [region_from_weights(grid, w, interface_width=3)])
    kr = np.array([0.0, 40.0, 0])
    omega_r, z_r = plane_wave(grid, kr)
    # inside: ω is the rotated plane wave's
    assert np.abs(kf.omega - omega_r)[L.E_sel].max() < 1e-12
    # outside: bit for bit unchanged
    assert np.array_equal(kf.omega[L.E_fix], omega[L.E_fix])
    assert np.array_equal(kf.z[L.V_fix], z[L.V_fix])
    assert np.array_equal(kf.amp[L.V_fix], amp[L.V_fix])
    assert np.all(kf.amp[L.V_sel] == 0.1)                   # m = 1 keeps the amplitude
    assert np.all(kf.amp[L.V_int] <= 0.1)                   # blend: curl term lowers it
    # deep inside z is the rotated wave up to a constant phase (measured 0.068 rad)
    deep = np.linalg.norm(grid.V[:, :2] - 0.5, axis=1) < 0.15
    d = kf.z[deep] * np.conj(z_r[deep])
    d *= np.conj(d.mean()) / abs(d.mean())
    assert np.abs(np.angle(d)).max() < 0.1
    np.testing.assert_allclose(np.abs(kf.z), 1.0, rtol=1e-14)


def _measured_wavenumber(mesh, z, edges, axis=0):
    dx = mesh.V[mesh.E[:, 1]] - mesh.V[mesh.E[:, 0]]
    sel = edges & (np.abs(dx[:, axis]) > 0.5 * mesh.mean_edge_length)
    E = mesh.E[sel]
    return np.median(np.angle(z[E[:, 1]] * np.conj(z[E[:, 0]])) / dx[sel, axis])


def test_frequency_scale_two_halves_wavelength(grid):
    k = np.array([25.0, 0, 0])
    omega, z = plane_wave(grid, k)
    amp = np.full(grid.n_vertices, 0.1)
    everywhere = np.ones(grid.n_edges, bool)
    kf = edit_keyframe(grid, omega, amp, z, RegionEdit(None, freq_scale=2))
    lam0 = 2 * np.pi / _measured_wavenumber(grid, z, everywhere)
    lam1 = 2 * np.pi / _measured_wavenumber(grid, kf.z, everywhere)
    assert abs(lam1 / lam0 - 0.5) < 1e-9                     # global: exact
    np.testing.assert_allclose(kf.omega, 2 * omega, rtol=1e-12, atol=1e-14)
    # coupled: a ← a / 2
    kc = edit_keyframe(grid, omega, amp, z, RegionEdit(None, freq_scale=2, coupled=True))
    np.testing.assert_allclose(kc.amp, 0.05, rtol=1e-15)
    # local, region spanning ~6 wavelengths: measured in its core (0.17 % here)
    w = disc_weights(grid, 0.4)
    kl = edit_keyframe(grid, omega, amp, z, RegionEdit(w, freq_scale=2, amp_scale=1.5))
    mid = 0.5 * (grid.V[grid.E[:, 0]] + grid.V[grid.E[:, 1]])
    core = np.linalg.norm(mid[:, :2] - 0.5, axis=1) < 0.25
    lam_l = 2 * np.pi / _measured_wavenumber(grid, kl.z, core)
    assert abs(lam_l / lam0 - 0.5) < 0.02 * 0.5
    L = labels_from_regions(grid, [region_from_weights(grid, w)])
    np.testing.assert_allclose(kl.amp[L.V_sel], 0.15, rtol=1e-15)
    np.testing.assert_allclose(kl.omega[L.E_sel], 2 * omega[L.E_sel], rtol=1e-12, atol=1e-14)


@pytest.mark.parametrize("which", ["grid", "sphere"])
def test_edits_compose(which):
    if which == "grid":
        mesh = TriMesh(*flat_grid(40, 1.0, jitter=0.2))
        phi = 30 * mesh.V[:, 0] + 10 * mesh.V[:, 0] * mesh.V[:, 1] + 5 * mesh.V[:, 1] ** 2
        w = disc_weights(mesh, 0.3)
    else:
        mesh = TriMesh(*icosphere(4))
        phi = 12 * mesh.V[:, 2]
        w = (mesh.V[:, 0] > 0.3).astype(float)
    omega = phi[mesh.E[:, 1]] - phi[mesh.E[:, 0]]
    amp = np.full(mesh.n_vertices, 0.1)
    z = np.exp(1j * phi)
    r = region_from_weights(mesh, w)
    L = labels_from_regions(mesh, [r])
    a = edit_keyframe(mesh, omega, amp, z, RegionEdit(r, rotate_deg=30))
    b = edit_keyframe(mesh, a.omega, a.amp, a.z, RegionEdit(r, rotate_deg=30))
    c = edit_keyframe(mesh, omega, amp, z, RegionEdit(r, rotate_deg=60))
    # edges whose two faces are selected: their corner vectors see only edited edges
    EF = mesh.edge_faces
    inner = (EF >= 0).all(1) & L.selected_faces[np.maximum(EF, 0)].all(1)
    scale = np.abs(c.omega[inner]).max()
    assert np.abs(b.omega - c.omega)[inner].max() < 2e-3 * scale   # grid 8e-4, sphere 2e-4
    assert np.array_equal(b.omega[L.E_fix], c.omega[L.E_fix])
    # a plane wave composes exactly
    mesh = TriMesh(*flat_grid(20, 1.0, jitter=0.2))
    omega, z = plane_wave(mesh, np.array([20.0, 5.0, 0]))
    r = region_from_weights(mesh, disc_weights(mesh, 0.3))
    L = labels_from_regions(mesh, [r])
    a = edit_keyframe(mesh, omega, amp[:mesh.n_vertices], z, RegionEdit(r, rotate_deg=30))
    b = edit_keyframe(mesh, a.omega, a.amp, a.z, RegionEdit(r, rotate_deg=30))
    c = edit_keyframe(mesh, omega, amp[:mesh.n_vertices], z, RegionEdit(r, rotate_deg=60))
    inner = (mesh.edge_faces >= 0).all(1) & L.selected_faces[np.maximum(mesh.edge_faces, 0)].all(1)
    assert np.abs(b.omega - c.omega)[inner].max() < 1e-12


def test_result_is_valid_keyframe(bunny_ref):
    mesh, ref = bunny_ref
    c = CWF.from_full_z(mesh, ref.omega0, ref.z0)
    kf = edit_keyframe(mesh, c.omega, c.amp, c.z, [
        RegionEdit(region_from_seed(mesh, 532, 4, 2), rotate_deg=45, amp_scale=2),
        RegionEdit(region_from_seed(mesh, 10, 2, 2), freq_scale=1.5, coupled=True)])
    om, amp, z = validate_cwf(mesh, kf.omega, kf.amp, kf.z)
    assert np.all(amp >= 0)
    np.testing.assert_allclose(np.abs(z), 1.0, rtol=1e-12)


def test_edit_errors(grid):
    k = np.array([10.0, 0, 0])
    omega, z = plane_wave(grid, k)
    amp = np.full(grid.n_vertices, 0.1)
    w = disc_weights(grid, 0.3)
    with pytest.raises(CWFError, match=r"regions\[0\]: freq_scale: expected > 0, got 0"):
        edit_keyframe(grid, omega, amp, z, RegionEdit(w, freq_scale=0))
    with pytest.raises(CWFError, match=r"regions\[0\]: amp_scale: expected >= 0, got -1"):
        edit_keyframe(grid, omega, amp, z, RegionEdit(w, amp_scale=-1))
    with pytest.raises(CWFError, match=r"regions\[0\]: weights: empty region: no vertex has a weight >= 0.5 \(the largest is 0\); paint the region or lower its threshold"):
        edit_keyframe(grid, omega, amp, z, RegionEdit(np.zeros(grid.n_vertices)))
    with pytest.raises(CWFError, match="at least one RegionEdit"):
        edit_keyframe(grid, omega, amp, z, [])
    with pytest.raises(CWFError, match="global edit .* must be the only edit"):
        edit_keyframe(grid, omega, amp, z, [RegionEdit(None), RegionEdit(None)])
    with pytest.raises(CWFError, match="1 global and 1 local"):
        edit_keyframe(grid, omega, amp, z, [RegionEdit(w), RegionEdit(None, freq_scale=2)])
    with pytest.raises(CWFError, match=r"regions\[1\]: selected faces overlap"):
        edit_keyframe(grid, omega, amp, z, [RegionEdit(w), RegionEdit(w)])
    with pytest.raises(CWFError, match=r"omega: expected shape"):
        edit_keyframe(grid, omega[:5], amp, z, RegionEdit(w))
    with pytest.raises(CWFError, match=r"regions\[0\]: region: expected a Region"):
        edit_keyframe(grid, omega, amp, z, RegionEdit(np.zeros((3, 3))))


def test_reference_config_errors_and_global(bunny_ref):
    mesh, ref = bunny_ref
    cfg = dict(ref.config)
    cfg["region_local_details"] = []
    cfg["region_global_details"] = {"select_all": False}
    with pytest.raises(CWFError, match="empty region"):
        edit_from_reference(mesh, ref.omega0, ref.z0, cfg)
    cfg["region_local_details"] = [dict(ref.config["region_local_details"][0])]
    del cfg["region_local_details"][0]["omega_opereation_value"]
    with pytest.raises(CWFError, match=r"missing key 'omega_opereation_value'"):
        edit_from_reference(mesh, ref.omega0, ref.z0, cfg)
    # select_all with Enlarge 2: whole-mesh solve, ω doubled by the exact corner loop
    cfg = dict(ref.config)
    cfg["region_local_details"] = []
    cfg["region_global_details"] = {"select_all": True, "omega_operation_motion": "Enlarge",
                                    "omega_operation_value": 2.0, "amp_operation_value": 3.0}
    om, amp, z = edit_from_reference(mesh, ref.omega0, ref.z0, cfg)
    np.testing.assert_allclose(om, 2 * ref.omega0, rtol=1e-12, atol=1e-13)
    np.testing.assert_allclose(amp, 3 * ref.amp0, rtol=1e-15)
    np.testing.assert_allclose(np.abs(z), amp, rtol=1e-12)
    cfg["region_global_details"]["omega_operation_value"] = -1.0
    with pytest.raises(CWFError, match="Enlarge factor must be > 0"):
        edit_from_reference(mesh, ref.omega0, ref.z0, cfg)


def test_reference_enlarge_coupled_equals_general_api_and_is_deterministic(bunny_ref):
    mesh, ref = bunny_ref
    cfg = dict(ref.config)
    ent = dict(ref.config["region_local_details"][0], omega_operation_motion="Enlarge",
               omega_opereation_value=2.0, amp_operation_value=3.0, amp_omega_coupling=True)
    cfg["region_local_details"] = [ent]
    om, amp, z = edit_from_reference(mesh, ref.omega0, ref.z0, cfg)
    L = labels_from_regions(mesh, [region_from_seed(mesh, 532, 7, 3)])
    # coupled Enlarge: a ← a⁰ / 2 on the selected vertices (the reference ignores m = 3)
    np.testing.assert_allclose(amp[L.V_sel], ref.amp0[L.V_sel] / 2, rtol=1e-15)
    c = CWF.from_full_z(mesh, ref.omega0, ref.z0)
    kf = edit_keyframe(mesh, c.omega, c.amp, c.z, RegionEdit(
        region_from_seed(mesh, 532, 7, 3), freq_scale=2.0, coupled=True))
    assert np.array_equal(kf.omega, om)
    np.testing.assert_allclose(kf.amp * kf.z, z, atol=1e-15)
    kf2 = edit_keyframe(mesh, c.omega, c.amp, c.z, RegionEdit(
        region_from_seed(mesh, 532, 7, 3), freq_scale=2.0, coupled=True))
    assert all(np.array_equal(getattr(kf, f), getattr(kf2, f))
               for f in ("omega", "amp", "z"))                         # deterministic


# ------------------------------------------------------------------ weights are strengths
def _core_vectors(mesh, kf, radius):
    from core.cwf import vertex_vectors
    core = np.linalg.norm(mesh.V[:, :2] - 0.5, axis=1) < radius
    return vertex_vectors(mesh, kf.omega)[core], kf.amp[core]


@pytest.mark.parametrize("w", [1.0, 0.5, 0.25])
def test_weight_is_the_strength_of_the_edit(grid, w):
    # a region painted with weight w: rotation w·θ, frequency factor s^w, amplitude m^w
    k = np.array([12.0, 0, 0])
    omega, z = plane_wave(grid, k)
    amp = np.full(grid.n_vertices, 0.1)
    reg = region_from_weights(grid, disc_weights(grid, 0.3) * w, threshold=min(w, 0.5))
    kf = edit_keyframe(grid, omega, amp, z, RegionEdit(reg, rotate_deg=60, freq_scale=2.0,
                                                       amp_scale=3.0))
    X, a = _core_vectors(grid, kf, 0.15)
    ang = np.degrees(np.arctan2(X[:, 1], X[:, 0]))
    assert np.abs(ang - 60 * w).max() < 0.5                 # degrees
    np.testing.assert_allclose(np.linalg.norm(X, axis=1), 12.0 * 2.0 ** w, rtol=5e-3)
    np.testing.assert_allclose(a, 0.1 * 3.0 ** w, rtol=1e-12)


def test_weight_strength_on_a_soft_brush_and_the_threshold(grid):
    k = np.array([12.0, 0, 0])
    omega, z = plane_wave(grid, k)
    amp = np.full(grid.n_vertices, 0.1)
    r = np.linalg.norm(grid.V[:, :2] - 0.5, axis=1)
    soft = np.clip(1.5 - 5 * r, 0, 1)                       # 1 in the middle, 0 beyond 0.3
    reg = region_from_weights(grid, soft, threshold=0.2)
    sel_v = reg.vertices(grid)
    assert np.array_equal(reg.strength[sel_v], soft[sel_v])
    assert np.all(reg.strength[soft < 0.2] == 0)
    kf = edit_keyframe(grid, omega, amp, z, RegionEdit(reg, amp_scale=2.0))
    np.testing.assert_allclose(kf.amp[sel_v], 0.1 * 2.0 ** soft[sel_v], rtol=1e-12)
    # binary regions give the full edit (the reference's regions, unchanged)
    full = edit_keyframe(grid, omega, amp, z, RegionEdit(disc_weights(grid, 0.3), amp_scale=2.0))
    inside = region_from_weights(grid, disc_weights(grid, 0.3)).vertices(grid)
    np.testing.assert_allclose(full.amp[inside], 0.2, rtol=1e-12)


def test_region_without_wrinkles_is_refused(grid):
    k = np.array([12.0, 0, 0])
    omega, z = plane_wave(grid, k)
    amp = np.where(grid.V[:, 0] < 0.3, 0.1, 0.0)
    with pytest.raises(CWFError, match=r"^regions\[0\]: the region has no wrinkles to edit: "
                                       r"add a source that reaches it$"):
        edit_keyframe(grid, omega, amp, z, RegionEdit(disc_weights(grid, 0.1), rotate_deg=30))


def test_band_edit_after_one_source():
    # issue 12: "fixed-region stripe solve: the fixed values carry no weight" on a band that
    # leaves the source's wrinkles (free vertices of zero amplitude)
    from core.design import Designer, Source
    mesh = TriMesh(*flat_grid(40, 1.0, jitter=0.2))
    c = int(np.argmin(np.linalg.norm(mesh.V[:, :2] - 0.5, axis=1)))
    kf0 = Designer(mesh).design([Source(0.1, 0.02, distance=0.25, vertex=c,
                                        direction=[1.0, 0, 0])])
    x = mesh.V[:, 0]
    # (0.3, 0.7): the interface amplitude blend overshoots below 0 at the rim (obtuse
    # triangles) and was refused with "amp: expected values >= 0"
    for lo, hi, far in ((0.6, 0.85, x < 0.45), (0.3, 0.7, x > 0.85)):
        band = ((x > lo) & (x < hi)).astype(float)
        kf = edit_keyframe(mesh, kf0.omega, kf0.amp, kf0.z,
                           RegionEdit(band, rotate_deg=30, amp_scale=0.5))
        om, amp, z = validate_cwf(mesh, kf.omega, kf.amp, kf.z)
        assert np.all(np.isfinite(z)) and np.all(amp >= 0)
        live = amp > 0
        np.testing.assert_allclose(np.abs(z[live]), 1.0, rtol=1e-12)
        # far from the band: untouched
        assert np.array_equal(z[far], kf0.z[far]) and np.array_equal(amp[far], kf0.amp[far])


def test_failed_blend_message_says_what_to_do(grid, monkeypatch):
    import core.edit as ed
    from core.errors import SolverError

    def fail(A, spd=True):
        raise SolverError("factorize: matrix of size 12 is not positive definite")
    monkeypatch.setattr(ed, "factorize", fail)
    omega, z = plane_wave(grid, np.array([12.0, 0, 0]))
    amp = np.full(grid.n_vertices, 0.1)
    with pytest.raises(SolverError, match=r"^the edit could not be blended into its surroundings "
                                          r"\(wrinkle directions\): widen the region's interface "
                                          r"or check the mesh there for very thin faces$"):
        edit_keyframe(grid, omega, amp, z, RegionEdit(disc_weights(grid, 0.2), rotate_deg=30))


def test_global_and_local_edits_on_islands_without_wrinkles():
    # issue 12: an island that no source reaches keeps a = 0, ω = 0, z̃ = 0 through edits
    V1, F1 = flat_grid(20, 1.0, jitter=0.2)
    V2, F2 = flat_grid(10, 1.0, seed=3, jitter=0.2)
    mesh = TriMesh(np.vstack([V1, V2 + [2.0, 0, 0]]), np.vstack([F1, F2 + len(V1)]))
    n1 = len(V1)
    k = np.array([15.0, 0, 0])
    omega, z = plane_wave(mesh, k)
    first = np.arange(mesh.n_vertices) < n1
    amp = np.where(first, 0.1, 0.0)
    omega = np.where(first[mesh.E].all(1), omega, 0.0)
    z = np.where(first, z, 0)
    for reg in (None, disc_weights(mesh, 0.3)):
        kf = edit_keyframe(mesh, omega, amp, z, RegionEdit(reg, rotate_deg=40))
        om, a, zz = validate_cwf(mesh, kf.omega, kf.amp, kf.z)
        assert np.all(np.isfinite(zz))
        assert np.all(a[~first] == 0) and np.all(zz[~first] == 0)
        assert np.all(om[~first[mesh.E].any(1)] == 0)
        np.testing.assert_allclose(np.abs(zz[first]), 1.0, rtol=1e-12)
