"""``make gallery``: render the README's pictures with the bpy module (issue 14 §3).

Writes into ``docs/img`` (or ``--out``), Cycles on the CPU, a few samples, denoised with
OpenImageDenoise when the bpy module has it:

* ``bunny.gif``, ``bunny.mp4``, ``bunny_strip.png`` — the bunny example
  (../shared/data/bunny_localRotation: the region edit of data.json interpolated by the
  space-time solve, core.interpolate) as an animation and a strip of four frames;
* ``fig8_methods.png`` — the paper's Fig. 8 failure case of linear interpolation
  (z₀ = e^{ix} to z₁ = e^{iy} on a plane): rows linear blend, per-frame Knöppel, CWF;
  columns t = 0, ¼, ½, ¾, 1; ``fig8_plot.png`` — per-frame mean amplitude (top) and
  frame-to-frame change ⟨|z̃_{t+1} − z̃_t|²⟩ (bottom) of the three (red, blue, green);
* ``profiles.png`` — Sine, Fold, Crease, Ridge (sharpness 1) and a Custom curve on the
  same patch, a plane wave of three wavelengths (core/profiles.py);
* ``layers.png`` — two wrinkle layers summed on one Loop mesh (issue 14 §2, as the add-on's
  bake does): broad Fold-profile folds turning by 40° over frames 0–4, and fine Crease
  wrinkles along another direction with their own timing (held until frame 2, then turning
  the other way); rows folds, fine, sum; columns frames 0, 2, 3, 4;
* ``deformation.png`` — wrinkles generated from the deformation (core/deformation.py,
  issue 15): a sleeve bending at the elbow (keyframes every 5 frames, CWF interpolation,
  frames 0–20 by 5) and a twisted sleeve.

Everything is computed with the core directly and the geometry made with bpy directly (no
add-on operators). ``--tiny`` is a seconds-long configuration for the test
(tests/addon/test_gallery.py). Every file is written to a temporary name and renamed.
Run: ``.venv/bin/python tools/gallery.py [--tiny] [--out DIR]``.
"""
from __future__ import annotations

import argparse
import math
import os
import shutil
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
for p in (ROOT, ROOT / "tools"):
    if str(p) not in sys.path:
        sys.path.insert(0, str(p))
BUNNY = ROOT.parent / "shared" / "data" / "bunny_localRotation" / "data.json"

from gallery_images import line_plot, read_png, write_gif, write_png  # noqa: E402


@dataclass(frozen=True)
class Config:
    size: tuple          # bunny frame size (px)
    samples: int         # Cycles samples
    bunny_levels: int    # Loop levels of the bunny
    bunny_frames: int    # frames in the animation (spread over the 51)
    guide_frames: object  # None: solve every frame; int: linear substepping (§4.1)
    strip_frames: int
    grid_n: int          # Fig. 8 / profiles plane: n × n quads
    plane_levels: int
    fig8_frames: int
    still_width: int     # width of fig8_methods.png and profiles.png
    sleeve: tuple = (40, 28, 2)   # deformation.png: vertices around, rows, Loop levels


FULL = Config((400, 300), 12, 3, 26, None, 4, 24, 2, 25, 1600)
TINY = Config((96, 72), 1, 1, 3, 4, 3, 8, 1, 5, 240, (12, 8, 1))


# ------------------------------------------------------------------ bpy scene helpers
def _reset():
    import bpy
    bpy.ops.wm.read_homefile(use_empty=True)
    return bpy.context.scene


def _render_settings(scene, size, samples):
    """Cycles on the CPU; OpenImageDenoise when this bpy module is built with it."""
    import _cycles  # Cycles' Python module, part of the bpy module
    scene.render.engine = "CYCLES"
    scene.cycles.device = "CPU"
    scene.cycles.samples = samples
    denoise = bool(getattr(_cycles, "with_openimagedenoise", False))
    scene.cycles.use_denoising = denoise
    if denoise:
        scene.cycles.denoiser = "OPENIMAGEDENOISE"
    scene.render.resolution_x, scene.render.resolution_y = size
    scene.render.resolution_percentage = 100
    scene.render.image_settings.file_format = "PNG"
    scene.render.image_settings.color_mode = "RGB"
    return denoise


def _world_and_sun(scene, sun_rotation, energy=3.5, bg=(0.2, 0.22, 0.25)):
    import bpy
    scene.world = bpy.data.worlds.new("World")
    import warnings
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)
        scene.world.use_nodes = True
    node = scene.world.node_tree.nodes.get("Background")
    node.inputs["Color"].default_value = (*bg, 1.0)
    light = bpy.data.lights.new("Sun", "SUN")
    light.energy = energy
    sun = bpy.data.objects.new("Sun", light)
    sun.rotation_euler = sun_rotation
    scene.collection.objects.link(sun)


def _material(name, rgb):
    import warnings

    import bpy
    mat = bpy.data.materials.new(name)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)
        mat.use_nodes = True
    bsdf = mat.node_tree.nodes.get("Principled BSDF")
    bsdf.inputs["Base Color"].default_value = (*rgb, 1.0)
    bsdf.inputs["Roughness"].default_value = 0.45
    return mat


def _mesh_object(scene, name, V, F, mat, location=(0, 0, 0)):
    """A smooth-shaded mesh object from (n, 3) positions and (m, 3) triangles."""
    import bpy
    me = bpy.data.meshes.new(name)
    me.from_pydata(np.asarray(V, np.float64).tolist(), [], np.asarray(F).tolist())
    me.polygons.foreach_set("use_smooth", np.ones(len(me.polygons), bool))
    me.materials.append(mat)
    ob = bpy.data.objects.new(name, me)
    ob.location = location
    scene.collection.objects.link(ob)
    return ob


def _set_positions(ob, Y):
    ob.data.vertices.foreach_set("co", np.asarray(Y, np.float32).ravel())
    ob.data.update()


def _camera(scene, location, rotation, ortho_scale=None, lens=50.0):
    import bpy
    cam = bpy.data.cameras.new("Camera")
    if ortho_scale is not None:
        cam.type = "ORTHO"
        cam.ortho_scale = ortho_scale
    else:
        cam.lens = lens
    ob = bpy.data.objects.new("Camera", cam)
    ob.location, ob.rotation_euler = location, rotation
    scene.collection.objects.link(ob)
    scene.camera = ob
    return ob


def _render(scene, path):
    import bpy
    scene.render.filepath = str(path)
    bpy.ops.render.render(write_still=True, scene=scene.name)
    return Path(path)


def _atomic_copy(src, dst):
    from core.atomic import atomic_write
    with open(src, "rb") as fin, atomic_write(dst, "wb") as fout:
        shutil.copyfileobj(fin, fout)


# ------------------------------------------------------------------ core side
def _interp():
    """The core's interpolation entry points."""
    from core.cwf import Keyframe
    from core.interpolation import interpolate_keyframes, interpolate_reference
    return Keyframe, interpolate_keyframes, interpolate_reference


def grid(n, size):
    """(n+1)² vertices on [−size/2, size/2]² (z = 0) and 2n² triangles."""
    x = np.linspace(-size / 2, size / 2, n + 1)
    X, Y = np.meshgrid(x, x, indexing="xy")
    V = np.stack([X.ravel(), Y.ravel(), np.zeros(X.size)], 1)
    idx = np.arange((n + 1) ** 2).reshape(n + 1, n + 1)
    a, b = idx[:-1, :-1].ravel(), idx[:-1, 1:].ravel()
    c, d = idx[1:, 1:].ravel(), idx[1:, :-1].ravel()
    return V, np.concatenate([np.stack([a, b, c], 1), np.stack([a, c, d], 1)]).astype(np.int64)


# ------------------------------------------------------------------ the pictures
def bunny(cfg, out, work, log):
    """bunny.gif, bunny.mp4, bunny_strip.png."""
    from core.subdivision import Upsampler
    _, _, interpolate_reference = _interp()
    t0 = time.perf_counter()
    mesh, seq, ref = interpolate_reference(BUNNY, guide_frames=cfg.guide_frames)
    log(f"bunny: interpolated {len(seq)} frames ({time.perf_counter() - t0:.1f} s)")
    up = Upsampler(mesh, cfg.bunny_levels)
    scale = float(ref.config.get("wrinkle_amp_ratio", 1.0))
    frames = np.unique(np.linspace(0, len(seq) - 1, cfg.bunny_frames).round().astype(int))
    Z = seq.full_z()
    scene = _reset()
    _render_settings(scene, cfg.size, cfg.samples)
    _world_and_sun(scene, (math.radians(50), math.radians(10), math.radians(30)), 3.0)
    r0 = up(seq.omega[0], None, Z[0])
    ob = _mesh_object(scene, "bunny", r0.wrinkled(scale), up.F, _material("clay", (0.8, 0.62, 0.5)))
    ob.rotation_euler = (math.radians(90), 0, 0)              # the OBJ is y-up
    P = (np.asarray(up.V) @ np.array([[1, 0, 0], [0, 0, 1], [0, -1, 0]]))   # world coords
    centre = (P.max(0) + P.min(0)) / 2
    radius = np.linalg.norm(P.max(0) - P.min(0)) / 2
    d = np.array([0.15, -1.0, 0.35]) / np.linalg.norm([0.15, -1.0, 0.35])
    from mathutils import Vector
    loc = Vector(centre + d * radius * 3.2)
    rot = (Vector(centre) - loc).to_track_quat("-Z", "Y").to_euler()
    _camera(scene, loc, rot)
    pngs = []
    for i in frames:
        _set_positions(ob, up(seq.omega[i], None, Z[i]).wrinkled(scale))
        pngs.append(_render(scene, work / f"bunny_{i + 1:04d}.png"))
    log(f"bunny: rendered {len(pngs)} frames {cfg.size[0]}x{cfg.size[1]} "
        f"({time.perf_counter() - t0:.1f} s)")
    imgs = [read_png(p) for p in pngs]
    write_gif(out / "bunny.gif", [(255 * im + 0.5).astype(np.uint8) for im in imgs],
              delay_cs=8)
    pick = np.unique(np.linspace(0, len(imgs) - 1, cfg.strip_frames).round().astype(int))
    write_png(out / "bunny_strip.png", np.concatenate([imgs[j] for j in pick], axis=1))
    _video(pngs, out / "bunny.mp4", cfg.size, work)
    log(f"bunny: gif, strip (frames {', '.join(str(frames[j] + 1) for j in pick)}), mp4")


def _video(pngs, dst, size, work):
    """H.264 MP4 of PNG frames through the bpy module's sequencer and FFmpeg output."""
    import bpy
    sc = bpy.data.scenes.new("cwf_video")
    sc.render.resolution_x, sc.render.resolution_y = size
    sc.render.resolution_percentage = 100
    sc.render.fps = 12
    sed = sc.sequence_editor_create()
    strips = getattr(sed, "strips", None)
    strips = strips if strips is not None else sed.sequences
    st = strips.new_image(name="frames", filepath=str(pngs[0]), channel=1, frame_start=1)
    for p in pngs[1:]:
        st.elements.append(Path(p).name)
    sc.frame_start, sc.frame_end = 1, len(pngs)
    sc.render.use_sequencer = True
    ims = sc.render.image_settings
    if hasattr(ims, "media_type"):
        ims.media_type = "VIDEO"
    ims.file_format = "FFMPEG"
    sc.render.ffmpeg.format = "MPEG4"
    sc.render.ffmpeg.codec = "H264"
    sc.render.ffmpeg.constant_rate_factor = "MEDIUM"
    sc.render.use_file_extension = False
    tmp = work / "video.mp4"
    sc.render.filepath = str(tmp)
    bpy.ops.render.render(animation=True, scene=sc.name)
    _atomic_copy(tmp, dst)


def fig8(cfg, out, work, log):
    """fig8_methods.png and fig8_plot.png: linear blend, per-frame Knöppel, CWF (Fig. 8)."""
    from core.cwf import CWF
    from core.mesh import TriMesh
    from core.subdivision import Upsampler
    Keyframe, interpolate_keyframes, _ = _interp()
    L = 2.0
    V, F = grid(cfg.grid_n, L)
    mesh = TriMesh(V, F)
    f = 2 * np.pi * 3 / L                                    # three wavelengths across
    kfs = []
    for frame, k in ((0, (f, 0, 0)), (cfg.fig8_frames - 1, (0, f, 0))):
        k = np.array(k, float)
        om = (V[mesh.E[:, 1]] - V[mesh.E[:, 0]]) @ k
        kfs.append(Keyframe(frame, CWF(om, np.ones(len(V)), np.exp(1j * (V @ k)))))
    t0 = time.perf_counter()
    seqs = {m: interpolate_keyframes(mesh, kfs, method=m) for m in ("linear", "knoppel", "cwf")}
    log(f"fig8: three interpolations of {cfg.fig8_frames} frames "
        f"({time.perf_counter() - t0:.1f} s)")
    # the plot: mean amplitude |a z̃| and frame-to-frame change per frame
    colours = {"linear": (0.85, 0.2, 0.15), "knoppel": (0.15, 0.35, 0.85), "cwf": (0.1, 0.6, 0.25)}
    amp = {m: np.abs(s.amp * s.z).mean(1) for m, s in seqs.items()}
    kin = {m: (np.abs(np.diff(s.z, axis=0)) ** 2).mean(1) for m, s in seqs.items()}
    w = cfg.still_width
    top = line_plot([(amp[m], colours[m]) for m in seqs], (w, w * 3 // 10), ylim=(0, 1.05))
    kmax = max(v.max() for v in kin.values()) * 1.05 or 1.0
    bot = line_plot([(kin[m], colours[m]) for m in seqs], (w, w * 3 // 10), ylim=(0, kmax))
    write_png(out / "fig8_plot.png", np.concatenate([top, bot], axis=0))
    # the picture: 3 rows (methods) × 5 columns (t = 0, ¼, ½, ¾, 1)
    up = Upsampler(mesh, cfg.plane_levels)
    cols = np.linspace(0, cfg.fig8_frames - 1, 5).round().astype(int)
    scene = _reset()
    h = int(round(w * 3 / 5))
    _render_settings(scene, (w, h), cfg.samples)
    _world_and_sun(scene, (math.radians(68), 0, math.radians(35)), 4.0)
    mat = _material("paper", (0.78, 0.78, 0.74))
    gap = 1.12 * L
    for r, m in enumerate(seqs):
        Zm = seqs[m].full_z()
        for c, i in enumerate(cols):
            res = up(seqs[m].omega[i], None, Zm[i])
            _mesh_object(scene, f"{m}_{i}", res.wrinkled(0.07), up.F, mat,
                         ((c - 2) * gap, (1 - r) * gap, 0))
    _camera(scene, (0, 0, 10), (0, 0, 0), ortho_scale=5 * gap)
    _atomic_copy(_render(scene, work / "fig8.png"), out / "fig8_methods.png")
    log(f"fig8: rendered {w}x{h} ({time.perf_counter() - t0:.1f} s)")


def profiles(cfg, out, work, log):
    """profiles.png: the presets (sharpness 1) and a Custom curve on the same patch."""
    from core.mesh import TriMesh
    from core.profiles import Profile, resolution_warning, vertices_per_wavelength
    from core.subdivision import Upsampler
    t0 = time.perf_counter()
    L = 2.0
    V, F = grid(cfg.grid_n, L)
    mesh = TriMesh(V, F)
    k = np.array([2 * np.pi * 3 / L, 0, 0])
    om = (V[mesh.E[:, 1]] - V[mesh.E[:, 0]]) @ k
    up = Upsampler(mesh, cfg.plane_levels + 1)
    res = up(om, None, np.exp(1j * (V @ k)))
    n = 64
    phij = 2 * np.pi * np.arange(n) / n
    items = [Profile("SINE"), Profile("FOLD", 1.0), Profile("CREASE", 1.0),
             Profile("RIDGE", 1.0), Profile.custom(np.cos(phij + 0.7 * np.sin(phij)))]
    q = vertices_per_wavelength(res.E, res.omega, res.V.shape[0])
    msg = resolution_warning(items[1], q, amp=res.amp)
    log(f"profiles: {np.median(q):.1f} fine vertices per wavelength" + (f" ({msg})" if msg else ""))
    scene = _reset()
    w = cfg.still_width
    h = int(round(w * 0.3))
    _render_settings(scene, (w, h), cfg.samples)
    _world_and_sun(scene, (math.radians(25), math.radians(62), 0), 4.0)   # across the crests
    mat = _material("skin", (0.82, 0.6, 0.52))
    gap = 1.1 * L
    for c, p in enumerate(items):
        _mesh_object(scene, repr(p), res.wrinkled(0.1, p), up.F, mat, ((c - 2) * gap, 0, 0))
    _camera(scene, (0, -7.0, 4.5), (math.radians(57), 0, 0), ortho_scale=5 * gap)
    _atomic_copy(_render(scene, work / "profiles.png"), out / "profiles.png")
    log(f"profiles: rendered {w}x{h} ({time.perf_counter() - t0:.1f} s)")


def _plane_wave_keyframe(mesh, frame, k, amp):
    """core.cwf.Keyframe of the plane wave e^{i k·x} with constant amplitude ``amp``."""
    from core.cwf import CWF, Keyframe
    V, E = mesh.V, mesh.E
    k = np.asarray(k, dtype=np.float64)
    return Keyframe(frame, CWF((V[E[:, 1]] - V[E[:, 0]]) @ k, np.full(len(V), float(amp)),
                               np.exp(1j * (V @ k))))


def _turned(k, deg):
    c, s = math.cos(math.radians(deg)), math.sin(math.radians(deg))
    return (c * k[0] - s * k[1], s * k[0] + c * k[1], 0.0)


def layers(cfg, out, work, log):
    """layers.png: two wrinkle layers, each interpolated on its own (core.interpolate) and
    upsampled on the same Loop mesh, their displacements s_l·a_l·P_l(φ_l)·n summed (the
    add-on's layered bake, cwf_addon/bake/bake.py)."""
    from core.mesh import TriMesh
    from core.profiles import Profile
    from core.subdivision import Upsampler
    _, interpolate_keyframes, _ = _interp()
    t0 = time.perf_counter()
    L = 2.0
    V, F = grid(cfg.grid_n, L)
    mesh = TriMesh(V, F)
    broad = (2 * np.pi * 1.5 / L, 0.0, 0.0)               # 1.5 folds across, along x
    fine = _turned((2 * np.pi * 6 / L, 0.0, 0.0), 75.0)   # 6 per length, nearly along y
    folds = interpolate_keyframes(mesh, [_plane_wave_keyframe(mesh, 0, broad, 1.0),
                                         _plane_wave_keyframe(mesh, 4, _turned(broad, 40), 1.0)])
    fine_seq = interpolate_keyframes(mesh, [_plane_wave_keyframe(mesh, 2, fine, 1.0),
                                            _plane_wave_keyframe(mesh, 4, _turned(fine, -30),
                                                                 1.0)])
    log(f"layers: two interpolations ({time.perf_counter() - t0:.1f} s)")
    up = Upsampler(mesh, cfg.plane_levels + 1)
    looks = ((folds, Profile("FOLD", 0.8), 0.2), (fine_seq, Profile("CREASE", 0.6), 0.03))
    cols = (0, 2, 3, 4)
    rows = [[], [], []]                                    # folds, fine, sum (displaced)
    for f in cols:
        H = np.zeros(up.V.shape[0])
        for r, (seq, prof, s) in enumerate(looks):
            i = int(np.clip(f - seq.frames[0], 0, len(seq.frames) - 1))   # held outside
            res = up(seq.omega[i], None, seq.amp[i] * seq.z[i])
            h = s * prof.height(res.z)
            H = H + h
            rows[r].append(np.asarray(up.V) + h[:, None] * np.asarray(up.N))
        rows[2].append(np.asarray(up.V) + H[:, None] * np.asarray(up.N))
    scene = _reset()
    w = cfg.still_width
    h = int(round(w * 3 / 4))
    _render_settings(scene, (w, h), cfg.samples)
    _world_and_sun(scene, (math.radians(55), 0, math.radians(-20)), 4.0)   # grazing light
    mat = _material("cloth", (0.62, 0.5, 0.42))
    gap = 1.12 * L
    for r, shapes in enumerate(rows):
        for c, Y in enumerate(shapes):
            _mesh_object(scene, f"layers_{r}_{c}", Y, up.F, mat,
                         ((c - 1.5) * gap, (1 - r) * gap, 0))
    _camera(scene, (0, -6.0, 10.4), (math.radians(30), 0, 0), ortho_scale=4.1 * gap)
    _atomic_copy(_render(scene, work / "layers.png"), out / "layers.png")
    log(f"layers: rendered {w}x{h} ({time.perf_counter() - t0:.1f} s)")


def _sleeve(n_around, n_up, height=2.0, radius=0.5):
    """Open cylinder along z: (n_around (n_up + 1), 3) positions and outward triangles."""
    t = np.arange(n_around) * 2 * np.pi / n_around
    h = np.linspace(0.0, height, n_up + 1)
    V = np.stack([np.tile(radius * np.cos(t), h.size), np.tile(radius * np.sin(t), h.size),
                  np.repeat(h, n_around)], 1)
    i, j = np.meshgrid(np.arange(n_up), np.arange(n_around), indexing="ij")
    a = (i * n_around + j).ravel()
    b = (i * n_around + (j + 1) % n_around).ravel()
    F = np.concatenate([np.stack([a, b, b + n_around], 1), np.stack([a, b + n_around, a + n_around], 1)])
    return V, F.astype(np.int64)


def _elbow(V, angle, width=0.3):
    """Two-bone linear blend skin: the upper half turns by ``angle`` about the x axis
    through (0, 0, 1), weights blended smoothly over |z − 1| < width."""
    w = np.clip((V[:, 2] - (1 - width)) / (2 * width), 0, 1)
    w = w * w * (3 - 2 * w)
    c, s = np.cos(angle), np.sin(angle)
    R = np.array([[1, 0, 0], [0, c, s], [0, -s, c]])
    return (1 - w)[:, None] * V + w[:, None] * ((V - [0, 0, 1]) @ R.T + [0, 0, 1])


def _twisted(V, turn, height=2.0):
    t = turn * V[:, 2] / height
    c, s = np.cos(t), np.sin(t)
    return np.stack([c * V[:, 0] - s * V[:, 1], s * V[:, 0] + c * V[:, 1], V[:, 2]], 1)


def deformation(cfg, out, work, log):
    """deformation.png: wrinkles generated from the deformation (issue 15): a sleeve bent
    at the elbow, keyframes every 5 frames (core.deformation) interpolated by the CWF
    solve, frames 0, 5, 10, 15, 20; then a twisted sleeve (one keyframe)."""
    from core.deformation import keyframe_from_deformation, keyframes_from_deformation
    from core.mesh import TriMesh
    from core.subdivision import Upsampler
    Keyframe, interpolate_keyframes, _ = _interp()
    t0 = time.perf_counter()
    n_around, n_up, levels = cfg.sleeve
    V0, F = _sleeve(n_around, n_up)
    lam = 0.16
    frames = np.arange(0, 21, 5)
    pos = {int(f): _elbow(V0, -1.1 * f / 20) for f in range(21)}      # bends towards −y
    kfs = keyframes_from_deformation(V0, F, frames, [pos[int(f)] for f in frames], lam)
    mesh = TriMesh(V0, F)
    seq = interpolate_keyframes(mesh, kfs)
    twist = _twisted(V0, 0.5)
    tk = keyframe_from_deformation(V0, F, twist, lam)
    log(f"deformation: {len(kfs)} keyframes + interpolation + twist "
        f"({time.perf_counter() - t0:.1f} s)")
    up = Upsampler(mesh, levels)
    shapes = []
    for f in frames:
        i = int(f - frames[0])
        r = up(seq.omega[i], None, seq.amp[i] * seq.z[i])
        X = up.fine_positions(pos[int(f)])
        shapes.append(X + r.z.real[:, None] * up.fine_normals(X))
    r = up(tk.omega, None, tk.amp * tk.z)
    X = up.fine_positions(twist)
    shapes.append(X + r.z.real[:, None] * up.fine_normals(X))
    scene = _reset()
    w = min(cfg.still_width, 800)                    # a small strip
    h = int(round(w * 0.3))
    _render_settings(scene, (w, h), cfg.samples)
    _world_and_sun(scene, (math.radians(60), 0, math.radians(-60)), 4.0)
    mat = _material("cloth", (0.35, 0.45, 0.7))
    gap = 2.2
    for c, Y in enumerate(shapes):
        _mesh_object(scene, f"sleeve_{c}", Y, up.F, mat, (0, (c - 2.5) * gap, 0))
    # looking along −x at the y–z plane of the bend, the inner side (−y) faces left
    _camera(scene, (10, 0, 1.0), (math.radians(90), 0, math.radians(90)),
            ortho_scale=len(shapes) * gap)
    _atomic_copy(_render(scene, work / "deformation.png"), out / "deformation.png")
    log(f"deformation: rendered {w}x{h} ({time.perf_counter() - t0:.1f} s)")


ITEMS = ("bunny", "fig8", "profiles", "layers", "deformation")


def main(argv=None):
    ap = argparse.ArgumentParser(description="Render the README gallery into docs/img.")
    ap.add_argument("--out", type=Path, default=ROOT / "docs" / "img")
    ap.add_argument("--tiny", action="store_true", help="seconds-long configuration (tests)")
    ap.add_argument("--only", choices=ITEMS, action="append",
                    help="render only this item (repeat for several; default: all)")
    args = ap.parse_args(argv)
    os.environ.setdefault("BLENDER_USER_RESOURCES", tempfile.mkdtemp(prefix="cwf-gallery-"))
    cfg = TINY if args.tiny else FULL
    args.out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()

    def log(msg):
        print(f"[{time.perf_counter() - t0:6.1f} s] {msg}", flush=True)

    with tempfile.TemporaryDirectory(prefix="cwf-gallery-") as work:
        for name in args.only or ITEMS:
            globals()[name](cfg, args.out, Path(work), log)
    log(f"gallery written to {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
