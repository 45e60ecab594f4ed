"""Live-preview benchmark (issue 6): update time on the bunny at 2 Loop levels.

Builds the bunny (502 vertices) as a Blender object with keyframe 0 of bunny_localRotation
(optOmega/omega_0, optZvals/zvals_0) as a designed-kind base at frame 1, the data set's region
(seed face 532, 7 rings → vertex group, interface 3, rotate 90°) and an EDIT keyframe at
frame 50, then times (best of --repeat, in this process):

* first build: the first ``preview.update_preview`` (Upsampler construction + object);
* update, stored keyframe: upsample + displace + write positions, operators cached;
* update, live edit: what a slider change costs — the §6.2 edit re-solved with the region's
  current angle, then upsample + write;
* update, live design: an arrow changed — the active designed keyframe re-designed (§6.1,
  cached solvers) and stored, then upsample + write;
* baseline: one bare ``Upsampler.__call__`` (the core's share), and the ratios to it.

* scrub (issue 13): after one interpolation (cached segments), one frame of the timeline
  scrub (``scrub.show_frame``: upsample the interpolated frame + write), a whole
  ``frame_set`` (the frame_change_post handler plus Blender's own frame change), and one
  frame on a deforming base (an animated shape key: evaluated positions, fine surface and
  normals per frame).

Targets: an update under 0.2 s after the first build (issue 6); a scrubbed frame <= 30 ms
at 8,000 fine vertices (issue 13).

    .venv/bin/python bench/preview.py [--levels 2] [--repeat 5]
"""
from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
DATA = ROOT.parent / "shared" / "data" / "bunny_localRotation"


def best(fn, repeat):
    t = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        t.append(time.perf_counter() - t0)
    return min(t)


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("--levels", type=int, default=2)
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args(argv)
    from tests.addon import conftest as C
    from tests.addon.helpers import new_object
    import bpy
    ext = C._enable()
    bpy.ops.wm.read_homefile(use_empty=True)
    core, addon = ext.core, ext.cwf_addon
    V, F = core.io.read_obj(DATA / "mesh.obj")
    ob = new_object(ext, V, F, "Bunny")
    mesh = addon.mesh.bridge.mesh_to_trimesh(ob)
    omega0 = core.io.read_omega(DATA / "optOmega" / "omega_0.txt", mesh.n_edges)
    z0 = core.io.read_zvals(DATA / "optZvals" / "zvals_0.txt", mesh.n_vertices)
    base = core.cwf.CWF.from_full_z(mesh, omega0, z0)
    addon.data.storage.store_keyframe(ob, 1, base, kind='DESIGNED', mesh=mesh)
    ob.cwf.levels = args.levels
    api = addon.api
    api.create_region_group(ob, "Region", seed_face=532, seed_rings=7, mesh=mesh)
    api.add_region(ob, "Region", rotate_angle=math.radians(90), interface_width=3)
    api.add_keyframe(ob, 50, kind='EDIT', mesh=mesh)
    stored = addon.data.storage.get_keyframe_arrays(ob, 1, mesh=mesh)
    ob.cwf.active_keyframe = 1

    t0 = time.perf_counter()
    addon.viewport.preview.update_preview(ob, cwf=stored, mesh=mesh)
    first = time.perf_counter() - t0
    up = addon.bake.cache.upsampler(mesh, args.levels)
    nf = up.V.shape[0]
    t_core = best(lambda: up(stored.omega, stored.amp, stored.z), args.repeat)
    t_stored = best(lambda: addon.viewport.preview.update_preview(ob, cwf=stored, mesh=mesh), args.repeat)
    angles = iter(np.linspace(0.5, 2.0, args.repeat))

    def live():
        ob.cwf.regions[0].rotate_angle = next(angles)
        addon.viewport.preview.update_preview(ob)
    t_live = best(live, args.repeat)
    t_edit = best(lambda: addon.authoring.keyframes.edit_keyframe(ob, mesh, base, 50), args.repeat)
    # the timeline scrub (issue 13): interpolate once (cached segments), then per frame
    # the CWF upsampling of the interpolated frame onto the preview (cwf_addon.viewport.scrub)
    scrub = addon.viewport.scrub
    t0 = time.perf_counter()
    stats = scrub.solve_job(scrub.gather_solve(ob))(lambda *a: None, lambda: False)
    t_solve = time.perf_counter() - t0
    ob.cwf.show_preview = ob.cwf.preview_animation = True
    scrub_frames = iter(list(range(2, 50)) * (args.repeat + 1))
    t_scrub = best(lambda: scrub.show_frame(ob, next(scrub_frames)), max(args.repeat, 10))
    scrub.PRECISION = "double"
    t_scrub_d = best(lambda: scrub.show_frame(ob, next(scrub_frames)), max(args.repeat, 10))
    scrub.PRECISION = "single"
    t_set = best(lambda: bpy.context.scene.frame_set(next(scrub_frames)), max(args.repeat, 10))
    # a deforming base (an animated shape key): the scrub reads the evaluated base per frame
    ob.shape_key_add(name="Basis")
    kb = ob.shape_key_add(name="Bulge", from_mix=False)
    kb.data.foreach_set("co", (1.1 * mesh.V).astype(np.float32).ravel())
    for f, v in ((1, 0.0), (50, 1.0)):
        kb.value = v
        kb.keyframe_insert("value", frame=f)
    dg = bpy.context.evaluated_depsgraph_get()
    t_deform = best(lambda: scrub.show_frame(ob, next(scrub_frames), dg),
                    max(args.repeat, 10))
    ob.shape_key_clear()
    ob.cwf.preview_animation = False
    # a designed keyframe follows its sources: one source on the bunny, keyframe 0 active
    api.add_source(ob, tuple(mesh.V[100]), (1.0, 0.0, 0.0), wavelength=0.02,
                   amplitude=0.002, radius=0.1, mesh=mesh)
    ob.cwf.active_keyframe = 0
    api.follow_sources(ob, mesh=mesh)                     # builds the cached Designer
    addon.viewport.preview.update_preview(ob)
    lams = iter(np.linspace(0.02, 0.03, args.repeat))

    def live_design():                                    # what a source edit triggers
        ob.cwf.sources[0].wavelength = next(lams)
        api.follow_sources(ob)
        addon.viewport.preview.update_preview(ob)
    t_design = best(live_design, args.repeat)
    print(f"bunny {mesh.n_vertices} vertices, {args.levels} levels -> {nf} fine vertices "
          f"(bpy {bpy.app.version_string}, best of {args.repeat})")
    print(f"  first build (Upsampler + object) : {first:8.4f} s")
    print(f"  baseline: Upsampler call          : {t_core:8.4f} s   (1.00)")
    print(f"  update, stored keyframe           : {t_stored:8.4f} s   "
          f"({t_stored / t_core:5.2f} x baseline)")
    print(f"  update, live edit (slider moved)  : {t_live:8.4f} s   "
          f"({t_live / t_core:5.2f} x baseline; of which edit solve {t_edit:.4f} s)")
    print(f"  update, live design (source moved): {t_design:8.4f} s   "
          f"({t_design / t_core:5.2f} x baseline)")
    print(f"  scrub: solve once ({stats['solved']} segment(s)) : {t_solve:8.4f} s")
    print(f"  scrub: one frame (show_frame)     : {t_scrub:8.4f} s   "
          f"({t_scrub / t_core:5.2f} x baseline)")
    print(f"  scrub: one frame, double precision: {t_scrub_d:8.4f} s   "
          f"({t_scrub_d / t_core:5.2f} x baseline)")
    print(f"  scrub: frame_set (handler + depsgraph): {t_set:8.4f} s   "
          f"({t_set / t_core:5.2f} x baseline)")
    print(f"  scrub: one frame, deforming base  : {t_deform:8.4f} s   "
          f"({t_deform / t_core:5.2f} x baseline)")
    print(f"  scrub target <= 0.030 s per frame: "
          f"{'met' if max(t_scrub, t_deform) <= 0.030 else 'NOT met'}")
    print(f"  target < 0.2 s after the first build: "
          f"{'met' if max(t_stored, t_live, t_design) < 0.2 else 'NOT met'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
