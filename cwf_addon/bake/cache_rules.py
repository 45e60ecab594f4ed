"""Where the segment cache of a .blend lives and what it keeps.

* **Keyed by file.** A saved ``shot.blend`` keeps its entries in
  ``<its folder>/cwf_cache/shot.blend/<object>/``: two files in one folder with objects of
  the same name never share (or trim) a folder.
* **Kept up to a budget.** After a bake the object's folder keeps every entry (other layers',
  muted layers', keyframes changed a moment ago, so undo and un-solo re-bake from the cache)
  until it holds more than :data:`BUDGET` bytes; then the least recently used go first,
  never one the bake just used (:meth:`core.interpolation.SegmentCache.trim`).
* **Placed by the command line.** :func:`cwf_addon.bake.cache_files.placed` makes
  :func:`cwf_addon.bake.cache_files.cache_folder` use another root (the CLI's cache beside
  its output, ``--cache DIR``) or none (``--no-cache``) inside a ``with`` block; where a
  folder is (keyed by file) is :mod:`cwf_addon.bake.cache_files`.
"""
from __future__ import annotations

from pathlib import Path

from ... import core
from .cache_files import root_for

BUDGET = 2 << 30
"""Bytes of segment-cache entries kept per object folder (least recently used go first)."""


def keep(folder, protect, budget=None):
    """Trim the cache folder ``folder`` to ``budget`` bytes (default :data:`BUDGET`), least
    recently used first, never an entry in ``protect``; returns how many were deleted."""
    if folder is None:
        return 0
    return core.interpolation.SegmentCache(folder).trim(
        BUDGET if budget is None else int(budget), protect)


def summary(stats_list):
    """{'folders', 'solved', 'cached', 'rejected', 'errors'} over the stats of several
    interpolations (:func:`cwf_addon.bake.segments.last_stats`; None entries skipped)."""
    out = {"folders": [], "solved": 0, "cached": 0, "rejected": [], "errors": []}
    for st in stats_list:
        if not st:
            continue
        out["solved"] += int(st.get("solved", 0))
        out["cached"] += int(st.get("cached", 0))
        c = st.get("cache") or {}
        if c.get("folder") and c["folder"] not in out["folders"]:
            out["folders"].append(c["folder"])
        out["rejected"] += list(c.get("rejected", []))
        out["errors"] += list(c.get("errors", []))
    return out


# ------------------------------------------------------------------ the command line
HELP = ("segment cache folder (default: cwf_cache/<output file name>/ beside the output "
        ".blend, or beside the .blend when saved in place); unused entries are kept up to "
        f"{BUDGET >> 30} GB per object")


def cli_root(cache_arg, no_cache, target):
    """The cache root of a CLI bake saving ``target``: None with ``--no-cache``, the
    ``--cache`` folder, else :func:`root_for` the output (never beside an input that is not
    written)."""
    if no_cache:
        return None
    if cache_arg is not None:
        p = Path(cache_arg)
        if p.exists() and not p.is_dir():
            raise core.CWFError(f"{p}: --cache exists and is not a folder")
        return p.absolute()
    return root_for(target)


def cli_notes(root, stats_list):
    """The CLI's ``note:`` lines about the cache of one bake (where it went, what it did)."""
    if root is None:
        return ["segment cache: none (--no-cache)"]
    s = summary(stats_list)
    where = s["folders"][0] if len(s["folders"]) == 1 else str(root)
    lines = []
    if s["errors"]:
        lines.append(f"segment cache: {where} could not be written ({s['errors'][0]}); "
                     f"baked without it")
    else:
        lines.append(f"segment cache: {where} ({s['solved']} segment(s) solved, "
                     f"{s['cached']} read from the cache)")
    for key, why in s["rejected"][:5]:
        lines.append(f"segment cache: entry {key[:12]} ignored and re-solved: {why}")
    return lines
