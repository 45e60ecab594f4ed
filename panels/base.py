"""The header every panel of the sidebar tab "Wrinkles" shares (a mixin)."""


class WrinklesPanel:
    """Space, region and tab of the add-on's panels; shown for mesh objects."""
    bl_space_type = 'VIEW_3D'
    bl_region_type = 'UI'
    bl_category = "Wrinkles"

    @classmethod
    def poll(cls, context):
        ob = context.object
        return ob is not None and ob.type == 'MESH' and hasattr(ob, "cwf")
