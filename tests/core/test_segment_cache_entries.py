"""The segment cache trusts no entry: altered arrays (checksum), implausible values, declared
sizes beyond the shapes (zip bombs, refused before inflating), pickles, links, wrong shapes;
each is re-solved bit-identically. Entries are kept up to a size budget, least recently used
first; a folder that cannot be written costs only the re-solve."""
import io
import os
import zipfile

import numpy as np
import pytest

from core.interpolation import interpolate_keyframes
from core.interpolation.cache_entry import FORMAT, checksum
from core.interpolation.segment_cache import SegmentCache
from core.interpolation.segments import segment_key
from tests.core.test_segments import OPTS, _keyframes, flat  # noqa: F401  (fixture)


def _npy(arr):
    b = io.BytesIO()
    np.save(b, arr, allow_pickle=True)
    return b.getvalue()


def _rewrite(path, compression=zipfile.ZIP_STORED, **members):
    """Rewrite the entry at ``path`` with some members replaced (bytes or arrays)."""
    with np.load(path, allow_pickle=False) as d:
        arrays = {k: np.array(d[k]) for k in d.files}
    with zipfile.ZipFile(path, "w", compression) as zf:
        for name, arr in arrays.items():
            data = members.get(name, arr)
            zf.writestr(name + ".npy", data if isinstance(data, bytes) else _npy(data))


def _bomb(path, gigabytes=0.05):
    """Replace the entry's z by a deflated member declaring ``gigabytes`` of zeros."""
    with np.load(path, allow_pickle=False) as d:
        arrays = {k: np.array(d[k]) for k in d.files}
    n = int(gigabytes * 1e9) // 16
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as zf:
        for name, arr in arrays.items():
            if name != "z":
                zf.writestr(name + ".npy", _npy(arr))
                continue
            with zf.open("z.npy", "w", force_zip64=True) as fh:
                hdr = io.BytesIO()
                np.lib.format.write_array_header_1_0(
                    hdr, {"descr": "<c16", "fortran_order": False, "shape": (1, n)})
                fh.write(hdr.getvalue())
                block = bytes(1 << 20)
                for _ in range(16 * n // len(block)):
                    fh.write(block)


def _tamper(kind, path, key):
    with np.load(path, allow_pickle=False) as d:
        z, frames, stats = np.array(d["z"]), np.array(d["frames"]), str(d["stats"])
    if kind == "z_scaled":                        # parses; checksum no longer matches
        _rewrite(path, z=z * 1e6)
    elif kind == "z_scaled_resummed":             # checksum recomputed: plausibility refuses
        _rewrite(path, z=z * 1e6, checksum=np.array(checksum(key, frames, z * 1e6, stats)))
    elif kind == "z_nan":
        bad = z.copy()
        bad[1, 2] = np.nan
        _rewrite(path, z=bad, checksum=np.array(checksum(key, frames, bad, stats)))
    elif kind == "z_shape":
        _rewrite(path, z=z[:, :-1])
    elif kind == "z_pickled":
        _rewrite(path, z=np.array([object()] * 3, dtype=object))
    elif kind == "z_float":
        _rewrite(path, z=z.real.copy())
    elif kind == "zip_bomb":
        _bomb(path)
    elif kind == "compressed":
        _rewrite(path, compression=zipfile.ZIP_DEFLATED)
    elif kind == "old_format":
        _rewrite(path, format=np.array("cwf-segment-cache-1"))
    elif kind == "truncated":
        path.write_bytes(path.read_bytes()[:300])
    elif kind == "garbage":
        path.write_bytes(os.urandom(2000))
    elif kind == "symlink":
        real = path.with_name("elsewhere.bin")
        os.replace(path, real)
        path.symlink_to(real)
    elif kind == "folder":
        path.unlink()
        path.mkdir()
    else:
        raise AssertionError(kind)


KINDS = ["z_scaled", "z_scaled_resummed", "z_nan", "z_shape", "z_pickled", "z_float",
         "zip_bomb", "compressed", "old_format", "truncated", "garbage", "symlink", "folder"]
REASONS = {"z_scaled": "checksum", "z_scaled_resummed": "implausible", "z_nan": "non-finite",
           "zip_bomb": "declares", "z_shape": "expected", "z_pickled": "expected",
           "compressed": "compressed", "old_format": "format", "symlink": "regular file",
           "folder": "regular file"}


@pytest.mark.parametrize("kind", KINDS)
def test_a_tampered_entry_is_refused_with_its_reason_and_resolved(flat, tmp_path, kind):
    kfs = _keyframes(flat)
    cache = SegmentCache(tmp_path / "c")
    ref = interpolate_keyframes(flat, kfs, solver_options=OPTS, cache=cache)
    key = segment_key(flat, kfs[0], kfs[1], solver_options=OPTS)
    _tamper(kind, cache.path(key), key)
    fresh = SegmentCache(tmp_path / "c")
    assert fresh.load(key, np.arange(0, 5), flat.n_vertices) is None
    (k, why), = fresh.rejected
    assert k == key and REASONS.get(kind, "") in why, why
    again = interpolate_keyframes(flat, kfs, solver_options=OPTS, cache=tmp_path / "c")
    assert [s["cached"] for s in again.stats["segments"]] == [False, True]
    assert np.array_equal(again.z, ref.z)
    assert [k for k, _ in again.stats["cache"]["rejected"]] == [key]


def test_a_zip_bomb_is_refused_before_inflating(flat, tmp_path):
    """A 2 GB declared member: refused by its declared size in well under a second of
    reading, with no allocation of its size (the address space would not allow it)."""
    import resource
    import time
    kfs = _keyframes(flat)
    cache = SegmentCache(tmp_path)
    interpolate_keyframes(flat, kfs[:2], solver_options=OPTS, cache=cache)
    key = segment_key(flat, kfs[0], kfs[1], solver_options=OPTS)
    _bomb(cache.path(key), gigabytes=2.2)
    assert cache.path(key).stat().st_size < 20e6
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    t0 = time.perf_counter()
    assert cache.load(key, np.arange(0, 5), flat.n_vertices) is None
    assert time.perf_counter() - t0 < 1.0
    assert "z.npy declares 21999" in cache.rejected[0][1]
    assert resource.getrusage(resource.RUSAGE_SELF).ru_maxrss - peak < 200_000   # < 200 MB


def test_entries_carry_format_and_checksum(flat, tmp_path):
    kfs = _keyframes(flat)
    cache = SegmentCache(tmp_path)
    interpolate_keyframes(flat, kfs[:2], solver_options=OPTS, cache=cache)
    key = segment_key(flat, kfs[0], kfs[1], solver_options=OPTS)
    with np.load(cache.path(key), allow_pickle=False) as d:
        assert str(d["format"]) == FORMAT
        assert str(d["checksum"]) == checksum(key, d["frames"], d["z"], str(d["stats"]))


def _entry(cache, i, size_rows=4, n=50):
    key = f"{i:064x}"
    cache.store(key, np.arange(size_rows), np.ones((size_rows, n), complex), {"i": i})
    return key


def test_trim_keeps_a_budget_least_recently_used_first(tmp_path):
    cache = SegmentCache(tmp_path)
    keys = [_entry(cache, i) for i in range(5)]
    for i, k in enumerate(keys):                      # k0 oldest … k4 newest
        os.utime(cache.path(k), ns=(10**18 + i * 10**9,) * 2)
    size = cache.path(keys[0]).stat().st_size
    assert cache.load(keys[0], np.arange(4), 50, touch=True) is not None   # k0 now recent
    (tmp_path / "notes.txt").write_text("not ours")
    assert cache.trim(budget=3 * size, protect={keys[1]}) == 2    # k1 used by this bake
    assert set(cache.keys()) == {keys[0], keys[1], keys[4]}       # k2, k3 were the LRU
    assert cache.trim(budget=2 * size, protect={keys[4]}) == 1    # k0 (oldest mark) goes
    assert set(cache.keys()) == {keys[1], keys[4]}
    assert (tmp_path / "notes.txt").read_text() == "not ours"
    assert cache.trim(budget=0, protect=set(cache.keys())) == 0   # protected: never deleted
    assert cache.trim(budget=10 * size) == 0


def test_a_read_keeps_the_entry_as_it_is(tmp_path):
    """A read (a farm's shared cache) changes neither bytes nor modification time."""
    cache = SegmentCache(tmp_path)
    k = _entry(cache, 1)
    os.utime(cache.path(k), ns=(10**18, 10**18))
    data = cache.path(k).read_bytes()
    assert cache.load(k, np.arange(4), 50) is not None
    assert cache.path(k).stat().st_mtime_ns == 10**18 and cache.path(k).read_bytes() == data


def test_a_cache_folder_that_cannot_be_written_costs_only_the_resolve(flat, tmp_path):
    """A file where the cache's parent folder should be (as a read-only folder: every write
    fails with OSError): the interpolation is the same, the failures are reported."""
    kfs = _keyframes(flat)
    (tmp_path / "shot").write_text("a file, not a folder")
    ref = interpolate_keyframes(flat, kfs, solver_options=OPTS)
    seq = interpolate_keyframes(flat, kfs, solver_options=OPTS,
                                cache=tmp_path / "shot" / "cwf_cache")
    assert np.array_equal(seq.z, ref.z)
    assert len(seq.stats["cache"]["errors"]) == 2
    assert (tmp_path / "shot").read_text() == "a file, not a folder"
