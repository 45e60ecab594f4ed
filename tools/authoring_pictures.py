"""docs/authoring.md's pictures: the workflow's states rendered with the bpy module, each
beside the rows of the panels the artist sees at that point (issue 12 §7).

Panels cannot be drawn headless, so their rows come from the registered panel classes' own
``draw`` code run on a recording layout (:class:`Layout`: labels, property names and values
as Blender shows them, buttons as ``[ Label ]``); the pictures are Cycles renders (CPU, a
few samples) of one 24 × 24-quad grid worked through the operators, as an artist would:

1. ``authoring_1_sources.png`` — two sources, drawn as small arrow meshes (length = the
   wavelength, as the viewport overlay draws them), and a *Designed* keyframe at frame 1;
2. ``authoring_2_region.png`` — a region grown from a seed face, its vertex-group weights
   shown as a colour (black 0 … orange 1), a 90° rotation;
3. ``authoring_3_preview.png`` — the preview of the *Edit* keyframe at frame 24;
4. ``authoring_4_baked.png`` — the bake at frame 12 (half-way through the rotation).

``--docs FILE`` rewrites the block between ``<!-- authoring-pictures -->`` and
``<!-- /authoring-pictures -->`` in FILE (docs/authoring.md when writing to docs/img) with
the pictures and panel rows; every file is written atomically. ``--tiny`` renders 72 px
wide, 1 sample (the same scene and panel rows: tests/addon/test_authoring_pictures.py).
Run: ``.venv/bin/python tools/authoring_pictures.py [--tiny] [--out DIR] [--docs FILE]``.
"""
from __future__ import annotations

import argparse
import math
import os
import sys
import tempfile
import time
from pathlib import Path
from types import SimpleNamespace

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
for p in (ROOT, ROOT / "tools"):
    if str(p) not in sys.path:
        sys.path.insert(0, str(p))

BEGIN, END = "<!-- authoring-pictures -->", "<!-- /authoring-pictures -->"
SHOTS = ("authoring_1_sources", "authoring_2_region", "authoring_3_preview",
         "authoring_4_baked")
MAX_MEMORY_GB = 4.0          # a fixed budget, so the Bake panel's rows do not vary by machine
PROBES = (2.0e-8, 1.0e-7)    # fixed time-estimate probes (s per unknown, per fine vertex): idem
ICONS = {"ADD": "+", "REMOVE": "−", "DUPLICATE": "⧉", "SORTTIME": "⇅", "TIME": "◷",
         "FILE_REFRESH": "⟳", "X": "×", "TRASH": "clear", "TRIA_UP": "▲", "TRIA_DOWN": "▼"}


# ------------------------------------------------------------------ panel rows as text
class Layout:
    """A stand-in for ``bpy.types.UILayout`` that records what a panel's ``draw`` shows.

    ``row()`` children render on one line, ``column()``/``box()`` children one per line;
    ``prop`` shows "Name: value" (Blender's property name unless ``text`` is given),
    ``operator`` shows "[ Label ]" (the operator's name unless ``text``; icon-only buttons
    as a symbol), ``template_list`` draws each item with the list's own ``draw_item``.
    """

    def __init__(self, context, kind="col"):
        object.__setattr__(self, "_ctx", context)
        object.__setattr__(self, "_kind", kind)
        object.__setattr__(self, "_items", [])
        object.__setattr__(self, "_active", True)

    def __setattr__(self, name, value):       # active, use_property_split, alignment …
        if name in ("active", "enabled"):
            object.__setattr__(self, "_active", bool(value))

    def __getattr__(self, name):               # any other layout call draws nothing
        return lambda *a, **k: self._child("col")

    def _child(self, kind):
        c = Layout(self._ctx, kind)
        self._items.append(c)
        return c

    def row(self, *a, **k):
        return self._child("row")

    def column(self, *a, **k):
        return self._child("col")

    def box(self, *a, **k):
        return self._child("col")

    def split(self, *a, **k):
        return self._child("row")

    def separator(self, *a, **k):
        pass

    def label(self, text="", icon='NONE', **k):
        self._items.append(text)

    def operator(self, idname, text=None, icon='NONE', **k):
        if text is None:
            import bpy
            mod, name = idname.split(".")
            text = getattr(getattr(bpy.ops, mod), name).get_rna_type().name
        self._items.append(f"[ {text} ]" if text else f"[{ICONS.get(icon, icon.lower())}]")
        return SimpleNamespace()

    def prop(self, data, name, text=None, expand=False, **k):
        self._items.append(_prop_text(data, name, text, expand))

    def prop_search(self, data, name, search_data, search_name, text=None, **k):
        self._items.append(_prop_text(data, name, text, False))

    def template_list(self, listtype, list_id, data, propname, active_data, active_prop,
                      **k):
        import bpy
        ul = getattr(bpy.types, listtype)
        items = getattr(data, propname)
        active = getattr(active_data, active_prop)
        col = self._child("col")
        for i, item in enumerate(items):
            row = Layout(self._ctx, "row")
            ul.draw_item(None, self._ctx, row, data, item, 0, active_data, active_prop, i)
            col._items.append(("▸ " if i == active else "  ") + row.text())
        if not len(items):
            col._items.append("  (empty)")

    def lines(self):
        out = []
        for it in self._items:
            sub = [it] if isinstance(it, str) else it.lines()
            if self._kind == "row" and isinstance(it, Layout) and all(
                    s.startswith("[") for s in sub):
                sub = [" ".join(sub)]              # a column of buttons beside a list
            out += sub
        if self._kind == "row" and len(out) > 1 and not any(
                isinstance(it, Layout) and it._kind == "col" and len(it.lines()) > 1
                for it in self._items):
            return ["  ".join(s.strip() for s in out if s.strip())]
        return out

    def text(self):
        return "  ".join(s.strip() for s in self.lines() if s.strip())


def _value(data, name, prop):
    v = getattr(data, name)
    if prop.type == 'BOOLEAN' and not getattr(prop, "is_array", False):
        return "☑" if v else "☐"
    if prop.type == 'ENUM':
        items = {e.identifier: e.name for e in prop.enum_items}
        return items.get(v, str(v))
    if prop.type == 'FLOAT':
        if getattr(prop, "array_length", 0):
            return "(" + ", ".join(f"{x:.3g}" for x in v) + ")"
        if prop.subtype == 'ANGLE':
            return f"{math.degrees(v):.3g}°"
        return f"{v:.4g}"
    return str(v)


def _prop_text(data, name, text, expand):
    prop = data.bl_rna.properties[name]
    if expand and prop.type == 'ENUM':
        v = getattr(data, name)
        return "  ".join(f"({e.name})" if e.identifier == v else e.name
                         for e in prop.enum_items)
    label = prop.name if text is None else text
    if prop.type == 'BOOLEAN' and not getattr(prop, "is_array", False):
        return f"{_value(data, name, prop)} {label}"
    return f"{label}: {_value(data, name, prop)}" if label else _value(data, name, prop)


def panel_rows(panel_ids, ob):
    """Text of the panels ``panel_ids`` (registered ``bl_idname``) for ``ob``, each as
    "▾ Label" followed by its rows, as its ``draw`` lays them out."""
    import bpy
    ctx = SimpleNamespace(object=ob, active_object=ob, scene=bpy.context.scene,
                          window_manager=bpy.context.window_manager,
                          preferences=bpy.context.preferences,
                          evaluated_depsgraph_get=bpy.context.evaluated_depsgraph_get)
    out = []
    for pid in panel_ids:
        cls = getattr(bpy.types, pid)
        lay = Layout(ctx)
        cls.draw(SimpleNamespace(layout=lay), ctx)
        out.append(f"▾ {cls.bl_label}")
        out += ["  " + s for s in lay.lines() if s.strip()]
    return "\n".join(out)


# ------------------------------------------------------------------ the extension, headless
def enable_extension():
    """Register this source tree as a local extension repository and enable it (as
    tests/addon/conftest.py does); returns the extension's root module."""
    import addon_utils
    import bpy
    repo = Path(tempfile.mkdtemp(prefix="cwf-pictures-")) / "repo"
    repo.mkdir()
    (repo / "complex_wrinkle_fields").symlink_to(ROOT, target_is_directory=True)
    bpy.context.preferences.extensions.repos.new(
        name="cwf_pictures", module="cwf_pictures", custom_directory=str(repo), source='USER')
    name = "bl_ext.cwf_pictures.complex_wrinkle_fields"
    addon_utils.enable(name, default_set=True, handle_error=_raise)
    return sys.modules[name]


def _raise(err):
    raise err


def _ctx(ob):
    import bpy
    bpy.context.view_layer.objects.active = ob
    win = bpy.context.window_manager.windows[0]
    area = next(a for a in win.screen.areas if a.type == 'VIEW_3D')
    region = next(r for r in area.regions if r.type == 'WINDOW')
    return bpy.context.temp_override(window=win, screen=win.screen, area=area, region=region,
                                     object=ob, active_object=ob, selected_objects=[ob])


# ------------------------------------------------------------------ pictures
def arrow_mesh(base, tip, normal, width=0.25, head=0.35):
    """(V, F) of flat arrows from (k, 3) ``base`` to ``tip``, in the plane orthogonal to the
    (k, 3) ``normal`` (lifted slightly along it): a shaft quad and a head triangle each."""
    base, tip, n = (np.asarray(x, np.float64).reshape(-1, 3) for x in (base, tip, normal))
    d = tip - base
    L = np.linalg.norm(d, axis=1, keepdims=True)
    side = np.cross(n, d)
    side *= L / np.maximum(np.linalg.norm(side, axis=1, keepdims=True), 1e-12)
    lift = 0.01 * L * n
    neck = tip - head * d
    s, h = 0.5 * width * 0.4 * side, 0.5 * width * side
    V = np.stack([base - s, neck - s, neck + s, base + s, neck - h, tip, neck + h], 1) \
        + lift[:, None]
    k = np.arange(len(base))[:, None] * 7
    F = np.concatenate([k + [0, 1, 2], k + [0, 2, 3], k + [4, 5, 6]])
    return V.reshape(-1, 3), F


def _attribute_material(name, attribute):
    import bpy
    mat = bpy.data.materials.new(name)
    import warnings
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)
        mat.use_nodes = True
    nt = mat.node_tree
    attr = nt.nodes.new("ShaderNodeAttribute")
    attr.attribute_name = attribute
    nt.links.new(attr.outputs["Color"], nt.nodes["Principled BSDF"].inputs["Base Color"])
    return mat


def _show_only(scene, obs):
    for o in scene.objects:
        if o.type == 'MESH':
            o.hide_render = o not in obs


def build(ext, log):
    """The workflow through the operators; yields (shot name, objects to render, caption,
    panel ids) at each state."""
    import bpy
    import gallery as g
    scene = bpy.context.scene
    scene.frame_start, scene.frame_end = 1, 24
    bpy.context.preferences.addons[ext.__name__].preferences.max_memory = MAX_MEMORY_GB
    ext.cwf_addon.bake.cost_model.fix_probes(*PROBES)
    bpy.ops.mesh.primitive_grid_add(x_subdivisions=25, y_subdivisions=25, size=2.0)
    ob = bpy.context.active_object
    ob.cwf.levels = 2
    clay = g._material("clay", (0.72, 0.6, 0.5))
    ob.data.materials.append(clay)
    ob.data.polygons.foreach_set("use_smooth", np.ones(len(ob.data.polygons), bool))
    with _ctx(ob):
        bpy.ops.cwf.source_add(location=(-0.45, -0.35, 0), direction=(1, 0.4, 0),
                               wavelength=0.25, amplitude=0.02, radius=1.6)
        bpy.ops.cwf.source_add(location=(0.5, 0.45, 0), direction=(0, 1, 0),
                               wavelength=0.2, amplitude=0.015, radius=1.2)
        bpy.ops.cwf.keyframe_add(frame=1, kind='DESIGNED')
    base, tip = ext.cwf_addon.authoring.sources.arrow_segments(ob)
    V, F = arrow_mesh(base, tip, np.tile([0.0, 0.0, 1.0], (len(base), 1)))
    arrows = g._mesh_object(scene, "source arrows", V, F,
                            g._material("arrow", (1.0, 0.45, 0.05)))
    log(f"sources and keyframe 1 ({len(base)} sources)")
    yield (SHOTS[0], [ob, arrows], "Two sources (arrows: direction, length = wavelength) and a "
           "*Designed* keyframe at frame 1.",
           ["CWF_PT_layers", "CWF_PT_sources", "CWF_PT_keyframes"])

    seed = int(np.argmin(np.linalg.norm(
        np.array([p.center for p in ob.data.polygons]) - [0.3, -0.2, 0], axis=1)))
    with _ctx(ob):
        bpy.ops.cwf.region_group_from_seed(name="Patch", seed_face=seed, rings=4)
        bpy.ops.cwf.region_add(vertex_group="Patch", operation='ROTATE',
                               rotate_angle=math.radians(90), interface_width=2)
    w = ext.cwf_addon.mesh.bridge.vertex_group_weights(ob, "Patch")
    me = ob.data.copy()
    me.name = "region weights"
    col = np.zeros((len(w), 4), np.float32)
    col[:, 0], col[:, 1], col[:, 2], col[:, 3] = 0.1 + 0.9 * w, 0.1 + 0.35 * w, 0.1, 1.0
    attr = me.color_attributes.new("weight", 'FLOAT_COLOR', 'POINT')
    attr.data.foreach_set("color", col.ravel())
    me.materials.clear()
    me.materials.append(_attribute_material("weights", "weight"))
    painted = bpy.data.objects.new("region weights", me)
    scene.collection.objects.link(painted)
    log(f"region 'Patch' ({int((w > 0).sum())} vertices)")
    yield (SHOTS[1], [painted, arrows], "A region: the vertex group *Patch* grown 4 face rings "
           "from a seed face (its weights as a colour), rotated by 90°.", ["CWF_PT_regions"])

    with _ctx(ob):
        bpy.ops.cwf.keyframe_add(frame=24, kind='EDIT')
        ob.cwf.active_keyframe = 1
        bpy.ops.cwf.preview_toggle(show=True)
    prev = ext.cwf_addon.viewport.preview.find_preview(ob)
    prev.data.materials.clear()
    prev.data.materials.append(clay)
    log(f"edit keyframe 24 and its preview ({len(prev.data.vertices)} vertices)")
    yield (SHOTS[2], [prev], "The *Edit* keyframe at frame 24 in the preview: the wrinkles "
           "in the region turned by 90°.", ["CWF_PT_keyframes", "CWF_PT_preview"])

    with _ctx(ob):
        bpy.ops.cwf.preview_toggle(show=False)
        bpy.ops.cwf.bake()
    res = ob.cwf.result
    res.data.materials.clear()
    res.data.materials.append(clay)
    scene.frame_set(12)
    log(f"baked {res.name} ({len(res.data.vertices)} vertices, frame 12 shown)")
    yield (SHOTS[3], [res], "The bake at frame 12, half-way from keyframe 1 to 24 (one "
           "space-time interpolation; the base is hidden after the bake).", ["CWF_PT_bake"])


def fragment(states):
    """The docs block: one table row per state, the picture beside the panel rows."""
    rows = [BEGIN, "<table>"]
    for name, caption, text in states:
        rows += ["<tr>",
                 f'<td><img src="img/{name}.png" alt="{name}"><br>{_html(caption)}</td>',
                 f"<td><pre>{_html(text, markdown=False)}</pre></td>", "</tr>"]
    rows += ["</table>", END]
    return "\n".join(rows) + "\n"


def _html(text, markdown=True):
    text = text.replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;")
    if markdown:        # *Designed* -> <i>Designed</i> (markdown is not read inside HTML)
        parts = text.split("*")
        text = "".join(f"<i>{p}</i>" if i % 2 else p for i, p in enumerate(parts))
    return text


def update_docs(path, block):
    """Replace the authoring-pictures block of ``path`` (atomically); CWFError-free: a file
    without the markers is refused and left as it is."""
    from core.atomic import atomic_write
    text = Path(path).read_text(encoding="utf-8")
    if BEGIN not in text or END not in text:
        raise SystemExit(f"{path}: --docs: no '{BEGIN}' … '{END}' block to replace")
    i, j = text.index(BEGIN), text.index(END) + len(END) + 1
    with atomic_write(path) as fh:
        fh.write(text[:i] + block + text[j:])


def main(argv=None):
    ap = argparse.ArgumentParser(description="Render docs/authoring.md's pictures.")
    ap.add_argument("--out", type=Path, default=ROOT / "docs" / "img")
    ap.add_argument("--docs", type=Path, default=None,
                    help="file whose authoring-pictures block to rewrite (default: "
                         "docs/authoring.md when --out is docs/img)")
    ap.add_argument("--tiny", action="store_true", help="72 px, 1 sample (tests)")
    args = ap.parse_args(argv)
    if args.docs is None and args.out.resolve() == (ROOT / "docs" / "img").resolve():
        args.docs = ROOT / "docs" / "authoring.md"
    os.environ.setdefault("BLENDER_USER_RESOURCES", tempfile.mkdtemp(prefix="cwf-pictures-"))
    import bpy
    import gallery as g
    t0 = time.perf_counter()

    def log(msg):
        print(f"[{time.perf_counter() - t0:6.1f} s] {msg}", flush=True)

    size, samples = ((72, 48), 1) if args.tiny else ((360, 240), 8)
    args.out.mkdir(parents=True, exist_ok=True)
    bpy.ops.wm.read_homefile(use_empty=True)
    ext = enable_extension()
    scene = bpy.context.scene
    g._render_settings(scene, size, samples)
    g._world_and_sun(scene, (math.radians(62), 0, math.radians(35)), 4.0)
    g._camera(scene, (0.0, -2.75, 2.35), (math.radians(50), 0, 0), lens=40.0)
    states = []
    with tempfile.TemporaryDirectory(prefix="cwf-pictures-") as work:
        for name, obs, caption, panels in build(ext, log):
            text = panel_rows(panels, bpy.context.scene.objects["Grid"])
            _show_only(scene, obs)
            png = g._render(scene, Path(work) / f"{name}.png")
            g._atomic_copy(png, args.out / f"{name}.png")
            states.append((name, caption, text))
            log(f"{name}.png {size[0]}x{size[1]}")
    block = fragment(states)
    if args.docs is not None:
        update_docs(args.docs, block)
        log(f"panel rows written into {args.docs}")
    else:
        sys.stdout.write(block)
    log(f"pictures written to {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
