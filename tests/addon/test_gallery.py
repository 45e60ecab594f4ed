"""tools/gallery.py (``make gallery``) on its ``--tiny`` configuration, and its image helpers."""
import os
import struct
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "tools"))

import gallery_images as gi  # noqa: E402

import bpy

PNGS = {"bunny_strip.png": (3 * 96, 72), "fig8_methods.png": (240, 144),
        "fig8_plot.png": (240, 2 * 72), "profiles.png": (240, 72), "layers.png": (240, 180),
        "deformation.png": (240, 72)}


def _png_size(path):
    b = Path(path).read_bytes()
    assert b[:8] == b"\x89PNG\r\n\x1a\n" and b[12:16] == b"IHDR", path
    return struct.unpack(">II", b[16:24])


@pytest.fixture(scope="module")
def tiny(tmp_path_factory):
    out = tmp_path_factory.mktemp("gallery")
    env = dict(os.environ, BLENDER_USER_RESOURCES=str(out / "user"))
    p = subprocess.run([sys.executable, str(ROOT / "tools" / "gallery.py"), "--tiny",
                        "--out", str(out / "img")], cwd=ROOT, env=env,
                       capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stdout[-2000:] + p.stderr[-2000:]
    return out / "img", p.stdout


def test_tiny_gallery_writes_valid_images(tiny):
    out, log = tiny
    assert sorted(f.name for f in out.iterdir()) == sorted(
        [*PNGS, "bunny.gif", "bunny.mp4"])
    for name, size in PNGS.items():
        assert _png_size(out / name) == size, name
        img = gi.read_png(out / name)                       # decodes in Blender
        assert img.shape == (size[1], size[0], 3) and img.std() > 0.01, name
    frames, pal = gi.read_gif_frames(out / "bunny.gif")
    assert len(frames) == 3 and all(f.shape == (72, 96) for f in frames)
    rgb = [pal[f].astype(float) for f in frames]
    assert all(r.std() > 3 for r in rgb)                    # a picture, not a flat colour
    assert np.abs(rgb[0] - rgb[-1]).max() > 0               # the wrinkles move
    mp4 = (out / "bunny.mp4").read_bytes()
    assert mp4[4:8] == b"ftyp" and b"moov" in mp4 and len(mp4) > 1000
    clip = bpy.data.movieclips.load(str(out / "bunny.mp4"))     # FFmpeg decodes it
    try:
        assert clip.frame_duration == 3 and tuple(clip.size) == (96, 72)
    finally:
        bpy.data.movieclips.remove(clip)
    assert "gallery written to" in log and "fine vertices per wavelength" in log


def test_gif_round_trip_exact_for_256_colours(tmp_path):
    rng = np.random.default_rng(2)
    pal = rng.integers(0, 32, (200, 3)) * 8 + 4               # on the palette's bin centres
    idx = rng.integers(0, 200, (2, 90, 130))
    idx[1, :, :60] = 7                                        # long runs: code growth to 12 bits
    frames = [pal[i].astype(np.uint8) for i in idx]
    path = gi.write_gif(tmp_path / "a.gif", frames, delay_cs=5)
    got, gpal = gi.read_gif_frames(path)
    assert len(got) == 2
    for f, g in zip(frames, got):
        np.testing.assert_array_equal(gpal[g], f)
    assert [p.name for p in tmp_path.iterdir()] == ["a.gif"]   # no temporary left behind


def test_lzw_round_trip_with_table_resets():
    rng = np.random.default_rng(5)
    for data in (b"\x00", b"\x01\x01", bytes(rng.integers(0, 256, 20000).astype(np.uint8)),
                 bytes(rng.integers(0, 3, 50000).astype(np.uint8)), bytes(9000)):
        codes, widths = gi._lzw_codes(data)
        assert max(widths) <= 12
        assert gi._lzw_decode(gi._pack(codes, widths), 8) == data


def test_png_write_read_round_trip(tmp_path):
    rgb = np.zeros((5, 7, 3))
    rgb[0, 0] = (1, 0, 0)
    rgb[4, 6] = (0, 0.5, 1)
    p = gi.write_png(tmp_path / "x.png", rgb)
    assert _png_size(p) == (7, 5)
    np.testing.assert_allclose(gi.read_png(p), rgb, atol=1 / 255 + 1e-6)


def test_line_plot_draws_series_in_their_colour():
    img = gi.line_plot([(np.array([0.0, 1.0]), (1, 0, 0)), (np.full(3, 0.5), (0, 0, 1))],
                       size=(200, 100), ylim=(0, 1), margin=10)
    red = (img[..., 0] == 1) & (img[..., 1] == 0)
    blue = (img[..., 2] == 1) & (img[..., 0] == 0)
    assert red.any() and blue.any()
    r, c = np.nonzero(blue)
    assert np.all(np.abs(r - 50) <= 1)                        # y = 0.5 is mid-height


def test_strokes_picture_tiny(tmp_path):
    """tools/strokes_picture.py --tiny: the docs' strokes picture renders (160 × 100)."""
    env = dict(os.environ, BLENDER_USER_RESOURCES=str(tmp_path / "user"))
    p = subprocess.run([sys.executable, str(ROOT / "tools" / "strokes_picture.py"), "--tiny",
                        "--out", str(tmp_path / "img")], cwd=ROOT, env=env,
                       capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stdout[-2000:] + p.stderr[-2000:]
    assert "2 stroke(s), no singularity" in p.stdout
    assert _png_size(tmp_path / "img" / "strokes.png") == (160, 100)


def test_animated_gallery_tiny(tmp_path):
    """tools/gallery_animated.py --tiny: the arm and the drape are generated, baked with the
    defaults (the report says no triangle is left flipped) and written as GIF, MP4, strip."""
    env = dict(os.environ, BLENDER_USER_RESOURCES=str(tmp_path / "user"))
    p = subprocess.run([sys.executable, str(ROOT / "tools" / "gallery_animated.py"), "--tiny",
                        "--every", "5", "--contact", "--out", str(tmp_path / "img")],
                       cwd=ROOT, env=env,
                       capture_output=True, text=True, timeout=600)
    assert p.returncode == 0, p.stdout[-2000:] + p.stderr[-2000:]
    for name in ("arm", "drape"):
        assert f"{name}: gif, mp4, strip" in p.stdout
        line = next(s for s in p.stdout.splitlines() if s.startswith(f"{name}: ") and
                    "keyframes, baked" in s)
        assert "flipped triangles 0 " in line, line
        frames, _ = gi.read_gif_frames(tmp_path / "img" / f"{name}.gif")
        assert len(frames) >= 2 and frames[0].shape[:2] == (120, 160)
        assert (tmp_path / "img" / f"{name}.mp4").stat().st_size > 0
        rows = -(-len(frames) // 4)                              # every frame, 4 a row, ½ size
        assert _png_size(tmp_path / "img" / f"{name}_contact.png") == (4 * 80, rows * 60)
