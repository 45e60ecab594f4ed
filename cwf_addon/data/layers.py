"""Wrinkle layers of an object: add, remove, reorder, solo/mute, which ones bake.

``obj.cwf.layers`` (:class:`~cwf_addon.data.props.CWFLayer`) is an ordered list (drawn top first);
each layer has its own sources, regions, keyframes, interpolation settings and profile. The
bake interpolates every baked layer on its own and sums the displacements on the object's
one Loop mesh. The operators, panels and most of :mod:`cwf_addon.api` act on the *active*
layer (``obj.cwf.active_layer``; ``obj.cwf.sources`` … forward to it), and an object without
a layer gets one, "Wrinkles", on first use (:func:`ensure`).

Blender does not re-point animation when a collection item moves, so reordering and removing
layers rewrites the F-curve paths ``cwf.layers[i].…`` here (:func:`repoint_fcurves`).
"""
from __future__ import annotations

from ... import core
from ..bake import fcurves

DEFAULT_NAME = "Wrinkles"
PATH = "cwf.layers["


def layer_path(index, rest=""):
    """The data path ``cwf.layers[<index>]<rest>`` (``rest`` is ``""`` or starts with ``.``):
    the one builder of the add-on's layer animation paths (:func:`parse_layer_path` reads
    them)."""
    return f"{PATH}{int(index)}]{rest}"


def parse_layer_path(path):
    """``(layer index, rest)`` of a data path ``cwf.layers[<index>]<rest>`` (also the
    ``path_from_id()`` of a layer or of one of its items), or None for any other path."""
    if not path.startswith(PATH):
        return None
    num, sep, rest = path[len(PATH):].partition("]")
    if not sep or not num.isdigit():
        return None
    return int(num), rest


def check_index(items, index, what, obj=None):
    """``index`` as an int; CWFError unless it is an index of the collection ``items``.
    ``what`` names one item ('keyframe', 'source', 'region', 'stroke', 'layer'), ``obj``
    (optional) the object the message names."""
    n = len(items)
    if not 0 <= int(index) < n:
        on = "" if obj is None else f" on '{obj.name}'"
        raise core.CWFError(f"index: {what} {index} out of range for {n} {what}s{on}")
    return int(index)


def layer_name(obj, layer=None):
    """The name a layer's interpolation is remembered under (scrub data, stats): the
    object's name for its first layer (uid 0; every one-layer object made before layers),
    ``<object>#<uid>`` for the others. ``layer`` defaults to the active one."""
    layer = obj.cwf.layer if layer is None else layer
    return obj.name if int(layer.uid) == 0 else f"{obj.name}#{int(layer.uid)}"


def object_name(name):
    """The object name of a :func:`layer_name`."""
    head, sep, uid = name.rpartition("#")
    return head if sep and uid.isdigit() else name


def ensure_settings(settings):
    """The active layer of ``settings`` (CWFObjectSettings), adding the first layer
    (:data:`DEFAULT_NAME`, uid 0) when there is none."""
    if not len(settings.layers):
        item = settings.layers.add()
        item.name = DEFAULT_NAME
        item.uid = 0
        settings.active_layer = 0
    return settings.layer


def ensure(obj):
    """The active layer of the mesh object ``obj`` (one is added on first use)."""
    if obj is None or getattr(obj, "type", None) != 'MESH':
        raise core.CWFError(f"object: expected a mesh object, got "
                             f"{'None' if obj is None else obj.type}")
    return ensure_settings(obj.cwf)


def try_ensure(obj):
    """:func:`ensure` where Blender allows writing; in a drawing context (writes refused)
    nothing is added and the object keeps reading the defaults."""
    try:
        ensure(obj)
    except (AttributeError, RuntimeError):
        pass


def check_layer(obj, index):
    """``index`` as an int; CWFError unless it is a layer of ``obj`` (:func:`check_index`)."""
    return check_index(obj.cwf.layers, index, "layer", obj)


def find(obj, name):
    """Index of the layer called ``name``; CWFError naming the object's layers otherwise,
    or when several layers have that name (a file from before names were unique)."""
    hits = [i for i, item in enumerate(obj.cwf.layers) if item.name == name]
    if len(hits) > 1:
        raise core.CWFError(f"layer: object '{obj.name}' has {len(hits)} layers named "
                             f"{name!r}; rename all but one in the Layers panel")
    if hits:
        return hits[0]
    have = ", ".join(repr(x.name) for x in obj.cwf.layers) or "none"
    raise core.CWFError(f"layer: object '{obj.name}' has no layer {name!r} (layers: {have})")


def unique_name(names, name):
    """``name``, or ``name.001``, ``name.002`` … (Blender's rule) if ``names`` has it."""
    if name not in names:
        return name
    i = 1
    while f"{name}.{i:03d}" in names:
        i += 1
    return f"{name}.{i:03d}"


def make_name_unique(item, _context=None):
    """Give layer ``item`` Blender's ``.001`` form of its name when another layer of its
    object has that name (the update of the name property: UI and script renames)."""
    owner = getattr(item, "id_data", None)
    settings = getattr(owner, "cwf", None)
    if settings is None:
        return
    me = item.as_pointer()
    others = [x.name for x in settings.layers if x.as_pointer() != me]
    if item.name in others:
        item.name = unique_name(others, item.name)


def add_layer(obj, name="Layer"):
    """Add a layer after the others and make it active; returns its index. A name already
    used gets Blender's ``.001`` suffix, so ``--layer NAME`` names one layer.

    The first layer of an object is the default one (created by :func:`ensure` if missing)."""
    ensure(obj)
    s = obj.cwf
    item = s.layers.add()
    item.name = unique_name([x.name for x in s.layers][:-1], str(name) if name else "Layer")
    item.uid = s.next_layer_uid
    s.next_layer_uid += 1
    s.active_layer = len(s.layers) - 1
    return s.active_layer


def remove_layer(obj, index):
    """Remove layer ``index`` with its sources, regions and keyframes; its F-curves are
    deleted and later layers' F-curves renumbered. The last layer cannot be removed (an
    object always keeps one). Its timeline markers go with :func:`cwf_addon.api.remove_layer`
    (which syncs them)."""
    s = obj.cwf
    index = check_layer(obj, index)
    if len(s.layers) == 1:
        raise core.CWFError(f"layer: '{s.layers[0].name}' is the only layer of "
                             f"'{obj.name}' (an object keeps one layer)")
    n = len(s.layers)
    mapping = {i: (None if i == index else (i - 1 if i > index else i)) for i in range(n)}
    repoint_fcurves(obj, mapping)
    s.layers.remove(index)
    if s.active_layer > index or s.active_layer >= len(s.layers):
        s.active_layer = max(s.active_layer - 1, 0)


def move_layer(obj, index, direction):
    """Move layer ``index`` one place 'UP' (later in the list, drawn above) or 'DOWN';
    the active layer follows it. Returns the new index (unchanged at either end)."""
    s = obj.cwf
    index = check_layer(obj, index)
    if direction not in ("UP", "DOWN"):
        raise core.CWFError(f"direction: expected 'UP' or 'DOWN', got {direction!r}")
    # The list is drawn top first like Blender's layer lists: UP moves towards index 0.
    j = index - 1 if direction == "UP" else index + 1
    if not 0 <= j < len(s.layers):
        return index
    active_uid = s.layer.uid
    repoint_fcurves(obj, {index: j, j: index})
    s.layers.move(index, j)
    s.active_layer = next(i for i, x in enumerate(s.layers) if x.uid == active_uid)
    return j


def set_mute(obj, index, mute=True):
    """Mute (leave out of the bake and the preview) or unmute layer ``index``."""
    obj.cwf.layers[check_layer(obj, index)].mute = bool(mute)


def set_solo(obj, index, solo=True):
    """Solo or unsolo layer ``index`` (while any layer is soloed only soloed ones bake)."""
    obj.cwf.layers[check_layer(obj, index)].solo = bool(solo)


def plan_baked(states):
    """Indices of the layers that bake, from ``states`` [(mute, solo)] per layer, in order:
    Blender's rule — while any layer is soloed only the soloed ones, and never a muted one."""
    any_solo = any(solo for _, solo in states)
    return [i for i, (mute, solo) in enumerate(states)
            if not mute and (solo or not any_solo)]


def baked_layers(obj, names=None):
    """Indices of the layers of ``obj`` that bake (:func:`plan_baked`), or of the layers
    ``names`` (in list order, mute and solo ignored); CWFError if none remains."""
    s = obj.cwf
    if not len(s.layers):
        return [0] if names is None else [find(obj, n) for n in names]
    if names is not None:
        wanted = {find(obj, n) for n in names}
        return sorted(wanted)
    out = plan_baked([(x.mute, x.solo) for x in s.layers])
    if not out:
        raise core.CWFError(f"object '{obj.name}': every layer is muted (unmute one to "
                             "bake)")
    return out


def baked(obj, names=None):
    """The CWFLayers of :func:`baked_layers` (the read-only defaults of an object without
    layers)."""
    s = obj.cwf
    return [s.layers[i] if len(s.layers) else s.layer for i in baked_layers(obj, names)]


def repoint_fcurves(obj, mapping):
    """Rewrite the animation paths ``cwf.layers[i].…`` of ``obj`` by ``mapping``
    {old index: new index or None}; None deletes the curve. Both Action APIs
    (:mod:`cwf_addon.bake.fcurves`); drivers are re-pointed the same way."""
    owners = list(fcurves.id_fcurve_owners(obj))
    ad = getattr(obj, "animation_data", None)
    if ad is not None:
        owners += [(ad.drivers, d) for d in ad.drivers]
    # collect first, then rewrite: swapping i <-> j must not see its own rewrites
    todo = []
    for coll, fc in owners:
        parsed = parse_layer_path(fc.data_path)
        if parsed is None or parsed[0] not in mapping:
            continue
        todo.append((coll, fc, mapping[parsed[0]], parsed[1]))
    for coll, fc, new, rest in todo:
        if new is None:
            coll.remove(fc)
    for coll, fc, new, rest in todo:
        if new is not None:
            fc.data_path = layer_path(new, rest)
            fc.is_valid = True
    if todo:
        obj.update_tag(refresh={'TIME'})   # re-evaluate the animation with the new paths
