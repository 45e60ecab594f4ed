"""What every ``python -m core`` command shares: options, mesh loading, path and budget checks.

The promise (README "The core library and its command line"): exit 0 on success; on bad
input exit 2 with one line ``error: <file>: <what>`` on stderr and nothing written; an
output never replaces an input or another output of the same run; a job whose estimated
memory exceeds ``--max-memory`` is refused before anything is allocated.
"""
from __future__ import annotations

import contextlib
import os
from pathlib import Path

from ..budget import check_budget, default_max_memory, format_size, parse_size
from ..errors import CWFError
from ..io import load_reference, read_obj, write_keyframe_folder

__all__ = ["add_budget_option", "add_outside_option", "load_mesh", "load_data_set",
           "check_paths", "naming", "max_memory", "check_budget", "write_keyframe"]


def add_budget_option(p):
    """``--max-memory SIZE`` (default: half the physical memory)."""
    p.add_argument("--max-memory", metavar="SIZE", default=None,
                   help=f"refuse jobs estimated to need more memory than this, e.g. 4G or "
                        f"512M (default: half the physical memory, "
                        f"{format_size(default_max_memory())})")


def add_outside_option(p):
    """``--allow-outside``: data files may name files outside their own folder."""
    p.add_argument("--allow-outside", action="store_true",
                   help="let the data file name files outside its own folder (absolute "
                        "paths, ../); refused by default")


def max_memory(args):
    """The budget in bytes from ``--max-memory`` (validated)."""
    text = getattr(args, "max_memory", None)
    return default_max_memory() if text is None else parse_size(text)


def load_mesh(path):
    """Read and validate an OBJ; errors name the file."""
    from ..mesh import TriMesh
    path = Path(path)
    V, F = read_obj(path)
    try:
        return TriMesh(V, F)
    except CWFError as err:
        raise CWFError(f"{path}: {err}") from None


def load_data_set(data, out, allow_outside):
    """The reference data set ``data`` (:func:`core.io.load_reference`), refused when the
    output folder ``out`` (``--out``) would replace data.json or any file it names."""
    check_paths((data,), folders=(("--out", out),))
    ref = load_reference(data, allow_outside=allow_outside)
    check_paths(ref.files, folders=(("--out", out),))
    return ref


def write_keyframe(out, mesh, omega, amp, zfull, note):
    """Write the keyframe folder ``out`` (:func:`core.io.write_keyframe_folder`) and say so.

    omega : (e,) float64; amp : (n,) float64; zfull : (n,) complex128 (z = a·z̃)"""
    write_keyframe_folder(out, omega, amp, zfull, note=note)
    print(f"wrote {out}/omega.txt, amp.txt, zvals.txt "
          f"({mesh.n_edges} edges, {mesh.n_vertices} vertices)")


def _real(p):
    return os.path.realpath(os.fspath(p))


def _inside(child, folder):
    return os.path.commonpath([child, folder]) == folder


def check_paths(inputs, files=(), folders=()):
    """Refuse outputs that would replace an input or each other (real paths compared).

    Parameters
    ----------
    inputs : iterable of paths read by the command
    files : iterable of (option, path) output files
    folders : iterable of (option, path) output folders (replaced as a whole)
    """
    ins = {_real(p): p for p in inputs if p is not None}
    seen = {}
    for opt, path in files:
        if path is None:
            continue
        r = _real(path)
        if Path(path).is_dir():
            raise CWFError(f"{path}: {opt} is a folder, expected a file name")
        if r in ins:
            raise CWFError(f"{path}: {opt} would replace the input {ins[r]}")
        if r in seen:
            raise CWFError(f"{path}: {opt} and {seen[r]} name the same file")
        seen[r] = opt
    for opt, path in folders:
        r = _real(path)
        for ri, p in ins.items():
            if _inside(ri, r):
                raise CWFError(f"{path}: {opt} would replace the folder holding the input {p}")
        for rf, o in seen.items():
            if _inside(rf, r):
                raise CWFError(f"{path}: {opt} holds the output of {o}")
        seen[r] = opt


@contextlib.contextmanager
def naming(path, *also):
    """Prefix CWFErrors raised inside with ``path`` unless they already name a file."""
    try:
        yield
    except CWFError as err:
        msg = str(err)
        if any(msg.startswith(str(p)) for p in (path,) + also if p is not None):
            raise
        raise type(err)(f"{path}: {msg}") from None
