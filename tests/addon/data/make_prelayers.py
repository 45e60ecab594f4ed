"""Write ``prelayers.blend``: a scene saved by the add-on before wrinkle layers.

Run once, with the code of commit adb4108 (the last one before layers), under bpy 4.5::

    .venv311/bin/python tests/addon/data/make_prelayers.py

The file holds a 10 × 10 grid ``Base`` with two sources, a region ``R`` whose rotate angle
is keyed (F-curve) at frames 1 and 6, a Designed keyframe at frame 1 and an Edit keyframe
at frame 4, displacement scale 1.5, the Fold profile at sharpness 0.7, and the bake of
frames 1..6 at one level (``Base_wrinkles``, one shape key per frame).
tests/addon/test_layers.py opens it to test the migration into ``cwf.layers[0]``.
"""
import math
import os
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parents[2]))

from tests.addon import conftest  # noqa: E402  (sets BLENDER_USER_RESOURCES, enables)
from tests.addon.helpers import ctx, grid_object  # noqa: E402

import bpy  # noqa: E402


def main(path=HERE / "prelayers.blend"):
    ext = conftest._enable()
    bpy.ops.wm.read_homefile(use_empty=True)
    scene = bpy.context.scene
    scene.frame_start, scene.frame_end = 1, 6
    ob = grid_object(ext, n=10, name="Base")
    with ctx(ob):
        bpy.ops.cwf.source_add(location=(0.3, 0.5, 0.0), direction=(1, 0, 0), wavelength=0.2,
                               amplitude=0.01, radius=5.0)
        bpy.ops.cwf.source_add(location=(0.7, 0.4, 0.0), direction=(1, 1, 0), wavelength=0.15,
                               amplitude=0.008, radius=0.4)
        bpy.ops.cwf.keyframe_add(frame=1, kind='DESIGNED')
        bpy.ops.cwf.region_group_from_seed(name="R", seed_face=97, rings=2)
        bpy.ops.cwf.region_add(vertex_group="R", operation='ROTATE', rotate_angle=0.0,
                               interface_width=2)
    r = ob.cwf.regions[0]
    r.rotate_angle = 0.0
    r.keyframe_insert("rotate_angle", frame=1)
    r.rotate_angle = math.radians(60)
    r.keyframe_insert("rotate_angle", frame=6)
    scene.frame_set(4)
    with ctx(ob):
        bpy.ops.cwf.keyframe_add(frame=4, kind='EDIT')
    ob.cwf.levels = 1
    ob.cwf.displacement_scale = 1.5
    ob.cwf.profile = 'FOLD'
    ob.cwf.profile_sharpness = 0.7
    scene.frame_set(1)
    with ctx(ob):
        assert bpy.ops.cwf.bake() == {'FINISHED'}
    tmp = str(path) + ".tmp.blend"
    bpy.ops.wm.save_as_mainfile(filepath=tmp, compress=True, copy=True)
    os.replace(tmp, path)
    print(path, os.path.getsize(path), "bytes")


if __name__ == "__main__":
    main()
