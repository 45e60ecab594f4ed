"""Strokes as design input (core.strokes, core.stroke_design)."""
import numpy as np
import pytest

from core.cwf import Keyframe, validate_cwf, vertex_vectors
from core.design import Source
from core.errors import CWFError
from core.interpolation import interpolate_keyframes
from core.mesh import TriMesh
from core.stroke_design import StrokeDesigner, design_from_strokes, reach
from core.strokes import Stroke, project_points, stroke_from_points, stroke_points
from core.subdivision import upsample
from tests.core.fixtures import cylinder, flat_grid, icosphere

LAM, AMP, WIDTH, MID = 0.2, 0.02, 0.6, 1.03


@pytest.fixture(scope="module")
def sleeve():
    """A cylinder of radius 0.5 along z from 0 to 2 (6240 vertices, edges ≈ 0.036)."""
    return TriMesh(*cylinder(n_around=96, n_up=64, height=2.0, radius=0.5))


@pytest.fixture(scope="module")
def plane():
    return TriMesh(*flat_grid(80, 2.0, jitter=0.2))


def circle(z, n=32, r=0.5):
    a = np.linspace(0, 2 * np.pi, n, endpoint=False)
    return np.c_[r * np.cos(a), r * np.sin(a), np.full(n, z)]


def dominant_direction(mesh, z, weight, mask):
    """Unit dominant wave direction (principal axis of the amplitude-weighted phase gradients)
    and the phase-gradient magnitudes over ``mask``."""
    E = mesh.E
    X = vertex_vectors(mesh, np.angle(z[E[:, 1]] * np.conj(z[E[:, 0]])))[mask]
    M = (X.T * weight[mask]) @ X
    return np.linalg.eigh(M)[1][:, -1], np.linalg.norm(X, axis=1)


def test_crest_circle_on_cylinder(sleeve):
    s = stroke_from_points(sleeve, circle(MID), LAM, AMP, WIDTH, "CREST", closed=True)
    kf, rep = design_from_strokes(sleeve, [s])
    validate_cwf(sleeve, kf.omega, kf.amp, kf.z)
    up = upsample(sleeve, kf.omega, kf.amp, kf.z, 1)          # the baked height field
    fine = TriMesh(up.V, up.F)
    h = up.z.real
    d = np.abs(up.V[:, 2] - MID)                              # distance to the stroke
    inside = (d < WIDTH) & (up.amp > 0)
    axis, k = dominant_direction(fine, up.z, up.amp, inside)
    angle = np.degrees(np.arccos(min(abs(axis[2]), 1.0)))
    assert angle < 5.0                                        # measured 4e-6°
    lam = 2 * np.pi / np.average(k, weights=up.amp[inside])
    assert abs(lam / LAM - 1) < 0.05                          # measured 2e-4
    top = int(np.argmax(h))
    assert d[top] < 0.1 * LAM                                 # measured 0.006 λ
    assert np.abs(h[d > WIDTH]).max() < 0.05 * AMP            # measured 2e-4
    assert rep.crest_error[0] < 0.05 and len(rep.singular_faces) == 0
    # off the reach exactly nothing on the base
    dv = np.abs(sleeve.V[:, 2] - MID)
    assert np.all(kf.amp[dv >= WIDTH] == 0)
    assert np.all(kf.z[dv >= WIDTH + 2 * sleeve.edge_lengths.max()] == 0)


def test_flow_stroke_along_cylinder(sleeve):
    P = np.c_[np.full(5, 0.5), np.zeros(5), np.linspace(0.2, 1.8, 5)]
    kf, rep = design_from_strokes(sleeve, [stroke_from_points(sleeve, P, LAM, AMP, 0.5, "FLOW")])
    live = kf.amp > 0.1 * AMP
    X = vertex_vectors(sleeve, kf.omega)[live]
    # ω along the stroke: crests perpendicular to it (circles round the cylinder)
    cos = np.abs(X[:, 2]) / np.linalg.norm(X, axis=1)
    assert np.degrees(np.arccos(cos.min())) < 5.0             # measured 0°
    assert abs(np.median(2 * np.pi / np.linalg.norm(X, axis=1)) / LAM - 1) < 0.05
    assert np.isnan(rep.crest_error[0])
    ang = np.arctan2(sleeve.V[:, 1], sleeve.V[:, 0])
    assert np.all(kf.amp[np.abs(ang) > 0.5 / 0.5 + 0.1] == 0)    # arc length > width


def _line_distance(V, c, t):
    r = V - c
    return np.linalg.norm(r - np.outer(r @ t, t), axis=1), r @ t


def test_crossing_strokes_at_60_degrees(plane):
    c = np.array([1.0, 1.0, 0.0])
    dirs = [np.array([np.cos(a), np.sin(a), 0.0]) for a in (0.0, np.radians(60))]
    strokes = [stroke_from_points(plane, c + np.linspace(-0.9, 0.9, 7)[:, None] * t, 0.15,
                                  AMP, 0.3, "CREST") for t in dirs]
    kf, rep = StrokeDesigner(plane).design(strokes)
    assert np.all(np.isfinite(kf.omega)) and np.all(np.isfinite(kf.z))
    assert np.all(np.isfinite(kf.amp))
    X = vertex_vectors(plane, kf.omega)
    for i, t in enumerate(dirs):
        d_i, along = _line_distance(plane.V, c, t)
        d_o, _ = _line_distance(plane.V, c, dirs[1 - i])
        near = (d_i < 0.03) & (d_o > 0.09) & (np.abs(along) < 0.85)
        assert near.sum() > 100
        off = np.degrees(np.arcsin(np.abs(X[near] @ t) / np.linalg.norm(X[near], axis=1)))
        assert off.max() < 5.0                                # measured 3.9°, 3.5°
    # the blend: at the crossing ω lies between the two crests' normals (bisector ± 10°)
    centre = np.linalg.norm(plane.V - c, axis=1) < 0.03
    a = np.degrees(np.arctan2(X[centre, 1], X[centre, 0])) % 180
    assert np.all(np.abs(a - 120) < 10)                       # normals at 90° and 150°
    E = plane.E
    live = (kf.amp[E[:, 0]] > 0) & (kf.amp[E[:, 1]] > 0)
    phi = np.arctan2(X[:, 1], X[:, 0])
    turn = np.degrees(np.abs(np.angle(np.exp(2j * (phi[E[:, 1]] - phi[E[:, 0]]))) / 2))[live]
    assert turn.max() < 25 and np.percentile(turn, 99) < 10   # measured 23°, 9.9°
    assert rep.crest_error.max() < 0.05 and len(rep.singular_faces) == 0


def test_keyframes_of_a_turning_stroke_interpolate_smoothly():
    mesh = TriMesh(*flat_grid(24, 1.0, jitter=0.2))
    des = StrokeDesigner(mesh)
    c = np.array([0.5, 0.5, 0.0])
    kfs = []
    for frame, a in ((1, 0.0), (25, np.radians(45))):
        t = np.array([np.cos(a), np.sin(a), 0.0])
        s = stroke_from_points(mesh, c + np.linspace(-0.35, 0.35, 5)[:, None] * t, 0.25, AMP,
                               0.3, "CREST")
        ref = kfs[-1].cwf.omega if kfs else None          # orient as the keyframe before
        kfs.append(Keyframe(frame, des.design([s], reference=ref)[0]))
    # the 45° turn is the short way (a drawn line has no orientation: ω or −ω)
    X0, X1 = (vertex_vectors(mesh, k.cwf.omega) for k in kfs)
    live = (kfs[0].cwf.amp > 0) & (kfs[1].cwf.amp > 0)
    assert np.sum((X0 * X1)[live]) > 0
    seq = interpolate_keyframes(mesh, kfs)
    H = np.real(seq.full_z())
    jump = np.abs(np.diff(H, axis=0)).max(1)
    assert np.all(np.isfinite(H)) and jump.max() <= 0.5 * AMP          # measured 0.42
    # the wrinkles turn: the middle frame's direction near the centre is between the two
    X = vertex_vectors(mesh, seq.omega[12])
    core = np.linalg.norm(mesh.V - c, axis=1) < 0.1
    a = np.degrees(np.arctan2(X[core, 1], X[core, 0])) % 180
    assert 95 < np.median(a) < 130                            # 90° → 135°


def test_refusals():
    sphere = TriMesh(*icosphere(2))
    with pytest.raises(CWFError, match=r"point 1 is 2(\.\d+)? units from the surface"):
        stroke_from_points(sphere, [[0, 0, 1.0], [0, 0, 3.0]], LAM, AMP, WIDTH)
    for pts in ([[0, 0, 1.0]], np.zeros((0, 3))):
        with pytest.raises(CWFError, match="needs at least 2 points, got"):
            stroke_from_points(sphere, pts, LAM, AMP, WIDTH)
    good = [[0, 0, 1.0], [0, 1.0, 0]]
    for kw, msg in ((dict(wavelength=0.0), "wavelength: expected a number > 0"),
                    (dict(amplitude=-1.0), "amplitude: expected a number > 0"),
                    (dict(width=float("nan")), "width: expected a number > 0"),
                    (dict(role="SIDEWAYS"), "role: expected 'CREST' or 'FLOW'")):
        args = {**dict(wavelength=LAM, amplitude=AMP, width=WIDTH, role="CREST"), **kw}
        with pytest.raises(CWFError, match=msg):
            stroke_from_points(sphere, good, **args)
    with pytest.raises(CWFError, match="points coincide"):
        design_from_strokes(sphere, [stroke_from_points(sphere, [good[0], good[0]], LAM, AMP,
                                                        WIDTH)])
    s = stroke_from_points(sphere, good, LAM, AMP, WIDTH)
    bad = Stroke(np.array([0, sphere.n_faces]), s.bary, LAM, AMP, WIDTH)
    with pytest.raises(CWFError, match=rf"strokes\[0\]: point 1: face {sphere.n_faces} out "):
        design_from_strokes(sphere, [bad])
    with pytest.raises(CWFError, match="at least one stroke"):
        design_from_strokes(sphere, [])


def test_projection_round_trip():
    sphere = TriMesh(*icosphere(3))
    rng = np.random.default_rng(3)
    f = rng.integers(0, sphere.n_faces, 50)
    b = rng.dirichlet(np.ones(3), 50)
    P = np.einsum("kj,kjd->kd", b, sphere.V[sphere.F[f]])
    face, bary, dist = project_points(sphere, P + 0.01 * sphere.face_normals[f])
    np.testing.assert_allclose(dist, 0.01, rtol=1e-6)
    np.testing.assert_array_equal(face, f)
    np.testing.assert_allclose(bary, b, atol=1e-9)
    s = stroke_from_points(sphere, P, LAM, AMP, WIDTH)
    np.testing.assert_allclose(stroke_points(sphere, s), P, atol=1e-12)


def test_untouched_island_and_sources(sleeve):
    V, F = sleeve.V, sleeve.F
    two = TriMesh(np.vstack([V, V + [3.0, 0, 0]]), np.vstack([F, F + len(V)]))
    s = stroke_from_points(two, circle(MID), LAM, AMP, WIDTH, "CREST", closed=True)
    src = Source(wavelength=0.3, amplitude=0.01, distance=0.4, vertex=len(V) + 40 * 96,
                 direction=[0, 0, 1.0])
    kf, rep = design_from_strokes(two, [s])
    other = np.arange(two.n_vertices) >= len(V)
    assert np.all(kf.amp[other] == 0) and np.all(kf.z[other] == 0)
    assert np.all(kf.omega[other[two.E].any(1)] == 0)
    kf2, _ = design_from_strokes(two, [s], [src])
    # the stroke's island unchanged by a source on the other island; the source's reach only
    np.testing.assert_allclose(kf2.amp[~other], kf.amp[~other], atol=1e-12)
    g = np.linalg.norm(two.V - two.V[src.vertex], axis=1)
    assert np.all(kf2.amp[other & (g > 0.6)] == 0)
    assert abs(kf2.amp[src.vertex] / 0.01 - 1) < 0.05
    X = vertex_vectors(two, kf2.omega)
    near = other & (g < 0.15)
    assert abs(np.median(2 * np.pi / np.linalg.norm(X[near], axis=1)) / 0.3 - 1) < 0.05


def test_circle_forces_a_singularity():
    mesh = TriMesh(*flat_grid(60, 1.0, jitter=0.2))
    c = np.array([0.5, 0.5, 0.0])
    a = np.linspace(0, 2 * np.pi, 24, endpoint=False)
    P = c + 0.15 * np.c_[np.cos(a), np.sin(a), 0 * a]
    kf, rep = design_from_strokes(mesh, [stroke_from_points(mesh, P, 0.08, AMP, 0.3,
                                                            closed=True)])
    # ω across the circle: a radial line field, total index +1 inside the circle
    assert rep.singular_index.sum() == 1.0
    assert np.all(np.linalg.norm(rep.singular_points - c, axis=1) < 0.15)
    assert "singularit" in rep.summary() and np.all(np.isfinite(kf.z))


def test_reach_profile():
    d = np.array([0.0, 0.25, 0.5, 1.0, 2.0, np.inf])
    np.testing.assert_allclose(reach(d, 1.0), [1, 0.5 + 0.5 * np.cos(np.pi / 4), 0.5, 0, 0, 0],
                               atol=1e-15)


def test_a_reference_picks_the_orientation_of_the_field():
    mesh = TriMesh(*flat_grid(16, 1.0, jitter=0.2))
    des = StrokeDesigner(mesh)
    t = np.array([np.cos(0.7), np.sin(0.7), 0.0])
    s = stroke_from_points(mesh, [0.5, 0.5, 0.0] + np.linspace(-0.3, 0.3, 4)[:, None] * t,
                           0.25, AMP, 0.3, "CREST")
    a = des.design([s])[0]
    np.testing.assert_array_equal(des.design([s], reference=a.omega)[0].omega, a.omega)
    b = des.design([s], reference=-a.omega)[0]               # the other orientation
    np.testing.assert_allclose(b.omega, -a.omega, atol=1e-12)
    np.testing.assert_array_equal(b.amp, a.amp)
    with pytest.raises(CWFError, match="reference"):
        des.design([s], reference=a.omega[:-1])
