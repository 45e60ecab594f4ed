"""Panels only draw: run their draw() against a recording layout that checks every property,
operator and list they name (a UILayout needs a window, which the bpy module cannot draw)."""
import bpy
import pytest

from tests.addon.helpers import designed, grid_object, painted_group


class _OpProps:
    def __init__(self, idname):
        mod, name = idname.split(".")
        self._rna = getattr(getattr(bpy.ops, mod), name).get_rna_type()

    def __setattr__(self, key, value):
        if key != "_rna":
            assert key in self._rna.properties, f"{self._rna.identifier} has no '{key}'"
        object.__setattr__(self, key, value)


class Layout:
    """Records calls; fails on unknown properties, operators or UI lists."""

    def __init__(self, log):
        self.log = log
        self.use_property_split = self.use_property_decorate = self.active = False

    def _sub(self, *a, **k):
        return Layout(self.log)
    row = column = box = split = _sub

    def separator(self, *a, **k):
        pass

    def label(self, *a, **k):
        self.log.append(("label", k.get("text")))

    def prop(self, data, name, **k):
        assert name in data.bl_rna.properties, f"{data.bl_rna.identifier} has no '{name}'"
        self.log.append(("prop", name))

    def prop_search(self, data, name, sdata, sname, **k):
        assert name in data.bl_rna.properties and sname in sdata.bl_rna.properties
        self.log.append(("prop_search", name))

    def operator(self, idname, **k):
        mod, name = idname.split(".")
        assert hasattr(getattr(bpy.ops, mod), name), idname
        self.log.append(("operator", idname))
        return _OpProps(idname)

    def menu(self, idname, **k):
        assert hasattr(bpy.types, idname)

    def template_list(self, cls, _id, data, coll, adata, aprop, **k):
        assert hasattr(bpy.types, cls), cls
        assert coll in data.bl_rna.properties and aprop in adata.bl_rna.properties
        self.log.append(("list", cls))


@pytest.mark.parametrize("with_items", [False, True])
def test_wrinkles_panels_draw(ext, with_items):
    ob = grid_object(ext)
    bpy.context.view_layer.objects.active = ob
    if with_items:
        designed(ext, ob, frame=1)
        painted_group(ob, "R")
        ext.cwf_addon.api.add_region(ob, "R")
    log = []
    names = ["CWF_PT_keyframes", "CWF_PT_sources", "CWF_PT_regions", "CWF_PT_preview",
             "CWF_PT_bake"]
    for name in names:
        cls = getattr(bpy.types, name)
        assert cls.bl_category == "Wrinkles"
        assert cls.poll(bpy.context)
        cls.draw(type("P", (), {"layout": Layout(log)})(), bpy.context)
    ops = {x for k, x in log if k == "operator"}
    assert {"cwf.keyframe_add", "cwf.source_tool", "cwf.region_add", "cwf.preview_toggle",
            "cwf.bake"} <= ops
    if with_items:
        props = {x for k, x in log if k in ("prop", "prop_search")}
        assert {"wavelength", "rotate_angle", "vertex_group", "interface_width"} <= props
    # the UI lists draw their items
    s = ob.cwf
    for cls, coll in (("CWF_UL_keyframes", s.keyframes), ("CWF_UL_sources", s.sources),
                      ("CWF_UL_regions", s.regions)):
        for i, item in enumerate(coll):
            getattr(bpy.types, cls).draw_item(None, bpy.context, Layout(log), s, item, 0, s,
                                              "", i)
    menu = bpy.types.CWF_MT_wrinkles
    fake_menu = type("M", (), {"layout": Layout(log), "OPERATORS": menu.OPERATORS})()
    menu.draw(fake_menu, bpy.context)
