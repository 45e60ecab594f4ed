"""``cwf.keyframes_from_deformation`` and ``cwf.keyframes_regenerate``: wrinkle keyframes
generated from the animation of the base (:func:`cwf_addon.api.keyframes_from_deformation`).

Interactive (a window, not background): the settings dialog, then the job in a worker
thread behind a modal timer (:class:`._base.ModalJob`), progress in the status bar, Esc
cancels. Scripts (``execute``) and the bpy module run synchronously. Either way the
keyframes are written only after the whole job succeeded.
"""
import bpy
from bpy.props import BoolProperty, EnumProperty, FloatProperty, IntProperty, StringProperty

from ..cwf_addon import api
from ._base import CWFObjectOperator, ModalJob, job_object

AMPLITUDE_MODES = (
    ('LENGTH', "Keep Length", "Amplitude that keeps the compressed material's length "
                              "(exact arc length of a sinusoid)"),
    ('CONSTANT', "Constant", "The given amplitude wherever the surface is compressed"))
VERTEX_GROUP_MODES = (
    ('AMPLITUDE', "Amplitude", "The weights multiply the amplitude (a mask)"),
    ('WAVELENGTH', "Wavelength", "Weight 1 multiplies the wavelength by Wavelength Factor"),
    ('BOTH', "Both", "The weights mask the amplitude and scale the wavelength"))


def _frames_text(frames):
    """'3, 5, 9' or '3 … 40 (12 frames)' for a long list."""
    frames = sorted(frames)
    if len(frames) <= 6:
        return ", ".join(map(str, frames))
    return f"{frames[0]} … {frames[-1]} ({len(frames)} frames)"


def _report(applied):
    msg = f"{len(applied.written)} deformation keyframes"
    if applied.removed:
        msg += f", {len(applied.removed)} old ones removed"
    if applied.zero:
        msg += f"; no wrinkles (nothing compressed) at frames {_frames_text(applied.zero)}"
    if applied.bounded:
        most = max(applied.bounded, key=lambda fn: fn[1])
        msg += (f"; Max Fold Height lowered the folds at frames "
                f"{_frames_text([f for f, _ in applied.bounded])} (up to {most[1]} vertices, "
                f"frame {most[0]})")
    if applied.skipped:
        msg += f"; frames {', '.join(map(str, applied.skipped))} kept their own keyframes"
    return msg


class _DeformationJob(ModalJob, CWFObjectOperator):
    """Mixin: ``runs(context, ob)`` gives the DeformationSettings; sync or modal job."""
    _modal = False
    cancelled_text = "Keyframes from the deformation cancelled"

    def run(self, context, ob):
        return _report(api.deformation_run(ob, self.runs(context, ob), scene=context.scene))

    def start(self, context):
        ob = context.object

        def prepare():
            self._inputs = inputs = [api.deformation_gather(ob, st, context.scene)
                                     for st in self.runs(context, ob)]
            return lambda p, c: api.deformation_compute(inputs, p, c)
        return self.start_job(context, prepare)

    def job_done(self, context, result):
        return _report(api.deformation_apply(job_object(self, "job"), self._inputs, result,
                                             context.scene))


class CWF_OT_keyframes_from_deformation(_DeformationJob, bpy.types.Operator):
    """Generate wrinkle keyframes every Step frames from where and how the animated base
    compresses (replaces only earlier deformation keyframes in the range)"""
    bl_idname = "cwf.keyframes_from_deformation"
    bl_label = "Keyframes from Deformation"
    frame_start: IntProperty(name="Start", default=-1, description="First frame (-1: scene start)")
    frame_end: IntProperty(name="End", default=-1, description="Last frame (-1: scene end)")
    step: IntProperty(name="Step", default=5, min=1,
                      description="Frames between keyframes; with Follow the Strain, the "
                                  "largest gap")
    adaptive: BoolProperty(name="Follow the Strain", default=True,
                           description="Keyframes where the deformation changes: denser "
                                       "through fast changes (contact), sparser where still")
    wavelength: FloatProperty(name="Wavelength", default=0.0, min=0.0, subtype='DISTANCE',
                              description="On the deformed surface, scene units (0: the "
                                          "object's default)")
    vertex_group: StringProperty(name="Vertex Group", description="Optional weights")
    vertex_group_mode: EnumProperty(name="Weights", items=VERTEX_GROUP_MODES,
                                    default='AMPLITUDE',
                                    description="What the vertex group's weights change: the "
                                                "wrinkle height, the wavelength, or both")
    wavelength_factor: FloatProperty(name="Wavelength Factor", default=2.0, min=1e-3,
                                     description="Wavelength factor at weight 1")
    amplitude_mode: EnumProperty(name="Amplitude", items=AMPLITUDE_MODES, default='LENGTH',
                                 description="How high the wrinkles are: enough to keep the "
                                             "surface's length where it is squeezed, or one "
                                             "constant height wherever it is squeezed")
    amplitude: FloatProperty(name="Amplitude Value", default=0.0, min=0.0, subtype='DISTANCE',
                             description="Constant: the amplitude (0: the object's default); "
                                         "Keep Length: the cap (0: none)")
    max_fold_height: FloatProperty(
        name="Max Fold Height", default=api.MAX_FOLD_HEIGHT, min=0.0, soft_max=1.0,
        description="The tallest fold, × the wavelength (0.2: folds at most a fifth of the "
                    "wavelength high; also limited by how tightly the surface curves). "
                    "Approached smoothly; 0: no limit")

    def runs(self, context, ob):
        sc = context.scene
        return [api.deformation_settings(
            ob, sc, None if self.frame_start < 0 else self.frame_start,
            None if self.frame_end < 0 else self.frame_end, self.step, self.wavelength or None,
            self.vertex_group, self.vertex_group_mode, self.wavelength_factor,
            self.amplitude_mode, self.amplitude or None, self.max_fold_height, self.adaptive)]

    def draw(self, context):
        col = self.layout.column()
        col.use_property_split = True
        for name in ("frame_start", "frame_end", "step", "adaptive", "wavelength",
                     "amplitude_mode", "amplitude", "max_fold_height"):
            col.prop(self, name)
        col.prop_search(self, "vertex_group", context.object, "vertex_groups")
        col.prop(self, "vertex_group_mode")
        col.prop(self, "wavelength_factor")

    def invoke(self, context, event):
        if bpy.app.background or context.window is None:
            return self.execute(context)
        self._modal = True
        return context.window_manager.invoke_props_dialog(self)

    def execute(self, context):
        if self._modal and not bpy.app.background:
            return self.start(context)
        return super().execute(context)


class CWF_OT_keyframes_regenerate(_DeformationJob, bpy.types.Operator):
    """Re-generate the deformation keyframes with their settings (after the animation
    changed); keyframes of other kinds are kept"""
    bl_idname = "cwf.keyframes_regenerate"
    bl_label = "Regenerate Deformation Keyframes"

    def runs(self, context, ob):
        runs = api.deformation_runs(ob)
        if not runs:
            raise api.CWFError(f"object '{ob.name}': has no keyframes generated from the "
                                 "deformation")
        return runs

    def invoke(self, context, event):
        if bpy.app.background or context.window is None:
            return self.execute(context)
        return self.start(context)


CLASSES = (CWF_OT_keyframes_from_deformation, CWF_OT_keyframes_regenerate)
