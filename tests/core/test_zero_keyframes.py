"""Keyframes without wrinkles (a = 0) are keyframes: nothing is solved between two of them,
the wrinkles grow in from one with the wrinkled keyframe's ω and phase, and a segment that
still cannot be interpolated is refused naming its frames."""
import numpy as np
import pytest

from core.cwf import CWF, Keyframe
from core.errors import CWFError
from core.interpolation import interpolate_keyframes
from core.interpolation.segments import solve_segment, zero_segment_kind
from core.mesh import TriMesh
from core.subdivision import Upsampler
from tests.core.fixtures import flat_grid


@pytest.fixture(scope="module")
def sheet():
    V, F = flat_grid(10)
    return TriMesh(V, F)


def _wrinkled(mesh, amp=0.02):
    v = np.array([9.0, 2.0, 0.0])
    return CWF(mesh.d0 @ (mesh.V @ v), np.full(mesh.n_vertices, amp), np.exp(1j * (mesh.V @ v)))


def _zero(mesh, seed):
    """A hand-made zero keyframe: a = 0 with an arbitrary ω and z̃."""
    rng = np.random.default_rng(seed)
    return CWF(rng.normal(size=mesh.n_edges), np.zeros(mesh.n_vertices),
               np.exp(1j * rng.uniform(0, 6.28, mesh.n_vertices)))


def test_a_sheet_at_rest_then_wrinkled_bakes_from_frame_1(sheet):
    w = _wrinkled(sheet)
    kfs = [Keyframe(1, _zero(sheet, 1)), Keyframe(5, _zero(sheet, 2)),
           Keyframe(9, _zero(sheet, 3)), Keyframe(17, w)]
    seq = interpolate_keyframes(sheet, kfs)
    assert seq.frames[0] == 1 and seq.frames[-1] == 17
    per = seq.stats["segments"]
    assert [p.get("zero_keyframes") for p in per] == ["rest", "rest", "grow"]
    assert all(p["iterations"] == 0 for p in per)
    rest = seq.frames <= 9
    assert np.all(seq.amp[rest] == 0.0)                    # exactly nothing moves
    up = Upsampler(sheet, 1)
    for i in np.flatnonzero(rest):
        r = up(seq.omega[i], None, seq.amp[i] * seq.z[i])
        assert np.all(r.z == 0)                            # zero displacement on rest frames
    grow = np.flatnonzero(seq.frames >= 9)
    peak = [np.abs(up(seq.omega[i], None, seq.amp[i] * seq.z[i]).z).max() for i in grow]
    assert np.all(np.diff(peak) > 0) and peak[0] == 0.0    # monotone growth after
    np.testing.assert_allclose(peak[-1], 0.02, rtol=0.05)
    inner = (seq.frames > 9) & (seq.frames < 17)
    assert np.array_equal(seq.omega[inner], np.broadcast_to(w.omega, seq.omega[inner].shape))
    assert np.array_equal(seq.z[inner], np.broadcast_to(w.z, seq.z[inner].shape))
    t = (seq.frames[inner] - 9) / 8.0
    np.testing.assert_allclose(seq.amp[inner], t[:, None] * w.amp, rtol=0, atol=1e-15)


def test_wrinkles_fade_out_into_a_zero_keyframe(sheet):
    w = _wrinkled(sheet)
    sol = solve_segment(sheet, Keyframe(0, w), Keyframe(6, _zero(sheet, 4)))
    assert sol.stats["zero_keyframes"] == "fade" and sol.stats["iterations"] == 0
    assert np.array_equal(sol.z[:-1], np.broadcast_to(w.z, sol.z[:-1].shape))


def test_kinds():
    z = Keyframe(0, CWF(np.zeros(1), np.zeros(3), np.ones(3)))
    w = Keyframe(1, CWF(np.zeros(1), np.array([0, 1e-30, 0]), np.ones(3)))
    assert zero_segment_kind(z, z) == "rest"
    assert zero_segment_kind(z, w) == "grow" and zero_segment_kind(w, z) == "fade"
    assert zero_segment_kind(w, w) is None


def test_a_segment_without_waves_is_refused_naming_its_frames(sheet):
    flat = CWF(np.zeros(sheet.n_edges), np.full(sheet.n_vertices, 0.01),
               np.ones(sheet.n_vertices, dtype=complex))
    with pytest.raises(CWFError, match="keyframes at frames 3 and 8: no wave"):
        interpolate_keyframes(sheet, [Keyframe(3, flat), Keyframe(8, flat)])
