"""File names made from object names: the add-on's one rule.

An object name becomes a file or folder name (the bake's segment-cache folder
``cwf_cache/<object>/``, a farm job's ``OUT/<object>.blend`` and ``<object>_wrinkles.pc2``)
through :func:`file_stem` only.
"""
from __future__ import annotations

import hashlib


def file_stem(name, unique=False):
    """A file-system-safe name for ``name``: characters other than letters, digits, ``-``,
    ``_`` and ``.`` become ``_``, leading and trailing dots are dropped (``"_"`` if nothing
    is left). ``unique``: a name that changed gets ``-<8 hex digits of its SHA-1>``, so two
    names never share the result."""
    name = str(name)
    safe = "".join(c if c.isalnum() or c in "-_." else "_" for c in name).strip(".") or "_"
    if unique and safe != name:
        safe += "-" + hashlib.sha1(name.encode("utf-8")).hexdigest()[:8]
    return safe
