"""One segment-cache entry on disk: its format, checksum, size limits and plausibility checks.

An entry is a zip (``np.savez``, uncompressed) of five arrays: ``format`` (str), ``key``
(64 hex digits), ``frames`` (K_s,) int64, ``z`` (K_s, n) complex128 and ``stats`` (JSON
text), plus ``checksum``: the SHA-256 of the key, the frames, z and the stats text.

:func:`read_entry` trusts nothing: before a byte is inflated it compares every member's
declared size with the size the expected shapes give (a "zip bomb" declaring gigabytes is
refused without allocating), reads each ``.npy`` header and refuses any other dtype or
shape (so no object array, no pickle), then checks the checksum and the plausible ranges
(z finite, |z̃| <= :data:`Z_MAX`: the unit fields of the interpolation stay near 1). Every
refusal raises :class:`EntryRejected` with the reason; the cache then re-solves.
"""
from __future__ import annotations

import hashlib
import json
import os
import stat
import zipfile

import numpy as np

__all__ = ["FORMAT", "Z_MAX", "EntryRejected", "read_entry", "write_entry", "checksum"]

FORMAT = "cwf-segment-cache-2"    # 2: a checksum member
Z_MAX = 1e3
"""Largest plausible |z̃| of a cached frame (keyframe rows are unit; solved rows near 1)."""
_STATS_MAX = 1 << 20              # bytes of the stats JSON
_SLACK = 4096                     # .npy header and alignment per member
_MEMBERS = ("format", "key", "frames", "z", "stats", "checksum")


class EntryRejected(Exception):
    """An entry that must not be used (the message says why)."""


def checksum(key, frames, z, stats_text):
    """SHA-256 hex digest of an entry's content (key, frames int64, z complex128, stats)."""
    h = hashlib.sha256()
    h.update(key.encode("ascii"))
    h.update(np.ascontiguousarray(frames, dtype="<i8").tobytes())
    h.update(np.ascontiguousarray(z, dtype="<c16").tobytes())
    h.update(stats_text.encode("utf-8"))
    return h.hexdigest()


def write_entry(fh, key, frames, z, stats_text):
    """Write the entry to the open binary file ``fh``."""
    np.savez(fh, format=np.array(FORMAT), key=np.array(key), frames=frames, z=z,
             stats=np.array(stats_text),
             checksum=np.array(checksum(key, frames, z, stats_text)))


def _limits(k, n):
    """{member: (dtype kind or exact dtype, shape or None, max bytes)} of a (k, n) entry."""
    return {"format": ("U", (), 4 * 64 + _SLACK),
            "key": ("U", (), 4 * 64 + _SLACK),
            "frames": (np.dtype("<i8"), (k,), 8 * k + _SLACK),
            "z": (np.dtype("<c16"), (k, n), 16 * k * n + _SLACK),
            "stats": ("U", (), 4 * _STATS_MAX + _SLACK),
            "checksum": ("U", (), 4 * 64 + _SLACK)}


def _read_member(zf, info, dtype, shape, limit):
    with zf.open(info) as fp:
        version = np.lib.format.read_magic(fp)
        read = (np.lib.format.read_array_header_1_0 if version == (1, 0)
                else np.lib.format.read_array_header_2_0)
        got_shape, fortran, got = read(fp)
        if isinstance(dtype, str):
            ok = got.kind == dtype and not got.hasobject and got_shape == ()
        else:
            ok = got == dtype and got_shape == tuple(shape)
        if not ok or fortran:
            raise EntryRejected(f"{info.filename}: {got} {got_shape}, expected "
                                f"{dtype} {shape}")
        size = got.itemsize * int(np.prod(got_shape, dtype=np.int64))
        data = fp.read(size)
        if len(data) != size:
            raise EntryRejected(f"{info.filename}: truncated")
    return np.frombuffer(data, dtype=got).reshape(got_shape)


def read_entry(path, key, frames, n_vertices):
    """(z (K_s, n) complex128, stats dict) of the entry at ``path``, or EntryRejected.

    frames : (K_s,) int64 the segment's expected frames; n_vertices : int
    """
    frames = np.asarray(frames, dtype=np.int64)
    k, n = int(frames.size), int(n_vertices)
    try:
        st = os.lstat(path)
    except OSError as err:
        raise EntryRejected(err.strerror or "cannot be read") from None
    if not stat.S_ISREG(st.st_mode):
        raise EntryRejected("not a regular file (a link or a folder)")
    limits = _limits(k, n)
    if st.st_size > sum(lim for _, _, lim in limits.values()) + 64 * 1024:
        raise EntryRejected(f"{st.st_size} bytes, larger than a ({k}, {n}) entry")
    try:
        with zipfile.ZipFile(path) as zf:
            infos = {i.filename: i for i in zf.infolist()}
            if sorted(infos) != sorted(m + ".npy" for m in _MEMBERS):
                raise EntryRejected(f"members {sorted(infos)[:8]}, expected {_MEMBERS}")
            for m in _MEMBERS:                  # sizes first: nothing inflated yet
                info, limit = infos[m + ".npy"], limits[m][2]
                if info.file_size > limit:
                    raise EntryRejected(f"{info.filename} declares {info.file_size} bytes, "
                                        f"at most {limit} expected")
            if any(i.compress_type != zipfile.ZIP_STORED for i in infos.values()):
                raise EntryRejected("compressed members (entries are written uncompressed)")
            d = {m: _read_member(zf, infos[m + ".npy"], *limits[m]) for m in _MEMBERS}
    except EntryRejected:
        raise
    except (OSError, ValueError, EOFError, zipfile.BadZipFile, KeyError) as err:
        raise EntryRejected(f"unreadable ({type(err).__name__})") from None
    if str(d["format"]) != FORMAT:
        raise EntryRejected(f"format {str(d['format'])[:40]!r}, expected {FORMAT}")
    if str(d["key"]) != key:
        raise EntryRejected("stored key differs from its file name")
    if not np.array_equal(d["frames"], frames):
        raise EntryRejected("frames differ from the segment's")
    text = str(d["stats"])
    z = np.array(d["z"], dtype=np.complex128)
    if str(d["checksum"]) != checksum(key, d["frames"], z, text):
        raise EntryRejected("checksum mismatch (the arrays were altered)")
    if not np.all(np.isfinite(z)):
        raise EntryRejected("z has non-finite values")
    big = float(np.abs(z).max(initial=0.0))
    if big > Z_MAX:
        raise EntryRejected(f"|z| up to {big:.3g}, implausible (at most {Z_MAX:g})")
    try:
        stats = json.loads(text)
    except ValueError:
        raise EntryRejected("stats are not JSON") from None
    if not isinstance(stats, dict):
        raise EntryRejected("stats are not a JSON object")
    return z, stats
