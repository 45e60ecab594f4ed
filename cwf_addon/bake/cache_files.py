"""Where the segment cache lives on disk, and how it follows the file.

A saved file keeps its cache beside it in ``//cwf_cache/<object>/``; an unsaved file uses a
temporary folder of this session, and the first save **moves** its entries into
``//cwf_cache/`` (a later "Save As" elsewhere copies them): nothing is re-solved. A failed
or cancelled bake leaves the folder as it found it (:func:`rollback`). The save handlers are
registered by :func:`register` (:mod:`cwf_addon`'s registration).
"""
from __future__ import annotations

import atexit
import contextlib
import hashlib
import os
import shutil
import tempfile
from pathlib import Path

from ... import core

CACHE_DIR = "cwf_cache"
_state = {"session_root": None, "blend_root": None}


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


def cache_root(blend_path=None):
    """``<folder of the .blend>/cwf_cache`` for a saved file, else :func:`session_root`."""
    if blend_path is None:
        import bpy
        blend_path = bpy.data.filepath
    if not blend_path:
        return session_root()
    return Path(os.path.dirname(os.path.abspath(blend_path))) / CACHE_DIR


def folder_name(name):
    """A file-system-safe folder name for an object name (a hash suffix keeps it unique)."""
    safe = "".join(c if c.isalnum() or c in "-_." else "_" for c in name).strip(".") or "_"
    if safe != name:
        safe += "-" + hashlib.sha1(name.encode("utf-8")).hexdigest()[:8]
    return safe


def cache_folder(obj, blend_path=None):
    """The segment-cache folder of ``obj`` (str; created on the first stored segment)."""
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
    made = [p for p in (folder, folder.parent) if not p.exists()]
    before = set(folder.glob("*.npz")) if folder.is_dir() else set()
    try:
        yield
    except BaseException:
        for p in (set(folder.glob("*.npz")) if folder.is_dir() else set()) - before:
            with contextlib.suppress(OSError):
                p.unlink()
        for p in made:                   # folder first, then cwf_cache/, only if empty now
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
    file to ``//cwf_cache/``."""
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
