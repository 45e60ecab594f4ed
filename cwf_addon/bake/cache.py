"""One cache of expensive core objects (STYLE.md 2.4), cleared when a file is loaded
(the load_post handler of :mod:`cwf_addon`).

Keys are ``(topology_fingerprint, levels, settings)``; ``settings`` is a hashable tuple that
must include everything else the object depends on (here: a digest of the rest positions,
because the CWF upsampler samples the coarse geometry). At most ``MAX_ENTRIES`` objects are
kept (least recently used dropped first): a 100k-vertex fine level holds ~100 MB of operators.
"""
from __future__ import annotations

import hashlib
import threading
from collections import OrderedDict

import numpy as np

MAX_ENTRIES = 4
_CACHE: OrderedDict = OrderedDict()
_LOCK = threading.Lock()


def positions_digest(V):
    """Short hex digest of a (n, 3) float64 position array."""
    return hashlib.sha1(np.ascontiguousarray(V, dtype=np.float64).tobytes()).hexdigest()[:16]


def get(key, build):
    """The cached object for ``key``, built with ``build()`` on a miss (thread-safe)."""
    with _LOCK:
        if key in _CACHE:
            _CACHE.move_to_end(key)
            return _CACHE[key]
    obj = build()
    with _LOCK:
        _CACHE[key] = obj
        _CACHE.move_to_end(key)
        while len(_CACHE) > MAX_ENTRIES:
            _CACHE.popitem(last=False)
    return obj


def upsampler(mesh, levels):
    """Cached ``core.subdivision.Upsampler(mesh, levels)``."""
    from ... import core
    key = (mesh.fingerprint, int(levels), ("upsampler", positions_digest(mesh.V)))
    return get(key, lambda: core.subdivision.Upsampler(mesh, int(levels)))


def clear():
    with _LOCK:
        _CACHE.clear()


def size():
    return len(_CACHE)
