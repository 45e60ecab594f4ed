"""The memory estimates of core/budget.py against measured peaks (issue 11).

Run: ``.venv/bin/python bench/budget.py``

Each job runs in a fresh subprocess; its peak resident memory above the imports
(``ru_maxrss`` after minus before) is printed beside ``core.budget``'s estimate and the
ratio estimate / measured (≥ 1 means the budget check is on the safe side; it includes
the 64 MB base the measurement leaves out).
"""
import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from core.budget import interpolate_bytes, upsample_bytes  # noqa: E402

JOB = r"""
import json, resource, shutil, sys, tempfile
from pathlib import Path
sys.path.insert(0, {root!r})
from tests.core.fixtures import BUNNY
from core.io import read_obj, read_omega, read_zvals
from core.mesh import TriMesh
from core.subdivision import Upsampler
from core.interpolation import interpolate_reference
kind, arg = {kind!r}, {arg!r}
mesh = TriMesh(*read_obj(BUNNY / "mesh.obj"))
base = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
if kind == "upsample":
    om = read_omega(BUNNY / "omega.txt", mesh.n_edges)
    z = read_zvals(BUNNY / "zvals.txt", mesh.n_vertices)
    Upsampler(mesh, arg)(om, None, z).wrinkled(1.0)
else:
    d = Path(tempfile.mkdtemp())
    for n in ("mesh.obj", "omega.txt", "zvals.txt", "amp.txt"):
        shutil.copy(BUNNY / n, d / n)
    cfg = json.loads((BUNNY / "data.json").read_text())
    cfg["num_frame"] = arg
    (d / "data.json").write_text(json.dumps(cfg))
    interpolate_reference(d / "data.json")
    shutil.rmtree(d)
peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
print(json.dumps({{"nv": mesh.n_vertices, "bytes": (peak - base) * 1024}}))
"""


def measure(kind, arg):
    out = subprocess.run([sys.executable, "-c", JOB.format(root=str(ROOT), kind=kind, arg=arg)],
                         capture_output=True, text=True, check=True).stdout
    return json.loads(out.strip().splitlines()[-1])


def main():
    print(f"{'job':<22}{'measured MB':>12}{'estimate MB':>12}{'ratio':>7}")
    for kind, args in (("upsample", (1, 2, 3, 4)), ("interpolate", (10, 40))):
        for arg in args:
            m = measure(kind, arg)
            est = (upsample_bytes(m["nv"], arg) if kind == "upsample"
                   else interpolate_bytes(m["nv"], arg))
            label = f"{kind} {'L=' if kind == 'upsample' else 'K='}{arg}"
            print(f"{label:<22}{m['bytes'] / 2**20:12.1f}{est / 2**20:12.1f}"
                  f"{est / max(m['bytes'], 1):7.2f}")


if __name__ == "__main__":
    main()
