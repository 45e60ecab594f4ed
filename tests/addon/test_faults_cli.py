"""Faults while ``python -m cwf_addon bake-data`` saves: SIGKILL in Blender's
write or just before the rename, two concurrent writers of one output, and the cleanup of
an interrupted run's leftovers by the next (ours only). The visible target is always the
complete old or the complete new file."""
import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest

import bpy

from tests.addon.hostile_cli import ROOT, run_cli, snapshot  # noqa: E402
from tests.core.hostile import make_dataset  # noqa: E402

pytestmark = pytest.mark.skipif(os.name != "posix", reason="SIGKILL is POSIX")

KILLER = f"""
import os, signal, sys
sys.path.insert(0, {str(ROOT)!r})
import bpy
import cwf_addon
import cwf_addon.cli as cli
where = sys.argv.pop(1)
if where == "in_save":        # Blender killed half-way through writing <tmp>@
    def save(filepath, **kw):
        with open(filepath + "@", "wb") as fh:
            fh.write(b"BLENDER17-01v0503" + b"\\0" * 100)
        os.kill(os.getpid(), signal.SIGKILL)
    class Ops:
        save_as_mainfile = staticmethod(save)
        read_homefile = staticmethod(bpy.ops.wm.read_homefile)
        open_mainfile = staticmethod(bpy.ops.wm.open_mainfile)
    bpy.ops.wm = Ops()
else:                          # killed between Blender's write and the rename
    real = os.replace
    def replace(a, b):
        if str(b).endswith("out.blend"):
            os.kill(os.getpid(), signal.SIGKILL)
        return real(a, b)
    os.replace = replace
sys.exit(cli.main(sys.argv[1:], standalone=True, register=cwf_addon.ensure_registered))
"""

BAKE = ["bake-data", "ds/data.json", "--out", "out.blend", "--quiet"]


def leftovers(folder):
    return sorted(p.name for p in Path(folder).iterdir() if ".cwf-tmp." in p.name
                  or ".cwf_tmp" in p.name)


@pytest.fixture()
def work(tmp_path):
    w = tmp_path / "w"
    make_dataset(w / "ds", num_frame=3)
    return w


def test_sigkill_keeps_the_old_output_and_the_next_run_cleans_up(ext, work):
    r = run_cli(BAKE + ["--frames", "1:2"], work)
    assert r.returncode == 0, r.stderr
    old = (work / "out.blend").read_bytes()
    for where in ("in_save", "before_rename"):
        k = run_cli([where] + BAKE, work, script=KILLER)
        assert k.returncode == -signal.SIGKILL, k.stderr[-2000:]
        assert (work / "out.blend").read_bytes() == old          # the complete old file
        assert leftovers(work), where                             # recognisably ours
    r = run_cli(BAKE, work)
    assert r.returncode == 0, r.stderr
    assert leftovers(work) == []                                  # cleaned by the next run
    assert (work / "out.blend").read_bytes() != old
    bpy.ops.wm.open_mainfile(filepath=str(work / "out.blend"))
    assert len(bpy.data.objects["ds_wrinkles"].data.shape_keys.key_blocks) == 4   # 3 + Basis


def test_concurrent_writers_of_one_output(ext, work):
    env = dict(os.environ, PYTHONPATH=str(ROOT),
               BLENDER_USER_RESOURCES=str(work.parent / "cwf-user"))
    procs = [subprocess.Popen([sys.executable, "-m", "cwf_addon"] + BAKE + ["--frames", fr],
                              cwd=work, env=env, stdout=subprocess.PIPE,
                              stderr=subprocess.PIPE, text=True)
             for fr in ("1:2", "1:3")]
    results = [(p.wait(timeout=300), p.stderr.read()) for p in procs]
    for p in procs:
        p.stdout.close()
        p.stderr.close()
    assert [rc for rc, _ in results] == [0, 0], results
    assert leftovers(work) == []
    bpy.ops.wm.open_mainfile(filepath=str(work / "out.blend"))    # one complete file
    n = len(bpy.data.objects["ds_wrinkles"].data.shape_keys.key_blocks)
    assert n in (3, 4)


def test_cleanup_removes_only_leftovers_of_dead_runs(ext, work):
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"],
                          capture_output=True, text=True).stdout.strip()
    mine = [f".out.blend.cwf-tmp.{dead}.0badc0de", f".out.blend.cwf-tmp.{dead}.0badc0de@"]
    kept = [f".out.blend.cwf-tmp.{os.getpid()}.live0000",   # a live writer's temporary
            ".out.blend.notes", ".other.blend.cwf-tmp.1.x"]     # not ours / another target
    for name in mine + kept:
        (work / name).write_bytes(b"x")
    before = {k: v for k, v in snapshot(work).items() if k in kept}
    r = run_cli(BAKE, work)
    assert r.returncode == 0, r.stderr
    names = set(os.listdir(work))
    assert not names & set(mine)
    assert {k: v for k, v in snapshot(work).items() if k in kept} == before
