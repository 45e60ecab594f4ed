"""The bake's time model (cwf_addon.bake.cost_model, cost_segments): scaling, monotonicity,
cached and fading segments, the timed probes, and the estimate the Bake panel shows."""
import time

import numpy as np
import pytest

bpy = pytest.importorskip("bpy")

from tests.addon.helpers import grid_object, plane_wave  # noqa: E402


def test_twice_the_frames_about_twice_the_solve(ext):
    m = ext.cwf_addon.bake.cost_model
    for n, change in ((400, 0.0), (3000, 0.8), (20000, 2.0)):
        one = m.segment_seconds(n, 22, change)
        two = m.segment_seconds(n, 42, change)          # twice the 20 inner frames
        assert one > 0 and 1.8 < two / one < 2.5
        seg = m.Segment(22, change)
        assert m.solve_seconds(n, [seg, seg]) == pytest.approx(2 * one, rel=1e-12)


def test_solve_grows_with_mesh_frames_and_change(ext):
    m = ext.cwf_addon.bake.cost_model
    base = m.segment_seconds(1000, 11, 0.5)
    assert m.segment_seconds(2000, 11, 0.5) > 2.0 * base * 0.999   # ≥ linear in vertices
    assert m.segment_seconds(1000, 21, 0.5) > base
    assert m.segment_seconds(1000, 11, 1.5) > base
    # the phase change saturates at π (a mean |Δφ| beyond it is not more work)
    assert m.segment_seconds(1000, 11, 10.0) == m.segment_seconds(1000, 11, np.pi)


def test_cached_fading_and_keyframe_only_segments_cost_nothing(ext):
    m, cost = ext.cwf_addon.bake.cost_model, ext.cwf_addon.bake.cost
    assert m.segment_seconds(5000, 41, 1.0, cached=True) == 0.0
    # two keyframes, no unknowns: only the set-up, the same whatever the change
    assert 0 < m.segment_seconds(5000, 2, 1.0) == m.segment_seconds(5000, 2, 0.0)
    assert m.segment_seconds(5000, 2, 1.0) < m.segment_seconds(5000, 3, 1.0) / 10
    segs = [m.Segment(41, 1.0, cached=True), m.Segment(21, 0.5, zero=True)]
    assert m.solve_seconds(5000, segs) == 0.0
    solved = cost.estimate_bake(5000, 1, 60, 60, segments=[[m.Segment(41, 1.0)]])
    cached = cost.estimate_bake(5000, 1, 60, 60, segments=[segs])
    assert cached.parts["solve"] == 0.0 and solved.parts["solve"] > 0
    assert cached.seconds == pytest.approx(solved.seconds - solved.parts["solve"], rel=1e-12)
    assert cached.bytes == solved.bytes


def test_probes_are_timed_once_per_process(ext):
    m = ext.cwf_addon.bake.cost_model
    m.clear_probes()
    t = time.process_time()
    cg, up = m.cg_step_seconds(), m.upsample_seconds()
    first = time.process_time() - t
    assert 1e-11 < cg < 1e-5 and 1e-10 < up < 1e-4     # seconds per unknown / fine vertex
    t = time.process_time()
    assert (m.cg_step_seconds(), m.upsample_seconds()) == (cg, up)
    assert time.process_time() - t < max(first / 10, 1e-3)
    assert first < 2.0                                   # a probe is milliseconds
    m.clear_probes()
    assert m.cg_step_seconds() > 0 and "cg" in m._PROBES


def _two_keyframes(ext, n=8, frames=(1, 21)):
    ob = grid_object(ext, n=n)
    mesh = ext.cwf_addon.mesh.bridge.mesh_to_trimesh(ob)
    api = ext.cwf_addon.api
    api.add_keyframe(ob, frames[0], plane_wave(ext, mesh, (20, 0, 0)))
    api.add_keyframe(ob, frames[1], plane_wave(ext, mesh, (14, 14, 0)))
    return ob, mesh


def test_object_segments_measure_the_phase_change(ext):
    ob, mesh = _two_keyframes(ext)
    cs, m = ext.cwf_addon.bake.cost_segments, ext.cwf_addon.bake.cost_model
    (seg,) = cs.layer_segments(ob, ob.cwf.layer, np.arange(1, 22))
    dphi = np.abs(np.angle(np.exp(1j * (mesh.V @ np.array([-6.0, 14.0, 0.0])))))
    assert seg.frames == 21 and not (seg.cached or seg.zero or seg.edit)
    assert seg.change == pytest.approx(dphi.mean(), rel=1e-9)
    ob.cwf.layer.solve_every = 4                         # guide frames: ⌈20/4⌉ + 1
    (seg4,) = cs.layer_segments(ob, ob.cwf.layer, np.arange(1, 22))
    assert seg4.frames == 6
    assert m.solve_seconds(mesh.n_vertices, [seg4]) < m.solve_seconds(mesh.n_vertices, [seg])


def test_a_baked_segment_is_estimated_from_the_cache(ext):
    """After a bake the object's cache holds its segment: the estimate's solve is 0, and the
    Bake panel's line shows the remaining time; a changed keyframe costs the solve again."""
    ob, mesh = _two_keyframes(ext)
    api, cost = ext.cwf_addon.api, ext.cwf_addon.bake.cost
    frames = np.arange(1, 22)
    before = cost.estimate_object(ob, frames, 1)
    assert before.parts["solve"] > 0
    api.bake_object(ob, workers=1)
    after = cost.estimate_object(ob, frames, 1)
    assert after.parts["solve"] == 0.0 and after.seconds < before.seconds
    text, fits = ext.panels.bake.estimate_text(ob, bpy.context.scene)
    assert fits and cost.format_seconds(after.seconds) in text
    api.set_keyframe_arrays(ob, 1, plane_wave(ext, mesh, (0, 20, 0)))
    again = cost.estimate_object(ob, frames, 1)
    assert again.parts["solve"] > 0


def test_the_command_line_prints_the_estimate(ext, tmp_path, capsys):
    """``bake`` prints the same estimate line as the Bake panel's (none with --quiet)."""
    ob, _ = _two_keyframes(ext)
    name = ob.name
    bpy.context.scene.frame_start, bpy.context.scene.frame_end = 1, 21
    path = tmp_path / "two.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(path))
    est = ext.cwf_addon.bake.cost.estimate_object(ob, np.arange(1, 22), ob.cwf.levels)
    cli = ext.cwf_addon.cli
    capsys.readouterr()
    assert cli.main(["bake", "--blend", str(path), "--object", name,
                     "--out", str(tmp_path / "out.blend")]) == 0
    out = capsys.readouterr().out
    line = next(x for x in out.splitlines() if x.startswith("estimate: "))
    assert line.startswith(f"estimate: about {ext.core.budget.format_size(est.bytes)}, ")
    assert line.endswith(" of CPU time")
    assert cli.main(["bake", "--blend", str(path), "--object", name, "--quiet",
                     "--out", str(tmp_path / "out2.blend")]) == 0
    assert "estimate: " not in capsys.readouterr().out
