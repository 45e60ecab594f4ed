"""Catalogue of malformed inputs against every command (issue 11): counts per class.

    python tools/catalogue.py [--repo PATH] [--python EXE] [--timeout S] [--only core|addon]

Runs ``python -m core upsample|stripes|edit|interpolate`` and ``python -m cwf_addon
bake|bake-data|farm-job|farm-solve|farm-bake`` of the checkout ``--repo`` (default: this one)
on generated bad inputs (damaged files and settings, tampered segment-cache entries, foreign
output folders, duplicate layer names), each in a fresh folder and a subprocess (address
space limited to 6 GB so a runaway allocation ends in MemoryError, not the OOM killer), and
classifies every run:

traceback      "Traceback" on stderr (or a crash by signal)
hang           still running after ``--timeout`` seconds
wrong-data     exit 0 with NaN/inf written, a refusal expected but exit 0, or an object the
               bake did not make deleted
changed-files  an input changed, a file left that the run was not asked to write, or a
               refused run that changed anything
clean          none of the above (exit 2 with one ``error:`` line, or a correct success)

The data sets are written by this checkout's tests.core.hostile (plain text formats), so
``--repo`` may be an older commit (``git worktree add /tmp/old <commit>``).
"""
from __future__ import annotations

import argparse
import json
import os
import resource
import shutil
import subprocess
import sys
import tempfile
from collections import Counter
from pathlib import Path

HERE = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(HERE))

from tests.core.hostile import make_dataset, snapshot  # noqa: E402

TAMPER = r"""
import sys, json, numpy as np, bpy
sys.path.insert(0, sys.argv[1])
import cwf_addon
cwf_addon.ensure_registered()
src, dst, kind = sys.argv[2:5]
bpy.ops.wm.open_mainfile(filepath=src)
ob = bpy.data.objects["ds"]
it = ob.cwf.keyframes[0]
def arr(key, f):
    x = np.array(it[key], dtype=np.float64); del it[key]; v = f(x)
    if v is not None: it[key] = v
if kind == "omega_1e308": arr("_omega", lambda x: np.where(np.arange(x.size) == 3, 1e308, x))
elif kind == "amp_nan": arr("_amp", lambda x: np.where(np.arange(x.size) == 3, np.nan, x))
elif kind == "z_short": arr("_z", lambda x: x[:-2])
elif kind == "z_missing": arr("_z", lambda x: None)
elif kind == "omega_string": arr("_omega", lambda x: "oops")
elif kind == "scale_nan": ob.cwf["displacement_scale"] = float("nan")
elif kind == "scale_inf": ob.cwf["displacement_scale"] = float("inf")
elif kind == "kf_max": ob.cwf.keyframes[1].frame = 2 ** 31 - 1
elif kind == "scene_million": bpy.context.scene.frame_end = 1048574
elif kind == "foreign":
    mine = bpy.data.objects.new("Mine", bpy.data.meshes.new("user mesh"))
    bpy.context.scene.collection.objects.link(mine); ob.cwf.result = mine
elif kind == "pc2_outside":
    ob.cwf.use_pc2 = True; ob.cwf.pc2_path = "//../outside.pc2"
elif kind == "dup_layer":       # a file from before layer names were unique
    ob.cwf.layers.add(); assert ob.cwf.layers[0].name == ob.cwf.layers[1].name
bpy.ops.wm.save_as_mainfile(filepath=dst)
"""

INSPECT = r"""
import sys, json, numpy as np, bpy
bpy.ops.wm.open_mainfile(filepath=sys.argv[1])
bad = False
for ob in bpy.data.objects:
    key = ob.data.shape_keys if ob.type == 'MESH' and ob.data else None
    for kb in (key.key_blocks if key else []):
        b = np.empty(3 * len(kb.data), dtype=np.float32); kb.data.foreach_get("co", b)
        bad |= not np.all(np.isfinite(b)) or bool(np.any(np.abs(b) > 1e30))
print(json.dumps({"objects": [o.name for o in bpy.data.objects], "nonfinite": bool(bad)}))
"""


def _limit():
    resource.setrlimit(resource.RLIMIT_AS, (6 << 30, 6 << 30))


def nonfinite_text(folder, names):
    for name in names:
        for p in [folder / name] + list((folder / name).rglob("*")):
            if p.is_file() and p.suffix in (".txt", ".obj"):
                for tok in p.read_text(errors="replace").split():
                    try:
                        v = float(tok)
                    except ValueError:
                        continue
                    if v != v or abs(v) > 3.4e38:
                        return True
    return False


def corrupt(path, kind):
    lines = path.read_bytes().split(b"\n")
    i = min(5, len(lines) - 2)
    if kind == "utf8":
        lines[i] = lines[i] + b" \xff\xfe"
    elif kind == "truncate":
        lines = lines[: len(lines) // 2] + [lines[len(lines) // 2][:3]]
    else:
        parts = lines[i].split(b" ")
        parts[-1] = kind.encode()
        lines[i] = b" ".join(parts)
    path.write_bytes(b"\n".join(lines))


CACHE_TAMPER = r"""
import io, os, sys, zipfile, numpy as np
path, kind = sys.argv[1:3]
with np.load(path) as d:
    arrays = {k: np.array(d[k]) for k in d.files}
if kind == "z_scaled":
    arrays["z"] = arrays["z"] * 1e6
elif kind == "pickled":
    arrays["z"] = np.array([object()] * 3, dtype=object)
if kind in ("z_scaled", "pickled"):
    with open(path, "wb") as fh:
        np.savez(fh, **arrays)
elif kind == "garbage":
    open(path, "wb").write(os.urandom(4000))
elif kind == "symlink":
    os.replace(path, path + ".real"); os.symlink(path + ".real", path)
elif kind == "zip_bomb":
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as zf:
        for k, a in arrays.items():
            if k != "z":
                b = io.BytesIO(); np.save(b, a); zf.writestr(k + ".npy", b.getvalue())
        n = (1 << 30) // 16
        with zf.open("z.npy", "w", force_zip64=True) as fh:
            h = io.BytesIO()
            np.lib.format.write_array_header_1_0(
                h, {"descr": "<c16", "fortran_order": False, "shape": (1, n)})
            fh.write(h.getvalue())
            for _ in range(16 * n >> 20):
                fh.write(bytes(1 << 20))
"""


def special_setup(kind, work, blend, python, env):
    """argv of the cache / farm / layer cases (``kind`` 'cache:…' or 'farm:…') after
    preparing ``work`` (the shot ``in.blend``, a first bake, a tampered entry, a foreign
    folder); None when the preparation failed."""
    shutil.copyfile(blend, work / "in.blend")
    bake = ["-m", "cwf_addon", "bake", "--blend", "in.blend", "--object", "ds", "--out",
            "out.blend", "--quiet"]
    fam, what = kind.split(":", 1)
    if fam == "cache":
        if what == "unwritable":
            (work / "afile").write_text("in the way")
            return bake + ["--cache", "afile/cache"]
        subprocess.run([python] + bake, cwd=work, env=env, capture_output=True, timeout=300)
        entries = sorted((work / "cwf_cache").rglob("*.npz"))
        if not entries:
            return None
        subprocess.run([python, "-c", CACHE_TAMPER, str(entries[0]), what], env=env,
                       capture_output=True, timeout=300)
        return bake
    job = ["-m", "cwf_addon", "farm-job", "--blend", "in.blend", "--out", "bundle"]
    if what == "foreign-out":           # another command's output folder
        (work / "bundle").mkdir()
        (work / "bundle" / ".cwf-output").write_text('{"command": "interpolate"}\n')
        (work / "bundle" / "zvals_0.txt").write_text("1 0\n")
        return job
    if what == "output-is-shot-folder":
        return job + ["--output", "."]
    if what == "no-camera":
        return job + ["--render"]
    if what in ("damaged-job", "damaged-solve"):
        data = (work / "in.blend").read_bytes()
        (work / "in.blend").write_bytes(data[:12] + os.urandom(400))
        return job if what == "damaged-job" else [
            "-m", "cwf_addon", "farm-solve", "--blend", "in.blend", "--cache", "c",
            "--object=ds", "--segment", "0"]
    if what == "bake-missing-cache":
        return ["-m", "cwf_addon", "farm-bake", "--blend", "in.blend", "--cache", "c",
                "--out", "results", "--object=ds"]
    raise ValueError(kind)


def cases():
    """(name, family, setup(folder) -> argv, outputs, expect) for every case."""
    out = []
    up = lambda d: ["-m", "core", "upsample", "ds/mesh.obj", "--omega", "ds/omega.txt",  # noqa
                    "--zvals", "ds/zvals.txt", "--levels", "1", "--out", "w.obj"]
    interp = ["-m", "core", "interpolate", "ds/data.json", "--out", "interp", "--quiet",
              "--method", "linear"]
    bake_data = ["-m", "cwf_addon", "bake-data", "ds/data.json", "--out", "out.blend",
                 "--quiet"]
    for f in ("mesh.obj", "omega.txt", "zvals.txt"):
        for kind in ("utf8", "nan", "1e308", "truncate"):
            for cmd, argv, outs in (("upsample", None, ["w.obj"]),
                                    ("interpolate", interp, ["interp"]),
                                    ("bake-data", bake_data, ["out.blend"])):
                def setup(d, f=f, kind=kind, argv=argv):
                    corrupt(d / "ds" / f, kind)
                    return argv or up(d)
                out.append((f"{cmd}: {f} {kind}", "core" if cmd != "bake-data" else "addon",
                            setup, outs, "refuse"))
    fields = {"num_frame": ["Infinity", '"x"', "1e9"], "upsampled_times": ["12", "1e9"],
              "wrinkle_amp_ratio": ["NaN", "-1", "Infinity"], "mesh_name": ["5"],
              "init_omega": ['"/dev/zero"', '"../../x"'],
              "spatial_ratio": ['{"knoppel_ratio": 1e308}']}
    for key, values in fields.items():
        for v in values:
            for cmd, argv, outs in (("interpolate", interp, ["interp"]),
                                    ("bake-data", bake_data, ["out.blend"])):
                def setup(d, key=key, v=v, argv=argv):
                    p = d / "ds" / "data.json"
                    text = p.read_text()
                    cfg = json.loads(text)
                    cfg[key] = "@@"
                    p.write_text(json.dumps(cfg).replace('"@@"', v))
                    return argv
                out.append((f"{cmd}: {key}={v}", "core" if cmd != "bake-data" else "addon",
                            setup, outs, "refuse"))
    collide = [("interpolate --out ds", "core", interp[:4] + ["ds", "--quiet"], ["ds"]),
               ("upsample --out mesh.obj", "core", None, ["ds/mesh.obj"]),
               ("bake-data --pc2 omega.txt", "addon", bake_data + ["--pc2", "ds/omega.txt"],
                ["out.blend", "ds/omega.txt"]),
               ("bake-data --pc2 = --out", "addon", bake_data + ["--pc2", "out.blend"],
                ["out.blend"]),
               ("bake-data --out folder", "addon", bake_data[:4] + ["ds", "--quiet"], ["ds"]),
               ("bake-data --pc2 .", "addon", bake_data + ["--pc2", "."], ["out.blend"])]
    for name, fam, argv, outs in collide:
        def setup(d, argv=argv):
            return argv or up(d)[:-1] + ["ds/mesh.obj"]
        out.append((name, fam, setup, [o for o in outs if not o.startswith("ds")], "refuse"))
    bake = ["-m", "cwf_addon", "bake", "--blend", "in.blend", "--object", "ds", "--out",
            "out.blend", "--quiet"]
    for name, data in (("empty", b""), ("text", b"hello"), ("zeros", b"\0" * 64)):
        def setup(d, data=data):
            (d / "in.blend").write_bytes(data)
            return bake
        out.append((f"bake: .blend {name}", "addon", setup, ["out.blend"], "refuse"))
    out.append(("bake: .blend truncated", "addon", "truncate", ["out.blend"], "refuse"))
    for kind in ("omega_1e308", "amp_nan", "z_short", "z_missing", "omega_string",
                 "scale_nan", "scale_inf", "kf_max", "scene_million", "pc2_outside"):
        out.append((f"bake: {kind}", "addon", kind, ["out.blend", "cwf_cache"], "refuse"))
    out.append(("bake: foreign cwf.result", "addon", "foreign", ["out.blend", "cwf_cache"],
                "keep:Mine"))
    out.append(("bake --layer: two layers of that name", "addon", "dup_layer", ["out.blend"],
                "refuse"))
    for kind in ("z_scaled", "pickled", "garbage", "symlink", "zip_bomb"):
        out.append((f"bake: cache entry {kind}", "addon", f"cache:{kind}",
                    ["out.blend", "cwf_cache"], "ok"))
    out.append(("bake --cache in a file", "addon", "cache:unwritable", ["out.blend"], "ok"))
    for kind in ("foreign-out", "output-is-shot-folder", "no-camera", "damaged-job",
                 "damaged-solve", "bake-missing-cache"):
        out.append((f"farm: {kind}", "addon", f"farm:{kind}", [], "refuse"))
    out.append(("cwf_addon without a command", "addon", lambda d: ["-m", "cwf_addon"], [],
                "refuse"))
    return out


def run_all(repo, python, timeout, only):
    base = Path(tempfile.mkdtemp(prefix="cwf-catalogue-"))
    env = dict(os.environ, PYTHONPATH=str(repo), BLENDER_USER_RESOURCES=str(base / "user"))
    pristine = make_dataset(base / "pristine" / "ds", num_frame=3).parent
    blend = base / "scene.blend"
    subprocess.run([python, "-m", "cwf_addon", "bake-data", str(pristine / "data.json"),
                    "--out", str(blend), "--quiet"], env=env, capture_output=True,
                   timeout=300, cwd=repo)
    counts, rows = Counter(), []
    for i, (name, fam, setup, outs, expect) in enumerate(cases()):
        if only and fam != only:
            continue
        work = base / f"c{i:03d}" / "w"
        shutil.copytree(pristine, work / "ds")
        if isinstance(setup, str) and ":" in setup:
            argv = special_setup(setup, work, blend, python, env)
            if argv is None:
                counts["setup-failed"] += 1
                rows.append((name, "setup-failed"))
                continue
        elif isinstance(setup, str):
            if setup == "truncate":
                (work / "in.blend").write_bytes(blend.read_bytes()[:4000])
            else:
                subprocess.run([python, "-c", TAMPER, str(repo), str(blend),
                                str(work / "in.blend"), setup], env=env, capture_output=True,
                               timeout=300)
            argv = ["-m", "cwf_addon", "bake", "--blend", "in.blend", "--object", "ds",
                    "--out", "out.blend", "--quiet"]
            if setup == "dup_layer":
                argv += ["--layer", "Wrinkles"]
            if not (work / "in.blend").is_file():
                counts["setup-failed"] += 1
                rows.append((name, "setup-failed"))
                continue
        else:
            argv = setup(work)
        before, around = snapshot(work), snapshot(work.parent)
        try:
            r = subprocess.run([python] + argv, cwd=work, env=env, capture_output=True,
                               text=True, timeout=timeout, preexec_fn=_limit)
        except subprocess.TimeoutExpired:
            counts["hang"] += 1
            rows.append((name, "hang"))
            continue
        after = snapshot(work)
        changed = {k for k in set(before) | set(after) if before.get(k) != after.get(k)}
        allowed = {k for k in changed if any(k == o or k.startswith(o + "/") for o in outs)}
        outside_changed = snapshot(work.parent).keys() - around.keys() - {
            f"w/{k}" for k in after}
        if "Traceback" in r.stderr or r.returncode < 0:
            cls = "traceback"
        elif r.returncode == 0 and (expect == "refuse" or nonfinite_text(work, outs)
                                    or _blend_bad(python, env, work, outs, expect)):
            cls = "wrong-data"
        elif (r.returncode != 0 and changed) or (changed - allowed) or outside_changed:
            cls = "changed-files"
        elif r.returncode != 0 and not (len(r.stderr.strip().splitlines()) == 1
                                        and r.stderr.startswith("error: ")):
            cls = "traceback" if "Error" in r.stderr else "clean"
        else:
            cls = "clean"
        counts[cls] += 1
        rows.append((name, cls))
    shutil.rmtree(base, ignore_errors=True)
    return counts, rows


def _blend_bad(python, env, work, outs, expect):
    out = work / "out.blend"
    if "out.blend" not in outs or not out.is_file():
        return False
    r = subprocess.run([python, "-c", INSPECT, str(out)], env=env, capture_output=True,
                       text=True, timeout=300)
    try:
        info = json.loads(r.stdout.strip().splitlines()[-1])
    except (ValueError, IndexError):
        return True
    if expect.startswith("keep:") and expect[5:] not in info["objects"]:
        return True
    return info["nonfinite"]


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--repo", default=str(HERE))
    p.add_argument("--python", default=sys.executable)
    p.add_argument("--timeout", type=float, default=60.0)
    p.add_argument("--only", choices=("core", "addon"))
    p.add_argument("--verbose", action="store_true", help="print every case's class")
    a = p.parse_args()
    counts, rows = run_all(Path(a.repo).resolve(), a.python, a.timeout, a.only)
    if a.verbose:
        for name, cls in rows:
            print(f"{cls:14s} {name}")
    total = sum(counts.values())
    print(f"{a.repo}: {total} cases: " + ", ".join(
        f"{k} {counts.get(k, 0)}" for k in ("traceback", "hang", "wrong-data",
                                            "changed-files", "clean", "setup-failed")))


if __name__ == "__main__":
    main()
