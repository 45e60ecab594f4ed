"""Keyframe design from sources (ALGORITHMS.md B.9, paper §6.1)."""
import numpy as np
import pytest

from core.cwf import validate_cwf, vertex_vectors
from core.design import (Designer, Source, amplitude_from_sources, design_from_field,
                         design_keyframe, source_regions)
from core.errors import CWFError
from core.mesh import TriMesh
from core.regions import grow_faces
from tests.core.fixtures import flat_grid, icosphere


def measured_wavelength(mesh, z, mask):
    """2π / median |phase gradient| of z over the vertices in mask."""
    E = mesh.E
    dth = np.angle(z[E[:, 1]] * np.conj(z[E[:, 0]]))
    k = np.linalg.norm(vertex_vectors(mesh, dth), axis=1)
    return 2 * np.pi / np.median(k[mask])


@pytest.fixture(scope="module")
def plane():
    mesh = TriMesh(*flat_grid(60, 1.0, jitter=0.2))
    centre = int(np.argmin(np.linalg.norm(mesh.V[:, :2] - 0.5, axis=1)))
    return mesh, centre


@pytest.fixture(scope="module")
def sphere():
    return TriMesh(*icosphere(5))


@pytest.mark.parametrize("radius", [dict(radius=15), dict(distance=0.3)])
def test_single_source_on_plane_wavelength(plane, radius):
    mesh, c = plane
    kf = design_keyframe(mesh, [Source(wavelength=0.1, amplitude=0.02, vertex=c,
                                       direction=[1.0, 1.0, 0.0], **radius)])
    core = np.linalg.norm(mesh.V[:, :2] - 0.5, axis=1) < 0.1
    lam = measured_wavelength(mesh, kf.z, core)
    assert abs(lam / 0.1 - 1) < 0.02                        # measured: 2e-7 / 0
    # the stripes run across the requested direction: ω ∝ (1,1)·dx at the source
    X = vertex_vectors(mesh, kf.omega)
    np.testing.assert_allclose(X[c], 2 * np.pi / 0.1 * np.array([1, 1, 0]) / np.sqrt(2),
                               rtol=1e-6)
    live = kf.z != 0                            # vertices of the influenced faces
    assert np.all(kf.amp[~live] == 0) and np.all(kf.omega[~live[mesh.E].all(1)] == 0)
    np.testing.assert_allclose(np.abs(kf.z[live]), 1.0, rtol=1e-14)
    validate_cwf(mesh, kf.omega, kf.amp, kf.z)


def test_single_source_on_sphere_wavelength_and_amplitude(sphere):
    kf = design_keyframe(sphere, [Source(wavelength=0.2, amplitude=0.02, distance=0.6,
                                         vertex=0, direction=[0, 0, 1.0])])
    d = np.arccos(np.clip(sphere.V @ sphere.V[0], -1, 1))
    lam = measured_wavelength(sphere, kf.z, d < 0.3)
    assert abs(lam / 0.2 - 1) < 0.02                        # measured 0.8 %
    # amplitude ≈ c_s inside, 0 beyond the influenced faces
    assert abs(np.median(kf.amp[d < 0.4]) / 0.02 - 1) < 0.01
    assert np.all(kf.amp[d > 0.75] == 0)


def test_two_sources_keep_their_wavelengths(sphere):
    srcs = [Source(wavelength=0.2, amplitude=0.02, distance=0.6, vertex=0, direction=[0, 0, 1]),
            Source(wavelength=0.1, amplitude=0.01, distance=0.5, vertex=3, direction=[0, 1, 0])]
    kf = design_keyframe(sphere, srcs)
    d0 = np.arccos(np.clip(sphere.V @ sphere.V[0], -1, 1))
    d3 = np.arccos(np.clip(sphere.V @ sphere.V[3], -1, 1))
    assert abs(measured_wavelength(sphere, kf.z, d0 < 0.3) / 0.2 - 1) < 0.02
    assert abs(measured_wavelength(sphere, kf.z, d3 < 0.25) / 0.1 - 1) < 0.02
    assert abs(np.median(kf.amp[d3 < 0.25]) / 0.01 - 1) < 0.01


def test_face_point_and_angle_forms(plane):
    mesh, c = plane
    des = Designer(mesh)
    f = int(mesh.vertex_faces[c].indices[0])
    j = int(np.flatnonzero(mesh.F[f] == c)[0])
    bary = np.full(3, 0.2)
    bary[j] = 0.6
    a = des.design([Source(0.1, 0.02, radius=8, vertex=c, direction=[1.0, 0, 0])])
    b = des.design([Source(0.1, 0.02, radius=8, face=f, bary=bary, direction=[1.0, 0, 0])])
    assert np.array_equal(a.omega, b.omega) and np.array_equal(a.z, b.z)
    # the same direction given as an angle in the vertex tangent frame
    fx, fy = des.heat.frame_x[c], des.heat.frame_y[c]
    t = np.arctan2(fy[0], fx[0])                              # angle of +x in the frame
    e = des.design([Source(0.1, 0.02, radius=8, vertex=c, angle=t)])
    np.testing.assert_allclose(e.omega, a.omega, atol=1e-9)
    # deterministic
    assert np.array_equal(des.design([Source(0.1, 0.02, radius=8, vertex=c,
                                             direction=[1.0, 0, 0])]).z, a.z)


def test_regions_and_amplitude_solve(plane):
    mesh, c = plane
    regs = source_regions(mesh, [c], [3])
    at_v = np.zeros(mesh.n_faces, bool)
    at_v[mesh.vertex_faces[c].indices] = True
    assert np.array_equal(regs[0], grow_faces(mesh, at_v, 2))
    # no ω: the amplitude solve reaches c_s in the interior (scaled data term) and the
    # literal reference weights stay far below it on this fine mesh
    big = source_regions(mesh, [c], [30])
    a = amplitude_from_sources(mesh, np.zeros(mesh.n_edges), big, [0.05])
    assert abs(a[c] / 0.05 - 1) < 2e-3                        # measured 1.3e-3
    lit = amplitude_from_sources(mesh, np.zeros(mesh.n_edges), big, [0.05], area_scaled=False)
    assert lit[c] < 0.1 * 0.05
    inside = np.zeros(mesh.n_vertices, bool)
    inside[mesh.F[big[0]].ravel()] = True
    assert np.all(a[~inside] == 0) and np.all(a >= 0)


def test_design_from_field(plane):
    mesh, _ = plane
    kf = design_from_field(mesh, 0.08, 0.01, field=np.tile([0.0, 2.0, 0.0], (mesh.n_vertices, 1)))
    assert abs(measured_wavelength(mesh, kf.z, np.ones(mesh.n_vertices, bool)) / 0.08 - 1) < 1e-6
    np.testing.assert_allclose(kf.amp, 0.01)
    small = TriMesh(*icosphere(3))
    ks = design_from_field(small, 0.3, 0.01)                  # smoothest field
    om, amp, z = validate_cwf(small, ks.omega, ks.amp, ks.z)
    np.testing.assert_allclose(np.abs(z), 1.0, rtol=1e-12)
    # ω has the requested wavelength away from the field's singularities
    X = vertex_vectors(small, om)
    assert abs(np.median(2 * np.pi / np.linalg.norm(X, axis=1)) / 0.3 - 1) < 0.02


def test_bad_sources(plane):
    mesh, c = plane
    m, n = mesh.n_faces, mesh.n_vertices
    des = Designer(mesh)
    ok = dict(wavelength=0.1, amplitude=0.01, radius=3, vertex=c, direction=[1.0, 0, 0])
    cases = [
        (dict(ok, vertex=None, face=m), rf"sources\[0\]: face: face {m} out of range for {m} faces"),
        (dict(ok, vertex=n), rf"sources\[0\]: vertex: vertex {n} out of range"),
        (dict(ok, wavelength=0.0), r"sources\[0\]: wavelength: expected > 0 \(scene units\), got 0.0"),
        (dict(ok, wavelength=-0.1), r"sources\[0\]: wavelength: expected > 0 \(scene units\), got -0.1"),
        (dict(ok, wavelength=float("nan")), r"sources\[0\]: wavelength: expected a finite number, got nan"),
        (dict(ok, amplitude=-1.0), r"sources\[0\]: amplitude: expected > 0 \(scene units\), got -1.0"),
        (dict(ok, amplitude=0.0), r"sources\[0\]: amplitude: expected > 0 \(scene units\), got 0.0"),
        (dict(ok, amplitude=float("inf")), r"sources\[0\]: amplitude: expected a finite number, got inf"),
        (dict(ok, radius=None, distance=0.0), r"sources\[0\]: distance: expected > 0 \(scene units\), got 0.0"),
        (dict(ok, radius=None, distance=-2.0), r"sources\[0\]: distance: expected > 0 \(scene units\), got -2.0"),
        (dict(ok, radius=0), r"sources\[0\]: radius: expected an integer >= 1, got 0"),
        (dict(ok, distance=0.2), "exactly one of radius"),
        (dict(ok, angle=0.3), "exactly one of direction or angle"),
        (dict(ok, direction=[0, 0, 1.0]), "no component tangent"),
        (dict(ok, vertex=None, face=3, bary=[0.5, 0.6, 0.1]), "barycentric"),
        (dict(ok, vertex=None), "exactly one of vertex or face"),
    ]
    for kw, msg in cases:
        with pytest.raises(CWFError, match=msg):
            des.design([Source(**kw)])
    with pytest.raises(CWFError, match="at least one source"):
        des.design([])
    with pytest.raises(CWFError, match="wavelength: expected > 0"):
        design_from_field(mesh, -1.0, 0.01)


def test_design_from_principal_directions_on_cylinder():
    from tests.core.fixtures import cylinder
    mesh = TriMesh(*cylinder(48, 30, height=2.0, radius=0.5))
    kf = design_from_field(mesh, 0.25, 0.01, field="min_curvature")   # rings around the axis
    inner = (mesh.V[:, 2] > 0.3) & (mesh.V[:, 2] < 1.7)
    assert abs(measured_wavelength(mesh, kf.z, inner) / 0.25 - 1) < 0.02   # measured 0.3 %
    with pytest.raises(CWFError, match="field: expected an"):
        design_from_field(mesh, 0.25, 0.01, field="mean_curvature")


# ------------------------------------------------------------------ sources that do what they say
def test_amplitude_profile_is_the_analytic_falloff():
    # no ω: −½ℓ²·aᵀLa + ½ΣA_j(a_j − c)² on a disc of radius R with a = 0 outside is
    # ℓ²Δa = a − c, a(r) = c(1 − I0(r/ℓ)/I0(R/ℓ)), ℓ = FALLOFF·R (amplitude_from_sources)
    from scipy.special import i0

    from core.design import FALLOFF
    from tests.core.fixtures import disc
    mesh = TriMesh(*disc(40))
    R, c = 0.8, 0.02
    r = np.linalg.norm(mesh.V[:, :2], axis=1)
    faces, verts = source_regions(mesh, [0], [-R], _ExactDistance(r), return_vertices=True)
    a = amplitude_from_sources(mesh, np.zeros(mesh.n_edges), faces, [c], vertex_sets=verts,
                               radii=[R])
    ell = FALLOFF * R
    inside = r <= 0.8 * R
    h = 1.0 / 40                                             # ring spacing: the discrete
    lo = c * (1 - i0(r[inside] / ell) / i0(R / ell))         # zero lies between R and R + h
    hi = c * (1 - i0(r[inside] / ell) / i0((R + h) / ell))
    assert np.all(a[inside] >= lo - 2e-3 * c) and np.all(a[inside] <= hi + 2e-3 * c)
    assert np.all(a[inside] >= 0.84 * c)                     # 1 − I0(8)/I0(10) = 0.848
    assert abs(a[0] / c - 1) < 1e-3
    assert np.all(a[r > R + 1e-12] == 0)


class _ExactDistance:
    """Stands in for the heat-method solver with an exact distance field."""

    def __init__(self, d):
        self.d = d

    def compute_distance(self, v):
        return self.d


def _islands():
    from tests.core.fixtures import cylinder
    parts = [icosphere(4), cylinder(64, 40, 3.0, 0.5), icosphere(2)]
    shifts = [[0, 0, 0], [3.0, 0, 0], [0, 4.0, 0]]
    V = np.vstack([p[0] + t for p, t in zip(parts, shifts)])
    offs = np.cumsum([0] + [len(p[0]) for p in parts])
    F = np.vstack([p[1] + o for p, o in zip(parts, offs)])
    return TriMesh(V, F), offs


def _geodesic(mesh, offs, v):
    """Exact geodesic distance from vertex v on its island (sphere or cylinder), inf else."""
    d = np.full(mesh.n_vertices, np.inf)
    i = int(np.searchsorted(offs, v, side="right") - 1)
    sl = slice(offs[i], offs[i + 1])
    P = mesh.V[sl]
    if i == 1:                                               # cylinder of radius 0.5
        th = np.arctan2(P[:, 1], P[:, 0] - 3.0)
        dth = (th - th[v - offs[1]] + np.pi) % (2 * np.pi) - np.pi
        d[sl] = np.hypot(0.5 * dth, P[:, 2] - P[v - offs[1], 2])
    else:
        ctr = P.mean(0)
        U = (P - ctr) / np.linalg.norm(P - ctr, axis=1, keepdims=True)
        d[sl] = np.arccos(np.clip(U @ U[v - offs[i]], -1, 1))
    return d


@pytest.mark.parametrize("island,R", [(0, 0.3), (0, 1.0), (1, 0.4), (1, 1.0), (2, 0.8)])
def test_source_radius_and_amplitude_criteria(island, R):
    # issue 12: inside 0.8 R every vertex has >= ½ the amplitude; in the core (0.5 R) it is
    # within ±15 %; nothing beyond the radius (up to the heat-method distance's error, less
    # than one edge length); the other islands get a = 0, ω = 0, z̃ = 0
    mesh, offs = _ISLANDS
    v = int(offs[island] + (offs[island + 1] - offs[island]) // 3)
    c = 0.012
    kf = _ISLAND_DESIGNER.design([Source(wavelength=0.1, amplitude=c, distance=R, vertex=v,
                                         direction=[0.3, 0.2, 1.0])])
    d = _geodesic(mesh, offs, v)
    assert kf.amp[d <= 0.8 * R].min() >= 0.5 * c            # measured >= 0.88 c
    core = d <= 0.5 * R
    assert np.abs(kf.amp[core] / c - 1).max() <= 0.15       # measured <= 2 %
    isl = np.isfinite(d)
    h = mesh.edge_lengths[isl[mesh.E[:, 0]]].mean()
    assert np.all(kf.amp[d > R + h] == 0)                   # measured: R + 0.72 h at most
    other = ~np.isfinite(d)
    assert np.all(kf.amp[other] == 0) and np.all(kf.z[other] == 0)
    assert np.all(kf.omega[other[mesh.E].any(1)] == 0)
    assert np.all(np.isfinite(kf.z))


def test_islands_without_sources_and_two_islands_with():
    mesh, offs = _ISLANDS
    srcs = [Source(0.2, 0.02, distance=0.5, vertex=int(offs[0]), direction=[0, 0, 1.0]),
            Source(0.4, 0.01, distance=0.8, vertex=int(offs[1] + 1300), direction=[0, 0, 1.0])]
    kf = _ISLAND_DESIGNER.design(srcs)
    for src, lam in zip(srcs, (0.2, 0.4)):
        d = _geodesic(mesh, offs, src.vertex)
        assert abs(measured_wavelength(mesh, kf.z, d < 0.25) / lam - 1) < 0.03
    third = np.arange(mesh.n_vertices) >= offs[2]
    assert np.all(kf.z[third] == 0) and np.all(kf.amp[third] == 0)


_ISLANDS = _islands()
_ISLAND_DESIGNER = Designer(_ISLANDS[0])


def test_design_from_field_gives_every_island_its_field():
    # the smoothest field is solved per island: one eigenvector alone would leave the other
    # islands without directions (ω = 0, a constant phase)
    mesh, offs = _ISLANDS
    kf = design_from_field(mesh, 0.3, 0.01)
    X = vertex_vectors(mesh, kf.omega)
    for i in (0, 1):                                          # the sphere and the cylinder
        sl = slice(offs[i], offs[i + 1])
        assert abs(np.median(2 * np.pi / np.linalg.norm(X[sl], axis=1)) / 0.3 - 1) < 0.02
        np.testing.assert_allclose(np.abs(kf.z[sl]), 1.0, rtol=1e-12)
