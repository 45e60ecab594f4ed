"""core.deformation_sequence and friends: zero keyframes, refusals, adaptive placement,
per-patch alignment, the jump figure."""
import numpy as np
import pytest

from core.budget import BudgetError
from core.deformation import keyframes_from_deformation
from core.deformation_sequence import adaptive_frames
from core.errors import CWFError
from core.fields import plane_wave_omega
from core.jump import largest_jump
from core.keyframe_placement import check_deformation_budget, place_keyframes
from core.mesh import TriMesh
from core.phase_alignment import align_to_previous, wrinkled_patches

from .fixtures import flat_grid

LAM = 0.25


@pytest.fixture(scope="module")
def sheet():
    return flat_grid(10, size=2.0, jitter=0.2, seed=1)


def _squeeze(V0, s):
    return V0 * [s, 1.0, 1.0]


def test_a_sheet_at_rest_gives_zero_keyframes_with_the_wrinkled_phase(sheet):
    V0, F = sheet
    frames = np.arange(1, 9)
    pos = [V0 if f < 5 else _squeeze(V0, 1.0 - 0.03 * (f - 4)) for f in frames]
    kfs = keyframes_from_deformation(V0, F, frames, pos, LAM)
    first = kfs[4]                                              # frame 5: first wrinkled
    assert first.amp.max() > 0
    for k in kfs[:4]:
        assert np.all(k.amp == 0)                               # a valid zero keyframe
        np.testing.assert_array_equal(k.omega, first.omega)     # ω, z̃ of the nearest wrinkled
        np.testing.assert_array_equal(k.z, first.z)
    assert all(k.amp.max() > 0 for k in kfs[4:])
    rest = keyframes_from_deformation(V0, F, frames[:3], pos[:3], LAM)
    assert all(np.all(k.amp == 0) and np.all(k.omega == 0) for k in rest)   # nothing anywhere


@pytest.mark.parametrize("case, match", [
    ("short wavelength", r"frame 3: .*wave turns by .* use a longer wavelength"),
    ("huge constant", r"amplitude: 1e\+30 is more than the largest amplitude"),
    ("infinite position", r"frame 4: the deformed base has an invalid position at vertex 7"),
    ("huge position", r"frame 4: the deformed base has an invalid position at vertex 7"),
])
def test_refusals_name_the_frame_and_the_reason(sheet, case, match):
    V0, F = sheet
    pos = [_squeeze(V0, 0.9)] * 2
    kw = dict(wavelength=LAM)
    if case == "short wavelength":
        kw["wavelength"] = 1e-9
    elif case == "huge constant":
        kw.update(amplitude_mode="constant", amplitude=1e30)
    else:
        bad = pos[1].copy()
        bad[7, 1] = np.inf if case == "infinite position" else 1e39
        pos = [pos[0], bad]
    with pytest.raises(CWFError, match=match):
        keyframes_from_deformation(V0, F, [3, 4], pos, **kw)


def test_a_million_frames_are_refused_before_anything_is_allocated():
    with pytest.raises(CWFError, match="1,000,000 frames to sample"):
        check_deformation_budget(1000, 2000, 1_000_000, 1_000_000)
    with pytest.raises(BudgetError, match="50,000 frames × 100,000 vertices need about"):
        check_deformation_budget(100_000, 200_000, 50_000, 50_000)
    check_deformation_budget(1000, 2000, 70, 70)                 # an ordinary shot passes


def test_adaptive_placement_is_dense_where_the_strain_changes_fast(sheet):
    """Slow squeeze over frames 0-40, a fast one over 40-50 (contact), then still: the
    fast part gets keyframes every frame or two, the slow and still parts the largest gap."""
    V0, F = sheet
    s = np.concatenate([np.linspace(1.0, 0.97, 41), np.linspace(0.97, 0.7, 11)[1:],
                        np.full(20, 0.7)])
    frames = np.arange(s.size)
    idx = adaptive_frames(V0, F, frames, [_squeeze(V0, x) for x in s], max_gap=8,
                         tolerance=0.15)
    gaps = np.diff(idx)
    assert idx[0] == 0 and idx[-1] == s.size - 1 and gaps.max() <= 8
    fast = (idx[:-1] >= 40) & (idx[1:] <= 50)
    slow = idx[1:] <= 40
    still = idx[:-1] >= 51
    assert gaps[fast].size >= 4 and gaps[fast].max() <= 3
    assert gaps[slow].min() >= 4                                 # slow: sparse
    assert np.all(gaps[still][:-1] == 8)                          # still: the largest gap


def test_place_keyframes_bounds_the_change_between_keyframes():
    rng = np.random.default_rng(3)
    sig = np.cumsum(rng.uniform(0, 0.05, (60, 5)), axis=0) + 0j
    idx = place_keyframes(sig, max_gap=10, tolerance=0.2)
    for a, b in zip(idx[:-1], idx[1:]):
        if b - a > 1:
            assert np.abs(sig[b] - sig[a]).max() <= 0.2
        assert b - a <= 10
    with pytest.raises(CWFError, match="max_gap: expected an integer >= 1"):
        place_keyframes(sig, 0)


def test_each_wrinkled_patch_is_aligned_on_its_own():
    """Two separate wrinkled patches of one plane wave; the new keyframe has the same wave
    with each patch's phase turned differently (as two independent stripe solves give).
    The per-patch alignment restores both (no jump); one global phase cannot."""
    V0, F = flat_grid(20, size=2.0)
    mesh = TriMesh(V0, F)
    k = np.array([2 * np.pi / LAM, 0, 0])
    omega = plane_wave_omega(mesh, k)
    z0 = np.exp(1j * V0 @ k)
    left, right = V0[:, 0] < 0.7, V0[:, 0] > 1.3
    amp = np.where(left | right, 0.02, 0.0)
    labels, P = wrinkled_patches(mesh.E, amp)
    assert P == 2 and len(set(labels[left])) == 1 and labels[left][0] != labels[right][0]
    z1 = z0 * np.where(left, np.exp(0.4j), np.exp(2.5j))
    _, za, _, flip, n = align_to_previous(mesh, omega, z1, amp, (omega, amp, z0))
    assert n == 2 and not flip.any()
    on = amp > 0
    np.testing.assert_allclose(za[on], z0[on], atol=1e-12)
    w = mesh.vertex_areas * amp
    zg = z1 * np.exp(1j * np.angle(np.vdot(z1, w * z0)))       # one global phase
    jump = largest_jump(np.stack([(amp * z0).real, (amp * za).real]), amp).ratio
    jump_global = largest_jump(np.stack([(amp * z0).real, (amp * zg).real]), amp).ratio
    assert jump < 1e-9 < 0.5 < jump_global
    # a patch whose ω came out negated is conjugated back
    _, zc, _, flip, _ = align_to_previous(mesh, -omega, np.conj(z1),
                                          amp, (omega, amp, z0))
    assert flip[on].all()
    np.testing.assert_allclose(zc[on], z0[on], atol=1e-12)


def test_largest_jump():
    h = np.zeros((4, 3))
    h[2, 1] = 0.5
    j = largest_jump(h, np.full((4, 3), 1.0))
    assert (j.ratio, j.step, j.vertex, j.steps_over) == (0.5, 1, 1, 0)
    assert largest_jump(h).ratio == 1.0                       # relative to max |h|
    assert largest_jump(h[:1]).ratio == 0.0
    with pytest.raises(CWFError, match="heights: expected shape"):
        largest_jump(np.zeros(3))
