"""Where the segment cache lives on disk, and how it follows the file.

A saved ``shot.blend`` keeps its cache beside it in ``//cwf_cache/shot.blend/<object>/``
(keyed by file: two files in one folder never share a folder); an unsaved file uses a
temporary folder of this session, and the first save **moves** its entries beside the file
(a later "Save As" elsewhere copies them): nothing is re-solved. :func:`placed` puts every
object's folder under another root (the CLI's ``--cache DIR``) or none (``--no-cache``).
What a folder keeps is :mod:`cwf_addon.bake.cache_rules`. A failed
or cancelled bake leaves the folder as it found it (:func:`rollback`). The save handlers are
registered by :func:`register` (:mod:`cwf_addon`'s registration).
"""
from __future__ import annotations

import atexit
import contextlib
import os
import shutil
import tempfile
from pathlib import Path

from ... import core
from ..data.names import file_stem

CACHE_DIR = "cwf_cache"
_state = {"session_root": None, "blend_root": None}
_NONE = object()
_override = {"root": _NONE}


def session_root():
    """This session's temporary cache root (for unsaved files), created on first use."""
    if _state["session_root"] is None:
        root = Path(tempfile.mkdtemp(prefix="cwf-cache-"))
        atexit.register(shutil.rmtree, root, True)     # an unsaved file's cache ends with it
        _state["session_root"] = root
    return _state["session_root"]


def new_session():
    """Drop the unsaved-file cache root (on file load): entries solved in one unsaved file
    must not be carried beside another file when it is saved."""
    old, _state["session_root"] = _state["session_root"], None
    if old is not None:
        shutil.rmtree(old, ignore_errors=True)


def folder_name(name):
    """A file-system-safe folder name for an object name (a hash suffix keeps it unique)."""
    return file_stem(name, unique=True)


def file_key(blend_path):
    """The folder name of one .blend's entries: its file name, made file-system safe."""
    return folder_name(os.path.basename(os.path.abspath(blend_path)))


def root_for(blend_path):
    """``<folder of blend_path>/cwf_cache/<file key>``: the cache root of a saved file."""
    p = os.path.abspath(blend_path)
    return Path(os.path.dirname(p)) / CACHE_DIR / file_key(p)


def cache_root(blend_path=None):
    """:func:`root_for` the .blend for a saved file, else :func:`session_root`."""
    if blend_path is None:
        import bpy
        blend_path = bpy.data.filepath
    if not blend_path:
        return session_root()
    return root_for(blend_path)


@contextlib.contextmanager
def placed(root):
    """Inside the block, every object's cache folder is under ``root`` (a path), or there is
    no cache (``root`` None)."""
    old = _override["root"]
    _override["root"] = None if root is None else Path(root)
    try:
        yield
    finally:
        _override["root"] = old


def override():
    """(True, root or None) inside :func:`placed`, else (False, None)."""
    root = _override["root"]
    return (False, None) if root is _NONE else (True, root)


def cache_folder(obj, blend_path=None):
    """The segment-cache folder of ``obj`` (str; created on the first stored segment), or
    None inside ``placed(None)`` (no cache)."""
    is_placed, root = override()
    if is_placed:
        return None if root is None else str(root / folder_name(obj.name))
    return str(cache_root(blend_path) / folder_name(obj.name))


@contextlib.contextmanager
def rollback(folder):
    """On an exception in the body, remove the segment-cache entries the body added to
    ``folder`` (and the folders it created), so a failed or cancelled bake changes nothing
    on disk; entries that were there before are kept."""
    if folder is None:
        yield
        return
    folder = Path(folder)
    made = [p for p in (folder, folder.parent, folder.parent.parent) if not p.exists()]
    before = set(folder.glob("*.npz")) if folder.is_dir() else set()
    try:
        yield
    except BaseException:
        for p in (set(folder.glob("*.npz")) if folder.is_dir() else set()) - before:
            with contextlib.suppress(OSError):
                p.unlink()
        for p in made:           # folder first, then its parents, each only if empty now
            with contextlib.suppress(OSError):
                p.rmdir()
        raise


def carry_over(old_root, new_root, names, move):
    """Put the cache entries of the objects ``names`` from ``old_root`` into ``new_root``
    (entries already there are kept): moved when ``move`` (the session folder), else
    copied. Each entry is written atomically; returns how many were carried."""
    if old_root is None or Path(old_root) == Path(new_root):
        return 0
    count = 0
    for name in names:
        src = Path(old_root) / folder_name(name)
        if not src.is_dir():
            continue
        dst = Path(new_root) / folder_name(name)
        for key in core.interpolation.SegmentCache(src).keys():
            a, b = src / f"{key}.npz", dst / f"{key}.npz"
            try:
                if not b.exists():
                    dst.mkdir(parents=True, exist_ok=True)
                    with open(a, "rb") as fh, \
                            core.atomic.atomic_write(b, "wb") as out:
                        shutil.copyfileobj(fh, out)
                    count += 1
                if move:
                    os.unlink(a)
            except OSError:
                continue
    return count


def on_save_pre(*_args):
    import bpy
    _state["blend_root"] = cache_root(bpy.data.filepath) if bpy.data.filepath else None


def on_save_post(*_args):
    """After a save: the unsaved session's (or the previous location's) entries follow the
    file to ``//cwf_cache/<file name>/``."""
    import bpy
    names = [o.name for o in bpy.data.objects
             if hasattr(o, "cwf") and any(len(x.keyframes) for x in o.cwf.layers)]
    new = cache_root(bpy.data.filepath)
    old = _state["blend_root"]
    if old is None:
        carry_over(session_root(), new, names, move=True)
    else:
        carry_over(old, new, names, move=False)


def register():
    import bpy
    for lst, fn in ((bpy.app.handlers.save_pre, on_save_pre),
                    (bpy.app.handlers.save_post, on_save_post)):
        fn = bpy.app.handlers.persistent(fn)
        if fn not in lst:
            lst.append(fn)


def unregister():
    import bpy
    for lst, fn in ((bpy.app.handlers.save_pre, on_save_pre),
                    (bpy.app.handlers.save_post, on_save_post)):
        if fn in lst:
            lst.remove(fn)
