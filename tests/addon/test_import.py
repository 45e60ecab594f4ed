"""Importing a reference-format data set (the bake-data command's first half)."""
import numpy as np
import pytest

import bpy

from tests.core.fixtures import BUNNY  # noqa: E402


def test_import_bunny_reference(ext):
    api, io = ext.cwf_addon.api, ext.core.io
    ob = api.import_reference(BUNNY / "data.json")
    scene = bpy.context.scene
    assert ob.name == "bunny_localRotation"
    assert (scene.frame_start, scene.frame_end, ob.cwf.levels) == (1, 51, 2)
    assert ob.cwf.displacement_scale == 1.0
    kfs = api.get_keyframes(ob)
    assert [(f, k) for f, k, _ in kfs] == [(1, 'IMPORTED'), (51, 'IMPORTED')]
    mesh = ext.cwf_addon.mesh.bridge.mesh_to_trimesh(ob)
    c0, c1 = kfs[0][2], kfs[1][2]
    z0 = io.read_zvals(BUNNY / "zvals.txt", mesh.n_vertices)
    assert np.array_equal(c0.omega, io.read_omega(BUNNY / "omega.txt", mesh.n_edges))
    assert np.max(np.abs(c0.amp * c0.z - z0)) < 1e-17
    # The target is data.json's edit (core.edit on the float32 positions Blender stores):
    # the authors' frame-50 files agree up to that rounding.
    om50 = io.read_omega(BUNNY / "refOmega" / "omega_50.txt", mesh.n_edges)
    amp50 = io.read_amp(BUNNY / "refAmp" / "amp_50.txt", mesh.n_vertices)
    z50 = io.read_zvals(BUNNY / "optZvals" / "zvals_50.txt", mesh.n_vertices)
    assert np.max(np.abs(c1.omega - om50)) < 1e-5          # measured 2.4e-6
    assert np.max(np.abs(c1.amp - amp50)) < 1e-8           # 7.5e-10
    assert np.max(np.abs(c1.amp * c1.z - z50)) < 1e-6      # 5.9e-8
    # The edit's region: a vertex group and a region item with the reference's parameters.
    reg = ob.cwf.regions[0]
    assert (reg.vertex_group, reg.operation, reg.seed_face, reg.seed_rings,
            reg.interface_width) == ("cwf_region_0", 'ROTATE', 532, 7, 3)
    assert reg.rotate_angle == pytest.approx(np.pi / 2)
    w = ext.cwf_addon.mesh.bridge.vertex_group_weights(ob, "cwf_region_0")
    labels, regions = ext.core.regions.labels_from_reference(mesh, ext.core.io.read_data_json(
        BUNNY / "data.json"))
    assert np.array_equal(w > 0, regions[0].vertices(mesh))


def test_import_refuses_bad_data(ext, tmp_path):
    (tmp_path / "data.json").write_text('{"num_frame": 3}')
    with pytest.raises(ext.core.CWFError, match="missing key 'mesh_name'"):
        ext.cwf_addon.api.import_reference(tmp_path / "data.json")
    assert len(bpy.data.objects) == 0
