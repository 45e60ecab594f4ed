"""On-disk cache of solved segments: a folder of ``<segment_key>.npz`` files.

Each entry holds its own key, the segment's frames and z̃ (K_s, n) complex128, its
statistics as JSON and a checksum (:mod:`.cache_entry`). Writes are atomic
(:func:`core.atomic.atomic_write`: a temporary name unique to the process in the same
folder, then ``os.replace``), so a reader sees a complete old entry, a complete new one, or
none. Reads validate everything before inflating (declared sizes, the stored key, shapes,
dtypes, checksum, finite and plausible values); a failing entry is ignored (its reason in
:attr:`SegmentCache.rejected`) and the segment re-solved, never trusted.

Entries are kept up to a size budget (:meth:`SegmentCache.trim`): a write, or a trim that
names the entries a bake used, marks an entry as recently used (its modification time); the
least recently used entries go first, never those the current bake uses. A cache that
cannot be written (a read-only folder) only costs the re-solve: :meth:`SegmentCache.store`
reports it in :attr:`SegmentCache.errors`. Nothing outside the folder is touched.
"""
from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np

from ..atomic import atomic_write
from ..errors import CWFError
from .cache_entry import EntryRejected, read_entry, write_entry

__all__ = ["SegmentCache", "DEFAULT_BUDGET"]

DEFAULT_BUDGET = 2 << 30
"""Bytes of entries one cache folder keeps (:meth:`SegmentCache.trim`)."""


class SegmentCache:
    """A folder of solved segments keyed by :func:`.segments.segment_key`.

    Parameters
    ----------
    folder : str or Path   created on the first :meth:`store`

    Attributes
    ----------
    hits, misses : int   :meth:`load` outcomes since construction
    rejected : list of (key, reason)   entries present but refused by :meth:`load`
    errors : list of str   writes that failed (:meth:`store` went on without the cache)
    """

    def __init__(self, folder):
        if folder is None or str(folder) == "":
            raise CWFError("cache folder: expected a folder path, got an empty value")
        self.folder = Path(folder)
        if self.folder.exists() and not self.folder.is_dir():
            raise CWFError(f"cache folder {self.folder}: exists and is not a folder")
        self.hits = self.misses = 0
        self.rejected = []
        self.errors = []

    def path(self, key):
        """Path of the entry for ``key`` (64 hex digits)."""
        if not (isinstance(key, str) and len(key) == 64
                and all(c in "0123456789abcdef" for c in key)):
            raise CWFError(f"cache key: expected 64 lowercase hex digits, got {key!r}")
        return self.folder / f"{key}.npz"

    def load(self, key, frames, n_vertices, touch=False):
        """(z (K_s, n) complex128, stats dict) for ``key``, or None when absent or invalid.

        frames : (K_s,) int   the segment's expected frames; n_vertices : int
        touch : bool   mark a valid entry as recently used (its modification time; a
            read leaves the entry as it is by default, :meth:`trim` marks what a bake used)
        """
        p = self.path(key)
        if not os.path.lexists(p):
            self.misses += 1
            return None
        try:
            z, stats = read_entry(p, key, frames, n_vertices)
        except EntryRejected as err:
            self.rejected.append((key, str(err)))
            self.misses += 1
            return None
        if touch:
            try:
                os.utime(p)
            except OSError:
                pass
        self.hits += 1
        return z, stats

    def store(self, key, frames, z, stats):
        """Write the entry for ``key`` atomically (replacing an older one); False (and a
        line in :attr:`errors`) when the folder cannot be written."""
        p = self.path(key)
        z = np.asarray(z, dtype=np.complex128)
        frames = np.asarray(frames, dtype=np.int64)
        if z.ndim != 2 or z.shape[0] != frames.size:
            raise CWFError(f"cache entry {key[:12]}: expected z of shape ({frames.size}, n), "
                           f"got {z.shape}")
        text = json.dumps(stats, default=_jsonable)
        try:
            with atomic_write(p, "wb") as fh:
                write_entry(fh, key, frames, z, text)
        except (OSError, CWFError) as err:
            self.errors.append(f"{self.folder}: {getattr(err, 'strerror', None) or err}")
            return False
        return True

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


    def trim(self, budget=DEFAULT_BUDGET, protect=()):
        """Mark the entries in ``protect`` as used now, then delete the least recently used
        entries (oldest modification time first), never one in ``protect``, until the
        entries take at most ``budget`` bytes; returns how many were deleted. Files that are
        not entries are never touched."""
        protect = set(protect)
        for k in protect:
            try:
                os.utime(self.path(k))
            except (OSError, CWFError):
                pass
        rows = []
        for k in self.keys():
            try:
                st = os.lstat(self.path(k))
            except OSError:
                continue
            rows.append((st.st_mtime_ns, k, st.st_size))
        total = sum(r[2] for r in rows)
        count = 0
        for _, k, size in sorted(rows):
            if total <= budget:
                break
            if k in protect:
                continue
            try:
                os.unlink(self.path(k))
            except OSError:
                continue
            total -= size
            count += 1
        return count


def _jsonable(x):
    if isinstance(x, np.generic):
        return x.item()
    if isinstance(x, np.ndarray):
        return x.tolist()
    return str(x)
