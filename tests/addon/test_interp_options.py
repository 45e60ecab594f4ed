"""Typed interpolation options (cwf_addon.bake.interp_options): frozen values whose core
keyword arguments and segment-cache keys are those of the keyword dict the bake threaded
from ``segments.bake_options`` before them (computed here by hand, the old way), and the
estimate's solved-frame count by the solve's own guide-frame rule."""
import dataclasses
import inspect

import bpy
import numpy as np
import pytest

from tests.addon.helpers import painted_group, plane_wave, sphere_object

FRAMES = (1, 4, 13)
_RUN = ("cache", "parallel", "workers", "progress", "should_cancel", "prune", "name", "rate")
_SOLVE = ("ratios", "method", "solver", "solver_options", "resolution")


@pytest.fixture(autouse=True)
def fresh_session_cache(ext, tmp_path, monkeypatch):
    monkeypatch.setitem(ext.cwf_addon.bake.cache_files._state, "session_root", tmp_path / "s")


def _scene(ext, every=2):
    """A sphere with three imported keyframes (two segments), a painted region, Solve
    Every ``every`` Frames."""
    ob, mesh = sphere_object(ext, level=2)
    ob.cwf.levels = 1
    scene = bpy.context.scene
    scene.frame_start, scene.frame_end = FRAMES[0], FRAMES[-1]
    for f, a in zip(FRAMES, (0.0, 0.7, 1.4)):
        k = 4.0 * np.array([np.cos(a), np.sin(a), 0.3])
        ext.cwf_addon.api.add_keyframe(ob, f, plane_wave(ext, mesh, k, amp=0.01), mesh=mesh)
    painted_group(ob, "R")
    ext.cwf_addon.api.add_region(ob, "R")
    ob.cwf.layer.solve_every = every
    return ob


def _old_options(ext, ob, mesh):
    """The keyword dict ``segments.bake_options`` built for the active layer, by hand."""
    layer = ob.cwf.layer
    return {"regions": [ext.cwf_addon.authoring.regions.region_of(ob, r, mesh)
                        for r in layer.regions],
            "every": int(layer.solve_every),
            "resolution": bool(layer.use_resolution_ratios),
            "solver_options": dict(ext.cwf_addon.bake.segments.SOLVER_OPTIONS),
            "cache": ext.cwf_addon.bake.cache_files.cache_folder(ob),
            "name": ext.cwf_addon.data.layers.layer_name(ob, layer),
            "workers": ext.cwf_addon.preferences.segment_workers()}


def _old_keys(ext, mesh, keyframes, options):
    """Segment keys of ``options`` (a keyword dict) as the dict-threading bake computed them:
    run keys filtered out, ``region`` for every segment or per-segment ``regions``."""
    core, seg = ext.core, ext.cwf_addon.bake.segments
    options = {k: v for k, v in options.items() if k not in _RUN}
    regions, every = options.pop("regions", None), options.pop("every", 1)
    kfs = [core.cwf.Keyframe(int(f), c) for f, c in keyframes]
    n = len(kfs) - 1
    if "region" in options:
        labels = [options.pop("region")] * n
    elif regions:
        labels = [core.interpolation.changed_region_labels(mesh, kfs[s], kfs[s + 1], regions)
                  for s in range(n)]
    else:
        labels = [None] * n
    guides = [seg.guide_count(kfs[s + 1].frame - kfs[s].frame, every) for s in range(n)]
    return [core.interpolation.segment_key(
        mesh, kfs[s], kfs[s + 1], region=labels[s], guide_frames=guides[s],
        **{k: options[k] for k in _SOLVE if k in options}) for s in range(n)]


def _defaults(fn):
    return {k: p.default for k, p in inspect.signature(fn).parameters.items()
            if p.default is not inspect.Parameter.empty}


def test_options_and_tasks_are_frozen(ext):
    io = ext.cwf_addon.bake.interp_options
    opts = io.InterpOptions(every=3)
    with pytest.raises(dataclasses.FrozenInstanceError):
        opts.every = 4
    other = dataclasses.replace(opts, prune=False)
    assert (opts.prune, other.prune, other.every) == (True, False, 3)
    task = io.SegmentTask(kf_a=None, kf_b=None)
    with pytest.raises(dataclasses.FrozenInstanceError):
        task.guide_frames = 2
    with pytest.raises(ext.core.CWFError, match="unknown option 'stats_out'"):
        io.InterpOptions.from_mapping({"stats_out": {}})
    given = io.InterpOptions.from_mapping({"region": None, "regions": ["R"], "every": 2})
    assert given.region_labels is None and given.edit_regions == () and given.every == 2
    assert io.InterpOptions.from_mapping({"regions": ["R"]}).edit_regions == ("R",)


def test_a_layers_options_give_the_core_the_keywords_of_the_old_dict(ext, monkeypatch):
    ob = _scene(ext)
    inp = ext.cwf_addon.bake.bake.gather(ob)
    mesh = ext.core.TriMesh(inp.V, inp.F)
    opts = inp.layers[0].interp_options
    old = _old_options(ext, ob, mesh)
    interp = ext.core.interpolation
    key_defaults = _defaults(interp.segment_key)
    assert opts.key_kwargs() == {k: old.get(k, key_defaults[k]) for k in _SOLVE}
    assert (opts.every, opts.cache, opts.name, opts.workers, opts.prune, opts.rate) == (
        old["every"], old["cache"], old["name"], old["workers"], True, None)
    assert len(opts.edit_regions) == len(old["regions"]) == 1

    calls = []

    class Stop(Exception):
        pass

    def record(mesh, kfs, **kw):
        calls.append(kw)
        raise Stop
    monkeypatch.setattr(interp, "interpolate_keyframes", record)
    kfs = list(inp.layers[0].keyframes)
    seg = ext.cwf_addon.bake.segments
    with pytest.raises(Stop):
        seg.interpolate_range(mesh, kfs, inp.frames, None, lambda: False, opts)
    # the call the dict-threading bake made: its named run options taken out, the rest
    # passed through, ``parallel`` defaulted
    rest = {k: v for k, v in old.items()
            if k not in ("regions", "every", "cache", "prune", "name", "rate")}
    rest.setdefault("parallel", seg.PARALLEL)
    core_defaults = _defaults(ext.core.interpolation.interpolate.interpolate_keyframes)
    want = {**core_defaults, **rest, "cache": old["cache"], "progress": None}
    got = {**core_defaults, **calls[0]}
    assert got.pop("should_cancel")() is False
    want.pop("should_cancel")
    assert len(got.pop("region")) == 2 and got.pop("guide_frames") == [3, 6]
    want.pop("region"), want.pop("guide_frames")
    assert got == want


def test_segment_keys_are_the_old_dicts(ext):
    ob = _scene(ext)
    inp = ext.cwf_addon.bake.bake.gather(ob)
    mesh = ext.core.TriMesh(inp.V, inp.F)
    seg, io = ext.cwf_addon.bake.segments, ext.cwf_addon.bake.interp_options
    kfs = list(inp.layers[0].keyframes)
    old = _old_keys(ext, mesh, kfs, _old_options(ext, ob, mesh))
    assert len(set(old)) == 2
    assert seg.layer_keys(mesh, kfs, inp.layers[0].interp_options) == set(old)
    _, tasks, keys = seg.segment_tasks_of(inp)
    assert keys == old and all(isinstance(t, io.SegmentTask) for t in tasks)
    assert [ext.core.interpolation.segment_key(mesh, **{k: v for k, v in t.kwargs().items()
                                                        if k != "weights"})
            for t in tasks] == old
    assert [t.guide_frames for t in tasks] == [3, 6]
    # the reference data's form: one region for every segment, the exact stops
    ck = ext.core.cwf.Keyframe
    labels = ext.core.interpolation.changed_region_labels(
        mesh, ck(1, kfs[0][1]), ck(4, kfs[1][1]),
        list(inp.layers[0].interp_options.edit_regions))
    for region in (None, labels):
        given = {"ratios": (800.0, 900.0), "resolution": False, "solver_options": None,
                 "region": region, "every": 3}
        want = _old_keys(ext, mesh, kfs, given)
        assert seg.layer_keys(mesh, kfs, io.InterpOptions.from_mapping(given)) == set(want)
        layer = seg.bake_options(ob, mesh, given)
        assert layer.edit_regions == () and layer.region_labels is region
        assert seg.layer_keys(mesh, kfs, layer) == set(want)


def test_core_tasks_round_trip_through_segment_task(ext):
    ob = _scene(ext, every=1)
    inp = ext.cwf_addon.bake.bake.gather(ob)
    mesh = ext.core.TriMesh(inp.V, inp.F)
    io = ext.cwf_addon.bake.interp_options
    kfs = [ext.core.cwf.Keyframe(int(f), c) for f, c in inp.layers[0].keyframes]
    _, core_tasks = ext.core.interpolation.segment_tasks(mesh, kfs, region=None,
                                                         solver_options=None)
    for d in core_tasks:
        t = io.SegmentTask.from_core(d)
        assert t.kwargs().keys() == d.keys()
        assert all(t.kwargs()[k] is d[k] for k in d)
        np.testing.assert_array_equal(t.frames, np.arange(d["kf_a"].frame, d["kf_b"].frame + 1))


def test_the_estimate_counts_the_frames_the_solve_solves(ext):
    """cost.solved_frames uses segments.guide_count per segment: with keyframes 1, 4, 13
    solved every 4th frame the solve solves 2 + 4 frames sharing frame 4 (the whole-range
    count ⌈12/4⌉ + 1 = 4 missed the short segment's own keyframes)."""
    cost, seg = ext.cwf_addon.bake.cost, ext.cwf_addon.bake.segments
    assert [seg.guide_count(3, 4), seg.guide_count(9, 4)] == [2, 4]
    assert cost.solved_frames(FRAMES, 4) == 5
    assert cost.solved_frames(FRAMES, 1) == 13 and cost.solved_frames([7], 3) == 0
    assert cost.solved_frames([1, 120], 8) == 16 and cost.solved_frames([1, 3, 5], 2) == 3
    assert not hasattr(cost, "guide_frames")
