"""Build the extension zips: ``make package`` (STYLE.md 2.9, DESIGN.md "Blender facts").

1. ``pip download --only-binary=:all: --no-deps`` every bundled dependency (scipy, libigl,
   potpourri3d; never numpy, which Blender ships) for each platform × cp311/cp313 into
   ``wheels/`` (git-ignored; ``--wheel-dir`` may point at a cache outside the repository).
2. Stage a copy of the repository (the working tree's manifest is never modified) and write
   the wheel list and the platforms into the staged ``blender_manifest.toml``.
3. Run Blender's own ``blender_ext.py build --split-platforms`` (taken from the installed bpy
   wheel; no Blender binary needed), then ``blender_ext.py validate`` on every zip.

Usage::

    python tools/package.py                    # all platforms, dist/*.zip
    python tools/package.py --platform linux-x64 --wheel-dir ~/.cache/cwf-wheels
"""
from __future__ import annotations

import argparse
import importlib.util
import os
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

# Blender platform -> pip platform tags (all accepted).
PLATFORMS = {
    "linux-x64": ["manylinux_2_28_x86_64", "manylinux_2_17_x86_64", "manylinux2014_x86_64"],
    "macos-arm64": ["macosx_14_0_arm64", "macosx_12_0_arm64", "macosx_11_0_arm64"],
    "macos-x64": ["macosx_14_0_x86_64", "macosx_10_15_x86_64", "macosx_10_14_x86_64",
                  "macosx_10_9_x86_64"],
    "windows-x64": ["win_amd64"],
}
PYTHONS = ("3.11", "3.13")


def pinned(python):
    """{name: version} of the bundled packages from requirements/py3XX.txt."""
    req = ROOT / "requirements" / f"py{python.replace('.', '')}.txt"
    pins = {}
    for line in req.read_text().splitlines():
        m = re.match(r"^\s*([A-Za-z0-9_.-]+)==([^\s#]+)", line)
        if m:
            pins[m.group(1).lower()] = m.group(2)
    return {name: pins[name] for name in ("scipy", "libigl", "potpourri3d") if name in pins}


def download(wheel_dir, platforms, pythons):
    """pip download the wheels; returns the list of wheel paths (sorted)."""
    wheel_dir.mkdir(parents=True, exist_ok=True)
    got = set()
    for py in pythons:
        abi = "cp" + py.replace(".", "")
        for plat in platforms:
            for name, version in pinned(py).items():
                before = set(wheel_dir.glob("*.whl"))
                match = _find(wheel_dir, name, version, abi, plat)
                if match is None:
                    cmd = [sys.executable, "-m", "pip", "download", "--quiet", "--no-deps",
                           "--only-binary=:all:", "--python-version", py,
                           "--implementation", "cp", "--abi", abi, "--dest", str(wheel_dir)]
                    for tag in PLATFORMS[plat]:
                        cmd += ["--platform", tag]
                    cmd.append(f"{name}=={version}")
                    print(f"download {name}=={version} {abi} {plat}", flush=True)
                    subprocess.run(cmd, check=True)
                    match = _find(wheel_dir, name, version, abi, plat)
                    if match is None:
                        new = set(wheel_dir.glob("*.whl")) - before
                        raise SystemExit(f"error: no {name} {version} wheel for {abi} {plat} "
                                         f"(pip wrote {sorted(p.name for p in new)})")
                got.add(match)
    return sorted(got)


def _find(wheel_dir, name, version, abi, plat):
    stem = name.replace("-", "_")
    tags = PLATFORMS[plat]
    for p in sorted(wheel_dir.glob(f"{stem}-{version}-*.whl")):
        parts = p.stem.split("-")
        py_tag, abi_tag, plat_tag = parts[-3], parts[-2], parts[-1]
        if abi not in py_tag.split(".") and abi_tag != "abi3":
            continue
        plats = plat_tag.split(".")
        if any(_plat_ok(t, tags) for t in plats):
            return p
    return None


def _plat_ok(tag, accepted):
    if tag in accepted:
        return True
    m = re.match(r"(manylinux_2_|macosx_)(\d+)_(\d+)_(\w+)", tag)
    if not m:
        return False
    for a in accepted:
        n = re.match(r"(manylinux_2_|macosx_)(\d+)_(\d+)_(\w+)", a)
        if n and n.group(1) == m.group(1) and n.group(4) == m.group(4) and \
                (int(m.group(2)), int(m.group(3))) <= (int(n.group(2)), int(n.group(3))):
            return True
    return False


def bpy_scripts():
    """(blender_ext.py, tags.py) from the installed bpy wheel (bpy is not imported)."""
    spec = importlib.util.find_spec("bpy")
    if spec is None or not spec.submodule_search_locations:
        raise SystemExit("error: the bpy module is needed for Blender's blender_ext.py "
                         "(run with .venv/bin/python)")
    base = Path(list(spec.submodule_search_locations)[0])
    ext = sorted(base.glob("*/scripts/addons_core/bl_pkg/cli/blender_ext.py"))
    tags = sorted(base.glob("*/scripts/modules/_bpy_internal/extensions/tags.py"))
    if not ext or not tags:
        raise SystemExit(f"error: blender_ext.py / tags.py not found under {base}")
    return ext[-1], tags[-1]


def manifest_with_wheels(text, wheels, platforms):
    """The manifest text with ``wheels`` and ``platforms`` set (replacing any present)."""
    lines = [ln for ln in text.splitlines()
             if not re.match(r"^\s*#?\s*(wheels|platforms)\s*=", ln)]
    at = next(i for i, ln in enumerate(lines) if ln.startswith("blender_version_min"))
    block = ["", "platforms = [" + ", ".join(f'"{p}"' for p in platforms) + "]",
             "wheels = ["] + [f'  "./wheels/{w.name}",' for w in wheels] + ["]"]
    return "\n".join(lines[:at + 1] + block + lines[at + 1:]) + "\n"


_STAGE_IGNORE = shutil.ignore_patterns(".git", ".venv", ".venv311", "dist", "wheels", "out",
                                       "build", "__pycache__", ".pytest_cache", "*.blend1")


def build(wheel_dir, platforms, pythons, out_dir):
    """Download, stage, build and validate; returns the built zip paths.

    The build runs on a staged copy of the repository, so the manifest in the working tree
    is never modified (the staged manifest gets the wheel list; the original is untouched)."""
    wheels = download(wheel_dir, platforms, pythons)
    blender_ext, tags = bpy_scripts()
    out_dir.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="cwf-package-") as tmp:
        stage = Path(tmp) / "src"
        shutil.copytree(ROOT, stage, ignore=_STAGE_IGNORE, symlinks=False)
        (stage / "wheels").mkdir()
        for w in wheels:
            try:
                os.link(w, stage / "wheels" / w.name)
            except OSError:
                shutil.copy2(w, stage / "wheels" / w.name)
        manifest = stage / "blender_manifest.toml"
        manifest.write_text(manifest_with_wheels(manifest.read_text(),
                                                 [stage / "wheels" / w.name for w in wheels],
                                                 platforms))
        zdir = Path(tmp) / "zips"
        zdir.mkdir()
        subprocess.run([sys.executable, str(blender_ext), "build", "--source-dir", str(stage),
                        "--output-dir", str(zdir), "--valid-tags", str(tags),
                        "--split-platforms"], check=True)
        built = []
        for z in sorted(zdir.glob("*.zip")):
            subprocess.run([sys.executable, str(blender_ext), "validate", str(z)], check=True)
            dst = out_dir / z.name
            shutil.move(str(z), dst)
            built.append(dst)
    for z in built:
        print(f"built {z} ({z.stat().st_size / 2**20:.1f} MiB)")
    return built


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--platform", action="append", choices=sorted(PLATFORMS),
                    help="Blender platform (repeatable; default: all four)")
    ap.add_argument("--python", action="append", choices=PYTHONS,
                    help="Python version (repeatable; default: 3.11 and 3.13)")
    ap.add_argument("--wheel-dir", type=Path, default=ROOT / "wheels",
                    help="where downloaded wheels are kept (default: ./wheels)")
    ap.add_argument("--output-dir", type=Path, default=ROOT / "dist")
    args = ap.parse_args(argv)
    build(args.wheel_dir.expanduser(), args.platform or sorted(PLATFORMS),
          args.python or list(PYTHONS), args.output_dir)
    return 0


if __name__ == "__main__":
    sys.exit(main())
