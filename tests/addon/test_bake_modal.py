"""The modal bake operator's timer/Esc logic, driven with stand-in context and events (modal
operators cannot start in the bpy module: its timers never fire)."""
from types import SimpleNamespace

import bpy

from tests.addon.helpers import data_snapshot, plane_wave, sphere_object


class _WM:
    def __init__(self):
        self.calls = []

    def progress_update(self, f):
        self.calls.append(("progress", f))

    def progress_end(self):
        self.calls.append(("end",))

    def event_timer_remove(self, t):
        self.calls.append(("timer_removed", t))


def _fake(ext, ob, runner):
    reports = []
    op = SimpleNamespace(_runner=runner, _timer="T", _object_name=ob.name,
                         _input=ext.cwf_addon.bake.bake.gather(ob, frames=(1, 3), levels=1),
                         report=lambda kind, msg: reports.append((set(kind), msg)))
    cls = ext.operators.bake.CWF_OT_bake
    op.job_done = lambda ctx, result: cls.job_done(op, ctx, result)
    op.job_title, op.cancelled_text = cls.job_title, cls.cancelled_text
    status = []
    ctx = SimpleNamespace(window_manager=_WM(), scene=bpy.context.scene,
                          workspace=SimpleNamespace(status_text_set=status.append))
    return op, ctx, reports, status


def _modal(ext, op, ctx, event_type):
    return ext.operators.bake.CWF_OT_bake.modal(op, ctx, SimpleNamespace(type=event_type))


def test_modal_runs_job_and_writes_on_success(ext):
    jobs = ext.cwf_addon.bake.jobs
    ob, mesh = sphere_object(ext, level=1)
    ext.cwf_addon.api.add_keyframe(ob, 1, plane_wave(ext, mesh, (8, 0, 0)))
    inp_holder = {}

    def job(p, c):
        return ext.cwf_addon.bake.bake.compute(inp_holder["inp"], p, c)
    runner = jobs.JobRunner(job)
    op, ctx, reports, status = _fake(ext, ob, runner)
    inp_holder["inp"] = op._input
    assert _modal(ext, op, ctx, 'MOUSEMOVE') == {'PASS_THROUGH'}    # still running
    runner.start()
    runner.wait(60)
    assert _modal(ext, op, ctx, 'TIMER') == {'FINISHED'}
    assert ("timer_removed", "T") in ctx.window_manager.calls and status[-1] is None
    assert reports == [({'INFO'}, "Baked Base_wrinkles")]
    assert len(bpy.data.objects["Base_wrinkles"].data.shape_keys.key_blocks) == 4


def test_modal_esc_cancels_and_leaves_scene_unchanged(ext):
    jobs = ext.cwf_addon.bake.jobs
    ob, mesh = sphere_object(ext, level=1)
    ext.cwf_addon.api.add_keyframe(ob, 1, plane_wave(ext, mesh, (8, 0, 0)))
    before = data_snapshot()

    def slow_job(p, should_cancel):
        import time
        while not should_cancel():
            time.sleep(0.01)
        raise ext.core.Cancelled()
    runner = jobs.JobRunner(slow_job).start()
    op, ctx, reports, status = _fake(ext, ob, runner)
    assert _modal(ext, op, ctx, 'ESC') == {'RUNNING_MODAL'}
    runner.wait(30)
    assert _modal(ext, op, ctx, 'TIMER') == {'CANCELLED'}
    assert reports == [({'WARNING'}, "Bake cancelled")]
    assert data_snapshot() == before


def test_modal_reports_job_errors(ext):
    jobs = ext.cwf_addon.bake.jobs
    ob, mesh = sphere_object(ext, level=1)
    ext.cwf_addon.api.add_keyframe(ob, 1, plane_wave(ext, mesh, (8, 0, 0)))
    before = data_snapshot()

    def bad(p, c):
        raise ext.core.SolverError("interpolation: no descent after 50 iterations")
    runner = jobs.JobRunner(bad).start()
    runner.wait(30)
    op, ctx, reports, _ = _fake(ext, ob, runner)
    assert _modal(ext, op, ctx, 'TIMER') == {'CANCELLED'}
    assert reports == [({'ERROR'}, "interpolation: no descent after 50 iterations")]
    assert data_snapshot() == before
