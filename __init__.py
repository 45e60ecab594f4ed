"""Complex Wrinkle Fields: the Blender extension's entry point (register/unregister only).

The sub-packages are imported inside register(), so ``import core`` from the repository
root (the library use) never pulls in bpy (STYLE.md 2.9).
"""


def steps():
    """[(name, do, undo)]: everything enabling the extension installs, in order — the
    add-on's part (:func:`cwf_addon.install.data_steps`: property groups, pointers,
    load/save/frame-change handlers, the ``cwf`` command), the operators, the panels, then
    the UI state with the authoring handlers, the timer and the overlay."""
    from . import cwf_addon, operators, panels
    from .cwf_addon import install
    from .cwf_addon.data import ui_state
    return [*install.data_steps(cwf_addon.on_load_post, cli=True),
            ("operators", operators.register, operators.unregister),
            ("panels", panels.register, panels.unregister),
            ("UI state and handlers", ui_state.install_hooks, ui_state.remove_hooks)]


def register():
    from .cwf_addon import install
    install.install(steps())


def unregister():
    from .cwf_addon import install
    install.uninstall()
