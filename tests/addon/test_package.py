"""The built zip installs with bpy.ops.extensions.package_install_files and enables.

Builds for the current platform and Python only (wheels cached in ~/.cache/cwf-wheels, or
$CWF_WHEEL_CACHE), then installs into a fresh Blender user folder in a subprocess (a second
copy of the add-on cannot be enabled beside the test copy in this process) and bakes a
small object with the installed copy, so its bundled scipy and core are used.
"""
import os
import platform
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest


ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "tools"))
import package  # noqa: E402


def _current_platform():
    m = platform.machine().lower()
    if sys.platform.startswith("linux") and m in ("x86_64", "amd64"):
        return "linux-x64"
    if sys.platform == "darwin":
        return "macos-arm64" if m == "arm64" else "macos-x64"
    if sys.platform == "win32":
        return "windows-x64"
    pytest.skip(f"no packaged platform for {sys.platform} {m}")


SCRIPT = textwrap.dedent('''
    import sys, tempfile, os
    import bpy, addon_utils
    zip_path = sys.argv[1]
    r = bpy.ops.extensions.package_install_files(filepath=zip_path, repo='user_default',
                                                 enable_on_install=True)
    assert r == {'FINISHED'}, r
    name = "bl_ext.user_default.complex_wrinkle_fields"
    assert name in bpy.context.preferences.addons, list(bpy.context.preferences.addons.keys())
    mod = sys.modules[name]
    print("INSTALLED", os.path.dirname(mod.__file__))
    print("OPERATOR", bpy.ops.cwf.bake.get_rna_type().name)
    import numpy as np
    bpy.ops.wm.read_homefile(use_empty=True)
    t = (1 + 5 ** 0.5) / 2
    V = np.array([[-1, t, 0], [1, t, 0], [-1, -t, 0], [1, -t, 0], [0, -1, t], [0, 1, t],
                  [0, -1, -t], [0, 1, -t], [t, 0, -1], [t, 0, 1], [-t, 0, -1], [-t, 0, 1]])
    F = np.array([[0, 11, 5], [0, 5, 1], [0, 1, 7], [0, 7, 10], [0, 10, 11], [1, 5, 9],
                  [5, 11, 4], [11, 10, 2], [10, 7, 6], [7, 1, 8], [3, 9, 4], [3, 4, 2],
                  [3, 2, 6], [3, 6, 8], [3, 8, 9], [4, 9, 5], [2, 4, 11], [6, 2, 10],
                  [8, 6, 7], [9, 8, 1]])
    api = mod.cwf_addon.api
    ob = api.object_from_arrays("Ico", V, F)
    mesh = mod.cwf_addon.mesh.bridge.mesh_to_trimesh(ob)
    k = np.array([3.0, 1.0, 0.0])
    omega = (mesh.V[mesh.E[:, 1]] - mesh.V[mesh.E[:, 0]]) @ k
    api.add_keyframe(ob, 1, omega=omega, amp=np.full(12, 0.05), z=np.exp(1j * mesh.V @ k))
    res, _ = api.bake_object(ob, frames=(1, 2), levels=1)
    print("BAKED", res.name, len(res.data.vertices), len(res.data.shape_keys.key_blocks))
    import scipy
    print("SCIPY", scipy.__file__)
''')


def test_built_zip_installs_and_enables(tmp_path):
    plat = _current_platform()
    py = f"{sys.version_info.major}.{sys.version_info.minor}"
    cache = Path(os.environ.get("CWF_WHEEL_CACHE", Path.home() / ".cache" / "cwf-wheels"))
    zips = package.build(cache, [plat], [py], tmp_path / "dist")
    assert [z.name for z in zips] == [f"complex_wrinkle_fields-0.1.0-{plat.replace('-', '_')}.zip"]
    import zipfile
    names = zipfile.ZipFile(zips[0]).namelist()
    assert "blender_manifest.toml" in names and "cwf_addon/bake/bake.py" in names
    assert not any(n.startswith(("tests/", ".venv", ".git/", "bench/")) for n in names)
    assert any(n.startswith("wheels/scipy-") for n in names)
    assert not any(n.startswith("wheels/numpy") for n in names)
    env = dict(os.environ, BLENDER_USER_RESOURCES=str(tmp_path / "user"))
    script = tmp_path / "install.py"
    script.write_text(SCRIPT)
    out = subprocess.run([sys.executable, str(script), str(zips[0])], env=env, cwd=tmp_path,
                         capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stdout[-3000:] + out.stderr[-3000:]
    lines = dict(ln.split(" ", 1) for ln in out.stdout.splitlines()
                 if ln.split(" ", 1)[0] in ("INSTALLED", "OPERATOR", "BAKED", "SCIPY"))
    assert lines["INSTALLED"].startswith(str(tmp_path / "user"))
    assert lines["OPERATOR"] == "Bake Wrinkles"
    assert lines["BAKED"] == "Ico_wrinkles 42 3"
