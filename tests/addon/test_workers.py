"""Segment worker processes from a user's script: a top-level bpy script without
``if __name__ == "__main__"`` bakes with ``workers=2`` in worker processes (which must not
re-import it) and gets the serial bake's shape keys bit for bit."""
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]

SCRIPT = """\
import json
import sys
sys.path.insert(0, {root!r})
import bpy
import numpy as np
import cwf_addon
from cwf_addon import api
from cwf_addon.bake import segments
from cwf_addon.mesh import bridge

print("top-level script ran", file=sys.stderr)     # a worker re-importing it would print too
cwf_addon.register(cli=False)
bpy.ops.mesh.primitive_ico_sphere_add(subdivisions=3, radius=1.0)
ob = bpy.context.active_object
ob.cwf.levels = 1
scene = bpy.context.scene
scene.frame_start, scene.frame_end = 1, 17
mesh = bridge.mesh_to_trimesh(ob)
for f, a in ((1, 0.0), (9, 0.8), (17, 1.6)):
    k = 4.0 * np.array([np.cos(a), np.sin(a), 0.3])
    omega = (mesh.V[mesh.E[:, 1]] - mesh.V[mesh.E[:, 0]]) @ k
    cwf = api.make_cwf(omega, np.full(mesh.n_vertices, 0.01), np.exp(1j * (mesh.V @ k)))
    api.add_keyframe(ob, f, cwf, mesh=mesh)
res, _ = api.bake_object(ob, workers=int(sys.argv[1]),
                         interp_options={{"parallel": sys.argv[2]}})
keys = {{}}
for kb in res.data.shape_keys.key_blocks[1:]:
    b = np.empty(len(kb.data) * 3, dtype=np.float32)
    kb.data.foreach_get("co", b)
    keys[kb.name] = b
np.savez(sys.argv[3], **keys)
st = segments.last_stats(ob.name)["segments"]
print(json.dumps([[s["parallel"], s["workers"]] for s in st]))
"""


def _run(tmp_path, workers, mode):
    script = tmp_path / "bake_script.py"
    script.write_text(SCRIPT.format(root=str(ROOT)))
    out = tmp_path / f"keys_{workers}.npz"
    env = dict(os.environ, BLENDER_USER_RESOURCES=str(tmp_path / "user"))
    p = subprocess.run([sys.executable, str(script), str(workers), mode, str(out)],
                       cwd=tmp_path, env=env, capture_output=True, text=True, timeout=600)
    assert p.returncode == 0, p.stderr[-2000:]
    assert p.stderr.count("top-level script ran") == 1, p.stderr[-2000:]
    return dict(np.load(out)), json.loads(p.stdout.strip().splitlines()[-1])


def test_an_unguarded_script_bakes_with_two_workers_as_serially(tmp_path):
    pytest.importorskip("bpy")
    par, how = _run(tmp_path, 2, "process")
    assert how == [["process", 2], ["process", 2]]
    ser, how = _run(tmp_path, 1, "process")
    assert how == [["serial", 1], ["serial", 1]]
    assert len(par) == 17 and par.keys() == ser.keys()
    assert all(np.array_equal(par[k], ser[k]) for k in par)


def test_the_preference_and_the_cli_option_set_the_workers(ext, monkeypatch, capsys):
    """One setting: the Worker Processes preference (0: one per core), ``--workers N`` on
    the command line (checked before any work), ``workers=N`` on bake_object."""
    import bpy
    from tests.addon.conftest import MODULE
    from tests.addon.helpers import plane_wave, sphere_object
    par = ext.core.interpolation.parallel
    monkeypatch.setattr(par, "AUTO_MIN_WORK", 1)
    monkeypatch.setattr(par, "default_workers", lambda: 3)
    ob, mesh = sphere_object(ext, level=1)
    ob.cwf.levels = 1
    for f, a in ((1, 0.0), (4, 0.7), (7, 1.4)):
        k = 4.0 * np.array([np.cos(a), np.sin(a), 0.3])
        ext.cwf_addon.api.add_keyframe(ob, f, plane_wave(ext, mesh, k), mesh=mesh)
    bpy.context.scene.frame_start, bpy.context.scene.frame_end = 1, 7
    prefs = bpy.context.preferences.addons[MODULE].preferences
    assert prefs.workers == 0
    for setting, want in ((0, 2), (1, 1), (2, 2)):       # two segments: at most 2 workers
        prefs.workers = setting
        ext.cwf_addon.api.bake_object(ob, interp_options={"cache": None})
        st = ext.cwf_addon.bake.segments.last_stats(ob.name)["segments"]
        assert {s["workers"] for s in st} == {want}, setting
    ext.cwf_addon.api.bake_object(ob, workers=1, interp_options={"cache": None})
    st = ext.cwf_addon.bake.segments.last_stats(ob.name)["segments"]
    assert {s["parallel"] for s in st} == {"serial"}      # the argument wins
    prefs.workers = 0
    for bad in ("0", "-2"):
        assert ext.cwf_addon.cli.main(["bake", "--object", "Sphere", "--workers", bad]) == 2
        assert f"error: --workers: expected an integer >= 1, got {bad}" in \
            capsys.readouterr().err
