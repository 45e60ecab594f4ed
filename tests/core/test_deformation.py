"""core.deformation: wrinkle keyframes from a deformation (issue 15), analytic cases."""
import numpy as np
import pytest

from core.deformation import (DeformationKeyframer, keyframe_from_deformation,
                              keyframes_from_deformation)
from core.cwf import CWF
from core.errors import Cancelled, CWFError
from core.fields import vectors_from_omega
from core.interpolation import interpolate_keyframes
from core.mesh import TriMesh
from core.subdivision import Upsampler
from core.amplitude_bound import saturate_stretch, soft_min
from core.wrinkle_amplitude import length_preserving_amplitude

from .fixtures import cylinder, flat_grid

LAM = 0.25


def _bounded(stretch, lam=LAM, eps=1e-3, c=0.2):
    """The default amplitude of a uniform stretch on a flat mesh: the length-preserving
    amplitude of the saturated stretch, soft-bounded by c·λ (no curvature on a plane)."""
    a = length_preserving_amplitude(saturate_stretch(np.array([stretch])), lam, eps)[0]
    return float(soft_min(a, c * lam))


@pytest.fixture(scope="module")
def rectangle():
    V0, F = flat_grid(14, size=2.0, jitter=0.25, seed=4)
    return V0, F, DeformationKeyframer(V0, F)


@pytest.fixture(scope="module")
def tube():
    V0, F = cylinder(32, 20, height=2.0, radius=0.5)
    return V0, F, DeformationKeyframer(V0, F)


def _twist(V, tau):
    t = tau * V[:, 2]
    c, s = np.cos(t), np.sin(t)
    return np.stack([c * V[:, 0] - s * V[:, 1], s * V[:, 0] + c * V[:, 1], V[:, 2]], 1)


def _bend(V, curvature):
    """Bend the z-axis cylinder into an arc of radius 1/curvature about the line
    y = 1/curvature, z = 0 (parallel to x): the y > 0 side is the inner side."""
    R = 1.0 / curvature
    th = V[:, 2] / R
    return np.stack([V[:, 0], R - (R - V[:, 1]) * np.cos(th), (R - V[:, 1]) * np.sin(th)], 1)


def _rotation(seed):
    q, _ = np.linalg.qr(np.random.default_rng(seed).standard_normal((3, 3)))
    return q * np.sign(np.linalg.det(q))


# ------------------------------------------------------------------ flat rectangle
@pytest.mark.parametrize("critical_strain", [0.0, 1e-3])
def test_uniform_compression_along_x(rectangle, critical_strain):
    V0, F, _ = rectangle
    V = V0 * [0.9, 1.0, 1.0]
    kf = DeformationKeyframer(V0, F, critical_strain=critical_strain,
                              max_fold_height=0.0).keyframe(V, LAM)
    K = vectors_from_omega(TriMesh(V, F), kf.omega)               # on the deformed surface
    k = np.linalg.norm(K, axis=1)
    angle = np.degrees(np.arccos(np.minimum(np.abs(K[:, 0]) / k, 1.0)))
    assert angle.max() < 2.0
    np.testing.assert_allclose(2 * np.pi / k, LAM, rtol=1e-2)
    # ℓ(a) = λ / s of the saturated s = 1 − ½ tanh(0.2) (bound off)
    exact = length_preserving_amplitude(saturate_stretch(np.array([0.9])), LAM,
                                        critical_strain)[0]
    np.testing.assert_allclose(kf.amp, exact, rtol=2e-2)
    assert np.all(kf.field.confidence == 1.0)
    # z̃ is the stripe pattern of ω: unit modulus, phase increments ≈ ω
    E = TriMesh(V0, F).E
    dphi = np.angle(kf.z[E[:, 1]] * np.conj(kf.z[E[:, 0]]) * np.exp(-1j * kf.omega))
    np.testing.assert_allclose(np.abs(kf.z), 1.0, atol=1e-12)
    assert np.abs(dphi).max() < 1e-6


def test_compression_along_an_oblique_direction(rectangle):
    V0, F, maker = rectangle
    d = np.array([np.cos(0.5), np.sin(0.5), 0.0])
    A = np.eye(3) - 0.15 * np.outer(d, d)                         # 15 % along d, rest intact
    kf = maker.keyframe(V0 @ A.T, LAM)
    K = kf.field.wave_vector
    cos = np.abs(K @ d) / np.linalg.norm(K, axis=1)
    assert np.degrees(np.arccos(np.minimum(cos, 1))).max() < 2.0
    np.testing.assert_allclose(kf.field.stretch, 0.85, rtol=1e-12)


def test_isotropic_compression_wrinkles_along_the_neighbours_direction(rectangle):
    """Both stretches 0.9: no direction of its own; with nothing else it takes the smoothest
    line field (coherent, full amplitude); beside an x-compression it takes x."""
    V0, F, maker = rectangle
    exact = _bounded(0.9)
    kf = maker.keyframe(V0 * [0.9, 0.9, 1.0], LAM)
    np.testing.assert_allclose(kf.amp, exact, rtol=1e-9)
    np.testing.assert_allclose(np.linalg.norm(kf.field.wave_vector, axis=1),
                               2 * np.pi * 0.9 / LAM, rtol=1e-9)
    V = V0 * [0.9, 1.0, 1.0]
    V[:, 1] = np.where(V0[:, 1] > 1.0, 1.0 + 0.9 * (V0[:, 1] - 1.0), V0[:, 1])
    kf = maker.keyframe(V, LAM)
    K = kf.field.wave_vector[V0[:, 1] > 1.3]
    assert np.degrees(np.arccos(np.abs(K[:, 0]) / np.linalg.norm(K, axis=1))).max() < 2.0
    np.testing.assert_allclose(kf.amp[V0[:, 1] > 1.3], exact, rtol=2e-2)


def test_disconnected_pieces_are_oriented_separately():
    V1, F1 = flat_grid(8, size=1.0, jitter=0.2)
    V0 = np.vstack([V1, V1 + [3.0, 0.0, 0.0]])
    F = np.vstack([F1, F1 + len(V1)])
    kf = keyframe_from_deformation(V0, F, V0 * [0.9, 1.0, 1.0], LAM)
    assert np.all(kf.field.confidence == 1.0)
    np.testing.assert_allclose(kf.amp, _bounded(0.9), rtol=2e-2)


@pytest.mark.parametrize("mode", ["length", "constant"])
def test_stretch_and_rigid_motion_give_no_wrinkles(rectangle, mode):
    V0, F, maker = rectangle
    for V in (V0 * [1.1, 1.0, 1.0], V0 @ _rotation(5).T + [1.0, 2.0, -3.0],
              V0 * [1.2, 1.05, 1.0]):
        kf = maker.keyframe(V, LAM, amplitude_mode=mode, amplitude=0.01)
        assert np.all(kf.amp == 0.0)


def test_constant_amplitude_masked_by_compression(rectangle):
    V0, F, maker = rectangle
    V = V0.copy()
    V[:, 0] = np.where(V0[:, 0] < 1.0, 0.9 * V0[:, 0], 0.9 + 1.1 * (V0[:, 0] - 1.0))
    kf = maker.keyframe(V, LAM, amplitude_mode="constant", amplitude=0.02)
    left, right = V0[:, 0] < 0.7, V0[:, 0] > 1.3
    np.testing.assert_allclose(kf.amp[left], soft_min(0.02, 0.2 * LAM), rtol=1e-12)
    assert np.all(kf.amp[right] == 0.0)


def test_wavelength_scale_and_mask(rectangle):
    V0, F, _ = rectangle
    maker = DeformationKeyframer(V0, F, max_fold_height=0.0)      # linear in λ and the mask
    V = V0 * [0.9, 1.0, 1.0]
    scale = np.where(V0[:, 1] < 1.0, 1.0, 2.0)
    mask = np.clip(V0[:, 0] / 2.0, 0.0, 1.0)
    kf = maker.keyframe(V, LAM, wavelength_scale=scale, mask=mask)
    base = maker.keyframe(V, LAM)
    K = vectors_from_omega(TriMesh(V, F), kf.omega)
    lam = 2 * np.pi / np.linalg.norm(K, axis=1)
    low, high = V0[:, 1] < 0.8, V0[:, 1] > 1.2
    np.testing.assert_allclose(lam[low], LAM, rtol=1e-2)
    np.testing.assert_allclose(lam[high], 2 * LAM, rtol=1e-2)
    scaled = maker.keyframe(V, LAM, wavelength_scale=scale)
    np.testing.assert_allclose(kf.amp, mask * scaled.amp, rtol=1e-12)   # the mask multiplies
    # the amplitude follows the local wavelength away from the step in λ (where the
    # stripe pattern must branch and its singularities fade the amplitude)
    far_low, far_high = V0[:, 1] < 0.5, V0[:, 1] > 1.5
    np.testing.assert_allclose(scaled.amp[far_low], base.amp[far_low], rtol=5e-2)
    np.testing.assert_allclose(scaled.amp[far_high], 2 * base.amp[far_high], rtol=5e-2)


# ------------------------------------------------------------------ cylinder
@pytest.mark.parametrize("tau", [0.1, -0.1])
def test_twist_gives_45_degree_wrinkles_of_the_twist_handedness(tube, tau):
    V0, F, maker = tube
    kf = maker.keyframe(_twist(V0, tau), 0.2)
    K = kf.field.wave_vector
    k = np.linalg.norm(K, axis=1)
    assert np.all(kf.amp > 0) and np.all(k > 0)
    angle = np.degrees(np.arccos(np.abs(K[:, 2]) / k))
    assert np.abs(angle - 45.0).max() < 5.0
    e_theta = np.stack([-V0[:, 1], V0[:, 0], 0 * V0[:, 0]], 1) / 0.5
    # the wave vector is across the crests: for a positive twist the material helix along
    # e_θ + e_z stretches and k ∥ ±(e_θ − e_z); reversing the twist mirrors it
    hand = np.sign(np.sum(K * e_theta, 1) * K[:, 2])
    assert np.all(hand == -np.sign(tau))


def test_bend_wrinkles_the_inner_side_only(tube):
    V0, F, maker = tube
    for curvature in (0.5, 1.0):
        kf = maker.keyframe(_bend(V0, curvature), 0.2)
        y = V0[:, 1]
        inner, outer = y > 0.25, y < 0.0
        assert np.all(kf.amp[inner] > 0)
        assert np.all(kf.amp[outer] == 0.0)
        # along the axis on the inner side, as the stretch 1 − y·κ says
        K = kf.field.wave_vector[inner]
        assert np.all(np.abs(K[:, 2]) / np.linalg.norm(K, axis=1) > np.cos(np.radians(5)))
        # the axial stretch 1 − κ·y averaged over the faces at the vertex (face centroids);
        # interior rows agree to 0.5 %, the two boundary rows to 1.3 % at κ = 1
        yc = np.repeat(V0[F, 1].mean(axis=1), 3)
        expect = np.bincount(F.ravel(), 1 - curvature * yc) / np.bincount(F.ravel())
        np.testing.assert_allclose(kf.field.stretch[inner], expect[inner], rtol=2e-2)


def _two_bone_skin(V, angle, width=0.3):
    """Linear blend skinning of two bones meeting at z = 1: the top bone rotates by ``angle``
    about the x axis through (0, 0, 1), towards +y; weights blend over |z − 1| < width."""
    w = np.clip((V[:, 2] - (1 - width)) / (2 * width), 0, 1)
    w = w * w * (3 - 2 * w)
    c, s = np.cos(angle), np.sin(angle)
    R = np.array([[1, 0, 0], [0, c, s], [0, -s, c]])
    P = (V - [0, 0, 1]) @ R.T + [0, 0, 1]
    return (1 - w)[:, None] * V + w[:, None] * P


@pytest.mark.parametrize("angle", [0.4, 0.8])
def test_two_bone_skin_wrinkles_the_inner_side_of_the_elbow(tube, angle):
    V0, F, maker = tube
    kf = maker.keyframe(_two_bone_skin(V0, angle), 0.2)
    y, band = V0[:, 1], np.abs(V0[:, 2] - 1) < 0.2
    assert np.all(kf.amp[band & (y > 0.3)] > 0)
    assert np.all(kf.amp[band & (y < 0)] == 0)
    assert np.all(kf.amp[np.abs(V0[:, 2] - 1) > 0.5] == 0)      # rigid parts: none


def test_generated_keyframes_interpolate_without_jumps():
    """Keyframes every 5 frames of a bending sleeve, CWF interpolation, Loop ×1: no fine
    vertex's displacement a·Re z̃ changes by more than the amplitude between frames."""
    V0, F = cylinder(24, 16, height=2.0, radius=0.5)
    frames = np.arange(0, 21, 5)
    pos = [_bend(V0, 0.1 + 0.4 * f / 20) for f in frames]
    kfs = keyframes_from_deformation(V0, F, frames, pos, 0.2)
    mesh = TriMesh(V0, F)
    seq = interpolate_keyframes(mesh, kfs)
    up = Upsampler(mesh, 1)
    D, A = [], []
    for i in range(len(seq)):
        r = up(seq.omega[i], seq.amp[i], seq.z[i])
        D.append(r.z.real)
        A.append(r.amp.max())
    D, A = np.array(D), np.array(A)
    assert A.min() > 0
    jump = np.abs(np.diff(D, axis=0)).max(axis=1)
    assert np.all(jump <= np.maximum(A[1:], A[:-1]))


# ------------------------------------------------------------------ seeding and API
def test_seeding_from_itself_is_a_fixed_point(tube):
    V0, F, maker = tube
    V = _bend(V0, 0.5)
    kf = maker.keyframe(V, 0.2)
    rotated = type(kf)(kf.frame, CWF(-kf.omega, kf.amp, np.conj(kf.z) * np.exp(0.7j)))
    again = maker.keyframe(V, 0.2, previous=rotated)
    np.testing.assert_array_equal(again.omega, -kf.omega)         # sign follows the seed
    # phase follows the seed: the conjugate pattern of −ω, same global phase as the seed
    w = kf.amp
    rot = np.angle(np.sum(w * again.z * np.conj(rotated.z)))
    assert abs(rot) < 1e-6
    np.testing.assert_allclose(again.z, rotated.z, atol=1e-5)
    plain = maker.keyframe(V, 0.2, previous=kf)
    np.testing.assert_allclose(plain.z, kf.z, atol=1e-8)
    np.testing.assert_array_equal(plain.omega, kf.omega)


def test_uncompressed_state_keeps_the_previous_pattern(tube):
    V0, F, maker = tube
    kf = maker.keyframe(_bend(V0, 0.5), 0.2)
    rest = maker.keyframe(V0.copy(), 0.2, previous=kf)
    assert np.all(rest.amp == 0)
    np.testing.assert_array_equal(rest.omega, kf.omega)
    np.testing.assert_array_equal(rest.z, kf.z)


def test_one_off_form_equals_the_keyframer(rectangle):
    V0, F, maker = rectangle
    V = V0 * [0.85, 1.0, 1.0]
    a = maker.keyframe(V, LAM, frame=7)
    b = keyframe_from_deformation(V0, F, V, LAM, frame=7)
    assert a.frame == b.frame == 7
    for x, y in ((a.omega, b.omega), (a.amp, b.amp), (a.z, b.z)):
        np.testing.assert_array_equal(x, y)
    cwf = a.cwf
    np.testing.assert_array_equal(cwf.full_z(), a.amp * a.z)


def test_errors(rectangle):
    V0, F, maker = rectangle
    n = len(V0)
    V = V0 * [0.9, 1.0, 1.0]
    with pytest.raises(CWFError, match=r"wavelength: expected a finite number > 0, got -1.0"):
        maker.keyframe(V, -1.0)
    with pytest.raises(CWFError, match=rf"V: expected shape \({n}, 3\), got \(3, 3\)"):
        maker.keyframe(V[:3], LAM)
    with pytest.raises(CWFError, match="amplitude_mode: expected one of length, constant, got 'area'"):
        maker.keyframe(V, LAM, amplitude_mode="area")
    with pytest.raises(CWFError, match="amplitude: required for amplitude_mode 'constant'"):
        maker.keyframe(V, LAM, amplitude_mode="constant")
    bad = np.ones(n)
    bad[5] = 1.5
    with pytest.raises(CWFError, match=r"mask: expected finite values >= 0 and <= 1, got 1.5 at vertex 5"):
        maker.keyframe(V, LAM, mask=bad)
    with pytest.raises(CWFError, match=r"wavelength_scale: expected finite values > 0, got 0.0 at vertex 2"):
        maker.keyframe(V, LAM, wavelength_scale=np.r_[1.0, 1.0, 0.0, np.ones(n - 3)])
    with pytest.raises(CWFError, match=rf"previous: omega: expected shape \({maker.mesh.n_edges},\)"):
        maker.keyframe(V, LAM, previous=type("K", (), dict(omega=np.zeros(2), amp=None, z=None))())
    with pytest.raises(CWFError, match="previous: expected a keyframe with omega, amp and z, got int"):
        maker.keyframe(V, LAM, previous=3)
    with pytest.raises(CWFError, match=r"critical_strain: expected a number in \[0, 1\), got 1.5"):
        DeformationKeyframer(V0, F, critical_strain=1.5)
    with pytest.raises(CWFError, match="frames: expected strictly increasing frames, got 5 then 5 \\(index 2\\)"):
        keyframes_from_deformation(V0, F, [0, 5, 5], [V, V, V], LAM)
    with pytest.raises(CWFError, match="positions: expected 2 frames of positions, got 1"):
        keyframes_from_deformation(V0, F, [0, 5], [V], LAM)
    with pytest.raises(CWFError, match=rf"positions\[1\]: expected shape \({n}, 3\)"):
        keyframes_from_deformation(V0, F, [0, 5], [V, V[:4]], LAM)
    with pytest.raises(Cancelled):
        keyframes_from_deformation(V0, F, [0, 5], [V, V], LAM, should_cancel=lambda: True)


def test_progress_reports_every_keyframe(rectangle):
    V0, F, _ = rectangle
    seen = []
    kfs = keyframes_from_deformation(V0, F, [1, 6], [V0 * [0.9, 1, 1], V0 * [0.8, 1, 1]], LAM,
                                     progress=lambda f, msg: seen.append(f))
    assert seen == [0.5, 1.0] and [k.frame for k in kfs] == [1, 6]
    assert kfs[1].amp.mean() > kfs[0].amp.mean() > 0
