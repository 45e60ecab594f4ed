"""Resolution- and scale-independent interpolation (issue 13 item 3, core.interpolation.resolution).

The same wrinkle motion on the same shape modelled finer or in other units: a plane wave
turning by 60° over 9 frames on a flat 8 × 8 grid and its Loop ×1 / ×2 refinements (81, 289,
1,089 vertices; keyframes are the exact plane waves sampled on each mesh), compared at the
finest level (coarse solves upsampled by CWF Loop), and the same problem scaled.
"""
import numpy as np
import pytest
from scipy.spatial import cKDTree

from core.cwf import CWF, Keyframe
from core.errors import CWFError
from core.interpolation import SpaceTimeObjective, interpolate_keyframes
from core.interpolation.resolution import REFERENCE_AREA, resolution_scale
from core.mesh import TriMesh
from core.subdivision import Upsampler
from tests.core.fixtures import bunny, flat_grid

K, TURN, WAVE = 9, np.deg2rad(60.0), 12.0          # frames, rotation, |k| in rad / unit


def _keyframes(mesh, positions=None):
    """Plane waves e^{i k·x} at frame 0 and turned by TURN at frame K−1 (ω = d0(k·x))."""
    X = mesh.V if positions is None else positions
    out = []
    for frame, th in ((0, 0.0), (K - 1, TURN)):
        ph = X @ (WAVE * np.array([np.cos(th), np.sin(th), 0.0]))
        out.append(Keyframe(frame, CWF(mesh.d0 @ ph, np.ones(mesh.n_vertices), np.exp(1j * ph))))
    return out


@pytest.fixture(scope="module")
def levels():
    """[(mesh, {resolution: Sequence})] for Loop levels 0, 1, 2 of the grid."""
    V, F = flat_grid(n=8, size=1.0)
    base = TriMesh(V, F)
    meshes = [base] + [TriMesh(Upsampler(base, L).V, Upsampler(base, L).F) for L in (1, 2)]
    return [(m, {res: interpolate_keyframes(m, _keyframes(m), resolution=res)
                 for res in (True, False)}) for m in meshes]


def _difference(levels, L, res):
    """Mean over frames of mean |z_L↑ − z_2| / mean |z_2| (level L upsampled to level 2)."""
    mesh, seqs = levels[L]
    fine = levels[2][0]
    up = Upsampler(mesh, 2 - L)
    idx = cKDTree(up.V).query(fine.V)[1]          # the vertex order of the two level-2 meshes
    seq, ref = seqs[res], levels[2][1][res]
    rel = [np.abs(up(seq.omega[i], None, seq.full_z()[i]).z[idx] - ref.full_z()[i]).mean()
           / np.abs(ref.full_z()[i]).mean() for i in range(K)]
    return float(np.mean(rel))


def test_refined_meshes_give_the_same_motion(levels):
    # resolution ratios: the motion converges under refinement (measured 0.028 and 0.006)
    d0, d1 = _difference(levels, 0, True), _difference(levels, 1, True)
    assert d0 < 0.05 and d1 < 0.015
    assert d1 < 0.5 * d0
    # the literal objective loses the Knöppel term ×4 per level: another motion (0.52, 0.25)
    assert _difference(levels, 0, False) > 5 * d0
    assert _difference(levels, 1, False) > 10 * d1


def test_refined_meshes_take_the_same_newton_count(levels):
    counts = [seqs[True].stats["iterations"] for _, seqs in levels]
    assert all(0.7 * counts[0] <= c <= 1.3 * counts[0] for c in counts), counts


@pytest.mark.parametrize("scale", [0.01, 100.0])
def test_model_units_do_not_change_the_motion(levels, scale):
    mesh, seqs = levels[0]
    small = TriMesh(scale * mesh.V, mesh.F)
    seq = interpolate_keyframes(small, _keyframes(small, positions=mesh.V), resolution=True)
    ref = seqs[True]
    # the same Newton path up to round-off: the energy scale hides the units from the
    # solver's absolute tolerances (without it, ×0.01 stopped early with z̃ 0.02 away)
    assert abs(seq.stats["iterations"] - ref.stats["iterations"]) <= 2
    assert np.abs(seq.z - ref.z).max() < 1e-6
    assert seq.stats["energy"] == pytest.approx(ref.stats["energy"], rel=1e-9)


def test_resolution_scale_is_one_on_the_bunny_and_follows_the_area():
    V, F = bunny()
    b = TriMesh(V, F)
    assert resolution_scale(b) == pytest.approx(1.0, rel=1e-5)
    assert resolution_scale(TriMesh(3.0 * V, F)) == pytest.approx(resolution_scale(b) / 9,
                                                                  rel=1e-12)
    assert REFERENCE_AREA == pytest.approx(float(b.face_areas.sum()), rel=1e-5)


def test_energy_scale_multiplies_every_term_and_keeps_one_exact(levels):
    mesh, seqs = levels[0]
    seq = seqs[True]
    from core.interpolation import KeyframeTrack
    kfs = _keyframes(mesh)
    track = KeyframeTrack(mesh, [k.frame for k in kfs], [k.cwf.omega for k in kfs],
                          [k.cwf.amp for k in kfs], [k.cwf.z for k in kfs])
    one = SpaceTimeObjective(mesh, track)
    three = SpaceTimeObjective(mesh, track, energy_scale=3.0)
    Z = seq.z
    assert three.energy(Z) == pytest.approx(3.0 * one.energy(Z), rel=1e-12)
    assert np.array_equal(SpaceTimeObjective(mesh, track, energy_scale=1.0).kappa, one.kappa)
    for bad in (0.0, -1.0, np.inf, np.nan):
        with pytest.raises(CWFError, match="energy_scale: expected a positive finite number"):
            SpaceTimeObjective(mesh, track, energy_scale=bad)
