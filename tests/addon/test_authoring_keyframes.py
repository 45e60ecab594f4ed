"""Keyframe operators and the timeline-marker sync (bpy module)."""
import bpy
import pytest

from tests.addon.helpers import ctx, designed, grid_object, keys, markers


def test_add_at_current_frame_remove_and_markers(ext):
    ob = grid_object(ext)
    bpy.context.scene.frame_set(7)
    designed(ext, ob, frame=-1)                  # -1: the current frame
    designed(ext, ob, frame=3)
    assert keys(ob) == [(3, 'DESIGNED'), (7, 'DESIGNED')]      # sorted by frame
    uids = [k.uid for k in ob.cwf.keyframes]
    assert markers() == sorted([(f"cwf:Grid:{uids[0]}", 3), (f"cwf:Grid:{uids[1]}", 7)])
    with ctx(ob):
        assert bpy.ops.cwf.keyframe_remove(index=1) == {'FINISHED'}
    assert keys(ob) == [(3, 'DESIGNED')]
    assert markers() == [(f"cwf:Grid:{uids[0]}", 3)]


def test_duplicate_copies_arrays_and_adds_a_marker(ext):
    ob = grid_object(ext)
    designed(ext, ob, frame=5)
    with ctx(ob):
        bpy.ops.cwf.keyframe_duplicate(index=0)              # next free frame: 6
        bpy.ops.cwf.keyframe_duplicate(index=0, frame=2)
    assert [f for f, _ in keys(ob)] == [2, 5, 6]
    st = ext.cwf_addon.data.storage
    a = [st.get_keyframe_arrays(ob, i) for i in range(3)]
    for c in a[1:]:
        assert (c.omega == a[0].omega).all() and (c.z == a[0].z).all()
    assert sorted(f for _, f in markers()) == [2, 5, 6]
    with ctx(ob), pytest.raises(RuntimeError, match="already has a keyframe at frame 6"):
        bpy.ops.cwf.keyframe_duplicate(index=0, frame=6)
    assert [f for f, _ in keys(ob)] == [2, 5, 6]


def test_moving_a_marker_moves_the_keyframe_and_back(ext):
    ob = grid_object(ext)
    designed(ext, ob, frame=1)
    designed(ext, ob, frame=10)
    scene = bpy.context.scene
    uid10 = ob.cwf.keyframes[1].uid
    scene.timeline_markers[f"cwf:Grid:{uid10}"].frame = 4     # the user drags the marker
    bpy.context.view_layer.update()                           # depsgraph handler syncs
    assert keys(ob) == [(1, 'DESIGNED'), (4, 'DESIGNED')]
    with ctx(ob):                                             # the keyframe moves its marker
        bpy.ops.cwf.keyframe_move(index=0, frame=20)
    assert [f for f, _ in keys(ob)] == [4, 20]
    assert ob.cwf.keyframes[1].frame == 20 and ob.cwf.active_keyframe == 1
    assert dict(markers())[f"cwf:Grid:{ob.cwf.keyframes[1].uid}"] == 20
    # editing the frame field directly (the UI list) is picked up by the sync operator too
    ob.cwf.keyframes[0].frame = 8
    with ctx(ob):
        bpy.ops.cwf.keyframe_sync()
    assert dict(markers())[f"cwf:Grid:{uid10}"] == 8
    # typed in the list onto the other keyframe's frame: refused, and the list stays sorted.
    # (A UI edit sends a depsgraph update; a Python assignment does not, so call the handler.)
    handler = ext.cwf_addon.data.ui_state.on_depsgraph_update
    assert handler in bpy.app.handlers.depsgraph_update_post
    ob.cwf.keyframes[1].frame = 8
    handler(bpy.context.scene)
    assert [f for f, _ in keys(ob)] == [8, 20]
    ob.cwf.keyframes[1].frame = 2
    handler(bpy.context.scene)
    assert [f for f, _ in keys(ob)] == [2, 8] and ob.cwf.keyframes[1].uid == uid10


def test_marker_onto_another_keyframe_is_refused_and_stale_markers_removed(ext):
    ob = grid_object(ext)
    designed(ext, ob, frame=1)
    designed(ext, ob, frame=10)
    scene = bpy.context.scene
    u1, u10 = (k.uid for k in ob.cwf.keyframes)
    scene.timeline_markers[f"cwf:Grid:{u10}"].frame = 1
    scene.timeline_markers.new("cwf:Grid:999", frame=30)      # no such keyframe
    scene.timeline_markers.new("user marker", frame=30)
    scene.timeline_markers.remove(scene.timeline_markers[f"cwf:Grid:{u1}"])
    scene.timeline_markers.new("cwf:Gone:1", frame=3)          # its object was deleted
    ext.cwf_addon.authoring.markers.sync_all(scene)
    assert keys(ob) == [(1, 'DESIGNED'), (10, 'DESIGNED')]
    assert markers() == sorted([(f"cwf:Grid:{u1}", 1), (f"cwf:Grid:{u10}", 10),
                                ("user marker", 30)])
    ob.name = "Renamed"                                          # markers follow the name
    ext.cwf_addon.authoring.markers.sync_all(scene)
    assert markers() == sorted([(f"cwf:Renamed:{u1}", 1), (f"cwf:Renamed:{u10}", 10),
                                ("user marker", 30)])


def test_jump_sets_the_frame(ext):
    ob = grid_object(ext)
    designed(ext, ob, frame=1)
    designed(ext, ob, frame=12)
    with ctx(ob):
        bpy.ops.cwf.keyframe_jump(index=1)
    assert bpy.context.scene.frame_current == 12 and ob.cwf.active_keyframe == 1


def test_errors_report_and_change_nothing(ext):
    ob = grid_object(ext)
    with ctx(ob), pytest.raises(RuntimeError, match="needs at least one source"):
        bpy.ops.cwf.keyframe_add(frame=1, kind='DESIGNED')
    with ctx(ob), pytest.raises(RuntimeError, match="needs a designed or imported keyframe"):
        bpy.ops.cwf.keyframe_add(frame=1, kind='EDIT')
    with ctx(ob), pytest.raises(RuntimeError, match="keyframe 0 out of range"):
        bpy.ops.cwf.keyframe_move(index=0, frame=3)
    assert keys(ob) == [] and markers() == []


def test_handlers_installed_once_and_removed(ext):
    ui = ext.cwf_addon.data.ui_state
    hs = bpy.app.handlers
    for _ in range(2):
        assert hs.depsgraph_update_post.count(ui.on_depsgraph_update) == 1
        assert hs.undo_post.count(ui.on_data_replaced) == 1
        assert hs.redo_post.count(ui.on_data_replaced) == 1
        assert hasattr(bpy.types.WindowManager, "cwf_ui")
        ext.unregister()
        assert ui.on_depsgraph_update not in hs.depsgraph_update_post
        assert ui.on_data_replaced not in hs.undo_post and ui.on_data_replaced not in hs.load_post
        assert not hasattr(bpy.types.WindowManager, "cwf_ui")
        ext.register()
    ui._busy["sigs"]["X"] = ()
    ui.on_data_replaced()
    assert ui._busy["sigs"] == {}


def test_every_operator_is_undoable_and_searchable(ext):
    ops = [getattr(bpy.types, n) for n in dir(bpy.types) if n.startswith("CWF_OT_")]
    assert len(ops) >= 17
    for op in ops:
        assert {'REGISTER', 'UNDO'} <= set(op.bl_options), op.bl_idname
        assert op.bl_idname.startswith("cwf.") and op.__doc__, op.bl_idname
    # F3 (menu search) finds operators through menus: Object > Wrinkles lists them all
    listed = {o for o in bpy.types.CWF_MT_wrinkles.OPERATORS if o}
    assert listed == {op.bl_idname for op in ops}
    assert any(getattr(f, "__func__", f) is bpy.types.CWF_MT_wrinkles.draw_entry
               for f in bpy.types.VIEW3D_MT_object._dyn_ui_initialize())


def test_undo_restores_keyframes_sources_and_markers(ext):
    ob = grid_object(ext)

    def state():
        o = bpy.data.objects["Grid"]          # undo replaces the datablocks: look them up
        return (len(o.cwf.sources), keys(o), markers())
    with ctx(ob):
        bpy.ops.ed.undo_push(message="start")
        s0 = state()
        bpy.ops.cwf.source_add(location=(0.5, 0.5, 0), direction=(0, 1, 0), wavelength=0.2,
                               radius=5.0)
        bpy.ops.ed.undo_push(message="cwf.source_add")   # what the UI does after an UNDO op
        s1 = state()
        bpy.ops.cwf.keyframe_add(frame=4)
        bpy.ops.ed.undo_push(message="cwf.keyframe_add")
        s2 = state()
        assert s0 != s1 != s2 and len(s2[2]) == 1
        bpy.ops.ed.undo()
        assert state() == s1                              # keyframe and its marker gone
        bpy.ops.ed.undo()
        assert state() == s0
        bpy.ops.ed.redo()
        bpy.ops.ed.redo()
        assert state() == s2
    ob = bpy.data.objects["Grid"]                         # the override's object was replaced
    with ctx(ob):
        bpy.ops.cwf.region_group_from_seed(name="R", seed_face=3, rings=1)
        bpy.ops.cwf.region_add(vertex_group="R", rotate_angle=1.0)
        bpy.ops.ed.undo_push(message="regions")
        ob = bpy.data.objects["Grid"]
        assert len(ob.cwf.regions) == 1 and "R" in ob.vertex_groups
        bpy.ops.ed.undo()
        ob = bpy.data.objects["Grid"]
        assert len(ob.cwf.regions) == 0 and "R" not in ob.vertex_groups
        assert state() == s2
