"""Image helpers of the gallery (tools/gallery.py) that need neither PIL nor matplotlib.

Neither is in the project's virtualenvs, so: an animated-GIF writer (global 256-colour
palette from a 5-bit-per-channel histogram, GIF89a LZW in pure Python — tooling, not a hot
path: ≈ 1–2 s per million pixels), a line-plot rasteriser on numpy arrays, and PNG
read/write through the bpy module's image API. Images are (h, w, 3) float arrays in
[0, 1], row 0 at the top.
"""
from __future__ import annotations

import os
import tempfile
from pathlib import Path

import numpy as np


# ------------------------------------------------------------------ PNG via bpy
def _publish(tmp, path):
    """Rename a finished temporary file onto ``path`` with the usual 0644-under-umask mode."""
    mask = os.umask(0)
    os.umask(mask)
    os.chmod(tmp, 0o666 & ~mask)
    os.replace(tmp, path)


def read_png(path):
    """(h, w, 3) float32 RGB of a PNG, top row first (bpy's image API)."""
    import bpy
    img = bpy.data.images.load(str(path), check_existing=False)
    try:
        w, h = img.size
        px = np.empty(w * h * 4, np.float32)
        img.pixels.foreach_get(px)
    finally:
        bpy.data.images.remove(img)
    return px.reshape(h, w, 4)[::-1, :, :3].copy()


def write_png(path, rgb):
    """Write (h, w, 3) floats in [0, 1] as an 8-bit PNG, atomically (temp file + rename)."""
    import bpy
    rgb = np.clip(np.asarray(rgb, np.float32), 0.0, 1.0)
    h, w = rgb.shape[:2]
    path = Path(path)
    img = bpy.data.images.new("cwf_gallery_png", w, h, alpha=False)
    fd, tmp = tempfile.mkstemp(suffix=".png", dir=path.parent)
    os.close(fd)
    try:
        # pixels are linear in bpy's float buffer; the byte buffer of a new image is sRGB
        # display values, so store the values as they are (no colour management).
        img.colorspace_settings.name = "Non-Color"
        rgba = np.ones((h, w, 4), np.float32)
        rgba[..., :3] = rgb[::-1]
        img.pixels.foreach_set(rgba.ravel())
        img.filepath_raw = tmp
        img.file_format = "PNG"
        img.save()
        _publish(tmp, path)
    finally:
        bpy.data.images.remove(img)
        if os.path.exists(tmp):
            os.remove(tmp)
    return path


# ------------------------------------------------------------------ GIF
def _palette(frames):
    """(256, 3) uint8 palette and a (32768,) map from 5-bit RGB bins to palette indices."""
    q = np.concatenate([(f.reshape(-1, 3) >> 3).astype(np.int64) for f in frames])
    bins = (q[:, 0] << 10) | (q[:, 1] << 5) | q[:, 2]
    count = np.bincount(bins, minlength=1 << 15)
    top = np.argsort(count, kind="stable")[::-1][:256]
    top = top[count[top] > 0]
    cent = np.stack([(top >> 10) & 31, (top >> 5) & 31, top & 31], 1) * 8 + 4
    allb = np.arange(1 << 15)
    allc = np.stack([(allb >> 10) & 31, (allb >> 5) & 31, allb & 31], 1) * 8 + 4
    lut = np.empty(1 << 15, np.int64)
    for s in range(0, allc.shape[0], 4096):                  # nearest palette colour
        d = ((allc[s:s + 4096, None, :] - cent[None]) ** 2).sum(-1)
        lut[s:s + 4096] = d.argmin(1)
    pal = np.zeros((256, 3), np.uint8)
    pal[:cent.shape[0]] = np.clip(cent, 0, 255)
    return pal, lut


def _lzw_codes(data, mcs=8):
    """GIF LZW of ``data`` (bytes of palette indices): (codes, widths) int lists."""
    clear, eoi = 1 << mcs, (1 << mcs) + 1
    codes, widths = [clear], [mcs + 1]
    table, nxt, size = {}, eoi + 1, mcs + 1
    w = data[0]
    for c in data[1:]:
        k = (w << 8) | c
        v = table.get(k)
        if v is not None:
            w = v
            continue
        codes.append(w)
        widths.append(size)
        table[k] = nxt
        nxt += 1
        if nxt > (1 << size) and size < 12:   # the decoder lags one entry behind
            size += 1
        if nxt == 4095:                        # table full: restart (clear at this width)
            codes.append(clear)
            widths.append(size)
            table, nxt, size = {}, eoi + 1, mcs + 1
        w = c
    codes += [w, eoi]                          # the decoder adds an entry on the last w
    widths += [size, size + 1 if nxt == (1 << size) and size < 12 else size]
    return codes, widths


def _pack(codes, widths):
    """LSB-first bit packing of variable-width codes (vectorised)."""
    c = np.asarray(codes, np.int64)
    wd = np.asarray(widths, np.int64)
    bits = (c[:, None] >> np.arange(12)[None, :]) & 1
    keep = np.arange(12)[None, :] < wd[:, None]
    return np.packbits(bits[keep].astype(np.uint8), bitorder="little").tobytes()


def write_gif(path, frames, delay_cs=8):
    """Animated, looping GIF89a of (h, w, 3) uint8 frames, atomically; returns the path."""
    frames = [np.ascontiguousarray(f, dtype=np.uint8) for f in frames]
    h, w = frames[0].shape[:2]
    pal, lut = _palette(frames)
    out = bytearray(b"GIF89a")
    out += np.array([w, h], "<u2").tobytes() + bytes([0xF7, 0, 0]) + pal.tobytes()
    out += b"\x21\xff\x0bNETSCAPE2.0\x03\x01\x00\x00\x00"             # loop forever
    for f in frames:
        q = (f >> 3).astype(np.int64)
        idx = lut[(q[..., 0] << 10) | (q[..., 1] << 5) | q[..., 2]].astype(np.uint8)
        out += b"\x21\xf9\x04\x04" + np.array([delay_cs], "<u2").tobytes() + b"\x00\x00"
        out += b"\x2c" + np.array([0, 0, w, h], "<u2").tobytes() + b"\x00\x08"
        data = _pack(*_lzw_codes(idx.tobytes()))
        for s in range(0, len(data), 255):
            out += bytes([min(255, len(data) - s)]) + data[s:s + 255]
        out += b"\x00"
    out += b"\x3b"
    path = Path(path)
    fd, tmp = tempfile.mkstemp(suffix=".gif", dir=path.parent)
    with os.fdopen(fd, "wb") as fh:
        fh.write(out)
    _publish(tmp, path)
    return path


def read_gif_frames(path):
    """Decode a GIF written by :func:`write_gif` (standard LZW decoder; for the tests):
    list of (h, w) uint8 index arrays and the (256, 3) palette."""
    b = Path(path).read_bytes()
    if b[:6] != b"GIF89a":
        raise ValueError(f"{path}: not a GIF89a file")
    w, h = (int(v) for v in np.frombuffer(b[6:10], "<u2"))
    pal = np.frombuffer(b[13:13 + 768], np.uint8).reshape(256, 3)
    i, frames = 13 + 768, []
    while b[i] != 0x3B:
        if b[i] == 0x21:                                   # extension: skip sub-blocks
            i += 2
            while b[i]:
                i += b[i] + 1
            i += 1
            continue
        mcs = b[i + 10]
        i += 11
        data = bytearray()
        while b[i]:
            data += b[i + 1:i + 1 + b[i]]
            i += b[i] + 1
        i += 1
        frames.append(np.frombuffer(_lzw_decode(bytes(data), mcs), np.uint8)[:w * h]
                      .reshape(h, w))
    return frames, pal


def _lzw_decode(data, mcs):
    bits = np.unpackbits(np.frombuffer(data, np.uint8), bitorder="little")
    clear, eoi = 1 << mcs, (1 << mcs) + 1
    pos, size, out, prev = 0, mcs + 1, bytearray(), None
    table = [bytes([j]) for j in range(clear)] + [b"", b""]
    while pos + size <= bits.size:
        code = int(bits[pos:pos + size] @ (1 << np.arange(size)))
        pos += size
        if code == clear:
            table, size, prev = table[:eoi + 1], mcs + 1, None
            continue
        if code == eoi:
            break
        if prev is None:
            entry = table[code]
        else:
            entry = table[code] if code < len(table) else table[prev] + table[prev][:1]
            table.append(table[prev] + entry[:1])
            if len(table) == (1 << size) and size < 12:
                size += 1
        out += entry
        prev = code
    return bytes(out)


# ------------------------------------------------------------------ plots
def line_plot(series, size=(960, 360), ylim=None, margin=24, width=3):
    """(h, w, 3) float image: each ``(y (k,), rgb)`` series as a polyline over x = 0..k−1.

    Light grey axes box and horizontal grid lines at quarter heights, white background;
    no text (the README caption names the colours and axes). Lines are rasterised by
    dense sampling (vectorised), ``width`` pixels thick.
    """
    W, H = size
    img = np.ones((H, W, 3), np.float32)
    ys = [np.asarray(y, np.float64) for y, _ in series]
    lo, hi = ylim if ylim is not None else (min(y.min() for y in ys), max(y.max() for y in ys))
    if hi <= lo:
        hi = lo + 1.0
    x0, x1, y0, y1 = margin, W - margin, margin, H - margin
    for fr in np.linspace(0, 1, 5):
        r = int(round(y1 - fr * (y1 - y0)))
        img[r, x0:x1] = 0.85
    img[y0:y1, x0] = img[y0:y1, x1 - 1] = 0.6
    img[y0, x0:x1] = img[y1, x0:x1] = 0.6
    for y, rgb in series:
        k = y.size
        t = np.linspace(0, k - 1, 8 * W)
        v = np.interp(t, np.arange(k), y)
        px = x0 + t / max(k - 1, 1) * (x1 - x0 - 1)
        py = y1 - (v - lo) / (hi - lo) * (y1 - y0)
        for dx in range(-(width // 2), width // 2 + 1):
            for dy in range(-(width // 2), width // 2 + 1):
                c = np.clip(np.round(px + dx).astype(int), 0, W - 1)
                r = np.clip(np.round(py + dy).astype(int), 0, H - 1)
                img[r, c] = rgb
    return img
