"""The bake panel in the 3D viewport sidebar, tab "Wrinkles"."""
import bpy

from .. import core
from ..cwf_addon.bake import checks, cost, safety, spec
from .base import WrinklesPanel


def estimate_text(ob, scene):
    """'Estimate: about 1.2 GB, 40 s (budget 8.0 GB)' for the Bake panel, or the reason
    there is none (a bad frame range or levels value)."""
    try:
        frames = spec.object_frames(ob, scene)
        est = cost.estimate_object(ob, frames, checks.check_levels(ob.cwf.levels))
    except core.CWFError as err:
        return str(err), False
    limit = cost.max_memory()
    fits = est.bytes <= limit
    return (f"Estimate: {est.text()} (budget {core.budget.format_size(limit)})", fits)


class CWF_PT_bake(WrinklesPanel, bpy.types.Panel):
    bl_label = "Bake"
    bl_order = 100

    def draw(self, context):
        layout = self.layout
        layout.use_property_split = True
        layout.use_property_decorate = False
        s = context.object.cwf
        layer = s.layer                # the active layer's own settings
        col = layout.column()
        col.prop(s, "levels")
        col.prop(layer, "displacement_scale")
        if s.layer_index > 0:
            col.prop(layer, "follow_below")
        col.prop(s, "deform")
        col.prop(layer, "solve_every")
        col.prop(layer, "use_resolution_ratios")
        col.prop(s, "use_frame_range")
        sub = col.column(align=True)
        sub.active = s.use_frame_range
        sub.prop(s, "frame_start")
        sub.prop(s, "frame_end")
        col.prop(s, "store_frame_attributes")
        col.prop(s, "use_single_precision")
        col.prop(s, "use_pc2")
        row = col.row()
        row.active = s.use_pc2
        row.prop(s, "pc2_path")
        col.prop(s, "keep_base_visible")
        col.prop(s, "limit_foldover")
        col.prop(s, "collider")
        if s.collider is not None:
            col.prop(s, "collider_margin")
        n = sum(len(x.keyframes) for x in s.layers)
        col.label(text=f"{n} keyframe(s)" if len(s.layers) < 2 else
                  f"{n} keyframe(s) in {len(s.layers)} layers", icon='KEYFRAME')
        text, fits = estimate_text(context.object, context.scene)
        col.label(text=text, icon='MEMORY' if fits else 'ERROR')
        row = layout.row(align=True)
        row.operator("cwf.bake", icon='RENDER_ANIMATION')
        row.operator("cwf.bake_clear", text="", icon='TRASH')
        if s.result is not None:
            layout.label(text=f"Result: {s.result.name}", icon='OUTLINER_OB_MESH')
        draw_report(layout, safety.last_report(context.object.name))


def draw_report(layout, report):
    """The last bake's quality figures, one line each (a warning icon where one reads bad)."""
    if report is None or report.quality is None:
        return
    q = report.quality
    box = layout.box()
    box.label(text=f"Last bake: {report.frames} frames, {report.solved} segment(s) solved, "
                   f"{report.cached} cached", icon='INFO')
    bad = q.amplitude_wavelength > 0.25
    box.label(text=f"Amplitude / wavelength: {q.amplitude_wavelength:.2f}",
              icon='ERROR' if bad else 'CHECKMARK')
    box.label(text=f"Flipped triangles: {q.flipped} ({q.fixed} fixed)",
              icon='ERROR' if q.flipped else 'CHECKMARK')
    at = "" if q.jump_frame is None else f" at frame {q.jump_frame}"
    box.label(text=f"Largest frame jump: {q.jump:.2f}× amplitude{at}",
              icon='ERROR' if q.jump > 0.5 else 'CHECKMARK')
    if q.limited_vertices:
        box.label(text=f"Lowered to avoid fold-over: {q.limited_regions} region(s), "
                       f"{q.limited_vertices} vertices", icon='MOD_SMOOTH')
    if q.bound_keyframes:
        box.label(text=f"Max Fold Height lowered {q.bound_keyframes} keyframe(s): up to "
                       f"{q.bound_regions} region(s), {q.bound_vertices} vertices "
                       f"(frame {q.bound_frame})", icon='MOD_SMOOTH')


CLASSES = (CWF_PT_bake,)
