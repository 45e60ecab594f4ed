"""The worked script of docs/authoring.md runs as written."""
import re
from pathlib import Path

import bpy

DOC = Path(__file__).resolve().parents[2] / "docs" / "authoring.md"


def test_worked_script_builds_and_bakes(ext, capsys):
    code = re.search(r"```python\n(.*?)```", DOC.read_text(), re.S).group(1)
    exec(compile(code, str(DOC), "exec"), {})
    ob = bpy.context.active_object
    assert [(k.frame, k.kind) for k in ob.cwf.keyframes] == [(1, 'DESIGNED'), (24, 'EDIT')]
    res = ob.cwf.result
    assert res is not None and len(res.data.shape_keys.key_blocks) - 1 == 24
    assert len(bpy.context.scene.timeline_markers) == 2


def test_animated_variant(ext, capsys):
    blocks = re.findall(r"```python\n(.*?)```", DOC.read_text(), re.S)
    first = blocks[0].replace("    bpy.ops.cwf.bake()", "    pass")
    first = first[:first.index("result = ob.cwf.result")]
    second = blocks[1].replace("bl_ext.user_default.complex_wrinkle_fields", ext.__name__)
    ns = {}
    exec(compile(first, str(DOC), "exec"), ns)
    capsys.readouterr()
    exec(compile(second, str(DOC), "exec"), ns)
    assert capsys.readouterr().out.strip().splitlines()[-1] == "[1, 12, 24]"
