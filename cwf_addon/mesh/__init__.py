"""Blender meshes <-> core.TriMesh: the bridge, modifier evaluation, mesh fixes."""
