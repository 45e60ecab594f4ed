"""Operators (``bpy.ops.cwf.*``): thin wrappers over :mod:`cwf_addon.api` (STYLE.md 2.7)."""
from ..cwf_addon import class_registrar
from . import (bake, deformation, keyframes, layers, mesh, preview, profile, regions, result,
               sources, strokes)

CLASSES = (*bake.CLASSES, *keyframes.CLASSES, *sources.CLASSES, *regions.CLASSES,
           *preview.CLASSES, *mesh.CLASSES, *deformation.CLASSES, *result.CLASSES,
           *profile.CLASSES, *layers.CLASSES, *strokes.CLASSES)

register, unregister = class_registrar(CLASSES)
