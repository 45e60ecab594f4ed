"""``python -m core edit DATA.json --out DIR``: the target keyframe of a reference data set
(A §3) from its ``region_local_details`` / ``region_global_details``, written as
DIR/omega.txt, DIR/amp.txt, DIR/zvals.txt (zvals carry the amplitude, z = a·z̃)."""
from __future__ import annotations

from ..budget import upsample_bytes
from ._common import (add_budget_option, add_outside_option, check_budget, load_data_set,
                      max_memory, naming, write_keyframe)

__all__ = ["add_parser", "run"]


def add_parser(subparsers):
    """Register ``edit``; returns its parser."""
    p = subparsers.add_parser(
        "edit", help="build the edited target keyframe of a reference data.json",
        description="Apply data.json's region_local_details / region_global_details to "
                    "keyframe 0 (ALGORITHMS.md A §3) and write the target keyframe as "
                    "DIR/omega.txt, DIR/amp.txt, DIR/zvals.txt (z with amplitude). DIR is "
                    "written as a whole; an existing non-empty DIR not written by this "
                    "program is refused.")
    p.add_argument("data", metavar="DATA.json", help="reference data set (data.json)")
    p.add_argument("--out", required=True, metavar="DIR", help="output folder")
    add_outside_option(p)
    add_budget_option(p)
    return p


def run(args):
    """Handler of ``python -m core edit``."""
    from ..edit_reference import edit_from_reference
    from ..mesh import TriMesh
    limit = max_memory(args)
    ref = load_data_set(args.data, args.out, args.allow_outside)
    mesh = TriMesh(ref.V, ref.F)
    check_budget(upsample_bytes(mesh.n_vertices, 0), limit,
                 f"{args.data}: an edit on {mesh.n_vertices} vertices", "a smaller mesh")
    with naming(args.data, *ref.files):
        omega1, amp1, z1 = edit_from_reference(mesh, ref.omega0, ref.z0, ref.config)
    write_keyframe(args.out, mesh, omega1, amp1, z1,
                   note={"command": "edit", "data": str(args.data)})
    return 0
