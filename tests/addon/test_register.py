"""Registration: the extension enables, and register/unregister run twice cleanly."""
import bpy


def _registered():
    return (hasattr(bpy.types.Object, "cwf"), hasattr(bpy.types.Scene, "cwf"),
            hasattr(bpy.types, "CWF_OT_bake"), hasattr(bpy.types, "CWF_PT_bake"))


def test_enabled_extension_registers_everything(ext):
    assert _registered() == (True, True, True, True)
    assert bpy.ops.cwf.bake.get_rna_type().name == "Bake Wrinkles"
    assert ext.cwf_addon._state["cli"] is not None


def test_unregister_register_twice(ext):
    for _ in range(2):
        ext.unregister()
        assert _registered() == (False, False, False, False)
        assert ext.cwf_addon._state["cli"] is None
        assert ext.cwf_addon._on_load_post not in bpy.app.handlers.load_post
        ext.register()
        assert _registered() == (True, True, True, True)
        assert bpy.app.handlers.load_post.count(ext.cwf_addon._on_load_post) == 1


def test_load_post_clears_the_cache(ext, tmp_path):
    cache = ext.cwf_addon.bake.cache
    cache.get(("x", 0, ()), lambda: object())
    assert cache.size() == 1
    path = tmp_path / "empty.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(path))
    bpy.ops.wm.open_mainfile(filepath=str(path))
    assert cache.size() == 0
