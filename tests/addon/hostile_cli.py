"""Shared helpers of the add-on CLI's hostile-input and fault suites: a scene
.blend to tamper with, ``python -m cwf_addon`` in a subprocess, folder snapshots, and the
exact promise (exit 2, one ``error:`` line naming the file or object, nothing changed;
exit 0 with finite results and nothing changed but the outputs named)."""
import os
import subprocess
import sys
from pathlib import Path

import numpy as np

from tests.addon.helpers import plane_wave, sphere_object
from tests.core.hostile import snapshot  # noqa: F401 (the suites import it from here)

ROOT = Path(__file__).resolve().parents[2]


def run_cli(argv, cwd, timeout=240, script=None):
    """Run ``python -m cwf_addon argv`` (or ``python -c script``) in ``cwd``; returns the
    CompletedProcess. A hang fails the test through ``timeout``."""
    env = dict(os.environ, PYTHONPATH=str(ROOT),
               BLENDER_USER_RESOURCES=str(Path(cwd) / ".." / "cwf-user"))
    cmd = [sys.executable] + (["-c", script] if script else ["-m", "cwf_addon"])
    return subprocess.run(cmd + [str(a) for a in argv], cwd=cwd, env=env,
                          capture_output=True, text=True, timeout=timeout)


def assert_promise(r, folder, before, outputs, names):
    """rc 0: only ``outputs`` (relative names) new or changed; rc 2: one ``error:`` line
    naming one of ``names`` and ``folder`` unchanged. No traceback either way."""
    assert "Traceback" not in r.stderr, r.stderr[-3000:]
    assert r.returncode in (0, 2), (r.returncode, r.stderr[-3000:])
    after = snapshot(folder)
    if r.returncode == 2:
        lines = r.stderr.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("error: "), r.stderr
        assert any(str(n) in lines[0] for n in names), (names, lines[0])
        assert after == before, sorted(set(after.items()) ^ set(before.items()))
        return lines[0]
    changed = {k for k in set(after) | set(before) if after.get(k) != before.get(k)}
    # the bake's segment cache beside the .blend (//cwf_cache/<object>/) is ours too
    changed = {k for k in changed if not k.startswith("cwf_cache" + os.sep)}
    assert changed <= set(outputs), (changed, outputs)
    assert not [k for k in after if ".cwf-tmp." in k or ".cwf_tmp" in k], after
    return None


def scene_blend(ext, path, keyframes=((1, (8, 3, 0)), (3, (3, 8, 0)))):
    """Save ``path``: object Base (icosphere level 1) with plane-wave keyframes, scene
    frames 1..3, levels 1. Returns the object (still open)."""
    import bpy
    ob, mesh = sphere_object(ext, level=1)
    for frame, k in keyframes:
        ext.cwf_addon.api.add_keyframe(ob, frame, plane_wave(ext, mesh, k))
    ob.cwf.levels = 1
    scene = bpy.context.scene
    scene.frame_start, scene.frame_end = 1, 3
    if path is not None:
        bpy.ops.wm.save_as_mainfile(filepath=str(path))
    return ob


def assert_finite_blend(ext, path):
    """Every shape key and PC2 cache of every bake result in ``path`` is finite (float32)."""
    import bpy
    bpy.ops.wm.open_mainfile(filepath=str(path))
    for ob in bpy.data.objects:
        key = ob.data.shape_keys if ob.type == 'MESH' else None
        for kb in (key.key_blocks if key is not None else []):
            buf = np.empty(3 * len(kb.data), dtype=np.float32)
            kb.data.foreach_get("co", buf)
            assert np.all(np.isfinite(buf)), (ob.name, kb.name)
        for mod in ob.modifiers:
            if mod.type == 'MESH_CACHE':
                pos, _, _ = ext.cwf_addon.bake.pc2.read_pc2(bpy.path.abspath(mod.filepath))
                assert np.all(np.isfinite(pos)), mod.filepath
