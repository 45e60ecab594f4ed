"""``cwf.profile_curve_reset``: give the object a Custom profile curve (a cosine wave)."""
import bpy

from ..cwf_addon import api
from ._base import CWFObjectOperator


class CWF_OT_profile_curve_reset(CWFObjectOperator, bpy.types.Operator):
    """Reset the Custom profile curve to a smooth wave (creates the curve if there is none)"""
    bl_idname = "cwf.profile_curve_reset"
    bl_label = "Reset Profile Curve"

    def run(self, context, ob):
        api.ensure_profile_curve(ob.cwf.layer, reset=True)


CLASSES = (CWF_OT_profile_curve_reset,)
