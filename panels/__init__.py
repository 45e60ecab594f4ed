"""Panels: drawing only (STYLE.md 2.7). The sidebar tab is "Wrinkles"."""
from ..cwf_addon import class_registrar
from ..cwf_addon.data import ui_state
from . import bake, deformation, mesh, profile, strokes, wrinkles

# ui_state first: the panels read WindowManager.cwf_ui
CLASSES = (*ui_state.CLASSES, *wrinkles.CLASSES, *strokes.CLASSES, *profile.CLASSES,
           *deformation.CLASSES, *bake.CLASSES, *mesh.CLASSES)

register, unregister = class_registrar(CLASSES)
