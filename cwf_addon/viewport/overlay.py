"""Viewport overlay: the active object's arrows (gpu module) with their wavelength, and
its strokes (:func:`cwf_addon.authoring.strokes.stroke_lines`).

Only :func:`arrow_lines` (the geometry, numpy) is testable in the bpy module; drawing needs
a GPU context and is skipped in background mode (``bpy.app.background``): :func:`add` does
nothing there.
"""
from __future__ import annotations

import numpy as np

_state = {"handle3d": None, "handle2d": None}
HEAD = 0.2            # arrow head length, fraction of the arrow
COLOR = (1.0, 0.55, 0.1, 1.0)
ACTIVE = (1.0, 1.0, 0.3, 1.0)
STROKE = (0.2, 0.8, 1.0, 1.0)


def arrow_lines(base, tip, normals=None):
    """Line-segment vertices of arrows: shaft + two head strokes per arrow.

    Parameters
    ----------
    base, tip : (k, 3) float   world-space arrow start and end
    normals : (k, 3) or None   surface normals (the head opens in the tangent plane);
                               None uses any vector orthogonal to the shaft

    Returns
    -------
    (6k, 3) float32   pairs of points (GPU 'LINES')
    """
    base = np.asarray(base, dtype=np.float64).reshape(-1, 3)
    tip = np.asarray(tip, dtype=np.float64).reshape(-1, 3)
    d = tip - base
    if normals is None:
        normals = np.where(np.abs(d[:, 2:3]) < 0.9 * np.linalg.norm(d, axis=1, keepdims=True),
                           [[0.0, 0.0, 1.0]], [[1.0, 0.0, 0.0]])
    side = np.cross(np.asarray(normals, dtype=np.float64).reshape(-1, 3), d)
    ls = np.linalg.norm(side, axis=1, keepdims=True)
    side = np.where(ls > 0, side / np.where(ls > 0, ls, 1.0), 0.0) \
        * np.linalg.norm(d, axis=1, keepdims=True)
    back = tip - HEAD * d
    out = np.stack([base, tip, tip, back + 0.5 * HEAD * side, tip, back - 0.5 * HEAD * side],
                   axis=1)
    return out.reshape(-1, 3).astype(np.float32)


def wavelength_label(wavelength, units=None):
    """Text drawn at an arrow's tip: "λ <wavelength>" in the scene's length unit."""
    if units is None or units.system == 'NONE':
        return f"λ {wavelength:.4g}"
    import bpy
    return "λ " + bpy.utils.units.to_string(units.system, 'LENGTH',
                                            wavelength * units.scale_length, precision=3)


def _visible_object():
    import bpy
    ui = getattr(bpy.context.window_manager, "cwf_ui", None)
    ob = bpy.context.object
    if ui is None or not ui.show_overlay or ob is None or ob.type != 'MESH' \
            or not hasattr(ob, "cwf") \
            or not (len(ob.cwf.layer.sources) or len(ob.cwf.layer.strokes)):
        return None
    return ob


def _draw_3d():
    import bpy
    import gpu
    from gpu_extras.batch import batch_for_shader
    from ..authoring import sources
    ob = _visible_object()
    if ob is None:
        return
    base, tip = sources.arrow_segments(ob)
    shader = gpu.shader.from_builtin('UNIFORM_COLOR')
    gpu.state.line_width_set(2.0)
    gpu.state.depth_test_set('NONE')
    for i in range(len(base)):
        pts = arrow_lines(base[i:i + 1], tip[i:i + 1])
        batch = batch_for_shader(shader, 'LINES', {"pos": pts.tolist()})
        shader.uniform_float("color", ACTIVE if i == ob.cwf.layer.active_source else COLOR)
        batch.draw(shader)
    _draw_strokes(ob, shader)
    gpu.state.line_width_set(1.0)


def _draw_strokes(ob, shader):
    """The layer's strokes as polylines on the surface (the active one highlighted)."""
    from gpu_extras.batch import batch_for_shader
    from ..authoring import strokes
    seg, owner = strokes.stroke_lines(ob)
    for active, color in ((False, STROKE), (True, ACTIVE)):
        pts = seg.reshape(-1, 2, 3)[(owner == ob.cwf.layer.active_stroke) == active].reshape(-1, 3)
        if len(pts):
            batch = batch_for_shader(shader, 'LINES', {"pos": pts.tolist()})
            shader.uniform_float("color", color)
            batch.draw(shader)


def _draw_2d():
    import blf
    import bpy
    from bpy_extras import view3d_utils
    from mathutils import Vector
    from ..authoring import sources
    ob = _visible_object()
    if ob is None:
        return
    region, rv3d = bpy.context.region, bpy.context.region_data
    base, tip = sources.arrow_segments(ob)
    units = bpy.context.scene.unit_settings
    for src, t in zip(ob.cwf.layer.sources, tip):
        p = view3d_utils.location_3d_to_region_2d(region, rv3d, Vector(t))
        if p is None:
            continue
        blf.position(0, p.x + 6, p.y + 6, 0)
        blf.size(0, 12)
        blf.color(0, *COLOR)
        blf.draw(0, wavelength_label(src.wavelength, units))


def add():
    """Install the draw handlers (no-op in background mode or if already installed)."""
    import bpy
    if bpy.app.background or _state["handle3d"] is not None:
        return
    sv = bpy.types.SpaceView3D
    _state["handle3d"] = sv.draw_handler_add(_draw_3d, (), 'WINDOW', 'POST_VIEW')
    _state["handle2d"] = sv.draw_handler_add(_draw_2d, (), 'WINDOW', 'POST_PIXEL')


def remove():
    import bpy
    sv = bpy.types.SpaceView3D
    for key in ("handle3d", "handle2d"):
        if _state[key] is not None:
            sv.draw_handler_remove(_state[key], 'WINDOW')
            _state[key] = None
