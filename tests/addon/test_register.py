"""Registration: the extension enables, and register/unregister run twice cleanly."""
import bpy


def _registered():
    return (hasattr(bpy.types.Object, "cwf"), hasattr(bpy.types.Scene, "cwf"),
            hasattr(bpy.types, "CWF_OT_bake"), hasattr(bpy.types, "CWF_PT_bake"))


def test_enabled_extension_registers_everything(ext):
    assert _registered() == (True, True, True, True)
    assert bpy.ops.cwf.bake.get_rna_type().name == "Bake Wrinkles"
    assert ext.cwf_addon.install.state["cli"] is not None


def test_unregister_register_twice(ext):
    for _ in range(2):
        ext.unregister()
        assert _registered() == (False, False, False, False)
        assert ext.cwf_addon.install.state["cli"] is None
        assert ext.cwf_addon.on_load_post not in bpy.app.handlers.load_post
        ext.register()
        assert _registered() == (True, True, True, True)
        assert bpy.app.handlers.load_post.count(ext.cwf_addon.on_load_post) == 1


def test_load_post_clears_the_cache(ext, tmp_path):
    cache = ext.cwf_addon.bake.cache
    cache.get(("x", 0, ()), lambda: object())
    assert cache.size() == 1
    path = tmp_path / "empty.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(path))
    bpy.ops.wm.open_mainfile(filepath=str(path))
    assert cache.size() == 0


def _ours():
    """Our functions in Blender's handler lists, by list name."""
    h = bpy.app.handlers
    lists = ("load_post", "save_pre", "save_post", "frame_change_post",
             "depsgraph_update_post", "undo_post", "redo_post")
    return {n: sorted(f.__name__ for f in getattr(h, n) if "cwf_addon" in f.__module__)
            for n in lists}


def test_one_table_installs_everything_and_undoes_it_in_reverse(ext):
    install = ext.cwf_addon.install
    names = [n for n, _, _ in ext.steps()]
    assert install.installed() == names                     # everything, from one table
    assert names[-3:] == ["operators", "panels", "UI state and handlers"]
    on = _ours()
    assert all(on[n] for n in on)                           # a handler in every list
    assert hasattr(bpy.types.WindowManager, "cwf_ui")
    ext.unregister()
    assert install.installed() == [] and not any(_ours().values())
    assert not hasattr(bpy.types.WindowManager, "cwf_ui")
    ext.register()
    assert _ours() == on and install.installed() == names   # once each, not twice


def test_a_failing_step_undoes_the_steps_before_it(ext):
    install = ext.cwf_addon.install
    before = install.installed()
    log = []

    def fail():
        raise RuntimeError("step failed")
    steps = [("a", lambda: log.append("+a"), lambda: log.append("-a")),
             ("b", lambda: log.append("+b"), lambda: log.append("-b")),
             ("c", fail, lambda: log.append("-c"))]
    try:
        install.install(steps)
    except RuntimeError as err:
        assert "step failed" in str(err)
    else:
        raise AssertionError("expected the failing step to raise")
    assert log == ["+a", "+b", "-b", "-a"] and install.installed() == before
