"""Shared helpers of the tests/addon/test_authoring_*.py files."""
import contextlib

import bpy
import numpy as np

from tests.addon.conftest import new_object


def grid_object(ext, n=8, size=1.0, name="Grid"):
    from tests.core.fixtures import flat_grid
    return new_object(ext, *flat_grid(n, size), name=name)


def sphere_object(ext, level=2, name="Sphere"):
    from tests.core.fixtures import icosphere
    return new_object(ext, *icosphere(level), name=name)


@contextlib.contextmanager
def ctx(ob):
    """Operator context: the first window, its 3D view area and ``ob`` active (undo needs
    a window and an area; the bpy module has a window after read_homefile)."""
    bpy.context.view_layer.objects.active = ob
    win = bpy.context.window_manager.windows[0]
    area = next(a for a in win.screen.areas if a.type == 'VIEW_3D')
    region = next(r for r in area.regions if r.type == 'WINDOW')
    with bpy.context.temp_override(window=win, screen=win.screen, area=area, region=region,
                                   object=ob, active_object=ob, selected_objects=[ob]):
        yield


def markers(scene=None):
    scene = bpy.context.scene if scene is None else scene
    return sorted((m.name, m.frame) for m in scene.timeline_markers)


def keys(ob):
    return [(k.frame, k.kind) for k in ob.cwf.keyframes]


def designed(ext, ob, frame=1, wavelength=0.25, location=(0.5, 0.5, 0.0), direction=(1, 0, 0),
             radius=5.0):
    """A source plus a designed keyframe at ``frame`` through the operators."""
    with ctx(ob):
        bpy.ops.cwf.source_add(location=location, direction=direction, wavelength=wavelength,
                               amplitude=0.01, radius=radius)
        bpy.ops.cwf.keyframe_add(frame=frame, kind='DESIGNED')


def positions(ob):
    n = len(ob.data.vertices)
    buf = np.empty(3 * n, dtype=np.float32)
    ob.data.vertices.foreach_get("co", buf)
    return buf.reshape(n, 3)
