"""One bake estimate (cwf_addon.bake.cost) for the add-on and the command line, on the wrinkle
mesh (the base after its topology modifiers), refused before anything is written."""
import numpy as np
import pytest

import bpy

from tests.addon.helpers import grid_object, plane_wave  # noqa: E402


def _subdivided_grid(ext, n=20, levels=2):
    ob = grid_object(ext, n=n)
    ob.modifiers.new("Subdivision", 'SUBSURF').levels = levels
    mesh = ext.cwf_addon.mesh.bridge.mesh_to_trimesh(ob)
    api = ext.cwf_addon.api
    api.add_keyframe(ob, 1, plane_wave(ext, mesh, (20, 0, 0)))
    api.add_keyframe(ob, 60, plane_wave(ext, mesh, (0, 20, 0)))
    return ob, mesh


def test_estimate_counts_the_wrinkle_mesh_not_the_base(ext):
    ob, mesh = _subdivided_grid(ext)
    cost, modifiers = ext.cwf_addon.bake.cost, ext.cwf_addon.mesh.modifiers
    n_base = len(ob.data.vertices)
    assert n_base == 21 * 21
    n, p, mods = modifiers.wrinkle_counts(ob)
    V, E, F = n_base, len(ob.data.edges), len(ob.data.polygons)      # triangles
    V1, E1, F1 = V + E + F, 2 * E + 3 * F, 3 * F                      # Catmull-Clark: quads
    assert (n, mods) == (mesh.n_vertices, ["Subdivision"]) and n == V1 + E1 + F1
    assert p == ext.cwf_addon.mesh.bridge.wrinkle_mesh(ob).n_polygons
    frames = np.arange(1, 61)
    est = cost.estimate_object(ob, frames, 2)
    assert est.n_vertices == mesh.n_vertices and est.n_fine == mesh.n_vertices * 16
    assert est.bytes == cost.estimate_bake(mesh.n_vertices, 2, 60, 60).bytes
    assert est.bytes > cost.estimate_bake(n_base, 2, 60, 60).bytes * 10
    ob.modifiers["Subdivision"].show_viewport = False       # off: the base is the mesh
    assert modifiers.wrinkle_counts(ob) == (n_base, F, [])
    assert cost.estimate_object(ob, frames, 2).n_vertices == n_base


def test_estimate_counts_every_baked_layer(ext):
    """A second layer adds its solve time and its per-frame arrays; the peak of the
    interpolation is the larger layer's; muting it gives the one-layer estimate back."""
    ob, mesh = _subdivided_grid(ext, n=8, levels=1)
    cost, api = ext.cwf_addon.bake.cost, ext.cwf_addon.api
    frames = np.arange(1, 61)
    one = cost.estimate_object(ob, frames, 1)
    api.add_layer(ob, "Fine")                          # active: the new layer
    api.add_keyframe(ob, 1, plane_wave(ext, mesh, (30, 5, 0)))
    api.add_keyframe(ob, 30, plane_wave(ext, mesh, (5, 30, 0)))
    two = cost.estimate_object(ob, frames, 1)
    nf, k = one.n_fine, 60
    assert two.n_solved == one.n_solved + 30
    assert two.bytes == pytest.approx(
        one.bytes + cost.BYTES_PER_LAYER_VALUE * nf * k * 2, rel=1e-12)
    assert two.seconds > one.seconds + cost.SECONDS_PER_FINE_VERTEX_FRAME * nf * k * 0.99
    api.set_layer_mute(ob, api.find_layer(ob, "Fine"), True)
    assert cost.estimate_object(ob, frames, 1).bytes == one.bytes


def test_cli_preflight_refuses_with_the_wrinkle_mesh_estimate(ext, tmp_path, capsys):
    ob, mesh = _subdivided_grid(ext)
    cost = ext.cwf_addon.bake.cost
    wrinkle = cost.estimate_bake(mesh.n_vertices, 2, 60, 60).bytes
    base = cost.estimate_bake(len(ob.data.vertices), 2, 60, 60).bytes
    limit = int((wrinkle * base) ** 0.5)               # the base's estimate would fit
    path = tmp_path / "sub.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(path))
    before = path.read_bytes()
    capsys.readouterr()
    code = ext.cwf_addon.cli.cli_command(["bake", "--object", "Grid", "--frames", "1:60",
                                          "--levels", "2", "--max-memory", str(limit)])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1, err
    msg = err[0]
    assert msg.startswith("error: ") and "object 'Grid'" in msg
    assert f"{mesh.n_vertices} vertices × 60 frames at 2 levels" in msg
    assert f"({mesh.n_vertices * 16} wrinkle vertices) needs about" in msg
    assert "--levels" in msg and "--frames" in msg and "--max-memory" in msg
    assert path.read_bytes() == before and sorted(p.name for p in tmp_path.iterdir()) == \
        ["sub.blend"]
    assert "Grid_wrinkles" not in bpy.data.objects
    # one estimate: the add-on's bake refuses the same bake with the same figures
    ob = bpy.data.objects["Grid"]
    with pytest.raises(ext.core.budget.BudgetError) as raised:
        ext.cwf_addon.api.bake_object(ob, frames=(1, 60), levels=2, max_memory=limit)
    addon_msg = str(raised.value)
    assert addon_msg.split(": use ")[0] == msg[len("error: "):].split(": use ")[0].split(
        ": ", 1)[1]
    assert "Max Memory in the add-on's preferences" in addon_msg


def test_bake_data_preflight_refuses_before_reading_arrays(ext, tmp_path, capsys):
    from tests.core.fixtures import BUNNY
    out = tmp_path / "bunny.blend"
    capsys.readouterr()
    code = ext.cwf_addon.cli.main(["bake-data", str(BUNNY / "data.json"), "--out", str(out),
                                   "--max-memory", "1M"], standalone=True)
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1, err
    assert str(BUNNY / "data.json") in err[0] and "more than the memory budget 1.0 MB" in err[0]
    assert "--levels" in err[0] and not out.exists()
    assert not hasattr(ext.cwf_addon.bake.checks, "bake_bytes")


def test_too_many_shape_keys_are_refused_before_any_work(ext):
    """Blender's shape-key creation slows down with every key (hours for a million): a
    shape-key bake above MAX_SHAPE_KEY_FRAMES is refused before anything is computed or
    written, naming PC2; at the limit it is not refused by this rule."""
    ob, mesh = _subdivided_grid(ext, n=4, levels=0)
    cost = ext.cwf_addon.bake.cost
    n = cost.MAX_SHAPE_KEY_FRAMES + 1
    bpy.context.scene.frame_start, bpy.context.scene.frame_end = 1, n
    with pytest.raises(ext.core.budget.BudgetError,
                       match=rf"object '{ob.name}': {n} frames as shape keys is more than "
                             rf"{n - 1} .*PC2 Cache"):
        ext.cwf_addon.api.bake_object(ob, levels=0, max_memory=1e15)
    assert ob.cwf.result is None and ob.data.shape_keys is None
    cost.check_shape_keys(n - 1, "x")
