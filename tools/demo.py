"""Main job (for now): upsample the bunny example and write a wrinkled OBJ.

Run with ``make demo``. Writes out/bunny_wrinkled.obj and out/bunny_fine.npz.
"""
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from core.cli import main  # noqa: E402

DATA = ROOT.parent / "shared" / "data" / "bunny_localRotation"
OUT = ROOT / "out"

if __name__ == "__main__":
    rc = main(["upsample", str(DATA / "mesh.obj"), "--omega", str(DATA / "omega.txt"),
               "--zvals", str(DATA / "zvals.txt"), "--levels", "3",
               "--out", str(OUT / "bunny_wrinkled.obj"), "--fields", str(OUT / "bunny_fine.npz")])
    if rc == 0:
        print(f"wrote {OUT / 'bunny_wrinkled.obj'}")
    sys.exit(rc)
