"""Bakes that look right by default: no fold-over (the limiter, bit-identical where nothing
flips), a collider, zero keyframes, islands without a source, the bake's report (API, CLI)."""
import subprocess
import sys
from pathlib import Path

import bpy
import numpy as np
import pytest

from tests.addon.helpers import ctx, new_object, plane_wave
from tests.core.fixtures import flat_grid
from tests.core.test_design_islands import _islands, island_polygons

ROOT = Path(__file__).resolve().parents[2]


def _api(ext):
    return ext.cwf_addon.api


def _crease_object(ext):
    """A V-shaped sheet: a deep concave crease along x = 0 (~60° opening)."""
    V, F = flat_grid(8, size=2.0)
    V = V - [1.0, 1.0, 0.0]
    V[:, 2] = np.abs(V[:, 0]) * 1.7
    return new_object(ext, V, F, name="Crease")


def _wave_keyframes(ext, ob, amp, frames=(1, 3)):
    api = _api(ext)
    mesh = ext.cwf_addon.mesh.bridge.mesh_to_trimesh(ob)
    for i, f in enumerate(frames):
        api.add_keyframe(ob, f, plane_wave(ext, mesh, (0, 2 * np.pi / 0.25, 0), amp=amp,
                                           phase0=0.3 * i))
    return mesh


def _flipped(ext, res):
    """Flipped fine triangles of each baked frame against the rest fine surface."""
    fo = ext.core.foldover
    Vf = res.Vf.astype(np.float64)
    F = res.Ff.astype(np.int64)
    n0 = fo._unit_rest_normals(Vf, F)
    out = []
    for P in res.positions:
        c = fo._face_cross(P.astype(np.float64), F)
        out.append(int(np.sum(np.einsum("ij,ij->i", c, n0)
                              <= fo.FLIP_THRESHOLD * np.linalg.norm(c, axis=1))))
    return out


def test_a_deep_crease_bakes_without_flipped_triangles(ext):
    scene = bpy.context.scene
    scene.frame_start, scene.frame_end = 1, 3
    ob = _crease_object(ext)
    ob.cwf.levels = 2
    _wave_keyframes(ext, ob, 0.12)
    assert ob.cwf.limit_foldover                             # on by default
    ob.cwf.limit_foldover = False
    off = _api(ext).bake_object(ob)
    raw = off[1]
    assert min(_flipped(ext, raw)) > 20                        # it does flip without
    assert off.report.quality.flipped == sum(_flipped(ext, raw))      # and says so
    assert off.report.quality.fixed == 0
    ob.cwf.limit_foldover = True
    out = _api(ext).bake_object(ob)
    res, report = out[1], out.report
    assert _flipped(ext, res) == [0, 0, 0]
    assert report.quality.flipped == 0 and report.quality.fixed >= 3 * 20
    assert report.quality.limited_regions >= 1
    # far from the crease the two bakes agree bit for bit
    far = np.abs(res.Vf[:, 0]) > 0.5
    assert np.array_equal(res.positions[:, far], raw.positions[:, far])


def test_the_limiter_changes_nothing_where_nothing_flips(ext):
    scene = bpy.context.scene
    scene.frame_start, scene.frame_end = 1, 3
    ob = _crease_object(ext)
    ob.cwf.levels = 1
    _wave_keyframes(ext, ob, 0.004)
    _, on = _api(ext).bake_object(ob)
    ob.cwf.limit_foldover = False
    _, off = _api(ext).bake_object(ob)
    assert np.array_equal(on.positions, off.positions)


def test_zero_keyframes_bake_from_frame_1(ext):
    """A sheet at rest for three keyframes, then wrinkled: bakes from frame 1, no
    displacement on the rest frames, monotone growth after."""
    scene = bpy.context.scene
    scene.frame_start, scene.frame_end = 1, 12
    ob = new_object(ext, *flat_grid(10), name="Cloth")
    ob.cwf.levels = 1
    api = _api(ext)
    mesh = ext.cwf_addon.mesh.bridge.mesh_to_trimesh(ob)
    w = plane_wave(ext, mesh, (2 * np.pi / 0.2, 0, 0), amp=0.01)
    zero = ext.core.cwf.CWF(np.zeros(mesh.n_edges), np.zeros(mesh.n_vertices),
                            np.ones(mesh.n_vertices, dtype=complex))
    for f in (1, 3, 6):
        api.add_keyframe(ob, f, zero)
    api.add_keyframe(ob, 12, w)
    out = api.bake_object(ob)
    res = out[1]
    d = np.linalg.norm(res.positions - res.Vf[None], axis=2).max(axis=1)
    assert np.all(d[:6] == 0.0)
    assert np.all(np.diff(d[5:]) > 0) and d[-1] > 0.005
    assert out.report.solved == 0 and out.report.cached == 0      # nothing to solve


def test_islands_without_a_source_do_not_move(ext):
    scene = bpy.context.scene
    scene.frame_start, scene.frame_end = 1, 1
    mesh = _islands()
    V, polys = island_polygons()                 # the n-gon as Blender holds it
    me = bpy.data.meshes.new("Letters")
    me.from_pydata(V.tolist(), [], polys)
    ob = bpy.data.objects.new("Letters", me)
    scene.collection.objects.link(ob)
    assert max(len(p.vertices) for p in me.polygons) == 48
    assert ext.cwf_addon.mesh.bridge.mesh_to_trimesh(ob).n_faces == mesh.n_faces
    ob.cwf.levels = 1
    with ctx(ob):
        bpy.ops.cwf.source_add(location=tuple(mesh.V[5]), direction=(0, 1, 0),
                               wavelength=0.1, amplitude=0.012, radius=3.0)
        bpy.ops.cwf.keyframe_add(frame=1, kind='DESIGNED')
    cwf = _api(ext).get_keyframe(ob, ob.cwf.keyframes[0])
    off = mesh.components != mesh.components[5]
    assert np.all(cwf.amp[off] == 0) and np.all(cwf.z[off] == 0)
    for preset in ("SINE", "FOLD", "CREASE", "RIDGE"):
        ob.cwf.profile = preset
        _, res = _api(ext).bake_object(ob)
        moved = np.linalg.norm(res.positions[0] - res.Vf, axis=1) > 0
        fine_island = _fine_components(res)
        on = np.unique(fine_island[moved])
        assert on.size == 1, preset                            # only the source's island
        assert np.any(moved)


def _fine_components(res):
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components
    F = res.Ff.astype(np.int64)
    n = res.Vf.shape[0]
    r = np.r_[F[:, 0], F[:, 1], F[:, 2]]
    c = np.r_[F[:, 1], F[:, 2], F[:, 0]]
    return connected_components(coo_matrix((np.ones(r.size), (r, c)), shape=(n, n)),
                                directed=False)[1]


def test_bake_report_counts_solved_and_cached_segments(ext):
    scene = bpy.context.scene
    scene.frame_start, scene.frame_end = 1, 5
    ob = new_object(ext, *flat_grid(8), name="Sheet")
    ob.cwf.levels = 1
    api = _api(ext)
    mesh = ext.cwf_addon.mesh.bridge.mesh_to_trimesh(ob)
    for i, f in enumerate((1, 3, 5)):
        api.add_keyframe(ob, f, plane_wave(ext, mesh, (20.0, 3.0 * i, 0), amp=0.01))
    first = api.bake_object(ob).report
    assert (first.solved, first.cached, first.frames) == (2, 0, 5)
    assert first.seconds > 0 and first.quality.frames == 5
    assert 0 < first.quality.amplitude_wavelength < 0.1
    assert first.quality.jump_frame in range(2, 6)
    again = api.bake_object(ob).report
    assert (again.solved, again.cached) == (0, 2)
    with pytest.raises(Exception):
        again.solved = 3                                      # frozen
    line = again.line()
    assert "\n" not in line and "2 from the cache" in line and "flipped triangles 0" in line


def test_cli_bake_prints_the_report_as_one_line(ext, tmp_path):
    scene = bpy.context.scene
    scene.frame_start, scene.frame_end = 1, 3
    ob = new_object(ext, *flat_grid(6), name="Sheet")
    ob.cwf.levels = 1
    api = _api(ext)
    mesh = ext.cwf_addon.mesh.bridge.mesh_to_trimesh(ob)
    for i, f in enumerate((1, 3)):
        api.add_keyframe(ob, f, plane_wave(ext, mesh, (20.0, 4.0 * i, 0), amp=0.01))
    src = tmp_path / "shot.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(src))
    out = tmp_path / "out.blend"
    r = subprocess.run([sys.executable, "-m", "cwf_addon", "bake", "--blend", str(src),
                        "--object", "Sheet", "--out", str(out), "--quiet"], cwd=ROOT,
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    lines = [x for x in r.stdout.splitlines() if x.startswith("quality:")]
    assert len(lines) == 1
    assert "segment(s) solved" in lines[0] and "flipped triangles 0" in lines[0]


def test_a_collider_keeps_the_wrinkles_out_of_the_body(ext):
    scene = bpy.context.scene
    scene.frame_start, scene.frame_end = 1, 2
    ob = new_object(ext, *flat_grid(10), name="Garment")
    ob.cwf.levels = 1
    api = _api(ext)
    mesh = ext.cwf_addon.mesh.bridge.mesh_to_trimesh(ob)
    for f in (1, 2):
        api.add_keyframe(ob, f, plane_wave(ext, mesh, (2 * np.pi / 0.25, 0, 0), amp=0.05))
    V, F = flat_grid(6, size=2.0)
    body = new_object(ext, V - [0.5, 0.5, 0.02], F, name="Body")   # 0.02 below, facing up
    body.modifiers.new("Collision", 'COLLISION')
    _, free = api.bake_object(ob)
    assert free.positions[..., 2].min() < -0.035
    ob.cwf.collider = body
    out = api.bake_object(ob)
    res = out[1]
    assert res.positions[..., 2].min() >= -0.02 - 1e-4
    assert out.report.quality.collider_limited > 0
    up = res.positions[..., 2] > 0.03                      # crests away from the body stay
    assert np.abs(res.positions[up] - free.positions[up]).max() < 0.05 * 0.3
    body.location.z = -1.0                                 # out of reach: the free bake
    _, far = api.bake_object(ob)
    assert np.array_equal(far.positions, free.positions)


def test_preview_and_scrub_limit_fold_over(ext):
    scene = bpy.context.scene
    scene.frame_start, scene.frame_end = 1, 3
    ob = _crease_object(ext)
    ob.cwf.levels = 2
    _wave_keyframes(ext, ob, 0.12)
    api = _api(ext)
    pv = api.update_preview(ob)
    out = api.bake_object(ob)
    res = out[1]
    P = np.empty(3 * len(pv.data.vertices), np.float32)
    pv.data.vertices.foreach_get("co", P)
    fake = type("R", (), {"Vf": res.Vf, "Ff": res.Ff, "positions": P.reshape(1, -1, 3)})
    assert _flipped(ext, fake) == [0]
    ob.cwf.limit_foldover = False
    api.update_preview(ob)
    pv.data.vertices.foreach_get("co", P)
    assert _flipped(ext, fake)[0] > 20
