"""core.amplitude_bound: the wavelength / curvature / collapse bounds of generated wrinkles."""
import numpy as np
import pytest

from core.amplitude_bound import (COLLAPSE_RAMP, MAX_FOLD_HEIGHT, bound_amplitude, collapsed_faces,
                                  knee_min, limited_patches, saturate_stretch, soft_min,
                                  vertex_curvature)
from core.deformation import DeformationKeyframer
from core.errors import CWFError
from core.fields import plane_wave_omega
from core.mesh import TriMesh
from core.profiles import PRESETS, Profile
from core.wrinkle_amplitude import length_preserving_amplitude

from .fixtures import cylinder, flat_grid

LAM = 0.2


def test_soft_min_is_monotone_smooth_and_below_the_cap():
    a = np.linspace(0.0, 10.0, 20001)
    f = soft_min(a, 1.0)
    assert np.all(f < 1.0) and f[0] == 0.0
    df = np.diff(f) / np.diff(a)
    assert np.all(df > 0)                                        # monotone
    assert np.abs(np.diff(df)).max() < 1e-3                      # no kink (smooth slope)
    assert abs(df[0] - 1.0) < 1e-6                               # ≈ a for a ≪ cap
    np.testing.assert_allclose(soft_min(0.5, 1.0), 0.5 / 1.0625 ** 0.25, rtol=1e-14)
    assert soft_min(0.5, 1.0) > 0.5 * 0.984                      # within 1.6 % up to cap/2
    np.testing.assert_array_equal(soft_min(a, np.inf), a)
    assert soft_min(1e300, 2.0) == 2.0


def test_knee_min_is_exact_below_the_knee_c1_monotone_and_below_the_cap():
    a = np.linspace(0.0, 10.0, 20001)
    f = knee_min(a, 1.0)
    np.testing.assert_array_equal(f[a <= 0.5], a[a <= 0.5])      # bit for bit below cap/2
    assert np.all(f <= 1.0) and np.all(np.diff(f) >= 0)         # (tanh rounds to 1 far out)
    near = a < 5.0
    assert np.all(f[near] < 1.0) and np.all(np.diff(f[near]) > 0)
    df = np.diff(f) / np.diff(a)
    assert np.abs(np.diff(df)).max() < 2e-3                      # C¹: no kink at the knee
    assert f[-1] > 0.999                                         # tends to the cap
    np.testing.assert_array_equal(knee_min(a, np.inf), a)
    np.testing.assert_array_equal(knee_min(a, 0.0), 0.0 * a)
    cap = np.array([1.0, 2.0, np.inf])
    np.testing.assert_allclose(knee_min(np.array([3.0, 0.7, 5.0]), cap),
                               [0.5 + 0.5 * np.tanh(5.0), 0.7, 5.0], rtol=1e-15)


def test_limited_patches_counts_connected_regions():
    mesh = TriMesh(*flat_grid(9))
    x = mesh.V[:, 0]
    lim = (x < x.min() + 1e-9) | (x > x.max() - 1e-9)            # two opposite borders
    assert limited_patches(mesh.E, lim) == 2
    assert limited_patches(mesh.E, np.zeros(mesh.n_vertices, bool)) == 0
    one = np.zeros(mesh.n_vertices, bool)
    one[[0, 40]] = True                                          # two isolated vertices
    assert limited_patches(mesh.E, one) == 2
    assert limited_patches(mesh.E, np.ones(mesh.n_vertices, bool)) == 1


def test_hand_made_bound_keeps_a_sensible_amplitude_bit_for_bit():
    mesh = TriMesh(*flat_grid(24))
    k = 2 * np.pi / LAM
    omega = plane_wave_omega(mesh, [k, 0.0, 0.0])
    ok = np.full(mesh.n_vertices, 0.3 * MAX_FOLD_HEIGHT * LAM)  # below cap/2
    b = bound_amplitude(mesh, ok, omega, exact_below=True)
    np.testing.assert_array_equal(b.amp, ok)
    assert b.n_limited == 0
    tall = np.full(mesh.n_vertices, 2.0 * LAM)                  # ten times the cap
    b = bound_amplitude(mesh, tall, omega, exact_below=True)
    assert b.amp.max() < MAX_FOLD_HEIGHT * LAM * (1 + 1e-9)
    assert b.amp.min() > 0.99 * MAX_FOLD_HEIGHT * LAM
    assert b.n_limited == mesh.n_vertices and limited_patches(mesh.E, b.limited) == 1


def test_saturated_stretch_is_monotone_and_c1_at_rest():
    s = np.linspace(1e-3, 1.5, 30001)
    t = saturate_stretch(s)
    assert np.all(np.diff(t) > 0) and t.min() > 0.5
    np.testing.assert_array_equal(t[s >= 1], s[s >= 1])
    h = 1e-6
    left = (saturate_stretch(np.array([1.0])) - saturate_stretch(np.array([1 - h]))) / h
    assert abs(left[0] - 1.0) < 1e-5                             # slope 1 on both sides


@pytest.mark.parametrize("stretch", [0.97, 0.9, 0.7, 0.4, 0.05])
def test_uniform_compression_of_a_flat_strip_is_bounded_analytically(stretch):
    """A flat strip squeezed to s along x: the amplitude is the length-preserving one of the
    saturated stretch, soft-bounded by c·λ; never above c·λ however strong the squeeze."""
    V0, F = flat_grid(10, size=1.0)
    V = V0 * [stretch, 1.0, 1.0]
    kf = DeformationKeyframer(V0, F).keyframe(V, LAM)
    raw = length_preserving_amplitude(saturate_stretch(np.array([stretch])), LAM, 1e-3)[0]
    t = min(stretch / COLLAPSE_RAMP, 1.0)                          # area ratio = s
    collapse = t * t * (3 - 2 * t)                                 # 1 unless nearly collapsed
    np.testing.assert_allclose(kf.amp, soft_min(collapse * raw, MAX_FOLD_HEIGHT * LAM),
                               rtol=1e-9)
    assert kf.amp.max() < MAX_FOLD_HEIGHT * LAM
    unbounded = DeformationKeyframer(V0, F, max_fold_height=0.0).keyframe(V, LAM)
    np.testing.assert_allclose(unbounded.amp, collapse * raw, rtol=1e-9)
    assert kf.bound.limited.all() == (collapse * raw > MAX_FOLD_HEIGHT * LAM / 2.2)


@pytest.mark.parametrize("preset", [p for p in PRESETS if p != "CUSTOM"])
def test_every_profile_keeps_the_displacement_below_a_quarter_wavelength(preset):
    phi = np.linspace(-np.pi, np.pi, 4001)
    for k in (0.0, 0.5, 1.0):
        a = soft_min(np.array([1e6 * LAM]), MAX_FOLD_HEIGHT * LAM)[0]   # the largest amplitude
        h = Profile(preset, k).height(a * np.exp(1j * phi))
        assert np.abs(h).max() <= 0.25 * LAM


def test_curvature_bounds_the_fold_to_the_local_radius():
    r = 0.35
    V, F = cylinder(48, 10, height=1.0, radius=r)
    mesh = TriMesh(V, F)
    kv = vertex_curvature(V, F, mesh.E)
    mid = (V[:, 2] > 0.2) & (V[:, 2] < 0.8)
    np.testing.assert_allclose(kv[mid], 1.0 / r, rtol=1e-2)      # |Δn| / |Δx| = 1/r
    b = bound_amplitude(mesh, np.full(len(V), 10.0), max_fold_height=0, curvature_fraction=0.5)
    assert np.all(b.amp[mid] <= 0.5 * r * 1.01) and b.limited.all()
    flat = TriMesh(*flat_grid(6))
    assert np.all(vertex_curvature(flat.V, flat.F, flat.E) == 0)


def test_bound_protects_a_hand_made_keyframe_from_its_own_wavelength():
    mesh = TriMesh(*flat_grid(12, size=2.0, jitter=0.2))
    k = 2 * np.pi / 0.25                                          # λ = 0.25 along x
    omega = plane_wave_omega(mesh, [k, 0, 0])
    b = bound_amplitude(mesh, np.full(mesh.n_vertices, 3.0), omega)
    assert b.amp.max() < MAX_FOLD_HEIGHT * 0.25 * 1.0001
    assert b.amp.min() > 0.9 * MAX_FOLD_HEIGHT * 0.25 / 1.2       # λ_v estimated within 20 %
    small = bound_amplitude(mesh, np.full(mesh.n_vertices, 1e-4), omega)
    np.testing.assert_allclose(small.amp, 1e-4, rtol=1e-9)
    assert small.n_limited == 0
    with pytest.raises(CWFError, match="needs omega or wavelength"):
        bound_amplitude(mesh, np.zeros(mesh.n_vertices))
    with pytest.raises(CWFError, match="max_fold_height: expected a finite number >= 0"):
        bound_amplitude(mesh, np.zeros(mesh.n_vertices), omega, max_fold_height=-1)


@pytest.mark.parametrize("how", ["point", "line"])
def test_collapsed_faces_have_no_wrinkle(how):
    V0, F = flat_grid(10, size=1.0)
    V = V0 * [0.8, 1.0, 1.0]
    f = 55
    tri = F[f]
    if how == "point":
        V[tri] = V[tri].mean(0)
    else:
        V[tri[2]] = 0.5 * (V[tri[0]] + V[tri[1]])
    assert collapsed_faces(V0, V, F)[f]
    kf = DeformationKeyframer(V0, F).keyframe(V, LAM)
    assert np.all(np.isfinite(kf.amp)) and np.all(np.isfinite(kf.omega))
    assert np.all(kf.amp[tri] == 0.0)
    assert kf.amp.max() < MAX_FOLD_HEIGHT * LAM                   # never 250 λ
    assert np.abs(kf.omega).max() < 2 * np.pi * 0.2 / LAM * 2     # a wavelength, not ∞
