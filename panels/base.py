"""The header every panel of the sidebar tab "Wrinkles" shares (a mixin), and the add /
remove buttons beside its lists."""


class WrinklesPanel:
    """Space, region and tab of the add-on's panels, ``bl_idname`` = the class name; shown
    for mesh objects."""
    bl_space_type = 'VIEW_3D'
    bl_region_type = 'UI'
    bl_category = "Wrinkles"

    def __init_subclass__(cls, **kwargs):
        super().__init_subclass__(**kwargs)
        if "bl_idname" not in cls.__dict__:
            cls.bl_idname = cls.__name__

    @classmethod
    def poll(cls, context):
        ob = context.object
        return ob is not None and ob.type == 'MESH' and hasattr(ob, "cwf")


def list_buttons(col, add, remove, extra=()):
    """Add and remove buttons (operator idnames ``add``, ``remove``) in the column ``col``
    beside a list, then one icon button per (operator idname, icon) of ``extra``."""
    col.operator(add, text="", icon='ADD')
    col.operator(remove, text="", icon='REMOVE')
    for op, icon in extra:
        col.operator(op, text="", icon=icon)
