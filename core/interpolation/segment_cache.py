"""On-disk cache of solved segments: a folder of ``<segment_key>.npz`` files.

Each entry holds its own key, the segment's frames and z̃ (K_s, n) complex128 and its
statistics as JSON. Writes are atomic (:func:`core.atomic.atomic_write`: a temporary name
unique to the process in the same folder, then ``os.replace``), so a reader sees a complete
old entry, a complete new one, or none. Reads validate everything (the stored key, the
shapes, dtypes and finiteness); a corrupt, truncated or mismatching entry is ignored and the
segment re-solved, never trusted. Nothing outside the folder is touched.
"""
from __future__ import annotations

import json
import os
import zipfile
from pathlib import Path

import numpy as np

from ..atomic import atomic_write
from ..errors import CWFError

__all__ = ["SegmentCache"]

_FORMAT = "cwf-segment-cache-1"


class SegmentCache:
    """A folder of solved segments keyed by :func:`.segments.segment_key`.

    Parameters
    ----------
    folder : str or Path   created on the first :meth:`store`

    Attributes
    ----------
    hits, misses : int   :meth:`load` outcomes since construction
    """

    def __init__(self, folder):
        if folder is None or str(folder) == "":
            raise CWFError("cache folder: expected a folder path, got an empty value")
        self.folder = Path(folder)
        if self.folder.exists() and not self.folder.is_dir():
            raise CWFError(f"cache folder {self.folder}: exists and is not a folder")
        self.hits = self.misses = 0

    def path(self, key):
        """Path of the entry for ``key`` (64 hex digits)."""
        if not (isinstance(key, str) and len(key) == 64
                and all(c in "0123456789abcdef" for c in key)):
            raise CWFError(f"cache key: expected 64 lowercase hex digits, got {key!r}")
        return self.folder / f"{key}.npz"

    def load(self, key, frames, n_vertices):
        """(z (K_s, n) complex128, stats dict) for ``key``, or None when absent or invalid.

        frames : (K_s,) int   the segment's expected frames; n_vertices : int
        """
        p = self.path(key)
        frames = np.asarray(frames, dtype=np.int64)
        try:
            with np.load(p, allow_pickle=False) as d:
                ok = (str(d["format"]) == _FORMAT and str(d["key"]) == key
                      and d["frames"].dtype == np.int64 and np.array_equal(d["frames"], frames)
                      and d["z"].dtype == np.complex128
                      and d["z"].shape == (frames.size, int(n_vertices)))
                if ok:
                    z = np.array(d["z"])
                    stats = json.loads(str(d["stats"]))
                    ok = bool(np.all(np.isfinite(z))) and isinstance(stats, dict)
        except (OSError, ValueError, KeyError, EOFError, zipfile.BadZipFile,
                json.JSONDecodeError, TypeError):
            ok = False
        if not ok:
            self.misses += 1
            return None
        self.hits += 1
        return z, stats

    def store(self, key, frames, z, stats):
        """Write the entry for ``key`` atomically (replacing an older one)."""
        p = self.path(key)
        z = np.asarray(z, dtype=np.complex128)
        frames = np.asarray(frames, dtype=np.int64)
        if z.ndim != 2 or z.shape[0] != frames.size:
            raise CWFError(f"cache entry {key[:12]}: expected z of shape ({frames.size}, n), "
                           f"got {z.shape}")
        text = json.dumps(stats, default=_jsonable)
        with atomic_write(p, "wb") as fh:
            np.savez(fh, format=np.array(_FORMAT), key=np.array(key), frames=frames, z=z,
                     stats=np.array(text))

    def keys(self):
        """Keys of the entries present (not validated)."""
        try:
            names = os.listdir(self.folder)
        except OSError:
            return []
        return sorted(n[:-4] for n in names if n.endswith(".npz") and len(n) == 68)

    def prune(self, keep):
        """Delete the entries whose key is not in ``keep``; returns how many were deleted."""
        keep = set(keep)
        count = 0
        for k in self.keys():
            if k not in keep:
                try:
                    os.unlink(self.path(k))
                    count += 1
                except OSError:
                    pass
        return count


def _jsonable(x):
    if isinstance(x, np.generic):
        return x.item()
    if isinstance(x, np.ndarray):
        return x.tolist()
    return str(x)
