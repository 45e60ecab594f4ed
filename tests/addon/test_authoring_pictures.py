"""tools/authoring_pictures.py on its ``--tiny`` configuration: the pictures are real
renders, and the panel rows it writes into docs/authoring.md are those of the panels now."""
import os
import shutil
import struct
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
DOC = ROOT / "docs" / "authoring.md"
SHOTS = ("authoring_1_sources", "authoring_2_region", "authoring_3_preview",
         "authoring_4_baked")



def _png_size(path):
    b = Path(path).read_bytes()
    assert b[:8] == b"\x89PNG\r\n\x1a\n" and b[12:16] == b"IHDR", path
    return struct.unpack(">II", b[16:24])


def test_tiny_run_renders_and_reproduces_the_docs_block(tmp_path):
    docs = tmp_path / "authoring.md"
    shutil.copy(DOC, docs)
    env = dict(os.environ, BLENDER_USER_RESOURCES=str(tmp_path / "user"))
    p = subprocess.run([sys.executable, str(ROOT / "tools" / "authoring_pictures.py"),
                        "--tiny", "--out", str(tmp_path / "img"), "--docs", str(docs)],
                       cwd=ROOT, env=env, capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stdout[-2000:] + p.stderr[-2000:]
    assert sorted(f.name for f in (tmp_path / "img").iterdir()) == \
        sorted(f"{s}.png" for s in SHOTS)
    for s in SHOTS:
        assert _png_size(tmp_path / "img" / f"{s}.png") == (72, 48)
        committed = ROOT / "docs" / "img" / f"{s}.png"
        w, _ = _png_size(committed)
        assert w <= 640 and committed.stat().st_size < 150_000, s
    # the same scene and panels: the committed docs block is what the tool writes now
    assert docs.read_text(encoding="utf-8") == DOC.read_text(encoding="utf-8"), \
        "docs/authoring.md's panel rows are stale: run tools/authoring_pictures.py"
    text = docs.read_text(encoding="utf-8")
    block = text[text.index("<!-- authoring-pictures -->"):]
    for row in ("▾ Sources", "[ Wrinkle Source Tool ]", "Wavelength: 0.2", "▾ Keyframes",
                "▸ 24  Edit", "▾ Regions", "Rotate: 90°", "▾ Bake", "Estimate: about",
                "(budget 4.0 GB)", "Result: Grid_wrinkles"):
        assert row in block, row
    assert all(f'src="img/{s}.png"' in block for s in SHOTS)


def test_layout_recorder_refuses_a_docs_file_without_the_block(tmp_path):
    docs = tmp_path / "other.md"
    docs.write_text("no block here\n", encoding="utf-8")
    sys.path.insert(0, str(ROOT / "tools"))
    try:
        import authoring_pictures as ap
    finally:
        sys.path.remove(str(ROOT / "tools"))
    with pytest.raises(SystemExit, match="no '<!-- authoring-pictures -->'"):
        ap.update_docs(docs, "x\n")
    assert docs.read_text(encoding="utf-8") == "no block here\n"
    V, F = ap.arrow_mesh([[0, 0, 0]], [[1, 0, 0]], [[0, 0, 1]])
    assert V.shape == (7, 3) and F.shape == (3, 3) and V[5, 0] == 1.0   # tip at the end
    assert abs(V[:, 1]).max() == pytest.approx(0.125) and (V[:, 2] > 0).all()
